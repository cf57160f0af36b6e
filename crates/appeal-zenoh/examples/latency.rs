//! Latency over loopback, two zenoh sessions on 127.0.0.1 in one process (one clock):
//!
//! * **cmd_vel → robot**: a raw cmd_vel put → the robot server has decoded it and set it on the
//!   simulator (its observer's `Command` event);
//! * **scan → execution layer**: a robot's `clock`, `scan`, `odom` puts → a lock-step
//!   [`ZenohRobot::advance`] returns with them decoded.
//!
//! `cargo run -p appeal-zenoh --example latency [N]` prints median and p99 of N samples each.

use appeal_core::{Observation, Pose2, Robot, Twist};
use appeal_map::parse_ascii_map;
use appeal_sim::{SimConfig, SimRobot};
use appeal_zenoh::server::ServerEvent;
use appeal_zenoh::wire::{self, cmd_vel_bytes};
use appeal_zenoh::{Keys, Pace, RobotOptions, ServerOptions, SessionOptions, ZenohRobot, serve};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

fn port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn stats(name: &str, mut v: Vec<Duration>) {
    v.sort();
    let q = |p: f64| v[((v.len() as f64 * p) as usize).min(v.len() - 1)];
    println!(
        "{name}: n={} median={:.3} ms p99={:.3} ms max={:.3} ms",
        v.len(),
        q(0.5).as_secs_f64() * 1e3,
        q(0.99).as_secs_f64() * 1e3,
        v[v.len() - 1].as_secs_f64() * 1e3
    );
}

fn sim() -> SimRobot {
    let text = "resolution 0.1\n".to_owned()
        + &"#".repeat(60)
        + "\n"
        + &("#".to_owned() + &".".repeat(58) + "#\n").repeat(40)
        + &"#".repeat(60);
    let grid = parse_ascii_map(&text, "room").unwrap().grid;
    SimRobot::builder(&grid, &SimConfig::default())
        .start(Pose2::new(3.0, 2.0, 0.0))
        .build()
        .unwrap()
}

fn cmd_vel_to_robot(n: usize) {
    let p = port();
    let ep = format!("tcp/127.0.0.1:{p}");
    let server_session = SessionOptions::listen_on(&ep).open().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let arrived: Arc<Mutex<Vec<(Twist, Instant)>>> = Arc::default();
    let server = {
        let (stop, arrived) = (Arc::clone(&stop), Arc::clone(&arrived));
        std::thread::spawn(move || {
            let mut robot = sim();
            let options = ServerOptions {
                pace: Pace::RealTime { speed: 1.0 },
                period: Duration::from_millis(50),
                ..ServerOptions::default()
            };
            serve(
                &server_session,
                &Keys::default(),
                &mut robot,
                None,
                &options,
                &stop,
                |_, e| {
                    if let ServerEvent::Command(c) = e {
                        arrived.lock().unwrap().push((*c, Instant::now()));
                    }
                },
            )
            .unwrap()
        })
    };
    let client = SessionOptions::connect_to(&ep).open().unwrap();
    let publisher = client.declare_publisher("cmd_vel").wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let mut sent = Vec::new();
    for i in 0..n {
        let cmd = Twist::new(0.001 * (i + 1) as f64, 0.0);
        let bytes = cmd_vel_bytes(cmd).unwrap();
        sent.push((cmd, Instant::now()));
        publisher.put(bytes).wait().unwrap();
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(200));
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
    let arrived = arrived.lock().unwrap().clone();
    let lat: Vec<Duration> = sent
        .iter()
        .filter_map(|(c, t)| {
            arrived
                .iter()
                .find(|(a, _)| a == c)
                .map(|(_, at)| at.duration_since(*t))
        })
        .collect();
    println!("cmd_vel received {}/{}", lat.len(), n);
    stats(
        "cmd_vel -> robot server (decoded, set on the simulator)",
        lat,
    );
}

fn scan_to_execution_layer(n: usize) {
    let p = port();
    let ep = format!("tcp/127.0.0.1:{p}");
    let robot_side = SessionOptions::listen_on(&ep).open().unwrap();
    let cmd = robot_side.declare_subscriber("cmd_vel").wait().unwrap();
    let mut sim = sim();
    let base: Observation = sim.observe().unwrap();
    let sent: Arc<Mutex<Vec<Instant>>> = Arc::default();
    let fake = {
        let sent = Arc::clone(&sent);
        std::thread::spawn(move || {
            let dt = Duration::from_millis(100);
            let put = |k: u32| {
                let mut obs = base.clone();
                obs.stamp = dt * k;
                let b = wire::state_bytes(&obs).unwrap();
                sent.lock().unwrap().push(Instant::now());
                robot_side.put("clock", b.clock).wait().unwrap();
                robot_side.put("scan", b.scan).wait().unwrap();
                robot_side.put("odom", b.odom).wait().unwrap();
            };
            // Until the first cmd_vel, repeat the first state; then one step per cmd_vel.
            loop {
                put(0);
                if cmd
                    .recv_timeout(Duration::from_millis(100))
                    .unwrap()
                    .is_some()
                {
                    break;
                }
            }
            for k in 1..=n as u32 {
                std::thread::sleep(Duration::from_millis(2));
                put(k);
                if k < n as u32 && cmd.recv_timeout(Duration::from_secs(5)).unwrap().is_none() {
                    break;
                }
            }
        })
    };
    let options = RobotOptions {
        lockstep: true,
        ..RobotOptions::default()
    };
    let mut robot = ZenohRobot::connect(
        SessionOptions::connect_to(&ep).open().unwrap(),
        Keys::default(),
        options,
    )
    .unwrap();
    robot.observe().unwrap();
    let mut lat = Vec::new();
    for _ in 0..n {
        robot.command(Twist::STOP).unwrap();
        robot.advance(Duration::from_millis(100)).unwrap();
        let back = Instant::now();
        let t0 = *sent.lock().unwrap().last().unwrap();
        lat.push(back.duration_since(t0));
        robot.observe().unwrap();
    }
    drop(robot);
    fake.join().unwrap();
    stats(
        "scan+odom+clock -> execution layer (decoded, advance returned)",
        lat,
    );
}

fn main() {
    let n = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1000);
    cmd_vel_to_robot(n);
    scan_to_execution_layer(n);
}
