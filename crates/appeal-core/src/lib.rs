//! The vocabulary every layer of appeal shares.
//!
//! APPEAL (Belker, Hammel, Hertzberg) splits a robot controller into a behaviour layer, an execution
//! layer and a deliberation layer. They talk about the same things — poses, velocities, laser scans,
//! robot time — and they reach the world through one seam, the [`Robot`] trait. Those live here so
//! that no layer has to depend on another just to name a pose, and so that a simulator and a real
//! robot can implement the same trait.
//!
//! Conventions (the same everywhere in appeal): 2-D, `f64`, SI units, radians; x forward, y left,
//! θ counter-clockwise in (−π, π]. Time is robot time, a [`std::time::Duration`] since the robot
//! started; no decision anywhere reads the wall clock.

mod failure;
mod geometry;
mod parse;
mod robot;
mod scan;
mod twist;

pub use failure::Failure;
pub use geometry::{Pose2, Vec2, normalize_angle};
pub use parse::ParseGeometryError;
pub use robot::{Observation, Robot, RobotEvent, RobotLimits};
pub use scan::LaserScan;
pub use twist::Twist;
