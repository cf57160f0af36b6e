//! Recording a mission and reading it back: counts, decisions, the run for replay, and errors
//! for files that are not (whole) recordings.

mod common;

use appeal_record::{RecordError, RecordOptions, Recording, first_divergence, topics};
use common::{SEED, SEQUENCE, mission, scenario};

fn count(rec: &Recording, topic: &str) -> u64 {
    rec.info()
        .channels
        .iter()
        .find(|c| c.topic == topic)
        .map_or(0, |c| c.messages)
}

#[test]
fn a_recording_holds_every_step_and_decision_and_does_not_change_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let scenario = scenario();
    let (plain, _) = mission(&scenario, None, RecordOptions::default());
    let (recorded, steps) = mission(&scenario, Some(&path), RecordOptions::default());
    // Recording only looks.
    assert_eq!(plain.reports, recorded.reports);
    assert_eq!(plain.approaches, recorded.approaches);

    let rec = Recording::open(&path).unwrap();
    let n = steps.len() as u64;
    assert!(n > 100, "a real mission: {n} steps");
    for topic in [topics::SCAN, topics::ODOM, topics::CMD_VEL, topics::TF] {
        assert_eq!(count(&rec, topic), n, "{topic}");
    }
    assert_eq!(count(&rec, topics::MAP), 1);
    let approaches = recorded.approaches.len() as u64;
    assert_eq!(count(&rec, topics::APPROACH_POINTS), approaches);
    assert_eq!(rec.decisions().len() as u64, count(&rec, topics::DECISIONS));
    assert!(rec.decisions().len() as u64 >= approaches);
    assert_eq!(rec.info().tasks, recorded.reports);
    assert_eq!(rec.info().profile, "ros2");
    assert_eq!(rec.info().compression, "zstd");
    assert_eq!(rec.info().end_ns, steps.last().unwrap().t_ns);
    assert_eq!(rec.info().metadata["seed"], SEED.to_string());

    let run = rec.run().unwrap();
    assert_eq!(run.grid, scenario.grid);
    assert_eq!(run.goals, scenario.goals);
    assert_eq!(run.sim, scenario.sim);
    assert_eq!(&run.agent, scenario.world.config());
    assert_eq!(run.run.sequence, SEQUENCE);
    assert_eq!(run.run.policy, "RANDOM");
}

#[test]
fn the_same_seed_records_the_same_decisions_and_a_change_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    let scenario = scenario();
    mission(&scenario, Some(&a), RecordOptions::default());
    mission(&scenario, Some(&b), RecordOptions::default());
    let (a, b) = (Recording::open(&a).unwrap(), Recording::open(&b).unwrap());
    assert_eq!(first_divergence(a.decisions(), b.decisions()), None);
    let mut changed = b.decisions().to_vec();
    let k = changed.len() / 2;
    changed[k].expansion += 1.0;
    let d = first_divergence(a.decisions(), &changed).expect("a divergence");
    assert_eq!(d.index, k);
    let d = first_divergence(a.decisions(), &changed[..k]).expect("one ends early");
    assert_eq!((d.index, d.replayed), (k, None));
}

#[test]
fn scans_can_be_thinned_and_an_existing_file_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let scenario = scenario();
    let every = RecordOptions {
        scan_every: 5,
        force: false,
    };
    let (_, steps) = mission(&scenario, Some(&path), every);
    let rec = Recording::open(&path).unwrap();
    assert_eq!(count(&rec, topics::SCAN), steps.len().div_ceil(5) as u64);
    assert_eq!(count(&rec, topics::ODOM), steps.len() as u64);

    let before = std::fs::read(&path).unwrap();
    let run = rec.run().unwrap();
    let err = appeal_record::Recorder::create(&path, &run, RecordOptions::default())
        .err()
        .expect("refuses an existing file");
    assert!(matches!(err, RecordError::Exists { .. }), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

#[test]
fn truncated_corrupt_and_foreign_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    mission(&scenario(), Some(&path), RecordOptions::default());
    let bytes = std::fs::read(&path).unwrap();
    let bad = dir.path().join("bad.mcap");
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", Vec::new()),
        ("not mcap", b"P5\n2 2\n255\n\0\0\0\0".to_vec()),
        ("magic only", bytes[..8].to_vec()),
    ];
    for cut in [
        bytes.len() / 3,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        cases.push(("truncated", bytes[..cut].to_vec()));
    }
    // Flip bytes inside the data section (chunks are CRC-checked).
    for at in [bytes.len() / 4, bytes.len() / 2] {
        let mut c = bytes.clone();
        c[at] ^= 0x5a;
        cases.push(("corrupt", c));
    }
    for (what, data) in cases {
        std::fs::write(&bad, &data).unwrap();
        let err = Recording::open(&bad)
            .and_then(|r| r.run().map(|_| ()))
            .err()
            .unwrap_or_else(|| panic!("{what}: accepted"));
        let msg = err.to_string();
        assert!(msg.contains("bad.mcap"), "{what}: {msg}");
    }
    let missing = dir.path().join("missing.mcap");
    let err = Recording::open(&missing).err().expect("missing");
    assert!(err.to_string().contains("missing.mcap"));
}
