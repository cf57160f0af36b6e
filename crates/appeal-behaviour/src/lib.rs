//! APPEAL's behaviour layer: the dynamic window approach extended by local planning, and the
//! elementary tasks the execution layer runs.
//!
//! "The lowest, behavioral, layer contains […] a behavioral system, which extends the dynamic
//! window approach [Fox, Burgard, Thrun 1997] by local planning [Belker & Schulz 2002]. The robot
//! approaches local target points while avoiding collisions with unexpected or dynamic obstacles."
//! (APPEAL, Section 2.)
//!
//! - [`dwa`]: the dynamic window (reachable velocities, admissible velocities, objective).
//! - [`local_plan`]: a small grid around the robot, from the scan and the map, with a path to the
//!   target that gives the dynamic window an intermediate heading point around blockages.
//! - [`task`]: the [`ElementaryTask`] trait, [`Perception`] and [`TaskStatus`]; the tasks
//!   [`SetTarget`], [`TurnTo`], [`MoveForward`] and [`MoveBackward`]; and [`Wait`], standing
//!   still while a way people shut opens again.
//! - [`trace`]: the per-control-step record every driving command writes.
//! - [`runner`]: one task against a [`appeal_core::Robot`] until it ends (drive, tests, bench).
//!
//! # Using it
//!
//! Build a [`BehaviourContext`] once per map (it precomputes the map's distance field and the arc
//! tables), then run one task at a time, ticking it once per control period (10 Hz):
//!
//! ```
//! use appeal_behaviour::{BehaviourConfig, BehaviourContext, ElementaryTask, Perception, SetTarget, TaskStatus};
//! use appeal_core::{LaserScan, Pose2, Twist, Vec2};
//! use appeal_map::{Occupancy, OccupancyGrid};
//! use std::time::Duration;
//!
//! let map = OccupancyGrid::filled(100, 100, 0.1, Pose2::IDENTITY, Occupancy::Free);
//! let mut config = BehaviourConfig::default();
//! config.dwa = config.dwa.limited_to(0.75, 100f64.to_radians()); // the robot's own limits win
//! let ctx = BehaviourContext::new(&map, config)?;
//! let mut task = SetTarget::new(Vec2::new(8.0, 5.0), 0.2); // SetTarget(x, y, d)
//! let scan = LaserScan { angle_min: -1.57, angle_increment: 0.0174, range_max: 8.0, ranges: vec![8.0; 181] };
//! let p = Perception { stamp: Duration::ZERO, pose: Pose2::new(2.0, 5.0, 0.0), velocity: Twist::STOP, scan: &scan, events: &[] };
//! match task.tick(&ctx, &p) {
//!     TaskStatus::Running(cmd) => assert!(cmd.v > 0.0), // send to the robot until the next tick
//!     other => panic!("{other:?}"),
//! }
//! # Ok::<(), appeal_behaviour::ConfigError>(())
//! ```
//!
//! # What shapes the time an ApproachPoint takes
//!
//! The experiments measure how long the robot needs, so the layer behaves like a Pioneer on a
//! real dynamic window: accelerations bound every change of velocity; SetTarget limits the speed
//! so the robot could stop within the remaining distance to its target (it does not know the next
//! one), so near targets cost speed; the heading term looks at where the robot would stop, so it
//! slows before a target and cuts the corner towards a far one; local planning takes it round
//! obstacles the straight line runs into.
//!
//! # Speed
//!
//! A decision costs a few microseconds: the window is cut from a lattice whose arcs are
//! tabulated once ([`arcs`]); arcs are sphere-traced through the map's interpolated distance
//! field ([`clearance`]) rather than tested against every scan point; only the scan points the
//! map does not explain are checked, analytically, arc by arc ([`scan_points`]); local planning
//! runs only when the line to the target is not clear, at most once per `replan_period`, on a
//! distance transform of its grid. `benches/closed_loop.rs` measures the whole closed loop with
//! the simulator.
//!
//! Everything is sans-IO and deterministic: time is the robot's (`Perception::stamp`), nothing
//! reads a clock or a global RNG. Every number that shapes the behaviour is in
//! [`BehaviourConfig`] with its source.

pub mod arcs;
pub mod clearance;
pub mod config;
pub mod context;
pub mod dwa;
mod fastmath;
pub mod local_plan;
mod move_straight;
pub mod runner;
pub mod scan_points;
mod set_target;
pub mod task;
pub mod trace;
mod turn_to;
mod wait;

pub use clearance::ClearanceMap;
pub use config::{BehaviourConfig, ConfigError, DwaConfig, LocalPlanConfig, TaskConfig};
pub use context::BehaviourContext;
pub use dwa::{DwaDecision, DynamicWindow};
pub use local_plan::{LocalPlan, LocalPlanner};
pub use move_straight::{MoveBackward, MoveForward};
pub use runner::{TaskOutcome, run_task};
pub use set_target::SetTarget;
pub use task::{ElementaryTask, Perception, TaskStatus, current_velocity};
pub use turn_to::TurnTo;
pub use wait::Wait;
