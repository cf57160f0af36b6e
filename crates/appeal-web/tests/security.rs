//! Only the owner steers: the access token, the Origin check, and slow viewers — against a real
//! server on 127.0.0.1 with real HTTP and WebSocket clients.

mod common;

use common::*;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;

const TOKEN: &str = "owner-token-0123456789abcdef";
const T: Duration = Duration::from_secs(10);

fn with_token(public_view: bool) -> appeal_web::ServeOptions {
    let mut o = floor_options();
    o.access.token = Some(TOKEN.into());
    o.access.public_view = public_view;
    o
}

/// A WebSocket handshake with extra headers; `Err(status)` when the server refuses it.
async fn ws_with(
    addr: std::net::SocketAddr,
    path: &str,
    headers: &[(&'static str, &str)],
) -> Result<Socket, u16> {
    let mut req = format!("ws://{addr}{path}").into_client_request().unwrap();
    for (k, v) in headers {
        req.headers_mut()
            .insert(*k, HeaderValue::from_str(v).unwrap());
    }
    match tokio_tungstenite::connect_async(req).await {
        Ok((ws, _)) => Ok(ws),
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => Err(r.status().as_u16()),
        Err(e) => panic!("handshake failed: {e}"),
    }
}

fn bearer() -> String {
    format!("Bearer {TOKEN}")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_the_token_nobody_watches_or_steers() {
    let server = serve(with_token(false)).await;
    let addr = server.addr();
    // The page itself loads, so that it can pick the token up from its URL.
    for path in ["/", "/app.js", "/style.css", "/favicon.svg"] {
        assert_eq!(get(addr, path).await.status, 200, "{path}");
    }
    let json = ("Content-Type", "application/json");
    let refused: [(&str, &str, &[u8]); 8] = [
        ("GET", "/api/state", b""),
        ("GET", "/api/map", b""),
        ("GET", "/map.png", b""),
        ("GET", "/api/plan", b""),
        ("GET", "/api/stats", b""),
        ("POST", "/api/command", br#"{"cmd": "pause"}"#),
        ("POST", "/api/tasks", br#"{"goal": "B"}"#),
        ("DELETE", "/api/tasks/1", b""),
    ];
    for (method, path, body) in refused {
        let r = http(addr, method, path, &[json], body).await;
        assert_eq!(r.status, 401, "{method} {path}: {}", r.text());
        assert_eq!(r.code(), "unauthorized");
        assert!(r.message().contains("?token="), "{}", r.message());
        assert!(r.header("www-authenticate").unwrap().starts_with("Bearer"));
        // A wrong token (and a prefix of the right one) is as good as none.
        for wrong in [
            format!("Bearer {TOKEN}x"),
            format!("Bearer {}", &TOKEN[..20]),
        ] {
            let r = http(addr, method, path, &[json, ("Authorization", &wrong)], body).await;
            assert_eq!(r.status, 401, "{method} {path} {wrong}");
            assert!(r.message().contains("wrong access token"));
        }
    }
    assert_eq!(ws_with(addr, "/ws", &[]).await.err(), Some(401));
    assert_eq!(
        ws_with(addr, "/ws?token=guess0123456789abcdef", &[])
            .await
            .err(),
        Some(401)
    );

    // The refused pause did nothing; with the token (any of three ways) everything works.
    let auth = bearer();
    let ok = http(addr, "GET", "/api/state", &[("Authorization", &auth)], b"").await;
    assert_eq!(ok.status, 200);
    assert_eq!(ok.json()["paused"], false);
    let q = format!("/api/state?token={TOKEN}");
    assert_eq!(get(addr, &q).await.status, 200);
    let r = http(
        addr,
        "POST",
        "/api/command",
        &[json, ("X-Appeal-Token", TOKEN)],
        br#"{"cmd": "pause"}"#,
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let r = http(
        addr,
        "POST",
        "/api/tasks",
        &[json, ("Authorization", &auth)],
        br#"{"goal": "B"}"#,
    )
    .await;
    assert_eq!(r.status, 201, "{}", r.text());
    let mut ws = ws_with(addr, &format!("/ws?token={TOKEN}"), &[])
        .await
        .expect("the owner's socket");
    let hello = next_of(&mut ws, "hello", T).await;
    assert_eq!(hello["can_command"], true);
    send_text(&mut ws, r#"{"req": 1, "cmd": "resume"}"#).await;
    assert_eq!(next_of(&mut ws, "reply", T).await["req"], 1);
    let s = next_of(&mut ws, "state", T).await;
    assert_eq!(s["tasks"].as_array().unwrap().len(), 1, "{s}");
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn public_view_lets_anyone_watch_and_only_the_owner_steer() {
    let server = serve(with_token(true)).await;
    let addr = server.addr();
    assert_eq!(get(addr, "/api/state").await.status, 200);
    assert_eq!(get(addr, "/api/map").await.status, 200);
    assert_eq!(get(addr, "/map.png").await.status, 200);
    let r = post(addr, "/api/command", r#"{"cmd": "pause"}"#).await;
    assert_eq!((r.status, r.code().as_str()), (401, "unauthorized"));

    let mut watcher = ws_with(addr, "/ws", &[]).await.expect("a viewer");
    assert_eq!(
        next_of(&mut watcher, "hello", T).await["can_command"],
        false
    );
    next_of(&mut watcher, "state", T).await;
    send_text(
        &mut watcher,
        r#"{"req": 5, "cmd": "add_goal", "goal": "B"}"#,
    )
    .await;
    let e = next_of(&mut watcher, "error", T).await;
    assert_eq!(
        (e["req"].as_u64(), e["status"].as_u64()),
        (Some(5), Some(401))
    );
    assert_eq!(e["code"], "unauthorized");
    assert!(e["message"].as_str().unwrap().contains("only watch"), "{e}");
    let s = state(addr).await;
    assert!(s["tasks"].as_array().unwrap().is_empty(), "{s}");
    assert_eq!(s["paused"], false);
    // The owner, on the same server, steers.
    let mut owner = ws_with(addr, "/ws", &[("Authorization", &bearer())])
        .await
        .expect("the owner");
    assert_eq!(next_of(&mut owner, "hello", T).await["can_command"], true);
    send_text(&mut owner, r#"{"req": 6, "cmd": "pause"}"#).await;
    assert_eq!(next_of(&mut owner, "reply", T).await["req"], 6);
    wait_for(addr, T, "the pause", |s| s["paused"] == true).await;
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn other_sites_pages_are_refused_with_403() {
    let mut o = floor_options();
    o.access.allowed_origins = vec!["https://ops.example".into()];
    let server = serve(o).await;
    let addr = server.addr();
    let json = ("Content-Type", "application/json");
    let own = format!("http://{addr}");
    for origin in ["http://evil.example", "null", "http://127.0.0.1:1"] {
        let o = ("Origin", origin);
        let r = http(
            addr,
            "POST",
            "/api/command",
            &[json, o],
            br#"{"cmd": "pause"}"#,
        )
        .await;
        assert_eq!(
            (r.status, r.code().as_str()),
            (403, "forbidden"),
            "{origin}"
        );
        assert!(r.message().contains("other sites"), "{}", r.message());
        assert_eq!(http(addr, "GET", "/api/state", &[o], b"").await.status, 403);
        assert_eq!(
            http(addr, "DELETE", "/api/tasks/1", &[o], b"").await.status,
            403
        );
        assert_eq!(
            ws_with(addr, "/ws", &[o]).await.err(),
            Some(403),
            "{origin}"
        );
    }
    assert_eq!(state(addr).await["paused"], false);
    // Its own page, an allow-listed origin, and no Origin at all (curl) are served.
    for origin in [own.as_str(), "https://ops.example"] {
        let o = ("Origin", origin);
        assert_eq!(http(addr, "GET", "/api/state", &[o], b"").await.status, 200);
        assert!(ws_with(addr, "/ws", &[o]).await.is_ok(), "{origin}");
    }
    let r = http(
        addr,
        "POST",
        "/api/command",
        &[json, ("Origin", &own)],
        br#"{"cmd": "pause"}"#,
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    // The pause shows in the next published state.
    wait_for(addr, T, "the pause", |s| s["paused"] == true).await;
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn other_addresses_need_a_token_and_bad_tokens_are_refused_at_start() {
    let any = "0.0.0.0:0".parse().unwrap();
    match appeal_web::start(floor_options(), any).await {
        Err(appeal_web::SetupError::NeedsToken(a)) => assert_eq!(a, any),
        other => panic!("served 0.0.0.0 without a token: {:?}", other.err()),
    }
    let mut o = floor_options();
    o.access.token = Some("short".into());
    let e = appeal_web::start(o, "127.0.0.1:0".parse().unwrap())
        .await
        .err()
        .expect("a 5-character token is refused");
    assert!(e.to_string().contains("16 to 256"), "{e}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_viewer_loses_frames_and_nobody_else_notices() {
    let mut o = floor_options();
    o.speed = 2.0;
    o.publish_hz = 60.0;
    o.limits.stall_timeout = Duration::from_secs(2);
    let server = serve(o).await;
    let addr = server.addr();
    // A viewer with a tiny receive buffer that completes the handshake and never reads again.
    let sock = tokio::net::TcpSocket::new_v4().unwrap();
    sock.set_recv_buffer_size(2048).unwrap();
    let stream = sock.connect(addr).await.unwrap();
    let (_stalled, _) = tokio_tungstenite::client_async(format!("ws://{addr}/ws"), stream)
        .await
        .expect("the stalled viewer connects");
    let mut live = socket(addr).await;
    let r = post(addr, "/api/tasks", r#"{"goal": "C"}"#).await;
    assert_eq!(r.status, 201, "{}", r.text());

    let (t0, s0) = (Instant::now(), state(addr).await["time"].as_f64().unwrap());
    let mut frames = 0;
    let mut stats = serde_json::Value::Null;
    while t0.elapsed() < Duration::from_secs(30) {
        let m = next_json(&mut live, T).await;
        frames += (m["type"] == "state") as u32;
        if frames % 60 == 0 {
            stats = get(addr, "/api/stats").await.json();
            if stats["stalled_viewers_closed"] == 1 && t0.elapsed() > Duration::from_secs(4) {
                break;
            }
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let robot = state(addr).await["time"].as_f64().unwrap() - s0;
    assert_eq!(stats["stalled_viewers_closed"], 1, "{stats}");
    assert!(stats["frames_dropped"].as_u64().unwrap() > 0, "{stats}");
    assert_eq!(stats["viewers"], 1, "{stats}");
    // The live viewer kept the stream rate (60 Hz; at least 40) and the robot its speed (2×).
    let rate = f64::from(frames) / wall;
    assert!(rate > 40.0, "{frames} frames in {wall:.1} s");
    assert!(robot / wall > 1.6, "{robot:.1} robot s in {wall:.1} s");
    server.shutdown().await.unwrap();
}
