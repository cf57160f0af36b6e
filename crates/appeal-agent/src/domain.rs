//! APPEAL's navigation domain as an HTN domain (Section 3, Figure 2 left).
//!
//! ```text
//! MDPgoto(x, y)          → [ApproachPoint(T, d), MDPgoto(x, y)]   T 1 m, 2 m or 4 m ahead on the path
//!                        → [ApproachPoint(goal, d)]               when the goal is nearer than that
//!                        → []                                     at the goal
//!                        → [TurnTo(T), Wait(1 s), MDPgoto(x, y)] the way shut by what the map lacks
//! ApproachPoint(x, y, d) → [SetTarget(x, y, d)]                                   default
//!                        → [TurnTo(x, y), SetTarget(x, y, d)]                     alternative 1
//!                        → [MoveBackward(0.3), TurnTo(x, y), SetTarget(x, y, d)]  alternative 2
//! ```
//!
//! MDPgoto is recursive, so under the lazy expansion principle the plan unfolds one ApproachPoint
//! at a time, each from the pose the robot has when it comes up. Which of MDPgoto's expansions is
//! tried first is the expansion policy's choice at that moment; the others are its alternatives.
//! When the trailing MDPgoto of an expansion fails, it has already tried all of its own
//! alternatives from where the robot stands, so the failure is passed up instead of retrying every
//! ancestor — retrying them would multiply the attempts by the depth of the recursion.
//!
//! When the navigation policy leaves no way from the robot to the goal but the static map's does,
//! what shuts the way is what the laser saw and the map does not have: in an office, mostly people
//! standing or walking in a corridor too narrow to pass them. MDPgoto then waits, facing the
//! static map's way 1 m ahead (T) so the laser sees what shut it go, then MDPgoto again, planned
//! afresh from what the world model holds by then — for at most
//! `world_model.wait_for_way` seconds before it fails with `no_path`. A way the static map shuts
//! fails at once.

use crate::expansion::{Candidate, Choice, ExpansionPolicy, Situation, attempt_order, candidates};
use crate::features::{Features, path_features};
use crate::world::World;
use appeal_core::{Failure, Pose2, Vec2};
use appeal_htn::{Domain, ExpandContext, Expansion, Method, NodeId, Status};
use appeal_mdp::{Path, Policy};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fmt;
use std::time::Duration;

/// A ground task of the navigation domain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "task")]
pub enum NavTask {
    /// Go to a goal along the MDP policy (compound).
    #[serde(rename = "MDPgoto")]
    MdpGoto { goal: Vec2 },
    /// Reach an intermediate target point up to a precision (compound). `expansion` is the
    /// distance ahead on the path it was chosen by (1, 2 or 4 m).
    ApproachPoint {
        target: Vec2,
        precision: f64,
        expansion: f64,
    },
    /// Elementary: approach a point with the dynamic window up to a precision.
    SetTarget { target: Vec2, precision: f64 },
    /// Elementary: rotate on the spot towards a point.
    TurnTo { point: Vec2 },
    /// Elementary: drive straight forward.
    MoveForward { distance: f64 },
    /// Elementary: drive straight backward.
    MoveBackward { distance: f64 },
    /// Elementary: stand still for `seconds` (the way is shut by something the map lacks).
    Wait { seconds: f64 },
}

impl NavTask {
    pub fn is_elementary(&self) -> bool {
        !matches!(
            self,
            NavTask::MdpGoto { .. } | NavTask::ApproachPoint { .. }
        )
    }
}

impl fmt::Display for NavTask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NavTask::MdpGoto { goal } => write!(f, "MDPgoto({:.2}, {:.2})", goal.x, goal.y),
            NavTask::ApproachPoint {
                target,
                precision,
                expansion,
            } => write!(
                f,
                "ApproachPoint({:.2}, {:.2}, {:.2}) by {expansion} m",
                target.x, target.y, precision
            ),
            NavTask::SetTarget { target, precision } => {
                write!(
                    f,
                    "SetTarget({:.2}, {:.2}, {:.2})",
                    target.x, target.y, precision
                )
            }
            NavTask::TurnTo { point } => write!(f, "TurnTo({:.2}, {:.2})", point.x, point.y),
            NavTask::MoveForward { distance } => write!(f, "MoveForward({distance:.2})"),
            NavTask::MoveBackward { distance } => write!(f, "MoveBackward({distance:.2})"),
            NavTask::Wait { seconds } => write!(f, "Wait({seconds:.2})"),
        }
    }
}

/// What one expansion of MDPgoto decided, kept for the execution log and the user interface.
#[derive(Clone, Debug)]
pub struct ExpansionRecord {
    /// The MDPgoto node expanded.
    pub node: NodeId,
    /// Which attempt of that node (0 = the policy's choice).
    pub attempt: usize,
    pub now: Duration,
    pub pose: Pose2,
    pub speed: f64,
    /// The optimal path from the pose to the goal.
    pub path: Path,
    pub candidates: Vec<Candidate>,
    /// The candidate expanded.
    pub chosen: Candidate,
    /// The policy's answer (for attempt 0).
    pub choice: Option<Choice>,
    /// The features of the path from the pose to the chosen candidate's end point P.
    pub features: Features,
}

/// The navigation domain for one MDPgoto task, borrowed for one call of the HTN executor.
pub(crate) struct NavDomain<'a> {
    pub world: &'a World,
    /// The MDP navigation policy of the task's goal.
    pub nav_policy: &'a Policy,
    pub pose: Pose2,
    pub speed: f64,
    /// Chooses which of MDPgoto's expansions comes first.
    pub expansion: &'a mut dyn ExpansionPolicy,
    /// Per MDPgoto node, the order of its expansions (fixed by the policy at attempt 0).
    pub orders: &'a mut HashMap<NodeId, Vec<usize>>,
    /// The latest MDPgoto expansion.
    pub last: &'a mut Option<ExpansionRecord>,
    /// Since when MDPgoto has found the way to the goal shut (it waits, up to
    /// `world_model.wait_for_way`); `None` while it has a way.
    pub shut_since: &'a mut Option<Duration>,
}

/// Labels of ApproachPoint's expansions, in order.
pub const APPROACH_METHODS: [&str; 3] = ["default", "turn-then-target", "back-turn-target"];

impl NavDomain<'_> {
    fn expand_goto(
        &mut self,
        goal: Vec2,
        attempt: usize,
        ctx: &ExpandContext<'_, NavTask, Failure>,
    ) -> Expansion<NavTask, Failure> {
        let config = self.world.config();
        if attempt > 0 && trailing_goto_failed(ctx) {
            return Expansion::Exhausted;
        }
        let here = self.pose.position();
        if here.distance(goal) <= config.goal_tolerance {
            return Method::new("arrived", Vec::new()).into();
        }
        let path = match self.nav_policy.path_from_standing(here, STANDING_SNAP) {
            Ok(p) => p,
            Err(_) => return self.wait_for_way(goal, ctx.now),
        };
        *self.shut_since = None;
        let cands = candidates(config, &path, goal);
        let mut choice = None;
        if attempt == 0 {
            let situation = Situation {
                world: self.world,
                nav_policy: self.nav_policy,
                goal,
                pose: self.pose,
                speed: self.speed,
                path: &path,
                candidates: &cands,
                now: ctx.now,
            };
            let c = self.expansion.choose(&situation);
            let first = c.index.min(cands.len() - 1);
            self.orders
                .insert(ctx.id, attempt_order(first, cands.len()));
            choice = Some(c);
        }
        let Some(&index) = self.orders.get(&ctx.id).and_then(|o| o.get(attempt)) else {
            return Expansion::Exhausted;
        };
        let chosen = cands[index];
        let approach = NavTask::ApproachPoint {
            target: chosen.target,
            precision: chosen.precision,
            expansion: chosen.distance,
        };
        let subtasks = if chosen.reaches_goal {
            vec![approach]
        } else {
            vec![approach, NavTask::MdpGoto { goal }]
        };
        let features = path_features(self.world, self.pose, &path, chosen.s_end);
        *self.last = Some(ExpansionRecord {
            node: ctx.id,
            attempt,
            now: ctx.now,
            pose: self.pose,
            speed: self.speed,
            path,
            candidates: cands.clone(),
            chosen,
            choice,
            features,
        });
        Method::new(expansion_label(chosen.distance), subtasks)
            .of(cands.len())
            .into()
    }
}

impl NavDomain<'_> {
    /// MDPgoto found no way to `goal`: while the static map's policy has a way from here and the
    /// way has been shut for less than `world_model.wait_for_way`, the robot faces that way (the
    /// laser looks forward: what shut it is seen, and forgotten when gone) and waits
    /// [`WAIT_STEP`], then MDPgoto plans again; otherwise it fails with `no_path`.
    fn wait_for_way(&mut self, goal: Vec2, now: Duration) -> Expansion<NavTask, Failure> {
        let here = self.pose.position();
        let way_in_map = self
            .world
            .policy(goal)
            .ok()
            .and_then(|p| p.path_from_standing(here, STANDING_SNAP).ok());
        let since = *self.shut_since.get_or_insert(now);
        let waited = now.saturating_sub(since).as_secs_f64();
        let Some(way) = way_in_map else {
            return Expansion::Fail(Failure::NoPath);
        };
        if waited >= self.world.config().world_model.wait_for_way {
            return Expansion::Fail(Failure::NoPath);
        }
        let ahead = way.point_at(WAIT_LOOK.min(way.length())).unwrap_or(goal);
        let subtasks = vec![
            NavTask::TurnTo { point: ahead },
            NavTask::Wait {
                seconds: WAIT_STEP.as_secs_f64(),
            },
            NavTask::MdpGoto { goal },
        ];
        Method::new("wait", subtasks).into()
    }

    /// Whether the policy's path from the robot still passes within [`OFF_THE_WAY`] of `target`.
    fn on_the_way(&self, target: Vec2) -> bool {
        let Ok(path) = self
            .nav_policy
            .path_from_standing(self.pose.position(), STANDING_SNAP)
        else {
            return false;
        };
        let s = path.project(target);
        path.point_at(s)
            .is_some_and(|q| q.distance(target) <= OFF_THE_WAY)
    }
}

/// How far (m) the robot's position may be from a cell the policy can plan from when it lies in
/// an obstacle cell of the policy: one seen there before and not yet cleared from this policy
/// (see [`Policy::path_from_standing`](appeal_mdp::Policy::path_from_standing)). Regression:
/// `a_robot_in_a_stale_obstacle_cell_still_plans` (appeal-lab's `stress_regressions`).
const STANDING_SNAP: f64 = 0.5;

/// How long MDPgoto waits for a shut way before it plans again.
pub const WAIT_STEP: Duration = Duration::from_secs(1);

/// While waiting, the robot faces the static map's way this far ahead (m).
const WAIT_LOOK: f64 = 1.0;

/// An ApproachPoint target farther than this from the policy's path (m) is off the way.
const OFF_THE_WAY: f64 = 1.0;

fn expansion_label(distance: f64) -> String {
    format!("{distance} m")
}

/// Whether the previous attempt of the node being expanded failed in its trailing MDPgoto (rather
/// than in its own ApproachPoint).
fn trailing_goto_failed(ctx: &ExpandContext<'_, NavTask, Failure>) -> bool {
    let Some(node) = ctx.plan.get(ctx.id) else {
        return false;
    };
    let Some(prev) = node.attempts().last() else {
        return false;
    };
    prev.children.iter().any(|&c| {
        ctx.plan.get(c).is_some_and(|n| {
            matches!(n.task(), NavTask::MdpGoto { .. }) && matches!(n.status(), Status::Failed(_))
        })
    })
}

impl Domain for NavDomain<'_> {
    type Task = NavTask;
    type Failure = Failure;

    fn is_elementary(&self, task: &NavTask) -> bool {
        task.is_elementary()
    }

    fn expand(
        &mut self,
        task: &NavTask,
        attempt: usize,
        ctx: &ExpandContext<'_, NavTask, Failure>,
    ) -> Expansion<NavTask, Failure> {
        match *task {
            NavTask::MdpGoto { goal } => self.expand_goto(goal, attempt, ctx),
            NavTask::ApproachPoint {
                target, precision, ..
            } => {
                let set = NavTask::SetTarget { target, precision };
                let turn = NavTask::TurnTo { point: target };
                let back = NavTask::MoveBackward {
                    distance: self.world.config().backoff_distance,
                };
                // An alternative comes up after the previous one failed; meanwhile the policy may
                // have been replanned round what stopped the robot (a gap shut, a box seen). A
                // target the policy no longer leads through is not worth another try: fail, and
                // MDPgoto expands anew on the new policy.
                if attempt > 0 && !self.on_the_way(target) {
                    return Expansion::Exhausted;
                }
                let subtasks = match attempt {
                    0 => vec![set],
                    1 => vec![turn, set],
                    2 => vec![back, turn, set],
                    _ => return Expansion::Exhausted,
                };
                Method::new(APPROACH_METHODS[attempt], subtasks)
                    .of(APPROACH_METHODS.len())
                    .into()
            }
            // Elementary tasks are never expanded.
            _ => Expansion::Exhausted,
        }
    }

    fn no_method(&self, task: &NavTask) -> Failure {
        match task {
            NavTask::MdpGoto { .. } => Failure::NoPath,
            _ => Failure::Blocked,
        }
    }
}

/// A domain that only answers `is_elementary`, for creating plans.
pub(crate) struct Classifier;

impl Domain for Classifier {
    type Task = NavTask;
    type Failure = Failure;
    fn is_elementary(&self, task: &NavTask) -> bool {
        task.is_elementary()
    }
    fn expand(
        &mut self,
        _: &NavTask,
        _: usize,
        _: &ExpandContext<'_, NavTask, Failure>,
    ) -> Expansion<NavTask, Failure> {
        Expansion::Exhausted
    }
    fn no_method(&self, _: &NavTask) -> Failure {
        Failure::NoPath
    }
}
