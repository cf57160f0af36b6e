//! One mission: the robot drives a sequence of goals with one expansion policy.
//!
//! This is what `appeal run` does, what data collection and stress runs repeat with RANDOM
//! expansions, and what an experiment repeats per method and run. [`run_mission`] drives the
//! simulated robot; [`drive_mission`] any [`Robot`], through the one control loop
//! ([`appeal_agent::run`]). It records what the reports and pictures need: the
//! task reports, the execution log, the true trajectory tagged with the expansion in use, and the
//! plans.

use crate::scenario::{Scenario, ScenarioError};
use appeal_agent::domain::ExpansionRecord;
use appeal_agent::{
    ApproachRecord, ExecEvent, Executive, ExpansionPolicy, Flow, NavigationTask, RunEnd, StepView,
    TaskReport, run,
};
use appeal_core::{Pose2, Robot, RobotEvent};
use appeal_sim::SimRobot;
use std::time::Duration;
use thiserror::Error;

/// Why a mission could not run (its tasks failing is a result, not an error).
#[derive(Debug, Error)]
pub enum MissionError {
    #[error(transparent)]
    Scenario(#[from] Box<ScenarioError>),
    #[error("the simulated robot failed: {0}")]
    Robot(#[from] appeal_sim::SimError),
    /// The robot failed while driving (its own error type, whatever the robot is).
    #[error("the robot failed: {0}")]
    Drive(#[source] Box<dyn std::error::Error + Send + Sync>),
    #[error("a mission needs at least two goals (a start and a destination)")]
    TooShort,
}

/// What to record.
#[derive(Clone, Debug)]
pub struct MissionOptions {
    /// Robot-time limit of the whole mission (each task also has its own time bound).
    pub limit: Duration,
    /// Keep the true trajectory (for pictures).
    pub trajectory: bool,
    /// Keep every MDPgoto expansion (for pictures of candidates and projections).
    pub expansions: bool,
    /// Keep the rendered plan of every task.
    pub plans: bool,
}

impl From<ScenarioError> for MissionError {
    fn from(e: ScenarioError) -> Self {
        MissionError::Scenario(Box::new(e))
    }
}

impl MissionOptions {
    /// Task reports and the execution log only: no trajectory, expansions or plans kept (for
    /// runs nobody draws, such as collecting data).
    pub fn reports_only() -> Self {
        MissionOptions {
            trajectory: false,
            expansions: false,
            plans: false,
            ..MissionOptions::default()
        }
    }
}

impl Default for MissionOptions {
    fn default() -> Self {
        MissionOptions {
            limit: Duration::from_secs(24 * 3600),
            trajectory: true,
            expansions: true,
            plans: true,
        }
    }
}

/// One point of the true trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryPoint {
    pub t: f64,
    pub truth: Pose2,
    pub estimate: Pose2,
    /// The distance ahead (m) of the expansion that chose the running ApproachPoint.
    pub expansion: Option<f64>,
}

/// Everything a mission produced.
pub struct MissionResult {
    pub policy: String,
    pub reports: Vec<TaskReport>,
    pub approaches: Vec<ApproachRecord>,
    pub expansions: Vec<ExpansionRecord>,
    pub trajectory: Vec<TrajectoryPoint>,
    /// The rendered plan of each task, in order.
    pub plans: Vec<String>,
    /// Collisions the robot reported.
    pub collisions: usize,
    /// Simulated seconds of the whole mission.
    pub seconds: f64,
    pub end: RunEnd,
    /// The expansion policy's statistics (projecting policies).
    pub policy_stats: Option<appeal_agent::PolicyStats>,
    /// Ground truth: the injected faults that started (see [`run_mission_with_faults`]).
    pub faults: Vec<appeal_sim::FaultRecord>,
}

impl MissionResult {
    /// Sum of the task times, s.
    pub fn total_seconds(&self) -> f64 {
        self.reports.iter().map(|r| r.seconds).sum()
    }

    /// Tasks that did not end in `done`.
    pub fn failures(&self) -> usize {
        self.reports.iter().filter(|r| !r.outcome.is_done()).count()
    }
}

/// The name of the task from goal `a` to goal `b`.
pub fn task_name(scenario: &Scenario, a: usize, b: usize) -> String {
    format!("{}→{}", scenario.goals[a].name, scenario.goals[b].name)
}

/// Drives the goal sequence `sequence` (indices into the scenario's goals; the robot starts at
/// the first) with `policy` on the simulated robot; `seed` seeds the simulator. `on_task` is
/// called as each task ends.
pub fn run_mission(
    scenario: &Scenario,
    sequence: &[usize],
    policy: Box<dyn ExpansionPolicy>,
    seed: u64,
    options: &MissionOptions,
    on_task: impl FnMut(&TaskReport),
) -> Result<MissionResult, MissionError> {
    run_mission_with_faults(
        scenario,
        sequence,
        policy,
        seed,
        options,
        Vec::new(),
        on_task,
    )
}

/// [`run_mission`] with faults injected into the simulated robot on the schedule `faults`
/// (see [`crate::faults`]).
pub fn run_mission_with_faults(
    scenario: &Scenario,
    sequence: &[usize],
    policy: Box<dyn ExpansionPolicy>,
    seed: u64,
    options: &MissionOptions,
    faults: Vec<appeal_sim::Fault>,
    on_task: impl FnMut(&TaskReport),
) -> Result<MissionResult, MissionError> {
    run_mission_observed(
        scenario,
        sequence,
        policy,
        seed,
        options,
        faults,
        on_task,
        |_, _| {},
    )
}

/// [`run_mission_with_faults`] with an observer of every control step (a recorder); it only
/// looks.
#[allow(clippy::too_many_arguments)]
pub fn run_mission_observed(
    scenario: &Scenario,
    sequence: &[usize],
    policy: Box<dyn ExpansionPolicy>,
    seed: u64,
    options: &MissionOptions,
    faults: Vec<appeal_sim::Fault>,
    on_task: impl FnMut(&TaskReport),
    observer: impl FnMut(&appeal_sim::SimRobot, &StepView<'_>),
) -> Result<MissionResult, MissionError> {
    if sequence.len() < 2 {
        return Err(MissionError::TooShort);
    }
    let start = scenario.start_pose(sequence[0], sequence[1]);
    let mut robot = scenario.robot(start, seed)?;
    robot.set_faults(faults);
    let exec = scenario.executive(start, policy, localizer_seed(seed))?;
    let mut result = drive_mission_observed(
        scenario,
        &mut robot,
        exec,
        sequence,
        options,
        |r: &SimRobot, _| r.true_pose(),
        on_task,
        observer,
    )?;
    result.faults = robot.fault_log().to_vec();
    Ok(result)
}

/// The localizer's seed in a mission whose simulator has `seed`.
pub fn localizer_seed(seed: u64) -> u64 {
    seed ^ 0x6d63_6c00
}

/// Drives the goal sequence with any [`Robot`]: the executive (from
/// [`Scenario::executive`], at the robot's start) gets one navigation task per pair of goals and
/// [`run`] drives them. `truth` says where the robot really is, for the trajectory only (reports
/// and pictures, never decisions): the simulator's ground truth, or for a robot without one the
/// step's pose estimate.
pub fn drive_mission<R: Robot>(
    scenario: &Scenario,
    robot: &mut R,
    exec: Executive,
    sequence: &[usize],
    options: &MissionOptions,
    truth: impl Fn(&R, &StepView<'_>) -> Pose2,
    on_task: impl FnMut(&TaskReport),
) -> Result<MissionResult, MissionError> {
    drive_mission_observed(
        scenario,
        robot,
        exec,
        sequence,
        options,
        truth,
        on_task,
        |_, _| {},
    )
}

/// [`drive_mission`] with an observer of every control step (a recorder); it only looks.
#[allow(clippy::too_many_arguments)]
pub fn drive_mission_observed<R: Robot>(
    scenario: &Scenario,
    robot: &mut R,
    mut exec: Executive,
    sequence: &[usize],
    options: &MissionOptions,
    truth: impl Fn(&R, &StepView<'_>) -> Pose2,
    mut on_task: impl FnMut(&TaskReport),
    mut observer: impl FnMut(&R, &StepView<'_>),
) -> Result<MissionResult, MissionError> {
    if sequence.len() < 2 {
        return Err(MissionError::TooShort);
    }
    let policy_name = exec.expansion_policy().name();
    for (i, w) in sequence.windows(2).enumerate() {
        exec.push(NavigationTask {
            id: i as u64,
            name: task_name(scenario, w[0], w[1]),
            goal: scenario.goals[w[1]].position(),
        });
    }
    let mut result = MissionResult {
        policy: policy_name,
        reports: Vec::new(),
        approaches: Vec::new(),
        expansions: Vec::new(),
        trajectory: Vec::new(),
        plans: Vec::new(),
        collisions: 0,
        seconds: 0.0,
        end: RunEnd::Idle,
        policy_stats: None,
        faults: Vec::new(),
    };
    let mut expansion = None;
    let mut last_t = 0.0;
    let end = run(robot, &mut exec, options.limit, |r, step| {
        observer(r, step);
        let obs = step.observation;
        last_t = obs.stamp.as_secs_f64();
        result.collisions += obs
            .events
            .iter()
            .filter(|e| **e == RobotEvent::Collision)
            .count();
        for e in step.events {
            match e {
                ExecEvent::Expanded(x) => {
                    expansion = Some(x.chosen.distance);
                    if options.expansions {
                        result.expansions.push((**x).clone());
                    }
                }
                ExecEvent::ApproachFinished(a) => result.approaches.push((**a).clone()),
                ExecEvent::TaskFinished(t) => {
                    on_task(t);
                    result.reports.push((**t).clone());
                    expansion = None;
                }
                ExecEvent::PlanFinished(p) if options.plans => {
                    result
                        .plans
                        .push(p.render_with(appeal_htn::RenderOptions { flatten_tail: true }));
                }
                _ => {}
            }
        }
        if options.trajectory {
            result.trajectory.push(TrajectoryPoint {
                t: last_t,
                truth: truth(r, step),
                estimate: step.estimate,
                expansion,
            });
        }
        Flow::Continue
    })
    .map_err(|e| MissionError::Drive(Box::new(e)))?;
    result.end = end;
    result.seconds = last_t;
    result.policy_stats = exec.expansion_policy().stats();
    Ok(result)
}
