//! TurnTo(x, y): rotate on the spot until heading towards a point (APPEAL, Section 3).
//!
//! The turn rate follows a braking profile — never faster than the rate from which the robot can
//! still stop at the goal heading with its angular deceleration, never changing by more than that
//! acceleration allows per period — so the turn takes the time a real robot's turn takes.

use crate::context::BehaviourContext;
use crate::task::{ElementaryTask, Perception, TaskStatus, Watchdog, current_velocity, step_dt};
use appeal_core::{Failure, Twist, Vec2};
use std::time::Duration;

/// The elementary task TurnTo.
#[derive(Clone, Debug)]
pub struct TurnTo {
    point: Vec2,
    tolerance: Option<f64>,
    watchdog: Option<Watchdog>,
    last: Option<Duration>,
    finished: Option<TaskStatus>,
    /// The command of the last tick (see [`current_velocity`]).
    commanded: Option<Twist>,
}

/// For the watchdog, an angle counts like this many metres per radian: 0.1 m of progress
/// (the default) is then about 6° of turn.
const METRES_PER_RADIAN: f64 = 1.0;

impl TurnTo {
    /// Turn until facing `point` (map frame) within the configured tolerance.
    pub fn new(point: Vec2) -> Self {
        TurnTo {
            point,
            tolerance: None,
            watchdog: None,
            last: None,
            finished: None,
            commanded: None,
        }
    }

    /// Turn until facing `point` within `tolerance` radians.
    pub fn with_tolerance(point: Vec2, tolerance: f64) -> Self {
        TurnTo {
            tolerance: Some(tolerance.abs()),
            ..Self::new(point)
        }
    }

    pub fn point(&self) -> Vec2 {
        self.point
    }

    fn finish(&mut self, s: TaskStatus) -> TaskStatus {
        self.finished = Some(s);
        s
    }
}

impl ElementaryTask for TurnTo {
    fn tick(&mut self, ctx: &BehaviourContext, p: &Perception<'_>) -> TaskStatus {
        if let Some(s) = self.finished {
            return s;
        }
        // A bump at the first tick happened under the task before this one.
        if p.collided() && self.watchdog.is_some() {
            return self.finish(TaskStatus::Failed(Failure::Collision));
        }
        let cfg = ctx.config();
        let err = p.pose.bearing_to(self.point);
        let tol = self.tolerance.unwrap_or(cfg.tasks.turn_tolerance);
        if err.abs() <= tol || p.pose.position().distance(self.point) < 1e-9 {
            return self.finish(TaskStatus::Done);
        }
        let t = &cfg.tasks;
        let (a, w_max) = (cfg.dwa.acc_turn, cfg.dwa.max_turn_rate);
        let watchdog = self.watchdog.get_or_insert_with(|| {
            Watchdog::new(
                t.timeout_base + t.timeout_factor * err.abs() / w_max,
                t.stuck_time,
                t.progress_distance,
            )
        });
        if let Some(f) = watchdog.check(p.stamp, err.abs() * METRES_PER_RADIAN) {
            return self.finish(TaskStatus::Failed(f));
        }
        let dt = step_dt(self.last, p.stamp, cfg.dwa.control_period);
        self.last = Some(p.stamp);
        let w_now = current_velocity(&cfg.dwa, p.velocity, self.commanded).omega;
        // Brake in time for the goal heading, allowing for one period of latency.
        let left = (err.abs() - w_now.abs() * cfg.dwa.control_period).max(0.0);
        let w_goal = err.signum() * w_max.min((2.0 * a * left).sqrt());
        let w = w_goal.clamp(w_now - a * dt, w_now + a * dt);
        let command = Twist::new(0.0, w);
        self.commanded = Some(command);
        TaskStatus::Running(command)
    }

    fn name(&self) -> &'static str {
        "TurnTo"
    }
}
