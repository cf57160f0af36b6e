//! What the page is sent: plain serializable views of the robot, the world and the execution
//! layer, in SI units (metres, radians, seconds of robot time).
//!
//! Numbers are rounded to what a viewer can use (millimetres, milliradians, centimetre ranges),
//! which keeps the 10–20 Hz stream small for 20 viewers without changing anything the robot does.

use appeal_agent::domain::ExpansionRecord;
use appeal_agent::{ApproachRecord, FEATURE_NAMES, TaskOutcome, TaskReport};
use appeal_core::{LaserScan, Pose2, Twist, Vec2};
use serde::Serialize;

/// Rounds to millimetres (or thousandths of the unit).
pub fn r3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Rounds to hundredths.
pub fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

pub fn point(p: Vec2) -> [f64; 2] {
    [r3(p.x), r3(p.y)]
}

/// A pose in the map frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PoseView {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl From<Pose2> for PoseView {
    fn from(p: Pose2) -> Self {
        PoseView {
            x: r3(p.x),
            y: r3(p.y),
            theta: r3(p.theta),
        }
    }
}

/// The laser scan; beam `i` points at `angle_min + i·angle_increment` in the robot frame.
#[derive(Clone, Debug, Serialize)]
pub struct ScanView {
    pub angle_min: f64,
    pub angle_increment: f64,
    pub range_max: f64,
    /// Ranges in metres (centimetres resolution); `range_max` or more: no echo.
    pub ranges: Vec<f64>,
}

impl From<&LaserScan> for ScanView {
    fn from(s: &LaserScan) -> Self {
        ScanView {
            angle_min: s.angle_min,
            angle_increment: s.angle_increment,
            range_max: s.range_max,
            ranges: s
                .ranges
                .iter()
                .map(|&r| if r.is_finite() { r2(r) } else { s.range_max })
                .collect(),
        }
    }
}

/// A walking person (ground truth).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PersonView {
    pub x: f64,
    pub y: f64,
    pub r: f64,
    pub vx: f64,
    pub vy: f64,
}

/// An unexpected box (ground truth), axis-aligned in the grid frame.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct BoxView {
    pub x: f64,
    pub y: f64,
    pub width: f64,
    pub depth: f64,
}

/// The velocity measured by the wheel encoders.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TwistView {
    /// m/s
    pub v: f64,
    /// rad/s
    pub omega: f64,
}

impl From<Twist> for TwistView {
    fn from(t: Twist) -> Self {
        TwistView {
            v: r3(t.v),
            omega: r3(t.omega),
        }
    }
}

/// Where a task is in its life.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskState {
    Queued,
    Running,
    Done,
    Failed,
    Cancelled,
    Rejected,
}

/// One navigation task as the page lists it.
#[derive(Clone, Debug, Serialize)]
pub struct TaskView {
    pub id: u64,
    pub name: String,
    pub goal: [f64; 2],
    pub state: TaskState,
    /// Why it failed or was rejected.
    pub reason: Option<String>,
    /// Robot time it was added, started and ended, s.
    pub submitted: f64,
    pub started: Option<f64>,
    pub ended: Option<f64>,
    /// Robot time since it started (running) or its duration (ended), s.
    pub elapsed: Option<f64>,
    /// The model's predicted duration of the whole task when it started, s (projecting policies).
    pub predicted_at_start: Option<f64>,
    /// Elapsed plus the latest projection's predicted rest, s.
    pub predicted_now: Option<f64>,
    /// The interval (nominal level, 80 %) of `predicted_at_start`, s, when the model has
    /// calibrated intervals.
    pub predicted_interval: Option<[f64; 2]>,
    /// A queued task's projected duration from the task before it, s, once the queue was
    /// reordered by projected time, and its interval.
    pub projected: Option<f64>,
    pub projected_interval: Option<[f64; 2]>,
    /// The measured duration, s, once it is done.
    pub actual: Option<f64>,
    pub approaches: usize,
    pub recoveries: usize,
    /// Distance driven (pose estimate), m.
    pub distance: Option<f64>,
    /// The expansion policy of its first ApproachPoint.
    pub policy: Option<String>,
}

impl TaskView {
    pub fn queued(id: u64, name: String, goal: Vec2, now: f64) -> Self {
        TaskView {
            id,
            name,
            goal: point(goal),
            state: TaskState::Queued,
            reason: None,
            submitted: r3(now),
            started: None,
            ended: None,
            elapsed: None,
            predicted_at_start: None,
            predicted_now: None,
            predicted_interval: None,
            projected: None,
            projected_interval: None,
            actual: None,
            approaches: 0,
            recoveries: 0,
            distance: None,
            policy: None,
        }
    }

    /// Takes the final figures of a task report.
    pub fn finish(&mut self, r: &TaskReport) {
        let (state, reason) = match &r.outcome {
            TaskOutcome::Done => (TaskState::Done, None),
            TaskOutcome::Failed(f) => (TaskState::Failed, Some(f.to_string())),
            TaskOutcome::Cancelled => (TaskState::Cancelled, None),
            TaskOutcome::Rejected(why) => (TaskState::Rejected, Some(why.clone())),
        };
        self.state = state;
        self.reason = reason;
        self.started.get_or_insert(r3(r.started));
        self.ended = Some(r3(r.ended));
        self.elapsed = Some(r3(r.seconds));
        self.actual = (state == TaskState::Done).then(|| r3(r.seconds));
        self.approaches = r.approaches;
        self.recoveries = r.recoveries;
        self.distance = Some(r3(r.distance));
    }
}

/// One of MDPgoto's expansions as evaluated at an expansion.
#[derive(Clone, Debug, Serialize)]
pub struct CandidateView {
    pub index: usize,
    /// Distance ahead on the path, m (1, 2 or 4).
    pub distance: f64,
    /// The target point T.
    pub target: [f64; 2],
    /// The precision d, m.
    pub precision: f64,
    /// The projected end point P: the first point on the path at most d from T.
    pub end: [f64; 2],
    pub reaches_goal: bool,
}

/// What plan projection predicted at an expansion.
#[derive(Clone, Debug, Serialize)]
pub struct ProjectionView {
    /// Predicted time to the goal along the chosen sequence, s.
    pub predicted_total: f64,
    /// Predicted time to the goal with the default expansion only, s.
    pub predicted_default: f64,
    pub nodes: usize,
    /// Expansion indices of the chosen sequence, first one executed now.
    pub sequence: Vec<usize>,
    /// Predicted duration of each step, s.
    pub step_predictions: Vec<f64>,
    /// End points P of the sequence.
    pub waypoints: Vec<[f64; 2]>,
    /// CPU time of the search, µs.
    pub micros: u64,
}

/// The latest MDPgoto expansion: the optimal path, the candidates, the choice.
#[derive(Clone, Debug, Serialize)]
pub struct ExpansionView {
    pub task: u64,
    /// Robot time, s.
    pub time: f64,
    /// 0 for the policy's choice, more for an alternative after a failure.
    pub attempt: usize,
    pub pose: PoseView,
    /// The optimal path from the pose to the goal.
    pub path: Vec<[f64; 2]>,
    pub path_length: f64,
    pub candidates: Vec<CandidateView>,
    /// Index of the candidate expanded.
    pub chosen: usize,
    pub projection: Option<ProjectionView>,
    /// The features of the path to the chosen P, as (name, value).
    pub features: Vec<(&'static str, f64)>,
}

/// Most path vertices sent; longer paths are thinned evenly (the ends are kept).
const MAX_PATH_POINTS: usize = 600;

impl ExpansionView {
    pub fn new(task: u64, e: &ExpansionRecord) -> Self {
        let pts = e.path.points();
        let stride = pts.len().div_ceil(MAX_PATH_POINTS).max(1);
        let mut path: Vec<[f64; 2]> = pts.iter().step_by(stride).map(|&p| point(p)).collect();
        if let Some(&last) = pts.last()
            && stride > 1
        {
            path.push(point(last));
        }
        let candidates = e
            .candidates
            .iter()
            .map(|c| CandidateView {
                index: c.index,
                distance: c.distance,
                target: point(c.target),
                precision: c.precision,
                end: point(e.path.point_at(c.s_end).unwrap_or(c.target)),
                reaches_goal: c.reaches_goal,
            })
            .collect();
        let projection = e
            .choice
            .as_ref()
            .and_then(|c| c.projection.as_ref())
            .map(|p| ProjectionView {
                predicted_total: r3(p.predicted_total),
                predicted_default: r3(p.predicted_default),
                nodes: p.nodes,
                sequence: p.sequence.clone(),
                step_predictions: p.step_predictions.iter().map(|&s| r3(s)).collect(),
                waypoints: p.waypoints.iter().map(|&w| point(w)).collect(),
                micros: p.micros,
            });
        ExpansionView {
            task,
            time: r3(e.now.as_secs_f64()),
            attempt: e.attempt,
            pose: e.pose.into(),
            path,
            path_length: r3(e.path.length()),
            candidates,
            chosen: e.chosen.index,
            projection,
            features: FEATURE_NAMES
                .iter()
                .zip(e.features.as_slice())
                .map(|(&n, &v)| (n, r3(v)))
                .collect(),
        }
    }
}

/// A finished ApproachPoint: predicted against measured.
#[derive(Clone, Debug, Serialize)]
pub struct ApproachView {
    pub task: u64,
    pub seq: usize,
    /// m ahead on the path (1, 2 or 4).
    pub expansion: f64,
    pub target: [f64; 2],
    pub predicted: Option<f64>,
    pub duration: f64,
    pub failure: Option<String>,
    /// ApproachPoint's expansions used (`default`, `turn-then-target`, …).
    pub methods: Vec<String>,
}

impl From<&ApproachRecord> for ApproachView {
    fn from(a: &ApproachRecord) -> Self {
        ApproachView {
            task: a.task,
            seq: a.seq,
            expansion: a.expansion,
            target: point(a.target),
            predicted: a.predicted.map(r3),
            duration: r3(a.duration),
            failure: a.failure.map(|f| f.to_string()),
            methods: a.methods.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_keeps_millimetres() {
        assert_eq!(r3(1.23456), 1.235);
        assert_eq!(r2(-0.005), -0.01);
        assert_eq!(
            serde_json::to_string(&PoseView::from(Pose2::new(1.0 / 3.0, 2.0, 0.5))).unwrap(),
            r#"{"x":0.333,"y":2.0,"theta":0.5}"#
        );
    }
}
