//! The execution log: one record per executed ApproachPoint, and one report per navigation task.
//!
//! The log is what the robot learns from (Section 5: "the robot repeatedly executes […] MDPgoto
//! task\[s\] by randomly selecting possible expansions"), so it is a documented, versioned format:
//! JSON lines, one [`ApproachRecord`] per line, each carrying `"format": "appeal-approach"` and
//! `"version"`. Its [`features`](ApproachRecord::features) are computed by the same function projection uses.

use crate::expansion::Swap;
use crate::features::Features;
use appeal_core::{Failure, Pose2, Vec2};
use serde::{Deserialize, Serialize};

/// Format name written into every execution-log line.
pub const APPROACH_LOG_FORMAT: &str = "appeal-approach";
/// Version of the execution-log format.
pub const APPROACH_LOG_VERSION: u32 = 1;

/// How a task ended.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "outcome", content = "reason")]
pub enum TaskOutcome {
    Done,
    Failed(Failure),
    Cancelled,
    /// Refused before the robot moved (goal off the map, in a wall, unreachable).
    Rejected(String),
}

impl TaskOutcome {
    pub fn is_done(&self) -> bool {
        matches!(self, TaskOutcome::Done)
    }

    pub fn label(&self) -> String {
        match self {
            TaskOutcome::Done => "done".into(),
            TaskOutcome::Failed(f) => format!("failed: {f}"),
            TaskOutcome::Cancelled => "cancelled".into(),
            TaskOutcome::Rejected(why) => format!("rejected: {why}"),
        }
    }
}

/// One executed ApproachPoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ApproachRecord {
    pub format: String,
    pub version: u32,
    /// The navigation task it belongs to.
    pub task: u64,
    /// Its position in the task (0, 1, 2, …).
    pub seq: usize,
    /// The expansion policy that chose it.
    pub policy: String,
    /// Robot time at the start, s.
    pub start_time: f64,
    /// Pose estimate and forward speed at the start.
    pub start_pose: Pose2,
    pub start_speed: f64,
    /// MDPgoto's expansion: the distance ahead on the path, m (1, 2 or 4).
    pub expansion: f64,
    /// Which attempt of its MDPgoto this was (0 = the policy's choice).
    pub goto_attempt: usize,
    /// ApproachPoint(x, y, d).
    pub target: Vec2,
    pub precision: f64,
    /// The planned path from the start pose to the target (m, map frame).
    pub path: Vec<Vec2>,
    /// Arc length of the projected end point P on that path, m.
    pub s_end: f64,
    /// The features of the path to P, named by `FEATURE_NAMES`.
    pub features: Features,
    /// The duration the cost model predicted, s (projecting policies only).
    pub predicted: Option<f64>,
    /// ApproachPoint's expansions used, in order (`default`, `turn-then-target`, …).
    pub methods: Vec<String>,
    /// Measured duration, s.
    pub duration: f64,
    /// `None` when it succeeded, else why it failed.
    pub failure: Option<Failure>,
    /// Pose estimate at the end.
    pub end_pose: Pose2,
    /// When projection while driving replaced it by a better plan before it ended: by which
    /// expansion, when, and the predicted gain. Its duration is then only the part driven, and it
    /// is no training example.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swapped: Option<Swap>,
}

impl ApproachRecord {
    /// Recovery steps used: expansions beyond the default.
    pub fn recoveries(&self) -> usize {
        self.methods.len().saturating_sub(1)
    }
}

/// The summary of one navigation task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskReport {
    pub id: u64,
    /// The task's name (e.g. `g3→g7`).
    pub name: String,
    pub from: Pose2,
    pub goal: Vec2,
    /// Robot time at start and end, s.
    pub started: f64,
    pub ended: f64,
    pub seconds: f64,
    #[serde(flatten)]
    pub outcome: TaskOutcome,
    /// ApproachPoints executed.
    pub approaches: usize,
    /// Alternative expansions used (of ApproachPoint and of MDPgoto).
    pub recoveries: usize,
    /// Distance the pose estimate moved, m.
    pub distance: f64,
    /// Pose estimate at the end.
    pub end_pose: Pose2,
}
