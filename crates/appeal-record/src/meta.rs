//! What a recording keeps to run itself again.
//!
//! The run attachment is JSON (configs as their serde form, floats round-trip exactly); the map
//! cells travel beside it zstd-compressed, because `/map` narrows the resolution to `f32` and the
//! replay must see the very grid the run saw.

use appeal_agent::AgentConfig;
use appeal_map::{Goal, GridGeometry, OccupancyGrid};
use appeal_sim::SimConfig;
use serde::{Deserialize, Serialize};

/// Attachment names.
pub const RUN_ATTACHMENT: &str = "appeal/run.json";
pub(crate) const CELLS_ATTACHMENT: &str = "appeal/map_cells.i8.zst";
pub(crate) const MODEL_ATTACHMENT: &str = "appeal/model.json";
pub(crate) const RUN_FORMAT: &str = "appeal-recording";
pub(crate) const RUN_VERSION: u32 = 1;

/// Which command made a recording. Only missions (`run`, `experiment`, `stress`) have a fixed
/// sequence of tasks that replay can drive again; a drive has no execution layer, and the web
/// page's tasks were given by a person at times the recording does not replay.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunSource {
    /// A mission: `run`, `experiment` or `stress` (recordings made before the field existed).
    #[default]
    Mission,
    /// `appeal drive`: the behaviour layer alone.
    Drive,
    /// `appeal serve`: the web page's robot.
    Serve,
}

impl RunSource {
    /// The command that makes such recordings.
    pub fn command(self) -> &'static str {
        match self {
            RunSource::Mission => "run",
            RunSource::Drive => "drive",
            RunSource::Serve => "serve",
        }
    }
}

/// How the run was started.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Which command recorded it.
    #[serde(default)]
    pub source: RunSource,
    /// The command line, for people (replay uses the fields below).
    pub command: Vec<String>,
    /// Seed of the simulator and the localizer.
    pub seed: u64,
    /// Seed the expansion policy was built with (RANDOM; usually `seed`).
    pub policy_seed: u64,
    /// The expansion policy, as `--policy` takes it.
    pub policy: String,
    /// Goal indices visited, the robot starting at the first.
    pub sequence: Vec<usize>,
    /// Projection on a worker thread (not reproducible).
    pub asynchronous: bool,
    /// The faults injected into the simulator (a fault campaign's schedule, `appeal run
    /// --faults`): replay injects them again. Empty for a fault-free run (and in recordings made
    /// before faults were recorded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<appeal_sim::Fault>,
}

/// Everything needed to re-run a recorded mission.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedRun {
    pub run: RunSpec,
    pub grid: OccupancyGrid,
    pub goals: Vec<Goal>,
    pub sim: SimConfig,
    /// The execution layer's configuration as the run used it.
    pub agent: AgentConfig,
    /// The cost model file's text (projecting policies).
    pub model: Option<String>,
}

/// The JSON part of [`RecordedRun`].
#[derive(Serialize, Deserialize)]
pub(crate) struct RunDoc {
    pub format: String,
    pub version: u32,
    pub run: RunSpec,
    pub geometry: GridGeometry,
    pub goals: Vec<Goal>,
    pub sim: SimConfig,
    pub agent: AgentConfig,
}

impl RecordedRun {
    pub(crate) fn doc(&self) -> RunDoc {
        RunDoc {
            format: RUN_FORMAT.to_owned(),
            version: RUN_VERSION,
            run: self.run.clone(),
            geometry: *self.grid.geometry(),
            goals: self.goals.clone(),
            sim: self.sim.clone(),
            agent: self.agent.clone(),
        }
    }

    pub(crate) fn cells(&self) -> std::io::Result<Vec<u8>> {
        let bytes: Vec<u8> = self.grid.data().iter().map(|&v| v as u8).collect();
        zstd::encode_all(&bytes[..], 3)
    }
}

/// The grid from its geometry and compressed cells.
pub(crate) fn grid_from(geometry: GridGeometry, zst: &[u8]) -> Result<OccupancyGrid, String> {
    let bytes = zstd::decode_all(zst).map_err(|e| format!("map cells do not decompress: {e}"))?;
    let data = bytes.into_iter().map(|b| b as i8).collect();
    OccupancyGrid::from_ros(geometry, data).ok_or_else(|| {
        format!(
            "map cells do not fit a {}×{} grid of ROS values",
            geometry.width, geometry.height
        )
    })
}
