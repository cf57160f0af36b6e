//! appeal-learn: M5-style model trees — the learned action models of APPEAL's plan projection.
//!
//! In the paper (Section 4) the time an `ApproachPoint` takes is predicted from features of the
//! path (length, curvature, NarrowPassageCounter, …) by a *model tree*: a regression tree
//! whose leaves hold linear models (Karalič 1992; Quinlan 1992), read by people as rules. This
//! crate knows nothing about robots: it learns any numeric target from numeric features.
//!
//! - [`Dataset`]: named features and a target, read from CSV or ARFF, split with a seed.
//! - [`ModelTree::params`] → [`ModelTreeParams`] → `check()` → `fit(&data)` → [`ModelTree`]:
//!   greedy standard-deviation-reduction splits on pre-sorted features, single-variate or
//!   multivariate least-squares leaves with M5 term elimination, a depth limit (7), M5 or
//!   reduced-error post-pruning, M5 smoothing (default on) folded into the leaves.
//! - [`RuleSet`]: the tree as `IF … THEN …` rules, printed and parsed back exactly.
//! - Prediction intervals: split conformal on held-out episodes, per example and per task
//!   ([`ModelTree::calibrate`], [`calibrate_held_out`]; see the `interval` module).
//! - Model files: versioned JSON ([`ModelTree::save`], [`ModelTree::load`]).
//!
//! ```
//! use appeal_learn::{Dataset, LeafModel, ModelTree, Pruning, RuleSet};
//! let rows: Vec<Vec<f64>> = (0..200).map(|i| vec![i as f64 / 10.0]).collect();
//! let y: Vec<f64> = rows.iter().map(|r| if r[0] < 10.0 { 2.0 * r[0] } else { 50.0 - r[0] }).collect();
//! let data = Dataset::new(vec!["x".into()], "y", rows, y)?;
//! let tree = ModelTree::params()
//!     .leaves(LeafModel::SingleVariate)
//!     .pruning(Pruning::M5)
//!     .smoothing(false) // the leaves are then the fitted lines themselves
//!     .fit(&data)?;
//! assert_eq!(tree.n_leaves(), 2);
//! assert!((tree.predict(&[4.0]) - 8.0).abs() < 1e-9);
//! let rules = RuleSet::parse(&tree.rules().to_text())?;
//! assert_eq!(rules.predict(&[4.0]), Some(tree.predict(&[4.0])));
//! # Ok::<(), appeal_learn::LearnError>(())
//! ```

mod arff;
mod csv_read;
mod dataset;
mod error;
mod fit;
mod grow;
mod interval;
mod linear;
mod metrics;
mod model_file;
mod params;
mod prune;
mod read;
mod regression;
mod rules;
mod rules_parse;
mod tree;

pub use dataset::{Dataset, Split};
pub use error::LearnError;
pub use interval::{
    Calibration, Conformal, CoverageReport, Intervals, LEVELS, LevelCoverage, NOMINAL, Spread,
    calibrate_held_out, coverage, task_totals,
};
pub use linear::{LinearModel, Term};
pub use metrics::Metrics;
pub use model_file::{MODEL_FORMAT, MODEL_VERSION};
pub use params::{
    DEFAULT_EXTRAPOLATION, DEFAULT_MIN_SPLIT_SHARE, LeafModel, MAX_DEPTH_LIMIT, ModelTreeParams,
    ModelTreeValidParams, NodeFeatures, Pruning, SMOOTHING_K,
};
pub use read::{Missing, ReadOptions};
pub use rules::{Condition, LeafStats, Rule, RuleSet};
pub use tree::{FitSummary, ModelTree, Node};
