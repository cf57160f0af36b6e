//! `appeal learn` and `appeal model show|eval` as a user runs them.

mod common;
use common::appeal;

use std::path::Path;
use std::process::Output;

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// y = 2·a + 1 for a < 50, y = 300 − a beyond; b is noise-free clutter.
fn write_csv(path: &Path, reversed: bool) {
    let mut s = String::from(if reversed { "time,b,a\n" } else { "a,b,time\n" });
    for i in 0..200 {
        let a = i as f64 / 2.0;
        let b = (i % 7) as f64;
        let y = if a < 50.0 { 2.0 * a + 1.0 } else { 300.0 - a };
        s.push_str(&if reversed {
            format!("{y},{b},{a}\n")
        } else {
            format!("{a},{b},{y}\n")
        });
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn learn_show_eval() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    let model = dir.path().join("m.json");
    write_csv(&data, false);
    let d = data.to_str().unwrap();
    let m = model.to_str().unwrap();

    // Unsmoothed, the leaves are the fitted lines themselves.
    let o = appeal(&[
        "learn",
        d,
        "-o",
        m,
        "--unit",
        "s",
        "--seed",
        "3",
        "--no-smoothing",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("2 rules"), "{out}");
    assert!(
        out.contains("IF a <= ") && out.contains("THEN time = 2 * a + 1  [n="),
        "{out}"
    );
    assert!(out.contains(" s]"), "{out}");
    for set in ["train", "test"] {
        assert!(out.lines().any(|l| l.starts_with(set)), "{out}");
    }

    // Never overwritten without --force.
    let o = appeal(&["learn", d, "-o", m]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("already exists"), "{}", text(&o).1);
    let o = appeal(&[
        "learn",
        d,
        "-o",
        m,
        "--force",
        "--pruning",
        "reduced-error",
        "--leaves",
        "single",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.lines().any(|l| l.starts_with("pruning")), "{out}");

    let o = appeal(&["model", "show", m, "--exact"]);
    let (out, _) = text(&o);
    assert!(o.status.success());
    assert!(
        out.starts_with("# appeal model-tree rules, format 1"),
        "{out}"
    );
    let o = appeal(&["model", "show", m, "--json"]);
    assert!(text(&o).0.contains("\"rules\""));

    // Columns are found by name, whatever their order.
    let rev = dir.path().join("r.csv");
    write_csv(&rev, true);
    let o = appeal(&["model", "eval", m, rev.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let row = out.lines().find(|l| l.starts_with("data")).unwrap();
    assert!(row.contains(" 200 "), "{out}");

    // A data set without one of the model's features.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "a,time\n1,3\n").unwrap();
    let o = appeal(&["model", "eval", m, bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("`b`"), "{}", text(&o).1);

    // Bad input files exit with 2 and say where.
    std::fs::write(&bad, "a,b,time\n1,2,3\n1,x,3\n").unwrap();
    let o = appeal(&["learn", bad.to_str().unwrap(), "-o", m, "--force"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("line 3, column `b`"), "{}", text(&o).1);
    std::fs::write(
        &model,
        "{\"format\": \"appeal-model-tree\", \"version\": 9}",
    )
    .unwrap();
    let o = appeal(&["model", "show", m]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("version 9"), "{}", text(&o).1);
}

#[test]
fn train_and_test_files() {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("train.csv");
    let test = dir.path().join("test.csv");
    write_csv(&train, false);
    write_csv(&test, true);
    let model = dir.path().join("m.json");
    let o = appeal(&[
        "learn",
        "--train",
        train.to_str().unwrap(),
        "--test",
        test.to_str().unwrap(),
        "-o",
        model.to_str().unwrap(),
        "--smoothing",
        "--quiet",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!out.contains("IF "), "--quiet leaves the rules out: {out}");
    let test_row = out.lines().find(|l| l.starts_with("test")).unwrap();
    assert!(test_row.contains(" 200 "), "{out}");
}

#[test]
fn leaf_bounds_are_printed_and_a_bad_share_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    write_csv(&data, false);
    let d = data.to_str().unwrap();
    let m = dir.path().join("m.json");
    let o = appeal(&["learn", d, "-o", m.to_str().unwrap(), "--unit", "s"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains(", within="), "{out}");
    let m2 = dir.path().join("m2.json");
    let o = appeal(&["learn", d, "-o", m2.to_str().unwrap(), "--extrapolation=-1"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(err.contains("extrapolation"), "{err}");
    assert!(!m2.exists());
    // Unbounded, as M5.
    let o = appeal(&[
        "learn",
        d,
        "-o",
        m2.to_str().unwrap(),
        "--extrapolation",
        "inf",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!out.contains("within="), "{out}");
}

/// `appeal collect`'s CSV layout: an Episode column first, Duration last.
fn write_episodes(path: &Path) {
    let mut s = String::from("Episode,a,b,Duration\n");
    for i in 0..300 {
        let a = (i % 50) as f64;
        let e = i / 30; // 10 episodes of 30 rows
        s.push_str(&format!(
            "{e},{a},{},{}\n",
            (i % 7) as f64,
            2.0 * a + e as f64
        ));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn learn_holds_out_whole_episodes_and_reports_the_row_split_beside() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    write_episodes(&data);
    let d = data.to_str().unwrap();
    let m = dir.path().join("m.json");
    let o = appeal(&["learn", d, "-o", m.to_str().unwrap(), "--quiet"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let n_of = |set: &str| -> Option<usize> {
        out.lines()
            .find(|l| l.split_whitespace().next() == Some(set))
            .map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap())
    };
    // 20 % of 300 rows are 2 whole episodes of 30: 60 test rows, 240 to train on.
    assert_eq!(n_of("train"), Some(240), "{out}");
    assert_eq!(n_of("test"), Some(60), "{out}");
    assert_eq!(n_of("by-row"), Some(60), "{out}");
    assert!(out.contains("whole `Episode` groups"), "{out}");
    // The episode id is no model input.
    let model = std::fs::read_to_string(&m).unwrap();
    assert!(!model.contains("\"Episode\""), "{model}");

    // --split-by-row: rows held out, no by-row line; a missing --group column is an error.
    let m2 = dir.path().join("m2.json");
    let o = appeal(&[
        "learn",
        d,
        "-o",
        m2.to_str().unwrap(),
        "--quiet",
        "--split-by-row",
    ]);
    let (out, _) = text(&o);
    assert!(o.status.success() && !out.contains("by-row"), "{out}");
    let o = appeal(&[
        "learn",
        d,
        "-o",
        m2.to_str().unwrap(),
        "--force",
        "--group",
        "Task",
    ]);
    let (_, err) = text(&o);
    assert!(
        !o.status.success() && err.contains("Task") && err.contains("d.csv"),
        "{err}"
    );
}
