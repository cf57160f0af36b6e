//! SetTarget(x, y, d): approach a target point up to precision d (APPEAL, Section 3).
//!
//! The dynamic window drives; local planning supplies an intermediate heading point when the
//! straight line to the target is not clear; the speed is limited so the robot could stop within
//! the remaining distance to the target, since it does not know what comes after it. That limit
//! is what makes the choice of target points matter to the execution layer: a near target keeps
//! the robot slow, and a target reached within a coarse precision `d` is passed at
//! about √(2·a·d).

use crate::context::BehaviourContext;
use crate::dwa::{DwaDecision, DynamicWindow};
use crate::local_plan::{LocalPlan, LocalPlanner};
use crate::task::{ElementaryTask, Perception, TaskStatus, Watchdog, current_velocity};
use appeal_core::{Failure, LaserScan, Twist, Vec2};
use std::collections::VecDeque;
use std::time::Duration;

/// The elementary task SetTarget.
#[derive(Clone, Debug)]
pub struct SetTarget {
    target: Vec2,
    precision: f64,
    dwa: DynamicWindow,
    planner: LocalPlanner,
    plan: Option<LocalPlan>,
    planned_at: Option<Duration>,
    /// Whether the plan steers now (the line to the target was not clear this tick).
    planning: bool,
    watchdog: Option<Watchdog>,
    blocked_since: Option<Duration>,
    finished: Option<TaskStatus>,
    heading_point: Vec2,
    decision: Option<DwaDecision>,
    /// Recently seen new scan points (map frame) with their stamps, for local planning.
    memory: VecDeque<(Duration, Vec2)>,
    memory_points: Vec<Vec2>,
    /// Points local planning keeps clear of as if seen (map frame); see [`SetTarget::keep_out`].
    keep_out: Vec<Vec2>,
    /// Set while the robot backs out of an obstacle's margin (see [`Escape`]).
    escape: Option<Escape>,
    /// The command of the last tick: what the robot drove under since (see [`current_velocity`]).
    commanded: Option<Twist>,
}

/// Getting out of an obstacle's margin.
///
/// The dynamic window lets a robot that is inside the margin move only away from the obstacle.
/// When the heading point lies along or towards the obstacle, every velocity that moves is then
/// inadmissible and every turn scores worse than facing the heading point: the robot stands
/// still, facing it, until the watchdog calls it stuck. (Typical: pressed against a door jamb
/// with the target through the door.) So when nothing that moves is admissible inside the margin,
/// SetTarget heads for the direction that gains the most clearance instead — the dynamic window
/// turns the robot on the spot and drives it out — until it is clear of the margin again.
#[derive(Clone, Copy, Debug)]
struct Escape {
    /// The heading point: a metre out in the escape direction.
    point: Vec2,
    from: Vec2,
    since: Duration,
}

/// A plan that cannot reach the target and ends this close to the robot (m) leads nowhere.
const SHUT_SLACK: f64 = 0.3;

/// Once the straight line was found blocked, it must keep this much more than the clear radius
/// (m) before local planning is switched off again: a line that grazes a door jamb comes and goes
/// as the robot moves, and switching between it and the local path at every tick leaves the
/// robot dithering in front of the door.
const SIGHT_HYSTERESIS: f64 = 0.1;

/// Spacing (m) of the points along the local path tried as heading points.
const SIGHT_STEP: f64 = 0.1;

/// The heading point lies at least this far (m) along the local path, in sight or not. The
/// dynamic window judges headings from where each velocity would stop; with the heading point
/// nearer than that, every velocity that moves overshoots it and turning on the spot wins: the
/// robot stood still at the end of a box, 0.3 m from its corner, with the path bending round it
/// (no chord of it in sight) until the watchdog called it stuck. Admissibility still keeps it off
/// the corner.
const MIN_HEADING_DISTANCE: f64 = 0.3;

/// Clearance above the clear radius (m) that ends an escape (the dynamic window's own band).
const ESCAPE_BAND: f64 = 0.02;
/// An escape ends after this long (s) or this far (m), whichever comes first.
const ESCAPE_TIME: f64 = 3.0;
const ESCAPE_DISTANCE: f64 = 0.5;
/// Top speed while escaping (m/s): it is a manoeuvre close to an obstacle.
const ESCAPE_SPEED: f64 = 0.3;
/// Directions tried for an escape.
const ESCAPE_DIRECTIONS: usize = 16;

/// At most this many remembered points.
const MEMORY_CAP: usize = 2048;

/// A remembered point is seen through when the beam towards it reaches this much farther (m):
/// more than the laser's noise and a beam grazing the obstacle's edge.
const SEE_THROUGH: f64 = 0.15;

/// At most this many beams either side are looked at for hits near a remembered point.
const MAX_NEAR_BEAMS: usize = 12;

/// A new local plan replaces the route being followed only when that route is now shut or costs
/// this much more (m, as the planner counts cost) than the new one. Two ways round a box often
/// cost about the same; a gap at the edge of passability is open on one placement of the local
/// grid (it moves with the robot) and shut on the next, or looks open until the robot sees the
/// box's far side; replanned from scratch each second, the robot turned from one gap to the
/// other and back until it was Stuck (`tests/reliability.rs::takes_the_one_passable_gap_beside_a_box`).
const ROUTE_HYSTERESIS: f64 = 0.5;

/// Below this remaining distance (m) local planning is not worth it: the target is reached or
/// lies in an obstacle's margin.
const MIN_PLAN_DISTANCE: f64 = 0.05;

impl SetTarget {
    /// Approach `target` (map frame) until within `precision` metres of it.
    pub fn new(target: Vec2, precision: f64) -> Self {
        SetTarget {
            target,
            precision: precision.max(0.0),
            dwa: DynamicWindow::new(),
            planner: LocalPlanner::new(),
            plan: None,
            planned_at: None,
            planning: false,
            watchdog: None,
            blocked_since: None,
            finished: None,
            heading_point: target,
            decision: None,
            memory: VecDeque::new(),
            memory_points: Vec::new(),
            keep_out: Vec::new(),
            escape: None,
            commanded: None,
        }
    }

    /// Local planning (and the test whether the straight line is clear) treats `points` (map
    /// frame) as obstacles it has seen. For what the execution layer knows the robot cannot pass:
    /// a gap it failed in and shut in its own plan. Local planning would otherwise lead straight
    /// back into it, since the scan shows the gap open. The dynamic window does not see them: they
    /// steer, they do not stop the robot.
    pub fn keep_out(mut self, points: Vec<Vec2>) -> Self {
        self.keep_out = points;
        self
    }

    pub fn target(&self) -> Vec2 {
        self.target
    }

    pub fn precision(&self) -> f64 {
        self.precision
    }

    /// The point the dynamic window headed for in the last tick: the target, or a point on the
    /// local path.
    pub fn heading_point(&self) -> Vec2 {
        self.heading_point
    }

    /// The local path in use, if the straight line to the target was not clear.
    pub fn local_plan(&self) -> Option<&LocalPlan> {
        self.plan.as_ref().filter(|_| self.planning)
    }

    /// The dynamic window's last decision.
    pub fn last_decision(&self) -> Option<DwaDecision> {
        self.decision
    }

    /// The speed (m/s) from which the robot can still stop within `remaining` metres, given one
    /// control period of latency: the root of `v·Δt + v²/2a = remaining`.
    pub fn speed_limit(ctx: &BehaviourContext, remaining: f64) -> f64 {
        let c = &ctx.config().dwa;
        let (a, t) = (c.acc_speed, c.control_period);
        -a * t + ((a * t).powi(2) + 2.0 * a * remaining.max(0.0)).sqrt()
    }

    fn finish(&mut self, s: TaskStatus) -> TaskStatus {
        self.finished = Some(s);
        s
    }

    /// Adds the current new points to the memory and forgets those older than `keep` seconds.
    fn remember(&mut self, p: &Perception<'_>, keep: f64) {
        while let Some(&(at, _)) = self.memory.front() {
            if p.stamp.saturating_sub(at).as_secs_f64() > keep || self.memory.len() >= MEMORY_CAP {
                self.memory.pop_front();
            } else {
                break;
            }
        }
        // A remembered point the scan now sees through, with nothing seen near it, is gone: a
        // person walked on. (Kept, a person walking ahead along a corridor left a wall of
        // remembered points behind them, and the robot stopped behind it.) Points out of the
        // laser's view stay (a box beside the robot), and so do points beside what the scan
        // hits now: a beam grazing past a box's corner does not make the gap beside it wider.
        let scan = p.scan;
        if !scan.ranges.is_empty() && scan.angle_increment > 0.0 {
            self.memory
                .retain(|&(_, w)| !seen_through(scan, p.pose.inverse_transform_point(w)));
        }
        for q in self.dwa.obstacles().points() {
            if self.memory.len() >= MEMORY_CAP {
                break;
            }
            self.memory
                .push_back((p.stamp, p.pose.transform_point(Vec2::new(q.x, q.y))));
        }
    }

    /// Whether the straight line from the robot to the target keeps the clear radius plus `extra`
    /// from the map and from the remembered new scan points (the current ones among them: a box
    /// the laser no longer sees because the robot turned away from it is still there).
    fn line_of_sight(&self, ctx: &BehaviourContext, p: &Perception<'_>, extra: f64) -> bool {
        let map = ctx.clearance();
        let dwa = &ctx.config().dwa;
        let a = map.to_grid(p.pose.position());
        let b = map.to_grid(self.target);
        let thr = dwa.contact_threshold(map.at_grid(a)) + extra;
        if map.segment_contact(a, b, thr, 0.02).is_some() {
            return false;
        }
        let pos = p.pose.position();
        let t = self.target - pos;
        let len2 = t.norm_squared().max(1e-12);
        let memory = self.memory.iter().map(|&(_, w)| w);
        memory.chain(self.keep_out.iter().copied()).all(|w| {
            let q = w - pos;
            let along = (q.dot(t) / len2).clamp(0.0, 1.0);
            let d2 = (q - t * along).norm_squared();
            let thr = dwa.contact_threshold(q.norm()) + extra;
            d2 >= thr * thr
        })
    }

    /// Whether the local plan, within the dynamic window's reach of the robot, passes closer to a
    /// map obstacle than the clear radius: a passage the robot fits through only with the floor
    /// radius (see [`DynamicWindow::narrow_ahead`]).
    fn narrow_ahead(&self, ctx: &BehaviourContext, pos: Vec2) -> bool {
        let Some(plan) = &self.plan else {
            return false;
        };
        let c = &ctx.config().dwa;
        let reach = c.horizon + c.clear_radius();
        let map = ctx.clearance();
        plan.path
            .iter()
            .filter(|q| q.distance(pos) <= reach)
            .any(|&q| map.at(q) < c.clear_radius())
    }

    /// Distance (m) from `at` to the nearest obstacle: the map's clearance or a remembered new
    /// scan point, whichever is nearer.
    fn clearance_at(&self, ctx: &BehaviourContext, at: Vec2) -> f64 {
        let mut c = ctx.clearance().at(at);
        for &(_, w) in &self.memory {
            c = c.min(w.distance(at));
        }
        c
    }

    /// The heading point of an escape: a metre out in the direction nearest `towards` among those
    /// whose point 0.3 m out is `clear`; when none is, the one whose point has the most clearance.
    fn escape_point(&self, ctx: &BehaviourContext, pos: Vec2, towards: Vec2, clear: f64) -> Vec2 {
        let want = (towards - pos).angle();
        let mut best = (f64::NEG_INFINITY, Vec2::ZERO);
        for k in 0..ESCAPE_DIRECTIONS {
            let theta = k as f64 * std::f64::consts::TAU / ESCAPE_DIRECTIONS as f64;
            let u = Vec2::from_angle(theta);
            let c = self.clearance_at(ctx, pos + u * 0.3);
            let align = (theta - want).cos();
            // Clear directions beat all others (align ∈ [−1, 1]); among the rest, clearance counts.
            let score = if c >= clear {
                10.0 + align
            } else {
                c + 0.01 * align
            };
            if score > best.0 {
                best = (score, u);
            }
        }
        pos + best.1
    }

    /// `limit`, lowered while a local path is followed: slow down to turn onto it. An arc at speed
    /// towards a point far to the side sweeps wide, and in a doorway the dynamic window then
    /// prefers the clearance of going straight on to turning in; slowed down, it turns (on the
    /// spot if need be) and goes. On a straight line to the target there is nothing to turn
    /// round, and the limit stays as it is.
    fn turn_limit(
        &self,
        ctx: &BehaviourContext,
        p: &Perception<'_>,
        heading_point: Vec2,
        limit: f64,
    ) -> f64 {
        if self.local_plan().is_none() && self.escape.is_none() {
            return limit;
        }
        let bearing = p.pose.bearing_to(heading_point);
        limit.min(ctx.config().dwa.max_speed * bearing.cos().max(0.0))
    }
}

/// Whether the scan sees through the robot-frame point `q` — the beam towards it reaches
/// `SEE_THROUGH` farther — and hits nothing within `SEE_THROUGH` of it.
fn seen_through(scan: &LaserScan, q: Vec2) -> bool {
    let n = scan.ranges.len();
    let r = q.norm();
    if r >= scan.range_max || r < 1e-6 {
        return false;
    }
    let i = ((q.y.atan2(q.x) - scan.angle_min) / scan.angle_increment).round();
    if !(0.0..n as f64).contains(&i) {
        return false;
    }
    let i = i as usize;
    // +∞ is no echo: nothing there. A NaN reading says nothing.
    let beam = scan.ranges[i];
    if beam.is_nan() || beam <= r + SEE_THROUGH {
        return false;
    }
    // The beams whose end points could lie within SEE_THROUGH of q.
    let k = ((SEE_THROUGH / r).atan() / scan.angle_increment).ceil() as usize;
    let k = k.min(MAX_NEAR_BEAMS);
    (i.saturating_sub(k)..(i + k + 1).min(n)).all(|j| {
        !scan.is_hit(j)
            || (Vec2::from_angle(scan.angle(j)) * scan.ranges[j]).distance(q) >= SEE_THROUGH
    })
}

/// Whether the segment `a → b` (map frame) keeps `thr` from the map and from the remembered points.
fn segment_clear(
    ctx: &BehaviourContext,
    memory: &VecDeque<(Duration, Vec2)>,
    keep_out: &[Vec2],
    a: Vec2,
    b: Vec2,
    thr: f64,
) -> bool {
    let map = ctx.clearance();
    if thr <= 0.0 {
        return true;
    }
    if map
        .segment_contact(map.to_grid(a), map.to_grid(b), thr, 0.02)
        .is_some()
    {
        return false;
    }
    let t = b - a;
    let len2 = t.norm_squared().max(1e-12);
    let memory = memory.iter().map(|&(_, w)| w);
    memory.chain(keep_out.iter().copied()).all(|w| {
        let q = w - a;
        let along = (q.dot(t) / len2).clamp(0.0, 1.0);
        (q - t * along).norm_squared() >= thr * thr
    })
}

impl ElementaryTask for SetTarget {
    fn tick(&mut self, ctx: &BehaviourContext, p: &Perception<'_>) -> TaskStatus {
        if let Some(s) = self.finished {
            return s;
        }
        // A bump reported at the first tick happened before this task commanded anything (under
        // the task before it, which has failed for it already).
        if p.collided() && self.watchdog.is_some() {
            return self.finish(TaskStatus::Failed(Failure::Collision));
        }
        let cfg = ctx.config();
        let pos = p.pose.position();
        let dist = pos.distance(self.target);
        if dist <= self.precision {
            return self.finish(TaskStatus::Done);
        }
        let t = &cfg.tasks;
        let bound = t.timeout_base + t.timeout_factor * dist / cfg.dwa.max_speed;
        if self.watchdog.is_none() {
            self.watchdog = Some(Watchdog::new(bound, t.stuck_time, t.progress_distance));
        }

        // New scan points within the dynamic window's reach: farther ones are judged when the
        // robot gets there (the map covers the rest of the line to the target).
        self.dwa.sense(ctx, p.pose, p.scan, 0.0);
        if cfg.local.enabled {
            self.remember(p, cfg.local.memory);
        }

        // Local planning when the straight line is not clear.
        let mut remaining = dist;
        self.heading_point = self.target;
        let extra = if self.planning { SIGHT_HYSTERESIS } else { 0.0 };
        self.planning =
            cfg.local.enabled && dist > MIN_PLAN_DISTANCE && !self.line_of_sight(ctx, p, extra);
        if self.planning {
            let stale = match self.planned_at {
                Some(at) => p.stamp.saturating_sub(at).as_secs_f64() >= cfg.local.replan_period,
                None => true,
            };
            if self.plan.is_none() || stale {
                self.memory_points.clear();
                self.memory_points
                    .extend(self.memory.iter().map(|&(_, w)| w));
                self.memory_points.extend_from_slice(&self.keep_out);
                let new = self
                    .planner
                    .plan(ctx, p.pose, &self.memory_points, self.target);
                let (planner, target) = (&self.planner, self.target);
                // The route kept must still lead about as far: the grid moves with the robot,
                // and an old plan ends on the old grid's edge.
                let keep = |old: &LocalPlan, new: &LocalPlan| {
                    let cost = |pl: &LocalPlan| planner.route_cost(&pl.path, target);
                    old.end_distance <= new.end_distance + ROUTE_HYSTERESIS
                        && cost(old)
                            .is_some_and(|o| cost(new).is_some_and(|n| o <= n + ROUTE_HYSTERESIS))
                };
                self.plan = match (self.plan.take(), new) {
                    (Some(old), Some(new)) if keep(&old, &new) => Some(old),
                    (_, new) => new,
                };
                self.planned_at = Some(p.stamp);
            }
            if let Some(plan) = &self.plan {
                // The farthest point of the lookahead in plain sight: heading for a point beyond
                // a corner would cut it, and beside a box in a corridor the gap is too narrow to
                // be entered at an angle.
                let here = self.clearance_at(ctx, pos);
                let thr = cfg.dwa.floor_radius().min(here - 0.01);
                let (memory, keep_out) = (&self.memory, &self.keep_out);
                let min = MIN_HEADING_DISTANCE.min(cfg.local.lookahead);
                self.heading_point =
                    plan.visible_lookahead_point(pos, cfg.local.lookahead, SIGHT_STEP, |q| {
                        q.distance(pos) < min || segment_clear(ctx, memory, keep_out, pos, q, thr)
                    });
                remaining = plan.remaining_length(pos) + plan.end_distance;
            }
        }

        let limit = Self::speed_limit(ctx, remaining);
        let velocity = current_velocity(&cfg.dwa, p.velocity, self.commanded);
        self.dwa.narrow_ahead(false);
        let turn_limit = self.turn_limit(ctx, p, self.heading_point, limit);
        let mut decision = self
            .dwa
            .decide(ctx, p.pose, velocity, self.heading_point, turn_limit);
        // Nothing that moves keeps the clear radius, and the way ahead is a passage of the map
        // that only the floor radius admits: the floor holds now, not only once inside the
        // margin. Only then — keeping the clear radius elsewhere keeps the robot off walls
        // where people may come (Yujin, exp1: floor-first in every narrow door doubled the
        // tasks lost among the people).
        if decision.advancing == 0 && self.narrow_ahead(ctx, pos) {
            self.dwa.narrow_ahead(true);
            decision = self
                .dwa
                .decide(ctx, p.pose, velocity, self.heading_point, turn_limit);
        }

        // Inside an obstacle's margin with nothing that moves admissible: escape.
        let clear = cfg.dwa.clear_radius() + ESCAPE_BAND;
        if self.escape.is_none() && decision.advancing == 0 && decision.admissible > 0 {
            let here = self.clearance_at(ctx, pos);
            if here < clear {
                self.escape = Some(Escape {
                    point: self.escape_point(ctx, pos, self.heading_point, clear),
                    from: pos,
                    since: p.stamp,
                });
            }
        }
        if let Some(e) = self.escape {
            let over = p.stamp.saturating_sub(e.since).as_secs_f64() >= ESCAPE_TIME
                || pos.distance(e.from) >= ESCAPE_DISTANCE
                || self.clearance_at(ctx, pos) >= clear;
            if over {
                self.escape = None;
            } else {
                self.heading_point = e.point;
                let slow = limit.min(ESCAPE_SPEED);
                decision = self.dwa.decide(
                    ctx,
                    p.pose,
                    velocity,
                    e.point,
                    self.turn_limit(ctx, p, e.point, slow).min(slow),
                );
            }
        }
        self.decision = Some(decision);

        // The way is shut when the local plan cannot get within the precision of the target and
        // leads no closer than the robot is, or ends within a short way of the robot (it stopped
        // as close as it can get); or when nothing at all is admissible.
        let shut = self.local_plan().is_some_and(|pl| {
            pl.end_distance > self.precision
                && (pl.end_distance >= dist - t.progress_distance
                    || pl.remaining_length(pos) <= SHUT_SLACK)
        });
        let mut command = decision.command;
        let watchdog = self.watchdog.as_mut().expect("created above");
        if shut || decision.admissible == 0 {
            let since = *self.blocked_since.get_or_insert(p.stamp);
            watchdog.hold(p.stamp);
            if p.stamp.saturating_sub(since).as_secs_f64() >= t.blocked_wait {
                return self.finish(TaskStatus::Failed(Failure::Blocked));
            }
            if shut {
                command = Twist::STOP;
            }
        } else {
            self.blocked_since = None;
        }
        if let Some(f) = watchdog.check(p.stamp, dist) {
            return self.finish(TaskStatus::Failed(f));
        }
        self.commanded = Some(command);
        TaskStatus::Running(command)
    }

    fn name(&self) -> &'static str {
        "SetTarget"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BehaviourConfig;
    use appeal_core::Pose2;
    use appeal_map::{Occupancy, OccupancyGrid};

    fn open_ctx() -> BehaviourContext {
        let g = OccupancyGrid::filled(100, 100, 0.1, Pose2::IDENTITY, Occupancy::Free);
        BehaviourContext::new(&g, BehaviourConfig::default()).unwrap()
    }

    /// A 180° scan, 1° steps, every beam `far` except those listed.
    fn scan(far: f64, hits: &[(usize, f64)]) -> LaserScan {
        let mut ranges = vec![far; 181];
        for &(i, r) in hits {
            ranges[i] = r;
        }
        LaserScan {
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: 1f64.to_radians(),
            range_max: 8.0,
            ranges,
        }
    }

    #[test]
    fn a_point_is_seen_through_only_when_nothing_is_seen_near_it() {
        let ahead = Vec2::new(2.0, 0.0); // beam 90
        // Nothing there any more: the beam towards it reaches the wall 5 m away.
        assert!(seen_through(&scan(5.0, &[]), ahead));
        // Nor when nothing at all is hit (no return).
        assert!(seen_through(&scan(f64::INFINITY, &[]), ahead));
        // A broken reading says nothing.
        assert!(!seen_through(&scan(5.0, &[(90, f64::NAN)]), ahead));
        // Still there.
        assert!(!seen_through(&scan(5.0, &[(90, 2.02)]), ahead));
        // Something nearer hides it.
        assert!(!seen_through(&scan(5.0, &[(90, 1.0)]), ahead));
        // Its beam passes, but the neighbouring beam hits 3.5 cm beside it: the corner of what
        // the point was seen on.
        assert!(!seen_through(&scan(5.0, &[(91, 2.0)]), ahead));
        // A hit 0.3 m beside it (beam 99 at 2 m) does not keep it.
        assert!(seen_through(&scan(5.0, &[(99, 2.0)]), ahead));
        // Behind the robot, out of the laser's view: kept.
        assert!(!seen_through(&scan(5.0, &[]), Vec2::new(-1.0, 0.0)));
        // Beyond the laser's range: kept.
        assert!(!seen_through(&scan(9.0, &[]), Vec2::new(8.5, 0.0)));
    }

    #[test]
    fn speed_limit_stops_within_the_remaining_distance() {
        let ctx = open_ctx();
        let (a, t) = (0.5, 0.1);
        for rem in [0.05, 0.3, 1.0, 4.0] {
            let v = SetTarget::speed_limit(&ctx, rem);
            assert!(
                (v * t + v * v / (2.0 * a) - rem).abs() < 1e-12,
                "{rem}: {v}"
            );
        }
        assert_eq!(SetTarget::speed_limit(&ctx, -1.0), 0.0);
    }

    #[test]
    fn done_within_precision_and_collision_fails() {
        let ctx = open_ctx();
        let scan = LaserScan {
            angle_min: -1.5,
            angle_increment: 0.1,
            range_max: 8.0,
            ranges: vec![8.0; 31],
        };
        let p = Perception {
            stamp: Duration::ZERO,
            pose: Pose2::new(5.0, 5.0, 0.0),
            velocity: Twist::STOP,
            scan: &scan,
            events: &[],
        };
        let mut t = SetTarget::new(Vec2::new(5.2, 5.0), 0.25);
        assert_eq!(t.tick(&ctx, &p), TaskStatus::Done);
        let mut t = SetTarget::new(Vec2::new(7.0, 5.0), 0.25);
        assert!(matches!(t.tick(&ctx, &p), TaskStatus::Running(c) if c.v > 0.0));
        let bump = [appeal_core::RobotEvent::Collision];
        let q = Perception {
            events: &bump,
            stamp: Duration::from_millis(100),
            ..p
        };
        assert_eq!(t.tick(&ctx, &q), TaskStatus::Failed(Failure::Collision));
        // Finished tasks keep their status.
        assert_eq!(t.tick(&ctx, &p), TaskStatus::Failed(Failure::Collision));
    }
}
