//! appeal-lab: the experiments of the paper's Section 5 and the statistics to judge them.
//!
//! Contents:
//! - [`scenario`]: a map, goals, the simulated world and the execution layer's world model.
//! - [`collect`]: training data from RANDOM expansions between random goals.
//! - [`experiment`]: the paper's experiments — collect, learn, evaluate, test, report.
//! - [`mission`]: one robot driving a goal sequence with one expansion policy.
//! - [`stats`]: the randomized paired t-test (Cohen 1995), the paired t-test, confidence intervals,
//!   and the table of pairwise significance probabilities (the paper's Table 1).

pub mod collect;
pub mod experiment;
pub mod fault_stats;
pub mod faults;
pub mod mission;
pub mod pictures;
pub mod scenario;
#[warn(missing_docs)]
pub mod stats;
pub mod stress;

pub use mission::{
    MissionOptions, MissionResult, TrajectoryPoint, run_mission, run_mission_with_faults,
};
pub use scenario::{Scenario, ScenarioError};
