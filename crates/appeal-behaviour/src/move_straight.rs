//! MoveForward(d) / MoveBackward(d): drive d metres straight (APPEAL, Section 3).
//!
//! The robot holds the heading it started with, accelerates and brakes within its limits, and
//! stops for obstacles in its way: ahead it sees them with the laser and the map, behind in the
//! map and in what the execution layer saw before (a Pioneer's laser looks forward). A way that stays shut for `blocked_wait` fails the
//! task with `Blocked`. The paper's recovery expansion of ApproachPoint starts with
//! MoveBackward(30 cm), typically pressed against an obstacle, so leaving the safety margin is
//! allowed as long as the robot does not get closer.

use crate::context::BehaviourContext;
use crate::scan_points::ScanObstacles;
use crate::task::{ElementaryTask, Perception, TaskStatus, Watchdog, current_velocity, step_dt};
use appeal_core::{Failure, Pose2, Twist, Vec2, normalize_angle};
use std::time::Duration;

/// Free distance below which the robot counts as stopped by an obstacle (m).
const STOPPED: f64 = 0.02;
/// Gain and cap of the heading hold (1/s, rad/s).
const HOLD_GAIN: f64 = 2.0;
const HOLD_MAX: f64 = 0.3;

/// The shared state machine of the two straight moves; `sign` is +1 forward, −1 backward.
#[derive(Clone, Debug)]
struct Straight {
    distance: f64,
    sign: f64,
    start: Option<Pose2>,
    obstacles: ScanObstacles,
    /// Obstacles known from before (map frame): see [`MoveBackward::known_obstacles`].
    known: Vec<Vec2>,
    watchdog: Option<Watchdog>,
    blocked_since: Option<Duration>,
    last: Option<Duration>,
    finished: Option<TaskStatus>,
    /// The command of the last tick (see [`current_velocity`]).
    commanded: Option<Twist>,
}

impl Straight {
    fn new(distance: f64, sign: f64) -> Self {
        Straight {
            distance: distance.abs(),
            sign,
            start: None,
            obstacles: ScanObstacles::new(),
            known: Vec::new(),
            watchdog: None,
            blocked_since: None,
            last: None,
            finished: None,
            commanded: None,
        }
    }

    fn finish(&mut self, s: TaskStatus) -> TaskStatus {
        self.finished = Some(s);
        s
    }

    /// Free distance (m) along the direction of travel, up to `look`.
    fn free_distance(&mut self, ctx: &BehaviourContext, p: &Perception<'_>, look: f64) -> f64 {
        let map = ctx.clearance();
        let a = map.to_grid(p.pose.position());
        let dir = p.pose.heading() * self.sign;
        let b = map.to_grid(p.pose.position() + dir * look);
        let dwa = &ctx.config().dwa;
        let thr = dwa.contact_threshold(map.at_grid(a));
        let mut free = map.segment_contact(a, b, thr, 0.01).unwrap_or(look);
        self.obstacles
            .update(ctx, p.pose, p.scan, look + dwa.clear_radius());
        for q in self.obstacles.points() {
            let (x, y) = (q.x * self.sign, q.y);
            let thr = dwa.contact_threshold(q.range);
            if x > 0.0 && y.abs() < thr {
                free = free.min((x - (thr * thr - y * y).sqrt()).max(0.0));
            }
        }
        for &w in &self.known {
            let q = p.pose.inverse_transform_point(w);
            let (x, y) = (q.x * self.sign, q.y);
            let thr = dwa.contact_threshold(q.norm());
            if x > 0.0 && y.abs() < thr {
                free = free.min((x - (thr * thr - y * y).sqrt()).max(0.0));
            }
        }
        free
    }

    fn tick(&mut self, ctx: &BehaviourContext, p: &Perception<'_>, speed: f64) -> TaskStatus {
        if let Some(s) = self.finished {
            return s;
        }
        // A bump at the first tick happened under the task before this one.
        if p.collided() && self.start.is_some() {
            return self.finish(TaskStatus::Failed(Failure::Collision));
        }
        let cfg = ctx.config();
        let start = *self.start.get_or_insert(p.pose);
        let travelled = (p.pose.position() - start.position()).dot(start.heading()) * self.sign;
        let remaining = self.distance - travelled;
        if remaining <= cfg.tasks.move_tolerance {
            return self.finish(TaskStatus::Done);
        }
        let t = &cfg.tasks;
        let bound = t.timeout_base + t.timeout_factor * self.distance / speed;
        if self.watchdog.is_none() {
            self.watchdog = Some(Watchdog::new(bound, t.stuck_time, t.progress_distance));
        }
        let dt = step_dt(self.last, p.stamp, cfg.dwa.control_period);
        self.last = Some(p.stamp);

        let a = cfg.dwa.acc_speed;
        let lat = cfg.dwa.control_period;
        let stop_from = |d: f64| -a * lat + ((a * lat).powi(2) + 2.0 * a * d.max(0.0)).sqrt();
        let look = remaining + speed * speed / (2.0 * a) + 0.2;
        let free = self.free_distance(ctx, p, look);
        let watchdog = self.watchdog.as_mut().expect("created above");
        if free <= STOPPED {
            let since = *self.blocked_since.get_or_insert(p.stamp);
            watchdog.hold(p.stamp);
            if p.stamp.saturating_sub(since).as_secs_f64() >= t.blocked_wait {
                return self.finish(TaskStatus::Failed(Failure::Blocked));
            }
        } else {
            self.blocked_since = None;
            if let Some(f) = watchdog.check(p.stamp, remaining) {
                return self.finish(TaskStatus::Failed(f));
            }
        }
        let v_now = current_velocity(&cfg.dwa, p.velocity, self.commanded).v * self.sign;
        let v_goal = speed
            .min(stop_from(remaining))
            .min(stop_from(free - STOPPED));
        let v = v_goal.clamp(v_now - a * dt, v_now + a * dt).max(0.0);
        let hold = normalize_angle(start.theta - p.pose.theta);
        let w = (HOLD_GAIN * hold).clamp(-HOLD_MAX, HOLD_MAX);
        let command = Twist::new(v * self.sign, w);
        self.commanded = Some(command);
        TaskStatus::Running(command)
    }
}

/// The elementary task MoveForward(d).
#[derive(Clone, Debug)]
pub struct MoveForward(Straight);

impl MoveForward {
    /// Drive `distance` metres straight ahead.
    pub fn new(distance: f64) -> Self {
        MoveForward(Straight::new(distance, 1.0))
    }
}

impl ElementaryTask for MoveForward {
    fn tick(&mut self, ctx: &BehaviourContext, p: &Perception<'_>) -> TaskStatus {
        let speed = ctx
            .config()
            .tasks
            .forward_speed
            .min(ctx.config().dwa.max_speed);
        self.0.tick(ctx, p, speed)
    }
    fn name(&self) -> &'static str {
        "MoveForward"
    }
}

/// The elementary task MoveBackward(d).
#[derive(Clone, Debug)]
pub struct MoveBackward(Straight);

impl MoveBackward {
    /// Drive `distance` metres straight back.
    pub fn new(distance: f64) -> Self {
        MoveBackward(Straight::new(distance, -1.0))
    }

    /// Obstacles known from before (map frame) that the map lacks: the laser looks forward, so
    /// backing up the robot would otherwise see only the map behind it — not a box it passed a
    /// moment ago. It stops for them as for the map.
    pub fn known_obstacles(mut self, points: Vec<Vec2>) -> Self {
        self.0.known = points;
        self
    }
}

impl ElementaryTask for MoveBackward {
    fn tick(&mut self, ctx: &BehaviourContext, p: &Perception<'_>) -> TaskStatus {
        let speed = ctx
            .config()
            .tasks
            .backward_speed
            .min(ctx.config().dwa.max_speed);
        self.0.tick(ctx, p, speed)
    }
    fn name(&self) -> &'static str {
        "MoveBackward"
    }
}
