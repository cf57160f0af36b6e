//! Plan projection against models whose optimum is known, and its contracts: PROJ(k) for large
//! k is PROJ, PROJ(0) is DEFAULT, the first action is what executes, the asynchronous mode never
//! blocks the control loop, and the synchronous mode is deterministic.

use appeal_agent::domain::ExpansionRecord;
use appeal_agent::projection::{ProjectionConfig, ProjectionProblem, project};
use appeal_agent::{
    AgentConfig, CostModel, ExecEvent, Executive, ExpansionPolicy, Features, Flow, NavigationTask,
    ProjectionMode, ProjectionPolicy, TaskOutcome, World, run,
};
use appeal_core::{Pose2, Vec2};
use appeal_map::{OfficeParams, generate_office, parse_ascii_map};
use appeal_mdp::Path;
use appeal_sim::{SimConfig, SimRobot};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

fn corridor_world() -> World {
    let mut text = String::from("resolution 0.1\n");
    text.push_str(&"#".repeat(120));
    text.push('\n');
    for _ in 0..8 {
        text.push('#');
        text.push_str(&".".repeat(118));
        text.push_str("#\n");
    }
    text.push_str(&"#".repeat(120));
    text.push('\n');
    let map = parse_ascii_map(&text, "corridor").unwrap();
    World::new(map.grid, AgentConfig::default()).unwrap()
}

/// A model with a fixed cost per step of each expansion (by distance), whatever the path.
struct PerStep {
    costs: [f64; 3],
}

impl CostModel for PerStep {
    fn describe(&self) -> String {
        "per-step".into()
    }
    fn raw_predict(&self, _: &Features, expansion: f64) -> f64 {
        match expansion {
            e if e <= 1.0 => self.costs[0],
            e if e <= 2.0 => self.costs[1],
            _ => self.costs[2],
        }
    }
}

fn straight_path(length: f64) -> Path {
    Path::from_points(vec![Vec2::new(0.5, 0.5), Vec2::new(0.5 + length, 0.5)])
}

fn problem<'a>(
    world: &'a World,
    model: &'a dyn CostModel,
    path: &'a Path,
    horizon: Option<u32>,
) -> ProjectionProblem<'a> {
    ProjectionProblem {
        world,
        model,
        path,
        goal: path.end().unwrap(),
        s0: 0.0,
        theta0: 0.0,
        config: ProjectionConfig {
            horizon,
            ..ProjectionConfig::default()
        },
    }
}

/// The cheapest total by exhaustive enumeration of every expansion sequence, on the same
/// state model as the search: from arc length s, expansion d ends at s + d − precision, or at the
/// goal (within the goal tolerance) when s + d reaches the end.
fn brute_force(costs: [f64; 3], length: f64, config: &AgentConfig, v_max: f64) -> f64 {
    fn go(s: f64, costs: [f64; 3], length: f64, c: &AgentConfig, v: f64, depth: usize) -> f64 {
        if depth > 40 {
            return f64::INFINITY;
        }
        let mut best = f64::INFINITY;
        for (i, &d) in c.expansions.iter().enumerate() {
            let (end, goal) = if s + d >= length {
                (length - c.goal_tolerance, true)
            } else {
                (s + d - c.approach_precision, false)
            };
            if end <= s + 1e-9 && !goal {
                continue;
            }
            let step = costs[i].max((end - s) / v);
            let rest = if goal {
                0.0
            } else {
                go(end, costs, length, c, v, depth + 1)
            };
            best = best.min(step + rest);
        }
        best
    }
    go(0.0, costs, length, config, v_max, 0)
}

#[test]
fn proj_finds_the_known_optimum() {
    let world = corridor_world();
    let v_max = world.behaviour().config().dwa.max_speed;
    for (costs, length) in [
        ([1.0, 1.2, 10.0], 7.3), // 2 m steps are the bargain
        ([0.6, 5.0, 5.1], 6.1),  // 1 m steps are
        ([3.0, 3.0, 3.0], 9.7),  // fewest steps win
        ([2.0, 2.5, 4.2], 11.0), // a mixture
    ] {
        let model = PerStep { costs };
        let path = straight_path(length);
        let r = project(&problem(&world, &model, &path, None)).expect("a sequence");
        let best = brute_force(costs, length, world.config(), v_max);
        assert!(
            (r.total - best).abs() < 1e-6,
            "costs {costs:?}, length {length}: search {} vs exhaustive {best} ({:?})",
            r.total,
            r.sequence
        );
        let sum: f64 = r.step_predictions.iter().sum();
        assert!((sum - r.total).abs() < 1e-9);
        assert!(r.total <= r.default_total + 1e-9);
    }
}

#[test]
fn large_horizon_equals_proj_and_zero_horizon_equals_default() {
    let world = corridor_world();
    let model = PerStep {
        costs: [1.0, 1.2, 10.0],
    };
    let path = straight_path(9.0);
    let proj = project(&problem(&world, &model, &path, None)).unwrap();
    let big = project(&problem(&world, &model, &path, Some(1000))).unwrap();
    assert_eq!(proj.sequence, big.sequence);
    assert!((proj.total - big.total).abs() < 1e-9);
    let zero = project(&problem(&world, &model, &path, Some(0))).unwrap();
    let default = world.config().default_index();
    assert!(
        zero.sequence.iter().all(|&i| i == default),
        "{:?}",
        zero.sequence
    );
    assert!((zero.total - zero.default_total).abs() < 1e-9);
    // A horizon of one only looks one step ahead: its first choice may differ, its total cannot
    // beat the unlimited search.
    let one = project(&problem(&world, &model, &path, Some(1))).unwrap();
    assert!(one.total >= proj.total - 1e-9);
    assert!(one.sequence[1..].iter().all(|&i| i == default));
}

struct Office {
    world: Arc<World>,
    office: appeal_map::Office,
}

fn office() -> Office {
    let office = generate_office(&OfficeParams::default()).unwrap();
    let world = Arc::new(World::new(office.grid.clone(), AgentConfig::default()).unwrap());
    Office { world, office }
}

/// Runs g0 → g5 → g2 with `policy`; returns the events.
fn mission(o: &Office, policy: Box<dyn ExpansionPolicy>, seed: u64) -> Vec<ExecEvent> {
    let goals = &o.office.goals;
    let start = Pose2::new(goals[0].x, goals[0].y, 0.0);
    let config = SimConfig::default();
    let mut robot = SimRobot::builder(&o.office.grid, &config)
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
    let mut exec = Executive::new(
        Arc::clone(&o.world),
        o.world.localizer(start, seed).unwrap(),
        policy,
    )
    .unwrap();
    for (i, g) in [5usize, 2].iter().enumerate() {
        exec.push(NavigationTask {
            id: i as u64,
            name: goals[*g].name.clone(),
            goal: goals[*g].position(),
        });
    }
    let mut events = Vec::new();
    run(
        &mut robot,
        &mut exec,
        Duration::from_secs(1800),
        |_, step| {
            events.extend(step.events.iter().cloned());
            Flow::Continue
        },
    )
    .unwrap();
    events
}

fn analytic() -> Arc<dyn CostModel> {
    Arc::new(appeal_agent::AnalyticModel::default())
}

/// PROJ with the analytic model, synchronous.
fn synchronous_proj(o: &Office) -> Box<dyn ExpansionPolicy> {
    let policy = ProjectionPolicy::new(
        analytic(),
        ProjectionConfig::default(),
        ProjectionMode::Synchronous,
        &o.world,
    )
    .unwrap();
    Box::new(policy)
}

#[test]
fn the_first_action_of_the_projection_is_what_executes() {
    let o = office();
    let events = mission(&o, synchronous_proj(&o), 3);
    let decisions: Vec<&ExpansionRecord> = events
        .iter()
        .filter_map(|e| match e {
            ExecEvent::Expanded(x) if x.attempt == 0 => Some(&**x),
            _ => None,
        })
        .collect();
    assert!(decisions.len() > 5);
    for d in decisions {
        let p = d
            .choice
            .as_ref()
            .unwrap()
            .projection
            .as_ref()
            .expect("projected");
        // The ApproachPoint executed is the one projection scored first: the same target,
        // precision and end point P, to the bit.
        assert_eq!(d.candidates[p.sequence[0]], d.chosen);
        assert_eq!(Some(p.waypoints[0]), d.path.point_at(d.chosen.s_end));
    }
    let done = events
        .iter()
        .filter(|e| matches!(e, ExecEvent::TaskFinished(r) if r.outcome == TaskOutcome::Done))
        .count();
    assert_eq!(done, 2);
}

#[test]
fn synchronous_projection_is_deterministic() {
    let o = office();
    let durations = |seed| {
        mission(&o, synchronous_proj(&o), seed)
            .iter()
            .filter_map(|e| match e {
                ExecEvent::ApproachFinished(a) => {
                    Some((a.expansion, a.duration.to_bits(), a.end_pose.x.to_bits()))
                }
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(durations(4), durations(4));
    assert_ne!(durations(4), durations(5));
}

/// A model that blocks every prediction until released.
struct Blocking {
    gate: Mutex<mpsc::Receiver<()>>,
}

impl CostModel for Blocking {
    fn describe(&self) -> String {
        "blocking".into()
    }
    fn raw_predict(&self, _: &Features, _: f64) -> f64 {
        // Waits until the test releases it (or gives up when the sender is gone).
        let _ = self.gate.lock().unwrap().recv();
        1.0
    }
}

#[test]
fn asynchronous_projection_never_blocks_the_control_loop() {
    let o = office();
    let (release, gate) = mpsc::channel();
    let model: Arc<dyn CostModel> = Arc::new(Blocking {
        gate: Mutex::new(gate),
    });
    let policy = ProjectionPolicy::new(
        model,
        ProjectionConfig::default(),
        ProjectionMode::Asynchronous,
        &o.world,
    )
    .unwrap();
    // The worker blocks on its first prediction; if the control loop waited for it, the mission
    // would never end. Run it on a thread and give it a generous bound.
    let (done_tx, done_rx) = mpsc::channel();
    let world = Arc::clone(&o.world);
    let office = o.office.clone();
    std::thread::spawn(move || {
        let o = Office { world, office };
        let events = mission(&o, Box::new(policy), 6);
        let _ = done_tx.send(events);
    });
    let events = done_rx
        .recv_timeout(Duration::from_secs(120))
        .expect("the mission finished although projection never answered");
    drop(release);
    let reports: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            ExecEvent::TaskFinished(r) => Some(r.outcome.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(reports, vec![TaskOutcome::Done, TaskOutcome::Done]);
}
