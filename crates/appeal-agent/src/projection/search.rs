//! The projection search itself: A* over projected states on the optimal path.

use crate::config::AgentConfig;
use crate::cost_model::CostModel;
use crate::expansion::candidate;
use crate::features::PathIndex;
use crate::world::World;
use appeal_core::{Pose2, Vec2};
use appeal_mdp::Path;
use pathfinding::prelude::astar;
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::hash::{Hash, Hasher};

/// How the projection searches.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProjectionConfig {
    /// PROJ(k)'s horizon k: every expansion within it, only the default beyond. `None` = PROJ.
    pub horizon: Option<u32>,
    /// Projected states closer than this along the path (m) are the same state. Default 0.05 m,
    /// one grid cell: finer than the robot can place itself.
    pub position_tolerance: f64,
    /// Projected headings closer than this (rad) are the same state. Default 5°.
    pub heading_tolerance: f64,
    /// Safety bound on the search nodes expanded per decision. Default 100 000.
    pub max_nodes: usize,
    /// Robot time one search node costs, s: what the search's computation is charged in robot
    /// time (the synchronous robot stands still that long; a background answer arrives that much
    /// later). A node count, not the measured CPU time, so runs stay bit-reproducible. Default
    /// [`SECONDS_PER_NODE`]; 0 makes projection free, as before issue 15.
    pub seconds_per_node: f64,
    /// A background answer replaces the running ApproachPoint only when it predicts at least this
    /// many seconds less to the goal than keeping it. Default 0.25 s.
    pub swap_gain: f64,
}

/// The default robot-time cost of one search node: this machine's measured CPU time per node
/// (about 2 µs, release build; see the README's "Projection while driving") times 50, this
/// machine against the Pioneer's on-board computer of 2000 (a Pentium-class CPU of a few hundred
/// MHz) — a stated assumption, not a measurement of that computer.
pub const SECONDS_PER_NODE: f64 = 2e-6 * 50.0;

impl Default for ProjectionConfig {
    fn default() -> Self {
        ProjectionConfig {
            horizon: None,
            position_tolerance: 0.05,
            heading_tolerance: 5f64.to_radians(),
            max_nodes: 100_000,
            seconds_per_node: SECONDS_PER_NODE,
            swap_gain: 0.25,
        }
    }
}

/// One projection problem: where the robot is on which path, and what it may do.
pub struct ProjectionProblem<'a> {
    pub world: &'a World,
    pub model: &'a dyn CostModel,
    /// The optimal path from the robot to the goal.
    pub path: &'a Path,
    pub goal: Vec2,
    /// Where on `path` the initial state lies (0 for the robot's own position) and its heading.
    pub s0: f64,
    pub theta0: f64,
    pub config: ProjectionConfig,
}

/// The cheapest sequence of ApproachPoints found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectionResult {
    /// The expansion indices of the sequence; the first is the one to expand now.
    pub sequence: Vec<usize>,
    /// The projected end points P of each step.
    pub waypoints: Vec<Vec2>,
    /// The predicted duration of each step, s.
    pub step_predictions: Vec<f64>,
    /// Predicted time to the goal, s.
    pub total: f64,
    /// Predicted time to the goal with the default expansion only, s.
    pub default_total: f64,
    /// Search nodes expanded.
    pub nodes: usize,
}

impl ProjectionResult {
    pub fn first(&self) -> Option<usize> {
        self.sequence.first().copied()
    }
}

/// A projected state. Equality and hashing use the merged key only.
#[derive(Clone, Debug)]
struct State {
    s: f64,
    theta: f64,
    depth: u32,
    at_goal: bool,
    key: (i64, i64, u32, bool),
}

impl PartialEq for State {
    fn eq(&self, o: &Self) -> bool {
        self.key == o.key
    }
}
impl Eq for State {}
impl Hash for State {
    fn hash<H: Hasher>(&self, h: &mut H) {
        self.key.hash(h);
    }
}

/// One step of the search: the expansion taken, the state reached, its cost in µs and seconds.
struct Step {
    index: usize,
    to: State,
    micros: u64,
    seconds: f64,
    end: Vec2,
}

struct Searcher<'a, 'p> {
    p: &'p ProjectionProblem<'a>,
    index: PathIndex<'a>,
    agent: &'p AgentConfig,
    default_index: usize,
    v_max: f64,
    length: f64,
    expanded: Cell<usize>,
}

impl Searcher<'_, '_> {
    fn state(&self, s: f64, theta: f64, depth: u32, at_goal: bool) -> State {
        let pp = &self.p.config;
        // Beyond the horizon the depth no longer matters; without one it never does.
        let depth_key = match pp.horizon {
            Some(k) => depth.min(k),
            None => 0,
        };
        let key = (
            (s / pp.position_tolerance).round() as i64,
            (theta / pp.heading_tolerance).round() as i64,
            depth_key,
            at_goal,
        );
        State {
            s,
            theta,
            depth,
            at_goal,
            key,
        }
    }

    fn allowed(&self, depth: u32) -> std::ops::Range<usize> {
        match self.p.config.horizon {
            Some(k) if depth >= k => self.default_index..self.default_index + 1,
            _ => 0..self.agent.expansions.len(),
        }
    }

    fn steps(&self, x: &State) -> Vec<Step> {
        self.expanded.set(self.expanded.get() + 1);
        if x.at_goal || self.expanded.get() > self.p.config.max_nodes {
            return Vec::new();
        }
        let path = self.p.path;
        let Some(here) = path.point_at(x.s) else {
            return Vec::new();
        };
        let start = Pose2::new(here.x, here.y, x.theta);
        let mut out = Vec::with_capacity(self.agent.expansions.len());
        for index in self.allowed(x.depth) {
            let c = candidate(self.agent, path, self.p.goal, x.s, index);
            if c.s_end <= x.s + 1e-6 && !c.reaches_goal {
                continue; // no progress: already within d of that target
            }
            let (end, theta) = c.end_state(path);
            let features = self.index.features(start, x.s, c.s_end);
            let seconds = self.p.model.predict(&features, c.distance, self.v_max);
            out.push(Step {
                index,
                to: self.state(c.s_end, theta, x.depth + 1, c.reaches_goal),
                micros: (seconds * 1e6).round() as u64,
                seconds,
                end,
            });
        }
        out
    }

    fn heuristic(&self, x: &State) -> u64 {
        if x.at_goal {
            return 0;
        }
        let rest = (self.length - self.agent.goal_tolerance - x.s).max(0.0);
        // Rounded down so it stays admissible against rounded step costs.
        (rest / self.v_max * 1e6).floor() as u64
    }

    /// Total predicted seconds of the default expansion only.
    fn default_rollout(&self, root: &State) -> f64 {
        let mut x = root.clone();
        let mut total = 0.0;
        for _ in 0..10_000 {
            if x.at_goal {
                return total;
            }
            let mut steps = self.steps(&x);
            let Some(at) = steps
                .iter()
                .position(|s| s.index == self.default_index)
                .or(if steps.is_empty() { None } else { Some(0) })
            else {
                return total;
            };
            let step = steps.swap_remove(at);
            total += step.seconds;
            x = step.to;
        }
        total
    }
}

/// Searches for the cheapest sequence of ApproachPoints to the goal. `None` when the path is
/// empty or the search found no way (it always finds one when the default expansion makes
/// progress).
pub fn project(problem: &ProjectionProblem<'_>) -> Option<ProjectionResult> {
    let config = problem.world.config();
    let behaviour = problem.world.behaviour();
    let searcher = Searcher {
        p: problem,
        index: PathIndex::new(problem.world, problem.path),
        agent: config,
        default_index: config.default_index(),
        v_max: behaviour.config().dwa.max_speed,
        length: problem.path.length(),
        expanded: Cell::new(0),
    };
    if problem.path.points().is_empty() {
        return None;
    }
    let root = searcher.state(
        problem.s0.clamp(0.0, searcher.length),
        problem.theta0,
        0,
        false,
    );
    let (states, _) = astar(
        &root,
        |x| {
            searcher
                .steps(x)
                .into_iter()
                .map(|s| (s.to, s.micros))
                .collect::<Vec<_>>()
        },
        |x| searcher.heuristic(x),
        |x| x.at_goal,
    )?;
    let nodes = searcher.expanded.get();
    // Recover the actions: for each pair of consecutive states, the cheapest step between them.
    let mut result = ProjectionResult {
        sequence: Vec::new(),
        waypoints: Vec::new(),
        step_predictions: Vec::new(),
        total: 0.0,
        default_total: 0.0,
        nodes,
    };
    for pair in states.windows(2) {
        let step = searcher
            .steps(&pair[0])
            .into_iter()
            .filter(|s| s.to == pair[1])
            .min_by_key(|s| (s.micros, s.index))?;
        result.sequence.push(step.index);
        result.waypoints.push(step.end);
        result.step_predictions.push(step.seconds);
        result.total += step.seconds;
    }
    result.default_total = searcher.default_rollout(&root);
    Some(result)
}

/// What one projection request answers: the cheapest plan from the state, and what the plan
/// would be predicted to take if its first step were `keep` instead (the running ApproachPoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectionAnswer {
    pub best: Option<ProjectionResult>,
    /// Predicted time to the goal with `keep` first and the cheapest plan after it, s.
    pub keep_total: Option<f64>,
    /// Search nodes expanded for both, which is what the answer costs.
    pub nodes: usize,
}

impl ProjectionAnswer {
    /// Predicted seconds saved by the best plan over keeping the running step (0 when unknown).
    pub fn gain(&self) -> f64 {
        match (&self.best, self.keep_total) {
            (Some(b), Some(k)) => (k - b.total).max(0.0),
            _ => 0.0,
        }
    }
}

/// The one projection call of a decision: [`project`] from the state, and, when `keep` is given
/// and differs from the best first step, the cost of keeping it. The background modes' search
/// call; synchronous PROJ asks its `Projector` for `project` alone (nothing to keep).
pub fn answer(problem: &ProjectionProblem<'_>, keep: Option<usize>) -> ProjectionAnswer {
    let best = project(problem);
    let mut nodes = best.as_ref().map_or(0, |b| b.nodes);
    let keep_total = match (&best, keep) {
        (Some(b), Some(k)) if b.first() == Some(k) => Some(b.total),
        (Some(_), Some(k)) => {
            let (total, n) = keeping(problem, k);
            nodes += n;
            total
        }
        _ => None,
    };
    ProjectionAnswer {
        best,
        keep_total,
        nodes,
    }
}

/// Predicted time to the goal when expansion `index` is taken first from the problem's state and
/// the cheapest plan after it; and the nodes it took.
fn keeping(problem: &ProjectionProblem<'_>, index: usize) -> (Option<f64>, usize) {
    let config = problem.world.config();
    let path = problem.path;
    if path.points().is_empty() || index >= config.expansions.len() {
        return (None, 0);
    }
    let s0 = problem.s0.clamp(0.0, path.length());
    let Some(here) = path.point_at(s0) else {
        return (None, 0);
    };
    let c = candidate(config, path, problem.goal, s0, index);
    let v_max = problem.world.behaviour().config().dwa.max_speed;
    let features = PathIndex::new(problem.world, path).features(
        Pose2::new(here.x, here.y, problem.theta0),
        s0,
        c.s_end,
    );
    let first = problem.model.predict(&features, c.distance, v_max);
    if c.reaches_goal {
        return (Some(first), 1);
    }
    let (_, theta) = c.end_state(path);
    let rest = project(&ProjectionProblem {
        s0: c.s_end,
        theta0: theta,
        ..*problem
    });
    match rest {
        Some(r) => (Some(first + r.total), r.nodes + 1),
        None => (None, 1),
    }
}
