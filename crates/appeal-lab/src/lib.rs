//! appeal-lab: the experiments of the paper's Section 5 and the statistics to judge them.
//!
//! Contents:
//! - [`scenario`]: a map, goals, the simulated world and the execution layer's world model, set up
//!   for the robot's limits.
//! - [`mission`]: one robot driving a goal sequence with one expansion policy, through the one
//!   control loop ([`appeal_agent::run`]); [`drive_mission`] takes any [`appeal_core::Robot`].
//! - [`atomic`]: every output file is written whole or not at all.
//! - [`collect`]: training data from RANDOM expansions between random goals.
//! - [`online`]: learning while working — examples from every ApproachPoint, refits in robot
//!   time, ε-greedy exploration (the L of APPEAL); [`learning_curve`] measures what it buys.
//! - [`errands`]: delivery rounds ordered as given, by nearest neighbour or by projected time, and
//!   their comparison on the simulator.
//! - [`experiment`]: the paper's experiments — collect, learn, evaluate, test, report.
//! - [`stress`]: reliability over many random tasks among boxes and people, each failure with the
//!   command that reproduces it.
//! - [`pictures`]: trajectories and failed tasks drawn over the map.
//! - [`stats`]: the randomized paired t-test (Cohen 1995), the paired t-test, confidence intervals,
//!   and the table of pairwise significance probabilities (the paper's Table 1).

pub mod atomic;
pub mod calibration;
pub mod collect;
pub mod collect_store;
pub mod errands;
pub mod experiment;
pub mod fault_stats;
pub mod faults;
pub mod learning_curve;
pub mod mission;
pub mod online;
pub mod pictures;
pub mod scenario;
#[warn(missing_docs)]
pub mod stats;
pub mod stress;

pub use mission::{
    MissionOptions, MissionResult, TrajectoryPoint, drive_mission, drive_mission_observed,
    run_mission, run_mission_observed, run_mission_with_faults,
};
pub use scenario::{Scenario, ScenarioError};
