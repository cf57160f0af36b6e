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
    request(addr, "POST", path, body)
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

/// `appeal serve ARGS…` on 127.0.0.1 port 0, its stdout read line by line on a thread; killed
/// when dropped (a test that failed must not leave a server behind).
struct Served {
    child: std::process::Child,
    lines: std::sync::mpsc::Receiver<String>,
    /// What it printed up to and including the URL.
    before_url: Vec<String>,
    addr: SocketAddr,
}

impl Served {
    fn start(args: &[&str]) -> Served {
        let mut child = Command::new(env!("CARGO_BIN_EXE_appeal"))
            .args(["serve", "--port", "0", "--people", "0", "--boxes", "0"])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("appeal serve starts");
        let stdout = child.stdout.take().unwrap();
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut before_url = Vec::new();
        let url = loop {
            match lines.recv_timeout(Duration::from_secs(120)) {
                Ok(line) if line.contains("open http://") => break line,
                Ok(line) => before_url.push(line),
                Err(e) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    panic!("no URL printed ({e}); printed: {before_url:?}");
                }
            }
        };
        let at = url.find("http://").unwrap() + 7;
        let addr: SocketAddr = url[at..].split('/').next().unwrap().parse().unwrap();
        assert!(addr.ip().is_loopback());
        before_url.push(url);
        Served {
            child,
            lines,
            before_url,
            addr,
        }
    }

    /// SIGTERM (as Ctrl-C): the lines it printed while stopping, and whether it exited with 0.
    fn stop(mut self) -> (Vec<String>, bool) {
        let pid = self.child.id().to_string();
        let killed = Command::new("kill").args(["-TERM", &pid]).status();
        assert!(killed.is_ok_and(|s| s.success()));
        let mut rest = Vec::new();
        // The channel closes when stdout does, at exit.
        while let Ok(line) = self.lines.recv_timeout(Duration::from_secs(60)) {
            rest.push(line);
        }
        let ok = self.child.wait().is_ok_and(|s| s.success());
        (rest, ok)
    }

    /// The latest state message.
    fn state(&self) -> serde_json::Value {
        let raw = request(self.addr, "GET", "/api/state", "");
        let body = raw.split_once("\r\n\r\n").map_or("", |(_, b)| b);
        serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {raw}"))
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn request(addr: SocketAddr, method: &str, path: &str, body: &str) -> String {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut raw = String::new();
    let _ = s.read_to_string(&mut raw);
    raw
}

/// `serve --learn online`: the page's robot learns from the tasks it is given. Their examples
/// are appended to --data (in `appeal collect`'s format) after every task, the state message
/// carries the learning's status line, a policy picked from the menu is the same learner with
/// another base policy, and a second start on the same data set starts from those examples and
/// leaves the file as it was.
#[test]
fn serve_learns_while_it_works_and_starts_again_from_what_it_learned() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    let learn = [
        "--speed",
        "50",
        "--policy",
        "proj",
        "--learn",
        "online",
        "--data",
        data.to_str().unwrap(),
        "--refit-every",
        "20",
    ];
    let served = Served::start(&learn);
    assert!(
        served
            .before_url
            .iter()
            .any(|l| l.contains("learning online: 0 examples in")),
        "{:?}",
        served.before_url
    );
    let state = served.state();
    assert_eq!(state["policy"], "PROJ-ONLINE", "{state}");
    let status = state["learning"].as_str().unwrap_or_default().to_owned();
    assert!(
        status.starts_with("learning online: 0 examples (+0), no model yet"),
        "{status}"
    );
    for goal in ["g3", "g1", "g0"] {
        let answer = request(
            served.addr,
            "POST",
            "/api/tasks",
            &format!(r#"{{"goal": "{goal}"}}"#),
        );
        assert!(answer.starts_with("HTTP/1.1 201"), "{answer}");
    }
    // The menu: the same learner decides with another base policy; unknown names are refused
    // as without learning.
    let answer = request(
        served.addr,
        "POST",
        "/api/command",
        r#"{"cmd": "policy", "name": "coded"}"#,
    );
    assert!(
        answer.starts_with("HTTP/1.1 200") && answer.contains("CODED-ONLINE"),
        "{answer}"
    );
    let answer = request(
        served.addr,
        "POST",
        "/api/command",
        r#"{"cmd": "policy", "name": "fastest"}"#,
    );
    assert!(
        answer.starts_with("HTTP/1.1 422") && answer.contains("unknown expansion policy"),
        "{answer}"
    );
    request(
        served.addr,
        "POST",
        "/api/command",
        r#"{"cmd": "policy", "name": "proj"}"#,
    );
    // Bounded: three tasks of the bundled office take a few minutes of robot time.
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    let mut learned = String::new();
    loop {
        let s = served.state();
        let finished = s["finished"].as_array().map_or(0, Vec::len);
        if let Some(l) = s["learning"].as_str() {
            learned = l.to_owned();
        }
        assert!(s["learning_error"].is_null(), "{s}");
        if finished == 3 && s["tasks"].as_array().is_some_and(Vec::is_empty) {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the tasks did not finish in 120 s: {finished} finished; {learned}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    // Saved after every task, before the server stops.
    let saved = appeal_lab::collect::read_examples(&data).expect("a data set");
    assert!(!saved.is_empty());
    assert!(
        learned.starts_with(&format!(
            "learning online: {n} examples (+{n})",
            n = saved.len()
        )),
        "{learned}"
    );
    let (rest, ok) = served.stop();
    assert!(ok, "{rest:?}");
    let text = std::fs::read_to_string(&data).unwrap();
    assert!(text.starts_with("Episode,Task,PathLength,"), "{text}");
    let examples = appeal_lab::collect::read_examples(&data).unwrap();
    let n = examples.len();
    assert!(n >= saved.len() && examples.iter().all(|e| e.episode == 0));
    assert!(
        rest.iter().any(|l| l.starts_with(&format!(
            "learned {n} examples, appended to {}",
            data.display()
        ))),
        "{rest:?}"
    );

    // Again on the same data set: it starts from those examples (with a model once there are
    // --refit-every of them), and with no task given the file is left byte for byte.
    let bytes = std::fs::read(&data).unwrap();
    let served = Served::start(&learn);
    assert!(
        served
            .before_url
            .iter()
            .any(|l| l.contains(&format!("learning online: {n} examples in"))
                && l.contains("new ones are episode 1")),
        "{:?}",
        served.before_url
    );
    let status = served.state()["learning"]
        .as_str()
        .unwrap_or_default()
        .to_owned();
    assert!(
        status.starts_with(&format!("learning online: {n} examples (+0)")),
        "{status}"
    );
    let (rest, ok) = served.stop();
    assert!(ok, "{rest:?}");
    assert!(
        rest.iter().any(|l| l.starts_with("learned 0 examples")),
        "{rest:?}"
    );
    assert_eq!(std::fs::read(&data).unwrap(), bytes);
}

/// A --data file that is not a data set is refused by name before anything starts, and left
/// byte for byte; so are --learn without --data and a learning that would ignore --model.
#[test]
fn serve_refuses_a_data_set_that_is_not_one_and_leaves_it_alone() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("mine.csv");
    let wrong = "Episode,Task,Length,Curvature\n0,0,1,2\n";
    std::fs::write(&bad, wrong).unwrap();
    let out = common::appeal(&[
        "serve",
        "--port",
        "0",
        "--learn",
        "online",
        "--data",
        bad.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("mine.csv") && err.contains("column 3 is `Length`"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(std::fs::read(&bad).unwrap(), wrong.as_bytes());

    let out = common::appeal(&["serve", "--port", "0", "--learn", "online"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs --data"));
    let new = dir.path().join("new.csv");
    let out = common::appeal(&[
        "serve",
        "--port",
        "0",
        "--learn",
        "online",
        "--data",
        new.to_str().unwrap(),
        "--model",
        "model.json",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("drop --model"));
    assert!(!new.exists());
}
