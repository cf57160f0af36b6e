//! Any [`Robot`] (the simulator) served as a ROS 2-style robot on zenoh.
//!
//! Per step it publishes `clock`, `scan`, `odom`, `tf` (see [`crate::wire`]); `map` now and then
//! (zenoh has no latched topics, so late subscribers get it within `map_every`). It obeys
//! `cmd_vel`.
//!
//! * **Real time** ([`Pace::RealTime`]): one step of `period` robot time every `period / speed`
//!   of wall time; the latest cmd_vel holds until the next. **Watchdog**: with no cmd_vel for
//!   `watchdog` of wall time the robot is commanded to stop, as a robot base does when its
//!   controller dies.
//! * **Lock-step** ([`Pace::LockStep`]): the state is published (and republished until someone
//!   answers) and the robot advances one `period` per cmd_vel received. Time stands still
//!   without commands, so there is nothing for a watchdog to do; a run is reproducible.
//!
//! A malformed or non-finite cmd_vel is counted and ignored (it never reaches the motors).

use crate::ZenohError;
use crate::keys::{Keys, Topic};
use crate::wire::{self, StateBytes};
use appeal_core::{Robot, Twist};
use appeal_map::OccupancyGrid;
use appeal_ros::convert;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

/// How the served robot's time passes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pace {
    /// `speed` robot seconds per wall second (1 = real time).
    RealTime { speed: f64 },
    /// One `period` per cmd_vel.
    LockStep,
}

/// How to serve.
#[derive(Clone, Debug, PartialEq)]
pub struct ServerOptions {
    pub pace: Pace,
    /// Robot time per step. In lock-step it must be the controller's control period.
    pub period: Duration,
    /// Wall time without cmd_vel after which the robot is stopped (real time only).
    pub watchdog: Duration,
    /// Wall time between two publications of the map.
    pub map_every: Duration,
    /// Lock-step: wall time between two republications of a state nobody answered.
    pub republish: Duration,
    /// Stop after this much robot time (`None`: until stopped).
    pub limit: Option<Duration>,
}

impl Default for ServerOptions {
    fn default() -> Self {
        ServerOptions {
            pace: Pace::RealTime { speed: 1.0 },
            period: Duration::from_millis(100),
            watchdog: Duration::from_millis(500),
            map_every: Duration::from_secs(2),
            republish: Duration::from_millis(200),
            limit: None,
        }
    }
}

/// What a serving session did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ServerReport {
    pub steps: u64,
    /// Valid cmd_vel messages received.
    pub commands: u64,
    /// Malformed or non-finite cmd_vel messages ignored.
    pub rejected: u64,
    /// Times the watchdog stopped the robot.
    pub watchdog_stops: u64,
    pub last_command: Option<Twist>,
}

/// Something the server did, for the caller's observer (logging, tests).
#[derive(Clone, Debug, PartialEq)]
pub enum ServerEvent {
    /// A step was published at this robot time.
    Published(Duration),
    /// A cmd_vel was applied.
    Command(Twist),
    /// A cmd_vel was rejected.
    Rejected(String),
    /// The watchdog stopped the robot.
    Watchdog,
}

/// Why serving stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ServeError<E: std::error::Error + 'static> {
    #[error("the robot failed: {0}")]
    Robot(E),
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
}

struct Publishers {
    clock: Publisher<'static>,
    scan: Publisher<'static>,
    odom: Publisher<'static>,
    tf: Publisher<'static>,
    map: Publisher<'static>,
    keys: Keys,
}

impl Publishers {
    fn declare(session: &Session, keys: &Keys) -> Result<Self, ZenohError> {
        let declare = |topic: Topic| {
            let key = keys.key(topic);
            session
                .declare_publisher(key.clone())
                .congestion_control(CongestionControl::Block)
                .wait()
                .map_err(|e| ZenohError::Io {
                    action: "declare publisher",
                    key,
                    message: e.to_string(),
                })
        };
        Ok(Publishers {
            clock: declare(Topic::Clock)?,
            scan: declare(Topic::Scan)?,
            odom: declare(Topic::Odom)?,
            tf: declare(Topic::Tf)?,
            map: declare(Topic::Map)?,
            keys: keys.clone(),
        })
    }

    fn put(&self, topic: Topic, bytes: &[u8]) -> Result<(), ZenohError> {
        let p = match topic {
            Topic::Clock => &self.clock,
            Topic::Scan => &self.scan,
            Topic::Odom => &self.odom,
            Topic::Tf => &self.tf,
            _ => &self.map,
        };
        p.put(bytes.to_vec()).wait().map_err(|e| ZenohError::Io {
            action: "put",
            key: self.keys.key(topic),
            message: e.to_string(),
        })
    }

    /// Clock first: whoever sees the scan already has its time.
    fn state(&self, s: &StateBytes) -> Result<(), ZenohError> {
        self.put(Topic::Clock, &s.clock)?;
        self.put(Topic::Scan, &s.scan)?;
        self.put(Topic::Odom, &s.odom)?;
        self.put(Topic::Tf, &s.tf)
    }
}

fn map_bytes(grid: &OccupancyGrid) -> Result<Vec<u8>, ZenohError> {
    let zero = appeal_ros::builtin_interfaces::Time { sec: 0, nanosec: 0 };
    let msg = convert::occupancy_grid_msg(grid, convert::header(zero, convert::MAP_FRAME), zero)
        .map_err(|e| ZenohError::Encode {
            topic: "map",
            message: e.to_string(),
        })?;
    Ok(wire::encode(&msg)?)
}

/// Serves `robot` on `session` until `stop` is set or `options.limit` of robot time has
/// passed. Whatever ends it (an error too), the robot is then commanded to stop. `map`, if
/// given, is published every `map_every`.
pub fn serve<R: Robot>(
    session: &Session,
    keys: &Keys,
    robot: &mut R,
    map: Option<&OccupancyGrid>,
    options: &ServerOptions,
    stop: &AtomicBool,
    observer: impl FnMut(&R, &ServerEvent),
) -> Result<ServerReport, ServeError<R::Error>> {
    let mut report = ServerReport::default();
    let result = drive(
        session,
        keys,
        robot,
        map,
        options,
        stop,
        observer,
        &mut report,
    );
    let stopped = robot.command(Twist::STOP).map_err(ServeError::Robot);
    result?;
    stopped?;
    Ok(report)
}

#[allow(clippy::too_many_arguments)]
fn drive<R: Robot>(
    session: &Session,
    keys: &Keys,
    robot: &mut R,
    map: Option<&OccupancyGrid>,
    options: &ServerOptions,
    stop: &AtomicBool,
    mut observer: impl FnMut(&R, &ServerEvent),
    report: &mut ServerReport,
) -> Result<(), ServeError<R::Error>> {
    let publishers = Publishers::declare(session, keys)?;
    let key = keys.key(Topic::CmdVel);
    let cmd_vel = session
        .declare_subscriber(key.clone())
        .wait()
        .map_err(|e| ZenohError::Io {
            action: "subscribe",
            key,
            message: e.to_string(),
        })?;
    let map = map.map(map_bytes).transpose()?;
    let mut next_map = Instant::now();
    let mut publish_map = |force: bool| -> Result<(), ZenohError> {
        if let Some(bytes) = &map
            && (force || Instant::now() >= next_map)
        {
            publishers.put(Topic::Map, bytes)?;
            next_map = Instant::now() + options.map_every;
        }
        Ok(())
    };
    publish_map(true)?;

    let mut state = publish(robot, &publishers, &mut observer)?;
    let start_time = state.0;
    let wall0 = Instant::now();
    let mut last_cmd = Instant::now();
    let mut stopped_by_watchdog = true; // no command yet: standing still
    loop {
        if stop.load(Ordering::SeqCst) {
            break Ok(());
        }
        if options.limit.is_some_and(|l| state.0 >= start_time + l) {
            break Ok(());
        }
        publish_map(false)?;
        match options.pace {
            Pace::LockStep => {
                let sample =
                    cmd_vel
                        .recv_timeout(options.republish)
                        .map_err(|e| ZenohError::Io {
                            action: "receive",
                            key: keys.key(Topic::CmdVel),
                            message: e.to_string(),
                        })?;
                let Some(sample) = sample else {
                    publishers.state(&state.1)?;
                    continue;
                };
                match accept(&sample.payload().to_bytes(), report, robot, &mut observer) {
                    Ok(true) => {}
                    Ok(false) => continue,
                    Err(e) => break Err(e),
                }
                if let Err(e) = robot.advance(options.period) {
                    break Err(ServeError::Robot(e));
                }
                report.steps += 1;
                state = publish(robot, &publishers, &mut observer)?;
            }
            Pace::RealTime { speed } => {
                // Commands are taken as they come (until the step is due), so the set point and
                // the watchdog follow cmd_vel without waiting for a step.
                let due = wall0 + options.period.mul_f64((report.steps + 1) as f64 / speed);
                loop {
                    let deadline = due.min(last_cmd + options.watchdog);
                    let sample = if stopped_by_watchdog {
                        cmd_vel.recv_deadline(due)
                    } else {
                        cmd_vel.recv_deadline(deadline)
                    };
                    match sample {
                        Ok(Some(sample)) => {
                            match accept(&sample.payload().to_bytes(), report, robot, &mut observer)
                            {
                                Ok(true) => {
                                    last_cmd = Instant::now();
                                    stopped_by_watchdog = false;
                                }
                                Ok(false) => {}
                                Err(e) => return Err(e),
                            }
                        }
                        Ok(None) => {}
                        Err(e) => {
                            return Err(ServeError::Zenoh(ZenohError::Io {
                                action: "receive",
                                key: keys.key(Topic::CmdVel),
                                message: e.to_string(),
                            }));
                        }
                    }
                    if !stopped_by_watchdog && last_cmd.elapsed() >= options.watchdog {
                        if let Err(e) = robot.command(Twist::STOP) {
                            return Err(ServeError::Robot(e));
                        }
                        stopped_by_watchdog = true;
                        report.watchdog_stops += 1;
                        observer(robot, &ServerEvent::Watchdog);
                    }
                    if Instant::now() >= due || stop.load(Ordering::SeqCst) {
                        break;
                    }
                }
                if let Err(e) = robot.advance(options.period) {
                    break Err(ServeError::Robot(e));
                }
                report.steps += 1;
                state = publish(robot, &publishers, &mut observer)?;
            }
        }
    }
}

/// Applies a cmd_vel; `Ok(false)` if it was rejected.
fn accept<R: Robot>(
    bytes: &[u8],
    report: &mut ServerReport,
    robot: &mut R,
    observer: &mut impl FnMut(&R, &ServerEvent),
) -> Result<bool, ServeError<R::Error>> {
    let cmd = match wire::cmd_vel_from_bytes(bytes) {
        Ok(c) if c.is_finite() => c,
        Ok(c) => {
            report.rejected += 1;
            observer(
                robot,
                &ServerEvent::Rejected(format!("non-finite twist {c:?}")),
            );
            return Ok(false);
        }
        Err(e) => {
            report.rejected += 1;
            observer(robot, &ServerEvent::Rejected(e.to_string()));
            return Ok(false);
        }
    };
    robot.command(cmd).map_err(ServeError::Robot)?;
    report.commands += 1;
    report.last_command = Some(cmd);
    observer(robot, &ServerEvent::Command(cmd));
    Ok(true)
}

fn publish<R: Robot>(
    robot: &mut R,
    publishers: &Publishers,
    observer: &mut impl FnMut(&R, &ServerEvent),
) -> Result<(Duration, StateBytes), ServeError<R::Error>> {
    let obs = robot.observe().map_err(ServeError::Robot)?;
    let bytes = wire::state_bytes(&obs).map_err(ZenohError::from)?;
    publishers.state(&bytes)?;
    observer(robot, &ServerEvent::Published(obs.stamp));
    Ok((obs.stamp, bytes))
}
