//! Interop with an independent implementation: rosbags (Python) decodes what we encode, encodes
//! the same values to the same bytes, and generates the same definitions.
//!
//! Needs `APPEAL_PYTHON` (an interpreter with `scripts/interop/requirements.txt` installed).
//! Without it the test says so and passes, unless `APPEAL_REQUIRE_INTEROP=1` (CI), where it fails.

mod samples;

use appeal_ros::{ByteOrder, RosMessage, encode_with};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A non-finite float as the script expects it.
fn special(x: f32) -> Value {
    match x {
        x if x.is_nan() => json!("nan"),
        x if x > 0.0 && x.is_infinite() => json!("inf"),
        x if x.is_infinite() => json!("-inf"),
        x => json!(x),
    }
}

fn contains_null(v: &Value) -> bool {
    match v {
        Value::Null => true,
        Value::Array(a) => a.iter().any(contains_null),
        Value::Object(o) => o.values().any(contains_null),
        _ => false,
    }
}

fn sample<M: RosMessage>(msg: &M, patch: impl FnOnce(&mut Value)) -> Value {
    let mut value = serde_json::to_value(msg).expect("plain data serializes to JSON");
    patch(&mut value);
    assert!(
        !contains_null(&value),
        "{}: a non-finite float would reach the script as null; patch it with special()",
        M::TYPE_NAME
    );
    json!({
        "type": M::TYPE_NAME,
        "le": hex(&encode_with(msg, ByteOrder::Little).expect("encodes")),
        "be": hex(&encode_with(msg, ByteOrder::Big).expect("encodes")),
        "value": value,
        "definition": M::definition(),
    })
}

fn all_samples() -> Vec<Value> {
    let s = samples::build();
    let scan = s.laser_scan.clone();
    vec![
        sample(&s.time, |_| {}),
        sample(&s.duration, |_| {}),
        sample(&s.header, |_| {}),
        sample(&s.color, |_| {}),
        sample(&s.vector3, |_| {}),
        sample(&s.point, |_| {}),
        sample(&s.quaternion, |_| {}),
        sample(&s.pose, |_| {}),
        sample(&s.pose_stamped, |_| {}),
        sample(&s.pose_with_covariance, |_| {}),
        sample(&s.twist, |_| {}),
        sample(&s.twist_with_covariance, |_| {}),
        sample(&s.transform, |_| {}),
        sample(&s.transform_stamped, |_| {}),
        sample(&s.laser_scan, move |v| {
            v["ranges"] = scan.ranges.iter().map(|&r| special(r)).collect();
        }),
        sample(&s.compressed_image, |_| {}),
        sample(&s.odometry, |_| {}),
        sample(&s.map_meta_data, |_| {}),
        sample(&s.occupancy_grid, |_| {}),
        sample(&s.path, |_| {}),
        sample(&s.clock, |_| {}),
        sample(&s.tf, |_| {}),
        sample(&s.uv, |_| {}),
        sample(&s.mesh_file, |_| {}),
        sample(&s.marker, |_| {}),
        sample(&s.marker_array, |_| {}),
    ]
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/interop/check_ros_messages.py")
}

#[test]
fn rosbags_agrees_with_our_bytes_values_and_definitions() {
    let Some(python) = appeal_testkit::interop_python("rosbags.typesys, numpy") else {
        return;
    };

    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("appeal-ros-interop");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("samples.json");
    let samples = all_samples();
    std::fs::write(&file, serde_json::to_string_pretty(&samples).expect("json")).expect("write");

    let out = Command::new(&python)
        .arg(script())
        .arg(&file)
        .output()
        .expect("run the interop script");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "rosbags disagrees:\n{stdout}");
    // Two typestores (Humble, Jazzy), every sample in each.
    let expected = format!("interop: {} passed, 0 failed", 2 * samples.len());
    assert!(
        stdout.contains(&expected),
        "expected '{expected}' in:\n{stdout}"
    );
}
