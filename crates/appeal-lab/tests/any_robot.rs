//! The seam a real robot plugs into: a mission driven through `drive_mission` with a robot type
//! the lab does not know gives what `run_mission` gives with the simulator itself.

use appeal_agent::{AgentConfig, PolicySpec, ProjectionMode};
use appeal_core::{Observation, Robot, Twist};
use appeal_lab::mission::localizer_seed;
use appeal_lab::{MissionOptions, Scenario, drive_mission, run_mission};
use appeal_sim::{SimConfig, SimError, SimRobot};
use std::time::Duration;

/// A robot behind the `Robot` trait only, as a remote one would be: no ground truth.
struct Remote {
    inner: SimRobot,
    commands: usize,
}

impl Robot for Remote {
    type Error = SimError;
    fn observe(&mut self) -> Result<Observation, SimError> {
        self.inner.observe()
    }
    fn command(&mut self, cmd: Twist) -> Result<(), SimError> {
        self.commands += 1;
        self.inner.command(cmd)
    }
    fn advance(&mut self, dt: Duration) -> Result<(), SimError> {
        self.inner.advance(dt)
    }
}

#[test]
fn a_robot_the_lab_does_not_know_drives_the_same_mission() {
    let scenario = Scenario::generated(1, SimConfig::default(), AgentConfig::default()).unwrap();
    let sequence = [0, 3, 1];
    let seed = 7;
    let policy = || {
        PolicySpec::Coded
            .build(&scenario.world, seed, None, ProjectionMode::Synchronous)
            .unwrap()
    };
    let options = MissionOptions::reports_only();
    let sim = run_mission(&scenario, &sequence, policy(), seed, &options, |_| {}).unwrap();

    let start = scenario.start_pose(sequence[0], sequence[1]);
    let mut robot = Remote {
        inner: scenario.robot(start, seed).unwrap(),
        commands: 0,
    };
    let exec = scenario
        .executive(start, policy(), localizer_seed(seed))
        .unwrap();
    let options = MissionOptions {
        trajectory: true,
        ..options
    };
    let remote = drive_mission(
        &scenario,
        &mut robot,
        exec,
        &sequence,
        &options,
        |_, step| step.estimate,
        |_| {},
    )
    .unwrap();

    assert_eq!(remote.reports.len(), 2);
    assert_eq!(remote.reports, sim.reports);
    assert_eq!(remote.approaches, sim.approaches);
    assert_eq!(remote.seconds, sim.seconds);
    // Every step commanded the robot, and the trajectory holds what the robot could tell.
    assert!(robot.commands >= remote.trajectory.len());
    assert!(
        remote
            .trajectory
            .iter()
            .all(|p| p.truth == p.estimate && p.t <= remote.seconds)
    );
}
