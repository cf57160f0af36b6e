//! The elementary tasks TurnTo, MoveForward and MoveBackward on their own, closed loop.

mod common;

use appeal_behaviour::{MoveBackward, MoveForward, TaskStatus, TurnTo};
use appeal_core::{Failure, Pose2, Vec2, normalize_angle};
use appeal_sim::SimConfig;
use common::*;
use std::f64::consts::PI;

const ROOM: &[&str] = &[
    "##########",
    "#........#",
    "#........#",
    "#........#",
    "#........#",
    "#........#",
    "##########",
];

#[test]
fn turn_to_faces_the_point_behind_in_a_realistic_time() {
    let map = draw(ROOM, 0.5, 0.05);
    let sim = SimConfig::default();
    let ctx = context(&map, &sim);
    let start = Pose2::new(2.5, 1.75, 0.0);
    let point = v(1.0, 1.9);
    let mut task = TurnTo::new(point);
    let d = drive_in(&map, &ctx, &sim, start, 11, PoseSource::Odometry, &mut task);
    assert_eq!(d.outcome.status, TaskStatus::Done);
    let end = *d.path.last().unwrap();
    let err = normalize_angle((point - end.position()).angle() - end.theta);
    assert!(err.abs() < 6f64.to_radians() + 0.05, "heading error {err}");
    assert!(
        end.position().distance(start.position()) < 0.02,
        "it must turn on the spot"
    );
    // About 174° at no more than 90°/s, ramping at 60°/s²: at least 2.4 s, not more than 6 s.
    let t = d.outcome.seconds();
    assert!(t > 2.4 && t < 6.0, "took {t} s");
    // The turn rate never jumped by more than the angular acceleration allows (the true one: the
    // encoders' carries their noise).
    for w in d.true_velocities.windows(2) {
        assert!((w[1].omega - w[0].omega).abs() <= 100f64.to_radians() * 0.1 + 1e-6);
    }
}

#[test]
fn turn_to_a_point_already_ahead_is_done_at_once() {
    let map = draw(ROOM, 0.5, 0.05);
    let sim = SimConfig::default();
    let ctx = context(&map, &sim);
    let mut task = TurnTo::new(v(4.0, 1.75));
    let d = drive_in(
        &map,
        &ctx,
        &sim,
        Pose2::new(2.5, 1.75, 0.01),
        12,
        PoseSource::Truth,
        &mut task,
    );
    assert_eq!(d.outcome.status, TaskStatus::Done);
    assert_eq!(d.outcome.seconds(), 0.0);
}

#[test]
fn move_backward_thirty_centimetres() {
    let map = draw(ROOM, 0.5, 0.05);
    let sim = SimConfig::default();
    let ctx = context(&map, &sim);
    let start = Pose2::new(2.5, 1.75, 0.3);
    let mut task = MoveBackward::new(0.3);
    let d = drive_in(&map, &ctx, &sim, start, 13, PoseSource::Odometry, &mut task);
    assert_eq!(d.outcome.status, TaskStatus::Done);
    let end = *d.path.last().unwrap();
    let moved = (end.position() - start.position()).dot(start.heading());
    assert!((moved + 0.3).abs() < 0.04, "moved {moved}");
    assert!((normalize_angle(end.theta - start.theta)).abs() < 0.05);
    assert!(d.velocities.iter().all(|t| t.v <= 1e-9), "never forward");
    assert!(!d.collided);
}

#[test]
fn move_backward_stops_for_a_wall_behind_and_reports_blocked() {
    let map = draw(ROOM, 0.5, 0.05);
    let sim = SimConfig::default();
    let ctx = context(&map, &sim);
    // Facing +x, 0.55 m from the left wall's face (x = 0.5): 1 m back is impossible.
    let start = Pose2::new(1.05, 1.75, 0.0);
    let mut task = MoveBackward::new(1.0);
    let d = drive_in(&map, &ctx, &sim, start, 14, PoseSource::Odometry, &mut task);
    assert_eq!(d.outcome.status, TaskStatus::Failed(Failure::Blocked));
    assert!(!d.collided);
    let end = *d.path.last().unwrap();
    assert!(end.x - 0.5 > 0.25 && end.x < 1.0, "ended at {end:?}");
}

/// A box behind the robot that the map lacks: the laser looks forward, so MoveBackward backed into
/// it; told of the box (as the execution layer does with what its world model saw), it stops.
#[test]
fn move_backward_stops_for_a_known_box_behind_it() {
    let map = draw(ROOM, 0.5, 0.05);
    let mut world = map.clone();
    // A box from x = 1.9 to 2.1, the robot's back 0.3 m from it.
    fill(&mut world, 1.9, 1.5, 2.1, 2.0);
    let box_face: Vec<Vec2> = (0..=10)
        .map(|i| Vec2::new(2.1, 1.5 + 0.05 * i as f64))
        .collect();
    let sim = SimConfig::default();
    let ctx = context(&map, &sim);
    let start = Pose2::new(2.65, 1.75, 0.0);
    let mut blind = MoveBackward::new(1.0);
    let d = drive_in(&world, &ctx, &sim, start, 15, PoseSource::Truth, &mut blind);
    assert!(
        d.collided,
        "without knowing of it the robot backs into the box"
    );
    let mut told = MoveBackward::new(1.0).known_obstacles(box_face);
    let d = drive_in(&world, &ctx, &sim, start, 15, PoseSource::Truth, &mut told);
    assert_eq!(d.outcome.status, TaskStatus::Failed(Failure::Blocked));
    assert!(!d.collided);
}

#[test]
fn move_forward_stops_for_a_box_it_sees() {
    let map = draw(ROOM, 0.5, 0.05);
    let mut world = map.clone();
    fill(&mut world, 3.2, 1.5, 3.5, 2.0);
    let sim = SimConfig::default();
    let ctx = context(&map, &sim);
    let mut task = MoveForward::new(2.0);
    let d = drive_in(
        &world,
        &ctx,
        &sim,
        Pose2::new(1.5, 1.75, 0.0),
        15,
        PoseSource::Odometry,
        &mut task,
    );
    assert_eq!(d.outcome.status, TaskStatus::Failed(Failure::Blocked));
    assert!(!d.collided);
    let end = *d.path.last().unwrap();
    assert!(
        3.175 - end.x > 0.25 && 3.175 - end.x < 0.45,
        "ended at {end:?}"
    );
    // And one that is free drives its length.
    let mut task = MoveForward::new(1.0);
    let d = drive_in(
        &map,
        &ctx,
        &sim,
        Pose2::new(1.5, 1.75, PI / 2.0 - 1.5),
        16,
        PoseSource::Odometry,
        &mut task,
    );
    assert_eq!(d.outcome.status, TaskStatus::Done);
}
