//! A second, independent simulator end to end: ir-sim (PyPI `ir-sim`) wrapped as a ROS 2-style
//! robot on zenoh by `scripts/irsim/irsim_robot.py`, driven by `appeal run --robot zenoh
//! --lockstep` with Monte Carlo localization on its scans. Needs `APPEAL_PYTHON` with the pinned
//! packages of `scripts/interop/requirements.txt` (ir-sim among them); skips without, fails
//! without under `APPEAL_REQUIRE_INTEROP=1`.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const DRIVER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/irsim/irsim_robot.py");

fn port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The two rooms and a goal in each.
fn world(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let map = common::write_two_rooms(dir);
    let goals = dir.join("goals.yaml");
    std::fs::write(
        &goals,
        "goals:\n  - {name: g0, x: 1.5, y: 2.5}\n  - {name: g1, x: 8.8, y: 1.6}\n",
    )
    .unwrap();
    (map, goals)
}

#[test]
fn a_mission_on_irsim_completes_with_mcl_on_its_scans() {
    let Some(python) = appeal_testkit::interop_python("irsim, zenoh, rosbags.typesys, PIL, yaml")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (map, goals) = world(dir.path());
    // The robot stands where `appeal run` tells the execution layer it starts.
    let scenario = appeal_lab::Scenario::from_files(
        &map,
        &goals,
        appeal_sim::SimConfig::default(),
        appeal_agent::AgentConfig::default(),
    )
    .unwrap();
    let start = scenario.start_pose(0, 1);
    let ep = format!("tcp/127.0.0.1:{}", port());
    let t0 = Instant::now();
    let mut driver = Command::new(&python)
        .arg(DRIVER)
        .args(["--map", map.to_str().unwrap(), "--seed", "5", "--lockstep"])
        .args(["--listen", &ep, "--exit-on-eof"])
        .arg(format!("--start={},{},{}", start.x, start.y, start.theta))
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the driver starts");
    let out = dir.path().join("out");
    let run = common::appeal(&[
        "run",
        map.to_str().unwrap(),
        "--goals",
        goals.to_str().unwrap(),
        "--robot",
        "zenoh",
        "--lockstep",
        "--zenoh",
        &ep,
        "--robot-timeout",
        "30",
        "--sequence",
        "g0,g1,g0",
        "--seed",
        "5",
        "-o",
        out.to_str().unwrap(),
    ]);
    drop(driver.stdin.take()); // --exit-on-eof
    let end = Instant::now() + Duration::from_secs(10);
    while driver.try_wait().unwrap().is_none() && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = driver.kill();
    let driven = driver.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&driven.stderr);
    assert!(
        run.status.success(),
        "appeal run failed: {}\ndriver: {said}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let tasks = summary["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 2, "{summary:#}");
    for t in tasks {
        assert_eq!(t["outcome"], "done", "{summary:#}");
    }
    // What ir-sim says happened: it stepped once per command and its robot is back at g0
    // (its own ground truth, which appeal never saw: it localized from ir-sim's scans).
    let report: serde_json::Value = serde_json::from_str(
        said.lines()
            .rev()
            .find(|l| l.starts_with('{'))
            .unwrap_or_else(|| panic!("no report from the driver: {said}")),
    )
    .unwrap();
    let steps = report["steps"].as_u64().unwrap();
    assert!(steps > 100, "{report}");
    assert_eq!(report["commands"].as_u64().unwrap(), steps, "{report}");
    assert_eq!(report["rejected"], 0);
    assert_eq!(report["collisions"], 0, "{report}");
    let p = &report["true_pose"];
    let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    let off = (x - 1.5).hypot(y - 2.5);
    assert!(
        off < 0.5,
        "ir-sim's robot ended {off:.2} m from g0: {report}"
    );
    let robot_time = report["time"].as_f64().unwrap();
    let total = summary["total_seconds"].as_f64().unwrap();
    assert!(
        (robot_time - total).abs() < 1.0,
        "robot time {robot_time} s, task times {total} s"
    );
    eprintln!(
        "ir-sim mission: {steps} steps, {robot_time:.1} s robot time, {:.1} s wall, ended {off:.2} m from g0",
        t0.elapsed().as_secs_f64()
    );
}

/// An experiment whose tours drive ir-sim (`[evaluate.robot]`): learned in appeal's simulator,
/// evaluated on the other one, and reproducible — lock-step and the run's seed make the second
/// run's times the first's, byte for byte.
#[test]
fn an_experiment_on_irsim_is_reproducible() {
    let Some(python) = appeal_testkit::interop_python("irsim, zenoh, rosbags.typesys, PIL, yaml")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (map, goals) = world(dir.path());
    // The program is started in the experiment file's folder; a wrapper script stands for
    // `python3` on PATH so the test uses $APPEAL_PYTHON.
    let wrapper = dir.path().join("irsim-robot");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/sh\nexec '{}' '{DRIVER}' \"$@\"\n",
            python.to_string_lossy()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    let file = dir.path().join("transfer.toml");
    std::fs::write(
        &file,
        format!(
            r#"
name = "tiny-transfer"
seed = 2
[scenario]
map = "{}"
goals = "{}"
tour = ["g0", "g1"]
[collect]
examples = 40
tasks_per_episode = 2
[collect.world]
[evaluate]
methods = ["default", "proj"]
runs = 1
[evaluate.robot]
command = ["./irsim-robot"]
[stats]
resamples = 99
"#,
            map.display(),
            goals.display()
        ),
    )
    .unwrap();
    let mut times = Vec::new();
    for k in 0..2 {
        let out = dir.path().join(format!("out{k}"));
        let run = common::appeal(&[
            "experiment",
            file.to_str().unwrap(),
            "--jobs",
            "2",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let csv = std::fs::read_to_string(out.join("times.csv")).unwrap();
        // Both methods drove the closed tour g0 → g1 → g0 on ir-sim.
        assert_eq!(csv.lines().count(), 1 + 2 * 2, "{csv}");
        times.push(csv);
    }
    assert_eq!(times[0], times[1], "same seed, same tours");
    for line in times[0].lines().skip(1) {
        assert!(line.ends_with(",done"), "{}", times[0]);
    }
}
