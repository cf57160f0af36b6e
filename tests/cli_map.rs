//! `appeal map info`, `render`, `goals` and `variant` end to end, on a small office written to a
//! temp dir and, when the shared data is there, on real maps.

mod common;
use common::appeal;

use appeal_core::Pose2;
use appeal_map::{
    Cell, Occupancy, OccupancyGrid, SaveOptions, load_goals, load_map, save_map,
    validate_goals_for_radius,
};
use appeal_testkit::shared_data;
use std::path::{Path, PathBuf};

/// Two 5 m × 4 m rooms joined by a 0.9 m door, at 5 cm; unknown around them.
fn write_map(dir: &Path) -> PathBuf {
    let mut g = OccupancyGrid::filled(
        220,
        100,
        0.05,
        Pose2::new(-1.0, 2.0, 0.0),
        Occupancy::Unknown,
    );
    for y in 5..95 {
        for x in 5..215 {
            let wall =
                y == 5 || y == 94 || x == 5 || x == 214 || (x == 110 && !(41..59).contains(&y));
            g.set(
                Cell::new(x, y),
                if wall {
                    Occupancy::Occupied
                } else {
                    Occupancy::Free
                },
            );
        }
    }
    let yaml = dir.join("two_rooms.yaml");
    save_map(&g, &yaml, &SaveOptions::default()).expect("saves");
    yaml
}

#[test]
fn info_reports_sizes_axes_and_classes_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_map(dir.path());
    let out = appeal(&["map", "info", yaml.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["width"], 220);
    assert_eq!(v["height"], 100);
    assert_eq!(v["resolution"], 0.05);
    assert_eq!(v["origin"][0], -1.0);
    let axes = v["main_axes_deg"].as_array().unwrap();
    assert!(axes[0].as_f64().unwrap().abs() < 0.1, "{axes:?}");
    let classes = v["classes"].as_array().unwrap();
    let cells = |name: &str| {
        classes.iter().find(|c| c["class"] == name).unwrap()["cells"]
            .as_u64()
            .unwrap()
    };
    assert!(cells("narrow_passage") > 0, "the door");
    assert!(
        cells("free_passage") > 10 * cells("narrow_passage"),
        "the rooms"
    );
    let free = v["free"].as_u64().unwrap();
    assert_eq!(
        cells("narrow_passage") + cells("passage") + cells("free_passage"),
        free
    );
    // The text form says the same in words.
    let out = appeal(&["map", "info", yaml.to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("220 × 100 cells") && text.contains("narrow passage"),
        "{text}"
    );
}

#[test]
fn render_writes_png_and_refuses_to_overwrite_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_map(dir.path());
    let png = dir.path().join("seg.png");
    let (y, p) = (yaml.to_str().unwrap(), png.to_str().unwrap());
    let out = appeal(&["map", "render", y, "-o", p]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A PNG: signature, then the IHDR chunk with the width and height (big-endian).
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    assert!(width >= 800, "small maps are enlarged: {width}");
    let out = appeal(&["map", "render", y, "-o", p, "--layer", "clearance"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    for layer in ["occupancy", "clearance", "segmentation"] {
        let out = appeal(&["map", "render", y, "-o", p, "--layer", layer, "--force"]);
        assert!(
            out.status.success(),
            "{layer}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn bad_input_exits_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_map(dir.path());
    let y = yaml.to_str().unwrap();
    let missing = dir.path().join("missing.yaml");
    let out = appeal(&["map", "info", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.yaml"));
    let out = appeal(&["map", "info", y, "--narrow-max-m", "3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("narrow_max_m"));
    let params = dir.path().join("seg.yaml");
    std::fs::write(&params, "narow_max_m: 1.0\n").unwrap();
    let out = appeal(&["map", "info", y, "--params", params.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("narow_max_m"));
}

/// The execution layer's robot radius, the default of `map goals`.
const ROBOT_RADIUS: f64 = 0.25;

fn ok(out: &std::process::Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Status 2, and the error names `what`.
fn refused(out: &std::process::Output, what: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(what), "the error names {what}: {err}");
}

#[test]
fn goals_are_written_validate_and_are_not_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_map(dir.path());
    let goals = dir.path().join("goals.yaml");
    let (y, g) = (yaml.to_str().unwrap(), goals.to_str().unwrap());
    let text = ok(&appeal(&["map", "goals", y, "--count", "6", "-o", g]));
    assert!(text.contains("6 goals") && text.contains("m²"), "{text}");
    let grid = load_map(&yaml).unwrap().grid;
    let written = load_goals(&goals).unwrap();
    assert_eq!(written.len(), 6);
    validate_goals_for_radius(&grid, ROBOT_RADIUS, &written).unwrap();
    // Both rooms get goals: the door joins them.
    assert!(written.iter().any(|g| g.x < 4.5) && written.iter().any(|g| g.x > 4.5));
    let before = std::fs::read(&goals).unwrap();
    refused(
        &appeal(&["map", "goals", y, "--count", "3", "-o", g]),
        "--force",
    );
    assert_eq!(std::fs::read(&goals).unwrap(), before);
    // Same seed, same bytes; --force overwrites.
    ok(&appeal(&[
        "map", "goals", y, "--count", "6", "-o", g, "--force",
    ]));
    assert_eq!(std::fs::read(&goals).unwrap(), before);
    ok(&appeal(&[
        "map", "goals", y, "--count", "3", "--seed", "9", "-o", g, "--force",
    ]));
    assert_eq!(load_goals(&goals).unwrap().len(), 3);
}

#[test]
fn variant_writes_a_map_that_loads_back() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_map(dir.path());
    let out = dir.path().join("variant.yaml");
    let (y, o) = (yaml.to_str().unwrap(), out.to_str().unwrap());
    let args = [
        "map",
        "variant",
        y,
        "--rotate",
        "-30",
        "--resolution",
        "0.1",
        "--grey-walls",
        "--spikes",
        "4",
        "--seed",
        "5",
        "-o",
        o,
    ];
    let text = ok(&appeal(&args));
    assert!(
        text.contains("rotated -30°") && text.contains("4 spikes"),
        "{text}"
    );
    let info = ok(&appeal(&["map", "info", o, "--json"]));
    let v: serde_json::Value = serde_json::from_str(&info).unwrap();
    assert_eq!(v["resolution"], 0.1);
    assert_eq!(v["occupied"], 0, "grey walls");
    // The rooms are still there for goals, and the goals validate on the variant.
    let goals = dir.path().join("variant.goals.yaml");
    ok(&appeal(&[
        "map",
        "goals",
        o,
        "--count",
        "4",
        "-o",
        goals.to_str().unwrap(),
    ]));
    let grid = load_map(&out).unwrap().grid;
    validate_goals_for_radius(&grid, ROBOT_RADIUS, &load_goals(&goals).unwrap()).unwrap();
    // Not overwritten without --force; the same seed writes the same bytes with it.
    let pgm = dir.path().join("variant.pgm");
    let before = std::fs::read(&pgm).unwrap();
    refused(&appeal(&["map", "variant", y, "-o", o]), "--force");
    assert_eq!(std::fs::read(&pgm).unwrap(), before);
    let mut again = args.to_vec();
    again.push("--force");
    ok(&appeal(&again));
    assert_eq!(std::fs::read(&pgm).unwrap(), before);
}

#[test]
fn goals_and_variants_of_real_maps() {
    let Some(intel) = shared_data("maps/intel_lab/intel.yaml") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let goals = dir.path().join("intel.goals.yaml");
    let g = goals.to_str().unwrap();
    ok(&appeal(&[
        "map",
        "goals",
        intel.to_str().unwrap(),
        "--count",
        "12",
        "-o",
        g,
    ]));
    let grid = load_map(&intel).unwrap().grid;
    validate_goals_for_radius(&grid, ROBOT_RADIUS, &load_goals(&goals).unwrap()).unwrap();
    // The Intel lab at 5 cm, turned by 17°: still a map that gets valid goals.
    let turned = dir.path().join("intel_turned.yaml");
    let t = turned.to_str().unwrap();
    ok(&appeal(&[
        "map",
        "variant",
        intel.to_str().unwrap(),
        "--rotate",
        "17",
        "--resolution",
        "0.05",
        "-o",
        t,
    ]));
    ok(&appeal(&["map", "info", t]));
    let turned_goals = dir.path().join("turned.goals.yaml");
    ok(&appeal(&[
        "map",
        "goals",
        t,
        "--count",
        "12",
        "-o",
        turned_goals.to_str().unwrap(),
    ]));
    let grid = load_map(&turned).unwrap().grid;
    validate_goals_for_radius(&grid, ROBOT_RADIUS, &load_goals(&turned_goals).unwrap()).unwrap();
}

#[test]
fn bad_goals_and_variant_input_exits_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_map(dir.path());
    let y = yaml.to_str().unwrap();
    let o = dir.path().join("out.yaml");
    let o = o.to_str().unwrap();
    let missing = dir.path().join("missing.yaml");
    let m = missing.to_str().unwrap();
    refused(
        &appeal(&["map", "goals", m, "--count", "3", "-o", o]),
        "missing.yaml",
    );
    refused(&appeal(&["map", "variant", m, "-o", o]), "missing.yaml");
    refused(
        &appeal(&["map", "goals", y, "--count", "0", "-o", o]),
        "--count",
    );
    refused(
        &appeal(&["map", "goals", y, "--count", "-2", "-o", o]),
        "--count",
    );
    for bad in ["NaN", "-1", "inf"] {
        refused(
            &appeal(&[
                "map",
                "goals",
                y,
                "--count",
                "3",
                "--clearance",
                bad,
                "-o",
                o,
            ]),
            "--clearance",
        );
        refused(
            &appeal(&["map", "variant", y, "--resolution", bad, "-o", o]),
            "--resolution",
        );
    }
    refused(
        &appeal(&["map", "variant", y, "--rotate", "nan", "-o", o]),
        "--rotate",
    );
    // More goals than the rooms have room for: the error says how many there are.
    refused(
        &appeal(&["map", "goals", y, "--count", "100000", "-o", o]),
        "ask for at most",
    );
    // Too much clearance: the error says what would work.
    refused(
        &appeal(&[
            "map",
            "goals",
            y,
            "--count",
            "2",
            "--clearance",
            "5",
            "-o",
            o,
        ]),
        "--clearance",
    );
    assert!(!dir.path().join("out.yaml").exists());
    assert!(!dir.path().join("out.pgm").exists());
}
