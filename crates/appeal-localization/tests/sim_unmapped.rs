//! Monte Carlo localization beside an obstacle the map does not have: beam skipping.

mod common;

use appeal_core::{Pose2, Robot, Twist, normalize_angle};
use appeal_localization::{MclConfig, MonteCarloLocalizer};
use appeal_map::{Cell, Occupancy, OccupancyGrid};
use appeal_sim::SimRobot;
use common::*;
use std::time::Duration;

/// `map` with a 0.5 m × 0.4 m box centred at (x, y) that the map does not show.
fn with_box(map: &OccupancyGrid, x: f64, y: f64) -> OccupancyGrid {
    let mut world = map.clone();
    for cy in 0..world.height() {
        for cx in 0..world.width() {
            let c = world.to_world(Cell::new(cx, cy));
            if (c.x - x).abs() <= 0.25 && (c.y - y).abs() <= 0.2 {
                world.set(Cell::new(cx, cy), Occupancy::Occupied);
            }
        }
    }
    world
}

/// The largest position (m) and heading (rad) error of a localizer while the robot turns on the
/// spot, now left, now right, half a metre in front of a box across a doorway.
fn turning_before_a_box(skip: bool, seed: u64) -> (f64, f64) {
    let sim = sim_config();
    let office = office(5, &sim);
    // Stress, office 5: a box in the doorway at (28.96, 16.86), the robot in front of it.
    let world = with_box(&office.map, 28.96, 16.86);
    let start = Pose2::new(28.23, 16.26, 0.0);
    let mut robot = SimRobot::builder(&world, &sim)
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
    let mut params = MclConfig {
        particles: 300,
        ..MclConfig::default()
    };
    params.sensor.beam_skip.enabled = skip;
    let mut mcl =
        MonteCarloLocalizer::tracking(&office.map, &office.field, params, start, seed).unwrap();
    let (mut pos, mut head) = (0.0f64, 0.0f64);
    for k in 0..600 {
        let obs = robot.observe().unwrap();
        let e = mcl.update(&obs).pose;
        let t = robot.true_pose();
        pos = pos.max(e.position().distance(t.position()));
        head = head.max(normalize_angle(e.theta - t.theta).abs());
        // 2 s left, 2 s right, creeping forward and back a little.
        let left = (k / 20) % 2 == 0;
        let v = if (k / 40) % 2 == 0 { 0.05 } else { -0.05 };
        robot
            .command(Twist {
                v,
                omega: if left { 1.5 } else { -1.5 },
            })
            .unwrap();
        robot.advance(Duration::from_millis(100)).unwrap();
    }
    (pos, head)
}

/// Stress, office 5: a robot turning in front of a box across a doorway drifted sideways and
/// then in heading until it was lost — the likelihood field scores the box best from a pose that
/// puts its face on a door jamb. With beam skipping the box's beams are left out: the estimate
/// stays as good as with no box at all (4–5 cm at worst; without skipping 22–26 cm).
#[test]
fn turning_in_front_of_an_unmapped_box_keeps_the_estimate() {
    for seed in 1..=4 {
        let (pos, head) = turning_before_a_box(true, seed);
        assert!(
            pos < 0.1 && head < 8f64.to_radians(),
            "seed {seed}: the estimate was {:.1} cm, {:.1}° off",
            pos * 100.0,
            head.to_degrees()
        );
    }
}
