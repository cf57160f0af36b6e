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
