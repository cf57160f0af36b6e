//! `appeal stress MAP` end to end: goals spread over a map of the user's own, failures with their
//! reproducing command and picture, nothing overwritten without `--force`.

mod common;
use common::{appeal, write_two_rooms as write_map};

use appeal_core::Pose2;
use appeal_map::{Cell, Occupancy, OccupancyGrid, SaveOptions, load_goals, save_map};

fn text(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn stress_on_a_map_spreads_goals_and_reports_every_task() {
    let dir = tempfile::tempdir().unwrap();
    let map = write_map(dir.path());
    let out_dir = dir.path().join("out");
    let args = [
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
        "-o",
        out_dir.to_str().unwrap(),
    ];
    let out = appeal(&args);
    assert!(out.status.success(), "{}", text(&out));
    let goals = load_goals(&out_dir.join("goals.yaml")).unwrap();
    assert_eq!(goals.len(), 4);
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("stress.json")).unwrap()).unwrap();
    assert_eq!(report["tasks"], 4);
    assert_eq!(report["failed"], 0, "{}", text(&out));
    assert!(text(&out).contains("rooms.yaml"), "{}", text(&out));

    // Again without --force: refused, the goals and the report left as they were.
    let before = std::fs::read(out_dir.join("goals.yaml")).unwrap();
    let again = appeal(&args);
    assert_eq!(again.status.code(), Some(2), "{}", text(&again));
    assert!(text(&again).contains("--force"), "{}", text(&again));
    assert_eq!(std::fs::read(out_dir.join("goals.yaml")).unwrap(), before);
}

/// Two tasks on the two-room map given a second and a centimetre per metre of path: both time
/// out. Returns the run's output and its output folder.
fn timing_out_stress(
    dir: &std::path::Path,
    extra: &[&str],
) -> (std::process::Output, std::path::PathBuf) {
    let map = write_map(dir);
    let agent = dir.join("agent.toml");
    std::fs::write(&agent, "task_time_base = 1.0\ntask_time_per_metre = 0.01\n").unwrap();
    let out_dir = dir.join("out");
    let mut args = vec![
        "stress",
        map.to_str().unwrap(),
        "--config",
        agent.to_str().unwrap(),
        "--tasks",
        "2",
        "--tasks-per-episode",
        "2",
        "--goal-count",
        "3",
        "--policy",
        "default",
        "-o",
        out_dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    (appeal(&args), out_dir)
}

#[test]
fn recordings_stop_at_the_limit_and_the_rest_are_said() {
    let dir = tempfile::tempdir().unwrap();
    let (out, out_dir) = timing_out_stress(dir.path(), &["--record-limit", "1"]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("stress.json")).unwrap()).unwrap();
    let failures = report["failures"].as_array().unwrap().len();
    assert!(failures >= 2, "{}", text(&out));
    let recorded = std::fs::read_dir(out_dir.join("failures"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "mcap")
        })
        .count();
    assert_eq!(recorded, 1, "{}", text(&out));
    let said = format!(
        "{} more failures not recorded (--record-limit 1)",
        failures - 1
    );
    assert!(text(&out).contains(&said), "{}", text(&out));
}

#[test]
fn a_failed_task_comes_with_its_command_and_picture() {
    let dir = tempfile::tempdir().unwrap();
    let (out, out_dir) = timing_out_stress(dir.path(), &[]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("stress.json")).unwrap()).unwrap();
    let failures = report["failures"].as_array().unwrap();
    assert!(!failures.is_empty(), "{}", text(&out));
    for f in failures {
        let cmd = f["reproduce"].as_str().unwrap();
        assert!(
            cmd.starts_with("appeal run ") && cmd.contains("--goals") && cmd.contains("--config"),
            "{cmd}"
        );
        let picture = out_dir
            .join("failures")
            .join(f["picture"].as_str().unwrap());
        let img = image::open(&picture).expect("a PNG");
        assert!(img.width() > 100 && img.height() > 100);
        // Failures are recorded by default: the reproducer's run as MCAP.
        let rec = out_dir.join("failures").join(format!(
            "office{}-episode{}-task{}.mcap",
            f["office_seed"], f["episode"], f["index"]
        ));
        let info = appeal(&["log", "info", rec.to_str().unwrap()]);
        assert!(info.status.success(), "{}", text(&info));
        assert!(text(&info).contains("/scan"), "{}", text(&info));
    }
    let listing = std::fs::read_to_string(out_dir.join("failures.txt")).unwrap();
    assert!(listing.contains("picture: failures/episode"), "{listing}");
}

#[test]
fn a_map_without_room_for_the_robot_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    // A corridor 0.5 m wide: no cell has the clearance the planner needs.
    let mut g = OccupancyGrid::filled(200, 30, 0.05, Pose2::IDENTITY, Occupancy::Occupied);
    for y in 10..20 {
        for x in 5..195 {
            g.set(Cell::new(x, y), Occupancy::Free);
        }
    }
    let map = dir.path().join("narrow.yaml");
    save_map(&g, &map, &SaveOptions::default()).unwrap();
    let out_dir = dir.path().join("out");
    let out = appeal(&[
        "stress",
        map.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("narrow.yaml"), "{}", text(&out));
    assert!(!out_dir.join("stress.json").exists());
}
