//! Regression tests for failures `appeal stress` found: each reproduces one, on the generated
//! office it was seen on (or a small map drawn after it), and says what went wrong before.

mod common;

use appeal_behaviour::{ElementaryTask, MoveBackward, Perception, SetTarget, TaskStatus, TurnTo};
use appeal_core::{Failure, LaserScan, Pose2, RobotEvent, Twist, Vec2};
use appeal_map::{OccupancyGrid, OfficeParams, generate_office};
use appeal_sim::SimConfig;
use common::*;
use std::time::Duration;

fn office(seed: u64) -> OccupancyGrid {
    generate_office(&OfficeParams {
        seed,
        ..OfficeParams::default()
    })
    .unwrap()
    .grid
}

/// Drives SetTarget(target, d) from `start` with the true pose (the failures are the behaviour
/// layer's, not localisation's) and asserts it arrives, without touching anything, in `within` s.
fn arrives(
    world: &OccupancyGrid,
    map: &OccupancyGrid,
    start: Pose2,
    target: Vec2,
    d: f64,
    within: f64,
) {
    let sim = SimConfig::noiseless();
    let ctx = context(map, &sim);
    let mut task = SetTarget::new(target, d);
    let r = drive_in(world, &ctx, &sim, start, 1, PoseSource::Truth, &mut task);
    let end = *r.path.last().unwrap();
    assert_eq!(
        r.outcome.status,
        TaskStatus::Done,
        "from {start:?} to {target:?}: ended at {end:?} after {:.1} s",
        r.outcome.seconds()
    );
    assert!(!r.collided, "from {start:?}: collided");
    assert!(
        r.outcome.seconds() < within,
        "from {start:?}: took {:.1} s",
        r.outcome.seconds()
    );
    assert!(min_wall_distance(world, &r.path) > 0.25);
}

/// Stress, default office: the robot in the corridor at (14.0, 17.8), the goal (13.28, 21.43) in
/// the room behind a 0.9 m door up and to the left. Facing along the corridor it used to stay
/// Stuck in front of the door: the straight line grazing the jamb kept switching local planning
/// on and off; with the local path on, the dynamic window (fast, heading for a point 1 m along a
/// path that turns 90° into the door) preferred going straight on to turning in; and pressed
/// against the wall beside the door it faced its heading point and could move nowhere.
#[test]
fn enters_a_door_at_an_angle_from_the_corridor() {
    let map = office(1);
    for theta in [0.0, 0.7, 1.57, 2.3, 3.1, -1.57] {
        arrives(
            &map,
            &map,
            Pose2::new(14.0, 17.8, theta),
            Vec2::new(13.28, 21.43),
            0.3,
            25.0,
        );
    }
}

/// Stress, default office: where the robot above used to end up — beside the door, 0.32 m from
/// the wall (inside the safety margin), facing along it. Every velocity that moves brought it
/// nearer the wall, so nothing that moved was admissible, and turning away scored worse than
/// facing the heading point: it stood still until the watchdog called it Stuck. Now it escapes
/// the margin first.
#[test]
fn pressed_against_the_wall_beside_a_door_it_backs_off_and_goes_through() {
    let map = office(1);
    arrives(
        &map,
        &map,
        Pose2::new(13.73, 18.17, 17f64.to_radians()),
        Vec2::new(13.28, 21.43),
        0.3,
        25.0,
    );
}

/// Stress: after a bump, every alternative expansion of the ApproachPoint failed at once — the
/// executor starts the next one in the same control step, with the same observation, and each
/// task took the bump reported in it for its own. A bump reported at a task's first tick
/// happened before it commanded anything.
#[test]
fn a_bump_reported_at_the_first_tick_belongs_to_the_task_before() {
    let map = draw(
        &[
            "##########",
            "#........#",
            "#........#",
            "#........#",
            "##########",
        ],
        0.5,
        0.05,
    );
    let ctx = context(&map, &SimConfig::default());
    let scan = LaserScan {
        angle_min: -std::f64::consts::FRAC_PI_2,
        angle_increment: std::f64::consts::PI / 180.0,
        range_max: 8.0,
        ranges: vec![8.0; 181],
    };
    let bump = [RobotEvent::Collision];
    let at = |t: u64, events| Perception {
        stamp: Duration::from_millis(t),
        pose: Pose2::new(2.0, 1.25, 0.0),
        velocity: Twist::STOP,
        scan: &scan,
        events,
    };
    let mut tasks: Vec<Box<dyn ElementaryTask>> = vec![
        Box::new(SetTarget::new(Vec2::new(4.0, 1.25), 0.2)),
        Box::new(TurnTo::new(Vec2::new(2.0, 2.0))),
        Box::new(MoveBackward::new(0.3)),
    ];
    for task in &mut tasks {
        let first = task.tick(&ctx, &at(0, &bump));
        assert!(
            matches!(first, TaskStatus::Running(_)),
            "{}: {first:?}",
            task.name()
        );
        // A bump while it commands fails it.
        assert_eq!(
            task.tick(&ctx, &at(100, &bump)),
            TaskStatus::Failed(Failure::Collision),
            "{}",
            task.name()
        );
    }
}

/// Stress, office 4: a box in the middle of a 1.75 m corridor, 0.725 m to the wall below it
/// (0.6 m above), the target 4 m on, for start headings from 2.6 to 3.3 rad. The gap is narrower
/// than twice the clear radius (0.7 m) but wide enough for the floor radius (0.3 m each side, and
/// the map's conservative 3.75 cm margin): it is passable, just. It used to end Stuck beside the
/// box for every heading: the wall across the gap kept the clear radius while the box was already
/// inside the margin (so only arcs hugging the box at the floor were admissible); right above the
/// floor the robot could only move straight away from the box, never along it; stopped there,
/// turning on the spot counted the whole horizon as clearance and outscored every arc that moved;
/// and at the box's end, with the local path bending round its corner, the heading point came
/// within 0.1 m of the robot, where every velocity that moves overshoots it.
#[test]
fn passes_a_box_in_a_corridor_it_keeps_losing_sight_of() {
    let map = office(4);
    let world = with_boxes(&map, &[Vec2::new(17.354, 19.503)]);
    for theta in [2.6, 2.8, 3.0, std::f64::consts::PI, 3.3] {
        arrives(
            &world,
            &map,
            Pose2::new(19.06, 19.39, theta),
            Vec2::new(15.06, 19.4),
            0.5,
            30.0,
        );
    }
}

/// Stress (offices 3, 7, 9, 10): a box in a 1.75 m corridor, 0.62 m from the wall below it and
/// 0.705 m from the wall above: only the upper gap is passable. On the local grid (0.1 m cells,
/// moving with the robot) the band of cell centres that keep the floor radius in that gap is
/// narrower than a cell, so depending on where the grid fell the gap was open in one plan and
/// shut in the next; the robot turned back and forth in front of the box until it was Stuck.
/// With the velocity measured by the encoders (the mean of the last period, not the exact
/// velocity) it came out on other lines and was Stuck again: the window was centred on the lagged
/// velocity (now on the velocity estimated for the instant, `current_velocity`), and each new
/// local plan chose afresh between the two gaps, the lower one open until the robot saw the box's
/// far side (now a route is kept unless it is shut or clearly dearer). Starting at 2.8 rad it now
/// arrives too; at 2.7 rad it still ends Stuck: open.
#[test]
fn takes_the_one_passable_gap_beside_a_box() {
    let map = office(4);
    let world = with_boxes(&map, &[Vec2::new(17.354, 19.398)]);
    for theta in [2.8, 2.9, 3.0, 3.1, std::f64::consts::PI, 3.2] {
        arrives(
            &world,
            &map,
            Pose2::new(19.06, 19.39, theta),
            Vec2::new(15.06, 19.4),
            0.5,
            30.0,
        );
    }
}

/// A 10 m × 2 m corridor, free for x ∈ [0.5, 10.5], y ∈ [0.5, 2.5] (walls 0.5 m thick).
fn corridor() -> OccupancyGrid {
    draw(
        &[
            "######################",
            "#....................#",
            "#....................#",
            "#....................#",
            "#....................#",
            "######################",
        ],
        0.5,
        0.05,
    )
}

/// The true world: `map` with 0.5 m × 0.4 m boxes (centres given) the map does not show.
fn with_boxes(map: &OccupancyGrid, centres: &[Vec2]) -> OccupancyGrid {
    let mut world = map.clone();
    for c in centres {
        fill(&mut world, c.x - 0.25, c.y - 0.2, c.x + 0.25, c.y + 0.2);
    }
    world
}

/// Stress, office 9: a box in a 1.65 m corridor leaves a 0.65 m gap on either side, neither of
/// which the robot got through. The execution layer shuts such a gap in its plan, but SetTarget's
/// local planning saw it open in the scan and led the robot straight back into it until the task
/// ran out of time. Points it is told to keep out of steer its local plan: with one gap kept out,
/// it passes the box through the other.
#[test]
fn local_planning_keeps_out_of_a_gap_it_is_told_is_shut() {
    // A 0.5 m × 0.4 m box in the corridor's middle: gaps of 0.8 m.
    let map = corridor();
    let mut world = map.clone();
    let (bx, by) = (5.5, 1.5);
    fill(&mut world, bx - 0.25, by - 0.2, bx + 0.25, by + 0.2);
    let sim = SimConfig::noiseless();
    let ctx = context(&map, &sim);
    // A disc of radius 0.1 m at the middle of a gap, sampled every 5 cm.
    let plug = |y: f64| {
        let mut points = Vec::new();
        for i in -2..=2 {
            for j in -2..=2 {
                let p = Vec2::new(bx + 0.05 * i as f64, y + 0.05 * j as f64);
                if p.distance(Vec2::new(bx, y)) <= 0.1 {
                    points.push(p);
                }
            }
        }
        points
    };
    let upper = by + 0.2 + 0.4;
    let lower = by - 0.2 - 0.4;
    for (shut, below) in [(upper, true), (lower, false)] {
        let mut task = SetTarget::new(Vec2::new(1.5, by), 0.5).keep_out(plug(shut));
        let start = Pose2::new(9.5, by, std::f64::consts::PI);
        let r = drive_in(&world, &ctx, &sim, start, 1, PoseSource::Truth, &mut task);
        assert_eq!(
            r.outcome.status,
            TaskStatus::Done,
            "gap at y = {shut} kept out: ended at {:?}",
            r.path.last()
        );
        assert!(!r.collided);
        // Where the robot passed the box.
        let beside = r
            .path
            .iter()
            .filter(|p| (p.x - bx).abs() < 0.1)
            .map(|p| p.y)
            .collect::<Vec<_>>();
        assert!(!beside.is_empty());
        let passed_below = beside.iter().all(|&y| y < by);
        let passed_above = beside.iter().all(|&y| y > by);
        assert!(
            if below { passed_below } else { passed_above },
            "gap at y = {shut} kept out, but the robot passed the box at y = {beside:?}"
        );
    }
}

/// A 180° scan (1° steps, 8 m) from `pose` of the corridor `y ∈ [y0, y1]` and a disc
/// (`centre`, `radius`) standing in it, if any.
fn corridor_scan(pose: Pose2, y0: f64, y1: f64, disc: Option<(Vec2, f64)>) -> LaserScan {
    let range_max: f64 = 8.0;
    let ranges = (0..181)
        .map(|i| {
            let a = pose.theta + (i as f64 - 90.0).to_radians();
            let (dx, dy) = (a.cos(), a.sin());
            let mut r = range_max;
            for wall in [y0, y1] {
                let t = (wall - pose.y) / dy;
                if t > 0.0 {
                    r = r.min(t);
                }
            }
            if let Some((c, rad)) = disc {
                // Ray–circle intersection: |p + t d − c|² = rad².
                let (ox, oy) = (pose.x - c.x, pose.y - c.y);
                let b = ox * dx + oy * dy;
                let disc2 = b * b - (ox * ox + oy * oy - rad * rad);
                if disc2 >= 0.0 {
                    let t = -b - disc2.sqrt();
                    if t > 0.0 {
                        r = r.min(t);
                    }
                }
            }
            r
        })
        .collect();
    LaserScan {
        angle_min: -std::f64::consts::FRAC_PI_2,
        angle_increment: 1f64.to_radians(),
        range_max,
        ranges,
    }
}

/// Yujin office, four people: a person walking ahead of the robot along a 1.25 m corridor left a
/// trail of remembered scan points behind them; local planning found the corridor shut by the
/// trail for the 3 s of memory, and the robot stopped and turned on the spot long after the
/// person had walked on. Points the scan sees through are forgotten: once the corridor is seen
/// clear, the robot drives on at once.
#[test]
fn drives_on_when_the_person_ahead_has_walked_on() {
    let map = corridor();
    let sim = SimConfig::noiseless();
    let ctx = context(&map, &sim);
    let pose = Pose2::new(2.0, 1.5, 0.0);
    let mut task = SetTarget::new(Vec2::new(9.5, 1.5), 0.3);
    let mut velocity = Twist::STOP;
    let mut after = Vec::new();
    for k in 0..30 {
        let t = 0.1 * k as f64;
        // For the first second someone broad stands 1.2 m ahead, shutting the 2 m corridor;
        // then they are gone (out of the laser's sight).
        let disc = (t < 1.0).then_some((Vec2::new(3.2, 1.5), 0.5));
        let scan = corridor_scan(pose, 0.5, 2.5, disc);
        let p = Perception {
            stamp: Duration::from_secs_f64(t),
            pose,
            velocity,
            scan: &scan,
            events: &[],
        };
        let status = task.tick(&ctx, &p);
        let TaskStatus::Running(cmd) = status else {
            panic!("at {t:.1} s: {status:?}");
        };
        velocity = cmd;
        if t < 1.0 {
            // Not straight at them.
            assert!(
                cmd.v < 0.2 || cmd.omega.abs() > 0.1,
                "at {t:.1} s, with the way shut: {cmd:?}"
            );
        } else {
            after.push(cmd);
        }
    }
    // Within a second of the corridor clearing the robot drives straight on down it, rather
    // than turning away from its memory of the person until that times out.
    let straight = after.iter().position(|c| c.v > 0.5 && c.omega.abs() < 0.1);
    assert!(
        straight.is_some_and(|k| k <= 10),
        "commands after the corridor cleared: {after:?}"
    );
}

/// Intel lab (0.1 m per cell), spread goals: the robot stood at (32.50, 2.74) in front of a
/// gap between two specks of clutter whose middle is 0.34 m from either side as the behaviour
/// layer measures the map — above the floor radius, below the clear radius. Outside every margin
/// (0.38 m) the dynamic window kept the clear radius, every arc into the gap met it within its
/// first step, nothing that moved was admissible, and the robot stood there until it was Stuck
/// (1 of 40 tasks). The local plan leads through a narrow passage, so the floor now holds before
/// the robot is inside it.
#[test]
fn drives_through_a_gap_that_only_the_floor_radius_admits() {
    let Some(path) = appeal_testkit::shared_data("maps/intel_lab/intel.yaml") else {
        return;
    };
    let map = appeal_map::load_map(&path).unwrap().grid;
    arrives(
        &map,
        &map,
        Pose2::new(32.5, 2.74, -0.49),
        Vec2::new(33.45, 1.95),
        0.2,
        10.0,
    );
}
