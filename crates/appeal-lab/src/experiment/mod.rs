//! The paper's Section 5 as reproducible experiments.
//!
//! An experiment file ([`ExperimentConfig`], `experiments/*.toml`) names a scenario and a tour of
//! goal points, how much training data to collect with RANDOM expansions, how to learn the cost
//! model, and which methods (DEFAULT, CODED, PROJ(1), PROJ) to compare over how many runs.
//! [`run_experiment`] does it all; [`report`] writes the tables, pictures and the report. Methods
//! are compared only on the tasks every method completed, and not at all when one fails more
//! than `stats.max_failure_rate` of its tasks (see [`pipeline`]).

pub mod checkpoint;
pub mod config;
pub mod method;
pub mod pipeline;
pub mod record;
pub mod report;

pub use config::{
    ExperimentConfig, ExperimentConfigError, OnlineSection, OnlineStart, RobotProcess,
};
pub use method::Method;
pub use pipeline::{
    Comparison, ExperimentError, ExperimentResult, Overrides, Progress, Silent, Stage, TourRobot,
    run_experiment, run_experiment_in,
};
