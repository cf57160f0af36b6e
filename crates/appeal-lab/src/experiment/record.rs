//! What an experiment keeps of one evaluation run: exactly what the statistics, the tables and
//! the pictures read, as plain serializable data. A checkpoint of a finished run is this record in
//! JSON (floats round-trip exactly), so a resumed or merged experiment reports byte for byte what
//! an uninterrupted one does.

use crate::mission::MissionResult;
use crate::pictures::Decision;
use appeal_agent::TaskReport;
use appeal_core::Vec2;
use serde::{Deserialize, Serialize};

/// One evaluation run of one method, reduced to what the report uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The task reports, in tour order.
    pub reports: Vec<TaskReport>,
    /// ApproachPoints executed.
    pub approaches: usize,
    /// The true positions driven.
    pub trajectory: Vec<Vec2>,
    /// The first policy decision (attempt 0) that projected and chose other than the default.
    pub changed_decision: Option<Decision>,
    /// The first decision that projected at all.
    pub first_projection: Option<Decision>,
    /// What a projecting policy did (counts only: CPU times are not reproducible).
    #[serde(default)]
    pub projection: Option<ProjectionCounts>,
    /// Per task (tour order), the projection's predicted time to the goal at the task's first
    /// decision, s: the task's ETA. None for a method that does not project; empty in
    /// checkpoints written before ETAs were kept.
    #[serde(default)]
    pub etas: Vec<Option<f64>>,
    /// What a method that learns while it works learned in this run (none for the others).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learning: Option<RunLearning>,
}

/// What a learning run learned: examples, refits, decisions and how many explored, and when its
/// first model decided.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunLearning {
    /// Examples the robot started from and learned.
    pub examples_before: usize,
    pub examples_learned: usize,
    /// Refits whose model was swapped in.
    pub models: usize,
    pub decisions: u64,
    pub explored: u64,
    /// The tour's task (0-based) during which the first model was swapped in; none when the tour
    /// ended first.
    pub first_model_task: Option<usize>,
}

impl RunLearning {
    /// The learning of `learner` over the tasks `reports`.
    pub fn of(
        learner: &crate::online::OnlineLearner,
        before: usize,
        reports: &[TaskReport],
    ) -> Self {
        let (decisions, explored) = learner.decisions();
        let swapped: Vec<f64> = learner.refits().iter().filter_map(|r| r.swapped).collect();
        RunLearning {
            examples_before: before,
            examples_learned: learner.examples().len() - before,
            models: swapped.len(),
            decisions,
            explored,
            first_model_task: swapped
                .first()
                .and_then(|&t| reports.iter().position(|r| t <= r.ended)),
        }
    }
}

/// The reproducible part of a projecting policy's statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProjectionCounts {
    pub decisions: u64,
    pub searches: u64,
    pub nodes: u64,
    /// Background answers used, late, stale; running ApproachPoints swapped.
    pub used: u64,
    pub late: u64,
    pub stale: u64,
    pub swaps: u64,
}

impl ProjectionCounts {
    pub fn of(s: &appeal_agent::PolicyStats) -> Self {
        ProjectionCounts {
            decisions: s.decisions,
            searches: s.searches,
            nodes: s.nodes,
            used: s.used,
            late: s.late,
            stale: s.stale,
            swaps: s.swaps,
        }
    }

    /// The sum of two runs' counts.
    pub fn plus(self, o: Self) -> Self {
        ProjectionCounts {
            decisions: self.decisions + o.decisions,
            searches: self.searches + o.searches,
            nodes: self.nodes + o.nodes,
            used: self.used + o.used,
            late: self.late + o.late,
            stale: self.stale + o.stale,
            swaps: self.swaps + o.swaps,
        }
    }
}

impl RunRecord {
    /// Tasks that did not end in `done`.
    pub fn failures(&self) -> usize {
        self.reports.iter().filter(|r| !r.outcome.is_done()).count()
    }

    /// The record of a mission; `default_index` is the default expansion's candidate index.
    pub fn of(result: &MissionResult, default_index: usize) -> Self {
        let projected = |x: &&appeal_agent::domain::ExpansionRecord| {
            x.choice.as_ref().is_some_and(|c| c.projection.is_some())
        };
        RunRecord {
            reports: result.reports.clone(),
            approaches: result.approaches.len(),
            trajectory: result
                .trajectory
                .iter()
                .map(|p| p.truth.position())
                .collect(),
            changed_decision: result
                .expansions
                .iter()
                .filter(projected)
                .find(|x| x.attempt == 0 && x.chosen.index != default_index)
                .map(Decision::from),
            first_projection: result.expansions.iter().find(projected).map(Decision::from),
            projection: result.policy_stats.as_ref().map(ProjectionCounts::of),
            etas: result
                .reports
                .iter()
                .map(|t| {
                    result
                        .expansions
                        .iter()
                        .find(|x| {
                            let now = x.now.as_secs_f64();
                            x.attempt == 0 && now >= t.started && now <= t.ended
                        })
                        .and_then(|x| x.choice.as_ref()?.projection.as_ref())
                        .map(|p| p.predicted_total)
                })
                .collect(),
            learning: None,
        }
    }

    /// Sum of the task times, s.
    pub fn total_seconds(&self) -> f64 {
        self.reports.iter().map(|r| r.seconds).sum()
    }
}
