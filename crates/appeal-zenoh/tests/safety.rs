//! Whatever goes wrong, the robot is told to stop and nothing hangs: the server's watchdog, the
//! zero twist on drop and on interrupt, a robot that is not there or goes away, bad messages.

mod common;

use appeal_core::{Robot, Twist};
use appeal_map::OccupancyGrid;
use appeal_sim::{SimConfig, SimRobot};
use appeal_zenoh::server::ServerEvent;
use appeal_zenoh::wire::{self, cmd_vel_bytes};
use appeal_zenoh::{Keys, Pace, RobotError, RobotOptions, ServerOptions, ServerReport, Topic};
use appeal_zenoh::{ZenohRobot, serve};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use zenoh::Wait;

type Events = Arc<Mutex<Vec<(Instant, ServerEvent, Twist)>>>;

struct Server {
    stop: Arc<AtomicBool>,
    events: Events,
    handle: JoinHandle<ServerReport>,
}

impl Server {
    fn stop(self) -> (ServerReport, Vec<(Instant, ServerEvent, Twist)>) {
        self.stop.store(true, Ordering::SeqCst);
        let report = self.handle.join().unwrap();
        let events = self.events.lock().unwrap().clone();
        (report, events)
    }
}

fn sim() -> SimRobot {
    let text = "resolution 0.5\n##########\n#........#\n#........#\n#........#\n##########";
    let grid: OccupancyGrid = appeal_map::parse_ascii_map(text, "box").unwrap().grid;
    SimRobot::builder(&grid, &SimConfig::noiseless())
        .start(appeal_core::Pose2::new(2.5, 1.5, 0.0))
        .build()
        .unwrap()
}

/// A real-time server on `port`; events are recorded with the robot's set point after each.
fn real_time_server(port: u16) -> Server {
    let stop = Arc::new(AtomicBool::new(false));
    let events: Events = Arc::default();
    let session = common::listener(port);
    let handle = {
        let (stop, events) = (Arc::clone(&stop), Arc::clone(&events));
        std::thread::spawn(move || {
            let mut robot = sim();
            let options = ServerOptions {
                pace: Pace::RealTime { speed: 1.0 },
                period: Duration::from_millis(20),
                ..ServerOptions::default()
            };
            let keys = Keys::default();
            serve(
                &session,
                &keys,
                &mut robot,
                None,
                &options,
                &stop,
                |r, e| {
                    if !matches!(e, ServerEvent::Published(_)) {
                        events
                            .lock()
                            .unwrap()
                            .push((Instant::now(), e.clone(), r.set_point()));
                    }
                },
            )
            .unwrap()
        })
    };
    Server {
        stop,
        events,
        handle,
    }
}

fn options() -> RobotOptions {
    RobotOptions {
        connect_timeout: Duration::from_secs(5),
        timeout: Duration::from_millis(500),
        ..RobotOptions::default()
    }
}

#[test]
fn the_watchdog_stops_a_robot_whose_controller_died() {
    let port = common::free_port();
    let server = real_time_server(port);
    // A controller that is killed: it sends cmd_vel, then its session just goes.
    let session = common::connector(port);
    let drive = Twist::new(0.3, 0.0);
    let mut last = Instant::now();
    let ok = common::eventually(Duration::from_secs(5), || {
        session
            .put("cmd_vel", cmd_vel_bytes(drive).unwrap())
            .wait()
            .unwrap();
        last = Instant::now();
        std::thread::sleep(Duration::from_millis(50));
        server
            .events
            .lock()
            .unwrap()
            .iter()
            .any(|e| e.1 == ServerEvent::Command(drive))
    });
    assert!(ok, "the server never got cmd_vel");
    for _ in 0..4 {
        session
            .put("cmd_vel", cmd_vel_bytes(drive).unwrap())
            .wait()
            .unwrap();
        last = Instant::now();
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(session);
    std::thread::sleep(Duration::from_millis(900));
    let (report, events) = server.stop();
    let stop = events
        .iter()
        .find(|e| e.1 == ServerEvent::Watchdog)
        .expect("watchdog fired");
    let after = stop.0.duration_since(last);
    assert!(
        after >= Duration::from_millis(450),
        "watchdog after {after:?}, too early"
    );
    assert!(
        after <= Duration::from_millis(650),
        "watchdog after {after:?}, too late"
    );
    assert_eq!(stop.2, Twist::STOP, "the set point after the watchdog");
    assert_eq!(report.watchdog_stops, 1);
}

#[test]
fn dropping_the_robot_publishes_a_zero_twist() {
    let port = common::free_port();
    let server = real_time_server(port);
    let mut robot =
        ZenohRobot::connect(common::connector(port), Keys::default(), options()).unwrap();
    robot.observe().unwrap();
    let drive = Twist::new(0.2, 0.1);
    robot.command(drive).unwrap();
    robot.advance(Duration::from_millis(100)).unwrap();
    assert!(robot.uses_clock());
    let dropped = Instant::now();
    drop(robot);
    assert!(common::eventually(Duration::from_secs(2), || {
        server
            .events
            .lock()
            .unwrap()
            .iter()
            .any(|e| e.1 == ServerEvent::Command(Twist::STOP))
    }));
    let (_, events) = server.stop();
    let cmds: Vec<_> = events
        .iter()
        .filter(|e| matches!(e.1, ServerEvent::Command(_)))
        .collect();
    assert_eq!(
        cmds.first().map(|e| e.1.clone()),
        Some(ServerEvent::Command(drive))
    );
    let zero = cmds
        .iter()
        .find(|e| e.1 == ServerEvent::Command(Twist::STOP))
        .unwrap();
    assert!(zero.0.duration_since(dropped) < Duration::from_millis(300));
    assert_eq!(zero.2, Twist::STOP);
}

#[test]
fn an_interrupt_stops_the_robot_and_ends_the_loop() {
    let port = common::free_port();
    let server = real_time_server(port);
    let flag = Arc::new(AtomicBool::new(false));
    let mut robot = ZenohRobot::connect(common::connector(port), Keys::default(), options())
        .unwrap()
        .with_interrupt(Arc::clone(&flag));
    robot.observe().unwrap();
    robot.command(Twist::new(0.3, 0.0)).unwrap();
    let setter = {
        let flag = Arc::clone(&flag);
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(150));
            flag.store(true, Ordering::SeqCst);
        })
    };
    let t = Instant::now();
    let err = robot.advance(Duration::from_secs(30)).unwrap_err();
    assert!(matches!(err, RobotError::Interrupted), "{err}");
    assert!(
        t.elapsed() < Duration::from_secs(1),
        "advance saw the flag late"
    );
    setter.join().unwrap();
    assert!(common::eventually(Duration::from_secs(2), || {
        server
            .events
            .lock()
            .unwrap()
            .iter()
            .any(|e| e.1 == ServerEvent::Command(Twist::STOP))
    }));
    drop(robot);
    server.stop();
}

#[test]
fn a_robot_that_goes_away_is_reported_gone_within_the_timeout() {
    let port = common::free_port();
    let server = real_time_server(port);
    let mut robot =
        ZenohRobot::connect(common::connector(port), Keys::default(), options()).unwrap();
    robot.observe().unwrap();
    server.stop();
    let t = Instant::now();
    let err = (|| -> Result<(), RobotError> {
        loop {
            robot.command(Twist::new(0.1, 0.0))?;
            robot.advance(Duration::from_millis(100))?;
            robot.observe()?;
        }
    })()
    .unwrap_err();
    assert!(matches!(err, RobotError::Gone { .. }), "{err}");
    assert!(err.to_string().contains("gone"), "{err}");
    assert!(
        t.elapsed() < Duration::from_millis(1500),
        "took {:?}",
        t.elapsed()
    );
}

#[test]
fn no_robot_is_a_clear_error_not_a_hang() {
    let port = common::free_port();
    let opts = RobotOptions {
        connect_timeout: Duration::from_millis(800),
        ..options()
    };
    let mut robot =
        ZenohRobot::connect(common::connector(port), Keys::new("nobody").unwrap(), opts).unwrap();
    let t = Instant::now();
    let err = robot.observe().unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(2));
    match &err {
        RobotError::NoData { missing, .. } => assert!(missing.contains("nobody/scan"), "{err}"),
        other => panic!("{other}"),
    }
}

#[test]
fn bad_cmd_vel_never_reaches_the_motors() {
    let port = common::free_port();
    let server = real_time_server(port);
    let session = common::connector(port);
    let nan = wire::encode(&appeal_ros::convert::twist_msg(Twist::new(f64::NAN, 0.0))).unwrap();
    assert!(common::eventually(Duration::from_secs(5), || {
        session
            .put("cmd_vel", vec![0u8, 1, 0, 0, 9])
            .wait()
            .unwrap();
        session.put("cmd_vel", nan.clone()).wait().unwrap();
        std::thread::sleep(Duration::from_millis(30));
        server
            .events
            .lock()
            .unwrap()
            .iter()
            .filter(|e| matches!(e.1, ServerEvent::Rejected(_)))
            .count()
            >= 2
    }));
    let (report, events) = server.stop();
    assert!(report.rejected >= 2);
    assert_eq!(report.commands, 0);
    assert!(events.iter().all(|e| e.2 == Twist::STOP));
}

/// A fake robot on raw zenoh: publishes `state` every 20 ms until dropped.
struct Fake {
    state: Arc<Mutex<wire::StateBytes>>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl Drop for Fake {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            h.join().unwrap();
        }
    }
}

fn fake_robot(port: u16, first: wire::StateBytes) -> (Fake, ZenohRobot) {
    let session = common::listener(port);
    let state = Arc::new(Mutex::new(first));
    let stop = Arc::new(AtomicBool::new(false));
    let handle = {
        let (state, stop) = (Arc::clone(&state), Arc::clone(&stop));
        std::thread::spawn(move || {
            while !stop.load(Ordering::SeqCst) {
                let b = state.lock().unwrap().clone();
                session.put(Topic::Clock.name(), b.clock).wait().unwrap();
                session.put(Topic::Scan.name(), b.scan).wait().unwrap();
                session.put(Topic::Odom.name(), b.odom).wait().unwrap();
                std::thread::sleep(Duration::from_millis(20));
            }
        })
    };
    let robot = ZenohRobot::connect(common::connector(port), Keys::default(), options()).unwrap();
    let fake = Fake {
        state,
        stop,
        handle: Some(handle),
    };
    (fake, robot)
}

fn good_state(t: Duration) -> wire::StateBytes {
    let mut r = sim();
    let mut obs = r.observe().unwrap();
    obs.stamp = t;
    wire::state_bytes(&obs).unwrap()
}

#[test]
fn a_malformed_scan_is_a_typed_error() {
    let port = common::free_port();
    let (fake, mut robot) = fake_robot(port, good_state(Duration::from_secs(1)));
    robot.observe().unwrap();
    fake.state.lock().unwrap().scan = vec![0u8, 1, 0, 0, 1];
    std::thread::sleep(Duration::from_millis(100));
    match robot.observe() {
        Err(RobotError::Malformed { topic: "scan", .. }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_clock_that_jumps_back_is_a_typed_error() {
    let port = common::free_port();
    let (fake, mut robot) = fake_robot(port, good_state(Duration::from_secs(5)));
    robot.observe().unwrap();
    *fake.state.lock().unwrap() = good_state(Duration::from_secs(4));
    let err = robot.advance(Duration::from_millis(100)).unwrap_err();
    assert!(matches!(err, RobotError::ClockBack { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("jumped back from 5.000 s to 4.000 s"),
        "{err}"
    );
}

#[test]
fn stale_odometry_is_a_typed_error() {
    let port = common::free_port();
    let (fake, mut robot) = fake_robot(port, good_state(Duration::from_secs(5)));
    robot.observe().unwrap();
    // The clock runs on, odometry is stuck at 5 s.
    let mut next = good_state(Duration::from_secs(6));
    next.odom = good_state(Duration::from_secs(5)).odom;
    *fake.state.lock().unwrap() = next;
    std::thread::sleep(Duration::from_millis(100));
    let t = Instant::now();
    let err = robot.observe().unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(2));
    assert!(
        matches!(err, RobotError::Stale { topic: "odom", .. }),
        "{err}"
    );
}
