//! Monte Carlo localization through a wheel slip the odometry does not see: one wheel at 30 %
//! traction for a second while its encoder counts the full turn rotates the robot by ~40–70° that
//! odometry never reports (the fault campaign's `wheel_slip`). The local reset
//! ([`appeal_localization::LocalResetConfig`]) brings the estimate back; without it the cloud
//! tracks on with the wrong heading until lost detection resets it globally, often into the wrong
//! room or facing the wrong way.

mod common;

use appeal_core::normalize_angle;
use appeal_localization::{MclConfig, MonteCarloLocalizer};
use appeal_sim::{Fault, FaultEffect, SimRobot};
use common::*;

/// The slip acts from this robot time (s) for one second.
const SLIP_AT: f64 = 6.0;

/// The execution layer's MCL (`appeal_agent::LocalizationConfig::default`), local reset on or off.
fn agent_params(local_reset: bool) -> MclConfig {
    let mut p = MclConfig {
        particles: 300,
        ..MclConfig::default()
    };
    p.recovery.alpha_slow = 0.0;
    p.sensor.beam_skip.enabled = true;
    p.lost.updates = 8;
    p.local_reset.updates = if local_reset { 2 } else { 0 };
    p
}

/// Three legs through office 1 driven on the truth (the localizer only watched), a slip at
/// [`SLIP_AT`] when `slip`; one sample per 0.1 s control step, and the localizer.
fn slip_run(seed: u64, slip: bool, params: MclConfig) -> (Vec<Sample>, MonteCarloLocalizer) {
    let sim = sim_config();
    let office = office(1, &sim);
    let n = office.goals.len();
    let order: Vec<usize> = (0..=3).map(|k| (seed as usize * 7 + k * 5) % n).collect();
    let start = start_at(&office, order[0], order[1]);
    let mut robot = SimRobot::builder(&office.map, &sim)
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
    if slip {
        robot.set_faults(vec![Fault {
            label: "wheel_slip".into(),
            effect: FaultEffect::WheelSlip {
                left: true,
                traction: 0.3,
            },
            start: SLIP_AT,
            duration: 1.0,
            near: None,
        }]);
    }
    let mut mcl =
        MonteCarloLocalizer::tracking(&office.map, &office.field, params, start, seed).unwrap();
    let goals: Vec<_> = order[1..].iter().map(|&i| office.goals[i]).collect();
    let mut samples = Vec::new();
    drive_route(
        &office,
        &mut robot,
        &mut mcl,
        &goals,
        DriveOn::Truth,
        &mut samples,
    );
    (samples, mcl)
}

/// The largest position (m) and heading (rad) error from step `from` on.
fn worst_from(samples: &[Sample], from: usize) -> (f64, f64) {
    samples[from.min(samples.len())..]
        .iter()
        .fold((0.0f64, 0.0f64), |(p, h), s| {
            (p.max(s.position_error()), h.max(s.heading_error()))
        })
}

/// Three seconds after the slip ended the estimate is within 0.3 m and 10° of the truth, and
/// stays there for the rest of the route; no global relocalization was needed. Without the local
/// reset the same runs lose the estimate.
#[test]
fn a_wheel_slip_the_odometry_missed_is_corrected_by_a_local_reset() {
    let settled = ((SLIP_AT + 1.0 + 3.0) / 0.1) as usize;
    let mut without_failed = 0;
    for seed in 1..=4u64 {
        let (s, mcl) = slip_run(seed, true, agent_params(true));
        assert!(s.len() > settled + 200, "seed {seed}: route too short");
        // The slip is real: odometry's heading is tens of degrees off the truth after it.
        let o = &s[settled];
        let odometry_error = normalize_angle(o.odometry.theta - o.truth.theta).abs();
        assert!(
            odometry_error > 30f64.to_radians(),
            "seed {seed}: the slip turned odometry by only {:.1}°",
            odometry_error.to_degrees()
        );
        let (pos, head) = worst_from(&s, settled);
        assert!(
            pos < 0.3 && head < 10f64.to_radians(),
            "seed {seed}: after the slip the estimate was up to {:.2} m, {:.1}° off",
            pos,
            head.to_degrees()
        );
        assert!(mcl.local_resets() >= 1, "seed {seed}: no local reset");
        assert_eq!(mcl.resets(), 0, "seed {seed}: relocalized globally");

        let (s, _) = slip_run(seed, true, agent_params(false));
        let (pos, head) = worst_from(&s, settled);
        if pos >= 0.3 || head >= 10f64.to_radians() {
            without_failed += 1;
        }
    }
    assert!(
        without_failed >= 2,
        "the runs do not test the local reset: only {without_failed} of 4 fail without it"
    );
}

/// Fault-free, the local reset never fires: the estimate does not jump in normal driving.
#[test]
fn without_a_slip_the_local_reset_stays_quiet() {
    for seed in 1..=4u64 {
        let (s, mcl) = slip_run(seed, false, agent_params(true));
        assert_eq!(mcl.local_resets(), 0, "seed {seed}");
        let (pos, head) = worst_from(&s, 0);
        assert!(
            pos < 0.2 && head < 5f64.to_radians(),
            "seed {seed}: {pos:.2} m, {:.1}°",
            head.to_degrees()
        );
    }
}

/// Same seed, same estimates, bit for bit, through a slip and its local reset.
#[test]
fn a_local_reset_is_deterministic() {
    let (a, _) = slip_run(2, true, agent_params(true));
    let (b, _) = slip_run(2, true, agent_params(true));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.estimate.pose, y.estimate.pose);
    }
}
