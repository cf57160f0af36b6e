//! Tools nobody here wrote read our recordings: Python `mcap` + `mcap-ros2-support` decode every
//! message, `rosbags` opens the file as a ROS 2 bag, and the decoded scans, poses and twists equal
//! what appeal's run loop produced (`scripts/interop/check_mcap.py`).
//!
//! Needs `APPEAL_PYTHON` (an interpreter with `scripts/interop/requirements.txt`). Without it the
//! test says so and passes, unless `APPEAL_REQUIRE_INTEROP=1` (CI), where it fails.

mod common;

use appeal_record::RecordOptions;
use serde_json::{Value, json};
use std::path::Path;
use std::process::Command;

fn number(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        json!(if x > 0.0 { "inf" } else { "nan" })
    }
}

#[test]
fn python_mcap_and_rosbags_decode_the_recording_to_appeals_values() {
    let Some(python) =
        appeal_testkit::interop_python("mcap, mcap_ros2.decoder, rosbags.rosbag2, numpy")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let (_, steps) = common::mission(&common::scenario(), Some(&path), RecordOptions::default());
    let pose = |p: appeal_core::Pose2| json!([p.x, p.y, p.theta]);
    let trace: Vec<Value> = steps
        .iter()
        .map(|s| {
            json!({
                "t_ns": s.t_ns,
                "ranges": s.ranges.iter().map(|&r| number(r)).collect::<Vec<_>>(),
                "range_max": s.range_max,
                "odometry": pose(s.odometry),
                "velocity": [s.velocity.v, s.velocity.omega],
                "command": [s.command.v, s.command.omega],
                "truth": pose(s.truth),
            })
        })
        .collect();
    let trace_path = dir.path().join("trace.json");
    std::fs::write(&trace_path, serde_json::to_string(&trace).unwrap()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/interop/check_mcap.py");
    let out = Command::new(&python)
        .arg(script)
        .arg(&path)
        .arg(&trace_path)
        .output()
        .expect("run the interop script");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        out.status.success(),
        "the Python readers disagree:\n{stdout}"
    );
    assert!(stdout.contains(", 0 failed"), "{stdout}");
    assert!(stdout.contains("mcap-interop: "), "{stdout}");
}
