//! The page steering a robot in another zenoh session: appeal-zenoh's robot server (the
//! simulator, lock-step) on one session over 127.0.0.1, the web server with a `ZenohRobot` on
//! another. A task given through the HTTP API reaches its goal; when the robot goes away, the
//! page says so.

mod common;

use appeal_core::Pose2;
use appeal_sim::{SimConfig, SimRobot};
use appeal_zenoh::{Keys, Pace, RobotOptions, ServerOptions, SessionOptions, ZenohRobot, serve};
use common::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(120);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_drives_a_robot_over_zenoh_to_its_goal() {
    let mut o = floor_options();
    o.speed = 20.0;
    let start = o.start;
    let period = Duration::from_secs_f64(o.agent.control_period);
    let ep = format!(
        "tcp/127.0.0.1:{}",
        std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port()
    );
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let (grid, stop, ep) = (o.grid.clone(), Arc::clone(&stop), ep.clone());
        std::thread::spawn(move || {
            let mut sim = SimRobot::builder(&grid, &SimConfig::default())
                .start(start)
                .seed(1)
                .build()
                .unwrap();
            let session = SessionOptions::listen_on(&ep).open().unwrap();
            let options = ServerOptions {
                pace: Pace::LockStep,
                period,
                ..ServerOptions::default()
            };
            let report = serve(
                &session,
                &Keys::default(),
                &mut sim,
                None,
                &options,
                &stop,
                |_, _| {},
            );
            (report.is_ok(), sim.true_pose())
        })
    };
    let session = SessionOptions::connect_to(&ep).open().unwrap();
    let robot = ZenohRobot::connect(
        session,
        Keys::default(),
        RobotOptions {
            lockstep: true,
            ..RobotOptions::default()
        },
    )
    .unwrap();
    let web = appeal_web::start_with_robot(o, "127.0.0.1:0".parse().unwrap(), robot)
        .await
        .expect("the server starts with the remote robot");
    let addr = web.addr();

    let r = post(addr, "/api/tasks", r#"{"goal": "C"}"#).await;
    assert_eq!(r.status, 201, "{}", r.text());
    let id = r.json()["task"]["id"].as_u64().unwrap();
    let done = wait_for(addr, WAIT, "the task to finish", |s| {
        task(s, id).is_some_and(|t| t["state"] != "running" && t["state"] != "queued")
    })
    .await;
    let t = task(&done, id).unwrap();
    assert_eq!(t["state"], "done", "{t}");
    // No ground truth from a remote robot: the page has the estimate only.
    assert!(done["truth"].is_null(), "{}", done["truth"]);
    assert!(done["people"].as_array().unwrap().is_empty());
    let e = &done["estimate"];
    let (ex, ey) = (e["x"].as_f64().unwrap(), e["y"].as_f64().unwrap());
    assert!(
        ((ex - 9.0).powi(2) + (ey - 2.0).powi(2)).sqrt() < 0.6,
        "{e}"
    );

    // The robot goes away: the next task fails on the page with the reason, and nothing hangs.
    stop.store(true, Ordering::SeqCst);
    let (served, truth) = server.join().unwrap();
    assert!(served);
    // The simulator, on the other side, is where the estimate says.
    assert!(
        truth
            .position()
            .distance(Pose2::new(ex, ey, 0.0).position())
            < 0.3
    );
    let r = post(addr, "/api/tasks", r#"{"goal": "B"}"#).await;
    assert_eq!(r.status, 201, "{}", r.text());
    let failed = wait_for(addr, Duration::from_secs(30), "the robot's failure", |s| {
        !s["fault"].is_null()
    })
    .await;
    let fault = failed["fault"].as_str().unwrap();
    assert!(fault.starts_with("the robot failed"), "{fault}");
    web.shutdown().await.unwrap();
}
