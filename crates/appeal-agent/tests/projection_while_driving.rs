//! Projection while the robot drives (issue 15): in a scripted corridor where 4 m steps are the
//! bargain, the first decision of the task is the default 1 m step; the background answer arrives
//! once the robot clock has passed its node-count cost, and the running 1 m ApproachPoint is
//! swapped for the 4 m step through the HTN. The same seed gives the same swaps and a
//! bit-identical log; synchronous projection stands the robot still for its cost.

use appeal_agent::projection::ProjectionConfig;
use appeal_agent::{
    AgentConfig, ApproachRecord, CostModel, ExecEvent, Executive, Features, Flow, NavigationTask,
    PolicyStats, ProjectionMode, ProjectionPolicy, TaskOutcome, TaskReport, World, run,
};
use appeal_core::{Pose2, Vec2};
use appeal_map::parse_ascii_map;
use appeal_sim::{SimConfig, SimRobot};
use std::sync::Arc;
use std::time::Duration;

/// 4 m steps are cheap, 1 m and 2 m ones dear, whatever the path.
struct LongStepsPay;

impl CostModel for LongStepsPay {
    fn describe(&self) -> String {
        "long steps pay".into()
    }
    fn raw_predict(&self, _: &Features, expansion: f64) -> f64 {
        if expansion >= 4.0 { 1.0 } else { 6.0 }
    }
}

/// A straight corridor 14 m long and 2 m wide.
fn corridor() -> (appeal_map::OccupancyGrid, Arc<World>) {
    let mut text = String::from("resolution 0.1\n");
    text.push_str(&"#".repeat(140));
    text.push('\n');
    for _ in 0..20 {
        text.push('#');
        text.push_str(&".".repeat(138));
        text.push_str("#\n");
    }
    text.push_str(&"#".repeat(140));
    text.push('\n');
    let map = parse_ascii_map(&text, "corridor").unwrap();
    let world = Arc::new(World::new(map.grid.clone(), AgentConfig::default()).unwrap());
    (map.grid, world)
}

struct Outcome {
    reports: Vec<TaskReport>,
    approaches: Vec<ApproachRecord>,
    stats: PolicyStats,
}

fn drive(mode: ProjectionMode, seconds_per_node: f64, seed: u64) -> Outcome {
    let (grid, world) = corridor();
    let config = ProjectionConfig {
        seconds_per_node,
        ..ProjectionConfig::default()
    };
    let policy = ProjectionPolicy::new(Arc::new(LongStepsPay), config, mode, &world).unwrap();
    let mut robot = SimRobot::builder(&grid, &SimConfig::default())
        .start(Pose2::new(1.0, 1.1, 0.0))
        .seed(seed)
        .build()
        .unwrap();
    let mut exec = Executive::new(
        Arc::clone(&world),
        world.localizer(Pose2::new(1.0, 1.1, 0.0), seed).unwrap(),
        Box::new(policy),
    )
    .unwrap();
    exec.push(NavigationTask {
        id: 0,
        name: "along".into(),
        goal: Vec2::new(12.5, 1.1),
    });
    let mut events = Vec::new();
    run(
        &mut robot,
        &mut exec,
        Duration::from_secs(300),
        |_, step| {
            events.extend(step.events.iter().cloned());
            Flow::Continue
        },
    )
    .unwrap();
    let stats = exec.expansion_policy().stats().unwrap();
    let mut out = Outcome {
        reports: Vec::new(),
        approaches: Vec::new(),
        stats,
    };
    for e in events {
        match e {
            ExecEvent::TaskFinished(r) => out.reports.push(*r),
            ExecEvent::ApproachFinished(a) => out.approaches.push(*a),
            _ => {}
        }
    }
    out
}

/// The background cost of a search of this corridor: a few control periods.
const SLOW: f64 = 0.01;

#[test]
fn a_background_answer_swaps_the_running_approach_point() {
    let o = drive(ProjectionMode::Background, SLOW, 3);
    assert_eq!(o.reports.len(), 1);
    assert_eq!(o.reports[0].outcome, TaskOutcome::Done);
    assert!(o.stats.used > 0, "{:?}", o.stats);
    assert!(o.stats.swaps > 0, "{:?}", o.stats);
    // The first step of the task was the default 1 m one (nothing was known yet); it was swapped
    // while it ran, for the 4 m step, once the answer's cost had passed in robot time.
    let first = &o.approaches[0];
    assert_eq!(first.expansion, 1.0);
    let swap = first.swapped.expect("the first, default step was swapped");
    assert_eq!((swap.from, swap.to), (0, 2));
    assert!(
        swap.gain >= ProjectionConfig::default().swap_gain,
        "{swap:?}"
    );
    let cost = swap.nodes as f64 * SLOW;
    assert!(swap.arrived + 1e-9 >= swap.asked + cost, "{swap:?}");
    assert!(swap.arrived < swap.asked + cost + 0.1 + 1e-9, "{swap:?}");
    assert!(first.duration < 2.0 && first.failure.is_none(), "{first:?}");
    // Its replacement was the 4 m step, expanded from where the robot was when the answer came.
    let second = &o.approaches[1];
    assert_eq!(second.expansion, 4.0);
    assert!((second.start_time - swap.arrived).abs() < 1e-9);
    // After that the answers confirm the plan and its next steps are taken at once.
    assert!(o.approaches[1..].iter().all(|a| a.swapped.is_none()));
    assert!(o.approaches[1..].iter().all(|a| a.expansion == 4.0));
    assert_eq!(o.stats.swaps, 1, "{:?}", o.stats);
}

#[test]
fn the_same_seed_gives_the_same_swaps_and_a_bit_identical_log() {
    let log = |o: &Outcome| {
        let mut s: String = o
            .approaches
            .iter()
            .map(|a| serde_json::to_string(a).unwrap() + "\n")
            .collect();
        s.push_str(&serde_json::to_string(&o.reports).unwrap());
        s
    };
    let a = drive(ProjectionMode::Background, SLOW, 5);
    let b = drive(ProjectionMode::Background, SLOW, 5);
    assert_eq!(log(&a), log(&b));
    assert_eq!(
        (a.stats.used, a.stats.swaps, a.stats.nodes),
        (b.stats.used, b.stats.swaps, b.stats.nodes)
    );
    assert!(a.stats.swaps > 0);
    let c = drive(ProjectionMode::Background, SLOW, 6);
    assert_ne!(log(&a), log(&c));
}

#[test]
fn synchronous_projection_stands_the_robot_still_for_its_cost() {
    let free = drive(ProjectionMode::Synchronous, 0.0, 7);
    let per_node = 0.1;
    let charged = drive(ProjectionMode::Synchronous, per_node, 7);
    assert_eq!(free.reports[0].outcome, TaskOutcome::Done);
    assert_eq!(charged.reports[0].outcome, TaskOutcome::Done);
    // Every decision's nodes at `per_node` each, rounded to control periods.
    let cost = charged.stats.nodes as f64 * per_node;
    let decisions = charged.stats.decisions as f64;
    let lost = charged.reports[0].seconds - free.reports[0].seconds;
    assert!(cost > 0.5, "{cost}");
    assert!(
        lost >= cost - 0.05 * decisions && lost <= cost + 0.05 * decisions + 1.0,
        "lost {lost} s for {cost} s of search over {decisions} decisions"
    );
    // Synchronous projection never swaps: it decided with the answer in hand.
    assert_eq!(charged.stats.swaps, 0);
    assert!(charged.approaches.iter().all(|a| a.swapped.is_none()));
}
