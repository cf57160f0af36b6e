//! Where the robot is and what has changed around it: APPEAL's localization and map update.
//!
//! "The middle, execution, layer contains the modules for localization, map update, path planning
//! and plan execution" (APPEAL, Section 2), and it "integrates the pose estimation computed by the
//! localization component, the continuously updated environment map and the status information of
//! the behavioral system into a global world model" (Section 3). Both are taken from RHINO: Monte
//! Carlo localization (Fox, Burgard, Dellaert & Thrun 1999, the paper's \[11\]) and occupancy grid
//! mapping (Thrun 1998, \[26\]). This crate implements them on appeal's vocabulary:
//!
//! - [`MonteCarloLocalizer`] ([`mcl`]): the particle filter, with the odometry motion model
//!   ([`motion`]), the likelihood-field and beam measurement models ([`field`]), low-variance and
//!   KLD resampling ([`resample`]), random particle injection, clustered estimates ([`estimate`]);
//!   configured by [`MclConfig`].
//! - [`carmen`]: CARMEN log files (`ROBOTLASER1`, `FLASER`, `ODOM`), the format of the classic
//!   robot mapping data sets.
//! - [`mapping`]: occupancy grid mapping with known poses — log-odds, an inverse sensor model, ray
//!   traversal ([`raytrace`]) — which builds a map_server map from a log; [`replay`] turns a
//!   corrected log into drifting odometry and observations to localize on.
//! - [`map_update`]: [`MapUpdate`], the execution layer's live layer over the static map: which
//!   cells the laser shows occupied that the map has free (a box in the corridor), and which of
//!   those are free again.
//!
//! Everything is sans-IO except the file readers, deterministic for a seed, and never reads a
//! clock.

pub mod carmen;
mod error;
pub mod estimate;
pub mod field;
pub mod map_update;
pub mod mapping;
pub mod mcl;
pub mod motion;
mod params;
pub mod raytrace;
pub mod replay;
pub mod resample;

pub use carmen::{CarmenError, CarmenLog, FLaser, Odom, Record, RobotLaser, load_log, read_log};
pub use error::{LocalizationError, ParamsError};
pub use estimate::{Estimate, Particle};
pub use map_update::{Changes, MapUpdate, MapUpdateConfig};
pub use mapping::{LogOddsGrid, MappingConfig, MappingError, build_map};
pub use mcl::MonteCarloLocalizer;
pub use params::{
    BeamSkipConfig, KldConfig, LocalResetConfig, LostConfig, MAX_PARTICLES, MclConfig,
    MeasurementModel, MotionConfig, RecoveryConfig, SensorConfig, StartSpread,
};
pub use replay::{OdometryNoise, noisy_odometry};
