//! Interop with code appeal did not write: eclipse-zenoh (Python) and rosbags (an independent
//! ROS 2 CDR implementation) read every message the robot server publishes, re-encode each to
//! the same bytes, and send cmd_vel and goal_pose that appeal obeys, byte for byte.
//!
//! Needs `APPEAL_PYTHON` (an interpreter with `scripts/interop/requirements.txt` installed).
//! Without it the test says so and passes, unless `APPEAL_REQUIRE_INTEROP=1` (CI), where it fails.

mod common;

use appeal_core::{Robot, Twist};
use appeal_ros::builtin_interfaces::Time;
use appeal_ros::convert::{header, pose_msg, twist_msg};
use appeal_ros::geometry_msgs::PoseStamped;
use appeal_sim::{SimConfig, SimRobot};
use appeal_zenoh::server::ServerEvent;
use appeal_zenoh::{Keys, Pace, RobotOptions, ServerOptions, ZenohRobot, serve};
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// A key and its payload.
type Sample = (String, Vec<u8>);

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn ros_tooling_reads_what_appeal_publishes_and_appeal_obeys_its_commands() {
    let Some(python) = appeal_testkit::interop_python("zenoh, rosbags.typesys") else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let script = root.join("scripts/interop/zenoh_ros_robot.py");
    let office = appeal_map::generate_office(&appeal_map::OfficeParams::default()).unwrap();
    let start = office.goals[0].position();
    let mut sim = SimRobot::builder(&office.grid, &SimConfig::default())
        .start(appeal_core::Pose2::new(start.x, start.y, 0.0))
        .build()
        .unwrap();
    let beams = sim.observe().unwrap().scan.ranges.len();
    let (width, height) = (office.grid.width(), office.grid.height());

    let port = common::free_port();
    let session = common::listener(port);
    let keys = Keys::new("bot2").unwrap();
    let raw: Arc<Mutex<Vec<Sample>>> = Arc::default();
    let _raw_sub = {
        let raw = Arc::clone(&raw);
        session
            .declare_subscriber("bot2/*")
            .callback(move |s| {
                let key = s.key_expr().as_str().to_owned();
                if key.ends_with("cmd_vel") || key.ends_with("goal_pose") {
                    raw.lock()
                        .unwrap()
                        .push((key, s.payload().to_bytes().into_owned()));
                }
            })
            .wait()
            .unwrap()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let commands: Arc<Mutex<Vec<Twist>>> = Arc::default();
    let server = {
        let (stop, commands, session, keys) = (
            Arc::clone(&stop),
            Arc::clone(&commands),
            session.clone(),
            keys.clone(),
        );
        std::thread::spawn(move || {
            let options = ServerOptions {
                pace: Pace::RealTime { speed: 1.0 },
                period: Duration::from_millis(50),
                map_every: Duration::from_millis(500),
                ..ServerOptions::default()
            };
            let grid = office.grid;
            serve(
                &session,
                &keys,
                &mut sim,
                Some(&grid),
                &options,
                &stop,
                |_, e| {
                    if let ServerEvent::Command(c) = e {
                        commands.lock().unwrap().push(*c);
                    }
                },
            )
            .unwrap()
        })
    };
    // The execution layer's side, for goal_pose (on the robot's session: zenoh peers do not
    // forward between the peers connected to them).
    let mut robot =
        ZenohRobot::connect(session.clone(), keys.clone(), RobotOptions::default()).unwrap();

    let mut child = Command::new(&python)
        .arg(&script)
        .arg(common::endpoint(port))
        .arg("bot2")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the interop script");
    let end = Instant::now() + Duration::from_secs(60);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > end {
            child.kill().unwrap();
            panic!("the interop script hung");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let result: Value = serde_json::from_str(stdout.trim()).expect("one JSON object");
    assert_eq!(result["received_all"], true, "{result:#}");
    for topic in ["scan", "odom", "clock", "tf", "map"] {
        let t = &result["topics"][topic];
        assert_eq!(t["bytes_equal"], true, "{topic}: {t}");
    }
    let v = |topic: &str| result["topics"][topic]["value"].clone();
    assert_eq!(v("scan")["frame_id"], "base_link");
    assert_eq!(v("scan")["n"], beams);
    assert_eq!(v("odom")["frame_id"], "odom");
    assert_eq!(v("odom")["child_frame_id"], "base_link");
    assert!((v("odom")["x"].as_f64().unwrap() - start.x).abs() < 0.5);
    assert_eq!(
        v("tf")["frames"],
        serde_json::json!([["odom", "base_link"]])
    );
    assert_eq!(v("map")["width"], width);
    assert_eq!(v("map")["height"], height);
    assert_eq!(v("map")["frame_id"], "map");

    // What rosbags encoded is exactly what appeal encodes for the same values.
    let drive = Twist::new(0.25, -0.5);
    let twist = appeal_ros::encode(&twist_msg(drive)).unwrap();
    assert_eq!(result["sent"]["cmd_vel"], hex(&twist));
    let goal = PoseStamped {
        header: header(
            Time {
                sec: 3,
                nanosec: 500,
            },
            "map",
        ),
        pose: pose_msg(appeal_core::Pose2::new(1.5, 2.25, 0.0)),
    };
    assert_eq!(
        result["sent"]["goal_pose"],
        hex(&appeal_ros::encode(&goal).unwrap())
    );
    let got = raw.lock().unwrap().clone();
    assert!(got.iter().any(|(k, b)| k == "bot2/cmd_vel" && *b == twist));

    // And appeal acted on them.
    assert!(common::eventually(Duration::from_secs(2), || commands
        .lock()
        .unwrap()
        .contains(&drive)));
    let goals = robot.take_goals();
    assert!(!goals.is_empty(), "no goal from goal_pose");
    assert!(goals.iter().all(|g| (g.x, g.y) == (1.5, 2.25)));
    drop(robot);
    stop.store(true, Ordering::SeqCst);
    let report = server.join().unwrap();
    assert_eq!(report.rejected, 0);
}
