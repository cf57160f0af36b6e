//! `appeal experiment` as a user runs it: a tiny experiment file, the command-line overrides.

mod common;
use common::appeal;

use std::path::PathBuf;
use std::process::Output;

const TINY: &str = common::TINY_EXPERIMENT;

/// `appeal experiment FILE ARGS -o OUT` with `text` as FILE, in a fresh folder: the output, the
/// experiment file, OUT, and the folder (kept alive).
fn experiment(text: &str, args: &[&str]) -> (Output, PathBuf, PathBuf, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tiny.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let mut all = vec!["experiment", file.to_str().unwrap()];
    all.extend(args);
    all.extend(["-o", out.to_str().unwrap()]);
    let o = appeal(&all);
    (o, file, out, dir)
}

/// `appeal experiment TINY --runs RUNS -o OUT`.
fn tiny_with_runs(runs: &str) -> (Output, PathBuf, PathBuf, tempfile::TempDir) {
    experiment(TINY, &["--runs", runs])
}

#[test]
fn runs_on_the_command_line_overrides_the_file() {
    let (o, file, out, _dir) = tiny_with_runs("1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let times = std::fs::read_to_string(out.join("times.csv")).unwrap();
    // Two methods, one run each, a tour of two tasks (there and back).
    let runs: Vec<&str> = times
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(runs, ["0"; 4], "{times}");
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("runs = 1"), "{config}");
    // The file itself is left as it was.
    assert_eq!(std::fs::read_to_string(&file).unwrap(), TINY);
}

#[test]
fn zero_runs_is_refused_with_the_option_named() {
    let (o, _, out, _dir) = tiny_with_runs("0");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--runs"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused command");
}

#[test]
fn failed_tasks_come_first_and_withhold_the_comparison() {
    // People who do not yield walk into the robot (a stress setting): the tasks fail. The
    // training data come from the simulator's own world, where nobody walks.
    let text = format!("{TINY}[collect.world]\n[world.people]\ncount = 40\navoid_robot = false\n");
    let (o, _, out, _dir) = experiment(&text, &["--runs", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let first = stdout.lines().find(|l| !l.trim().is_empty());
    assert!(
        first.is_some_and(|l| l.starts_with("failed tasks")),
        "{stdout}"
    );
    assert!(stdout.contains("Comparison withheld: "), "{stdout}");
    assert!(
        !stdout.contains("significance") && !stdout.contains("pvalues.csv"),
        "{stdout}"
    );
    assert!(!out.join("pvalues.csv").exists());
    // Which method fails more depends on how each meets the crowd; one of them does.
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let withheld = summary["comparison"]["withheld"]
        .as_str()
        .unwrap_or_default();
    assert!(
        ["DEFAULT failed", "PROJ failed"]
            .iter()
            .any(|m| withheld.starts_with(m))
            && withheld.contains("max_failure_rate"),
        "{summary}"
    );
}

#[test]
fn record_writes_one_mcap_per_tour_and_a_proj_tour_replays_to_its_decisions() {
    let (o, _file, out, _dir) = experiment(TINY, &["--runs", "1", "--record"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = out.join("recordings");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["default-run0.mcap", "proj-run0.mcap"]);
    let proj = dir.join("proj-run0.mcap");
    let replay = out.join("replay");
    let r = appeal(&[
        "replay",
        proj.to_str().unwrap(),
        "-o",
        replay.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(
        stdout.contains("with PROJ") && stdout.contains("agree"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(replay.join("replay.json")).unwrap()).unwrap();
    assert_eq!(report["agree"], true);
    assert!(report["recorded_decisions"].as_u64().unwrap() > 0);
}

#[test]
fn a_method_that_learns_online_is_compared_and_its_runs_drive_again_the_same() {
    let text = TINY.replace(
        "methods = [\"default\", \"proj\"]",
        "methods = [\"default\", \"proj\", \"proj:online\"]",
    ) + "[online]\nrefit_every = 5\nexplore_by = \"thompson\"\nexplore = 0.3\n";
    // `--record` drives every run again and fails unless it reports exactly what the
    // experiment's run did: the learner's refits and explorations are a function of the seed.
    let (o, _, out, _dir) = experiment(&text, &["--runs", "1", "--record"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let times = std::fs::read_to_string(out.join("times.csv")).unwrap();
    assert_eq!(
        times
            .lines()
            .filter(|l| l.starts_with("PROJ-ONLINE,"))
            .count(),
        2,
        "{times}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("-ONLINE learns while it works") && report.contains("thompson"),
        "{report}"
    );
    assert!(
        report.contains("PROJ-ONLINE: per run") && report.contains("models swapped in"),
        "{report}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let methods = summary["methods"].as_array().unwrap();
    assert!(methods[0]["learning"].is_null(), "DEFAULT learns nothing");
    let learned = &methods[2]["learning"][0];
    assert!(
        learned["examples_learned"].as_u64().unwrap() > 5,
        "{learned}"
    );
    assert!(learned["models"].as_u64().unwrap() >= 1, "{learned}");
    assert_eq!(
        learned["first_model_task"], 0,
        "refits every 5 examples: in task 1"
    );
    assert!(out.join("recordings/proj-online-run0.mcap").exists());
    // The same experiment again: the same times, bit for bit.
    let (again, _, out2, _dir2) = experiment(&text, &["--runs", "1"]);
    assert!(again.status.success());
    assert_eq!(
        std::fs::read_to_string(out2.join("times.csv")).unwrap(),
        times
    );
    // A method name that is not one says how to name a learning one.
    let bad = TINY.replace("\"proj\"]", "\"proj:learning\"]");
    let (o, _, _, _d) = experiment(&bad, &["--runs", "1"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("proj:learning") && err.contains(":online"),
        "{err}"
    );
}
