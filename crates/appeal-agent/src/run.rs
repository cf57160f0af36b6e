//! The one control loop: observe → tick the executive → command → advance.
//!
//! [`step`] is the one place where the executive meets a [`Robot`]; [`run`] repeats it until the
//! executive is idle. `run`, `collect`, `experiment` and `stress` go through [`run`] (by way of the
//! lab's `run_mission`); the web's simulation thread, which paces itself against the wall clock
//! and takes requests between steps, calls [`step`] itself. A real robot only has to implement
//! [`Robot`] to be driven by all of them.

use crate::executive::{ExecEvent, Executive};
use appeal_core::{Observation, Robot, Twist};
use std::time::Duration;

/// What one control step did, handed to the caller's observer.
pub struct StepView<'a> {
    pub observation: &'a Observation,
    pub command: Twist,
    /// The execution layer's pose estimate after the tick.
    pub estimate: appeal_core::Pose2,
    pub events: &'a [ExecEvent],
}

/// Why [`run`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    /// Every queued task has ended.
    Idle,
    /// The robot-time limit was reached first.
    TimeLimit,
    /// The observer asked to stop.
    Stopped,
}

/// Whether the observer wants the loop to go on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// The control period of the executive's configuration: how much robot time one [`step`] covers.
pub fn control_period(exec: &Executive) -> Duration {
    Duration::from_secs_f64(exec.world().config().control_period)
}

/// One control step on an observation just taken: the executive ticks (its events land in
/// `events`, cleared first) and its command goes to the robot. The caller then lets
/// [`control_period`] of robot time pass with [`Robot::advance`].
pub fn step<R: Robot>(
    robot: &mut R,
    exec: &mut Executive,
    obs: &Observation,
    events: &mut Vec<ExecEvent>,
) -> Result<Twist, R::Error> {
    events.clear();
    let command = exec.tick(obs, events);
    robot.command(command)?;
    Ok(command)
}

/// Runs the executive against a robot until it is idle, `limit` of robot time has passed since
/// the call, or the observer says stop. The observer sees the robot (for ground truth in
/// simulation, never used for decisions) and each step.
pub fn run<R: Robot>(
    robot: &mut R,
    exec: &mut Executive,
    limit: Duration,
    mut observer: impl FnMut(&R, &StepView<'_>) -> Flow,
) -> Result<RunEnd, R::Error> {
    let dt = control_period(exec);
    let mut events = Vec::new();
    let mut deadline = None;
    loop {
        let obs = robot.observe()?;
        let end = *deadline.get_or_insert(obs.stamp + limit);
        if obs.stamp >= end {
            robot.command(Twist::STOP)?;
            return Ok(RunEnd::TimeLimit);
        }
        let command = step(robot, exec, &obs, &mut events)?;
        let view = StepView {
            observation: &obs,
            command,
            estimate: exec.pose(),
            events: &events,
        };
        if observer(robot, &view) == Flow::Stop {
            robot.command(Twist::STOP)?;
            return Ok(RunEnd::Stopped);
        }
        if exec.is_idle() {
            robot.command(Twist::STOP)?;
            return Ok(RunEnd::Idle);
        }
        robot.advance(dt)?;
    }
}
