//! `appeal projection serve` and `appeal run --projection remote` as two processes on 127.0.0.1:
//! the same seed gives the same run as local projection (every decision answered remotely), and
//! with the server gone every decision falls back to the local search, counted, and the run is
//! still the same.

mod common;

use common::{appeal, write_model};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The summary without what may differ between equal runs: where projection ran and how long
/// its searches took.
fn decisions(dir: &std::path::Path) -> (serde_json::Value, String) {
    let mut s = summary(dir);
    let p = s["projection"].as_object_mut().unwrap();
    for k in [
        "remote",
        "fallback",
        "median_micros",
        "p99_micros",
        "max_micros",
    ] {
        p.remove(k);
    }
    (
        s,
        std::fs::read_to_string(dir.join("approach_points.jsonl")).unwrap(),
    )
}

#[test]
fn remote_projection_gives_the_local_run_and_falls_back_without_a_server() {
    let dir = tempfile::tempdir().unwrap();
    let model = write_model(dir.path());
    let model = model.to_str().unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let run = |out: &str, extra: &[&str]| {
        let o = dir.path().join(out);
        let mut args = vec![
            "run",
            "--sequence",
            "g0,g2",
            "--policy",
            "proj",
            "--model",
            model,
            "--seed",
            "3",
            "-o",
            o.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = appeal(&args);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "{text}");
        (o, text)
    };
    let (local, _) = run("local", &[]);

    let mut server = Command::new(env!("CARGO_BIN_EXE_appeal"))
        .args(["projection", "serve", "--model", model, "--listen", &ep])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(server.stderr.take().unwrap()).lines();
    let ready = lines
        .by_ref()
        .map_while(Result::ok)
        .take(50)
        .find(|l| l.contains("serving projection on `appeal/projection`"));
    assert!(ready.is_some(), "the projection server did not start");
    let remote_args = ["--projection", "remote", "--zenoh", ep.as_str()];
    let (remote, text) = run("remote", &remote_args);
    assert!(text.contains("remote projection: "), "{text}");
    let s = summary(&remote)["projection"].clone();
    let searches = s["searches"].as_u64().unwrap();
    assert!(searches >= 2, "{s}");
    assert_eq!(
        (s["remote"].as_u64(), s["fallback"].as_u64()),
        (Some(searches), Some(0)),
        "{s}"
    );
    assert_eq!(decisions(&local), decisions(&remote));

    // The server goes: every decision is projected here, and the run is the same.
    let sent = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let end = Instant::now() + Duration::from_secs(20);
    while server.try_wait().unwrap().is_none() {
        assert!(
            Instant::now() < end,
            "the projection server did not stop on SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let report: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(
        report
            .iter()
            .any(|l| l.contains(&format!("{searches} requests answered, 0 refused"))),
        "{report:?}"
    );
    let timeout = ["--projection-timeout", "100"];
    let (alone, text) = run("alone", &[&remote_args[..], &timeout[..]].concat());
    let s = summary(&alone)["projection"].clone();
    assert_eq!(
        (s["remote"].as_u64(), s["fallback"].as_u64()),
        (Some(0), Some(searches)),
        "{s}"
    );
    assert!(text.contains("no projection server answered"), "{text}");
    assert_eq!(decisions(&local), decisions(&alone));

    // Only the projecting policies project.
    let o = dir.path().join("default");
    let out = appeal(&["run", "--projection", "remote", "-o", o.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--policy proj"), "{err}");
}
