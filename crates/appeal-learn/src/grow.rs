//! Growing the tree: greedy splits by standard-deviation reduction (Quinlan's M5).
//!
//! Every feature is sorted once; each node owns the same index range in every sorted list,
//! and a split stable-partitions each list, so every node's rows stay sorted by every feature
//! without sorting again. The best threshold of a feature is then one O(n) sweep with running
//! sums. A split maximises `SDR = sd(T) − Σ |Tᵢ|/|T| · sd(Tᵢ)` among thresholds midway between
//! distinct values that leave at least `min_leaf` examples, and at least `min_split_share` of
//! the node's, on each side (Weka M5P keeps a fifth: a split that cuts off a handful of
//! examples fits their noise, and on small data sets that costs more than it gains). A node is not split
//! beyond the depth limit, below `2·min_leaf` examples, or when its target varies less than 5 %
//! of the whole set's (M5's stopping rule). Every node, inner ones too, gets a linear model:
//! pruning compares it with the subtree below, smoothing blends it into the leaves.

use crate::params::{LeafModel, ModelTreeParams, NodeFeatures};
use crate::regression::{Fitted, Moments, fit_multi, fit_single};

/// A node of the grown (not yet pruned) tree, in preorder: children come after their parent.
#[derive(Debug, Clone)]
pub(crate) struct GrowNode {
    /// Training examples at the node.
    pub n: usize,
    /// The node's own model and its squared error on those examples.
    pub fit: Fitted,
    pub split: Option<GrowSplit>,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct GrowSplit {
    pub feature: usize,
    /// Rows with `x[feature] <= threshold` go left.
    pub threshold: f64,
    pub left: usize,
    pub right: usize,
}

/// Grows a tree on every row of `cols` / `y` (column-major features, one target per row).
pub(crate) fn grow(cols: &[Vec<f64>], y: &[f64], params: &ModelTreeParams) -> Vec<GrowNode> {
    let n = y.len();
    let order: Vec<Vec<u32>> = cols
        .iter()
        .map(|c| {
            let mut o: Vec<u32> = (0..n as u32).collect();
            o.sort_by(|&a, &b| c[a as usize].total_cmp(&c[b as usize]));
            o
        })
        .collect();
    let rows: Vec<u32> = (0..n as u32).collect();
    let all = Moments::of(&[], y, &rows, false);
    let mut g = Grower {
        cols,
        y,
        leaves: params.get_leaves(),
        node_features: params.get_node_features(),
        min_split_share: params.get_min_split_share(),
        max_depth: params.get_max_depth(),
        min_leaf: params.get_min_leaf(),
        min_sd: 0.05 * all.y_sd(),
        order,
        rows,
        goes_left: vec![false; n],
        scratch: Vec::with_capacity(n),
        nodes: Vec::new(),
    };
    g.build(0, n, 0);
    g.nodes
}

struct Grower<'a> {
    cols: &'a [Vec<f64>],
    y: &'a [f64],
    leaves: LeafModel,
    node_features: NodeFeatures,
    min_split_share: f64,
    max_depth: usize,
    min_leaf: usize,
    min_sd: f64,
    /// Per feature: row ids sorted by that feature; a node owns one range in each.
    order: Vec<Vec<u32>>,
    /// The same rows in id order (for the moments: a fixed summation order).
    rows: Vec<u32>,
    goes_left: Vec<bool>,
    scratch: Vec<u32>,
    nodes: Vec<GrowNode>,
}

impl Grower<'_> {
    /// Builds the node over rows `lo..hi`; returns its index and the features tested in its
    /// subtree (its own split included).
    fn build(&mut self, lo: usize, hi: usize, depth: usize) -> (usize, Vec<bool>) {
        let rows = &self.rows[lo..hi];
        let m = Moments::of(
            self.cols,
            self.y,
            rows,
            self.leaves == LeafModel::MultiVariate,
        );
        let idx = self.nodes.len();
        self.nodes.push(GrowNode {
            n: hi - lo,
            fit: crate::regression::fit_constant(&m),
            split: None,
        });
        let mut tested = vec![false; self.cols.len()];
        let sd = m.y_sd();
        if depth < self.max_depth
            && hi - lo >= 2 * self.min_leaf
            && sd > self.min_sd
            && let Some((feature, threshold, n_left)) = self.best_split(lo, hi, m.y_mean, sd)
        {
            self.partition(lo, hi, feature, threshold);
            let (left, tl) = self.build(lo, lo + n_left, depth + 1);
            let (right, tr) = self.build(lo + n_left, hi, depth + 1);
            for (t, (a, b)) in tested.iter_mut().zip(tl.iter().zip(&tr)) {
                *t = *a || *b;
            }
            tested[feature] = true;
            self.nodes[idx].split = Some(GrowSplit {
                feature,
                threshold,
                left,
                right,
            });
        }
        let allowed = match self.node_features {
            NodeFeatures::All => None,
            NodeFeatures::TestedBelow => Some(tested.as_slice()),
        };
        self.nodes[idx].fit = match self.leaves {
            LeafModel::SingleVariate => fit_single(&m, allowed),
            LeafModel::MultiVariate => fit_multi(&m, allowed),
        };
        (idx, tested)
    }

    /// The split with the largest standard-deviation reduction: (feature, threshold, rows left).
    fn best_split(&self, lo: usize, hi: usize, mean: f64, sd: f64) -> Option<(usize, f64, usize)> {
        let n = hi - lo;
        let nf = n as f64;
        let (mut s, mut ss) = (0.0, 0.0);
        for &r in &self.rows[lo..hi] {
            let v = self.y[r as usize] - mean;
            s += v;
            ss += v * v;
        }
        let sd_of =
            |cnt: f64, sum: f64, sq: f64| (sq / cnt - (sum / cnt) * (sum / cnt)).max(0.0).sqrt();
        let mut best: Option<(usize, f64, usize)> = None;
        let mut best_sdr = 1e-12 * sd;
        let min_side = self
            .min_leaf
            .max((self.min_split_share * nf).floor() as usize);
        for (f, order) in self.order.iter().enumerate() {
            let list = &order[lo..hi];
            let x = &self.cols[f];
            let (mut sl, mut ssl) = (0.0, 0.0);
            for i in 0..n - 1 {
                let v = self.y[list[i] as usize] - mean;
                sl += v;
                ssl += v * v;
                let nl = i + 1;
                if nl < min_side || n - nl < min_side {
                    continue;
                }
                let (a, b) = (x[list[i] as usize], x[list[i + 1] as usize]);
                if a >= b {
                    continue; // no threshold between equal values
                }
                let (nlf, nrf) = (nl as f64, (n - nl) as f64);
                let sdr =
                    sd - nlf / nf * sd_of(nlf, sl, ssl) - nrf / nf * sd_of(nrf, s - sl, ss - ssl);
                if sdr > best_sdr {
                    best_sdr = sdr;
                    let mut t = 0.5 * a + 0.5 * b;
                    if !(t >= a && t < b) {
                        t = a;
                    }
                    best = Some((f, t, nl));
                }
            }
        }
        best
    }

    /// Stable-partitions the node's range of every list into left (`x <= threshold`) then right.
    fn partition(&mut self, lo: usize, hi: usize, feature: usize, threshold: f64) {
        let x = &self.cols[feature];
        for &r in &self.rows[lo..hi] {
            self.goes_left[r as usize] = x[r as usize] <= threshold;
        }
        let goes_left = &self.goes_left;
        let scratch = &mut self.scratch;
        for list in self.order.iter_mut().chain(std::iter::once(&mut self.rows)) {
            let range = &mut list[lo..hi];
            scratch.clear();
            let mut w = 0;
            for i in 0..range.len() {
                let r = range[i];
                if goes_left[r as usize] {
                    range[w] = r;
                    w += 1;
                } else {
                    scratch.push(r);
                }
            }
            range[w..].copy_from_slice(scratch);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_function_is_split_at_the_step() {
        // y = 0 for x < 5, 10 for x >= 5; a second feature is noise.
        let x0: Vec<f64> = (0..40).map(|i| i as f64 / 4.0).collect();
        let x1: Vec<f64> = (0..40).map(|i| ((i * 17) % 40) as f64).collect();
        let y: Vec<f64> = x0
            .iter()
            .map(|&v| if v < 5.0 { 0.0 } else { 10.0 })
            .collect();
        let p = ModelTreeParams::default().leaves(LeafModel::SingleVariate);
        let nodes = grow(&[x0, x1], &y, &p);
        let s = nodes[0].split.expect("the root splits");
        assert_eq!(s.feature, 0);
        assert!(s.threshold > 4.75 && s.threshold < 5.0, "{}", s.threshold);
        assert_eq!(nodes[s.left].n, 20);
        // Both sides are constant: no further splits.
        assert!(nodes[s.left].split.is_none() && nodes[s.right].split.is_none());
        assert_eq!(nodes.len(), 3);
    }

    #[test]
    fn depth_and_leaf_size_limits_hold() {
        let x: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|v| (v * 0.3).sin() * 5.0 + v * v * 0.01)
            .collect();
        let p = ModelTreeParams::default().max_depth(3).min_leaf(7);
        let nodes = grow(std::slice::from_ref(&x), &y, &p);
        fn depth(nodes: &[GrowNode], i: usize) -> usize {
            match nodes[i].split {
                None => 0,
                Some(s) => 1 + depth(nodes, s.left).max(depth(nodes, s.right)),
            }
        }
        assert!(depth(&nodes, 0) <= 3);
        assert!(nodes.iter().all(|n| n.n >= 7));
        assert!(
            nodes
                .iter()
                .enumerate()
                .all(|(i, n)| n.split.is_none_or(|s| s.left > i && s.right > i))
        );
    }
}
