//! The learner's hyper-parameters: `ModelTreeParams` (a builder with documented defaults) and
//! its checked form `ModelTreeValidParams`, in the linfa style (params → check → fit).
//!
//! The defaults follow the paper's learner where it says something (depth limit 7) and
//! Weka's M5P elsewhere (at least 4 examples in a leaf, M5 pruning, smoothing on). Smoothing
//! and the split share were made defaults in issue 15: without them appeal's test RMSE was
//! 1.06–1.15× M5P's on autoMpg and boston; with them it is within 1.02× (README, model-tree
//! peers). The paper's own
//! setting is `Pruning::ReducedError { fraction }` with `LeafModel::SingleVariate`
//! (Experiment 1) or `MultiVariate` (Experiment 2).

use serde::{Deserialize, Serialize};

use crate::error::LearnError;

/// The prediction function in a leaf.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LeafModel {
    /// `y = a·x + b` on the one feature that fits best (the paper's Experiment 1).
    SingleVariate,
    /// Least squares on all features, terms removed while that lowers M5's estimated error
    /// (Experiment 2; Karalič 1992, Quinlan 1992).
    #[default]
    MultiVariate,
}

/// How the grown tree is pruned back.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Pruning {
    /// Keep the grown tree.
    None,
    /// M5 (Quinlan 1992; Wang & Witten 1997, as in Weka's M5P): bottom-up, a subtree becomes a
    /// leaf when the node's own model has no larger estimated error
    /// `rmse · (n + 2v)/(n − v)` on the training data. Uses every example for growing.
    #[default]
    M5,
    /// Reduced-error pruning (the paper's): `fraction` of the examples is held out (seeded);
    /// bottom-up, a subtree becomes a leaf when that does not increase the squared error on
    /// the held-out pruning set.
    ReducedError { fraction: f64 },
}

/// Which features a node's linear model may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NodeFeatures {
    /// Every feature at every node, leaves too, terms eliminated by M5's estimated error.
    #[default]
    All,
    /// Only the features tested in the node's subtree (M5; Wang & Witten 1997; Weka M5P): a
    /// leaf of the grown tree is a constant, an inner node regresses on its subtree's split
    /// features, so pruning a subtree back gives a leaf model over those few features.
    /// Measured worse than `All` on servo, cpu and boston (README, model-tree peers).
    TestedBelow,
}

impl NodeFeatures {
    /// What model files written before the choice existed used.
    fn legacy() -> Self {
        NodeFeatures::All
    }
}

/// The default [`ModelTreeParams::min_split_share`].
pub const DEFAULT_MIN_SPLIT_SHARE: f64 = 0.1;

/// How far a leaf's predictions may go beyond its training targets, as a share of their range.
pub const DEFAULT_EXTRAPOLATION: f64 = 0.5;

/// M5's smoothing constant `k` in `p' = (n·p + k·q)/(n + k)`.
pub const SMOOTHING_K: f64 = 15.0;

/// Hyper-parameters of [`crate::ModelTree`]; start from [`crate::ModelTree::params`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelTreeParams {
    leaves: LeafModel,
    max_depth: usize,
    min_leaf: usize,
    pruning: Pruning,
    smoothing: bool,
    #[serde(default = "NodeFeatures::legacy")]
    node_features: NodeFeatures,
    /// Model files written before it existed split without it.
    #[serde(default)]
    min_split_share: f64,
    seed: u64,
    extrapolation: f64,
}

impl Default for ModelTreeParams {
    fn default() -> Self {
        Self {
            leaves: LeafModel::MultiVariate,
            max_depth: 7,
            min_leaf: 4,
            pruning: Pruning::M5,
            smoothing: true,
            node_features: NodeFeatures::All,
            min_split_share: DEFAULT_MIN_SPLIT_SHARE,
            seed: 0,
            extrapolation: DEFAULT_EXTRAPOLATION,
        }
    }
}

/// Checked parameters: the only thing that fits a tree.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelTreeValidParams(pub(crate) ModelTreeParams);

/// The deepest tree that may be asked for (deeper trees than this only memorise).
pub const MAX_DEPTH_LIMIT: usize = 64;

impl ModelTreeParams {
    /// The leaf model (default: multivariate).
    pub fn leaves(mut self, leaves: LeafModel) -> Self {
        self.leaves = leaves;
        self
    }

    /// The depth limit: no node deeper than this is split (default 7, the paper's; 0 gives a
    /// single linear model).
    pub fn max_depth(mut self, depth: usize) -> Self {
        self.max_depth = depth;
        self
    }

    /// The fewest training examples a leaf may have (default 4, Weka M5P's `-M`); a node is
    /// only split into two children with at least this many each.
    pub fn min_leaf(mut self, n: usize) -> Self {
        self.min_leaf = n;
        self
    }

    /// The pruning method (default [`Pruning::M5`]).
    pub fn pruning(mut self, pruning: Pruning) -> Self {
        self.pruning = pruning;
        self
    }

    /// M5 smoothing of leaf models with their ancestors' (k = 15), folded into the leaves so
    /// every rule is still one linear equation (default on, as in Weka M5P).
    pub fn smoothing(mut self, on: bool) -> Self {
        self.smoothing = on;
        self
    }

    /// The features a node's model may use (default [`NodeFeatures::All`]).
    pub fn node_features(mut self, f: NodeFeatures) -> Self {
        self.node_features = f;
        self
    }

    /// The smallest share of a node's examples each side of its split keeps (default 0.1;
    /// Weka M5P's split search keeps 0.2; 0 leaves only `min_leaf`). In [0, 0.5).
    pub fn min_split_share(mut self, share: f64) -> Self {
        self.min_split_share = share;
        self
    }

    /// The seed of the pruning-set draw (default 0); nothing else is random.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// How far a leaf's predictions may go beyond the targets of the training examples that
    /// reached it, as a share of their range (default 0.5): a leaf whose examples took 3–10 s
    /// predicts within 0.5–13.5 s. `f64::INFINITY` leaves predictions unbounded, as M5 and Weka
    /// M5P do.
    pub fn extrapolation(mut self, share: f64) -> Self {
        self.extrapolation = share;
        self
    }

    pub fn get_leaves(&self) -> LeafModel {
        self.leaves
    }
    pub fn get_max_depth(&self) -> usize {
        self.max_depth
    }
    pub fn get_min_leaf(&self) -> usize {
        self.min_leaf
    }
    pub fn get_pruning(&self) -> Pruning {
        self.pruning
    }
    pub fn get_smoothing(&self) -> bool {
        self.smoothing
    }
    pub fn get_node_features(&self) -> NodeFeatures {
        self.node_features
    }
    pub fn get_min_split_share(&self) -> f64 {
        self.min_split_share
    }
    pub fn get_seed(&self) -> u64 {
        self.seed
    }
    pub fn get_extrapolation(&self) -> f64 {
        self.extrapolation
    }

    /// Checks every parameter once.
    pub fn check(self) -> Result<ModelTreeValidParams, LearnError> {
        if self.max_depth > MAX_DEPTH_LIMIT {
            return Err(LearnError::InvalidParam {
                name: "max_depth",
                value: self.max_depth.to_string(),
                reason: "must be at most 64",
            });
        }
        if self.min_leaf == 0 {
            return Err(LearnError::InvalidParam {
                name: "min_leaf",
                value: "0".into(),
                reason: "a leaf needs at least one example",
            });
        }
        if let Pruning::ReducedError { fraction } = self.pruning
            && !(fraction > 0.0 && fraction < 1.0)
        {
            return Err(LearnError::InvalidParam {
                name: "prune_frac",
                value: fraction.to_string(),
                reason: "the pruning set is a fraction of the examples in (0, 1)",
            });
        }
        if !(0.0..0.5).contains(&self.min_split_share) {
            return Err(LearnError::InvalidParam {
                name: "min_split_share",
                value: self.min_split_share.to_string(),
                reason: "a share of the node's examples on each side of a split, in [0, 0.5)",
            });
        }
        if self.extrapolation.is_nan() || self.extrapolation < 0.0 {
            return Err(LearnError::InvalidParam {
                name: "extrapolation",
                value: self.extrapolation.to_string(),
                reason: "a share of the leaf's target range, 0 or more (infinity: unbounded)",
            });
        }
        Ok(ModelTreeValidParams(self))
    }
}

impl ModelTreeValidParams {
    /// The parameters as given.
    pub fn params(&self) -> &ModelTreeParams {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_checks() {
        let p = ModelTreeParams::default();
        assert_eq!(p.get_max_depth(), 7);
        assert_eq!(p.get_min_leaf(), 4);
        assert!(p.clone().check().is_ok());
        assert!(p.clone().min_leaf(0).check().is_err());
        assert!(p.clone().max_depth(65).check().is_err());
        assert!(p.clone().extrapolation(-0.1).check().is_err());
        assert!(p.clone().min_split_share(0.5).check().is_err());
        assert!(p.clone().min_split_share(f64::NAN).check().is_err());
        assert!(p.clone().min_split_share(0.0).check().is_ok());
        assert!(p.clone().extrapolation(f64::NAN).check().is_err());
        assert!(p.clone().extrapolation(f64::INFINITY).check().is_ok());
        for f in [0.0, 1.0, -0.5, f64::NAN] {
            let e = p
                .clone()
                .pruning(Pruning::ReducedError { fraction: f })
                .check();
            assert!(e.is_err(), "{f}");
        }
    }

    #[test]
    fn serde_round_trip_and_unknown_fields() {
        let p = ModelTreeParams::default()
            .pruning(Pruning::ReducedError { fraction: 0.25 })
            .leaves(LeafModel::SingleVariate);
        let s = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<ModelTreeParams>(&s).unwrap(), p);
        assert!(serde_json::from_str::<ModelTreeParams>(r#"{"depth": 3}"#).is_err());
        let q: ModelTreeParams = serde_json::from_str(r#"{"max_depth": 3}"#).unwrap();
        assert_eq!(q.get_max_depth(), 3);
    }
}
