//! `appeal serve`: its access options, and a real server on 127.0.0.1 that prints its URL with
//! the token and answers 401 without it.

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn help_explains_the_access_options() {
    let out = common::appeal(&["serve", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "--token",
        "APPEAL_TOKEN",
        "--public-view",
        "--allow-origin",
        "--max-viewers",
        "--max-queue",
        "401",
    ] {
        assert!(help.contains(needle), "help lacks {needle}:\n{help}");
    }
}

#[test]
fn a_bad_token_is_refused_before_anything_starts() {
    let out = common::appeal(&["serve", "--port", "0", "--token", "abc"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("access token") && err.contains("16 to 256"),
        "{err}"
    );
}

fn get(addr: SocketAddr, path: &str, auth: Option<&str>) -> u16 {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let auth = auth.map_or_else(String::new, |t| format!("Authorization: Bearer {t}\r\n"));
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n{auth}\r\n"
    )
    .unwrap();
    let mut raw = String::new();
    let _ = s.read_to_string(&mut raw);
    raw.split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0)
}

#[test]
fn the_token_from_the_environment_is_printed_with_the_url_and_required() {
    let token = "env-token-0123456789abcdef";
    let mut child = Command::new(env!("CARGO_BIN_EXE_appeal"))
        .args(["serve", "--port", "0", "--people", "0", "--boxes", "0"])
        .env("APPEAL_TOKEN", token)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("appeal serve starts");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let url = loop {
        match rx.recv_timeout(Duration::from_secs(120)) {
            Ok(line) if line.contains("open http://") => break line,
            Ok(_) => continue,
            Err(e) => {
                let _ = child.kill();
                panic!("no URL printed: {e}");
            }
        }
    };
    let result = std::panic::catch_unwind(|| {
        let at = url.find("http://").unwrap() + 7;
        let rest = &url[at..];
        let (host, query) = rest.split_once('/').unwrap();
        assert!(
            query.starts_with(&format!("?token={token}")),
            "the URL lacks the token: {url}"
        );
        let addr: SocketAddr = host.parse().unwrap();
        assert!(addr.ip().is_loopback());
        assert_eq!(get(addr, "/", None), 200);
        assert_eq!(get(addr, "/api/state", None), 401);
        assert_eq!(get(addr, "/api/state", Some(token)), 200);
        assert_eq!(get(addr, &format!("/api/map?token={token}"), None), 200);
    });
    let _ = child.kill();
    let _ = child.wait();
    if let Err(e) = result {
        std::panic::resume_unwind(e);
    }
}

fn post(addr: SocketAddr, path: &str, body: &str) -> String {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut raw = String::new();
    let _ = s.read_to_string(&mut raw);
    raw
}

/// `serve --record`: the page's robot is recorded until SIGTERM, which stops it and finishes
/// the file (summary section included, so `log info` reads it); replay refuses such a recording
/// by name, since a person gave its tasks.
#[test]
fn serve_records_until_it_is_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec/serve.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_appeal"))
        .args(["serve", "--port", "0", "--people", "0", "--boxes", "0"])
        .args(["--speed", "20", "--record", rec.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("appeal serve starts");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let result = std::panic::catch_unwind(|| {
        let url = loop {
            match rx.recv_timeout(Duration::from_secs(120)) {
                Ok(line) if line.contains("open http://") => break line,
                Ok(_) => continue,
                Err(e) => panic!("no URL printed: {e}"),
            }
        };
        let at = url.find("http://").unwrap() + 7;
        let host = url[at..].split('/').next().unwrap();
        let addr: SocketAddr = host.parse().unwrap();
        let answer = post(addr, "/api/tasks", r#"{"goal": "g3"}"#);
        assert!(answer.starts_with("HTTP/1.1 201"), "{answer}");
        // A few seconds of robot time at 20× real time.
        std::thread::sleep(Duration::from_millis(1500));
        let pid = child.id().to_string();
        let killed = Command::new("kill").args(["-TERM", &pid]).status();
        assert!(killed.is_ok_and(|s| s.success()));
        let mut rest = Vec::new();
        while let Ok(line) = rx.recv_timeout(Duration::from_secs(60)) {
            rest.push(line);
        }
        assert!(
            rest.iter()
                .any(|l| l.contains("recorded") && l.contains("serve.mcap")),
            "{rest:?}"
        );
    });
    let status = child.wait();
    if let Err(e) = result {
        let _ = child.kill();
        std::panic::resume_unwind(e);
    }
    assert!(status.unwrap().success());
    let info = common::appeal(&["log", "info", rec.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&info.stdout).into_owned();
    assert!(info.status.success(), "{text}");
    assert!(text.contains("recorded_by: serve"), "{text}");
    let scans: u64 = text
        .lines()
        .find(|l| l.trim_start().starts_with("/scan "))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(scans > 10, "too few scans recorded:\n{text}");
    assert!(text.contains("/appeal/decisions"), "{text}");
    let out = dir.path().join("replay");
    let replay = common::appeal(&["replay", rec.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(!replay.status.success());
    let err = String::from_utf8_lossy(&replay.stderr);
    assert!(err.contains("recorded by `appeal serve`"), "{err}");
}
