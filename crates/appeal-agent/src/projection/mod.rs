//! Plan projection (Section 4): search for the best sequence of ApproachPoints with a learned
//! cost model, and expand the first action of the cheapest one.
//!
//! The search problem, as the paper states it:
//! - **initial state**: the robot's state when the search starts;
//! - **successors**: for each of MDPgoto's expansions (1, 2, 4 m), the target T that far ahead on
//!   the optimal path, and the state after ApproachPoint(T, d): the first point P on the path at
//!   most d from T, facing T (Figure 2, right);
//! - **cost**: the cost model's predicted duration, from the path features of the stretch to P —
//!   the same features the model was learned from ([`crate::features`]);
//! - **goal test**: a state close enough to MDPgoto's goal.
//!
//! Every projected state lies on the optimal path from the robot (the optimal path from a point of
//! the optimal path is its own suffix), so a state is an arc length `s` on that one path plus the
//! heading facing the last target. States are merged when their arc lengths agree within
//! [`ProjectionConfig::position_tolerance`] and their headings within
//! [`ProjectionConfig::heading_tolerance`]. The search is A* (the `pathfinding` crate's, generic
//! over closures) with the admissible heuristic "remaining path length at top speed"; every
//! prediction is floored at that bound, so the heuristic never overestimates.
//!
//! PROJ(k) allows every expansion within the horizon k and only the default expansion beyond it;
//! PROJ has no horizon. The search runs again at every MDPgoto expansion.
//!
//! [`ProjectionPolicy`] is the expansion policy built on it: synchronous (the search runs when
//! MDPgoto is expanded and the robot stands still for its robot-time cost), or while the robot
//! drives — deterministic in robot time (background) or on a worker thread (asynchronous) — with
//! the running ApproachPoint swapped for a better one when the answer finds it: [`answer`] is
//! their search call (the best plan and the cost of keeping the running step). Synchronous
//! searches go through a [`Projector`]: in this process by default, or a remote service
//! (appeal-zenoh) with the local search as its fallback.

mod backend;
mod policy;
mod search;
mod worker;

pub use backend::{LocalProjector, Projected, ProjectedBy, Projector};
pub use policy::{ProjectionMode, ProjectionPolicy};
pub use search::{
    ProjectionAnswer, ProjectionConfig, ProjectionProblem, ProjectionResult, SECONDS_PER_NODE,
    answer, project,
};
