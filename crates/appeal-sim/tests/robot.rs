//! SimRobot through the Robot seam: kinematics, limits, time, odometry, collisions, bad commands.

mod common;

use appeal_core::{Pose2, Robot, RobotEvent, Twist, Vec2, normalize_angle};
use appeal_sim::{SimConfig, SimError, SimRobot};
use common::room;
use std::time::Duration;

const PERIOD: Duration = Duration::from_millis(100);

fn noiseless_robot(start: Pose2) -> (appeal_map::OccupancyGrid, SimConfig) {
    let _ = start;
    (room(20.0, 20.0, 0.05), SimConfig::noiseless())
}

#[test]
fn constant_twist_drives_an_exact_arc_once_ramped_up() {
    let (map, config) = noiseless_robot(Pose2::new(10.0, 10.0, 0.0));
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(10.0, 8.0, 0.0))
        .build()
        .unwrap();
    let twist = Twist::new(0.5, 0.5); // radius 1 m, both within limits
    r.command(twist).unwrap();
    r.advance(Duration::from_secs(2)).unwrap(); // ramp: 1 s to 0.5 m/s, 0.29 s to 0.5 rad/s
    let v = r.true_velocity();
    assert!(
        (v.v - twist.v).abs() < 1e-12 && (v.omega - twist.omega).abs() < 1e-12,
        "{v:?}"
    );
    let p0 = r.true_pose();
    let centre = Vec2::new(p0.x - p0.theta.sin(), p0.y + p0.theta.cos());
    for k in 1..=30 {
        r.advance(PERIOD).unwrap();
        let p = r.true_pose();
        assert!(
            ((p.position() - centre).norm() - 1.0).abs() < 1e-9,
            "off the circle at {k}"
        );
        let expect = normalize_angle(p0.theta + 0.5 * 0.1 * k as f64);
        assert!(normalize_angle(p.theta - expect).abs() < 1e-9);
    }
}

#[test]
fn commands_are_clamped_and_ramped() {
    let (map, config) = noiseless_robot(Pose2::IDENTITY);
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(2.0, 10.0, 0.0))
        .build()
        .unwrap();
    r.command(Twist::new(10.0, -10.0)).unwrap();
    r.advance(PERIOD).unwrap();
    let v = r.true_velocity();
    assert!((v.v - 0.05).abs() < 1e-12, "0.5 m/s² for 0.1 s: {v:?}");
    assert!(
        (v.omega + 10f64.to_radians()).abs() < 1e-12,
        "100°/s² for 0.1 s: {v:?}"
    );
    r.advance(Duration::from_secs(3)).unwrap();
    let v = r.true_velocity();
    assert!(
        (v.v - 0.75).abs() < 1e-12 && (v.omega + 100f64.to_radians()).abs() < 1e-12,
        "{v:?}"
    );
    // Braking from full speed takes v/a = 1.5 s and 0.5625 m.
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(2.0, 10.0, 0.0))
        .build()
        .unwrap();
    r.command(Twist::new(0.75, 0.0)).unwrap();
    r.advance(Duration::from_secs(3)).unwrap();
    let x0 = r.true_pose().x;
    r.command(Twist::STOP).unwrap();
    r.advance(Duration::from_millis(1490)).unwrap();
    assert!(r.true_velocity().v > 0.0);
    r.advance(Duration::from_millis(20)).unwrap();
    assert_eq!(r.true_velocity().v, 0.0);
    assert!(
        (r.true_pose().x - x0 - 0.5625).abs() < 1e-9,
        "{}",
        r.true_pose().x - x0
    );
}

#[test]
fn time_is_counted_in_whole_steps() {
    let (map, config) = noiseless_robot(Pose2::IDENTITY);
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(2.0, 10.0, 0.0))
        .build()
        .unwrap();
    for _ in 0..1000 {
        r.advance(PERIOD).unwrap();
    }
    assert_eq!(r.observe().unwrap().stamp, Duration::from_secs(100));
    assert_eq!(r.steps(), 10_000);
    // 15 ms = one and a half steps: the half carries over.
    r.advance(Duration::from_millis(15)).unwrap();
    assert_eq!(r.steps(), 10_001);
    r.advance(Duration::from_millis(5)).unwrap();
    assert_eq!(r.steps(), 10_002);
    assert_eq!(r.time(), Duration::from_millis(100_020));
}

#[test]
fn odometry_without_noise_equals_truth() {
    let (map, config) = noiseless_robot(Pose2::IDENTITY);
    let start = Pose2::new(5.0, 5.0, 0.3);
    let mut r = SimRobot::builder(&map, &config)
        .start(start)
        .build()
        .unwrap();
    for k in 0..300 {
        r.command(Twist::new(
            0.6 * ((k / 40) % 2) as f64,
            0.8 * ((k / 25) % 3) as f64 - 0.8,
        ))
        .unwrap();
        r.advance(PERIOD).unwrap();
        let obs = r.observe().unwrap();
        assert_eq!(obs.odometry, r.true_pose(), "step {k}");
    }
    // An odometry frame of its own: the same motion, expressed from the identity.
    let mut r2 = SimRobot::builder(&map, &config)
        .start(start)
        .odometry_start(Pose2::IDENTITY)
        .build()
        .unwrap();
    r2.command(Twist::new(0.5, 0.0)).unwrap();
    r2.advance(Duration::from_secs(2)).unwrap();
    let rel = r2.true_pose().relative_to(start);
    let odo = r2.odometry();
    assert!((odo.x - rel.x).abs() < 1e-12 && (odo.y - rel.y).abs() < 1e-12);
}

#[test]
fn odometry_drifts_with_noise_but_truth_does_not_depend_on_it() {
    let map = room(20.0, 20.0, 0.05);
    let mut noisy = SimConfig::noiseless();
    noisy.noise.alpha1 = 4e-4;
    noisy.noise.alpha2 = 1e-4;
    noisy.noise.alpha3 = 1e-4;
    let start = Pose2::new(3.0, 10.0, 0.0);
    let clean_cfg = SimConfig::noiseless();
    let mut a = SimRobot::builder(&map, &noisy)
        .start(start)
        .seed(3)
        .build()
        .unwrap();
    let mut b = SimRobot::builder(&map, &clean_cfg)
        .start(start)
        .seed(3)
        .build()
        .unwrap();
    for r in [&mut a, &mut b] {
        r.command(Twist::new(0.7, 0.1)).unwrap();
        r.advance(Duration::from_secs(15)).unwrap();
    }
    assert_eq!(
        a.true_pose(),
        b.true_pose(),
        "odometry noise must not move the robot"
    );
    let err = a.odometry().position().distance(a.true_pose().position());
    assert!(err > 1e-4 && err < 1.0, "drift after ~10 m: {err}");
}

#[test]
fn driving_into_a_wall_at_full_speed_stops_at_the_wall() {
    let map = room(10.0, 10.0, 0.05);
    for config in [SimConfig::noiseless(), SimConfig::default()] {
        for heading in [0.0, 0.4, -2.0, std::f64::consts::FRAC_PI_2, 3.0] {
            let mut r = SimRobot::builder(&map, &config)
                .start(Pose2::new(5.0, 5.0, heading))
                .seed(11)
                .build()
                .unwrap();
            let mut collided = false;
            for _ in 0..150 {
                r.command(Twist::new(0.75, 0.0)).unwrap();
                r.advance(PERIOD).unwrap();
                let p = r.true_pose().position();
                assert!(!r.disc_collides(p, 0.25), "overlapping the wall at {p:?}");
                let obs = r.observe().unwrap();
                if obs.events.contains(&RobotEvent::Collision) {
                    collided = true;
                    assert_eq!(
                        r.true_velocity(),
                        Twist::STOP,
                        "a collision stops the robot"
                    );
                    // The encoders saw it move for part of the period only.
                    assert!(obs.velocity.v < 0.75, "{:?}", obs.velocity);
                }
            }
            assert!(collided, "heading {heading}: the wall was never reported");
            // It stopped touching the wall: within 1 mm of the inner face (at 0.05 .. 9.95).
            let p = r.true_pose().position();
            let gap = [p.x - 0.05, 9.95 - p.x, p.y - 0.05, 9.95 - p.y]
                .into_iter()
                .fold(f64::INFINITY, f64::min)
                - 0.25;
            assert!((0.0..1e-3).contains(&gap), "heading {heading}: gap {gap}");
        }
    }
}

#[test]
fn a_collision_cancels_the_command_and_is_reported_once() {
    let map = room(10.0, 10.0, 0.05);
    let config = SimConfig::noiseless();
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(8.0, 5.0, 0.0))
        .build()
        .unwrap();
    r.command(Twist::new(0.75, 0.0)).unwrap();
    r.advance(Duration::from_secs(10)).unwrap();
    let obs = r.observe().unwrap();
    assert_eq!(obs.events, vec![RobotEvent::Collision]);
    assert_eq!(r.set_point(), Twist::STOP);
    assert!(r.observe().unwrap().events.is_empty(), "events are drained");
    // Backing away works.
    r.command(Twist::new(-0.3, 0.0)).unwrap();
    r.advance(Duration::from_secs(1)).unwrap();
    assert!(r.observe().unwrap().events.is_empty());
    assert!(r.true_pose().x < 9.7 - 0.05);
}

#[test]
fn nan_commands_are_errors_and_leave_the_robot_intact() {
    let map = room(10.0, 10.0, 0.05);
    let config = SimConfig::default();
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(5.0, 5.0, 0.0))
        .build()
        .unwrap();
    r.command(Twist::new(0.5, 0.0)).unwrap();
    for bad in [Twist::new(f64::NAN, 0.0), Twist::new(0.0, f64::INFINITY)] {
        assert!(matches!(
            r.command(bad),
            Err(SimError::CommandNotFinite { .. })
        ));
    }
    r.advance(Duration::from_secs(1)).unwrap();
    assert!(
        r.true_pose().is_finite() && r.true_pose().x > 5.0,
        "the last good command holds"
    );
}

#[test]
fn bad_starts_are_errors() {
    let map = room(10.0, 10.0, 0.05);
    let config = SimConfig::default();
    for start in [
        Pose2::new(0.2, 5.0, 0.0),
        Pose2::new(-3.0, 5.0, 0.0),
        Pose2::new(20.0, 5.0, 0.0),
    ] {
        let e = SimRobot::builder(&map, &config)
            .start(start)
            .build()
            .unwrap_err();
        assert!(matches!(e, SimError::StartInCollision { .. }), "{e}");
    }
    let e = SimRobot::builder(&map, &config)
        .start(Pose2 {
            x: f64::NAN,
            y: 1.0,
            theta: 0.0,
        })
        .build()
        .unwrap_err();
    assert!(matches!(e, SimError::StartNotFinite { .. }));
    let mut bad = SimConfig::default();
    bad.robot.v_max = -1.0;
    let e = SimRobot::builder(&map, &bad)
        .start(Pose2::new(5.0, 5.0, 0.0))
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("robot.v_max"), "{e}");
}

#[test]
fn scan_in_a_known_room() {
    // 6 × 4 m room, inner faces at 0.05 / 5.95 (x) and 0.05 / 3.95 (y).
    let map = room(6.0, 4.0, 0.05);
    let config = SimConfig::noiseless();
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(2.0, 1.5, std::f64::consts::FRAC_PI_2))
        .build()
        .unwrap();
    let scan = r.observe().unwrap().scan;
    assert_eq!(scan.ranges.len(), 181);
    // Beam 90 looks ahead (+y), beam 0 to the right (+x), beam 180 to the left (−x).
    assert!((scan.ranges[90] - 2.45).abs() < 1e-9, "{}", scan.ranges[90]);
    assert!((scan.ranges[0] - 3.95).abs() < 1e-9, "{}", scan.ranges[0]);
    assert!(
        (scan.ranges[180] - 1.95).abs() < 1e-9,
        "{}",
        scan.ranges[180]
    );
    // Every hit point lies on a wall face.
    for p in scan.hit_points(r.true_pose()) {
        let on_face = [p.x - 0.05, 5.95 - p.x, p.y - 0.05, 3.95 - p.y]
            .iter()
            .any(|d| d.abs() < 1e-9);
        assert!(on_face, "{p:?}");
    }
    // With range noise, readings scatter by about σ.
    let noisy = SimConfig::default();
    let mut r = SimRobot::builder(&map, &noisy)
        .start(Pose2::new(2.0, 1.5, std::f64::consts::FRAC_PI_2))
        .build()
        .unwrap();
    let mut sum2 = 0.0;
    for _ in 0..200 {
        r.advance(PERIOD).unwrap();
        let s = r.observe().unwrap().scan;
        sum2 += (s.ranges[90] - 2.45).powi(2);
    }
    let sigma = (sum2 / 200.0).sqrt();
    assert!((sigma - 0.01).abs() < 0.003, "σ {sigma}");
}

#[test]
fn dropouts_read_max_range() {
    let map = room(6.0, 4.0, 0.05);
    let mut config = SimConfig::noiseless();
    config.laser.dropout = 0.5;
    let mut r = SimRobot::builder(&map, &config)
        .start(Pose2::new(2.0, 1.5, 0.0))
        .build()
        .unwrap();
    let scan = r.observe().unwrap().scan;
    let dropped = scan.ranges.iter().filter(|&&x| x == 8.0).count();
    assert!((50..130).contains(&dropped), "{dropped} of 181");
}

/// Drives a slalom and returns, per control period, the observed velocity and the true mean
/// velocity of the period (each physics step's true increment, from the true velocities at its
/// ends, summed and divided by the period).
fn observed_and_true_velocities(config: &SimConfig, seed: u64) -> Vec<(Twist, Twist)> {
    let map = room(40.0, 40.0, 0.05);
    let mut r = SimRobot::builder(&map, config)
        .start(Pose2::new(5.0, 20.0, 0.0))
        .seed(seed)
        .build()
        .unwrap();
    let step = r.physics_step();
    let steps = (PERIOD.as_nanos() / step.as_nanos()) as u32;
    let dt = step.as_secs_f64();
    let mut out = Vec::new();
    assert_eq!(
        r.observe().unwrap().velocity,
        Twist::STOP,
        "at rest before any step"
    );
    for k in 0..300 {
        r.command(Twist::new(0.6, 0.8 * (k as f64 * 0.05).sin()))
            .unwrap();
        let (mut s, mut t) = (0.0, 0.0);
        for _ in 0..steps {
            let before = r.true_velocity();
            r.advance(step).unwrap();
            let after = r.true_velocity();
            s += 0.5 * (before.v + after.v) * dt;
            t += 0.5 * (before.omega + after.omega) * dt;
        }
        let obs = r.observe().unwrap();
        // Observing again without a step reads the same velocity.
        assert_eq!(r.observe().unwrap().velocity, obs.velocity);
        let period = steps as f64 * dt;
        out.push((obs.velocity, Twist::new(s / period, t / period)));
    }
    out
}

#[test]
fn observed_velocity_is_the_encoders_not_the_truth() {
    // Noise off: the encoder velocity is the true mean velocity of the period.
    for (obs, truth) in observed_and_true_velocities(&SimConfig::noiseless(), 3) {
        assert!(
            (obs.v - truth.v).abs() < 1e-12 && (obs.omega - truth.omega).abs() < 1e-12,
            "{obs:?} vs {truth:?}"
        );
    }
    // Realistic noise: never the truth, but unbiased and a few cm/s off.
    let config = SimConfig::default();
    assert!(config.noise.alpha3 > 0.0);
    let (mut n, mut bias, mut sq, mut bias_w, mut sq_w) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for seed in 0..20 {
        for (obs, truth) in observed_and_true_velocities(&config, seed) {
            let (ev, ew) = (obs.v - truth.v, obs.omega - truth.omega);
            assert!(
                ev != 0.0 && ew != 0.0,
                "the observation is the true velocity"
            );
            n += 1.0;
            bias += ev;
            sq += ev * ev;
            bias_w += ew;
            sq_w += ew * ew;
        }
    }
    let (rms, rms_w) = ((sq / n).sqrt(), (sq_w / n).sqrt());
    // σ_v ≈ √(α3·v·T)/T = √(1e-4 · 0.06)/0.1 ≈ 0.024 m/s.
    assert!(rms > 0.01 && rms < 0.05, "rms speed error {rms}");
    assert!(rms_w > 0.01 && rms_w < 0.2, "rms turn-rate error {rms_w}");
    assert!(
        (bias / n).abs() < 4.0 * rms / n.sqrt(),
        "speed bias {}",
        bias / n
    );
    assert!(
        (bias_w / n).abs() < 4.0 * rms_w / n.sqrt(),
        "turn bias {}",
        bias_w / n
    );
}
