//! MDP path planning for APPEAL's execution layer: the navigation policy of an MDPgoto task.
//!
//! "Whenever a new MDPgoto task is inserted into the plan, the robot computes an optimal
//! navigation policy for the given task based on MDP planning using a grid map of the
//! environment. When the MDPgoto task is expanded into an ApproachPoint, an optimal path is
//! computed from the policy" (Belker, Hammel & Hertzberg, Section 3). This crate is that
//! planner, after the RHINO planner APPEAL inherits (Thrun et al.):
//!
//! - [`CostMap`]: the grid inflated by the robot radius, with step costs that prefer clearance
//!   from walls ([`CostMapConfig`]); or the plain shortest-path map of the MovingAI benchmarks.
//! - [`PolicySolver`]: the MDP's solution for a goal — exact Dijkstra for deterministic moves
//!   (the default; a bucket queue over values quantised to half a cell, which is exact because
//!   no move is cheaper than a cell), Gauss–Seidel value iteration when moves slip
//!   ([`ValueIterationConfig`]). Both give a [`Policy`].
//! - [`Policy`]: value and action per cell; [`Policy::path_from`] follows it from any start to a
//!   smoothed world-frame [`Path`] with arc-length queries; [`Policy::add_obstacles`] repairs it
//!   when the laser shows an unexpected obstacle.
//! - [`movingai`]: the `.map`/`.scen` benchmark formats and a checker that reproduces their
//!   optimal lengths, with the planner's Dijkstra or with jump point search on the same cost map.
//!
//! Figures on the Willow Garage map (1165 × 945 cells, 353 k traversable), one core, from
//! `cargo bench -p appeal-mdp --bench policy`: a policy in about 15 ms of CPU time, 6–7× faster
//! than the `pathfinding` crate's `dijkstra_all` on the same grid and costs; a path in under a
//! microsecond per metre; a local repair after a new obstacle in about 1 ms.
//!
//! Errors ([`PlanError`]) are raised before the robot moves: a goal or start off the map, in an
//! obstacle or too close to one (with the nearest usable point), or unreachable.

mod costmap;
mod dijkstra;
mod error;
mod extract;
mod jps;
mod moves;
pub mod movingai;
mod params;
mod path;
mod policy;
mod radix_heap;
mod value_iteration;

pub use costmap::{CostChange, CostMap, CostModel};
pub use dijkstra::RepairStats;
pub use error::{Blocked, ConfigError, Endpoint, PlanError};
pub use moves::Move;
pub use params::{CostMapConfig, PolicySolver, ValueIterationConfig};
pub use path::{Path, PathPartsError};
pub use policy::{Policy, Replan};
pub use value_iteration::SweepStats;
