//! [`ZenohRobot`]: a ROS 2 robot on zenoh behind appeal's [`Robot`] seam.
//!
//! Subscriber callbacks (on zenoh's own threads) decode `scan`, `odom`, `clock` and `goal_pose`
//! into an inbox and wake a condvar; `observe` and `advance` wait on it with wall-clock deadlines.
//! Every way a robot can go wrong is a [`RobotError`], returned within a bounded time:
//! nothing yet ([`RobotError::NoData`]), nothing any more ([`RobotError::Gone`]), old data
//! ([`RobotError::Stale`]), a clock that jumps, a malformed message.
//!
//! In lock-step ([`RobotOptions::lockstep`]) the robot advances one control period per cmd_vel,
//! so the command is published once, at `advance`, and `advance` returns when the robot's clock,
//! scan and odometry have all reached the new time: the run is the same as in one process.

use crate::ZenohError;
use crate::keys::{Keys, Topic};
use crate::wire::{self, WireError};
use appeal_core::{Observation, Pose2, Robot, Twist, Vec2};
use appeal_ros::builtin_interfaces::Time;
use appeal_ros::convert::{self, MAP_FRAME};
use appeal_ros::geometry_msgs::PoseStamped;
use appeal_ros::nav_msgs::Odometry;
use appeal_ros::rosgraph_msgs::Clock;
use appeal_ros::sensor_msgs::LaserScan as RosScan;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use thiserror::Error;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

/// Where robot time comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeSource {
    /// The `clock` topic if the robot publishes one by its first scan and odometry, else the
    /// wall clock.
    #[default]
    Auto,
    /// The `clock` topic (ROS `use_sim_time`).
    Clock,
    /// The wall clock since the connection.
    Wall,
}

/// Timeouts and modes of a [`ZenohRobot`].
#[derive(Clone, Debug, PartialEq)]
pub struct RobotOptions {
    pub time: TimeSource,
    /// The robot steps once per cmd_vel (`appeal robot serve --lockstep`).
    pub lockstep: bool,
    /// Wall time to wait for the robot's first scan and odometry.
    pub connect_timeout: Duration,
    /// Wall time without news after which the robot is gone.
    pub timeout: Duration,
    /// Robot time after which a scan or odometry is stale.
    pub max_age: Duration,
    /// The largest forward step of the clock between two messages.
    pub max_clock_jump: Duration,
}

impl Default for RobotOptions {
    fn default() -> Self {
        RobotOptions {
            time: TimeSource::Auto,
            lockstep: false,
            connect_timeout: Duration::from_secs(10),
            timeout: Duration::from_secs(2),
            max_age: Duration::from_millis(500),
            max_clock_jump: Duration::from_secs(5),
        }
    }
}

/// What went wrong with the robot. The execution layer stops; the robot has been told to.
#[derive(Debug, Error)]
pub enum RobotError {
    #[error(
        "no {missing} from the robot within {waited:?}: is the robot (e.g. `appeal robot serve`) running, and do --zenoh/--listen and --namespace match it?"
    )]
    NoData { missing: String, waited: Duration },
    #[error(
        "the robot is gone: no {topic} for {waited:?} (robot stopped, crashed or disconnected)"
    )]
    Gone {
        topic: &'static str,
        waited: Duration,
    },
    #[error("{topic} is stale: {age:.3} s old at robot time {now:.3} s (limit {max:.3} s)")]
    Stale {
        topic: &'static str,
        age: f64,
        now: f64,
        max: f64,
    },
    #[error("the robot clock jumped back from {from:.3} s to {to:.3} s (robot restarted?)")]
    ClockBack { from: f64, to: f64 },
    #[error("the robot clock jumped forward from {from:.3} s to {to:.3} s")]
    ClockJump { from: f64, to: f64 },
    #[error("malformed {topic} message from the robot: {source}")]
    Malformed {
        topic: &'static str,
        source: WireError,
    },
    #[error("command ({v}, {omega}) is not finite")]
    BadCommand { v: f64, omega: f64 },
    #[error("interrupted; the robot was told to stop")]
    Interrupted,
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
}

struct Received<T> {
    msg: T,
    at: Instant,
}

#[derive(Default)]
struct Inbox {
    scan: Option<Received<RosScan>>,
    odom: Option<Received<Odometry>>,
    clock: Option<Received<Time>>,
    /// The first clock or decoding problem, reported at the next call.
    fault: Option<RobotError>,
    goals: Vec<Pose2>,
    max_clock_jump: Duration,
}

type Shared = Arc<(Mutex<Inbox>, Condvar)>;

fn lock(shared: &Shared) -> MutexGuard<'_, Inbox> {
    // A poisoned inbox still holds plain data; a panicking callback must not stop the stop.
    shared.0.lock().unwrap_or_else(|e| e.into_inner())
}

/// A ROS 2 robot on zenoh. Publishes a zero twist when dropped.
pub struct ZenohRobot {
    shared: Shared,
    cmd_vel: Publisher<'static>,
    keys: Keys,
    session: Session,
    options: RobotOptions,
    use_clock: bool,
    started: Instant,
    /// Robot time of the last observation; `advance` waits from there.
    last_stamp: Option<Duration>,
    pending: Twist,
    interrupt: Option<Arc<AtomicBool>>,
    _subscribers: Vec<Subscriber<()>>,
}

fn subscribe(
    session: &Session,
    keys: &Keys,
    topic: Topic,
    shared: &Shared,
    on: impl Fn(&mut Inbox, &[u8]) -> Result<(), RobotError> + Send + Sync + 'static,
) -> Result<Subscriber<()>, ZenohError> {
    let key = keys.key(topic);
    let shared = Arc::clone(shared);
    session
        .declare_subscriber(key.clone())
        .callback(move |sample: Sample| {
            let bytes = sample.payload().to_bytes();
            let mut inbox = lock(&shared);
            if let Err(e) = on(&mut inbox, &bytes)
                && inbox.fault.is_none()
            {
                inbox.fault = Some(e);
            }
            drop(inbox);
            shared.1.notify_all();
        })
        .wait()
        .map_err(|e| ZenohError::Io {
            action: "subscribe",
            key,
            message: e.to_string(),
        })
}

fn malformed(topic: Topic) -> impl Fn(WireError) -> RobotError {
    let topic = topic.name();
    move |source| RobotError::Malformed { topic, source }
}

impl ZenohRobot {
    /// Subscribes to the robot's topics and declares cmd_vel. Does not wait for the robot: the
    /// first [`observe`](Robot::observe) does, up to `connect_timeout`.
    pub fn connect(
        session: Session,
        keys: Keys,
        options: RobotOptions,
    ) -> Result<Self, ZenohError> {
        let shared: Shared = Arc::new((
            Mutex::new(Inbox {
                max_clock_jump: options.max_clock_jump,
                ..Inbox::default()
            }),
            Condvar::new(),
        ));
        let subs = vec![
            subscribe(&session, &keys, Topic::Scan, &shared, |inbox, b| {
                let msg = wire::decode::<RosScan>(b).map_err(malformed(Topic::Scan))?;
                inbox.scan = Some(Received {
                    msg,
                    at: Instant::now(),
                });
                Ok(())
            })?,
            subscribe(&session, &keys, Topic::Odom, &shared, |inbox, b| {
                let msg = wire::decode::<Odometry>(b).map_err(malformed(Topic::Odom))?;
                inbox.odom = Some(Received {
                    msg,
                    at: Instant::now(),
                });
                Ok(())
            })?,
            subscribe(&session, &keys, Topic::Clock, &shared, |inbox, b| {
                let msg = wire::decode::<Clock>(b)
                    .map_err(malformed(Topic::Clock))?
                    .clock;
                let to = convert::time_to_secs_f64(msg);
                if let Some(prev) = &inbox.clock {
                    let from = convert::time_to_secs_f64(prev.msg);
                    if to < from {
                        return Err(RobotError::ClockBack { from, to });
                    }
                    if to - from > inbox.max_clock_jump.as_secs_f64() {
                        return Err(RobotError::ClockJump { from, to });
                    }
                }
                inbox.clock = Some(Received {
                    msg,
                    at: Instant::now(),
                });
                Ok(())
            })?,
            subscribe(&session, &keys, Topic::GoalPose, &shared, |inbox, b| {
                let msg = wire::decode::<PoseStamped>(b).map_err(malformed(Topic::GoalPose))?;
                let frame = msg.header.frame_id.trim_start_matches('/');
                // Goals are points in the map; one in another frame is not understood.
                if frame.is_empty() || frame == MAP_FRAME {
                    inbox.goals.push(convert::pose2_from_msg(&msg.pose));
                }
                Ok(())
            })?,
        ];
        let key = keys.key(Topic::CmdVel);
        let cmd_vel = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| ZenohError::Io {
                action: "declare publisher",
                key,
                message: e.to_string(),
            })?;
        Ok(ZenohRobot {
            shared,
            cmd_vel,
            keys,
            session,
            use_clock: options.time == TimeSource::Clock,
            options,
            started: Instant::now(),
            last_stamp: None,
            pending: Twist::STOP,
            interrupt: None,
            _subscribers: subs,
        })
    }

    /// A flag (set e.g. by a Ctrl-C handler) that stops the robot at the next call.
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// The session (to publish more, e.g. a path).
    pub fn session(&self) -> &Session {
        &self.session
    }

    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// Whether robot time is the robot's `clock` topic (decided at the first observation).
    pub fn uses_clock(&self) -> bool {
        self.use_clock
    }

    /// Goals received on `goal_pose` (in the map frame) since the last call.
    pub fn take_goals(&mut self) -> Vec<Vec2> {
        std::mem::take(&mut lock(&self.shared).goals)
            .into_iter()
            .map(|p| p.position())
            .collect()
    }

    /// Publishes a zero twist (best effort: also used while failing).
    pub fn stop(&mut self) -> Result<(), RobotError> {
        self.pending = Twist::STOP;
        self.publish(Twist::STOP)
    }

    fn publish(&self, cmd: Twist) -> Result<(), RobotError> {
        let bytes = wire::cmd_vel_bytes(cmd).map_err(ZenohError::from)?;
        self.cmd_vel.put(bytes).wait().map_err(|e| {
            RobotError::Zenoh(ZenohError::Io {
                action: "put",
                key: self.keys.key(Topic::CmdVel),
                message: e.to_string(),
            })
        })
    }

    fn check_interrupt(&mut self) -> Result<(), RobotError> {
        if self
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
        {
            let _ = self.stop();
            return Err(RobotError::Interrupted);
        }
        Ok(())
    }

    /// Robot time in `inbox` (None: no clock yet).
    fn now(&self, inbox: &Inbox) -> Option<Duration> {
        if self.use_clock {
            inbox
                .clock
                .as_ref()
                .and_then(|c| wire::time_from_msg(c.msg).ok())
        } else {
            Some(self.started.elapsed())
        }
    }

    /// Waits until `ready` holds or `deadline` passes; returns the inbox and whether it held.
    fn wait_until<'a>(
        &self,
        mut inbox: MutexGuard<'a, Inbox>,
        deadline: Instant,
        mut ready: impl FnMut(&Self, &mut Inbox) -> bool,
    ) -> Result<(MutexGuard<'a, Inbox>, bool), RobotError> {
        loop {
            if let Some(fault) = inbox.fault.take() {
                return Err(fault);
            }
            if ready(self, &mut inbox) {
                return Ok((inbox, true));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok((inbox, false));
            }
            // Short slices so an interrupt flag is seen promptly.
            let slice = (deadline - now).min(Duration::from_millis(50));
            inbox = self
                .shared
                .1
                .wait_timeout(inbox, slice)
                .unwrap_or_else(|e| e.into_inner())
                .0;
            if self
                .interrupt
                .as_ref()
                .is_some_and(|f| f.load(Ordering::SeqCst))
            {
                return Ok((inbox, false));
            }
        }
    }

    /// The first observation: wait for scan and odometry, decide the time source.
    fn first_contact(&mut self) -> Result<(), RobotError> {
        let deadline = Instant::now() + self.options.connect_timeout;
        let inbox = lock(&self.shared);
        let (inbox, ok) =
            self.wait_until(inbox, deadline, |_, i| i.scan.is_some() && i.odom.is_some())?;
        if !ok {
            let mut missing = Vec::new();
            if inbox.scan.is_none() {
                missing.push(self.keys.key(Topic::Scan));
            }
            if inbox.odom.is_none() {
                missing.push(self.keys.key(Topic::Odom));
            }
            let missing = if missing.is_empty() {
                "data (interrupted)".to_owned()
            } else {
                missing.join(" and ")
            };
            drop(inbox);
            self.check_interrupt()?;
            return Err(RobotError::NoData {
                missing,
                waited: self.options.connect_timeout,
            });
        }
        self.use_clock = match self.options.time {
            TimeSource::Clock => true,
            TimeSource::Wall => false,
            // A lock-step robot has no time but its clock.
            TimeSource::Auto => self.options.lockstep || inbox.clock.is_some(),
        };
        if self.use_clock && inbox.clock.is_none() {
            let deadline = Instant::now() + self.options.timeout;
            let (inbox, ok) = self.wait_until(inbox, deadline, |_, i| i.clock.is_some())?;
            drop(inbox);
            if !ok {
                return Err(RobotError::NoData {
                    missing: self.keys.key(Topic::Clock),
                    waited: self.options.timeout,
                });
            }
        }
        Ok(())
    }

    /// Robot-time age of a message stamped `stamp` (clock) or received at `at` (wall).
    fn age(&self, now: Duration, stamp: Time, at: Instant) -> f64 {
        if self.use_clock {
            let s = convert::time_to_secs_f64(stamp);
            (now.as_secs_f64() - s).max(0.0)
        } else {
            at.elapsed().as_secs_f64()
        }
    }

    fn gone(&self, inbox: &Inbox) -> RobotError {
        let t = self.options.timeout;
        let silent = |at: Option<Instant>| at.is_none_or(|a| a.elapsed() >= t);
        let topic = if self.use_clock && silent(inbox.clock.as_ref().map(|c| c.at)) {
            Topic::Clock
        } else if silent(inbox.odom.as_ref().map(|o| o.at)) {
            Topic::Odom
        } else {
            Topic::Scan
        };
        RobotError::Gone {
            topic: topic.name(),
            waited: t,
        }
    }
}

impl Robot for ZenohRobot {
    type Error = RobotError;

    fn observe(&mut self) -> Result<Observation, RobotError> {
        self.check_interrupt()?;
        if self.last_stamp.is_none() {
            self.first_contact()?;
        }
        let max = self.options.max_age.as_secs_f64();
        let deadline = Instant::now() + self.options.timeout;
        let inbox = lock(&self.shared);
        let fresh = |me: &Self, i: &mut Inbox| {
            let (Some(now), Some(scan), Some(odom)) = (me.now(i), &i.scan, &i.odom) else {
                return false;
            };
            me.age(now, scan.msg.header.stamp, scan.at) <= max
                && me.age(now, odom.msg.header.stamp, odom.at) <= max
        };
        let (inbox, ok) = self.wait_until(inbox, deadline, fresh)?;
        let result = if ok {
            let now = self.now(&inbox).unwrap_or_default();
            let (scan, odom) = (inbox.scan.as_ref(), inbox.odom.as_ref());
            let (Some(scan), Some(odom)) = (scan, odom) else {
                unreachable!("fresh() saw both");
            };
            Ok(wire::observation_from(&scan.msg, &odom.msg, now))
        } else {
            let now = self.now(&inbox);
            let stale = |topic: Topic, stamp: Time, at: Instant| {
                let now = now.unwrap_or_default();
                let age = self.age(now, stamp, at);
                (age > max && at.elapsed() < self.options.timeout).then_some(RobotError::Stale {
                    topic: topic.name(),
                    age,
                    now: now.as_secs_f64(),
                    max,
                })
            };
            let s = inbox
                .scan
                .as_ref()
                .and_then(|r| stale(Topic::Scan, r.msg.header.stamp, r.at));
            let o = inbox
                .odom
                .as_ref()
                .and_then(|r| stale(Topic::Odom, r.msg.header.stamp, r.at));
            Err(o.or(s).unwrap_or_else(|| self.gone(&inbox)))
        };
        drop(inbox);
        self.check_interrupt()?;
        match result {
            Ok(obs) => {
                self.last_stamp = Some(obs.stamp);
                Ok(obs)
            }
            Err(e) => {
                let _ = self.stop();
                Err(e)
            }
        }
    }

    fn command(&mut self, cmd: Twist) -> Result<(), RobotError> {
        self.check_interrupt()?;
        if !cmd.is_finite() {
            let _ = self.stop();
            return Err(RobotError::BadCommand {
                v: cmd.v,
                omega: cmd.omega,
            });
        }
        self.pending = cmd;
        if self.options.lockstep {
            Ok(())
        } else {
            self.publish(cmd)
        }
    }

    fn advance(&mut self, dt: Duration) -> Result<(), RobotError> {
        self.check_interrupt()?;
        if self.options.lockstep {
            self.publish(self.pending)?;
        }
        let from = match self.last_stamp {
            Some(s) => s,
            None => {
                self.first_contact()?;
                let inbox = lock(&self.shared);
                self.now(&inbox).unwrap_or_default()
            }
        };
        let target = from + dt;
        let lockstep = self.options.lockstep;
        let reached = move |me: &Self, i: &mut Inbox| {
            let at_target = |t: Time| wire::time_from_msg(t).is_ok_and(|t| t >= target);
            me.now(i).is_some_and(|n| n >= target)
                && (!lockstep
                    || (i
                        .scan
                        .as_ref()
                        .is_some_and(|s| at_target(s.msg.header.stamp))
                        && i.odom
                            .as_ref()
                            .is_some_and(|o| at_target(o.msg.header.stamp))))
        };
        // On the clock, the robot is gone once `timeout` passes with no clock message; each one
        // moves the deadline. On the wall clock this is a sleep.
        let result = loop {
            let inbox = lock(&self.shared);
            if !self.use_clock {
                let (inbox, _) = self.wait_until(inbox, self.started + target, reached)?;
                drop(inbox);
                break Ok(());
            }
            let last_news = inbox.clock.as_ref().map_or_else(Instant::now, |c| c.at);
            let (inbox, ok) = self.wait_until(inbox, last_news + self.options.timeout, reached)?;
            if ok
                || self
                    .interrupt
                    .as_ref()
                    .is_some_and(|f| f.load(Ordering::SeqCst))
            {
                break Ok(());
            }
            if inbox.clock.as_ref().is_none_or(|c| c.at <= last_news) {
                break Err(self.gone(&inbox));
            }
        };
        self.check_interrupt()?;
        if result.is_err() {
            let _ = self.stop();
        }
        result
    }
}

impl Drop for ZenohRobot {
    fn drop(&mut self) {
        let _ = self.publish(Twist::STOP);
    }
}
