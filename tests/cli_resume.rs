//! Work is never lost, and experiments split over machines: `appeal experiment` killed (SIGKILL)
//! at seeded-random moments and resumed, and three shards merged, must write byte for byte the
//! files of one uninterrupted run. No output holds a wall-clock time, so every file is compared.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::OnceLock;
use std::time::Duration;

const TINY: &str = common::TINY_EXPERIMENT;

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_appeal"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the appeal binary starts")
}

fn finish(child: Child) {
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A folder with the experiment file, the output of one uninterrupted run in it, and how long
/// that run took (kill delays scale with it, so fast and slow machines both kill mid-run).
fn reference() -> &'static (tempfile::TempDir, PathBuf, PathBuf, Duration) {
    static REF: OnceLock<(tempfile::TempDir, PathBuf, PathBuf, Duration)> = OnceLock::new();
    REF.get_or_init(|| {
        let started = std::time::Instant::now();
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("tiny.toml");
        std::fs::write(&file, TINY).unwrap();
        let out = dir.path().join("reference");
        finish(spawn(&[
            "experiment",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]));
        (dir, file, out, started.elapsed())
    })
}

/// Every file of `a` is in `b` with the same bytes, and `b` has no other file.
fn assert_same_files(a: &Path, b: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(a), names(b), "{} vs {}", a.display(), b.display());
    assert!(names(a).len() >= 12, "{:?}", names(a));
    for n in names(a) {
        let (x, y) = (
            std::fs::read(a.join(&n)).unwrap(),
            std::fs::read(b.join(&n)).unwrap(),
        );
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// SplitMix64: the kill delays, the same on every run of the test.
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[test]
fn killed_and_resumed_runs_write_the_uninterrupted_report() {
    let (_dir, file, reference, took) = reference();
    let span = (took.as_millis() as u64 / 4).max(50);
    let work = tempfile::tempdir().unwrap();
    let out = work.path().join("out");
    let (file, out_s) = (file.to_str().unwrap(), out.to_str().unwrap());
    let manifest = out.join(".checkpoints/manifest.json");
    let mut seed = 19;
    let mut kills = 0;
    for _ in 0..4 {
        let before = walk(&out.join(".checkpoints"));
        let mut args = vec!["experiment", file, "-o", out_s];
        if manifest.exists() {
            args.push("--resume");
        }
        let mut child = spawn(&args);
        // Kill at a random moment after the run kept a new unit, so every round gets somewhere
        // however loaded the machine is, and the kill lands anywhere in the next unit.
        let waited = std::time::Instant::now();
        while walk(&out.join(".checkpoints")) <= before.max(1)
            && child.try_wait().unwrap().is_none()
            && waited.elapsed() < Duration::from_secs(120)
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(next(&mut seed) % span));
        if child.try_wait().unwrap().is_some() {
            break;
        }
        child.kill().unwrap(); // SIGKILL
        if child.wait().unwrap().success() {
            // It finished between the check above and the kill.
            break;
        }
        kills += 1;
    }
    // The kills left finished units behind, which the last run must not drive again.
    assert!(
        kills >= 2,
        "only {kills} runs were killed before they finished"
    );
    let args = ["experiment", file, "-o", out_s, "--resume"];
    if manifest.exists() {
        finish(spawn(&args));
    }
    assert_same_files(reference, &out);
    // Done: the checkpoints are gone, and another --resume is refused.
    let o = spawn(&args).wait_with_output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no checkpoint to resume"), "{err}");
}

/// Files under `dir`, recursively.
fn walk(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .map(|e| {
            let p = e.unwrap().path();
            if p.is_dir() { walk(&p) } else { 1 }
        })
        .sum()
}

#[test]
fn three_shards_merge_into_the_single_machine_report() {
    let (_dir, file, reference, _) = reference();
    let work = tempfile::tempdir().unwrap();
    let outs: Vec<PathBuf> = (1..=3)
        .map(|k| work.path().join(format!("shard{k}")))
        .collect();
    // A shard makes no report to record from: refused, pointing at merge, nothing written.
    let refused = work.path().join("refused");
    let o = spawn(&[
        "experiment",
        file.to_str().unwrap(),
        "--shard",
        "1/3",
        "--record",
        "-o",
        refused.to_str().unwrap(),
    ])
    .wait_with_output()
    .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`appeal experiment merge`"), "{err}");
    assert!(!refused.exists());
    let children: Vec<Child> = outs
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let shard = format!("{}/3", i + 1);
            spawn(&[
                "experiment",
                file.to_str().unwrap(),
                "--shard",
                &shard,
                "-o",
                o.to_str().unwrap(),
            ])
        })
        .collect();
    children.into_iter().for_each(finish);
    let merged = work.path().join("merged");
    let mut args = vec!["experiment", "merge"];
    // In another order than 1, 2, 3: the order given does not matter.
    args.extend([2, 0, 1].map(|i| outs[i].to_str().unwrap()));
    // Two shards are not the experiment: refused, naming the missing one.
    let mut two = args[..4].to_vec();
    two.extend(["-o", merged.to_str().unwrap()]);
    let o = spawn(&two).wait_with_output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("shard 2/3 is given 0 times"), "{err}");
    assert!(!merged.join("report.md").exists());
    args.extend(["-o", merged.to_str().unwrap()]);
    finish(spawn(&args));
    assert_same_files(reference, &merged);
}

#[test]
fn resume_refuses_another_experiment_and_a_fresh_run_keeps_the_checkpoint() {
    let work = tempfile::tempdir().unwrap();
    let file = work.path().join("tiny.toml");
    std::fs::write(&file, TINY).unwrap();
    let out = work.path().join("out");
    let (file_s, out_s) = (file.to_str().unwrap(), out.to_str().unwrap());
    // A shard stops after its own runs and keeps its checkpoint: a resumable state to test on.
    finish(spawn(&[
        "experiment",
        file_s,
        "--shard",
        "1/2",
        "-o",
        out_s,
    ]));
    let refused = |args: &[&str], says: &str| {
        let o = spawn(args).wait_with_output().unwrap();
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{err}");
    };
    refused(
        &[
            "experiment",
            file_s,
            "--shard",
            "1/2",
            "-o",
            out_s,
            "--resume",
            "--seed",
            "5",
        ],
        "its seed is 4, this run's is 5",
    );
    refused(
        &[
            "experiment",
            file_s,
            "--shard",
            "2/2",
            "-o",
            out_s,
            "--resume",
        ],
        "its shard is 1/2, this run's is 2/2",
    );
    refused(
        &["experiment", file_s, "-o", out_s],
        "pass --resume to continue it",
    );
    std::fs::write(&file, TINY.replace("runs = 3", "runs = 2")).unwrap();
    refused(
        &[
            "experiment",
            file_s,
            "--shard",
            "1/2",
            "-o",
            out_s,
            "--resume",
        ],
        "experiment file (SHA-256)",
    );
}

#[test]
fn a_killed_collection_resumes_to_the_same_data_set() {
    let work = tempfile::tempdir().unwrap();
    let data = |name: &str| work.path().join(name).join("data.csv");
    let args = |out: &Path| {
        [
            "collect",
            "--examples",
            "60",
            "--tasks-per-episode",
            "2",
            "--seed",
            "3",
            "-o",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_str().unwrap().to_owned()])
        .collect::<Vec<String>>()
    };
    let run = |out: &Path, extra: &[&str]| {
        let mut a: Vec<String> = args(out);
        a.extend(extra.iter().map(|s| s.to_string()));
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        spawn(&a)
    };
    let reference = data("reference");
    finish(run(&reference, &[]));
    let out = data("resumed");
    let checkpoints = work.path().join("resumed/data.csv.checkpoints");
    let mut seed = 7;
    let mut kills = 0;
    for _ in 0..3 {
        let before = walk(&checkpoints);
        let extra: &[&str] = if checkpoints.join("manifest.json").exists() {
            &["--resume"]
        } else {
            &[]
        };
        let mut child = run(&out, extra);
        let waited = std::time::Instant::now();
        while walk(&checkpoints) <= before.max(1)
            && child.try_wait().unwrap().is_none()
            && waited.elapsed() < Duration::from_secs(120)
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(next(&mut seed) % 300));
        if child.try_wait().unwrap().is_some() {
            break;
        }
        child.kill().unwrap();
        child.wait().unwrap();
        kills += 1;
    }
    assert!(kills >= 1, "the collection was never killed");
    finish(run(&out, &["--resume"]));
    for ext in ["csv", "jsonl"] {
        let (a, b) = (reference.with_extension(ext), out.with_extension(ext));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{} differs from {}",
            b.display(),
            a.display()
        );
    }
    assert!(!checkpoints.exists());
}
