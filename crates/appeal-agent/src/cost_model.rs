//! Cost models: the predicted duration of an ApproachPoint, for plan projection.
//!
//! "The prediction of the costs of executing an action a in state s is based on learned models of
//! the action, more precisely, on the expected time the robot needs to execute a in s" (Section
//! 4). A [`CostModel`] maps the path features of an ApproachPoint (and the expansion that chose it)
//! to seconds. [`LearnedModel`] wraps a model tree from `appeal learn`; [`AnalyticModel`] is a
//! simple kinematic estimate for tests and for projecting before anything was learned.
//!
//! Every prediction is floored at the physical bound `PathLength / v_max`: no model may promise
//! the robot faster than it can drive, which also keeps the projection search's heuristic
//! admissible.

use crate::features::{FEATURE_NAMES, Features};
use appeal_learn::{LearnError, ModelTree};
use std::path::Path;
use thiserror::Error;

/// The name of the model input that carries the expansion distance (m), beside the features.
pub const EXPANSION_INPUT: &str = "Expansion";

/// Predicts how long an ApproachPoint takes.
pub trait CostModel: Send + Sync {
    /// A short description for reports.
    fn describe(&self) -> String;

    /// Predicted duration in seconds of an ApproachPoint with these path features, chosen by
    /// the expansion `expansion` m ahead. Not yet floored.
    fn raw_predict(&self, features: &Features, expansion: f64) -> f64;

    /// The interval at `level` (e.g. 0.8) of a task whose projected ApproachPoints add up to
    /// `total` seconds: calibrated on whole held-out tasks (see `appeal_learn::Intervals`).
    /// None when the model has no calibrated intervals, which is then said, not guessed.
    fn task_interval(&self, _total: f64, _level: f64) -> Option<[f64; 2]> {
        None
    }

    /// Predicted duration in seconds, at least the time to drive the path at top speed.
    fn predict(&self, features: &Features, expansion: f64, v_max: f64) -> f64 {
        let floor = features.path_length() / v_max;
        let p = self.raw_predict(features, expansion);
        if p.is_finite() { p.max(floor) } else { floor }
    }
}

/// Why a model file cannot serve as a cost model.
#[derive(Debug, Error)]
pub enum ModelError {
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(
        "{path}: the model uses the input `{name}`, which projection cannot compute; \
         projection provides {known}. Learn the model from `appeal collect` data."
    )]
    UnknownInput {
        path: String,
        name: String,
        known: String,
    },
}

/// A learned model tree used as a cost model.
pub struct LearnedModel {
    tree: ModelTree,
    /// For each model input, where to find it: a feature index, or the expansion.
    inputs: Vec<Input>,
    source: String,
}

#[derive(Clone, Copy, Debug)]
enum Input {
    Feature(usize),
    Expansion,
}

impl LearnedModel {
    /// Loads a model file written by `appeal learn`.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let tree = ModelTree::load(path)?;
        Self::from_tree(tree, &path.display().to_string())
    }

    /// Wraps a fitted tree; `source` names it in errors and reports.
    pub fn from_tree(tree: ModelTree, source: &str) -> Result<Self, ModelError> {
        let inputs = tree
            .feature_names()
            .iter()
            .map(|name| {
                if name == EXPANSION_INPUT {
                    Ok(Input::Expansion)
                } else {
                    FEATURE_NAMES
                        .iter()
                        .position(|f| f == name)
                        .map(Input::Feature)
                        .ok_or_else(|| ModelError::UnknownInput {
                            path: source.to_owned(),
                            name: name.clone(),
                            known: format!("{} and {EXPANSION_INPUT}", FEATURE_NAMES.join(", ")),
                        })
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LearnedModel {
            tree,
            inputs,
            source: source.to_owned(),
        })
    }

    pub fn tree(&self) -> &ModelTree {
        &self.tree
    }

    /// The tree's input row for an ApproachPoint, and its length. At most a dozen inputs: a
    /// stack buffer keeps the projection's inner loop allocation-free.
    fn inputs_of(&self, features: &Features, expansion: f64) -> ([f64; 16], usize) {
        let mut x = [0.0f64; 16];
        let n = self.inputs.len().min(x.len());
        for (slot, input) in x.iter_mut().zip(&self.inputs) {
            *slot = match *input {
                Input::Feature(i) => features.0[i],
                Input::Expansion => expansion,
            };
        }
        (x, n)
    }
}

impl CostModel for LearnedModel {
    fn describe(&self) -> String {
        format!(
            "model tree {} ({} rules)",
            self.source,
            self.tree.n_leaves()
        )
    }

    fn raw_predict(&self, features: &Features, expansion: f64) -> f64 {
        let (x, n) = self.inputs_of(features, expansion);
        self.tree.predict(&x[..n])
    }

    fn task_interval(&self, total: f64, level: f64) -> Option<[f64; 2]> {
        // A duration is never negative, whatever the residual quantiles say.
        self.tree
            .task_interval(total, level)
            .map(|[lo, hi]| [lo.max(0.0), hi.max(0.0)])
    }
}

/// A kinematic estimate: drive the path at cruise speed, turn on the spot to the initial angle,
/// and pay for accelerating from and braking to a standstill once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticModel {
    /// Cruise speed, m/s.
    pub cruise: f64,
    /// Turn rate for the initial angle, rad/s.
    pub turn_rate: f64,
    /// Linear acceleration, m/s².
    pub acceleration: f64,
    /// Extra seconds per cell of narrow passage (slowing for doors).
    pub narrow_penalty: f64,
}

impl Default for AnalyticModel {
    fn default() -> Self {
        AnalyticModel {
            cruise: 0.6,
            turn_rate: 1.0,
            acceleration: 0.5,
            narrow_penalty: 0.02,
        }
    }
}

impl CostModel for AnalyticModel {
    fn describe(&self) -> String {
        format!(
            "analytic model (cruise {} m/s, turn {} rad/s, accel {} m/s²)",
            self.cruise, self.turn_rate, self.acceleration
        )
    }

    fn raw_predict(&self, f: &Features, _expansion: f64) -> f64 {
        let ramp = self.cruise / self.acceleration;
        f.path_length() / self.cruise
            + f.initial_angle() / self.turn_rate
            + ramp
            + self.narrow_penalty * f.narrow_passage_counter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::FEATURE_COUNT;

    #[test]
    fn predictions_are_floored_at_top_speed() {
        struct Fast;
        impl CostModel for Fast {
            fn describe(&self) -> String {
                "fast".into()
            }
            fn raw_predict(&self, _: &Features, _: f64) -> f64 {
                0.01
            }
        }
        let mut f = Features([0.0; FEATURE_COUNT]);
        f.0[0] = 3.0;
        assert!((Fast.predict(&f, 4.0, 0.75) - 4.0).abs() < 1e-12);
        struct Nan;
        impl CostModel for Nan {
            fn describe(&self) -> String {
                "nan".into()
            }
            fn raw_predict(&self, _: &Features, _: f64) -> f64 {
                f64::NAN
            }
        }
        assert!((Nan.predict(&f, 4.0, 0.75) - 4.0).abs() < 1e-12);
    }
}
