//! The learner's behaviour: recovering known functions, pruning, edge cases, determinism.

mod common;

use appeal_learn::{Dataset, LeafModel, ModelTree, Node, Pruning};
use proptest::prelude::*;

/// A known piecewise-linear function with a level jump at each boundary (so the regions are
/// what the standard-deviation criterion sees first): three regions, noise sd 0.01.
///   x0 <= 0.4:              y =  1 + 2·x1
///   x0 >  0.4, x1 <= 0.5:   y = 20 − 3·x1 + 4·x2
///   x0 >  0.4, x1 >  0.5:   y = 40 + 5·x0 − 2·x2
fn three_regions(n: usize, seed: u64) -> Dataset {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut rows = Vec::new();
    let mut y = Vec::new();
    for _ in 0..n {
        let x: Vec<f64> = (0..4).map(|_| rng.random::<f64>()).collect();
        let t = if x[0] <= 0.4 {
            1.0 + 2.0 * x[1]
        } else if x[1] <= 0.5 {
            20.0 - 3.0 * x[1] + 4.0 * x[2]
        } else {
            40.0 + 5.0 * x[0] - 2.0 * x[2]
        };
        y.push(t + 0.01 * common::normal(&mut rng));
        rows.push(x);
    }
    let names = (0..4).map(|i| format!("x{i}")).collect();
    Dataset::new(names, "y", rows, y).unwrap()
}

fn coef(model: &appeal_learn::LinearModel, f: usize) -> f64 {
    model
        .terms
        .iter()
        .find(|t| t.feature == f)
        .map_or(0.0, |t| t.coef)
}

#[test]
fn recovers_a_known_piecewise_linear_function() {
    let data = three_regions(3000, 11);
    // Unsmoothed: the leaves are then exactly the fitted models.
    let tree = ModelTree::params().smoothing(false).fit(&data).unwrap();
    assert_eq!(tree.n_leaves(), 3, "{}", tree.rules().to_text_rounded(4));
    // Each leaf's model is one of the true ones, within tolerance, with no spurious terms.
    let truths: [(f64, [f64; 4]); 3] = [
        (1.0, [0.0, 2.0, 0.0, 0.0]),
        (20.0, [0.0, -3.0, 4.0, 0.0]),
        (40.0, [5.0, 0.0, -2.0, 0.0]),
    ];
    let mut found = [false; 3];
    for node in tree.nodes() {
        if let Node::Leaf { model, n, rmse, .. } = node {
            let k = truths
                .iter()
                .position(|(c, _)| (model.intercept - c).abs() < 0.05)
                .unwrap_or_else(|| panic!("unexpected leaf model {model:?}"));
            found[k] = true;
            for (f, want) in truths[k].1.iter().enumerate() {
                assert!(
                    (coef(model, f) - want).abs() < 0.02,
                    "leaf {k} x{f}: {model:?}"
                );
            }
            assert!(*rmse < 0.015 && *n > 500, "n={n} rmse={rmse}");
        }
    }
    assert!(found.iter().all(|&f| f));
    // The splits are where the regions meet.
    let thresholds: Vec<(usize, f64)> = tree
        .nodes()
        .iter()
        .filter_map(|n| match n {
            Node::Split {
                feature, threshold, ..
            } => Some((*feature, *threshold)),
            _ => None,
        })
        .collect();
    assert!(
        thresholds
            .iter()
            .any(|&(f, t)| f == 0 && (t - 0.4).abs() < 0.01),
        "{thresholds:?}"
    );
    assert!(
        thresholds
            .iter()
            .any(|&(f, t)| f == 1 && (t - 0.5).abs() < 0.01),
        "{thresholds:?}"
    );
    let test = three_regions(500, 12);
    assert!(tree.evaluate(&test, "test").unwrap().rmse < 0.02);
}

#[test]
fn single_variate_leaves_use_one_feature_each() {
    let data = common::nav_like(2000, 5);
    // Smoothing would blend in the ancestors' features.
    let tree = ModelTree::params()
        .leaves(LeafModel::SingleVariate)
        .smoothing(false)
        .pruning(Pruning::ReducedError { fraction: 0.3 })
        .fit(&data)
        .unwrap();
    for r in &tree.rules().rules {
        assert!(r.model.terms.len() <= 1, "{:?}", r.model);
    }
    assert!(tree.depth() <= 7);
    // It explains most of the variance of a path-length-driven duration.
    assert!(
        tree.summary().prune.unwrap().r2 > 0.8,
        "{:?}",
        tree.summary()
    );
}

#[test]
fn the_paper_setting_gives_a_small_rule_set() {
    // Experiment 1: single-variate leaves, depth 7, reduced-error pruning, ~7000 examples.
    let data = common::nav_like(7000, 1);
    let tree = ModelTree::params()
        .leaves(LeafModel::SingleVariate)
        .max_depth(7)
        .pruning(Pruning::ReducedError { fraction: 0.3 })
        .seed(1)
        .fit(&data)
        .unwrap();
    let rules = tree.rules();
    let pre: Vec<usize> = rules.rules.iter().map(|r| r.n_preconditions()).collect();
    assert!(rules.rules.len() >= 2 && rules.rules.len() < tree.summary().leaves_grown);
    assert!(pre.iter().all(|&p| (1..=14).contains(&p)), "{pre:?}");
}

#[test]
fn reduced_error_pruning_matches_the_unpruned_tree_before_pruning() {
    let all = common::piecewise(1200, 4, 0.5);
    let split = all.split(9, 0.25, 0.0).unwrap();
    // Unbounded leaves: pruning decides on the grown models as they are.
    let params = ModelTree::params()
        .smoothing(false)
        .extrapolation(f64::INFINITY);
    let pruned = params
        .clone()
        .check()
        .unwrap()
        .fit_with_pruning_set(&split.train, &split.prune)
        .unwrap();
    let unpruned = params.pruning(Pruning::None).fit(&split.train).unwrap();
    let before = pruned.summary().prune_before.unwrap();
    let direct = unpruned.evaluate(&split.prune, "prune").unwrap();
    assert_eq!(before.rmse, direct.rmse);
    assert!(pruned.summary().prune.unwrap().rmse <= before.rmse);
    assert!(pruned.n_leaves() < unpruned.n_leaves());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Reduced-error pruning never increases the error on the pruning set (of the unsmoothed
    /// tree it prunes).
    #[test]
    fn pruning_never_increases_pruning_set_error(
        seed in 0u64..10_000,
        n in 8usize..300,
        noise in 0.0f64..3.0,
        frac in 0.1f64..0.6,
        single in any::<bool>(),
    ) {
        let data = common::piecewise(n, seed, noise);
        let tree = ModelTree::params()
            .leaves(if single { LeafModel::SingleVariate } else { LeafModel::MultiVariate })
            .min_leaf(2)
            .smoothing(false)
            .pruning(Pruning::ReducedError { fraction: frac })
            .seed(seed)
            .fit(&data)
            .unwrap();
        let s = tree.summary();
        let (before, after) = (s.prune_before.unwrap().rmse, s.prune.unwrap().rmse);
        prop_assert!(after <= before * (1.0 + 1e-12), "before {before}, after {after}");
        prop_assert!(tree.n_leaves() <= s.leaves_grown);
    }
}

#[test]
fn constant_and_collinear_features_are_harmless() {
    let base = common::piecewise(800, 2, 0.1);
    // A constant, an exact copy of x1 and a rescaled copy (3·x1 + 1): the tree must not change
    // (ties go to the earlier feature) and the leaf models must stay finite and equivalent.
    let rows: Vec<Vec<f64>> = base
        .rows()
        .map(|r| {
            let mut v = r.to_vec();
            v.extend([7.0, r[0], 3.0 * r[0] + 1.0]);
            v
        })
        .collect();
    let mut names: Vec<String> = base.feature_names().to_vec();
    names.extend(["const".into(), "dup".into(), "scaled".into()]);
    let data = Dataset::new(names, "y", rows, base.target().to_vec()).unwrap();
    for leaves in [LeafModel::MultiVariate, LeafModel::SingleVariate] {
        let tree = ModelTree::params().leaves(leaves).fit(&data).unwrap();
        let plain = ModelTree::params().leaves(leaves).fit(&base).unwrap();
        assert_eq!(tree.n_leaves(), plain.n_leaves());
        for r in &tree.rules().rules {
            assert!(r.model.intercept.is_finite());
            assert!(
                r.model
                    .terms
                    .iter()
                    .all(|t| t.coef.is_finite() && t.feature != 5)
            );
        }
        for (x, xb) in data.rows().zip(base.rows()) {
            let (a, b) = (tree.predict(x), plain.predict(xb));
            assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }
    // An exact linear combination of other features, in one global model.
    let rows: Vec<Vec<f64>> = base
        .rows()
        .map(|r| {
            let mut v = r.to_vec();
            v.push(2.0 * r[0] - r[3]);
            v
        })
        .collect();
    let mut names: Vec<String> = base.feature_names().to_vec();
    names.push("combo".into());
    let combo = Dataset::new(names, "y", rows, base.target().to_vec()).unwrap();
    let one = ModelTree::params().max_depth(0).fit(&combo).unwrap();
    let plain = ModelTree::params().max_depth(0).fit(&base).unwrap();
    let (a, b) = (
        one.evaluate(&combo, "c").unwrap().rmse,
        plain.evaluate(&base, "b").unwrap().rmse,
    );
    assert!((a - b).abs() < 1e-6 * b, "{a} vs {b}");
}

#[test]
fn tiny_and_single_row_data_sets_fit() {
    let one = Dataset::new(
        vec!["a".into(), "b".into()],
        "y",
        vec![vec![1.0, 2.0]],
        vec![3.5],
    )
    .unwrap();
    let tree = ModelTree::params().fit(&one).unwrap();
    assert_eq!(tree.n_leaves(), 1);
    assert_eq!(tree.predict(&[100.0, -4.0]), 3.5);
    assert_eq!(tree.summary().grow.rmse, 0.0);
    let e = ModelTree::params()
        .pruning(Pruning::ReducedError { fraction: 0.25 })
        .fit(&one)
        .unwrap_err();
    assert!(e.to_string().contains("at least one for pruning"), "{e}");
    for n in 2..12 {
        let d = common::piecewise(n, n as u64, 0.3);
        for leaves in [LeafModel::MultiVariate, LeafModel::SingleVariate] {
            for pruning in [
                Pruning::M5,
                Pruning::None,
                Pruning::ReducedError { fraction: 0.4 },
            ] {
                for smoothing in [false, true] {
                    let t = ModelTree::params()
                        .leaves(leaves)
                        .pruning(pruning)
                        .smoothing(smoothing)
                        .min_leaf(1)
                        .fit(&d)
                        .unwrap();
                    for x in d.rows() {
                        assert!(t.predict(x).is_finite());
                    }
                }
            }
        }
    }
    // No features at all: the mean.
    let none = Dataset::new(vec![], "y", vec![vec![]; 3], vec![1.0, 2.0, 6.0]).unwrap();
    assert_eq!(ModelTree::params().fit(&none).unwrap().predict(&[]), 3.0);
    let empty = Dataset::new(vec!["a".into()], "y", vec![], vec![]).unwrap();
    assert!(ModelTree::params().fit(&empty).is_err());
}

#[test]
fn the_same_seed_gives_the_same_tree() {
    let data = common::nav_like(1500, 3);
    let p = ModelTree::params()
        .pruning(Pruning::ReducedError { fraction: 0.3 })
        .smoothing(true);
    let a = p.clone().seed(42).fit(&data).unwrap();
    let b = p.clone().seed(42).fit(&data).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.to_json(), b.to_json());
    let c = p.seed(43).fit(&data).unwrap();
    assert_ne!(
        a.to_json(),
        c.to_json(),
        "another pruning set, another tree"
    );
}

#[test]
fn depth_limit_zero_is_one_linear_model() {
    let data = common::piecewise(300, 1, 0.1);
    let t = ModelTree::params().max_depth(0).fit(&data).unwrap();
    assert_eq!(t.n_leaves(), 1);
    assert_eq!(t.depth(), 0);
}

#[test]
fn smoothing_is_folded_into_one_linear_model_per_leaf() {
    let data = common::piecewise(1000, 8, 0.5);
    let plain = ModelTree::params().smoothing(false).fit(&data).unwrap();
    let smooth = ModelTree::params().fit(&data).unwrap();
    // Same structure (smoothing happens after pruning), different leaf models.
    assert_eq!(plain.n_leaves(), smooth.n_leaves());
    assert_ne!(plain.rules().rules[0].model, smooth.rules().rules[0].model);
    // On the piecewise data smoothing does not hurt much on fresh data.
    let test = common::piecewise(2000, 9, 0.5);
    let (p, s) = (
        plain.evaluate(&test, "t").unwrap().rmse,
        smooth.evaluate(&test, "t").unwrap().rmse,
    );
    assert!(s < p * 1.15, "smoothed {s} vs plain {p}");
}

/// Issue 15: on small noisy data sets the old defaults (no smoothing, splits that cut off as
/// few as `min_leaf` examples) were 1.06–1.15× Weka M5P's test RMSE on autoMpg and boston. The
/// defaults now smooth and keep a tenth of a node's examples on each side of a split.
#[test]
fn the_defaults_beat_the_old_ones_on_small_noisy_data() {
    let old = ModelTree::params().smoothing(false).min_split_share(0.0);
    let (mut new_sum, mut old_sum) = (0.0, 0.0);
    for seed in 0..10 {
        let train = wide_noisy(160, 100 + seed);
        let test = wide_noisy(1000, 200 + seed);
        new_sum += ModelTree::params()
            .fit(&train)
            .unwrap()
            .evaluate(&test, "t")
            .unwrap()
            .rmse;
        old_sum += old.fit(&train).unwrap().evaluate(&test, "t").unwrap().rmse;
    }
    assert!(
        new_sum < 0.97 * old_sum,
        "mean test RMSE: defaults {} vs old {}",
        new_sum / 10.0,
        old_sum / 10.0
    );
}

/// 15 features, of which 3 matter (a step and two slopes), and noise as large as the signal.
fn wide_noisy(n: usize, seed: u64) -> Dataset {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut rows, mut y) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let x: Vec<f64> = (0..15).map(|_| rng.random::<f64>()).collect();
        let t = if x[0] <= 0.5 { 0.0 } else { 3.0 } + 4.0 * x[1] - 2.0 * x[2];
        y.push(t + 1.5 * common::normal(&mut rng));
        rows.push(x);
    }
    let names = (0..15).map(|i| format!("x{i}")).collect();
    Dataset::new(names, "y", rows, y).unwrap()
}

/// y = 1 + 2·x on x ∈ [0, 1]: a single leaf whose targets lie in [1, 3].
fn a_line() -> Dataset {
    let rows: Vec<Vec<f64>> = (0..200).map(|i| vec![i as f64 / 199.0]).collect();
    let y = rows.iter().map(|x| 1.0 + 2.0 * x[0]).collect();
    Dataset::new(vec!["x".into()], "y", rows, y).unwrap()
}

#[test]
fn a_leaf_extrapolates_at_most_its_share_beyond_its_targets() {
    let data = a_line();
    let tree = ModelTree::params().max_depth(0).fit(&data).unwrap();
    // Inside the data: the line itself.
    assert!((tree.predict(&[0.5]) - 2.0).abs() < 1e-9);
    // Far outside: at most half the targets' range (2) beyond them, [0, 4].
    assert!((tree.predict(&[100.0]) - 4.0).abs() < 1e-9);
    assert!((tree.predict(&[-100.0]) - 0.0).abs() < 1e-9);
    let wider = ModelTree::params()
        .max_depth(0)
        .extrapolation(2.0)
        .fit(&data)
        .unwrap();
    assert!((wider.predict(&[100.0]) - 7.0).abs() < 1e-9);
    // Unbounded, as M5.
    let free = ModelTree::params()
        .max_depth(0)
        .extrapolation(f64::INFINITY)
        .fit(&data)
        .unwrap();
    assert!((free.predict(&[100.0]) - 201.0).abs() < 1e-6);
}

#[test]
fn leaf_bounds_survive_the_model_file_and_old_files_still_load() {
    let tree = ModelTree::params().max_depth(0).fit(&a_line()).unwrap();
    let json = tree.to_json();
    assert!(json.contains("\"bounds\""), "{json}");
    let back = ModelTree::from_json(&json, "m.json").unwrap();
    assert_eq!(back.predict(&[100.0]), tree.predict(&[100.0]));
    // A file from before the bounds: predictions unbounded.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let leaf = &mut v["nodes"][0];
    assert_eq!(leaf["bounds"], serde_json::json!([0.0, 4.0]), "{json}");
    leaf.as_object_mut().unwrap().remove("bounds");
    let old = ModelTree::from_json(&v.to_string(), "old.json").unwrap();
    assert!((old.predict(&[100.0]) - 201.0).abs() < 1e-6);
    // Bounds the wrong way round are refused, naming the leaf.
    v["nodes"][0]["bounds"] = serde_json::json!([4.0, 0.0]);
    let e = ModelTree::from_json(&v.to_string(), "bad.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.json") && e.contains("leaf 0") && e.contains("bounds"),
        "{e}"
    );
}
