//! The robot of an experiment's evaluation tours in another process (`[evaluate.robot]`): the
//! paper's Experiment 1 transfer, where the model learned in the simulator drives another robot.
//!
//! Per tour: the program is started with the tour's start pose and seed, serves a lock-stepped
//! ROS 2-style robot on zenoh (e.g. `scripts/irsim/irsim_robot.py`, ir-sim), and the tour is
//! driven over the wire by the one mission loop (`appeal_lab::drive_mission`) through
//! `ZenohRobot`. Lock-step makes the tour reproducible: time is the robot's clock and stands
//! still between commands. Whatever ends the tour, the robot is told to stop (a zero twist on
//! drop) and the program is ended (its standard input closes; killed if it lingers).

use appeal_agent::{Executive, StepView};
use appeal_core::Pose2;
use appeal_lab::experiment::{RobotProcess, TourRobot};
use appeal_lab::mission::MissionError;
use appeal_lab::{MissionOptions, MissionResult, Scenario, drive_mission};
use appeal_zenoh::{Keys, RobotOptions, SessionOptions, ZenohRobot};
use std::io::{Read, Seek};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Starts `process` once per tour, on its own loopback port.
pub struct ProcessRobot {
    process: RobotProcess,
    /// The scenario's map as a map_server map, written once (the program loads it); removed
    /// when the experiment ends.
    _map_dir: tempfile::TempDir,
    map_yaml: PathBuf,
}

impl ProcessRobot {
    pub fn new(process: RobotProcess, scenario: &Scenario) -> anyhow::Result<Self> {
        let map_dir = tempfile::Builder::new()
            .prefix("appeal-robot-map")
            .tempdir()?;
        let map_yaml = map_dir.path().join("map.yaml");
        appeal_map::save_map(
            &scenario.grid,
            &map_yaml,
            &appeal_map::SaveOptions::default(),
        )?;
        Ok(ProcessRobot {
            process,
            _map_dir: map_dir,
            map_yaml,
        })
    }

    fn args(&self, scenario: &Scenario, start: Pose2, seed: u64, endpoint: &str) -> Vec<String> {
        let r = &scenario.sim.robot;
        let l = &scenario.sim.laser;
        let period = scenario.world.config().control_period;
        let mut args: Vec<String> = self.process.command[1..].to_vec();
        for (flag, value) in [
            ("--map", self.map_yaml.display().to_string()),
            (
                "--start",
                format!("{},{},{}", start.x, start.y, start.theta),
            ),
            ("--seed", seed.to_string()),
            ("--listen", endpoint.to_owned()),
            ("--period", period.to_string()),
            ("--radius", r.radius.to_string()),
            ("--v-max", r.v_max.to_string()),
            ("--omega-max-deg", r.omega_max_deg.to_string()),
            ("--accel", r.linear_accel.to_string()),
            ("--angular-accel-deg", r.angular_accel_deg.to_string()),
            ("--beams", l.beams.to_string()),
            ("--fov-deg", l.fov_deg.to_string()),
            ("--range-max", l.range_max.to_string()),
        ] {
            // One word each: argparse would take a value with a leading minus for a flag.
            args.push(format!("{flag}={value}"));
        }
        args.push("--lockstep".into());
        args.push("--exit-on-eof".into());
        args
    }
}

/// A free TCP port on 127.0.0.1 (bound, then released for the robot to bind).
fn free_port() -> std::io::Result<u16> {
    std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()
        .map(|a| a.port())
}

fn drive_error(message: String) -> MissionError {
    MissionError::Drive(message.into())
}

/// The running program; ended on drop.
struct Running {
    child: Child,
    stderr: std::fs::File,
    program: String,
}

impl Running {
    /// The last lines the program wrote on standard error.
    fn stderr_tail(&mut self) -> String {
        let mut text = String::new();
        let _ = self.stderr.rewind();
        let _ = self.stderr.read_to_string(&mut text);
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(8)..].join("\n")
    }

    /// Whether it already exited (and how).
    fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().ok().flatten()
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        drop(self.child.stdin.take()); // --exit-on-eof: the program ends by itself
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end {
            if self.exited().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill(); // our own child, by its handle
        let _ = self.child.wait();
    }
}

impl TourRobot for ProcessRobot {
    fn drive(
        &self,
        scenario: &Scenario,
        sequence: &[usize],
        exec: Executive,
        start: Pose2,
        seed: u64,
        options: &MissionOptions,
    ) -> Result<MissionResult, MissionError> {
        let port = free_port().map_err(|e| drive_error(format!("no free loopback port: {e}")))?;
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let program = self.process.command[0].clone();
        let stderr = tempfile::tempfile()
            .map_err(|e| drive_error(format!("cannot make a file for {program}'s output: {e}")))?;
        let child = Command::new(&program)
            .args(self.args(scenario, start, seed, &endpoint))
            .current_dir(&self.process.dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(
                stderr
                    .try_clone()
                    .map_err(|e| drive_error(format!("cannot share {program}'s output: {e}")))?,
            )
            .spawn()
            .map_err(|e| {
                drive_error(format!(
                    "cannot start the robot `{}` (evaluate.robot.command) in {}: {e}",
                    self.process.command.join(" "),
                    self.process.dir.display()
                ))
            })?;
        let mut running = Running {
            child,
            stderr,
            program,
        };
        let session = SessionOptions::connect_to(&endpoint)
            .open()
            .map_err(|e| drive_error(e.to_string()))?;
        let timeout = Duration::from_secs_f64(self.process.timeout);
        let robot_options = RobotOptions {
            lockstep: true,
            connect_timeout: timeout + Duration::from_secs(60),
            timeout,
            ..RobotOptions::default()
        };
        let keys = Keys::new("").map_err(|e| drive_error(e.to_string()))?;
        let mut robot = ZenohRobot::connect(session, keys, robot_options)
            .map_err(|e| drive_error(e.to_string()))?;
        // No ground truth from another robot: the trajectory is the estimate.
        let estimate = |_: &ZenohRobot, s: &StepView<'_>| s.estimate;
        let result = drive_mission(
            scenario,
            &mut robot,
            exec,
            sequence,
            options,
            estimate,
            |_| {},
        );
        drop(robot); // the zero twist
        match result {
            Ok(r) => Ok(r),
            Err(e) => {
                let status = running
                    .exited()
                    .map(|s| format!(" ({} exited: {s})", running.program))
                    .unwrap_or_default();
                let tail = running.stderr_tail();
                Err(drive_error(format!(
                    "{e}{status}{}",
                    if tail.is_empty() {
                        String::new()
                    } else {
                        format!("; it said:\n{tail}")
                    }
                )))
            }
        }
    }
}
