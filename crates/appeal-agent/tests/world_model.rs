//! The world model: an obstacle the map does not have (a closed door) is seen by the laser, the
//! policy is repaired around it, and the robot takes the other door.

use appeal_agent::executive::{ReplanKind, Replanned};
use appeal_agent::{
    AgentConfig, DefaultPolicy, ExecEvent, Executive, Flow, NavigationTask, TaskOutcome, World, run,
};
use appeal_core::Pose2;
use appeal_map::{AsciiMap, Cell, Occupancy, OccupancyGrid, parse_ascii_map};
use appeal_sim::{SimConfig, SimRobot};
use std::sync::Arc;
use std::time::Duration;

/// Two halls joined by two doors in a wall; A and B lie near the upper door.
fn map_text() -> String {
    let (w, h) = (80usize, 60usize);
    let mut rows = vec![vec!['.'; w]; h];
    for (y, row) in rows.iter_mut().enumerate() {
        for (x, c) in row.iter_mut().enumerate() {
            let border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
            // The middle wall, with an upper door (rows 8..18) and a lower door (rows 42..52).
            let wall = x == 40 && !(8..18).contains(&y) && !(42..52).contains(&y);
            if border || wall {
                *c = '#';
            }
        }
    }
    rows[12][15] = 'A';
    rows[12][65] = 'B';
    let mut text = String::from("resolution 0.1\n");
    for r in rows {
        text.extend(r);
        text.push('\n');
    }
    text
}

/// How a drive from A to B went.
struct Drive {
    outcome: Option<TaskOutcome>,
    replans: Vec<Replanned>,
    /// The lowest true y the robot reached (m): below the middle, it took the lower door.
    lowest_y: f64,
}

/// Drives A → B in `truth` with the execution layer planning on `map`'s grid.
fn drive(map: &AsciiMap, truth: &OccupancyGrid, config: AgentConfig, seed: u64) -> Drive {
    let world = Arc::new(World::new(map.grid.clone(), config).unwrap());
    let a = map.point("A").unwrap().position();
    let b = map.point("B").unwrap().position();
    let start = Pose2::new(a.x, a.y, 0.0);
    let mut robot = SimRobot::builder(truth, &SimConfig::default())
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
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
    let mut d = Drive {
        outcome: None,
        replans: Vec::new(),
        lowest_y: f64::INFINITY,
    };
    run(
        &mut robot,
        &mut exec,
        Duration::from_secs(600),
        |r, step| {
            d.lowest_y = d.lowest_y.min(r.true_pose().y);
            for e in step.events {
                match e {
                    ExecEvent::Replanned(x) => d.replans.push(x.clone()),
                    ExecEvent::TaskFinished(t) => d.outcome = Some(t.outcome.clone()),
                    _ => {}
                }
            }
            Flow::Continue
        },
    )
    .unwrap();
    d
}

/// The map's true world with the upper door shut. Rows are counted from the top in the text,
/// from the bottom in the grid.
fn upper_door_shut(map: &AsciiMap) -> OccupancyGrid {
    let mut truth = map.grid.clone();
    let h = truth.height();
    for y in 8..18 {
        truth.set(Cell::new(40, h - 1 - y), Occupancy::Occupied);
    }
    truth
}

#[test]
fn a_closed_door_the_map_does_not_show_is_seen_and_planned_around() {
    let map = parse_ascii_map(&map_text(), "two doors").unwrap();
    let d = drive(&map, &upper_door_shut(&map), AgentConfig::default(), 2);
    assert_eq!(d.outcome, Some(TaskOutcome::Done));
    assert!(
        d.replans
            .iter()
            .any(|r| r.added > 0 && r.kind == ReplanKind::Repaired),
        "{:?}",
        d.replans
    );
    // It went through the lower door (its sill is 1.8 m above the bottom of the map).
    assert!(d.lowest_y < 1.9, "lowest y {}", d.lowest_y);
}

#[test]
fn without_the_world_model_the_robot_cannot_find_the_other_door() {
    let map = parse_ascii_map(&map_text(), "two doors").unwrap();
    let mut config = AgentConfig::default();
    config.world_model.enabled = false;
    config.task_time_base = 60.0;
    config.task_time_per_metre = 2.0;
    let d = drive(&map, &upper_door_shut(&map), config, 2);
    // The control experiment: the same run fails, so the first test's success is the world
    // model's doing.
    assert!(
        matches!(d.outcome, Some(TaskOutcome::Failed(_))),
        "{:?}",
        d.outcome
    );
}

#[test]
fn a_gap_beside_a_box_the_robot_cannot_pass_is_planned_around_and_it_takes_the_other_door() {
    // The upper door widened to 1.4 m (rows 6..20); in the true world a 0.3 m box stands in its
    // middle (rows 12..15), leaving two 0.55 m gaps, too narrow for the dynamic window's floor
    // radius. The planner used to require only 0.25 m, plan through them, and needed the world
    // model to shut them after the robot was blocked there; it now requires the floor radius
    // (`AgentConfig::planning_radius`), so the repaired policy goes round by the lower door.
    let mut map = parse_ascii_map(&map_text(), "wide door").unwrap();
    let h = map.grid.height();
    for y in 6..20 {
        map.grid.set(Cell::new(40, h - 1 - y), Occupancy::Free);
    }
    let mut truth = map.grid.clone();
    for y in 12..15 {
        for x in 39..42 {
            truth.set(Cell::new(x, h - 1 - y), Occupancy::Occupied);
        }
    }
    let d = drive(&map, &truth, AgentConfig::default(), 3);
    assert_eq!(d.outcome, Some(TaskOutcome::Done), "{:?}", d.replans);
    assert!(
        d.replans.iter().any(|r| r.kind == ReplanKind::Repaired),
        "{:?}",
        d.replans
    );
    assert!(d.lowest_y < 1.9, "lowest y {}", d.lowest_y);
}
