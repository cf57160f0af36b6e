//! A short recorded mission on the generated office, and the trace of what the recorder saw.

use appeal_agent::{AgentConfig, PolicySpec, ProjectionMode};
use appeal_core::{Pose2, Twist};
use appeal_lab::{MissionOptions, MissionResult, Scenario, run_mission_observed};
use appeal_record::{RecordOptions, RecordedRun, Recorder, RunSpec};
use appeal_sim::SimConfig;
use std::path::Path;

/// One control step as the run loop showed it.
#[allow(dead_code)]
pub struct Step {
    pub t_ns: u64,
    pub ranges: Vec<f64>,
    pub range_max: f64,
    pub odometry: Pose2,
    pub velocity: Twist,
    pub command: Twist,
    pub truth: Pose2,
}

pub const SEQUENCE: [usize; 3] = [0, 5, 9];
pub const SEED: u64 = 3;

pub fn scenario() -> Scenario {
    Scenario::generated(1, SimConfig::default(), AgentConfig::default()).expect("the office")
}

/// Runs the mission, recording to `path` when given.
pub fn mission(
    scenario: &Scenario,
    path: Option<&Path>,
    options: RecordOptions,
) -> (MissionResult, Vec<Step>) {
    let spec: PolicySpec = "random".parse().expect("a policy");
    let mut recorder = path.map(|p| {
        let run = RecordedRun {
            run: RunSpec {
                source: appeal_record::RunSource::Mission,
                command: vec!["test".into()],
                seed: SEED,
                policy_seed: SEED,
                policy: spec.to_string(),
                sequence: SEQUENCE.to_vec(),
                asynchronous: false,
                faults: Vec::new(),
            },
            grid: scenario.grid.clone(),
            goals: scenario.goals.clone(),
            sim: scenario.sim.clone(),
            agent: scenario.world.config().clone(),
            model: None,
        };
        Recorder::create(p, &run, options).expect("a recorder")
    });
    let policy = spec
        .build(&scenario.world, SEED, None, ProjectionMode::Synchronous)
        .expect("RANDOM");
    let mut steps = Vec::new();
    let result = run_mission_observed(
        scenario,
        &SEQUENCE,
        policy,
        SEED,
        &MissionOptions::reports_only(),
        Vec::new(),
        |_| {},
        |robot, view| {
            if let Some(r) = &mut recorder {
                r.step(Some(robot.true_pose()), view);
            }
            let obs = view.observation;
            steps.push(Step {
                t_ns: obs.stamp.as_nanos() as u64,
                ranges: obs.scan.ranges.clone(),
                range_max: obs.scan.range_max,
                odometry: obs.odometry,
                velocity: obs.velocity,
                command: view.command,
                truth: robot.true_pose(),
            });
        },
    )
    .expect("the mission runs");
    if let Some(r) = recorder {
        r.finish().expect("the recording closes");
    }
    (result, steps)
}
