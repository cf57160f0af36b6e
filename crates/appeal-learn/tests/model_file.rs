//! Model files: bit-identical predictions after save → load; clear errors for bad files.

mod common;

use appeal_learn::{LearnError, ModelTree, Pruning};
use proptest::prelude::*;

fn model() -> (ModelTree, appeal_learn::Dataset) {
    let data = common::nav_like(1200, 4);
    let tree = ModelTree::params()
        .smoothing(true)
        .fit(&data)
        .unwrap()
        .with_target_unit(Some("s".into()));
    (tree, data)
}

#[test]
fn save_load_predicts_bit_for_bit() {
    let (tree, data) = model();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.json");
    tree.save(&path, false).unwrap();
    let back = ModelTree::load(&path).unwrap();
    assert_eq!(back, tree);
    for x in data.rows() {
        assert_eq!(back.predict(x).to_bits(), tree.predict(x).to_bits());
    }
    // Never replaced without asking.
    let e = tree.save(&path, false).unwrap_err();
    assert!(matches!(e, LearnError::AlreadyExists { .. }), "{e}");
    tree.save(&path, true).unwrap();
    let rd = ModelTree::params()
        .pruning(Pruning::ReducedError { fraction: 0.2 })
        .fit(&data)
        .unwrap();
    assert_eq!(ModelTree::from_json(&rd.to_json(), "x").unwrap(), rd);
}

/// Intervals survive a round trip exactly; a file without them loads and claims none; bad
/// interval data is refused naming the field.
#[test]
fn intervals_round_trip_and_bad_ones_are_refused() {
    let (tree, _) = model();
    assert!(tree.intervals().is_none());
    let calib = common::nav_like(600, 9);
    assert_eq!(tree.predict_interval(calib.row(0), 0.8), None);
    let tasks: Vec<f64> = (0..calib.len()).map(|i| (i / 6) as f64).collect();
    let iv = tree.calibrate(&calib, Some(&tasks), "calib.csv").unwrap();
    assert!(iv.task.is_some() && iv.step.levels.contains(&0.8));
    let with = tree.clone().with_intervals(Some(iv));
    let json = with.to_json();
    assert!(json.contains("\"intervals\"") && !tree.to_json().contains("\"intervals\""));
    let back = ModelTree::from_json(&json, "m.json").unwrap();
    assert_eq!(back, with);
    let x = calib.row(3);
    assert_eq!(back.predict_interval(x, 0.8), with.predict_interval(x, 0.8));
    assert!(back.predict_interval(x, 0.8).is_some());
    assert_eq!(
        ModelTree::from_json(&tree.to_json(), "old.json").unwrap(),
        tree
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let mut bad = v.clone();
    bad["intervals"]["step"]["levels"][0] = serde_json::json!(1.5);
    let e = err(&bad.to_string());
    assert!(
        e.contains("m.json") && e.contains("intervals.step.levels[0]"),
        "{e}"
    );
    let mut bad = v.clone();
    bad["intervals"]["task"]["upper"][1] = serde_json::json!(-1e9);
    let e = err(&bad.to_string());
    assert!(e.contains("intervals.task.lower[1]"), "{e}");
    let mut bad = v.clone();
    bad["intervals"]["step"]["lower"] = serde_json::json!([]);
    assert!(err(&bad.to_string()).contains("one of each per level"));
    let mut bad = v;
    bad["intervals"]["step"]["spread"] = serde_json::json!("sqrt-prediction");
    assert!(err(&bad.to_string()).contains("intervals.step.spread"));
}

fn err(text: &str) -> String {
    ModelTree::from_json(text, "m.json")
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_files_get_clear_errors() {
    let (tree, data) = model();
    let json = tree.to_json();
    let e = err(&json[..json.len() / 2]);
    assert!(e.contains("m.json") && e.contains("truncated"), "{e}");
    assert!(err("").contains("truncated"));
    assert!(err("{]").contains("not a valid model file"));
    let e = err(&json.replace("\"version\": 1", "\"version\": 2"));
    assert!(
        e.contains("version 2") && e.contains("reads version 1"),
        "{e}"
    );
    let e = err(&json.replace("appeal-model-tree", "something-else"));
    assert!(e.contains("`something-else`"), "{e}");
    let e = err("{\"version\": 1}");
    assert!(e.contains("format"), "{e}");
    let e = err(&json.replacen("\"nodes\"", "\"extra\": 1, \"nodes\"", 1));
    assert!(e.contains("unknown field"), "{e}");
    // A child pointing backwards (a cycle) or out of range.
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let mut bad = v.clone();
    bad["nodes"][0]["left"] = serde_json::json!(0);
    assert!(err(&bad.to_string()).contains("children must come after"));
    let mut bad = v.clone();
    bad["nodes"][0]["feature"] = serde_json::json!(99);
    assert!(err(&bad.to_string()).contains("tests feature 99"));
    let mut bad = v.clone();
    bad["features"] = serde_json::json!([]);
    assert!(err(&bad.to_string()).contains("but there are 0 features"));
    let mut bad = v.clone();
    bad["features"][1] = bad["features"][0].clone();
    assert!(err(&bad.to_string()).contains("repeated"));
    // Feature mismatch at evaluation: the data lacks a feature the model needs.
    let fewer = data
        .select_features(&data.feature_names()[1..], "d.csv")
        .unwrap();
    let e = tree.evaluate(&fewer, "d.csv").unwrap_err().to_string();
    assert!(e.contains("d.csv") && e.contains("`path_length`"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let e = ModelTree::load(dir.path().join("nope.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.json") && e.contains("cannot read"), "{e}");
}

#[test]
fn columns_are_matched_by_name_not_position() {
    let (tree, data) = model();
    let mut names: Vec<String> = data.feature_names().to_vec();
    names.reverse();
    let shuffled = data.select_features(&names, "r.csv").unwrap();
    assert_eq!(
        tree.evaluate(&shuffled, "r.csv").unwrap(),
        tree.evaluate(&data, "d.csv").unwrap()
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Arbitrary bytes never panic the loader.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = ModelTree::from_json(&text, "fuzz");
    }

    /// Nor does a valid model file with a few bytes changed; and whatever loads predicts
    /// without panicking.
    #[test]
    fn mutated_model_files_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let data = common::piecewise(200, 1, 0.3);
        let tree = ModelTree::params().fit(&data).unwrap();
        let mut bytes = tree.to_json().into_bytes();
        for (at, b) in edits {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(m) = ModelTree::from_json(&text, "fuzz") {
            let x = vec![0.5; m.feature_names().len()];
            let _ = m.predict(&x);
            let _ = m.rules().to_text();
        }
    }
}
