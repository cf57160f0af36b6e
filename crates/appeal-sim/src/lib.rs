//! appeal-sim: the simulated Pioneer II-class robot that every experiment in appeal is measured on.
//!
//! APPEAL's experiments measure how long the robot takes, so the simulator must behave like a real
//! robot — a differential drive that accelerates, turns on arcs, stops at walls, sees with a noisy
//! laser and dead-reckons with drifting odometry — and it must be fast, because the learning and
//! projection experiments drive thousands of runs. [`SimRobot`] implements the
//! [`appeal_core::Robot`] seam, so the execution layer cannot tell it from a real robot; ground
//! truth is only available through its inherent methods.
//!
//! # Using it
//!
//! ```
//! use appeal_core::{Pose2, Robot, Twist};
//! use appeal_sim::{SimConfig, SimRobot, scenario};
//! use std::time::Duration;
//!
//! let map = scenario::peer_office(0.1, 1);
//! let config = SimConfig::default(); // or SimConfig::load("SIM.toml")?
//! let mut robot = SimRobot::builder(&map, &config)
//!     .start(scenario::PEER_START)
//!     .seed(7)
//!     .keep_clear(&[appeal_core::Vec2::new(2.5, 10.0)])
//!     .build()?;
//! for _ in 0..20 {
//!     let obs = robot.observe()?; // stamp, odometry, velocity, scan, events
//!     assert_eq!(obs.scan.ranges.len(), 181);
//!     robot.command(Twist::new(0.5, 0.0))?;
//!     robot.advance(Duration::from_millis(100))?;
//! }
//! assert!(robot.true_pose().y > 5.5);
//! # Ok::<(), appeal_sim::SimError>(())
//! ```
//!
//! # What is simulated
//!
//! - **Drive** ([`kinematics`]): exact arcs per physics step; commands clamped to the velocity
//!   limits and ramped at the accelerations ([`RobotConfig`]).
//! - **Collisions**: the robot's disc against the map's occupied and unknown cells, the boxes and
//!   the people. A collision stops the robot at the last free pose and is reported as
//!   [`appeal_core::RobotEvent::Collision`] in the next observation; the robot never overlaps an
//!   obstacle.
//! - **Laser** ([`LaserConfig`]): a SICK LMS 200 at the robot's centre, cast exactly against the
//!   true world's cells — a whole scan at once against the edges between blocked and free cells,
//!   or, on ragged maps, beam by beam by sphere tracing on a distance field finished by a cell
//!   walk ([`raycast`]) — plus ray–circle intersection for people; Gaussian range noise and
//!   optional dropouts.
//! - **Odometry and actuation noise** ([`NoiseConfig`]).
//! - **The world differs from the map** ([`WorldConfig`], the `WORLD.toml` format in
//!   [`WorldFile`]): boxes left in corridors and doorways, never cutting the map apart; people
//!   walking between random points.
//!
//! # Speed
//!
//! One 10 Hz control period (one 181-beam scan plus ten 10 ms physics steps) on the ir-sim peer's
//! 40 × 20 m office at 0.1 m costs about 2.8 µs of CPU (≈ 36,000× real time for the simulator
//! alone; it was 9.2 µs with the per-beam walk, `examples/sim_profile.rs` times both parts and
//! other maps, `examples/irsim_compare.rs` the peer, `benches/sim.rs` the parts under criterion):
//! the scan about 1.5 µs (edge casting, see the `edges` module), its range noise 0.6 µs, physics
//! with odometry noise and collision checks 0.55 µs. A generated office at 0.05 m costs 3.4 µs.
//! People add their path planning, an A* per trip ([`PeopleConfig`]): five people on the peer's
//! office about 5 µs per period. Building a robot costs 0.8 ms on the peer's office (distance
//! transform, edge index), 2.9 ms with boxes and people (their walkable region and moves).
//!
//! # Determinism
//!
//! Same map, config, start, keep-clear points and seed → the same trace, bit for bit. No wall
//! clock, no global RNG: boxes, people, laser, odometry and actuation each draw from their own
//! ChaCha8 stream of the seed, so switching one source off leaves the others' sequences unchanged.

mod astar;
mod boxes;
mod config;
mod edges;
mod error;
pub mod faults;
mod gauss;
pub mod kinematics;
mod laser;
mod odometry;
mod people;
mod quad_heap;
pub mod raycast;
mod rng;
mod robot;
pub mod scenario;
mod world;
mod world_config;

pub use boxes::JITTER as BOX_JITTER;
pub use config::{LaserConfig, NoiseConfig, RobotConfig, SimConfig};
pub use error::{ConfigError, SimError};
pub use faults::{Fault, FaultEffect, FaultRecord};
pub use people::Person;
pub use robot::{SimRobot, SimRobotBuilder};
pub use world::BoxObstacle;
pub use world_config::{BoxPlacement, BoxesConfig, PeopleConfig, WorldConfig, WorldFile};
