//! ROS 2 robots over zenoh: appeal's execution layer drives a robot in another process (or on
//! another machine) through the topics a ROS 2 robot already has.
//!
//! * [`keys`] owns every key expression (zenoh-bridge-ros2dds's format, optional namespace).
//! * [`session`] opens a zenoh session from flags (`--zenoh`, `--listen`, `--zenoh-config`),
//!   multicast scouting off.
//! * [`wire`] turns an [`appeal_core::Observation`] into `scan`, `odom`, `tf`, `clock` messages and
//!   back, with `appeal_ros`'s CDR and conversions (no second CDR path). [`wire::RosWire`] puts an
//!   in-process robot through the same bytes, so an in-process run and a run over zenoh see the
//!   same observations.
//! * [`ZenohRobot`] implements [`appeal_core::Robot`] on those topics.
//! * [`server`] serves any [`appeal_core::Robot`] (the simulator) as a ROS 2-style robot: real
//!   time, faster (`speed`), or lock-step, with a cmd_vel watchdog.
//! * [`projection`] answers plan projection requests for an execution layer elsewhere
//!   (`appeal projection serve`), and is that execution layer's [`RemoteProjector`], falling back
//!   to the local search when no answer comes in time.
//!
//! # Decisions
//! * **Sync over async.** `Robot` is synchronous; zenoh 1.x runs its own runtime and offers a
//!   blocking API (`Wait`). Subscribers are callbacks that decode into a mutex-protected inbox and
//!   wake a condvar; `observe`/`advance` wait on it with wall-clock deadlines, so nothing blocks
//!   forever and no tokio runtime is needed here.
//! * **Robot time.** With a `clock` topic (ROS `use_sim_time`) robot time is the latest clock;
//!   without one it is the wall clock since the connection. `advance(dt)` waits until robot time
//!   reaches the last observation's stamp + `dt`.
//! * **Safety.** A zero twist is published when the robot is dropped (the execution layer ends,
//!   fails or panics) and when an interrupt flag (set by the binary's Ctrl-C handler) is seen; the
//!   server stops the robot when cmd_vel has not arrived for its watchdog time.
//! * **Collisions** are not carried: ROS 2 has no standard bumper message. A ROS robot stops on
//!   its bumper itself; the execution layer sees it stop.

pub mod keys;
pub mod projection;
pub mod robot;
pub mod server;
pub mod session;
pub mod wire;

pub use keys::{Keys, Topic};
pub use projection::{ProjectionService, RemoteProjector, serve_projection};
pub use robot::{RobotError, RobotOptions, TimeSource, ZenohRobot};
pub use server::{Pace, ServerOptions, ServerReport, serve};
pub use session::{Mode, SessionOptions};
/// The session type callers hand to [`ZenohRobot`] and [`RemoteProjector`].
pub use zenoh::Session;

use std::path::PathBuf;
use thiserror::Error;

/// Setting up or using zenoh failed.
#[derive(Debug, Error)]
pub enum ZenohError {
    #[error("zenoh config file {path}: {message}")]
    ConfigFile { path: PathBuf, message: String },
    #[error("zenoh setting `{key}`: {message}")]
    Setting { key: String, message: String },
    #[error("bad zenoh endpoint `{endpoint}` (expected e.g. tcp/127.0.0.1:7447): {message}")]
    Endpoint { endpoint: String, message: String },
    #[error(
        "bad namespace `{0}`: use chunks of letters, digits, `_`, `-` separated by `/`, e.g. bot1"
    )]
    Namespace(String),
    #[error("cannot open the zenoh session ({what}): {message}")]
    Open { what: String, message: String },
    #[error("zenoh {action} on `{key}`: {message}")]
    Io {
        action: &'static str,
        key: String,
        message: String,
    },
    #[error("encoding {topic}: {message}")]
    Encode {
        topic: &'static str,
        message: String,
    },
}
