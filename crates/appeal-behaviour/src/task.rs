//! The elementary tasks' common protocol.
//!
//! APPEAL's execution layer decomposes navigation plans into elementary tasks — SetTarget,
//! TurnTo, MoveForward, MoveBackward (Section 3) — and runs one at a time. Each is a small state
//! machine: the execution layer calls [`ElementaryTask::tick`] once per control period with what
//! the robot perceives, sends the returned velocity to the robot while the task is
//! [`TaskStatus::Running`], and on [`TaskStatus::Done`] or [`TaskStatus::Failed`] moves on (to the
//! next task, or to an alternative expansion). A task never sees the robot itself, only a
//! [`Perception`], so tasks run unchanged on the simulator and on a real robot.

use appeal_core::{Failure, LaserScan, Observation, Pose2, RobotEvent, Twist};
use std::time::Duration;

use crate::config::DwaConfig;
use crate::context::BehaviourContext;

/// What the behaviour layer knows at one control step.
#[derive(Clone, Copy, Debug)]
pub struct Perception<'a> {
    /// Robot time.
    pub stamp: Duration,
    /// The robot's pose in the map frame: the execution layer's estimate (not ground truth).
    pub pose: Pose2,
    /// The measured velocity.
    pub velocity: Twist,
    /// The latest scan, in the robot frame.
    pub scan: &'a LaserScan,
    /// Events since the previous step. A collision fails the running task — unless it is reported
    /// at the task's first tick: then it happened before the task commanded anything (and failed
    /// the task before it), so the next alternative is not failed by the same bump.
    pub events: &'a [RobotEvent],
}

impl<'a> Perception<'a> {
    /// A perception from an observation and a map-frame pose estimate for it.
    pub fn new(obs: &'a Observation, pose: Pose2) -> Self {
        Perception {
            stamp: obs.stamp,
            pose,
            velocity: obs.velocity,
            scan: &obs.scan,
            events: &obs.events,
        }
    }

    /// Whether the robot reported a collision since the previous step.
    pub fn collided(&self) -> bool {
        self.events.contains(&RobotEvent::Collision)
    }
}

/// The robot's velocity at the instant of an observation, from the encoders' `measured` velocity
/// and the velocity `commanded` for the period it covers (`None`: not known, e.g. at a task's
/// first tick; then the measurement as it is).
///
/// Odometry reports the mean velocity over the period since the last reading (a Pioneer's
/// encoder counts per cycle; a ROS `odom` twist likewise): the velocity of half a period ago. A
/// controller that takes that for the velocity now lags the robot by half a period. In the
/// dynamic window (reachable velocities around the lagged one) the lag made the commands swing:
/// accelerating, the window sat too low, braking too high; on the way into the one passable gap
/// beside a box the robot came out on a different line, saw the box from where the other gap
/// looked open, turned back and forth between the two and ended Stuck
/// (`tests/reliability.rs::takes_the_one_passable_gap_beside_a_box`). The motor controller ramps
/// towards the command at the accelerations, so the velocity now is the mean moved towards the
/// command by half a period's acceleration, never past it: exact for a linear ramp, and still
/// the encoders' noisy image, not the truth.
pub fn current_velocity(c: &DwaConfig, measured: Twist, commanded: Option<Twist>) -> Twist {
    let Some(cmd) = commanded else {
        return measured;
    };
    let half = 0.5 * c.control_period;
    let towards = |x: f64, target: f64, step: f64| x + (target - x).clamp(-step, step);
    Twist::new(
        towards(measured.v, cmd.v, c.acc_speed * half),
        towards(measured.omega, cmd.omega, c.acc_turn * half),
    )
}

/// The answer of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskStatus {
    /// Still working: command this velocity until the next tick.
    Running(Twist),
    /// Finished. The task no longer commands anything; the robot keeps its last command until
    /// the caller sends another (the next task's first, or a stop).
    Done,
    /// Gave up, for this reason.
    Failed(Failure),
}

/// An elementary task of the behaviour layer.
///
/// # Protocol
/// Call `tick` once per control period with strictly increasing stamps. The first tick starts
/// the task (its clocks start at that stamp). After `Done` or `Failed`, further ticks return the
/// same status.
pub trait ElementaryTask {
    /// One control step.
    fn tick(&mut self, ctx: &BehaviourContext, p: &Perception<'_>) -> TaskStatus;

    /// The task's name as in the paper (`SetTarget`, `TurnTo`, …).
    fn name(&self) -> &'static str;
}

impl<T: ElementaryTask + ?Sized> ElementaryTask for Box<T> {
    fn tick(&mut self, ctx: &BehaviourContext, p: &Perception<'_>) -> TaskStatus {
        (**self).tick(ctx, p)
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}

/// Stuck and timeout monitoring in robot time, shared by the tasks.
///
/// Progress is a quantity that should fall (distance or angle to go). The task is `Stuck` when it
/// has not fallen by `progress` below its best value for `stuck_time`, and `Timeout` when the
/// whole task took longer than its bound.
#[derive(Clone, Debug)]
pub(crate) struct Watchdog {
    started: Option<Duration>,
    bound: f64,
    stuck_time: f64,
    progress: f64,
    best: f64,
    best_at: Duration,
}

impl Watchdog {
    pub(crate) fn new(bound: f64, stuck_time: f64, progress: f64) -> Self {
        Watchdog {
            started: None,
            bound,
            stuck_time,
            progress,
            best: f64::INFINITY,
            best_at: Duration::ZERO,
        }
    }

    /// Seconds since the task started (0 on the first call, which starts it).
    pub(crate) fn elapsed(&mut self, stamp: Duration) -> f64 {
        let start = *self.started.get_or_insert(stamp);
        stamp.saturating_sub(start).as_secs_f64()
    }

    pub(crate) fn check(&mut self, stamp: Duration, to_go: f64) -> Option<Failure> {
        let elapsed = self.elapsed(stamp);
        if to_go < self.best - self.progress || self.best.is_infinite() {
            self.best = to_go;
            self.best_at = stamp;
        }
        if elapsed > self.bound {
            return Some(Failure::Timeout);
        }
        if stamp.saturating_sub(self.best_at).as_secs_f64() > self.stuck_time {
            return Some(Failure::Stuck);
        }
        None
    }

    /// Restarts the stuck clock (e.g. while waiting in front of a shut way, which is not being stuck).
    pub(crate) fn hold(&mut self, stamp: Duration) {
        self.best_at = stamp;
    }
}

/// Seconds between two stamps, or the control period for the first tick.
pub(crate) fn step_dt(last: Option<Duration>, now: Duration, default: f64) -> f64 {
    match last {
        Some(l) if now > l => (now - l).as_secs_f64(),
        _ => default,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn current_velocity_is_the_end_of_the_ramp_the_mean_was_measured_on() {
        let c = DwaConfig::default();
        let (a, t) = (c.acc_speed, c.control_period);
        // Ramping from 0.2 towards 0.6 all period: the mean is 0.2 + a·T/2, the end 0.2 + a·T.
        let mean = Twist::new(0.2 + a * t / 2.0, 0.0);
        let now = current_velocity(&c, mean, Some(Twist::new(0.6, 0.0)));
        assert!((now.v - (0.2 + a * t)).abs() < 1e-12, "{now:?}");
        // The command reached within the period: the velocity now is the command, not beyond.
        let now = current_velocity(&c, Twist::new(0.29, -0.1), Some(Twist::new(0.3, -0.1)));
        assert_eq!(now, Twist::new(0.3, -0.1));
        // Braking, and turning: towards the command by half a period's acceleration.
        let now = current_velocity(&c, Twist::new(0.5, 1.0), Some(Twist::STOP));
        assert!((now.v - (0.5 - a * t / 2.0)).abs() < 1e-12, "{now:?}");
        assert!(
            (now.omega - (1.0 - c.acc_turn * t / 2.0)).abs() < 1e-12,
            "{now:?}"
        );
        // No command known: the measurement as it is.
        assert_eq!(current_velocity(&c, mean, None), mean);
    }

    #[test]
    fn watchdog_reports_stuck_then_timeout() {
        let s = |t: f64| Duration::from_secs_f64(t);
        let mut w = Watchdog::new(30.0, 5.0, 0.1);
        assert_eq!(w.check(s(0.0), 3.0), None);
        assert_eq!(w.check(s(4.0), 2.0), None);
        // Tiny improvements do not count as progress.
        assert_eq!(w.check(s(8.0), 1.95), None);
        assert_eq!(w.check(s(9.5), 1.95), Some(Failure::Stuck));
        let mut w = Watchdog::new(3.0, 5.0, 0.1);
        w.check(s(10.0), 3.0);
        assert_eq!(w.check(s(12.0), 2.0), None);
        assert_eq!(w.check(s(13.5), 1.0), Some(Failure::Timeout));
    }
}
