//! `appeal robot serve`: the simulator as a ROS 2-style robot on zenoh.
//!
//! Publishes `clock`, `scan`, `odom`, `tf` and `map` and obeys `cmd_vel` (see appeal-zenoh's
//! `keys`), so `appeal run --robot zenoh` (or any ROS 2 tool behind zenoh-bridge-ros2dds) can
//! drive it from another process. Real time by default, faster with --speed, or lock-step
//! (`--lockstep`: one control period per cmd_vel) for reproducible runs. Stops the robot when
//! cmd_vel stops arriving (--watchdog) and on Ctrl-C.

use super::common::{ScenarioArgs, SeedArg};
use super::zenoh_args::{DEFAULT_ENDPOINT, ZenohArgs, interrupt_flag};
use anyhow::{Context, bail};
use appeal_zenoh::server::ServerEvent;
use appeal_zenoh::{Pace, ServerOptions, serve};
use std::time::Duration;

/// The simulated robot as a ROS 2 robot on zenoh.
#[derive(Debug, clap::Args)]
pub struct RobotArgs {
    #[command(subcommand)]
    pub command: RobotCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum RobotCommand {
    /// Serve the simulator on zenoh: publishes clock, scan, odom, tf, map; obeys cmd_vel.
    /// Listens on tcp/127.0.0.1:7447 unless told otherwise.
    Serve(RobotServeArgs),
}

#[derive(Debug, clap::Args)]
pub struct RobotServeArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// Where the robot starts: at goal A facing along the way to goal B, as `appeal run
    /// --sequence A,B,…` starts. Default: the first goal facing the second.
    #[arg(long, value_name = "A,B")]
    pub start: Option<String>,
    #[command(flatten)]
    pub seed: SeedArg,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0, conflicts_with = "lockstep")]
    pub speed: f64,
    /// Advance one control period per cmd_vel (reproducible runs with `appeal run --lockstep`).
    #[arg(long)]
    pub lockstep: bool,
    /// Robot seconds per published step (default: the execution layer's control period).
    #[arg(long, value_name = "S")]
    pub period: Option<f64>,
    /// Stop the robot when no cmd_vel came for this long (wall-clock seconds).
    #[arg(long, default_value_t = 0.5, value_name = "S")]
    pub watchdog: f64,
    /// Stop serving after this many robot seconds.
    #[arg(long, value_name = "S")]
    pub limit: Option<f64>,
}

pub fn run(args: RobotArgs) -> anyhow::Result<()> {
    match args.command {
        RobotCommand::Serve(a) => serve_robot(a),
    }
}

fn seconds(name: &str, s: f64) -> anyhow::Result<Duration> {
    if !(s.is_finite() && s > 0.0) {
        bail!("--{name} must be a positive number of seconds, got {s}");
    }
    Ok(Duration::from_secs_f64(s))
}

fn serve_robot(args: RobotServeArgs) -> anyhow::Result<()> {
    let scenario = args.scenario.load()?;
    let (a, b) = match args.start.as_deref() {
        None => (0, 1),
        Some(s) => {
            let names: Vec<&str> = s.split(',').map(str::trim).collect();
            let [a, b] = names[..] else {
                bail!("--start takes two goal names, A,B (start at A facing the way to B)");
            };
            (scenario.goal_index(a)?, scenario.goal_index(b)?)
        }
    };
    let start = scenario.start_pose(a, b);
    let mut robot = scenario.robot(start, args.seed.seed).with_context(|| {
        format!(
            "cannot place the robot at goal `{}`",
            scenario.goals[a].name
        )
    })?;
    if !(args.speed.is_finite() && args.speed > 0.0) {
        bail!("--speed must be positive, got {}", args.speed);
    }
    let period = seconds(
        "period",
        args.period
            .unwrap_or(scenario.world.config().control_period),
    )?;
    let options = ServerOptions {
        pace: if args.lockstep {
            Pace::LockStep
        } else {
            Pace::RealTime { speed: args.speed }
        },
        period,
        watchdog: seconds("watchdog", args.watchdog)?,
        limit: args.limit.map(|l| seconds("limit", l)).transpose()?,
        ..ServerOptions::default()
    };
    let keys = args.zenoh.keys()?;
    let session_options = args.zenoh.session(Some(DEFAULT_ENDPOINT), None);
    let session = session_options.open().context("zenoh")?;
    let stop = interrupt_flag("the robot")?;
    let mode = if args.lockstep {
        "lock-step".to_owned()
    } else {
        format!("{}× real time", args.speed)
    };
    eprintln!(
        "robot at {} ({:.2}, {:.2}, {:.2}); {}; topics {}; {}",
        scenario.goals[a].name,
        start.x,
        start.y,
        start.theta,
        mode,
        keys.key(appeal_zenoh::Topic::CmdVel)
            .replace("cmd_vel", "{cmd_vel,scan,odom,clock,tf,map}"),
        [
            session_options
                .listen
                .iter()
                .map(|e| format!("listening on {e}"))
                .collect::<Vec<_>>(),
            session_options
                .connect
                .iter()
                .map(|e| format!("connecting to {e}"))
                .collect(),
        ]
        .concat()
        .join(", ")
    );
    let mut driving = false;
    let report = serve(
        &session,
        &keys,
        &mut robot,
        Some(&scenario.grid),
        &options,
        &stop,
        |_, e| match e {
            ServerEvent::Watchdog => {
                eprintln!(
                    "watchdog: no cmd_vel for {:.1} s, robot stopped",
                    args.watchdog
                );
                driving = false;
            }
            ServerEvent::Rejected(why) => eprintln!("rejected cmd_vel: {why}"),
            ServerEvent::Command(c) if !driving && (c.v != 0.0 || c.omega != 0.0) => {
                eprintln!("cmd_vel: driving");
                driving = true;
            }
            _ => {}
        },
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    eprintln!(
        "stopped the robot: {} steps, {} cmd_vel, {} rejected, {} watchdog stops",
        report.steps, report.commands, report.rejected, report.watchdog_stops
    );
    Ok(())
}
