//! The deliberation layer's HTTP and WebSocket API, against a real server on an ephemeral port
//! driving the real simulated robot and execution layer.

mod common;

use common::*;
use futures_util::SinkExt;
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(120);

/// A bad request: method, path, body, headers, and the status, error code and a phrase of the
/// message it must get.
type Case<'a> = (
    &'a str,
    &'a str,
    Vec<u8>,
    &'a [(&'a str, &'a str)],
    u16,
    &'a str,
    &'a str,
);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serves_the_embedded_page_and_the_map_layers_only() {
    let server = serve(floor_options()).await;
    let addr = server.addr();

    let page = get(addr, "/").await;
    assert_eq!(page.status, 200);
    assert!(
        page.header("content-type")
            .unwrap()
            .starts_with("text/html")
    );
    assert!(
        page.header("content-security-policy")
            .unwrap()
            .contains("default-src 'self'")
    );
    assert!(page.text().contains("<canvas id=\"map\""));
    for (path, ty) in [
        ("/app.js", "text/javascript"),
        ("/style.css", "text/css"),
        ("/favicon.svg", "image/svg+xml"),
    ] {
        let r = get(addr, path).await;
        assert_eq!(r.status, 200, "{path}");
        assert!(r.header("content-type").unwrap().starts_with(ty), "{path}");
        assert!(!r.body.is_empty());
    }
    for path in ["/map.png", "/segmentation.png"] {
        let r = get(addr, path).await;
        assert_eq!(r.status, 200);
        assert_eq!(&r.body[..8], b"\x89PNG\r\n\x1a\n", "{path}");
        // IHDR: width and height of the grid, one pixel per cell.
        let w = u32::from_be_bytes(r.body[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(r.body[20..24].try_into().unwrap());
        assert_eq!((w, h), (120, 80), "{path}");
    }
    let info = get(addr, "/api/map").await.json();
    assert_eq!(info["width"], 120);
    assert_eq!(info["resolution"], 0.1);
    assert_eq!(info["goals"].as_array().unwrap().len(), 4);
    assert_eq!(info["segmentation"].as_array().unwrap().len(), 3);
    assert_eq!(info["name"], "test floor");

    // Nothing but the embedded files: no path reaches the disk.
    for path in [
        "/../Cargo.toml",
        "/static/app.js",
        "/%2e%2e/%2e%2e/etc/passwd",
        "/src/lib.rs",
        "/api/nothing",
    ] {
        let r = get(addr, path).await;
        assert_eq!(r.status, 404, "{path}: {}", r.text());
        assert_eq!(r.code(), "not_found");
    }
    let r = http(addr, "PUT", "/api/state", &[], b"").await;
    assert_eq!(r.status, 405);
    assert_eq!(r.code(), "method_not_allowed");
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_task_runs_to_done_with_times_and_a_finished_plan() {
    let mut o = floor_options();
    o.speed = 50.0;
    let server = serve(o).await;
    let addr = server.addr();

    let r = post(addr, "/api/tasks", r#"{"goal": "C"}"#).await;
    assert_eq!(r.status, 201, "{}", r.text());
    let id = r.json()["task"]["id"].as_u64().unwrap();
    assert_eq!(r.json()["task"]["name"], "C");
    assert_eq!(r.json()["task"]["state"], "queued");
    let running = wait_for(addr, WAIT, "the task to start", |s| {
        task(s, id).is_some_and(|t| t["state"] == "running")
    })
    .await;
    assert_eq!(running["tasks"][0]["policy"], "DEFAULT");
    let s = wait_for(addr, WAIT, "an expansion", |s| !s["expansion"].is_null()).await;
    let e = &s["expansion"];
    assert_eq!(e["task"], id);
    assert_eq!(e["candidates"].as_array().unwrap().len(), 3);
    assert!(e["path"].as_array().unwrap().len() >= 2);
    assert!(e["path_length"].as_f64().unwrap() > 5.0, "{e}");

    let done = wait_for(addr, WAIT, "the task to finish", |s| {
        task(s, id).is_some_and(|t| t["state"] != "running" && t["state"] != "queued")
    })
    .await;
    let t = task(&done, id).unwrap();
    assert_eq!(t["state"], "done", "{t}");
    let actual = t["actual"].as_f64().unwrap();
    // Start to C through the door is about 9 m: more than 9 s at 0.75 m/s, far less than 10 min.
    assert!(actual > 9.0 && actual < 600.0, "{t}");
    assert!(t["approaches"].as_u64().unwrap() >= 3, "{t}");
    let truth = &done["truth"];
    let dist = ((truth["x"].as_f64().unwrap() - 9.0).powi(2)
        + (truth["y"].as_f64().unwrap() - 2.0).powi(2))
    .sqrt();
    assert!(dist < 0.6, "the robot stands {dist} m from C");
    assert!(!done["approaches"].as_array().unwrap().is_empty());

    let plan = get(addr, "/api/plan").await.json();
    assert_eq!(plan["plan"]["state"], "finished", "{plan}");
    assert!(
        plan["plan"]["nodes"][0]["task"]
            .as_str()
            .unwrap()
            .starts_with("MDPgoto")
    );
    let text = get(addr, "/api/plan.txt").await;
    assert_eq!(text.status, 200);
    assert!(text.text().contains("ApproachPoint"), "{}", text.text());
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_a_clear_4xx_and_the_robot_keeps_its_task() {
    let mut o = floor_options();
    o.limits.max_queue = 3;
    let server = serve(o).await;
    let addr = server.addr();
    let r = post(addr, "/api/command", r#"{"cmd": "add_goal", "goal": "C"}"#).await;
    assert_eq!(r.status, 201, "{}", r.text());
    let id = r.json()["task"]["id"].as_u64().unwrap();
    wait_for(addr, WAIT, "the task to start", |s| {
        task(s, id).is_some_and(|t| t["state"] == "running")
    })
    .await;

    let json = [("Content-Type", "application/json")];
    let cases: Vec<Case> = vec![
        (
            "POST",
            "/api/command",
            b"{\"cmd\": \"pause\"".to_vec(),
            &json,
            400,
            "bad_json",
            "EOF",
        ),
        (
            "POST",
            "/api/command",
            b"not json at all".to_vec(),
            &json,
            400,
            "bad_json",
            "line 1",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "self_destruct"}"#.to_vec(),
            &json,
            400,
            "unknown_command",
            "unknown command `self_destruct`",
        ),
        (
            "POST",
            "/api/command",
            br#"{"x": 1}"#.to_vec(),
            &json,
            400,
            "unknown_command",
            "missing field `cmd`",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "add_task", "x": "left", "y": 2}"#.to_vec(),
            &json,
            400,
            "bad_field",
            "invalid type",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "add_task", "x": 1, "y": 2, "speed": 9}"#.to_vec(),
            &json,
            400,
            "bad_field",
            "unknown field `speed`",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "add_task", "x": 50, "y": 2}"#.to_vec(),
            &json,
            422,
            "bad_goal",
            "off the map",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "add_task", "x": 6.0, "y": 1.0}"#.to_vec(),
            &json,
            422,
            "bad_goal",
            "occupied",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "add_task", "x": 1.5, "y": 0.35}"#.to_vec(),
            &json,
            422,
            "bad_goal",
            "from an obstacle",
        ),
        (
            "POST",
            "/api/tasks",
            br#"{"goal": "P"}"#.to_vec(),
            &json,
            422,
            "bad_goal",
            "cannot be reached",
        ),
        (
            "POST",
            "/api/tasks",
            br#"{"goal": "Z"}"#.to_vec(),
            &json,
            404,
            "unknown_goal",
            "A, B, C, P",
        ),
        (
            "POST",
            "/api/tasks",
            br#"{"x": 1, "goal": "B"}"#.to_vec(),
            &json,
            400,
            "bad_field",
            "either",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "cancel", "id": 999}"#.to_vec(),
            &json,
            404,
            "unknown_task",
            "999",
        ),
        (
            "DELETE",
            "/api/tasks/abc",
            Vec::new(),
            &[],
            400,
            "bad_field",
            "not a number",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "speed", "factor": 1000}"#.to_vec(),
            &json,
            400,
            "bad_field",
            "between 0.1 and 50",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "policy", "name": "fastest"}"#.to_vec(),
            &json,
            422,
            "bad_policy",
            "unknown expansion policy",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "policy", "name": "proj"}"#.to_vec(),
            &json,
            422,
            "bad_policy",
            "--model",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "pause"}"#.to_vec(),
            &[("Content-Type", "text/plain")],
            415,
            "not_json",
            "application/json",
        ),
        (
            "POST",
            "/api/command",
            br#"{"cmd": "pause"}"#.to_vec(),
            &[
                ("Content-Type", "application/json"),
                ("Origin", "http://evil.example"),
            ],
            403,
            "forbidden",
            "evil.example",
        ),
        (
            "POST",
            "/api/command",
            format!(
                r#"{{"cmd": "add_task", "x": 1, "y": 2, "name": "{}"}}"#,
                "n".repeat(100)
            )
            .into_bytes(),
            &json,
            400,
            "bad_field",
            "longer than 64",
        ),
        (
            "POST",
            "/api/command",
            vec![b' '; 2 * 1024 * 1024],
            &json,
            413,
            "too_large",
            "16384 bytes",
        ),
    ];
    for (method, path, body, headers, status, code, needle) in cases {
        let r = http(addr, method, path, headers, &body).await;
        let shown = String::from_utf8_lossy(&body[..body.len().min(60)]).into_owned();
        assert_eq!(r.status, status, "{method} {path} {shown}: {}", r.text());
        assert_eq!(r.code(), code, "{method} {path} {shown}: {}", r.text());
        assert!(
            r.message().contains(needle),
            "{method} {path} {shown}: `{}` lacks `{needle}`",
            r.message()
        );
    }
    // The queue has a bound.
    for _ in 0..3 {
        assert_eq!(
            post(addr, "/api/tasks", r#"{"goal": "B"}"#).await.status,
            201
        );
    }
    let r = post(addr, "/api/tasks", r#"{"goal": "B"}"#).await;
    assert_eq!((r.status, r.code().as_str()), (409, "queue_full"));

    // Through all of it the first task kept running, and the server still answers.
    let s = state(addr).await;
    assert_eq!(task(&s, id).unwrap()["state"], "running", "{s}");
    assert_eq!(s["tasks"][0]["id"], id);
    assert_eq!(s["paused"], false);
    assert_eq!(s["policy"], "DEFAULT");
    assert_eq!(s["tasks"].as_array().unwrap().len(), 4);
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_pause_speed_and_policy_change_what_the_robot_does() {
    let server = serve(floor_options()).await;
    let addr = server.addr();
    let a = post(addr, "/api/tasks", r#"{"goal": "C"}"#).await.json()["task"]["id"]
        .as_u64()
        .unwrap();
    let b = post(
        addr,
        "/api/tasks",
        r#"{"x": 4.5, "y": 6.0, "name": "left room"}"#,
    )
    .await
    .json()["task"]["id"]
        .as_u64()
        .unwrap();
    wait_for(addr, WAIT, "task a to run", |s| {
        task(s, a).is_some_and(|t| t["state"] == "running")
    })
    .await;

    // Cancel the queued one: it is gone before it ran.
    let r = http(addr, "DELETE", &format!("/api/tasks/{b}"), &[], b"").await;
    assert_eq!(r.status, 200, "{}", r.text());
    let s = state(addr).await;
    assert_eq!(task(&s, b).unwrap()["state"], "cancelled");
    assert!(task(&s, b).unwrap()["started"].is_null());

    // Pause: robot time stands still.
    assert_eq!(
        post(addr, "/api/command", r#"{"cmd":"pause"}"#)
            .await
            .status,
        200
    );
    let t0 = state(addr).await["time"].as_f64().unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    let s = state(addr).await;
    assert_eq!(s["paused"], true);
    assert_eq!(s["time"].as_f64().unwrap(), t0);
    assert_eq!(
        post(addr, "/api/command", r#"{"cmd":"speed","factor":2}"#)
            .await
            .json()["speed"],
        2.0
    );
    assert_eq!(
        post(addr, "/api/command", r#"{"cmd":"resume"}"#)
            .await
            .status,
        200
    );
    wait_for(addr, WAIT, "time to move on", |s| {
        s["time"].as_f64().unwrap() > t0 + 1.0
    })
    .await;

    let r = post(addr, "/api/command", r#"{"cmd":"policy","name":"random"}"#).await;
    assert_eq!(r.json()["policy"], "RANDOM", "{}", r.text());
    wait_for(addr, WAIT, "the policy to show", |s| {
        s["policy"] == "RANDOM"
    })
    .await;

    // Cancel the running task: it ends as cancelled and the robot stops.
    let r = post(
        addr,
        "/api/command",
        &format!(r#"{{"cmd":"cancel","id":{a}}}"#),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let s = wait_for(addr, WAIT, "the robot to stand", |s| {
        s["velocity"]["v"].as_f64().unwrap().abs() < 0.02
    })
    .await;
    assert_eq!(task(&s, a).unwrap()["state"], "cancelled");
    assert!(s["tasks"].as_array().unwrap().is_empty());
    let again = post(
        addr,
        "/api/command",
        &format!(r#"{{"cmd":"cancel","id":{a}}}"#),
    )
    .await;
    assert_eq!(again.status, 404);
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn several_viewers_watch_one_robot_and_any_can_command() {
    let mut o = floor_options();
    o.speed = 10.0;
    o.limits.max_viewers = 4;
    let server = serve(o).await;
    let addr = server.addr();
    let mut viewers = Vec::new();
    for _ in 0..4 {
        let mut ws = socket(addr).await;
        assert_eq!(
            next_json(&mut ws, Duration::from_secs(5)).await["type"],
            "hello"
        );
        viewers.push(ws);
    }
    // A fifth is refused with a reason.
    match tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => {
            assert_eq!(r.status(), 503);
            let body: serde_json::Value =
                serde_json::from_slice(r.body().as_deref().unwrap()).unwrap();
            assert_eq!(body["error"]["code"], "too_many_viewers");
        }
        other => panic!("a fifth viewer was not refused: {:?}", other.map(|_| ())),
    }
    // A plain GET of the socket endpoint says what it is.
    let r = get(addr, "/ws").await;
    assert_eq!(r.status, 400);
    assert!(r.message().contains("WebSocket"), "{}", r.text());

    // Viewer 0 adds a task over the socket; every viewer sees it in the queue.
    send_text(
        &mut viewers[0],
        r#"{"req": 7, "cmd": "add_goal", "goal": "B"}"#,
    )
    .await;
    let reply = next_of(&mut viewers[0], "reply", Duration::from_secs(10)).await;
    assert_eq!(reply["req"], 7);
    assert_eq!(reply["cmd"], "add_goal");
    let id = reply["ok"]["task"]["id"].as_u64().unwrap();
    for ws in viewers.iter_mut() {
        let t0 = std::time::Instant::now();
        loop {
            let s = next_of(ws, "state", Duration::from_secs(10)).await;
            if task(&s, id).is_some() {
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "a viewer never saw task {id}"
            );
        }
    }
    // Bad socket messages get error messages; the socket stays open.
    let bad: [(&str, &str); 4] = [
        ("{\"cmd\": ", "bad_json"),
        (
            r#"{"req": 8, "cmd": "warp", "to": [1, 2]}"#,
            "unknown_command",
        ),
        (
            r#"{"req": 9, "cmd": "add_task", "x": -3, "y": 1}"#,
            "bad_goal",
        ),
        (r#"{"req": "ten", "cmd": "pause"}"#, "bad_field"),
    ];
    for (text, code) in bad {
        send_text(&mut viewers[1], text).await;
        let e = next_of(&mut viewers[1], "error", Duration::from_secs(10)).await;
        assert_eq!(e["code"], code, "{text}: {e}");
        assert!(e["status"].as_u64().unwrap() >= 400);
        assert!(!e["message"].as_str().unwrap().is_empty());
    }
    let big = format!(
        r#"{{"cmd": "add_task", "x": 1, "y": 1, "name": "{}"}}"#,
        "x".repeat(20_000)
    );
    send_text(&mut viewers[1], &big).await;
    assert_eq!(
        next_of(&mut viewers[1], "error", Duration::from_secs(10)).await["code"],
        "too_large"
    );
    viewers[1]
        .send(tokio_tungstenite::tungstenite::Message::Binary(
            vec![1u8, 2, 3].into(),
        ))
        .await
        .unwrap();
    assert_eq!(
        next_of(&mut viewers[1], "error", Duration::from_secs(10)).await["code"],
        "bad_json"
    );

    // The stream runs at the publish rate (20 Hz; at least 10 Hz) to every viewer, with plans.
    let mut got_plan = false;
    let t0 = std::time::Instant::now();
    let mut states = 0;
    while t0.elapsed() < Duration::from_secs(2) {
        let m = next_json(&mut viewers[2], Duration::from_secs(5)).await;
        match m["type"].as_str() {
            Some("state") => states += 1,
            Some("plan") => got_plan |= !m["plan"].is_null(),
            _ => {}
        }
    }
    assert!(states >= 20, "only {states} states in 2 s");
    assert!(got_plan, "no plan message while a task ran");
    let s = state(addr).await;
    assert!(
        task(&s, id).is_some_and(|t| t["state"] == "running" || t["state"] == "done"),
        "{s}"
    );
    server.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn projection_shows_the_projected_sequence_and_predicted_times() {
    let mut o = floor_options();
    o.speed = 50.0;
    o.policy = "proj".into();
    o.model = Some(std::sync::Arc::new(appeal_agent::AnalyticModel::default()));
    let server = serve(o).await;
    let addr = server.addr();
    let info = get(addr, "/api/map").await.json();
    assert!(
        info["model"].as_str().unwrap().contains("analytic"),
        "{info}"
    );
    let id = post(addr, "/api/tasks", r#"{"goal": "C"}"#).await.json()["task"]["id"]
        .as_u64()
        .unwrap();
    let s = wait_for(addr, WAIT, "a projected expansion", |s| {
        !s["expansion"]["projection"].is_null()
    })
    .await;
    assert_eq!(s["policy"], "PROJ");
    let p = &s["expansion"]["projection"];
    let total = p["predicted_total"].as_f64().unwrap();
    assert!(
        total > 0.0 && total <= p["predicted_default"].as_f64().unwrap() + 1e-9,
        "{p}"
    );
    let steps = p["step_predictions"].as_array().unwrap();
    let waypoints = p["waypoints"].as_array().unwrap();
    assert!(!steps.is_empty() && steps.len() == waypoints.len(), "{p}");
    let sum: f64 = steps.iter().map(|v| v.as_f64().unwrap()).sum();
    assert!(
        (sum - total).abs() < 0.01 * total.max(1.0),
        "steps {sum} vs total {total}"
    );
    // The first step of the sequence is the candidate expanded.
    assert_eq!(p["sequence"][0], s["expansion"]["chosen"]);
    let t = task(&s, id).unwrap();
    assert!(t["predicted_at_start"].as_f64().unwrap() > 0.0, "{t}");
    assert!(t["predicted_now"].as_f64().unwrap() > 0.0, "{t}");
    let done = wait_for(addr, WAIT, "the task to end", |s| {
        task(s, id).is_some_and(|t| t["state"] == "done")
    })
    .await;
    let a = &done["approaches"][0];
    assert!(a["predicted"].as_f64().unwrap() > 0.0, "{a}");
    server.shutdown().await.unwrap();
}

/// A real SLAM map (ROS map_server files from the shared data): served in its own frame, its
/// origin off zero, goals checked against its walls.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_real_slam_map_is_served_in_its_own_frame() {
    let Some(yaml) = appeal_testkit::shared_data("maps/yujin_rnd_office/yujin_rnd_hokuyo.yaml")
    else {
        return;
    };
    use appeal_map::distance::{DistanceField, Obstacles};
    let map = appeal_map::load_map(&yaml).unwrap();
    let grid = map.grid;
    let field = DistanceField::from_grid(&grid, Obstacles::OccupiedOrUnknown);
    // Start in the most open place of the map; the test goal half a metre from it.
    let best = (0..grid.geometry().len())
        .map(|i| grid.geometry().cell(i))
        .max_by(|a, b| field.metres(*a).total_cmp(&field.metres(*b)))
        .unwrap();
    let start = grid.to_world(best);
    assert!(field.metres(best) > 1.0);
    let wall = (0..grid.geometry().len())
        .map(|i| grid.geometry().cell(i))
        .find(|c| grid.get(*c) == appeal_map::Occupancy::Occupied)
        .map(|c| grid.to_world(c))
        .unwrap();
    let (w, h) = (grid.width(), grid.height());
    let mut o = appeal_web::ServeOptions::new(
        grid,
        Vec::new(),
        appeal_core::Pose2::new(start.x, start.y, 0.0),
    );
    o.map_name = "yujin_rnd_hokuyo.yaml".into();
    let server = serve(o).await;
    let addr = server.addr();
    let info = get(addr, "/api/map").await.json();
    assert_eq!(
        (
            info["width"].as_u64().unwrap(),
            info["height"].as_u64().unwrap()
        ),
        (w as u64, h as u64)
    );
    assert!(
        (info["origin"]["x"].as_f64().unwrap() + 3.6).abs() < 1e-6,
        "{}",
        info["origin"]
    );
    assert!(
        (info["origin"]["y"].as_f64().unwrap() + 3.2).abs() < 1e-6,
        "{}",
        info["origin"]
    );
    let png = get(addr, "/segmentation.png").await;
    let pw = u32::from_be_bytes(png.body[16..20].try_into().unwrap());
    assert_eq!(pw as usize, w);
    let r = post(
        addr,
        "/api/tasks",
        &format!(r#"{{"x": {}, "y": {}}}"#, wall.x, wall.y),
    )
    .await;
    assert_eq!(
        (r.status, r.code().as_str()),
        (422, "bad_goal"),
        "{}",
        r.text()
    );
    let r = post(
        addr,
        "/api/tasks",
        &format!(r#"{{"x": {}, "y": {}}}"#, start.x + 0.5, start.y),
    )
    .await;
    assert_eq!(r.status, 201, "{}", r.text());
    let r = post(addr, "/api/tasks", r#"{"goal": "g0"}"#).await;
    assert_eq!(r.status, 404);
    assert!(r.message().contains("--goals"), "{}", r.message());
    server.shutdown().await.unwrap();
}

/// A learned cost model with calibrated intervals: time ≈ PathLength / 0.5 m/s plus skewed
/// noise, on synthetic features (a fixed LCG), calibrated on fresh rows grouped in tasks of 4.
fn learned_model_with_intervals() -> std::sync::Arc<dyn appeal_agent::CostModel> {
    let mut state = 7u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut names: Vec<String> = appeal_agent::FEATURE_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    names.push(appeal_agent::cost_model::EXPANSION_INPUT.into());
    let mut make = |n: usize| {
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|_| {
                let mut r: Vec<f64> = (0..names.len()).map(|_| uniform()).collect();
                r[0] = 5.0 * uniform();
                r
            })
            .collect();
        let y: Vec<f64> = rows
            .iter()
            .map(|r| r[0] / 0.5 + 0.5 * -uniform().ln())
            .collect();
        appeal_learn::Dataset::new(names.clone(), "Duration", rows, y).unwrap()
    };
    let (train, calib) = (make(400), make(400));
    let tree = appeal_learn::ModelTree::params().fit(&train).unwrap();
    let tasks: Vec<f64> = (0..calib.len()).map(|i| (i / 4) as f64).collect();
    let iv = tree.calibrate(&calib, Some(&tasks), "calib").unwrap();
    let tree = tree.with_intervals(Some(iv));
    std::sync::Arc::new(appeal_agent::LearnedModel::from_tree(tree, "synthetic").unwrap())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reorder_puts_the_queue_in_projected_order_with_intervals() {
    // Without a model there is nothing to project with: a clear refusal.
    let mut o = floor_options();
    o.paused = true;
    let server = serve(o).await;
    let r = post(server.addr(), "/api/command", r#"{"cmd": "reorder"}"#).await;
    assert!(
        r.status >= 400 && r.message().contains("--model"),
        "{}",
        r.text()
    );
    server.shutdown().await.unwrap();

    let mut o = floor_options();
    o.paused = true; // nothing starts: every task stays queued, the order is the projection's
    o.model = Some(learned_model_with_intervals());
    let server = serve(o).await;
    let addr = server.addr();
    // Far, near, middle: C through the door, a point beside the start, B in the left room.
    let mut ids = Vec::new();
    for body in [
        r#"{"goal": "C"}"#,
        r#"{"x": 2.5, "y": 2.0, "name": "near"}"#,
        r#"{"goal": "B"}"#,
    ] {
        ids.push(
            post(addr, "/api/tasks", body).await.json()["task"]["id"]
                .as_u64()
                .unwrap(),
        );
    }
    let r = post(addr, "/api/command", r#"{"cmd": "reorder"}"#).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let order: Vec<u64> = r.json()["order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, ids);
    // The near point first, C (beyond the door) not before B.
    assert_eq!(order[0], ids[1], "{order:?}");
    let s = state(addr).await;
    let queued: Vec<u64> = s["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["id"].as_u64().unwrap())
        .collect();
    assert_eq!(queued, order, "{s}");
    for id in &order {
        let t = task(&s, *id).unwrap();
        let p = t["projected"].as_f64().unwrap();
        let iv = t["projected_interval"].as_array().unwrap();
        let (lo, hi) = (iv[0].as_f64().unwrap(), iv[1].as_f64().unwrap());
        assert!(p > 0.0 && lo <= p && p <= hi, "{t}");
    }
    // Again: already in the best order, so the same order.
    let again = post(addr, "/api/command", r#"{"cmd": "reorder"}"#)
        .await
        .json();
    assert_eq!(again["order"], serde_json::json!(order));
    server.shutdown().await.unwrap();
}

/// A learner for the seam: DEFAULT decides, the first save fails, the later ones count.
#[derive(Default)]
struct FakeLearning {
    asked: std::sync::Mutex<Vec<String>>,
    saves: std::sync::atomic::AtomicUsize,
}

impl appeal_web::Learning for FakeLearning {
    fn policy(
        &self,
        spec: appeal_agent::PolicySpec,
        ctx: &appeal_web::PolicyContext<'_>,
    ) -> Result<Box<dyn appeal_agent::ExpansionPolicy>, String> {
        self.asked.lock().unwrap().push(spec.to_string());
        appeal_web::make_policy("default", ctx)
    }
    fn task_ended(&self) -> Result<(), String> {
        match self.saves.fetch_add(1, std::sync::atomic::Ordering::SeqCst) {
            0 => Err("cannot append to data.csv: disk full".into()),
            _ => Ok(()),
        }
    }
    fn status(&self) -> String {
        let saves = self.saves.load(std::sync::atomic::Ordering::SeqCst);
        format!("learning online: {saves} saves")
    }
}

/// With a [`appeal_web::Learning`] every policy comes from it (projecting ones need no
/// --model; unknown names are refused as without it), it is told when each task ended and
/// when the robot stops, its status is in the state message, and a failed save is shown while
/// the robot goes on with its next task.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_learning_robot_gets_its_policies_from_the_learner_and_saves_after_every_task() {
    let learning = std::sync::Arc::new(FakeLearning::default());
    let mut o = floor_options();
    o.speed = 50.0;
    o.policy = "proj".into();
    o.learning = Some(learning.clone());
    let server = serve(o).await;
    let addr = server.addr();
    let s = state(addr).await;
    assert_eq!(s["learning"], "learning online: 0 saves", "{s}");
    assert!(s["learning_error"].is_null(), "{s}");
    let r = post(
        addr,
        "/api/command",
        r#"{"cmd": "policy", "name": "proj:1"}"#,
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let r = post(
        addr,
        "/api/command",
        r#"{"cmd": "policy", "name": "fastest"}"#,
    )
    .await;
    assert_eq!(r.status, 422, "{}", r.text());
    assert!(
        r.message().contains("unknown expansion policy"),
        "{}",
        r.text()
    );
    assert_eq!(*learning.asked.lock().unwrap(), ["PROJ", "PROJ(1)"]);

    let first = post(addr, "/api/tasks", r#"{"goal": "B"}"#).await.json()["task"]["id"]
        .as_u64()
        .unwrap();
    let failed = wait_for(addr, WAIT, "the first save to fail", |s| {
        !s["learning_error"].is_null()
    })
    .await;
    assert_eq!(task(&failed, first).unwrap()["state"], "done", "{failed}");
    assert!(
        failed["learning_error"]
            .as_str()
            .unwrap()
            .contains("disk full"),
        "{failed}"
    );
    assert!(failed["fault"].is_null(), "the robot goes on: {failed}");
    let second = post(addr, "/api/tasks", r#"{"goal": "A"}"#).await.json()["task"]["id"]
        .as_u64()
        .unwrap();
    let saved = wait_for(addr, WAIT, "the second task and its save", |s| {
        task(s, second).is_some_and(|t| t["state"] == "done") && s["learning_error"].is_null()
    })
    .await;
    assert_eq!(saved["learning"], "learning online: 2 saves", "{saved}");
    server.stop_robot().await.unwrap();
    assert_eq!(learning.saves.load(std::sync::atomic::Ordering::SeqCst), 3);
    server.shutdown().await.unwrap();
}
