//! Expansion policies: which of MDPgoto's expansions comes first.
//!
//! "When the MDPgoto task is expanded into an ApproachPoint, an optimal path is computed from the
//! policy, and a new target point on the path is computed that is either 1 m, 2 m, or 4 m ahead on
//! the path depending on the selected expansion" (Section 3). Selecting is an
//! [`ExpansionPolicy`]'s job. The paper compares DEFAULT (always the default expansion), CODED
//! (hand-written rules), PROJ(1) and PROJ (plan projection with a learned model); RANDOM (uniform)
//! is how the robot collects its training data.
//!
//! A policy sees the [`Situation`] at expansion time — the pose estimate, the optimal path from it
//! and one [`Candidate`] per expansion with its target T and projected end point P — and returns
//! a [`Choice`]. The remaining expansions become the alternatives tried, nearest distance first,
//! if the chosen one fails.

use crate::config::AgentConfig;
use crate::world::World;
use appeal_core::{Pose2, Vec2};
use appeal_mdp::{Path, Policy};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// One of MDPgoto's expansions, evaluated on the current optimal path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Index into the configured expansions.
    pub index: usize,
    /// How far ahead on the path the target lies by this expansion, m (1, 2 or 4).
    pub distance: f64,
    /// The target point T of ApproachPoint(x, y, d).
    pub target: Vec2,
    /// The precision d.
    pub precision: f64,
    /// Arc length of T on the path (shorter than `distance` near the goal).
    pub s_target: f64,
    /// Arc length of the projected end point P: the first point on the path at most d from T.
    pub s_end: f64,
    /// Whether T is the goal itself (the path is shorter than `distance`).
    pub reaches_goal: bool,
}

/// Everything a policy may look at when MDPgoto is expanded.
pub struct Situation<'a> {
    pub world: &'a World,
    /// The MDP navigation policy of the MDPgoto's goal.
    pub nav_policy: &'a Policy,
    pub goal: Vec2,
    /// The pose estimate now.
    pub pose: Pose2,
    /// The measured forward speed now, m/s.
    pub speed: f64,
    /// The optimal path from the pose to the goal.
    pub path: &'a Path,
    /// One candidate per configured expansion, in configuration order.
    pub candidates: &'a [Candidate],
    /// Robot time.
    pub now: Duration,
}

/// A policy's answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    /// Index of the candidate to try first.
    pub index: usize,
    /// What a projecting policy predicted, for logs and the user interface.
    pub projection: Option<ProjectionSummary>,
}

impl Choice {
    pub fn plain(index: usize) -> Self {
        Choice {
            index,
            projection: None,
        }
    }
}

/// What plan projection found for one decision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectionSummary {
    /// Predicted time to the goal along the chosen sequence of ApproachPoints, s.
    pub predicted_total: f64,
    /// Predicted time to the goal if only the default expansion were used, s.
    pub predicted_default: f64,
    /// Search nodes expanded.
    pub nodes: usize,
    /// The chosen sequence of expansion indices, first one executed now.
    pub sequence: Vec<usize>,
    /// The predicted duration of each step of the sequence, s.
    pub step_predictions: Vec<f64>,
    /// The end points P of the chosen sequence (for pictures).
    pub waypoints: Vec<Vec2>,
    /// CPU time of the search, µs (for reports only; never used in a decision).
    pub micros: u64,
    /// Robot time the robot stood still for this search, s: its nodes ×
    /// `projection.seconds_per_node` in synchronous mode, 0 when it ran while the robot drove.
    #[serde(default)]
    pub charged: f64,
}

/// What a projecting policy did over a run, for `summary.json` and the benchmarks.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PolicyStats {
    /// Decisions taken (MDPgoto expansions at attempt 0).
    pub decisions: u64,
    /// Projection searches whose result was used or computed for a decision.
    pub searches: u64,
    /// Search nodes expanded in all.
    pub nodes: u64,
    /// CPU time of each search, µs.
    pub micros: Vec<u64>,
    /// Background modes: answers used (they arrived while their ApproachPoint ran and confirmed
    /// it or replaced it), answers that came after it had ended, answers for a state the robot
    /// did not end up in.
    pub used: u64,
    pub late: u64,
    pub stale: u64,
    /// Running ApproachPoints replaced by a better plan a background answer found.
    #[serde(default)]
    pub swaps: u64,
    /// Remote projection: searches answered by the remote service, and searches run here
    /// because it did not answer in time.
    #[serde(default)]
    pub remote: u64,
    #[serde(default)]
    pub fallback: u64,
}

/// The statistics of two policies (or two parts of a run) together.
impl std::ops::Add for PolicyStats {
    type Output = PolicyStats;
    fn add(mut self, b: PolicyStats) -> PolicyStats {
        self.decisions += b.decisions;
        self.searches += b.searches;
        self.nodes += b.nodes;
        self.micros.extend(b.micros);
        self.used += b.used;
        self.late += b.late;
        self.stale += b.stale;
        self.swaps += b.swaps;
        self.remote += b.remote;
        self.fallback += b.fallback;
        self
    }
}

impl PolicyStats {
    /// The `q`-quantile (0..=1) of the search times, µs.
    pub fn quantile_micros(&self, q: f64) -> Option<u64> {
        let mut m = self.micros.clone();
        if m.is_empty() {
            return None;
        }
        m.sort_unstable();
        let i = ((m.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
        Some(m[i])
    }
}

/// Chooses among MDPgoto's expansions.
pub trait ExpansionPolicy: Send {
    /// The name in reports: `DEFAULT`, `RANDOM`, `CODED`, `PROJ(1)`, `PROJ`.
    fn name(&self) -> String;

    /// Which candidate to try first.
    fn choose(&mut self, situation: &Situation<'_>) -> Choice;

    /// Statistics of a projecting policy.
    fn stats(&self) -> Option<PolicyStats> {
        None
    }

    /// Called every control step while the ApproachPoint this policy chose runs: a policy that
    /// projects while the robot drives answers whether a better plan has been found and the
    /// running ApproachPoint is to be replaced. The executive then swaps it through the HTN's
    /// plan transformation and the next [`choose`](Self::choose) is the swap's expansion.
    fn poll(&mut self, _running: &Running<'_>) -> Option<Swap> {
        None
    }

    /// Called when an ApproachPoint ends (whoever chose it), with its execution-log record: a
    /// policy that learns while the robot works takes its examples from here (the L of APPEAL).
    /// The record's end is the robot time now.
    fn observe(&mut self, _record: &crate::log::ApproachRecord) {}
}

/// The running ApproachPoint, as the policy that chose it sees it while the robot drives.
pub struct Running<'a> {
    pub world: &'a World,
    pub goal: Vec2,
    /// The pose estimate now.
    pub pose: Pose2,
    /// Robot time now.
    pub now: Duration,
    /// Its expansion index.
    pub index: usize,
}

/// A better plan found while the robot drove: the running ApproachPoint (expansion `from`) is
/// replaced by expansion `to`, expanded from where the robot is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Swap {
    pub from: usize,
    pub to: usize,
    /// Predicted seconds to the goal saved against keeping the running step.
    pub gain: f64,
    /// Robot time the projection started (at the decision), and when its answer arrived, s.
    pub asked: f64,
    pub arrived: f64,
    /// Search nodes the answer took.
    pub nodes: usize,
}

impl<P: ExpansionPolicy + ?Sized> ExpansionPolicy for Box<P> {
    fn name(&self) -> String {
        (**self).name()
    }
    fn choose(&mut self, situation: &Situation<'_>) -> Choice {
        (**self).choose(situation)
    }
    fn stats(&self) -> Option<PolicyStats> {
        (**self).stats()
    }
    fn poll(&mut self, running: &Running<'_>) -> Option<Swap> {
        (**self).poll(running)
    }
    fn observe(&mut self, record: &crate::log::ApproachRecord) {
        (**self).observe(record)
    }
}

/// The order in which expansions are tried after `first`: nearest distance first, shorter on ties.
pub fn attempt_order(first: usize, n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| (i != first, i.abs_diff(first), i));
    order
}

/// DEFAULT: the default expansion every time.
#[derive(Clone, Debug)]
pub struct DefaultPolicy {
    index: usize,
}

impl DefaultPolicy {
    /// Always expansion `index` (the configuration's default, see `AgentConfig::default_index`).
    pub fn new(index: usize) -> Self {
        DefaultPolicy { index }
    }
}

impl ExpansionPolicy for DefaultPolicy {
    fn name(&self) -> String {
        "DEFAULT".into()
    }
    fn choose(&mut self, s: &Situation<'_>) -> Choice {
        Choice::plain(self.index.min(s.candidates.len() - 1))
    }
}

/// RANDOM: uniform over the expansions, from a seeded stream — how training data is collected.
#[derive(Clone, Debug)]
pub struct RandomPolicy {
    rng: ChaCha8Rng,
}

impl RandomPolicy {
    pub fn new(seed: u64) -> Self {
        RandomPolicy {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl ExpansionPolicy for RandomPolicy {
    fn name(&self) -> String {
        "RANDOM".into()
    }
    fn choose(&mut self, s: &Situation<'_>) -> Choice {
        Choice::plain(self.rng.random_range(0..s.candidates.len()))
    }
}

/// The candidates of every configured expansion on `path` (from the robot's pose to `goal`):
/// [`candidate`] from the start of the path.
pub fn candidates(config: &AgentConfig, path: &Path, goal: Vec2) -> Vec<Candidate> {
    (0..config.expansions.len())
        .map(|index| candidate(config, path, goal, 0.0, index))
        .collect()
}

/// Expansion `index` from arc length `s0` of `path`: its target T `expansions[index]` ahead (the
/// goal when the path ends sooner) and its projected end point P.
///
/// A T the state at `s0` already lies within the precision (plus [`MIN_PROGRESS`]) of — the path
/// turns back around something in the way — would be "reached" at once without a move, and the
/// next expansion would find the same T: instead T is the first point beyond that distance along
/// the path (the goal when the path never leaves it).
///
/// The one definition of an ApproachPoint: MDPgoto expands it from the robot (`s0 = 0`) and plan
/// projection scores it from every projected state, so what projection scores is, by
/// construction, what executes.
pub fn candidate(
    config: &AgentConfig,
    path: &Path,
    goal: Vec2,
    s0: f64,
    index: usize,
) -> Candidate {
    let length = path.length();
    let distance = config.expansions[index];
    let mut s_target = s0 + distance;
    if s_target < length
        && let Some(start) = path.point_at(s0)
    {
        let reach = config.approach_precision + MIN_PROGRESS;
        if path
            .point_at(s_target)
            .is_some_and(|t| t.distance(start) <= reach)
        {
            s_target = first_beyond_from(path, s_target, start, reach).unwrap_or(length);
        }
    }
    let reaches_goal = s_target >= length;
    let (target, precision, s_target) = if reaches_goal {
        (goal, config.goal_tolerance, length)
    } else {
        let t = path.point_at(s_target).unwrap_or(goal);
        (t, config.approach_precision, s_target)
    };
    let s_end = first_within_from(path, s0, target, precision)
        .unwrap_or(s_target)
        .min(s_target);
    Candidate {
        index,
        distance,
        target,
        precision,
        s_target,
        s_end,
        reaches_goal,
    }
}

impl Candidate {
    /// The projected state after this ApproachPoint: the end point P and the heading facing T
    /// (along the path where P is T), in `atan2`'s range.
    pub fn end_state(&self, path: &Path) -> (Vec2, f64) {
        let end = path.point_at(self.s_end).unwrap_or(self.target);
        let theta = if self.target.distance(end) > 1e-6 {
            (self.target - end).angle()
        } else {
            path.heading_at(self.s_end)
        };
        (end, theta)
    }
}

/// How much farther than its precision an ApproachPoint's target must lie from where it starts,
/// m: a step must move the robot.
pub const MIN_PROGRESS: f64 = 0.1;

/// The first arc length after `s_from` at which `path` is farther than `d` from `center`, given
/// that the path at `s_from` is within `d` of it.
fn first_beyond_from(path: &Path, s_from: f64, center: Vec2, d: f64) -> Option<f64> {
    let start = path.point_at(s_from)?;
    along_circle(path, s_from, start, center, d, |c| {
        // The larger root is where the segment leaves the disc.
        let u = -c.bq + c.disc.sqrt();
        // Just beyond the circle, so the target is strictly farther than `d`.
        (u < c.len).then(|| (c.sa + u.max(0.0) + 1e-6).min(c.sb))
    })
}

/// The first arc length at or after `s0` at which `path` is within `d` of `target`
/// ([`Path::first_within`] from `s0` on).
fn first_within_from(path: &Path, s0: f64, target: Vec2, d: f64) -> Option<f64> {
    if path.points().is_empty() || d.is_nan() || d < 0.0 {
        return None;
    }
    let start = path.point_at(s0)?;
    if start.distance(target) <= d {
        return Some(s0);
    }
    along_circle(path, s0, start, target, d, |c| {
        // The smallest root in [0, len].
        let u = if c.cq <= 0.0 {
            0.0
        } else {
            -c.bq - c.disc.sqrt()
        };
        (0.0..=c.len).contains(&u).then_some(c.sa + u)
    })
}

/// One segment of a path against a circle: |a + u·t̂ − center|² = d² is u² + 2·bq·u + cq = 0,
/// with roots −bq ± √disc; the segment runs from arc length `sa` (u = 0) to `sb` (u = len).
struct SegmentCircle {
    bq: f64,
    cq: f64,
    disc: f64,
    len: f64,
    sa: f64,
    sb: f64,
}

/// Walks `path` from arc length `s_from` (the point `start`) segment by segment until `hit`
/// answers an arc length, for segments that meet the circle of radius `d` about `center`.
fn along_circle(
    path: &Path,
    s_from: f64,
    start: Vec2,
    center: Vec2,
    d: f64,
    hit: impl Fn(SegmentCircle) -> Option<f64>,
) -> Option<f64> {
    let pts = path.points();
    let arc = path.arc_lengths();
    // The segment containing s_from.
    let mut i = arc.partition_point(|&s| s <= s_from).saturating_sub(1);
    let mut a = start;
    let mut sa = s_from;
    while i + 1 < pts.len() {
        let b = pts[i + 1];
        let ab = b - a;
        let len = ab.norm();
        if len > 0.0 {
            let dir = ab * (1.0 / len);
            let w = a - center;
            let bq = w.dot(dir);
            let cq = w.norm_squared() - d * d;
            let disc = bq * bq - cq;
            if disc >= 0.0
                && let Some(s) = hit(SegmentCircle {
                    bq,
                    cq,
                    disc,
                    len,
                    sa,
                    sb: arc[i + 1],
                })
            {
                return Some(s);
            }
        }
        sa = arc[i + 1];
        a = b;
        i += 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attempt_order_tries_nearest_distances_next() {
        assert_eq!(attempt_order(0, 3), vec![0, 1, 2]);
        assert_eq!(attempt_order(1, 3), vec![1, 0, 2]);
        assert_eq!(attempt_order(2, 3), vec![2, 1, 0]);
    }

    /// Yujin R&D office among people (`appeal stress … --world exp1-people.toml --tasks 300
    /// --policy default`, the one failure: lab→upper_room timed out after 234.5 s and 16 498
    /// ApproachPoints): the optimal path looped around an obstacle in the way, its point 1 m
    /// ahead lay 0.37 m from the robot, within the precision 0.5, so every ApproachPoint was done
    /// at once without a move. The path is the one of the execution log.
    #[test]
    fn a_target_the_robot_already_stands_at_is_moved_on_along_the_path() {
        let p = |x, y| Vec2::new(x, y);
        let path = Path::from_points(vec![
            p(8.6788, 3.9285),
            p(8.525, 4.125),
            p(8.325, 3.975),
            p(8.325, 3.775),
            p(8.5558, 3.5827),
            p(8.7, 2.0),
            p(8.7, 0.0),
        ]);
        let config = AgentConfig::default();
        assert_eq!(config.approach_precision, 0.5);
        let goal = p(8.7, 0.0);
        let start = p(8.6788, 3.9285);
        let c = candidate(&config, &path, goal, 0.0, 0);
        assert!(!c.reaches_goal);
        assert!(
            c.target.distance(start) > config.approach_precision + MIN_PROGRESS - 1e-9,
            "{c:?}"
        );
        assert!(c.s_end > 0.0 && c.s_target > 1.0, "{c:?}");
        // Every candidate moves the robot.
        for cand in candidates(&config, &path, goal) {
            assert!(
                cand.target.distance(start) > config.approach_precision,
                "{cand:?}"
            );
        }
        // A path that never leaves the start's neighbourhood: the goal itself.
        let tight = Path::from_points(vec![p(0.0, 0.0), p(0.3, 0.0), p(0.3, 0.3), p(0.0, 0.3)]);
        let g = candidate(&config, &tight, p(0.0, 0.3), 0.0, 0);
        assert!(g.reaches_goal && g.target == p(0.0, 0.3), "{g:?}");
        // A straight path is as before: T 1 m ahead.
        let straight = Path::from_points(vec![p(0.0, 0.0), p(5.0, 0.0)]);
        let s = candidate(&config, &straight, p(5.0, 0.0), 0.0, 0);
        assert_eq!((s.s_target, s.target), (1.0, p(1.0, 0.0)));
    }

    #[test]
    fn candidates_on_a_straight_path() {
        let path = Path::from_points(vec![Vec2::new(0.0, 0.0), Vec2::new(3.0, 0.0)]);
        let config = AgentConfig {
            expansions: vec![1.0, 2.0, 4.0],
            approach_precision: 0.3,
            goal_tolerance: 0.2,
            ..AgentConfig::default()
        };
        let c = candidates(&config, &path, Vec2::new(3.0, 0.0));
        assert_eq!(c.len(), 3);
        assert!((c[0].target.x - 1.0).abs() < 1e-12 && (c[0].s_end - 0.7).abs() < 1e-9);
        assert!((c[1].s_end - 1.7).abs() < 1e-9);
        assert!(c[2].reaches_goal && (c[2].s_end - 2.8).abs() < 1e-9);
    }

    #[test]
    fn candidates_from_a_projected_state() {
        let path = Path::from_points(vec![Vec2::new(0.0, 0.0), Vec2::new(3.0, 0.0)]);
        let config = AgentConfig::default();
        let goal = Vec2::new(3.0, 0.0);
        let c = candidate(&config, &path, goal, 1.5, 0);
        assert_eq!((c.target, c.s_target), (Vec2::new(2.5, 0.0), 2.5));
        assert!((c.s_end - (2.5 - config.approach_precision)).abs() < 1e-12);
        assert_eq!(c.end_state(&path), (Vec2::new(c.s_end, 0.0), 0.0));
        // From 1.5 m, 2 m ahead is past the end: the goal itself.
        let g = candidate(&config, &path, goal, 1.5, 1);
        assert!(g.reaches_goal && g.target == goal && g.precision == config.goal_tolerance);
    }

    #[test]
    fn from_the_start_of_the_path_is_the_path_s_own_first_within() {
        let path = Path::from_points(vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 3.0),
        ]);
        for (x, y, d) in [
            (2.0, 2.0, 1.0),
            (1.0, 0.6, 1.0),
            (0.0, 0.5, 1.0),
            (9.0, 9.0, 1.0),
        ] {
            let t = Vec2::new(x, y);
            assert_eq!(first_within_from(&path, 0.0, t, d), path.first_within(t, d));
        }
        // Later on, the first point at or after s0.
        let s = first_within_from(&path, 2.5, Vec2::new(1.0, 0.0), 1.5).unwrap();
        assert!((s - 2.5).abs() < 1e-12);
        assert_eq!(
            first_within_from(&path, 2.5, Vec2::new(0.0, 0.0), 0.5),
            None
        );
    }
}
