//! What `appeal serve` is started with, checked once before anything runs.

use crate::access::Access;
use crate::learning::Learning;
use appeal_agent::{AgentConfig, CostModel, ProjectionMode};
use appeal_core::Pose2;
use appeal_map::{Goal, OccupancyGrid};
use appeal_sim::SimConfig;
use std::sync::Arc;
use std::time::Duration;

/// Limits on what viewers may send, how many may watch and how long they may stall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest HTTP request body, bytes. Default 16 KiB (a command is well under 200 bytes).
    pub body_bytes: usize,
    /// Largest WebSocket command answered with an error, bytes. Default 16 KiB.
    pub message_bytes: usize,
    /// Largest WebSocket message at all; bigger ones close the connection. Default 1 MiB.
    pub hard_message_bytes: usize,
    /// Most viewers connected at once. Default 128.
    pub max_viewers: usize,
    /// Messages waiting to be written to one viewer; when full, new frames for that viewer are
    /// dropped (and counted) so a slow viewer never holds anything up. Default 4.
    pub viewer_queue: usize,
    /// A viewer that accepts nothing for this long is disconnected. Default 10 s.
    pub stall_timeout: Duration,
    /// Most tasks waiting in the queue. Default 100.
    pub max_queue: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            body_bytes: 16 * 1024,
            message_bytes: 16 * 1024,
            hard_message_bytes: 1024 * 1024,
            max_viewers: 128,
            viewer_queue: 4,
            stall_timeout: Duration::from_secs(10),
            max_queue: 100,
        }
    }
}

/// Everything the server needs: the map, the robot, the execution layer and the web settings.
#[derive(Clone)]
pub struct ServeOptions {
    /// The map the robot plans on (and the simulator's static world).
    pub grid: OccupancyGrid,
    /// A name for the map on the page (the YAML file's name, or `generated office`).
    pub map_name: String,
    /// Named goals offered on the page.
    pub goals: Vec<Goal>,
    /// The robot's true start pose; the pose estimate starts there too.
    pub start: Pose2,
    /// The execution layer's configuration.
    pub agent: AgentConfig,
    /// The simulator's configuration (robot, laser, noise, people and boxes).
    pub sim: SimConfig,
    /// Seed of the simulator's noise, boxes and people and of RANDOM.
    pub seed: u64,
    /// The expansion policy at start (see [`crate::make_policy`]).
    pub policy: String,
    /// The cost model of the projecting policies (e.g. `appeal_agent::LearnedModel::load`).
    pub model: Option<Arc<dyn CostModel>>,
    /// PROJ at each expansion (synchronous, the default: at 10–50 × real time a worker thread
    /// on the wall clock would fall behind) or on a worker thread while the robot drives.
    pub projection: ProjectionMode,
    /// Simulated seconds per wall-clock second at start. Default 1.
    pub speed: f64,
    /// Start with the simulation paused. Default false.
    pub paused: bool,
    /// State messages per second to every viewer, 10..=60. Default 20.
    pub publish_hz: f64,
    pub limits: Limits,
    /// The access token, read-only viewing and allowed origins. Default: open, for 127.0.0.1.
    pub access: Access,
    /// Record what the page's robot does as MCAP, as `appeal run --record` does. Default: none.
    pub record: Option<RecordTo>,
    /// Learn while working: every policy comes from it, it is told when a task ended, and its
    /// status is shown on the page. Default: none (the policies of [`crate::make_policy`]).
    pub learning: Option<Arc<dyn Learning>>,
}

/// Where and how to record the page's robot. The recording is finished when the server is
/// stopped with [`crate::Server::stop_robot`] (Ctrl-C in [`crate::serve_blocking`]).
#[derive(Clone, Debug)]
pub struct RecordTo {
    pub path: std::path::PathBuf,
    pub options: appeal_record::RecordOptions,
    /// The command line, kept in the recording for people.
    pub command: Vec<String>,
    /// The cost model file's text, kept in the recording.
    pub model: Option<String>,
}

impl ServeOptions {
    /// Options with the defaults: DEFAULT policy, real time, 20 Hz, seed 0.
    pub fn new(grid: OccupancyGrid, goals: Vec<Goal>, start: Pose2) -> Self {
        ServeOptions {
            grid,
            map_name: "map".into(),
            goals,
            start,
            agent: AgentConfig::default(),
            sim: SimConfig::default(),
            seed: 0,
            policy: "default".into(),
            model: None,
            projection: ProjectionMode::Synchronous,
            speed: 1.0,
            paused: false,
            publish_hz: 20.0,
            limits: Limits::default(),
            access: Access::default(),
            record: None,
            learning: None,
        }
    }
}
