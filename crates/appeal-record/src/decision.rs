//! The decisions a run made: which MDPgoto expansion each ApproachPoint came from, and when.
//!
//! Replay compares these, exactly: the simulation is deterministic, so the same code, seed and
//! world give bit-identical decisions, and any difference is a change in behaviour.

use appeal_agent::domain::ExpansionRecord;
use appeal_core::Vec2;
use serde::{Deserialize, Serialize};

/// One MDPgoto expansion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// Robot time, s.
    pub t: f64,
    /// The navigation task (as pushed) it belongs to.
    pub task: u64,
    /// Which attempt of its MDPgoto node (0 = the policy's choice, more = an alternative after a
    /// failure).
    pub attempt: usize,
    /// The distance ahead of the chosen expansion, m.
    pub expansion: f64,
    pub target: Vec2,
    /// The candidates' distances, in order.
    pub candidates: Vec<f64>,
    /// What a projecting policy predicted for its chosen sequence, s.
    pub predicted_total: Option<f64>,
    /// The projected sequence of expansion indices.
    pub sequence: Vec<usize>,
}

impl Decision {
    pub fn new(task: u64, x: &ExpansionRecord) -> Self {
        let projection = x.choice.as_ref().and_then(|c| c.projection.as_ref());
        Decision {
            t: x.now.as_secs_f64(),
            task,
            attempt: x.attempt,
            expansion: x.chosen.distance,
            target: x.chosen.target,
            candidates: x.candidates.iter().map(|c| c.distance).collect(),
            predicted_total: projection.map(|p| p.predicted_total),
            sequence: projection.map(|p| p.sequence.clone()).unwrap_or_default(),
        }
    }

    /// Whether the robot did the same thing (time, task, attempt, expansion and target; the
    /// predictions are informative only).
    pub fn same_as(&self, other: &Decision) -> bool {
        self.t.to_bits() == other.t.to_bits()
            && self.task == other.task
            && self.attempt == other.attempt
            && self.expansion.to_bits() == other.expansion.to_bits()
            && self.target.x.to_bits() == other.target.x.to_bits()
            && self.target.y.to_bits() == other.target.y.to_bits()
    }
}

/// Where two decision sequences first differ.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    pub index: usize,
    /// The recorded decision and the replayed one (`None`: that sequence ended first).
    pub recorded: Option<Decision>,
    pub replayed: Option<Decision>,
}

/// The first index at which `recorded` and `replayed` differ, if any.
pub fn first_divergence(recorded: &[Decision], replayed: &[Decision]) -> Option<Divergence> {
    let n = recorded.len().max(replayed.len());
    (0..n)
        .find(|&i| match (recorded.get(i), replayed.get(i)) {
            (Some(a), Some(b)) => !a.same_as(b),
            _ => true,
        })
        .map(|index| Divergence {
            index,
            recorded: recorded.get(index).cloned(),
            replayed: replayed.get(index).cloned(),
        })
}
