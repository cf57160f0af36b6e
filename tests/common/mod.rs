//! What the command-line tests share: running the `appeal` binary built for them.

use std::process::{Command, Output};

/// Runs `appeal ARGS…` and waits for it.
#[allow(dead_code)]
pub fn appeal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_appeal"))
        .args(args)
        .output()
        .expect("the appeal binary runs")
}

/// A small experiment file (two goals of the bundled office, 40 examples, DEFAULT and PROJ three
/// times): the smallest that collects, learns, drives and tests.
#[allow(dead_code)]
pub const TINY_EXPERIMENT: &str = r#"
name = "tiny"
seed = 4
[scenario]
tour = ["g0", "g2"]
[collect]
examples = 40
tasks_per_episode = 2
[evaluate]
methods = ["default", "proj"]
runs = 3
[stats]
resamples = 99
"#;

/// Writes `dir/rooms.yaml`: a 6 m × 4 m room and a 4 m × 4 m room joined by a 1 m door, at 5 cm;
/// unknown around them.
#[allow(dead_code)]
pub fn write_two_rooms(dir: &std::path::Path) -> std::path::PathBuf {
    use appeal_core::Pose2;
    use appeal_map::{Cell, Occupancy, OccupancyGrid, SaveOptions, save_map};
    let mut g = OccupancyGrid::filled(220, 100, 0.05, Pose2::IDENTITY, Occupancy::Unknown);
    for y in 5..95 {
        for x in 5..215 {
            let wall =
                y == 5 || y == 94 || x == 5 || x == 214 || (x == 130 && !(40..60).contains(&y));
            let o = if wall {
                Occupancy::Occupied
            } else {
                Occupancy::Free
            };
            g.set(Cell::new(x, y), o);
        }
    }
    let yaml = dir.join("rooms.yaml");
    save_map(&g, &yaml, &SaveOptions::default()).expect("saves");
    yaml
}

/// A model from `appeal learn` on synthetic data: seconds = 1.5 · PathLength + 0.4 · TotalTurning.
#[allow(dead_code)]
pub fn write_model(dir: &std::path::Path) -> std::path::PathBuf {
    let mut csv = String::from("Episode,");
    csv.push_str(&appeal_agent::FEATURE_NAMES.join(","));
    csv.push_str(",Expansion,Duration\n");
    for i in 0..200 {
        let (len, turn) = (0.5 + (i % 37) as f64 * 0.1, (i % 11) as f64 * 0.2);
        let mut row = vec![0.0; appeal_agent::FEATURE_NAMES.len()];
        row[0] = len;
        row[7] = turn;
        let cells: Vec<String> = row.iter().map(|v| v.to_string()).collect();
        let expansion = [1.0, 2.0, 4.0][i % 3];
        let y = 1.5 * len + 0.4 * turn;
        csv.push_str(&format!("{},{},{expansion},{y}\n", i / 10, cells.join(",")));
    }
    let data = dir.join("data.csv");
    std::fs::write(&data, csv).unwrap();
    let model = dir.join("model.json");
    let out = appeal(&[
        "learn",
        data.to_str().unwrap(),
        "-o",
        model.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    model
}
