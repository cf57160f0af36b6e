//! Fitting: grow → prune → (smooth) → the compact [`ModelTree`].
//!
//! Smoothing (Quinlan 1992) blends a leaf's prediction with its ancestors' models on the way
//! up, `p' = (n·p + k·q)/(n + k)` with `n` the examples below and `k = 15`. Because every
//! model is linear, the blend is itself one linear model per leaf (Wang & Witten 1997; Weka
//! installs it the same way), so a smoothed tree still reads as one equation per rule.

use crate::dataset::Dataset;
use crate::error::LearnError;
use crate::grow::{GrowNode, grow};
use crate::linear::LinearModel;
use crate::metrics::Metrics;
use crate::params::{ModelTreeParams, ModelTreeValidParams, Pruning, SMOOTHING_K};
use crate::prune::{prune_m5, prune_reduced_error};
use crate::tree::{FitSummary, ModelTree, Node};

impl ModelTreeParams {
    /// Checks the parameters and fits (see [`ModelTreeValidParams::fit`]).
    pub fn fit(&self, data: &Dataset) -> Result<ModelTree, LearnError> {
        self.clone().check()?.fit(data)
    }
}

impl ModelTreeValidParams {
    /// Fits a tree to `data`. With [`Pruning::ReducedError`] a seeded `fraction` of the rows is
    /// held out as the pruning set (at least one row each way), otherwise every row grows it.
    pub fn fit(&self, data: &Dataset) -> Result<ModelTree, LearnError> {
        if data.is_empty() {
            return Err(LearnError::TooFewRows {
                message: "a model tree needs at least one example".into(),
            });
        }
        match self.0.get_pruning() {
            Pruning::ReducedError { fraction } => {
                let n = data.len();
                let n_prune = (fraction * n as f64).round() as usize;
                if n_prune == 0 || n_prune >= n {
                    return Err(LearnError::TooFewRows {
                        message: format!(
                            "reduced-error pruning with a pruning fraction of {fraction} leaves {n_prune} of {n} examples for pruning; it needs at least one for pruning and one for growing (use more data, another fraction, or M5 pruning)"
                        ),
                    });
                }
                let idx = data.permutation(self.0.get_seed());
                let prune = data.subset(&idx[..n_prune]);
                let mut rest = idx[n_prune..].to_vec();
                rest.sort_unstable(); // grow in file order: the tree then does not depend on the draw order
                self.build(&data.subset(&rest), Some(&prune))
            }
            _ => self.build(data, None),
        }
    }

    /// Grows on `grow` and prunes by reduced error on `prune` (whatever [`Pruning`] says);
    /// for callers that keep their own pruning set. Both need the same features.
    pub fn fit_with_pruning_set(
        &self,
        grow: &Dataset,
        prune: &Dataset,
    ) -> Result<ModelTree, LearnError> {
        if grow.is_empty() {
            return Err(LearnError::TooFewRows {
                message: "a model tree needs at least one example to grow from".into(),
            });
        }
        if grow.feature_names() != prune.feature_names() {
            return Err(LearnError::InvalidData(
                "the growing and pruning sets have different features".into(),
            ));
        }
        self.build(grow, Some(prune))
    }

    fn build(&self, data: &Dataset, prune: Option<&Dataset>) -> Result<ModelTree, LearnError> {
        let p = &self.0;
        let cols = data.columns();
        let mut nodes = grow(&cols, data.target(), p);
        let leaves_grown = nodes.iter().filter(|n| n.split.is_none()).count();
        let mut prune_before = None;
        match (prune, p.get_pruning()) {
            (Some(set), _) => {
                let before: Vec<f64> = set.rows().map(|x| arena_predict(&nodes, x)).collect();
                prune_before = Some(Metrics::compute(set.target(), &before));
                prune_reduced_error(&mut nodes, set);
            }
            (None, Pruning::M5) => {
                let sd =
                    Metrics::compute(data.target(), &vec![mean(data.target()); data.len()]).rmse;
                prune_m5(&mut nodes, sd);
            }
            (None, _) => {}
        }
        let models = if p.get_smoothing() {
            smoothed_leaf_models(&nodes)
        } else {
            nodes.iter().map(|n| n.fit.model.clone()).collect()
        };
        let mut tree = ModelTree {
            feature_names: data.feature_names().to_vec(),
            target_name: data.target_name().to_string(),
            target_unit: None,
            params: p.clone(),
            nodes: compact(&nodes, &models),
            summary: FitSummary {
                grow: Metrics::compute(&[], &[]),
                prune: None,
                prune_before,
                leaves_grown,
            },
            intervals: None,
        };
        fill_leaf_stats(&mut tree, data, p.get_extrapolation());
        tree.summary.grow = Metrics::compute(
            data.target(),
            &data.rows().map(|x| tree.predict(x)).collect::<Vec<_>>(),
        );
        tree.summary.prune = prune.map(|set| {
            Metrics::compute(
                set.target(),
                &set.rows().map(|x| tree.predict(x)).collect::<Vec<_>>(),
            )
        });
        Ok(tree)
    }
}

/// The grown (arena) tree's prediction, unsmoothed.
fn arena_predict(nodes: &[GrowNode], x: &[f64]) -> f64 {
    let mut i = 0;
    while let Some(s) = nodes[i].split {
        i = if x[s.feature] <= s.threshold {
            s.left
        } else {
            s.right
        };
    }
    nodes[i].fit.model.predict(x)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Each reachable leaf's model blended with its ancestors' (M5 smoothing); inner nodes keep
/// their own (unused by prediction).
fn smoothed_leaf_models(nodes: &[GrowNode]) -> Vec<LinearModel> {
    let mut out: Vec<LinearModel> = nodes.iter().map(|n| n.fit.model.clone()).collect();
    let mut path = Vec::new();
    smooth_rec(nodes, 0, &mut path, &mut out);
    out
}

fn smooth_rec(nodes: &[GrowNode], i: usize, path: &mut Vec<usize>, out: &mut [LinearModel]) {
    match nodes[i].split {
        Some(s) => {
            path.push(i);
            smooth_rec(nodes, s.left, path, out);
            smooth_rec(nodes, s.right, path, out);
            path.pop();
        }
        None => {
            let mut model = nodes[i].fit.model.clone();
            let mut below = i;
            for &parent in path.iter().rev() {
                let n = nodes[below].n as f64;
                let w = n / (n + SMOOTHING_K);
                model = model.blend(w, &nodes[parent].fit.model, 1.0 - w);
                below = parent;
            }
            out[i] = model;
        }
    }
}

/// The reachable nodes, renumbered in preorder.
fn compact(nodes: &[GrowNode], models: &[LinearModel]) -> Vec<Node> {
    let mut out = Vec::new();
    compact_rec(nodes, models, 0, &mut out);
    out
}

fn compact_rec(nodes: &[GrowNode], models: &[LinearModel], i: usize, out: &mut Vec<Node>) -> usize {
    let at = out.len();
    match nodes[i].split {
        None => out.push(Node::Leaf {
            model: models[i].clone(),
            n: 0,
            rmse: 0.0,
            bounds: None,
        }),
        Some(s) => {
            out.push(Node::Split {
                feature: s.feature,
                threshold: s.threshold,
                left: 0,
                right: 0,
            });
            let l = compact_rec(nodes, models, s.left, out);
            let r = compact_rec(nodes, models, s.right, out);
            if let Node::Split { left, right, .. } = &mut out[at] {
                *left = l;
                *right = r;
            }
        }
    }
    at
}

/// Sets every leaf's `n`, training `rmse` and prediction bounds by routing the growing
/// examples.
///
/// The bounds: a linear model fitted to a leaf's examples extrapolates without limit outside
/// them, and one example unlike the leaf's (exp2 on the Yujin map: 54 narrow-passage cells where
/// the leaf's examples had few) was predicted 176 s for 6.5 s — the held-out R² was −4.6 from that
/// one prediction. Cubist bounds its rules' predictions by the training range the same way.
fn fill_leaf_stats(tree: &mut ModelTree, data: &Dataset, extrapolation: f64) {
    let k = tree.nodes.len();
    let mut count = vec![0usize; k];
    let mut sse = vec![0.0; k];
    let mut range = vec![[f64::INFINITY, f64::NEG_INFINITY]; k];
    for (x, &y) in data.rows().zip(data.target()) {
        let mut i = 0;
        loop {
            match &tree.nodes[i] {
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
                Node::Leaf { model, .. } => {
                    let e = y - model.predict(x);
                    count[i] += 1;
                    sse[i] += e * e;
                    range[i] = [range[i][0].min(y), range[i][1].max(y)];
                    break;
                }
            }
        }
    }
    for (i, node) in tree.nodes.iter_mut().enumerate() {
        if let Node::Leaf {
            n, rmse, bounds, ..
        } = node
        {
            *n = count[i];
            *rmse = if count[i] > 0 {
                (sse[i] / count[i] as f64).sqrt()
            } else {
                0.0
            };
            let [lo, hi] = range[i];
            let wide = extrapolation * (hi - lo);
            *bounds = (count[i] > 0 && extrapolation.is_finite()).then_some([lo - wide, hi + wide]);
        }
    }
}
