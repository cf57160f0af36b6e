//! Prediction intervals: split conformal prediction on held-out groups, normalized by a spread.
//!
//! A point prediction of a duration says nothing about how far off it may be. The intervals here
//! are *split conformal* (Vovk et al. 2005; Lei et al. 2018): the tree is fitted on one part of
//! the data, its residuals are measured on examples it never saw (whole held-out episodes), and
//! the interval at level L is the prediction plus the residual quantiles that cover L of them.
//! Why this and not quantiles in the leaves or an ensemble: it works with any point model (the
//! fitted tree stays exactly what it was, so every point figure is unchanged), it needs no
//! distributional assumption, and it comes with a finite-sample guarantee — when the new example
//! is exchangeable with the calibration examples, the interval covers it with probability at
//! least L — that quantile leaves (a few dozen examples each, in-sample) and ensembles do not
//! give.
//!
//! *Normalized* (Papadopoulos et al. 2008): the residual is divided by a spread σ(x) before its
//! quantiles are taken, and the interval is `ŷ + [q_lo, q_hi]·σ(x)`, so it is narrow where the
//! model is sure and wide where it is not. The two quantiles are taken separately (asymmetric
//! intervals: durations have a long upper tail — a robot is held up far more often than it
//! is early). Two spreads:
//! - [`Spread::LeafRmse`], for one example: the training RMSE of the leaf it falls into (floored
//!   at a tenth of the whole tree's, so a leaf that fitted its few examples exactly does not claim
//!   certainty);
//! - [`Spread::SqrtPrediction`], for a *task* (a sum of steps): `sqrt(max(ŷ, 1))`. If each step's
//!   error were independent with a variance growing with its duration, the spread of the sum
//!   would grow with the square root of the predicted total; the quantiles are calibrated on
//!   whole held-out tasks, so whatever correlation the steps of one task have (the same corridor,
//!   the same robot) is in the calibration, not assumed away. Only the predicted total is needed,
//!   which is all a projection or an errand order has.
//!
//! Coverage is guaranteed only at the calibration's own granularity, so the task interval is
//! calibrated on task totals and checked on task totals ([`coverage`]); adding step intervals
//! would not be honest. Each level L keeps the quantile pair with ranks `⌊(n+1)(1−L)/2⌋` and
//! `⌈(n+1)(1+L)/2⌉` of the n sorted scores; a level whose ranks fall outside `1..=n` (too few
//! calibration examples for it) is left out rather than claimed.

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::error::LearnError;
use crate::tree::ModelTree;

/// The levels a calibration keeps quantiles for (the reliability plot's nominal coverages).
pub const LEVELS: [f64; 6] = [0.5, 0.6, 0.7, 0.8, 0.9, 0.95];

/// The level of the intervals reports and the page show.
pub const NOMINAL: f64 = 0.8;

/// What a residual is divided by before its quantiles are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Spread {
    /// The training RMSE of the example's leaf (one step).
    LeafRmse,
    /// `sqrt(max(ŷ, 1))` of the predicted value (a task's total).
    SqrtPrediction,
}

impl Spread {
    /// σ for a prediction `predicted` (and its leaf's spread, for [`Spread::LeafRmse`]).
    pub fn of(self, predicted: f64, leaf_spread: f64) -> f64 {
        match self {
            Spread::LeafRmse => leaf_spread,
            Spread::SqrtPrediction => predicted.max(1.0).sqrt(),
        }
    }
}

/// Conformal quantiles of normalized residuals `(y − ŷ)/σ`, per level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conformal {
    pub spread: Spread,
    /// Calibration examples the quantiles come from.
    pub n: usize,
    /// The levels kept, increasing (those of [`LEVELS`] that `n` suffices for).
    pub levels: Vec<f64>,
    /// Per level, the lower and upper normalized-residual quantile.
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Conformal {
    /// The quantiles of the scores `(y − ŷ)/σ` at each of [`LEVELS`] that `scores.len()` allows.
    pub fn fit(scores: &[f64], spread: Spread) -> Conformal {
        let mut s: Vec<f64> = scores.iter().copied().filter(|v| v.is_finite()).collect();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let (mut levels, mut lower, mut upper) = (Vec::new(), Vec::new(), Vec::new());
        for level in LEVELS {
            let a = (1.0 - level) / 2.0;
            // The guard keeps 20 · 0.1 from flooring to 1 (0.1 is not exact in binary).
            let lo = ((n + 1) as f64 * a + 1e-9).floor() as usize;
            let hi = ((n + 1) as f64 * (1.0 - a) - 1e-9).ceil() as usize;
            if lo >= 1 && hi <= n {
                levels.push(level);
                lower.push(s[lo - 1]);
                upper.push(s[hi - 1]);
            }
        }
        Conformal {
            spread,
            n,
            levels,
            lower,
            upper,
        }
    }

    /// The interval at `level` around `predicted` with spread `sigma`; none when the level was
    /// not calibrated.
    pub fn interval(&self, predicted: f64, sigma: f64, level: f64) -> Option<[f64; 2]> {
        let i = self.levels.iter().position(|&l| (l - level).abs() < 1e-9)?;
        Some([
            predicted + self.lower[i] * sigma,
            predicted + self.upper[i] * sigma,
        ])
    }

    /// Checks what a model file holds; `field` names it (`intervals.step`) in the message.
    pub(crate) fn validate(&self, field: &str) -> Result<(), String> {
        let k = self.levels.len();
        if self.lower.len() != k || self.upper.len() != k {
            return Err(format!(
                "`{field}`: {k} levels but {} lower and {} upper quantiles; one of each per level",
                self.lower.len(),
                self.upper.len()
            ));
        }
        for (i, &l) in self.levels.iter().enumerate() {
            if !(l > 0.0 && l < 1.0) || (i > 0 && l <= self.levels[i - 1]) {
                return Err(format!(
                    "`{field}.levels[{i}]` = {l}: levels must be in (0, 1) and increasing"
                ));
            }
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(format!(
                    "`{field}.lower[{i}]`, `{field}.upper[{i}]` = {lo}, {hi}: they must be finite, lower first"
                ));
            }
        }
        if self.n == 0 && k > 0 {
            return Err(format!(
                "`{field}.n` = 0: quantiles need calibration examples"
            ));
        }
        Ok(())
    }
}

/// A model's calibrated intervals: for one step (an example) and, when the calibration data was
/// grouped into tasks, for a task's total.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intervals {
    /// Split conformal on which data (for reports), e.g. `435 examples, 41 tasks of 5 held-out episodes`.
    pub calibrated_on: String,
    pub step: Conformal,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<Conformal>,
}

impl Intervals {
    pub(crate) fn validate(&self) -> Result<(), String> {
        if self.step.spread != Spread::LeafRmse {
            return Err("`intervals.step.spread` must be `leaf-rmse`".into());
        }
        self.step.validate("intervals.step")?;
        if let Some(t) = &self.task {
            if t.spread != Spread::SqrtPrediction {
                return Err("`intervals.task.spread` must be `sqrt-prediction`".into());
            }
            t.validate("intervals.task")?;
        }
        Ok(())
    }
}

/// Empirical coverage of one level's intervals.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LevelCoverage {
    /// Nominal level.
    pub level: f64,
    /// Share of the truths inside their interval.
    pub covered: f64,
    /// Mean interval width (sharpness), in the target's unit.
    pub mean_width: f64,
}

/// How well calibrated a [`Conformal`] is on some data: per level, coverage and width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoverageReport {
    /// Examples (or tasks) checked.
    pub n: usize,
    pub levels: Vec<LevelCoverage>,
}

impl CoverageReport {
    /// The figures at `level`, if calibrated there.
    pub fn at(&self, level: f64) -> Option<&LevelCoverage> {
        self.levels.iter().find(|c| (c.level - level).abs() < 1e-9)
    }
}

/// Coverage of `conformal`'s intervals around `predicted` (spreads `sigma`) of `truth`.
pub fn coverage(
    conformal: &Conformal,
    truth: &[f64],
    predicted: &[f64],
    sigma: &[f64],
) -> CoverageReport {
    let n = truth.len();
    let levels = conformal
        .levels
        .iter()
        .map(|&level| {
            let (mut inside, mut width) = (0usize, 0.0);
            for i in 0..n {
                let [lo, hi] = conformal
                    .interval(predicted[i], sigma[i], level)
                    .expect("a calibrated level");
                inside += usize::from(lo <= truth[i] && truth[i] <= hi);
                width += hi - lo;
            }
            LevelCoverage {
                level,
                covered: inside as f64 / n.max(1) as f64,
                mean_width: width / n.max(1) as f64,
            }
        })
        .collect();
    CoverageReport { n, levels }
}

/// Coverage on held-out data, per step and per task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    pub step: CoverageReport,
    pub task: Option<CoverageReport>,
}

/// Sums per task: `tasks[i]` labels row i; the totals of truth and prediction per distinct
/// label, in order of first appearance.
pub fn task_totals(tasks: &[f64], truth: &[f64], predicted: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut index = std::collections::HashMap::new();
    let (mut y, mut p) = (Vec::new(), Vec::new());
    for i in 0..tasks.len() {
        let k = *index.entry((tasks[i] + 0.0).to_bits()).or_insert_with(|| {
            y.push(0.0);
            p.push(0.0);
            y.len() - 1
        });
        y[k] += truth[i];
        p[k] += predicted[i];
    }
    (y, p)
}

impl ModelTree {
    /// The spread σ of the leaf `x` falls into: its training RMSE, at least a tenth of the whole
    /// tree's (and never 0).
    pub fn leaf_spread(&self, x: &[f64]) -> f64 {
        let rmse = self.leaf_stats(x).rmse;
        let floor = 0.1 * self.summary.grow.rmse;
        rmse.max(if floor.is_finite() { floor } else { 0.0 })
            .max(1e-9)
    }

    /// The calibrated intervals, when the model has them (files written before intervals, and
    /// trees never calibrated, have none and claim none).
    pub fn intervals(&self) -> Option<&Intervals> {
        self.intervals.as_ref()
    }

    /// The model with these intervals (from [`ModelTree::calibrate`]).
    pub fn with_intervals(mut self, intervals: Option<Intervals>) -> Self {
        self.intervals = intervals;
        self
    }

    /// The interval at `level` of one example's prediction (none without calibration there).
    pub fn predict_interval(&self, x: &[f64], level: f64) -> Option<[f64; 2]> {
        let step = &self.intervals()?.step;
        step.interval(self.predict(x), self.leaf_spread(x), level)
    }

    /// The interval at `level` of a task whose steps' predictions add up to `total`.
    pub fn task_interval(&self, total: f64, level: f64) -> Option<[f64; 2]> {
        let t = self.intervals()?.task.as_ref()?;
        t.interval(total, t.spread.of(total, 0.0), level)
    }

    /// Predictions and leaf spreads for every row (columns matched by name).
    fn predictions_and_spreads(
        &self,
        data: &Dataset,
        file: &str,
    ) -> Result<(Vec<f64>, Vec<f64>), LearnError> {
        let data = data.select_features(&self.feature_names, file)?;
        Ok(data
            .rows()
            .map(|x| (self.predict(x), self.leaf_spread(x)))
            .unzip())
    }

    /// Split-conformal intervals calibrated on `data`, which the tree must not have been fitted
    /// on; `tasks` (one label per row) adds task-level intervals; `file` names the data.
    pub fn calibrate(
        &self,
        data: &Dataset,
        tasks: Option<&[f64]>,
        file: &str,
    ) -> Result<Intervals, LearnError> {
        let (p, s) = self.predictions_and_spreads(data, file)?;
        let y = data.target();
        let scores: Vec<f64> = (0..y.len()).map(|i| (y[i] - p[i]) / s[i]).collect();
        let step = Conformal::fit(&scores, Spread::LeafRmse);
        let task = match tasks {
            Some(t) => {
                check_labels(t, data.len())?;
                let (ty, tp) = task_totals(t, y, &p);
                let scores: Vec<f64> = ty
                    .iter()
                    .zip(&tp)
                    .map(|(&y, &p)| (y - p) / Spread::SqrtPrediction.of(p, 0.0))
                    .collect();
                Some(Conformal::fit(&scores, Spread::SqrtPrediction))
            }
            None => None,
        };
        let calibrated_on = match &task {
            Some(t) => format!("{} examples, {} tasks ({file})", step.n, t.n),
            None => format!("{} examples ({file})", step.n),
        };
        Ok(Intervals {
            calibrated_on,
            step,
            task,
        })
    }

    /// Coverage and width of the model's intervals on `data` (and its tasks); none when the model
    /// has no intervals.
    pub fn check_intervals(
        &self,
        data: &Dataset,
        tasks: Option<&[f64]>,
        file: &str,
    ) -> Result<Option<Calibration>, LearnError> {
        let Some(iv) = self.intervals() else {
            return Ok(None);
        };
        let (p, s) = self.predictions_and_spreads(data, file)?;
        let y = data.target();
        let step = coverage(&iv.step, y, &p, &s);
        let task = match (tasks, &iv.task) {
            (Some(t), Some(tc)) => {
                check_labels(t, data.len())?;
                let (ty, tp) = task_totals(t, y, &p);
                let sigma: Vec<f64> = tp.iter().map(|&p| tc.spread.of(p, 0.0)).collect();
                Some(coverage(tc, &ty, &tp, &sigma))
            }
            _ => None,
        };
        Ok(Some(Calibration { step, task }))
    }
}

fn check_labels(tasks: &[f64], rows: usize) -> Result<(), LearnError> {
    if tasks.len() != rows {
        return Err(LearnError::InvalidData(format!(
            "{} task labels for {rows} rows",
            tasks.len()
        )));
    }
    Ok(())
}

/// Calibrates on one half of the held-out groups and checks on the other: the honest way to
/// report coverage from one held-out set. The distinct `groups` (one per row of `held_out`) are
/// permuted with `seed` and alternately assigned, so neither half shares an episode with the
/// other. Returns the intervals (from the first half) and their coverage on the second.
pub fn calibrate_held_out(
    tree: &ModelTree,
    held_out: &Dataset,
    groups: &[f64],
    tasks: Option<&[f64]>,
    seed: u64,
    file: &str,
) -> Result<(Intervals, Calibration), LearnError> {
    check_labels(groups, held_out.len())?;
    let (ci, ki) = held_out.split_group_indices(groups, seed, 0.5)?;
    let (calib, check) = (held_out.subset(&ci), held_out.subset(&ki));
    let pick = |t: &[f64], idx: &[usize]| idx.iter().map(|&i| t[i]).collect::<Vec<f64>>();
    let (ct, kt) = match tasks {
        Some(t) => {
            check_labels(t, held_out.len())?;
            (Some(pick(t, &ci)), Some(pick(t, &ki)))
        }
        None => (None, None),
    };
    let iv = tree.calibrate(&calib, ct.as_deref(), file)?;
    let with = tree.clone().with_intervals(Some(iv.clone()));
    let cal = with
        .check_intervals(&check, kt.as_deref(), file)?
        .expect("the tree has intervals");
    Ok((iv, cal))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn quantile_ranks_follow_the_finite_sample_rule() {
        // n = 19: level 0.8 → ranks ⌊20·0.1⌋ = 2 and ⌈20·0.9⌉ = 18.
        let scores: Vec<f64> = (1..=19).map(f64::from).collect();
        let c = Conformal::fit(&scores, Spread::LeafRmse);
        let i = c.levels.iter().position(|&l| l == 0.8).unwrap();
        assert_eq!((c.lower[i], c.upper[i]), (2.0, 18.0));
        // 0.95 needs ⌈20·0.975⌉ = 20 > 19: not claimed.
        assert!(!c.levels.contains(&0.95));
        assert_eq!(c.interval(10.0, 2.0, 0.8), Some([14.0, 46.0]));
        assert_eq!(c.interval(10.0, 2.0, 0.95), None);
        assert!(Conformal::fit(&[], Spread::LeafRmse).levels.is_empty());
    }

    /// The leaf statistics say where the tree learned from few examples and how well it fits.
    #[test]
    fn leaf_stats_count_the_examples_of_each_leaf() {
        // Nine in ten examples at x < 5; the few beyond are noisy.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let rows: Vec<Vec<f64>> = (0..1000)
            .map(|i| {
                let x: f64 = rng.random_range(0.0..5.0);
                vec![if i % 10 == 0 { x + 5.0 } else { x }]
            })
            .collect();
        let y: Vec<f64> = rows
            .iter()
            .map(|r| {
                let e: f64 = rng.random_range(-1.0..1.0);
                if r[0] < 5.0 {
                    2.0 * r[0] + 0.1 * e
                } else {
                    30.0 + 5.0 * e
                }
            })
            .collect();
        let data = Dataset::new(vec!["x".into()], "y", rows.clone(), y).unwrap();
        let tree = ModelTree::params().fit(&data).unwrap();
        let (dense, sparse) = (tree.leaf_stats(&[2.0]), tree.leaf_stats(&[8.0]));
        assert!(
            sparse.n < dense.n && sparse.n <= 100,
            "{dense:?} {sparse:?}"
        );
        assert!(sparse.rmse > 10.0 * dense.rmse, "{dense:?} {sparse:?}");
        // Every training example is in exactly one leaf.
        let mut leaves: Vec<(usize, u64)> = rows
            .iter()
            .map(|r| {
                let l = tree.leaf_stats(r);
                (l.n, l.rmse.to_bits())
            })
            .collect();
        leaves.sort_unstable();
        leaves.dedup();
        assert_eq!(leaves.iter().map(|l| l.0).sum::<usize>(), 1000);
    }

    /// Two regimes (x < 5: y = 2x with little noise; beyond: y = 20 + x/2 with much more), the
    /// noise skewed: the 80 % interval of a tree calibrated on held-out data covers 75–85 % of a
    /// large fresh set, per step and per task.
    #[test]
    fn eighty_percent_intervals_cover_eighty_percent_of_fresh_data() {
        let make = |seed: u64, n: usize| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let rows: Vec<Vec<f64>> = (0..n).map(|_| vec![rng.random_range(0.0..10.0)]).collect();
            let y: Vec<f64> = rows
                .iter()
                .map(|r| {
                    let e: f64 = -rng.random::<f64>().ln() - 1.0;
                    if r[0] < 5.0 {
                        2.0 * r[0] + 0.3 * e
                    } else {
                        20.0 + 0.5 * r[0] + 3.0 * e
                    }
                })
                .collect();
            Dataset::new(vec!["x".into()], "y", rows, y).unwrap()
        };
        let tasks = |n: usize| (0..n).map(|i| (i / 5) as f64).collect::<Vec<f64>>();
        let tree = ModelTree::params().fit(&make(1, 2000)).unwrap();
        let calib = make(2, 1500);
        let iv = tree.calibrate(&calib, Some(&tasks(1500)), "calib").unwrap();
        let tree = tree.with_intervals(Some(iv));
        let fresh = make(3, 20000);
        let cal = tree
            .check_intervals(&fresh, Some(&tasks(20000)), "fresh")
            .unwrap()
            .unwrap();
        let step = cal.step.at(NOMINAL).unwrap();
        assert!((0.75..=0.85).contains(&step.covered), "{step:?}");
        let task = cal.task.as_ref().unwrap().at(NOMINAL).unwrap();
        assert!((0.75..=0.85).contains(&task.covered), "{task:?}");
        // Wider at 0.95 than at 0.5, and the leaf spread makes them narrow where x is small.
        let w = |l: f64| cal.step.at(l).unwrap().mean_width;
        assert!(w(0.95) > w(0.8) && w(0.8) > w(0.5));
        let [lo1, hi1] = tree.predict_interval(&[1.0], NOMINAL).unwrap();
        let [lo9, hi9] = tree.predict_interval(&[9.0], NOMINAL).unwrap();
        assert!(hi1 - lo1 < hi9 - lo9, "{lo1}..{hi1} vs {lo9}..{hi9}");
        // A task interval holds its total.
        let [a, b] = tree.task_interval(50.0, NOMINAL).unwrap();
        assert!(a < 50.0 && 50.0 < b);
    }

    #[test]
    fn held_out_halves_share_no_group() {
        let n = 400;
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let rows: Vec<Vec<f64>> = (0..n).map(|_| vec![rng.random_range(0.0..1.0)]).collect();
        let y: Vec<f64> = rows.iter().map(|r| r[0] + rng.random::<f64>()).collect();
        let d = Dataset::new(vec!["x".into()], "y", rows, y).unwrap();
        let groups: Vec<f64> = (0..n).map(|i| (i / 20) as f64).collect();
        let (a, b) = d.split_group_indices(&groups, 4, 0.5).unwrap();
        assert_eq!(a.len() + b.len(), n);
        let ga: std::collections::HashSet<u64> = a.iter().map(|&i| groups[i] as u64).collect();
        assert!(b.iter().all(|&i| !ga.contains(&(groups[i] as u64))));
        let tree = ModelTree::params().fit(&d).unwrap();
        let (iv, cal) = calibrate_held_out(&tree, &d, &groups, None, 4, "d").unwrap();
        assert_eq!(iv.step.n, a.len());
        assert_eq!(cal.step.n, b.len());
        assert!(cal.task.is_none());
    }
}
