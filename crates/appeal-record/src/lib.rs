//! MCAP recordings of appeal runs.
//!
//! Robot teams look at runs in Foxglove or with `ros2 bag`, so a recording is an MCAP file
//! (rosbag2's default storage) with profile `ros2`: the robot's streams as ROS 2 messages
//! (schema encoding `ros2msg`, message encoding `cdr`, encoded by `appeal-ros`, the one CDR path of
//! the project), and the execution layer's own records (ApproachPoints, decisions, plan trees,
//! task reports) on JSON channels (schemaless: rosbags rejects files with `jsonschema` schemas; the
//! record type is in the channel metadata, `appeal_type`). It is chunked, zstd-compressed and has a summary section and
//! message indexes, so tools can seek.
//!
//! A recording also carries what is needed to run it again ([`RecordedRun`]: map, goals,
//! configs, seed, policy, model), so `appeal replay` can re-simulate and compare decisions — a
//! regression check that needs nothing but the file.
//!
//! * [`Recorder`]: fed once per control step, observer-style; never influences the run (it only
//!   reads, and its errors are kept until [`Recorder::finish`]).
//! * [`Recording`]: reads a file back (channels, counts, duration, tasks, decisions, the run).
//! * [`Decision`] and [`first_divergence`]: the decision sequence replay compares.

mod decision;
mod meta;
mod reader;
mod writer;

pub use decision::{Decision, Divergence, first_divergence};
pub use meta::{RUN_ATTACHMENT, RecordedRun, RunSource, RunSpec};
pub use reader::{ChannelInfo, Recording, RecordingInfo};
pub use writer::{RecordOptions, Recorder};

use std::path::PathBuf;
use thiserror::Error;

/// Topics of a recording.
pub mod topics {
    pub const SCAN: &str = "/scan";
    pub const ODOM: &str = "/odom";
    pub const CMD_VEL: &str = "/cmd_vel";
    pub const TF: &str = "/tf";
    pub const MAP: &str = "/map";
    pub const PLAN: &str = "/plan";
    pub const TARGET: &str = "/appeal/target";
    pub const ALTERNATIVES: &str = "/appeal/alternatives";
    pub const DECISIONS: &str = "/appeal/decisions";
    pub const APPROACH_POINTS: &str = "/appeal/approach_points";
    pub const TASKS: &str = "/appeal/tasks";
    pub const PLAN_TREES: &str = "/appeal/plan_trees";
}

/// The frame of the true pose (simulation only): a sibling of the estimate under `map`.
pub const TRUTH_FRAME: &str = "truth/base_link";

/// Why a recording could not be written or read.
#[derive(Debug, Error)]
pub enum RecordError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path} exists; pass --force to overwrite it")]
    Exists { path: PathBuf },
    #[error("{path}: not a valid MCAP file: {message}")]
    Mcap { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Content { path: PathBuf, message: String },
    #[error("cannot convert for ROS: {0}")]
    Convert(#[from] appeal_ros::convert::ConvertError),
    #[error("cannot encode a ROS message: {0}")]
    Cdr(#[from] appeal_ros::CdrError),
}
