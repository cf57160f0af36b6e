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

/// `appeal collect`'s layout with tasks: Episode, Task, features, Duration; y = 2a + b plus a
/// skewed noise (−ln u) from a fixed LCG, so intervals have something to cover.
fn write_noisy_tasks(path: &Path, seed: u64) {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut s = String::from("Episode,Task,a,b,Duration\n");
    for e in 0..60 {
        for t in 1..=5 {
            for _ in 0..5 {
                let a = 10.0 * uniform();
                let b = 3.0 * uniform();
                let y = 2.0 * a + b + (0.5 + 0.2 * a) * -uniform().ln();
                s.push_str(&format!("{e},{t},{a},{b},{y}\n"));
            }
        }
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn learn_calibrates_intervals_and_model_eval_reports_their_coverage() {
    let dir = tempfile::tempdir().unwrap();
    let (data, fresh) = (dir.path().join("d.csv"), dir.path().join("fresh.csv"));
    write_noisy_tasks(&data, 1);
    write_noisy_tasks(&fresh, 2);
    let m = dir.path().join("m.json");
    let o = appeal(&[
        "learn",
        data.to_str().unwrap(),
        "-o",
        m.to_str().unwrap(),
        "--quiet",
        "--unit",
        "s",
        "--test-frac",
        "0.4",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("prediction intervals (split conformal)"),
        "{out}"
    );
    assert!(out.contains("per task"), "{out}");
    let model = std::fs::read_to_string(&m).unwrap();
    assert!(
        model.contains("\"intervals\"") && !model.contains("\"Task\""),
        "{model}"
    );

    let png = dir.path().join("rel.png");
    let eval = |extra: &[&str]| {
        let mut a = vec![
            "model",
            "eval",
            m.to_str().unwrap(),
            fresh.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        appeal(&a)
    };
    let o = eval(&["--reliability", png.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("80 % covers") && out.contains("80 % width, s"),
        "{out}"
    );
    // The 80 % column of a row: the header's position of "80 % covers" among the columns.
    let header: Vec<&str> = out
        .lines()
        .find(|l| l.starts_with("predicted"))
        .unwrap()
        .split("  ")
        .map(str::trim)
        .filter(|c| !c.is_empty())
        .collect();
    let col = header.iter().position(|c| *c == "80 % covers").unwrap();
    let covered = |series: &str| -> f64 {
        let line = out.lines().find(|l| l.starts_with(series)).unwrap();
        let cells: Vec<&str> = line
            .split("  ")
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .collect();
        cells[col].trim_end_matches(" %").parse::<f64>().unwrap()
    };
    // 1500 fresh rows and 300 fresh tasks: well inside sampling error of 80 %.
    let (rows, tasks) = (covered("per row"), covered("per task"));
    assert!((72.0..=88.0).contains(&rows), "per row {rows}: {out}");
    assert!((68.0..=92.0).contains(&tasks), "per task {tasks}: {out}");
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    // The plot is never replaced without --force.
    let o = eval(&["--reliability", png.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("already exists"), "{}", text(&o).1);
    assert!(
        eval(&["--reliability", png.to_str().unwrap(), "--force"])
            .status
            .success()
    );

    // A model file from before intervals: loads, evaluates, claims none.
    let mut v: serde_json::Value = serde_json::from_str(&model).unwrap();
    v.as_object_mut().unwrap().remove("intervals");
    let old = dir.path().join("old.json");
    std::fs::write(&old, v.to_string()).unwrap();
    let o = appeal(&[
        "model",
        "eval",
        old.to_str().unwrap(),
        fresh.to_str().unwrap(),
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("no prediction intervals"), "{out}");
    // Bad interval data is refused naming the file and the field.
    v["intervals"] =
        serde_json::from_str::<serde_json::Value>(&model).unwrap()["intervals"].clone();
    v["intervals"]["step"]["levels"][0] = serde_json::json!(-1);
    std::fs::write(&old, v.to_string()).unwrap();
    let o = appeal(&[
        "model",
        "eval",
        old.to_str().unwrap(),
        fresh.to_str().unwrap(),
    ]);
    let err = text(&o).1;
    assert!(!o.status.success());
    assert!(
        err.contains("old.json") && err.contains("intervals.step.levels[0]"),
        "{err}"
    );
}
