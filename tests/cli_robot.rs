//! `appeal robot serve` and `appeal run --robot zenoh` as two processes on 127.0.0.1: a mission
//! over zenoh, and killing either side mid-mission (the robot stops within the watchdog time,
//! the execution layer says the robot is gone, nothing hangs).

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Starts `appeal ARGS…`; its stderr lines arrive on the receiver with their arrival time.
fn spawn(args: &[&str]) -> (Child, mpsc::Receiver<(Instant, String)>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_appeal"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the appeal binary runs");
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send((Instant::now(), line));
        }
    });
    (child, rx)
}

/// The first line containing `what` within `limit`.
fn wait_for(
    rx: &mpsc::Receiver<(Instant, String)>,
    what: &str,
    limit: Duration,
) -> Option<(Instant, String)> {
    let end = Instant::now() + limit;
    while let Some(left) = end.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok((t, line)) if line.contains(what) => return Some((t, line)),
            Ok(_) => {}
            Err(_) => return None,
        }
    }
    None
}

fn wait_exit(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let end = Instant::now() + limit;
    while Instant::now() < end {
        if let Some(s) = child.try_wait().unwrap() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    None
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn a_lockstep_mission_over_zenoh_completes() {
    let p = port();
    let ep = format!("tcp/127.0.0.1:{p}");
    let out = tempfile::tempdir().unwrap();
    let (mut server, srx) = spawn(&[
        "robot",
        "serve",
        "--lockstep",
        "--listen",
        &ep,
        "--start",
        "g0,g1",
        "--seed",
        "3",
    ]);
    assert!(
        wait_for(&srx, "lock-step", Duration::from_secs(20)).is_some(),
        "server did not start"
    );
    let o = out.path().to_str().unwrap();
    let run = common::appeal(&[
        "run",
        "--robot",
        "zenoh",
        "--lockstep",
        "--zenoh",
        &ep,
        "--sequence",
        "g0,g1",
        "--seed",
        "3",
        "-o",
        o,
    ]);
    signal(&server, "-TERM");
    let status = wait_exit(&mut server, Duration::from_secs(5)).expect("server ended on SIGTERM");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(status.success());
    assert!(wait_for(&srx, "stopped the robot", Duration::from_secs(1)).is_some());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["tasks"][0]["outcome"], "done", "{summary:#}");
}

#[test]
fn killing_the_execution_layer_stops_the_robot_within_the_watchdog_time() {
    let p = port();
    let ep = format!("tcp/127.0.0.1:{p}");
    let out = tempfile::tempdir().unwrap();
    let (mut server, srx) = spawn(&[
        "robot", "serve", "--listen", &ep, "--start", "g0,g5", "--speed", "2",
    ]);
    assert!(wait_for(&srx, "real time", Duration::from_secs(20)).is_some());
    let o = out.path().to_str().unwrap();
    let (mut run, _rrx) = spawn(&[
        "run",
        "--robot",
        "zenoh",
        "--zenoh",
        &ep,
        "--sequence",
        "g0,g5",
        "-o",
        o,
    ]);
    assert!(
        wait_for(&srx, "cmd_vel: driving", Duration::from_secs(20)).is_some(),
        "never drove"
    );
    std::thread::sleep(Duration::from_millis(500));
    run.kill().unwrap(); // SIGKILL: no zero twist, only the watchdog can stop the robot
    let killed = Instant::now();
    run.wait().unwrap();
    let (at, _) =
        wait_for(&srx, "watchdog", Duration::from_secs(3)).expect("the watchdog stopped the robot");
    let after = at.duration_since(killed);
    eprintln!(
        "robot stopped {:.0} ms after the execution layer was killed",
        after.as_secs_f64() * 1e3
    );
    assert!(after < Duration::from_millis(700), "{after:?}");
    signal(&server, "-INT");
    assert!(wait_exit(&mut server, Duration::from_secs(5)).is_some_and(|s| s.success()));
}

#[test]
fn killing_the_robot_ends_the_mission_with_a_clear_message() {
    let p = port();
    let ep = format!("tcp/127.0.0.1:{p}");
    let out = tempfile::tempdir().unwrap();
    let (mut server, srx) = spawn(&[
        "robot", "serve", "--listen", &ep, "--start", "g0,g5", "--speed", "2",
    ]);
    assert!(wait_for(&srx, "real time", Duration::from_secs(20)).is_some());
    let o = out.path().to_str().unwrap();
    let (mut run, rrx) = spawn(&[
        "run",
        "--robot",
        "zenoh",
        "--zenoh",
        &ep,
        "--sequence",
        "g0,g5",
        "--robot-timeout",
        "1",
        "-o",
        o,
    ]);
    assert!(
        wait_for(&srx, "cmd_vel: driving", Duration::from_secs(20)).is_some(),
        "never drove"
    );
    server.kill().unwrap();
    let killed = Instant::now();
    server.wait().unwrap();
    let status = wait_exit(&mut run, Duration::from_secs(10)).expect("the run must not hang");
    let took = killed.elapsed();
    assert!(!status.success());
    let (_, line) =
        wait_for(&rrx, "gone", Duration::from_secs(1)).expect("a message saying the robot is gone");
    eprintln!(
        "run ended {:.0} ms after the robot was killed: {line}",
        took.as_secs_f64() * 1e3
    );
    assert!(took < Duration::from_secs(3), "{took:?}");
}
