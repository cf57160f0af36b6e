//! A lock-step mission over zenoh (robot server and execution layer on two sessions over
//! 127.0.0.1) equals the in-process mission for the same seed, step for step, when the
//! in-process robot goes through the same bytes ([`RosWire`]).

mod common;

use appeal_agent::{AgentConfig, DefaultPolicy, Flow, NavigationTask, RunEnd, TaskReport, run};
use appeal_core::{Pose2, Robot, Twist};
use appeal_lab::Scenario;
use appeal_sim::SimConfig;
use appeal_zenoh::wire::RosWire;
use appeal_zenoh::{Keys, Pace, RobotOptions, ServerOptions, ZenohRobot, serve};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

type Trace = (Vec<(Duration, Twist, Pose2)>, Vec<TaskReport>, RunEnd);

const SEED: u64 = 7;

fn scenario() -> Scenario {
    Scenario::generated(3, SimConfig::default(), AgentConfig::default()).unwrap()
}

fn mission<R: Robot>(scenario: &Scenario, robot: &mut R, start: Pose2, to: usize) -> Trace
where
    R::Error: std::fmt::Debug,
{
    let policy = Box::new(DefaultPolicy::new(scenario.world.config().default_index()));
    let mut exec = scenario.executive(start, policy, SEED ^ 1).unwrap();
    exec.push(NavigationTask {
        id: 0,
        name: "task".into(),
        goal: scenario.goals[to].position(),
    });
    let mut steps = Vec::new();
    let mut reports = Vec::new();
    let end = run(robot, &mut exec, Duration::from_secs(120), |_, s| {
        steps.push((s.observation.stamp, s.command, s.estimate));
        for e in s.events {
            if let appeal_agent::ExecEvent::TaskFinished(t) = e {
                reports.push((**t).clone());
            }
        }
        Flow::Continue
    })
    .unwrap();
    (steps, reports, end)
}

#[test]
fn lockstep_over_zenoh_equals_in_process() {
    let scenario = scenario();
    let (from, to) = (0, 1);
    let start = scenario.start_pose(from, to);
    let period = Duration::from_secs_f64(scenario.world.config().control_period);

    let mut local = RosWire(scenario.robot(start, SEED).unwrap());
    let reference = mission(&scenario, &mut local, start, to);
    assert_eq!(reference.2, RunEnd::Idle);
    assert!(
        reference.0.len() > 20,
        "a mission of a few steps shows nothing"
    );

    let port = common::free_port();
    let stop = Arc::new(AtomicBool::new(false));
    let mut sim = scenario.robot(start, SEED).unwrap();
    let server = {
        let stop = Arc::clone(&stop);
        let session = common::listener(port);
        std::thread::spawn(move || {
            let options = ServerOptions {
                pace: Pace::LockStep,
                period,
                ..ServerOptions::default()
            };
            let keys = Keys::new("bot1").unwrap();
            serve(&session, &keys, &mut sim, None, &options, &stop, |_, _| {}).unwrap()
        })
    };
    let options = RobotOptions {
        lockstep: true,
        ..RobotOptions::default()
    };
    let keys = Keys::new("bot1").unwrap();
    let mut remote = ZenohRobot::connect(common::connector(port), keys, options).unwrap();
    let over_zenoh = mission(&scenario, &mut remote, start, to);
    assert!(remote.uses_clock());
    drop(remote);
    stop.store(true, Ordering::SeqCst);
    let report = server.join().unwrap();

    assert_eq!(over_zenoh.0.len(), reference.0.len());
    for (i, (a, b)) in over_zenoh.0.iter().zip(&reference.0).enumerate() {
        assert_eq!(a, b, "step {i} differs");
    }
    assert_eq!(over_zenoh.1.len(), 1);
    eprintln!(
        "{} steps, {:.1} s of robot time, {:?}",
        over_zenoh.0.len(),
        over_zenoh.0.last().unwrap().0.as_secs_f64(),
        over_zenoh.1[0].outcome
    );
    assert_eq!(format!("{:?}", over_zenoh.1), format!("{:?}", reference.1));
    // One step per control period, the last command (or the zero twist on drop) included.
    assert!(report.steps >= reference.0.len() as u64 - 1);
    assert_eq!(report.rejected, 0);
    assert_eq!(report.last_command, Some(Twist::STOP));
}
