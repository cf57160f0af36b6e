//! `run --record`, `log info` and `replay` through the binary.

mod common;

use common::appeal;

fn text(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn a_recorded_run_is_listed_and_replays_to_the_same_decisions() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec/run.mcap");
    let rec_s = rec.to_str().unwrap();
    let out_dir = dir.path().join("out");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "--sequence",
            "g0,g5",
            "--policy",
            "random",
            "--seed",
            "5",
        ];
        args.extend_from_slice(extra);
        appeal(&args)
    };
    let plain = run(&["-o", dir.path().join("plain").to_str().unwrap()]);
    assert!(plain.status.success(), "{}", text(&plain));
    let out = run(&["--record", rec_s, "-o", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out));
    // Recording does not change what the robot does.
    assert_eq!(
        std::fs::read(dir.path().join("plain/summary.json")).unwrap(),
        std::fs::read(out_dir.join("summary.json")).unwrap()
    );
    // An existing recording is kept without --force.
    let before = std::fs::read(&rec).unwrap();
    let again = run(&[
        "--record",
        rec_s,
        "-o",
        dir.path().join("o2").to_str().unwrap(),
    ]);
    assert!(!again.status.success());
    assert!(text(&again).contains("exists"), "{}", text(&again));
    assert_eq!(std::fs::read(&rec).unwrap(), before);

    let info = appeal(&["log", "info", rec_s]);
    let info_text = text(&info);
    assert!(info.status.success(), "{info_text}");
    for want in [
        "profile ros2",
        "/scan",
        "sensor_msgs/msg/LaserScan",
        "/tf",
        "g0→g5",
        "RANDOM",
    ] {
        assert!(info_text.contains(want), "{want} in {info_text}");
    }

    let replay_dir = dir.path().join("replay");
    let same = appeal(&["replay", rec_s, "-o", replay_dir.to_str().unwrap()]);
    assert!(same.status.success(), "{}", text(&same));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(replay_dir.join("replay.json")).unwrap()).unwrap();
    assert_eq!(report["agree"], true);
    assert!(report["recorded_decisions"].as_u64().unwrap() > 3);

    // Another policy decides otherwise, and replay says where.
    let other = appeal(&[
        "replay",
        rec_s,
        "--policy",
        "default",
        "-o",
        replay_dir.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(other.status.code(), Some(1), "{}", text(&other));
    assert!(
        text(&other).contains("first divergence"),
        "{}",
        text(&other)
    );
}

#[test]
fn a_file_that_is_not_a_recording_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("notes.mcap");
    std::fs::write(&bad, "hello").unwrap();
    for args in [
        vec!["log", "info", bad.to_str().unwrap()],
        vec![
            "replay",
            bad.to_str().unwrap(),
            "-o",
            dir.path().join("r").to_str().unwrap(),
        ],
    ] {
        let out = appeal(&args);
        assert!(!out.status.success());
        assert!(text(&out).contains("notes.mcap"), "{}", text(&out));
        assert!(!text(&out).contains("panicked"), "{}", text(&out));
    }
}

/// `drive --record`: the behaviour layer's drive as MCAP (no execution layer, so no tasks or
/// decisions); `log info` reads it and replay refuses it by name.
#[test]
fn a_drive_is_recorded_and_replay_says_it_cannot_drive_it_again() {
    let dir = tempfile::tempdir().unwrap();
    let map = common::write_two_rooms(dir.path());
    let rec = dir.path().join("drive.mcap");
    let rec_s = rec.to_str().unwrap();
    let drive = appeal(&[
        "drive",
        map.to_str().unwrap(),
        "--from",
        "2,2.5,0",
        "--to",
        "4,2.5",
        "--record",
        rec_s,
        "-o",
        dir.path().join("out").to_str().unwrap(),
    ]);
    assert!(drive.status.success(), "{}", text(&drive));
    assert!(text(&drive).contains("recorded"), "{}", text(&drive));
    let info = appeal(&["log", "info", rec_s]);
    let info_text = text(&info);
    assert!(info.status.success(), "{info_text}");
    assert!(info_text.contains("recorded_by: drive"), "{info_text}");
    let count = |topic: &str| -> u64 {
        info_text
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{topic} ")))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|n| n.parse().ok())
            .unwrap_or(0)
    };
    // 2 m at up to 0.9 m/s: more than 2 s of 10 Hz steps, each with scan, odometry and twist.
    assert!(count("/scan") > 20, "{info_text}");
    assert_eq!(count("/scan"), count("/cmd_vel"), "{info_text}");
    let replay = appeal(&[
        "replay",
        rec_s,
        "-o",
        dir.path().join("replay").to_str().unwrap(),
    ]);
    assert!(!replay.status.success());
    assert!(
        text(&replay).contains("recorded by `appeal drive`"),
        "{}",
        text(&replay)
    );
}
