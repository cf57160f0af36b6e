//! `ModelTree`: a fitted model tree — axis-parallel splits, a linear model in every leaf.
//!
//! The nodes live in one array in preorder (root first, children after their parent), which
//! is what the model file stores and what [`ModelTree::predict`] walks: a few comparisons and
//! one short dot product, well under a microsecond.

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::error::LearnError;
use crate::linear::LinearModel;
use crate::metrics::Metrics;
use crate::params::ModelTreeParams;

/// One node of a fitted tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Node {
    /// Examples with `x[feature] <= threshold` go to `left`, the others to `right`.
    Split {
        feature: usize,
        threshold: f64,
        left: usize,
        right: usize,
    },
    /// A leaf: its model, and how many training examples reached it with what error.
    Leaf {
        model: LinearModel,
        n: usize,
        rmse: f64,
        /// Predictions are clamped into `[lo, hi]`: the targets of the training examples that
        /// reached the leaf, widened by the `extrapolation` parameter (see
        /// [`ModelTreeParams::extrapolation`]). Absent in files written before it existed, and
        /// for leaves no example reached: those predict unbounded.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        bounds: Option<[f64; 2]>,
    },
}

/// `p` clamped into a leaf's (or rule's) `bounds`, if it has any.
pub(crate) fn bounded(p: f64, bounds: Option<[f64; 2]>) -> f64 {
    match bounds {
        Some([lo, hi]) => p.clamp(lo, hi),
        None => p,
    }
}

/// What fitting saw: errors on the examples used to grow the tree and on the pruning set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSummary {
    /// Errors of the final tree on the examples it was grown from.
    pub grow: Metrics,
    /// Errors of the final tree on the pruning set (reduced-error pruning only).
    pub prune: Option<Metrics>,
    /// Pruning-set errors of the grown tree before pruning (reduced-error pruning only).
    pub prune_before: Option<Metrics>,
    /// Leaves of the grown tree, before pruning.
    pub leaves_grown: usize,
}

/// A fitted M5-style model tree. Build one with [`ModelTree::params`]`.fit(&data)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelTree {
    pub(crate) feature_names: Vec<String>,
    pub(crate) target_name: String,
    pub(crate) target_unit: Option<String>,
    pub(crate) params: ModelTreeParams,
    pub(crate) nodes: Vec<Node>,
    pub(crate) summary: FitSummary,
    /// Split-conformal prediction intervals, when calibrated (see [`crate::interval`]).
    pub(crate) intervals: Option<crate::interval::Intervals>,
}

impl ModelTree {
    /// The default parameters, to be adjusted and fitted:
    /// `ModelTree::params().max_depth(5).fit(&data)`.
    pub fn params() -> ModelTreeParams {
        ModelTreeParams::default()
    }

    /// The prediction for one example: `x` holds the features in [`Self::feature_names`] order.
    ///
    /// # Panics
    /// If `x` does not have one value per feature (a caller's bug, not bad input).
    #[inline]
    pub fn predict(&self, x: &[f64]) -> f64 {
        assert_eq!(
            x.len(),
            self.feature_names.len(),
            "ModelTree::predict needs one value per feature"
        );
        match self.leaf_of(x) {
            Node::Leaf { model, bounds, .. } => bounded(model.predict(x), *bounds),
            Node::Split { .. } => unreachable!("leaf_of ends at a leaf"),
        }
    }

    /// The leaf `x` falls into.
    fn leaf_of(&self, x: &[f64]) -> &Node {
        let mut i = 0;
        loop {
            match &self.nodes[i] {
                Node::Split {
                    feature,
                    threshold,
                    left,
                    right,
                } => {
                    i = if x[*feature] <= *threshold {
                        *left
                    } else {
                        *right
                    }
                }
                leaf @ Node::Leaf { .. } => return leaf,
            }
        }
    }

    /// How many training examples the leaf `x` falls into was fitted on, and their RMSE.
    pub fn leaf_stats(&self, x: &[f64]) -> crate::LeafStats {
        match self.leaf_of(x) {
            Node::Leaf { n, rmse, .. } => crate::LeafStats { n: *n, rmse: *rmse },
            Node::Split { .. } => unreachable!("leaf_of ends at a leaf"),
        }
    }

    /// Predictions for every row of `data`, whose columns are matched to the model's features
    /// by name (so the column order does not matter); `file` names the data in errors.
    pub fn predict_dataset(&self, data: &Dataset, file: &str) -> Result<Vec<f64>, LearnError> {
        if data.feature_names() == self.feature_names.as_slice() {
            return Ok(data.rows().map(|x| self.predict(x)).collect());
        }
        let data = data.select_features(&self.feature_names, file)?;
        Ok(data.rows().map(|x| self.predict(x)).collect())
    }

    /// RMSE, MAE and R² on `data` (columns matched by name, see [`Self::predict_dataset`]).
    pub fn evaluate(&self, data: &Dataset, file: &str) -> Result<Metrics, LearnError> {
        let p = self.predict_dataset(data, file)?;
        Ok(Metrics::compute(data.target(), &p))
    }

    /// The features the model reads, in the order `predict` expects them.
    pub fn feature_names(&self) -> &[String] {
        &self.feature_names
    }

    /// The name of the predicted quantity.
    pub fn target_name(&self) -> &str {
        &self.target_name
    }

    /// The target's unit, when known (printed after rule errors, e.g. `rmse=0.8 s`).
    pub fn target_unit(&self) -> Option<&str> {
        self.target_unit.as_deref()
    }

    /// Sets the target's unit (for printing only).
    pub fn with_target_unit(mut self, unit: Option<String>) -> Self {
        self.target_unit = unit.filter(|u| !u.trim().is_empty());
        self
    }

    /// The parameters it was fitted with.
    pub fn fit_params(&self) -> &ModelTreeParams {
        &self.params
    }

    /// The nodes, root first, children after their parents.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Number of leaves (= rules).
    pub fn n_leaves(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| matches!(n, Node::Leaf { .. }))
            .count()
    }

    /// The length of the longest root-to-leaf path (0 for a single leaf).
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.nodes.len()];
        let mut max = 0;
        for (i, node) in self.nodes.iter().enumerate() {
            if let Node::Split { left, right, .. } = node {
                depth[*left] = depth[i] + 1;
                depth[*right] = depth[i] + 1;
                max = max.max(depth[i] + 1);
            }
        }
        max
    }

    /// What fitting measured (training and pruning-set errors, size before pruning).
    pub fn summary(&self) -> &FitSummary {
        &self.summary
    }
}
