//! Least-squares fits for a tree node: constant, single-variate, multivariate with attribute
//! elimination — all from the node's centred moments, so trying many models costs no data pass.
//!
//! Multivariate fits (Karalič 1992; Quinlan 1992) are made robust the usual way: constant
//! features are left out, features are scaled to unit norm, a tiny ridge (1e-10) keeps the
//! normal equations positive definite, and a feature that the earlier ones explain to within
//! 1e-7 of its variance (collinear) is dropped while factorising. Then, as in M5, terms are
//! removed greedily by the estimated error
//! `rmse · (n + 2v)/(n − v)` (`v` = number of parameters; the `2` is Weka M5P's pruning
//! multiplier): each round drops the term whose removal raises the squared error least
//! (`bⱼ² / (A⁻¹)ⱼⱼ`, exact for least squares), down to the constant, and the subset along
//! that path with the lowest estimated error is kept.

use crate::linear::{LinearModel, Term};

/// Ridge added to the unit diagonal of the scaled normal equations.
const RIDGE: f64 = 1e-10;
/// A feature whose residual variance after the earlier features is below this fraction of its
/// own is collinear with them and dropped.
const COLLINEAR: f64 = 1e-7;
/// M5's compensation `(n + PENALTY·v)/(n − v)`; Weka M5P uses 2.
pub(crate) const PENALTY: f64 = 2.0;
/// A model with `v > 1` parameters needs more than this many examples per parameter to be
/// considered at all: near-interpolating fits in small leaves have a tiny training error that
/// the compensation cannot undo, and they extrapolate wildly (seen on boston_housing).
pub(crate) const MIN_EXAMPLES_PER_PARAM: usize = 2;

/// Centred first and second moments of a node's examples.
pub(crate) struct Moments {
    pub n: usize,
    pub mean: Vec<f64>,
    pub y_mean: f64,
    /// `(d+1)²`, row-major; index `d` is the target. Only filled in full for multivariate fits
    /// (the diagonal and the target column always are).
    g: Vec<f64>,
    d: usize,
    /// The centred examples, row-major `n × (d+1)` (target last): squared errors are summed
    /// from residuals, not from the moments, which would cancel catastrophically for good fits.
    z: Vec<f64>,
}

impl Moments {
    /// Moments of `rows`; `full` computes every cross product (multivariate), otherwise only
    /// what single-variate fits need.
    pub fn of(cols: &[Vec<f64>], y: &[f64], rows: &[u32], full: bool) -> Moments {
        let d = cols.len();
        let n = rows.len();
        let nf = n.max(1) as f64;
        let mean: Vec<f64> = cols
            .iter()
            .map(|c| rows.iter().map(|&r| c[r as usize]).sum::<f64>() / nf)
            .collect();
        let y_mean = rows.iter().map(|&r| y[r as usize]).sum::<f64>() / nf;
        let w = d + 1;
        let mut z = Vec::with_capacity(n * w);
        for &r in rows {
            let r = r as usize;
            for (c, m) in cols.iter().zip(&mean) {
                z.push(c[r] - m);
            }
            z.push(y[r] - y_mean);
        }
        let mut g = vec![0.0; w * w];
        for zr in z.chunks_exact(w) {
            if full {
                for j in 0..w {
                    let a = zr[j];
                    let row = &mut g[j * w..(j + 1) * w];
                    for k in j..w {
                        row[k] += a * zr[k];
                    }
                }
            } else {
                let yv = zr[d];
                for j in 0..d {
                    g[j * w + j] += zr[j] * zr[j];
                    g[j * w + d] += zr[j] * yv;
                }
                g[d * w + d] += yv * yv;
            }
        }
        for j in 0..w {
            for k in 0..j {
                g[j * w + k] = g[k * w + j];
            }
        }
        Moments {
            n,
            mean,
            y_mean,
            g,
            d,
            z,
        }
    }

    fn cxx(&self, j: usize, k: usize) -> f64 {
        self.g[j * (self.d + 1) + k]
    }

    fn cxy(&self, j: usize) -> f64 {
        self.g[j * (self.d + 1) + self.d]
    }

    /// Σ (y − ȳ)².
    pub fn syy(&self) -> f64 {
        self.g[self.d * (self.d + 1) + self.d]
    }

    /// Σ (y − ŷ)² of the model `ȳ + Σ coef·(x_f − x̄_f)` over `(feature, coef)` terms.
    fn sse(&self, terms: &[(usize, f64)]) -> f64 {
        let w = self.d + 1;
        self.z
            .chunks_exact(w)
            .map(|zr| {
                let mut e = zr[self.d];
                for &(f, c) in terms {
                    e -= c * zr[f];
                }
                e * e
            })
            .sum()
    }

    /// The target's (population) standard deviation at this node.
    pub fn y_sd(&self) -> f64 {
        (self.syy() / self.n.max(1) as f64).sqrt()
    }

    /// Features that vary at this node (a constant one cannot be fitted, only confuse), among
    /// the `allowed` ones (all when `None`).
    fn varying(&self, allowed: Option<&[bool]>) -> Vec<usize> {
        (0..self.d)
            .filter(|&j| allowed.is_none_or(|a| a[j]))
            .filter(|&j| {
                let sd = (self.cxx(j, j) / self.n.max(1) as f64).sqrt();
                sd > 0.0 && sd > 1e-9 * self.mean[j].abs()
            })
            .collect()
    }
}

/// A fitted node model and its squared error on the node's examples.
#[derive(Debug, Clone)]
pub(crate) struct Fitted {
    pub model: LinearModel,
    pub sse: f64,
}

/// M5's estimated error of a model with `v` parameters and squared error `sse` on `n`
/// examples: `rmse · (n + 2v)/(n − v)`; infinite when `n ≤ v` (the fit says nothing) and,
/// beyond the constant, when `n ≤ 2v`.
pub(crate) fn estimated_error(sse: f64, n: usize, v: usize) -> f64 {
    if n <= v || (v > 1 && n <= MIN_EXAMPLES_PER_PARAM * v) {
        return f64::INFINITY;
    }
    let (n, v) = (n as f64, v as f64);
    (sse.max(0.0) / n).sqrt() * (n + PENALTY * v) / (n - v)
}

/// The node mean.
pub(crate) fn fit_constant(m: &Moments) -> Fitted {
    Fitted {
        model: LinearModel::constant(m.y_mean),
        sse: m.sse(&[]),
    }
}

/// The best single feature by squared error, `y = a·x + b`, among the `allowed` ones (all
/// when `None`); the constant when that has the lower estimated error.
pub(crate) fn fit_single(m: &Moments, allowed: Option<&[bool]>) -> Fitted {
    let constant = fit_constant(m);
    let mut best: Option<(usize, f64)> = None;
    for j in m.varying(allowed) {
        let sse = m.syy() - m.cxy(j) * m.cxy(j) / m.cxx(j, j);
        if best.is_none_or(|(_, b)| sse < b) {
            best = Some((j, sse));
        }
    }
    let Some((j, _)) = best else {
        return constant;
    };
    let coef = m.cxy(j) / m.cxx(j, j);
    let sse = m.sse(&[(j, coef)]);
    if estimated_error(sse, m.n, 2) >= estimated_error(constant.sse, m.n, 1) {
        return constant;
    }
    Fitted {
        model: LinearModel {
            intercept: m.y_mean - coef * m.mean[j],
            terms: vec![Term { feature: j, coef }],
        },
        sse,
    }
}

/// Multivariate least squares over the varying, non-collinear features among the `allowed`
/// ones (all when `None`), then greedy term elimination by estimated error (see the module
/// docs).
pub(crate) fn fit_multi(m: &Moments, allowed: Option<&[bool]>) -> Fitted {
    let cand = m.varying(allowed);
    if cand.is_empty() {
        return fit_constant(m);
    }
    let norm: Vec<f64> = cand.iter().map(|&j| m.cxx(j, j).sqrt()).collect();
    let s = cand.len();
    // Scaled normal equations: A = ZᵀZ with unit-norm columns, r = Zᵀy.
    let mut a = vec![0.0; s * s];
    let mut r = vec![0.0; s];
    for p in 0..s {
        r[p] = m.cxy(cand[p]) / norm[p];
        for q in 0..s {
            a[p * s + q] = m.cxx(cand[p], cand[q]) / (norm[p] * norm[q]);
        }
    }
    let exact = |set: &[usize], b: &[f64]| {
        let terms: Vec<(usize, f64)> = set
            .iter()
            .zip(b)
            .map(|(&p, &bp)| (cand[p], bp / norm[p]))
            .collect();
        m.sse(&terms)
    };
    let mut set = independent(&a, s);
    let mut sol = solve(&a, &r, s, &set);
    sol.sse = exact(&set, &sol.b);
    // Walk the whole backward path (every term removed in turn) and keep the subset with the
    // lowest estimated error: stopping at the first step that does not improve gets stuck
    // when a small node starts with nearly as many terms as examples.
    let mut best = (
        estimated_error(sol.sse, m.n, set.len() + 1),
        set.clone(),
        sol.b.clone(),
        sol.sse,
    );
    while !set.is_empty() {
        let drop = (0..set.len())
            .map(|i| sol.b[i] * sol.b[i] / sol.inv_diag[i])
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(i, _)| i)
            .unwrap_or(0);
        set.remove(drop);
        sol = solve(&a, &r, s, &set);
        sol.sse = exact(&set, &sol.b);
        let est = estimated_error(sol.sse, m.n, set.len() + 1);
        if est <= best.0 {
            best = (est, set.clone(), sol.b.clone(), sol.sse);
        }
    }
    let (_, set, b, sse) = best;
    if set.is_empty() {
        return fit_constant(m);
    }
    let mut intercept = m.y_mean;
    let mut terms = Vec::with_capacity(set.len());
    for (i, &p) in set.iter().enumerate() {
        let coef = b[i] / norm[p];
        intercept -= coef * m.mean[cand[p]];
        terms.push(Term {
            feature: cand[p],
            coef,
        });
    }
    Fitted {
        model: LinearModel { intercept, terms },
        sse,
    }
}

/// The columns of `a` (s×s, unit diagonal) that are not collinear with earlier ones.
fn independent(a: &[f64], s: usize) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::with_capacity(s);
    let mut l: Vec<f64> = Vec::new(); // row-major lower factor over `kept`
    for p in 0..s {
        let k = kept.len();
        let mut row = vec![0.0; k + 1];
        for i in 0..k {
            let mut v = a[p * s + kept[i]];
            for t in 0..i {
                v -= row[t] * l[i * s + t];
            }
            row[i] = v / l[i * s + i];
        }
        let pivot = a[p * s + p] + RIDGE - row[..k].iter().map(|x| x * x).sum::<f64>();
        if pivot > COLLINEAR {
            row[k] = pivot.sqrt();
            l.resize((k + 1) * s, 0.0);
            l[k * s..k * s + k + 1].copy_from_slice(&row);
            kept.push(p);
        }
    }
    kept
}

/// Solves `L Lᵀ x = rhs` (forward, then backward substitution).
fn chol_solve(l: &[f64], k: usize, rhs: &[f64]) -> Vec<f64> {
    let mut w = vec![0.0; k];
    for i in 0..k {
        let mut v = rhs[i];
        for t in 0..i {
            v -= l[i * k + t] * w[t];
        }
        w[i] = v / l[i * k + i];
    }
    let mut x = vec![0.0; k];
    for i in (0..k).rev() {
        let mut v = w[i];
        for t in i + 1..k {
            v -= l[t * k + i] * x[t];
        }
        x[i] = v / l[i * k + i];
    }
    x
}

struct Solution {
    b: Vec<f64>,
    inv_diag: Vec<f64>,
    sse: f64,
}

/// Ridge least squares restricted to `set`: coefficients and the diagonal of the inverse (the
/// caller sums the squared error from residuals).
fn solve(a: &[f64], r: &[f64], s: usize, set: &[usize]) -> Solution {
    let k = set.len();
    let mut l = vec![0.0; k * k];
    for i in 0..k {
        for j in 0..=i {
            let mut v = a[set[i] * s + set[j]] + if i == j { RIDGE } else { 0.0 };
            for t in 0..j {
                v -= l[i * k + t] * l[j * k + t];
            }
            l[i * k + j] = if i == j {
                v.max(RIDGE).sqrt()
            } else {
                v / l[j * k + j]
            };
        }
    }
    let rhs: Vec<f64> = set.iter().map(|&p| r[p]).collect();
    let mut b = chol_solve(&l, k, &rhs);
    // One step of iterative refinement against the unridged A removes the ridge's bias
    // (to second order) where A is well conditioned.
    let resid: Vec<f64> = (0..k)
        .map(|i| rhs[i] - (0..k).map(|j| a[set[i] * s + set[j]] * b[j]).sum::<f64>())
        .collect();
    for (bi, di) in b.iter_mut().zip(chol_solve(&l, k, &resid)) {
        *bi += di;
    }
    // diag(A⁻¹) = column sums of squares of L⁻¹.
    let mut inv_diag = vec![0.0; k];
    let mut col = vec![0.0; k];
    for j in 0..k {
        col.iter_mut().for_each(|c| *c = 0.0);
        col[j] = 1.0 / l[j * k + j];
        for i in j + 1..k {
            let mut v = 0.0;
            for t in j..i {
                v -= l[i * k + t] * col[t];
            }
            col[i] = v / l[i * k + i];
        }
        inv_diag[j] = col[j..].iter().map(|c| c * c).sum();
    }
    Solution {
        b,
        inv_diag,
        sse: f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(cols: &[Vec<f64>], y: &[f64]) -> Moments {
        let rows: Vec<u32> = (0..y.len() as u32).collect();
        Moments::of(cols, y, &rows, true)
    }

    #[test]
    fn exact_multivariate_fit_recovers_coefficients() {
        // y = 1 + 2·x0 − 3·x1, noise-free; x2 is constant, x3 = 2·x0 (collinear).
        let x0: Vec<f64> = (0..20).map(|i| (i as f64 * 0.37).sin()).collect();
        let x1: Vec<f64> = (0..20).map(|i| (i as f64 * 0.11).cos()).collect();
        let x2 = vec![5.0; 20];
        let x3: Vec<f64> = x0.iter().map(|v| 2.0 * v).collect();
        let y: Vec<f64> = x0
            .iter()
            .zip(&x1)
            .map(|(a, b)| 1.0 + 2.0 * a - 3.0 * b)
            .collect();
        let f = fit_multi(&moments(&[x0.clone(), x1, x2, x3], &y), None);
        assert!(f.sse < 1e-12, "sse {}", f.sse);
        let feats: Vec<usize> = f.model.terms.iter().map(|t| t.feature).collect();
        assert_eq!(feats, [0, 1], "constant and collinear features are dropped");
        assert!((f.model.terms[0].coef - 2.0).abs() < 1e-6);
        assert!((f.model.terms[1].coef + 3.0).abs() < 1e-6);
        assert!((f.model.intercept - 1.0).abs() < 1e-6);
    }

    #[test]
    fn elimination_drops_an_irrelevant_noise_feature() {
        // y depends on x0 only; x1 is unrelated. With 200 rows the x1 term does not pay.
        let x0: Vec<f64> = (0..200).map(|i| i as f64 / 200.0).collect();
        let x1: Vec<f64> = (0..200)
            .map(|i| ((i * 7919) % 200) as f64 / 200.0)
            .collect();
        let y: Vec<f64> = (0..200)
            .map(|i| 3.0 * x0[i] + 0.01 * ((i * 31 % 17) as f64 - 8.0))
            .collect();
        let f = fit_multi(&moments(&[x0, x1], &y), None);
        let feats: Vec<usize> = f.model.terms.iter().map(|t| t.feature).collect();
        assert_eq!(feats, [0]);
    }

    #[test]
    fn single_variate_picks_the_best_feature_or_the_constant() {
        let x0: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let x1: Vec<f64> = (0..10).map(|i| (i * i) as f64).collect();
        let y: Vec<f64> = x1.iter().map(|v| 0.5 * v + 1.0).collect();
        let rows: Vec<u32> = (0..10).collect();
        let f = fit_single(&Moments::of(&[x0.clone(), x1], &y, &rows, false), None);
        assert_eq!(f.model.terms.len(), 1);
        assert_eq!(f.model.terms[0].feature, 1);
        assert!((f.model.terms[0].coef - 0.5).abs() < 1e-12);
        // A constant target: the constant model.
        let f = fit_single(&Moments::of(&[x0], &[2.0; 10], &rows, false), None);
        assert!(f.model.terms.is_empty());
        assert_eq!(f.model.intercept, 2.0);
    }

    #[test]
    fn estimated_error_compensates_for_parameters() {
        assert_eq!(estimated_error(4.0, 4, 1), 1.0 * 6.0 / 3.0);
        assert!(estimated_error(1.0, 3, 3).is_infinite());
        assert!(estimated_error(1.0, 10, 3) > estimated_error(1.0, 10, 2));
    }

    #[test]
    fn one_row_and_underdetermined_fits_are_finite() {
        let f = fit_multi(&moments(&[vec![1.0]], &[3.0]), None);
        assert_eq!(f.model, LinearModel::constant(3.0));
        let cols: Vec<Vec<f64>> = (0..6)
            .map(|j| (0..3).map(|i| (i * j) as f64 + j as f64).collect())
            .collect();
        let f = fit_multi(&moments(&cols, &[1.0, 2.0, 4.0]), None);
        assert!(f.model.intercept.is_finite());
        assert!(
            f.model.terms.len() < 2,
            "n = 3 supports at most one term: {:?}",
            f.model
        );
    }
}
