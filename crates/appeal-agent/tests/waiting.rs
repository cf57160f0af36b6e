//! Waiting for a way people shut (issue 14): on the Yujin office (1.25 m corridors) with exp1's
//! four people, tasks failed `no_path` when a person stood in a corridor the robot had to take:
//! the world model closed the corridor and MDPgoto gave up at once. The robot now stands, facing
//! the way, for up to `world_model.wait_for_way` seconds, planning again every second, and goes
//! on once the laser sees the corridor clear; a way that stays shut still fails, in bounded time.
//!
//! The person is an obstacle fault (a disc that blocks and is seen like a person standing still)
//! that appears ahead of the robot in a corridor that is the only way to the goal, and vanishes
//! after `stands` seconds. The task that failed `no_path` on Yujin, and completes now, is
//! `a_person_in_a_yujin_corridor_is_waited_for` in appeal-lab's `stress_regressions`.

use appeal_agent::{
    AgentConfig, DefaultPolicy, ExecEvent, Executive, Flow, NavTask, NavigationTask, TaskOutcome,
    World, run,
};
use appeal_core::{Failure, Pose2, Vec2};
use appeal_map::{AsciiMap, parse_ascii_map};
use appeal_sim::{Fault, FaultEffect, SimConfig, SimRobot};
use std::sync::Arc;
use std::time::Duration;

/// A straight corridor 1.25 m wide and 12 m long at 0.05 m per cell (Yujin's), A at its west
/// end, B at its east end: the only way from A to B.
fn corridor() -> AsciiMap {
    let (w, h) = (244usize, 27usize);
    let mut rows = vec![vec!['.'; w]; h];
    for (y, row) in rows.iter_mut().enumerate() {
        for (x, c) in row.iter_mut().enumerate() {
            if x < 2 || y < 1 || x >= w - 2 || y >= h - 1 {
                *c = '#';
            }
        }
    }
    rows[13][12] = 'A';
    rows[13][w - 13] = 'B';
    let mut text = String::from("resolution 0.05\n");
    for r in rows {
        text.extend(r);
        text.push('\n');
    }
    parse_ascii_map(&text, "corridor").unwrap()
}

/// How a drive from A to B went.
struct Drive {
    outcome: TaskOutcome,
    seconds: f64,
    /// Robot time spent in Wait, s.
    waited: f64,
    /// The task's time bound at its start, s (60 s + 5 s/m by default).
    bound: f64,
}

/// Drives A → B while a person (a 0.25 m disc) stands in the middle of the corridor 5 m east of
/// A from when the robot comes within 3 m of them, for `stands` seconds.
fn drive(stands: f64, config: AgentConfig, seed: u64) -> Drive {
    drive_with(config, seed, |a| {
        let person = Vec2::new(a.x + 5.0, a.y);
        vec![Fault {
            label: "person".into(),
            effect: FaultEffect::Obstacle {
                discs: vec![(person, 0.25)],
            },
            start: 0.0,
            duration: stands,
            near: Some((person, 3.0)),
        }]
    })
}

fn drive_with(config: AgentConfig, seed: u64, faults: impl Fn(Vec2) -> Vec<Fault>) -> Drive {
    let map = corridor();
    let a = map.point("A").unwrap().position();
    let b = map.point("B").unwrap().position();
    let bound = config.task_time_base + config.task_time_per_metre * a.distance(b);
    let world = Arc::new(World::new(map.grid.clone(), config).unwrap());
    let start = Pose2::new(a.x, a.y, 0.0);
    let mut robot = SimRobot::builder(&map.grid, &SimConfig::default())
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
    robot.set_faults(faults(a));
    let localizer = world.localizer(start, seed).unwrap();
    let mut exec = Executive::new(
        Arc::clone(&world),
        localizer,
        Box::new(DefaultPolicy::new(0)),
    )
    .unwrap();
    exec.push(NavigationTask {
        id: 0,
        name: "A→B".into(),
        goal: b,
    });
    let mut report = None;
    run(
        &mut robot,
        &mut exec,
        Duration::from_secs(1000),
        |_, step| {
            for e in step.events {
                if let ExecEvent::TaskFinished(t) = e {
                    report = Some((t.outcome.clone(), t.seconds));
                }
            }
            Flow::Continue
        },
    )
    .unwrap();
    let (outcome, seconds) = report.expect("the task ended");
    let plan = exec.last_plan().expect("a plan");
    let waited = plan
        .nodes()
        .filter(|(_, n)| matches!(n.task(), NavTask::Wait { .. }))
        .filter_map(|(_, n)| Some((n.end()? - n.start()?).as_secs_f64()))
        .sum();
    Drive {
        outcome,
        seconds,
        waited,
        bound,
    }
}

#[test]
fn a_way_that_stays_shut_still_fails_in_bounded_time() {
    // The person never leaves: the task fails (the robot waits at most `wait_for_way`, then
    // gives up), well inside the task's time bound — no hang.
    let config = AgentConfig::default();
    let wait = config.world_model.wait_for_way;
    let d = drive(1e6, config, 1);
    assert!(
        matches!(
            d.outcome,
            TaskOutcome::Failed(Failure::NoPath | Failure::Blocked)
        ),
        "{:?} after {:.1} s",
        d.outcome,
        d.seconds
    );
    assert!(d.waited <= wait + 2.0, "waited {:.1} s", d.waited);
    assert!(
        d.seconds < d.bound,
        "{:.1} s of a {:.1} s bound",
        d.seconds,
        d.bound
    );
}

#[test]
fn a_person_who_stood_a_while_is_driven_past_once_gone() {
    let d = drive(8.0, AgentConfig::default(), 1);
    assert_eq!(d.outcome, TaskOutcome::Done, "after {:.1} s", d.seconds);
}

#[test]
fn a_way_the_static_map_shuts_fails_at_once() {
    // B walled in: no waiting for what the map itself shuts.
    let mut map = corridor();
    let b = map.point("B").unwrap().position();
    let grid = &mut map.grid;
    let c = grid.to_cell(b).unwrap();
    for y in 0..grid.height() {
        grid.set(
            appeal_map::Cell::new(c.x - 8, y),
            appeal_map::Occupancy::Occupied,
        );
    }
    let world = Arc::new(World::new(map.grid.clone(), AgentConfig::default()).unwrap());
    let a = map.point("A").unwrap().position();
    let start = Pose2::new(a.x, a.y, 0.0);
    let mut robot = SimRobot::builder(&map.grid, &SimConfig::default())
        .start(start)
        .seed(1)
        .build()
        .unwrap();
    let localizer = world.localizer(start, 1).unwrap();
    let mut exec = Executive::new(
        Arc::clone(&world),
        localizer,
        Box::new(DefaultPolicy::new(0)),
    )
    .unwrap();
    exec.push(NavigationTask {
        id: 0,
        name: "A→B".into(),
        goal: b,
    });
    let mut report = None;
    run(
        &mut robot,
        &mut exec,
        Duration::from_secs(100),
        |_, step| {
            for e in step.events {
                if let ExecEvent::TaskFinished(t) = e {
                    report = Some((t.outcome.clone(), t.seconds));
                }
            }
            Flow::Continue
        },
    )
    .unwrap();
    let (outcome, seconds) = report.expect("the task ended");
    assert!(matches!(outcome, TaskOutcome::Rejected(_)), "{outcome:?}");
    assert_eq!(seconds, 0.0);
}
