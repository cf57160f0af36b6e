//! The real log: MIT CSAIL, 686 `ROBOTLASER1` scans with corrected poses (shared data; the tests
//! skip when it is absent). Reading it, building an occupancy map from it, and localizing on it.

use appeal_core::{Pose2, normalize_angle};
use appeal_localization::replay::{OdometryNoise, noisy_odometry, observation};
use appeal_localization::{
    CarmenLog, MappingConfig, MclConfig, MonteCarloLocalizer, RobotLaser, build_map, load_log,
};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{Occupancy, OccupancyGrid};

fn csail() -> Option<CarmenLog> {
    let path = appeal_testkit::shared_data("logs/mit_csail_robot_mapping_course/csail.log")?;
    Some(load_log(&path).expect("the CSAIL log reads"))
}

fn map_of<'a>(scans: impl Iterator<Item = &'a RobotLaser>) -> OccupancyGrid {
    let scans: Vec<(Pose2, appeal_core::LaserScan)> =
        scans.map(|l| (l.laser_pose, l.scan())).collect();
    build_map(
        scans.iter().map(|(p, s)| (*p, s)),
        &MappingConfig::default(),
    )
    .unwrap()
}

#[test]
fn reads_every_robotlaser1_message() {
    let Some(log) = csail() else { return };
    let lasers: Vec<&RobotLaser> = log.robot_lasers().collect();
    assert_eq!(lasers.len(), 686);
    assert!(log.skipped.is_empty(), "{:?}", log.skipped);
    for l in &lasers {
        assert_eq!(l.ranges.len(), 361);
        assert_eq!(l.maximum_range, 80.0);
        assert!((l.start_angle + std::f64::consts::FRAC_PI_2).abs() < 1e-6);
        assert!((l.angular_resolution - 0.5f64.to_radians()).abs() < 1e-5);
        assert_eq!(l.laser_offset(), Pose2::IDENTITY);
        assert_eq!(l.host, "b21");
    }
    assert!(lasers.windows(2).all(|w| w[1].timestamp > w[0].timestamp));
    let travelled: f64 = lasers
        .windows(2)
        .map(|w| {
            w[0].robot_pose
                .position()
                .distance(w[1].robot_pose.position())
        })
        .sum();
    assert!((travelled - 381.2).abs() < 1.0, "{travelled}");
}

#[test]
fn the_map_from_corrected_poses_explains_the_scans() {
    let Some(log) = csail() else { return };
    let map = map_of(log.robot_lasers());
    let c = map.counts();
    eprintln!("CSAIL map: {}x{} cells, {c:?}", map.width(), map.height());
    assert!(map.width() > 700 && map.height() > 1200 && c.occupied > 10_000 && c.free > 100_000);
    // Nearly every beam end point within 20 m lies on or next to an occupied cell.
    let field = DistanceField::from_grid(&map, Obstacles::OccupiedOrUnknown);
    let (mut near, mut all) = (0, 0);
    for l in log.robot_lasers().step_by(7) {
        let s = l.scan();
        for p in s
            .hit_points(l.laser_pose)
            .zip(s.ranges.iter().filter(|r| **r < s.range_max))
            .filter(|(_, r)| **r < 20.0)
            .map(|(p, _)| p)
        {
            all += 1;
            if map.to_cell(p).is_some_and(|cell| field.cells(cell) <= 1.5) {
                near += 1;
            }
        }
        // The robot's own position is free.
        assert_eq!(
            map.at_world(l.robot_pose.position()),
            Occupancy::Free,
            "line {}",
            l.line
        );
    }
    let share = near as f64 / all as f64;
    assert!(share > 0.9, "{near} of {all}");
}

/// Localizes on the odd scans with drifting odometry, on a map built from the even scans, and
/// returns position and heading errors against the corrected poses (mean, 95th percentile).
fn localize_on_odd_scans(log: &CarmenLog, seed: u64) -> ([f64; 2], [f64; 2], usize) {
    let lasers: Vec<&RobotLaser> = log.robot_lasers().collect();
    let map = map_of(lasers.iter().step_by(2).copied());
    let field = DistanceField::from_grid(&map, Obstacles::OccupiedOrUnknown);
    let odd: Vec<&RobotLaser> = lasers.iter().skip(1).step_by(2).copied().collect();
    let truth: Vec<Pose2> = odd.iter().map(|l| l.robot_pose).collect();
    let odometry = noisy_odometry(&truth, &OdometryNoise::default(), seed);
    let mut params = MclConfig::default();
    params.sensor.max_range = Some(20.0);
    let mut mcl = MonteCarloLocalizer::tracking(&map, &field, params, truth[0], seed).unwrap();
    let t0 = odd[0].timestamp;
    let (mut pos, mut head) = (Vec::new(), Vec::new());
    for (l, &odom) in odd.iter().zip(&odometry) {
        let e = mcl.update(&observation(l, odom, t0));
        pos.push(e.pose.position().distance(l.robot_pose.position()));
        head.push(
            normalize_angle(e.pose.theta - l.robot_pose.theta)
                .abs()
                .to_degrees(),
        );
    }
    let drift = odometry
        .last()
        .unwrap()
        .position()
        .distance(truth.last().unwrap().position());
    eprintln!("odometry drift at the end: {drift:.2} m");
    (stats(pos), stats(head), odd.len())
}

fn stats(mut v: Vec<f64>) -> [f64; 2] {
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    [
        mean,
        v[((v.len() as f64 * 0.95).ceil() as usize).min(v.len()) - 1],
    ]
}

#[test]
fn localizes_on_the_real_log_with_drifting_odometry() {
    let Some(log) = csail() else { return };
    let (pos, head, n) = localize_on_odd_scans(&log, 1);
    eprintln!(
        "CSAIL, {n} odd scans on the map of the even ones: position mean {:.1} cm p95 {:.1} cm, heading mean {:.2}° p95 {:.2}°",
        pos[0] * 100.0,
        pos[1] * 100.0,
        head[0],
        head[1]
    );
    assert!(pos[0] < 0.15 && pos[1] < 0.4, "{pos:?}");
    assert!(head[0] < 2.0 && head[1] < 5.0, "{head:?}");
}
