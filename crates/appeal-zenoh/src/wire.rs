//! An observation as the messages a ROS 2 robot publishes, and back.
//!
//! A robot publishes, per step: `clock` (first, so a subscriber that sees a scan already knows
//! the time it belongs to), `scan` in `base_link`, `odom` (`odom` → `base_link`, with the
//! measured velocity) and `tf` (`odom → base_link`). The execution layer rebuilds an
//! [`Observation`] from them. The round trip is not the identity: ranges narrow to `f32`, the
//! heading goes through a quaternion, and events are dropped (ROS 2 has no bumper message), so
//! [`RosWire`] runs an in-process robot through the same bytes for a like-for-like comparison.

use crate::ZenohError;
use appeal_core::{Observation, Robot, Twist};
use appeal_ros::builtin_interfaces::Time;
use appeal_ros::convert::{
    self, BASE_FRAME, ConvertError, ODOM_FRAME, header, laser_scan_from_msg, laser_scan_msg,
    odometry_msg, pose2_from_msg, twist_from_msg,
};
use appeal_ros::geometry_msgs::Twist as RosTwist;
use appeal_ros::nav_msgs::Odometry;
use appeal_ros::rosgraph_msgs::Clock;
use appeal_ros::sensor_msgs::LaserScan as RosScan;
use appeal_ros::tf2_msgs::TFMessage;
use appeal_ros::{CdrError, RosMessage};
use std::time::Duration;
use thiserror::Error;

/// The messages of one robot step.
#[derive(Clone, Debug, PartialEq)]
pub struct StateMsgs {
    pub clock: Clock,
    pub scan: RosScan,
    pub odom: Odometry,
    pub tf: TFMessage,
}

/// The same, as CDR bytes (with the encapsulation header), in publishing order.
#[derive(Clone, Debug, PartialEq)]
pub struct StateBytes {
    pub clock: Vec<u8>,
    pub scan: Vec<u8>,
    pub odom: Vec<u8>,
    pub tf: Vec<u8>,
}

/// Why an observation could not go on the wire or come back from it.
#[derive(Debug, Error)]
pub enum WireError {
    #[error(transparent)]
    Convert(#[from] ConvertError),
    #[error("{type_name}: {source}")]
    Cdr {
        type_name: &'static str,
        source: CdrError,
    },
    #[error("robot time {0:.3} s is before the robot's epoch")]
    NegativeTime(f64),
}

/// A robot time as a ROS time.
pub fn time_msg(t: Duration) -> Result<Time, ConvertError> {
    convert::time_from_duration(t)
}

/// A ROS time as robot time (an error before zero).
pub fn time_from_msg(t: Time) -> Result<Duration, WireError> {
    u64::try_from(t.sec)
        .map(|s| Duration::new(s, t.nanosec.min(999_999_999)))
        .map_err(|_| WireError::NegativeTime(convert::time_to_secs_f64(t)))
}

/// The messages of `obs`.
pub fn state_msgs(obs: &Observation) -> Result<StateMsgs, ConvertError> {
    let stamp = time_msg(obs.stamp)?;
    let odom = odometry_msg(
        header(stamp, ODOM_FRAME),
        BASE_FRAME,
        obs.odometry,
        obs.velocity,
    );
    let tf = TFMessage {
        transforms: vec![convert::transform_stamped(
            header(stamp, ODOM_FRAME),
            BASE_FRAME,
            obs.odometry,
        )],
    };
    Ok(StateMsgs {
        clock: convert::clock_msg(stamp),
        scan: laser_scan_msg(&obs.scan, header(stamp, BASE_FRAME)),
        odom,
        tf,
    })
}

/// CDR (little endian, as ROS 2 on x86 and ARM writes it) of a message.
pub fn encode<M: RosMessage>(msg: &M) -> Result<Vec<u8>, WireError> {
    appeal_ros::encode(msg).map_err(|source| WireError::Cdr {
        type_name: M::TYPE_NAME,
        source,
    })
}

/// A message from CDR bytes.
pub fn decode<M: RosMessage>(bytes: &[u8]) -> Result<M, WireError> {
    appeal_ros::decode(bytes).map_err(|source| WireError::Cdr {
        type_name: M::TYPE_NAME,
        source,
    })
}

/// The bytes of `obs`.
pub fn state_bytes(obs: &Observation) -> Result<StateBytes, WireError> {
    let m = state_msgs(obs)?;
    Ok(StateBytes {
        clock: encode(&m.clock)?,
        scan: encode(&m.scan)?,
        odom: encode(&m.odom)?,
        tf: encode(&m.tf)?,
    })
}

/// The observation the execution layer sees from a scan and odometry at robot time `stamp`.
pub fn observation_from(scan: &RosScan, odom: &Odometry, stamp: Duration) -> Observation {
    Observation {
        stamp,
        odometry: pose2_from_msg(&odom.pose.pose),
        velocity: twist_from_msg(&odom.twist.twist),
        scan: laser_scan_from_msg(scan),
        events: Vec::new(),
    }
}

/// An observation through the wire: encoded, decoded, converted back.
pub fn round_trip(obs: &Observation) -> Result<Observation, WireError> {
    let b = state_bytes(obs)?;
    let clock: Clock = decode(&b.clock)?;
    let scan: RosScan = decode(&b.scan)?;
    let odom: Odometry = decode(&b.odom)?;
    Ok(observation_from(&scan, &odom, time_from_msg(clock.clock)?))
}

/// cmd_vel bytes of a command.
pub fn cmd_vel_bytes(cmd: Twist) -> Result<Vec<u8>, WireError> {
    encode(&convert::twist_msg(cmd))
}

/// A command from cmd_vel bytes (a non-finite twist is an error: it must not reach the motors).
pub fn cmd_vel_from_bytes(bytes: &[u8]) -> Result<Twist, WireError> {
    let msg: RosTwist = decode(bytes)?;
    Ok(twist_from_msg(&msg))
}

/// An in-process robot whose observations and commands go through the same bytes and
/// conversions as over zenoh: the reference an over-zenoh run is compared with.
pub struct RosWire<R>(pub R);

/// [`RosWire`]'s error: the robot's or the wire's.
#[derive(Debug, Error)]
pub enum RosWireError<E: std::error::Error + 'static> {
    #[error(transparent)]
    Robot(E),
    #[error(transparent)]
    Wire(#[from] WireError),
}

impl<R: Robot> Robot for RosWire<R> {
    type Error = RosWireError<R::Error>;

    fn observe(&mut self) -> Result<Observation, Self::Error> {
        let obs = self.0.observe().map_err(RosWireError::Robot)?;
        Ok(round_trip(&obs)?)
    }

    fn command(&mut self, cmd: Twist) -> Result<(), Self::Error> {
        let cmd = cmd_vel_from_bytes(&cmd_vel_bytes(cmd)?)?;
        self.0.command(cmd).map_err(RosWireError::Robot)
    }

    fn advance(&mut self, dt: Duration) -> Result<(), Self::Error> {
        self.0.advance(dt).map_err(RosWireError::Robot)
    }
}

impl From<WireError> for ZenohError {
    fn from(e: WireError) -> Self {
        ZenohError::Encode {
            topic: "state",
            message: e.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_core::{LaserScan, Pose2};

    fn obs() -> Observation {
        Observation {
            stamp: Duration::from_millis(12_300),
            odometry: Pose2::new(1.5, -2.0, 0.7),
            velocity: Twist::new(0.3, -0.1),
            scan: LaserScan {
                angle_min: -1.0,
                angle_increment: 0.5,
                range_max: 8.0,
                ranges: vec![1.0, f64::INFINITY, 7.99, 8.5, 0.25],
            },
            events: vec![appeal_core::RobotEvent::Collision],
        }
    }

    #[test]
    fn round_trip_keeps_what_ros_can_say() {
        let o = obs();
        let back = round_trip(&o).unwrap();
        assert_eq!(back.stamp, o.stamp);
        assert_eq!(back.velocity, o.velocity);
        assert!((back.odometry.theta - o.odometry.theta).abs() < 1e-12);
        assert_eq!(
            (back.odometry.x, back.odometry.y),
            (o.odometry.x, o.odometry.y)
        );
        assert!(back.events.is_empty(), "ROS 2 has no bumper message");
        assert_eq!(back.scan.ranges.len(), 5);
        assert!(back.scan.is_hit(0) && !back.scan.is_hit(1) && !back.scan.is_hit(3));
        assert_eq!(back.scan.ranges[4], f64::from(0.25f32));
        // A second trip changes nothing: the first one already did all the narrowing.
        assert_eq!(round_trip(&back).unwrap(), back);
    }

    #[test]
    fn malformed_bytes_are_errors() {
        assert!(cmd_vel_from_bytes(&[0, 1, 0, 0, 1, 2]).is_err());
        assert!(cmd_vel_from_bytes(&[]).is_err());
        let t = cmd_vel_bytes(Twist::new(0.5, 0.25)).unwrap();
        assert_eq!(cmd_vel_from_bytes(&t).unwrap(), Twist::new(0.5, 0.25));
        assert!(
            time_from_msg(Time {
                sec: -1,
                nanosec: 0
            })
            .is_err()
        );
    }
}
