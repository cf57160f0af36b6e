//! `appeal stress --faults`: a small fault campaign end to end — every task of every variant ends,
//! the faults are counted, a bad FAULTS.toml is refused with the file and the field named.

mod common;
use common::{appeal, write_two_rooms as write_map};

const FAULTS: &str = r#"
[campaign]
faults_per_episode = 2
start = [1.0, 6.0]

[laser_dropout]
duration = [0.5, 2.0]
max_range_share = 0.5

[cpu_starvation]
duration = [0.3, 1.0]

[door]
duration = [10.0, 10.0]
approach = 3.0
"#;

fn text(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn a_fault_campaign_ends_every_task_and_counts_the_faults() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_map(dir.path());
    let faults = dir.path().join("FAULTS.toml");
    std::fs::write(&faults, FAULTS).unwrap();
    let out_dir = dir.path().join("out");
    let out = appeal(&[
        "stress",
        map.to_str().unwrap(),
        "--tasks",
        "4",
        "--tasks-per-episode",
        "2",
        "--goal-count",
        "4",
        "--policy",
        "default",
        "--faults",
        faults.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("faults.json")).unwrap()).unwrap();
    let rows = report["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["fault"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["none", "laser_dropout", "door", "cpu_starvation", "mixed"]
    );
    for r in rows {
        assert_eq!(r["tasks"], 4, "{r}");
        assert_eq!(r["hung"], 0, "{r}");
        let ended = r["done"].as_u64().unwrap() + r["failed"].as_u64().unwrap();
        assert_eq!(ended, 4, "{r}");
    }
    assert_eq!(rows[0]["faults_started"], 0);
    // Time-triggered faults start in every episode: two episodes, two faults each.
    assert_eq!(rows[1]["faults_started"], 4, "{}", rows[1]);
    assert_eq!(rows[3]["faults_started"], 4, "{}", rows[3]);
    assert!(text(&out).contains("| laser_dropout |"), "{}", text(&out));
    assert!(out_dir.join("faults.md").exists());
}

#[test]
fn a_bad_faults_file_names_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_map(dir.path());
    let faults = dir.path().join("BAD.toml");
    std::fs::write(&faults, FAULTS.replace("[0.3, 1.0]", "[-1.0, 1.0]")).unwrap();
    let out = appeal(&[
        "stress",
        map.to_str().unwrap(),
        "--tasks",
        "1",
        "--goal-count",
        "4",
        "--faults",
        faults.to_str().unwrap(),
        "-o",
        dir.path().join("out").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let t = text(&out);
    assert!(
        t.contains("BAD.toml") && t.contains("cpu_starvation.duration"),
        "{t}"
    );
    assert!(!t.contains("panicked"), "{t}");
}

/// A wheel stuck for the whole episode: the robot can only turn, its task fails. The failure's
/// recording must be the faulted run — the fault schedule in it, and `appeal replay` driving it
/// again (with the faults) to the same decisions; the printed command names the faults too.
#[test]
fn a_fault_failure_is_recorded_with_its_faults_and_replays() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_map(dir.path());
    let faults = dir.path().join("STUCK.toml");
    std::fs::write(
        &faults,
        "[campaign]\nfaults_per_episode = 1\nstart = [1.0, 1.0]\nmixed = false\n\n\
         [wheel_stuck]\nduration = [3600.0, 3600.0]\n",
    )
    .unwrap();
    let agent = dir.path().join("agent.toml");
    std::fs::write(&agent, "task_time_base = 10.0\n").unwrap();
    let out_dir = dir.path().join("out");
    let out = appeal(&[
        "stress",
        map.to_str().unwrap(),
        "--config",
        agent.to_str().unwrap(),
        "--tasks",
        "1",
        "--tasks-per-episode",
        "1",
        "--goal-count",
        "3",
        "--policy",
        "default",
        "--faults",
        faults.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("faults.json")).unwrap()).unwrap();
    let stuck = &report["reports"][1];
    assert_eq!(stuck["fault"], "wheel_stuck", "{report}");
    let failures = stuck["failures"].as_array().unwrap();
    assert_eq!(failures.len(), 1, "{}", text(&out));
    let f = &failures[0];
    let cmd = f["reproduce"].as_str().unwrap();
    assert!(
        cmd.contains("--faults") && cmd.contains("--fault wheel_stuck"),
        "{cmd}"
    );
    let rec = out_dir.join("failures/wheel_stuck").join(format!(
        "office{}-episode{}-task{}.mcap",
        f["office_seed"], f["episode"], f["index"]
    ));
    let info = appeal(&["log", "info", rec.to_str().unwrap()]);
    assert!(info.status.success(), "{}", text(&info));
    assert!(
        text(&info).contains("wheel_stuck") && text(&info).contains("faults:      1"),
        "{}",
        text(&info)
    );
    // The recording shows the task failing as the campaign saw it …
    assert!(!text(&info).contains(" done "), "{}", text(&info));
    // … and replays to the same decisions, with its faults.
    let replay_dir = dir.path().join("replay");
    let same = appeal(&[
        "replay",
        rec.to_str().unwrap(),
        "-o",
        replay_dir.to_str().unwrap(),
    ]);
    assert!(same.status.success(), "{}", text(&same));
    let replayed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(replay_dir.join("replay.json")).unwrap()).unwrap();
    assert_eq!(replayed["agree"], true, "{replayed}");
}
