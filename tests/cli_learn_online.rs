//! `appeal run --learn online`: the robot learns while it works. Two runs on one data set: the
//! second starts from the first's examples (and with a model fitted on them), refits happen in
//! both, the same seed gives the same run and data bit for bit, what is in the data set is kept
//! byte for byte, an existing output is not overwritten without --force, and a data set that is
//! not one (wrong header, NaN) is a clear error naming the file and the field, never a panic,
//! and is left as it was.

mod common;
use common::appeal;
use std::path::Path;

fn text(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `appeal run` learning online on `data`, into `out`.
fn learn(data: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        "--sequence",
        "g0,g2,g0",
        "--policy",
        "proj",
        "--learn",
        "online",
        "--data",
        data.to_str().unwrap(),
        "--refit-every",
        "8",
        "--refit-cost",
        "0.05",
        "--explore",
        "0.2",
        "--seed",
        "5",
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    appeal(&args)
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn rows(data: &Path) -> Vec<String> {
    std::fs::read_to_string(data)
        .unwrap()
        .lines()
        .skip(1)
        .map(str::to_owned)
        .collect()
}

#[test]
fn a_second_run_starts_where_the_first_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    let o1 = dir.path().join("o1");
    let out = learn(&data, &o1, &[]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("expands by DEFAULT until a model exists"));
    let s1 = summary(&o1);
    let l1 = &s1["learning"];
    let added = l1["examples_added"].as_u64().unwrap() as usize;
    assert_eq!(l1["examples_before"], 0);
    assert!(added >= 16, "{l1}");
    let first = std::fs::read(&data).unwrap();
    let header = std::fs::read_to_string(&data).unwrap();
    assert!(header.starts_with("Episode,Task,PathLength,"), "{header}");
    assert_eq!(rows(&data).len(), added);
    assert!(rows(&data).iter().all(|r| r.starts_with("0,")), "episode 0");
    // Refits happened while it drove: asked for at robot time > 0, ready later, swapped in.
    let refits = l1["refits"].as_array().unwrap();
    assert!(!refits.is_empty(), "{l1}");
    let r0 = &refits[0];
    assert_eq!(r0["examples"], 8);
    assert!(r0["asked"].as_f64().unwrap() > 0.0);
    assert!((r0["ready"].as_f64().unwrap() - r0["asked"].as_f64().unwrap() - 0.4).abs() < 1e-9);
    assert!(r0["swapped"].as_f64().unwrap() >= r0["ready"].as_f64().unwrap());
    assert!(o1.join("model.json").exists());
    assert!(l1["explored"].as_u64().unwrap() > 0, "ε = 0.2 explored");
    assert_eq!(s1["policy"], "PROJ-ONLINE");

    // The same seed from the same (empty) start: the same run and the same data, bit for bit.
    let data_b = dir.path().join("data-b.csv");
    let o1b = dir.path().join("o1b");
    let out = learn(&data_b, &o1b, &[]);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(std::fs::read(&data_b).unwrap(), first);
    assert_eq!(
        std::fs::read(o1.join("approach_points.jsonl")).unwrap(),
        std::fs::read(o1b.join("approach_points.jsonl")).unwrap()
    );
    assert_eq!(summary(&o1b)["learning"]["refits"], l1["refits"]);

    // An existing output is not overwritten without --force, and the data set is not touched.
    let out = learn(&data, &o1, &[]);
    assert!(!out.status.success());
    assert!(text(&out).contains("pass --force"), "{}", text(&out));
    assert_eq!(std::fs::read(&data).unwrap(), first);

    // The second run starts from the first's examples, with a model fitted on them.
    let o2 = dir.path().join("o2");
    let out = learn(&data, &o2, &[]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains(&format!("{added} examples in")),
        "{}",
        text(&out)
    );
    assert!(
        text(&out).contains("starting with a model"),
        "{}",
        text(&out)
    );
    let l2 = summary(&o2)["learning"].clone();
    assert_eq!(l2["examples_before"].as_u64().unwrap() as usize, added);
    assert_eq!(l2["episode"], 1);
    let r = &l2["refits"][0];
    assert_eq!(r["examples"].as_u64().unwrap() as usize, added);
    assert_eq!(r["swapped"], 0.0);
    let after = std::fs::read(&data).unwrap();
    assert_eq!(&after[..first.len()], &first[..], "kept byte for byte");
    let new = rows(&data);
    let added2 = l2["examples_added"].as_u64().unwrap() as usize;
    assert_eq!(new.len(), added + added2);
    assert!(
        new[added..].iter().all(|r| r.starts_with("1,")),
        "episode 1"
    );
    // It decided differently from the first run: it had a model from its first decision on.
    assert_ne!(
        std::fs::read(o2.join("approach_points.jsonl")).unwrap(),
        std::fs::read(o1.join("approach_points.jsonl")).unwrap()
    );
}

#[test]
fn a_data_set_that_is_not_one_is_named_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let bad = dir.path().join("mine.csv");
    let wrong = "Episode,Task,Length,Curvature\n0,0,1,2\n";
    std::fs::write(&bad, wrong).unwrap();
    for force in [&[][..], &["--force"][..]] {
        let o = learn(&bad, &out, force);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{t}");
        assert!(
            t.contains("mine.csv") && t.contains("column 3 is `Length`"),
            "{t}"
        );
        assert!(!t.contains("panicked"), "{t}");
        assert_eq!(std::fs::read_to_string(&bad).unwrap(), wrong);
    }
    // A NaN duration: the file, line and column are named.
    let mut csv = String::from("Episode,Task,");
    csv.push_str(&appeal_agent::FEATURE_NAMES.join(","));
    csv.push_str(",Expansion,Duration\n");
    let row = |d: &str| {
        let mut r = String::from("0,0");
        for _ in appeal_agent::FEATURE_NAMES {
            r.push_str(",1");
        }
        r.push_str(&format!(",1,{d}\n"));
        r
    };
    csv.push_str(&row("2.5"));
    csv.push_str(&row("NaN"));
    std::fs::write(&bad, &csv).unwrap();
    let o = learn(&bad, &out, &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("mine.csv") && t.contains("Duration") && t.contains("line 3"),
        "{t}"
    );
    assert!(!t.contains("panicked"), "{t}");
    assert_eq!(std::fs::read_to_string(&bad).unwrap(), csv);
    // Bad options are named too.
    let new = dir.path().join("new.csv");
    let o = appeal(&[
        "run",
        "--learn",
        "online",
        "--data",
        new.to_str().unwrap(),
        "--explore",
        "1.5",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--explore 1.5"), "{}", text(&o));
    assert!(!new.exists());
}

#[test]
fn thompson_sampling_explores_by_the_models_uncertainty_and_repeats_itself() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let data = dir.path().join(format!("{name}.csv"));
        let out = dir.path().join(name);
        let o = learn(&data, &out, &["--explore-by", "thompson"]);
        assert!(o.status.success(), "{}", text(&o));
        (data, out)
    };
    let (d1, o1) = run("a");
    let l = summary(&o1)["learning"].clone();
    assert_eq!(l["explore_by"], "thompson");
    assert!(
        l["refits"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| !r["swapped"].is_null()),
        "{l}"
    );
    // The same seed: the same bootstrap trees, the same draws, the same run.
    let (d2, o2) = run("b");
    assert_eq!(std::fs::read(&d1).unwrap(), std::fs::read(&d2).unwrap());
    assert_eq!(
        std::fs::read(o1.join("approach_points.jsonl")).unwrap(),
        std::fs::read(o2.join("approach_points.jsonl")).unwrap()
    );
    let learned = |o: &Path| {
        let mut l = summary(o)["learning"].clone();
        l["data"] = serde_json::Value::Null;
        l
    };
    assert_eq!(learned(&o1), learned(&o2));
    // An unknown way to explore is named with the ones there are.
    let o = learn(
        &dir.path().join("c.csv"),
        &dir.path().join("c"),
        &["--explore-by", "luck"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("luck") && text(&o).contains("thompson"),
        "{}",
        text(&o)
    );
}
