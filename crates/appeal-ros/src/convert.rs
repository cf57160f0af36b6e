//! Conversions between appeal's types and ROS 2 messages.
//!
//! Conventions: REP 103 (x forward, y left, yaw counter-clockwise; appeal uses the same), REP 105
//! frames (`map` → `odom` → `base_link`), REP 117 laser ranges. appeal's laser sits at the robot's
//! centre facing forward, so its scans are stamped in `base_link`.
//!
//! Laser ranges: appeal says "no return" with any range that is not finite or is `range_max` or
//! more; ROS (REP 117) says it with `+inf`. So a miss becomes `+inf`, a hit its range as `f32`
//! (kept just under `range_max`, so rounding to `f32` never turns a hit into a miss). Back from
//! ROS, every reading outside `[range_min, range_max]` (NaN, ±inf, too close) is a miss.
//!
//! Grids: appeal's `OccupancyGrid` already keeps ROS values (−1, 0..=100) row-major with row 0 at
//! the origin (bottom) row, as `nav_msgs/OccupancyGrid` and map_server do, so cells copy straight
//! across; only the resolution narrows to `f32`.

use crate::builtin_interfaces::{Duration as RosDuration, Time};
use crate::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Transform, TransformStamped,
    Twist as RosTwist, TwistWithCovariance, Vector3,
};
use crate::nav_msgs::{MapMetaData, OccupancyGrid as RosGrid, Odometry, Path};
use crate::rosgraph_msgs::Clock;
use crate::sensor_msgs::LaserScan as RosScan;
use crate::std_msgs::Header;
use crate::tf2_msgs::TFMessage;
use appeal_core::{LaserScan, Pose2, Twist, Vec2};
use appeal_map::{GridGeometry, OccupancyGrid};
use thiserror::Error;

/// REP 105 frame names.
pub const MAP_FRAME: &str = "map";
pub const ODOM_FRAME: &str = "odom";
pub const BASE_FRAME: &str = "base_link";

/// Why a value has no ROS (or appeal) counterpart.
#[derive(Debug, Error, PartialEq)]
pub enum ConvertError {
    #[error("time {0} s is not finite")]
    TimeNotFinite(f64),
    #[error("time {0} s is outside the range of builtin_interfaces/Time (int32 seconds)")]
    TimeOutOfRange(f64),
    #[error("grid of {width}×{height} cells does not fit nav_msgs/OccupancyGrid (uint32 sizes)")]
    GridTooLarge { width: usize, height: usize },
    #[error("grid resolution {0} m is not a positive finite float32")]
    BadResolution(f64),
    #[error("map origin is not finite")]
    BadOrigin,
    #[error("OccupancyGrid has {len} cells, but its info says {width}×{height}")]
    GridSizeMismatch { len: usize, width: u32, height: u32 },
    #[error("OccupancyGrid cell {index} has value {value}, outside -1..=100")]
    BadCellValue { index: usize, value: i8 },
}

/// A ROS time from seconds: `sec` is the floor, `nanosec` in `[0, 10⁹)` (−1.7 s is
/// `{sec: −2, nanosec: 3·10⁸}`), rounded to the nearest nanosecond.
pub fn time_from_secs_f64(secs: f64) -> Result<Time, ConvertError> {
    if !secs.is_finite() {
        return Err(ConvertError::TimeNotFinite(secs));
    }
    let whole = secs.floor();
    let mut nanos = ((secs - whole) * 1e9).round() as u64;
    let mut sec = whole;
    if nanos >= 1_000_000_000 {
        nanos -= 1_000_000_000;
        sec += 1.0;
    }
    if !(f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&sec) {
        return Err(ConvertError::TimeOutOfRange(secs));
    }
    Ok(Time {
        sec: sec as i32,
        nanosec: nanos as u32,
    })
}

/// A ROS time from appeal's robot time (a duration since the robot started), exactly.
pub fn time_from_duration(d: std::time::Duration) -> Result<Time, ConvertError> {
    let sec =
        i32::try_from(d.as_secs()).map_err(|_| ConvertError::TimeOutOfRange(d.as_secs_f64()))?;
    Ok(Time {
        sec,
        nanosec: d.subsec_nanos(),
    })
}

/// A ROS duration from a [`std::time::Duration`], exactly.
pub fn duration_msg(d: std::time::Duration) -> Result<RosDuration, ConvertError> {
    let t = time_from_duration(d)?;
    Ok(RosDuration {
        sec: t.sec,
        nanosec: t.nanosec,
    })
}

/// Seconds of a ROS time (negative before the epoch).
pub fn time_to_secs_f64(t: Time) -> f64 {
    f64::from(t.sec) + f64::from(t.nanosec) * 1e-9
}

/// A header.
pub fn header(stamp: Time, frame_id: &str) -> Header {
    Header {
        stamp,
        frame_id: frame_id.to_owned(),
    }
}

/// The quaternion of a rotation by `yaw` about z.
pub fn yaw_quaternion(yaw: f64) -> Quaternion {
    let (s, c) = (yaw / 2.0).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

/// The yaw (rotation about z) of a quaternion, in (−π, π]; roll and pitch are dropped.
pub fn quaternion_yaw(q: &Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}

/// A planar pose as a 3-D pose at z = 0.
pub fn pose_msg(p: Pose2) -> Pose {
    Pose {
        position: Point {
            x: p.x,
            y: p.y,
            z: 0.0,
        },
        orientation: yaw_quaternion(p.theta),
    }
}

/// The planar part of a pose (x, y, yaw).
pub fn pose2_from_msg(p: &Pose) -> Pose2 {
    Pose2::new(p.position.x, p.position.y, quaternion_yaw(&p.orientation))
}

/// A velocity as a ROS twist: `linear.x = v`, `angular.z = omega`.
pub fn twist_msg(t: Twist) -> RosTwist {
    RosTwist {
        linear: Vector3 {
            x: t.v,
            y: 0.0,
            z: 0.0,
        },
        angular: Vector3 {
            x: 0.0,
            y: 0.0,
            z: t.omega,
        },
    }
}

/// The differential-drive part of a ROS twist (`linear.x`, `angular.z`).
pub fn twist_from_msg(t: &RosTwist) -> Twist {
    Twist::new(t.linear.x, t.angular.z)
}

/// A laser scan in ROS form (`range_min` 0, no intensities, an instantaneous sweep).
pub fn laser_scan_msg(scan: &LaserScan, header: Header) -> RosScan {
    let range_max = scan.range_max as f32;
    let ranges = (0..scan.ranges.len())
        .map(|i| {
            if scan.is_hit(i) {
                (scan.ranges[i] as f32).min(range_max.next_down())
            } else {
                f32::INFINITY
            }
        })
        .collect::<Vec<_>>();
    let last = ranges.len().saturating_sub(1) as f64;
    RosScan {
        header,
        angle_min: scan.angle_min as f32,
        angle_max: (scan.angle_min + last * scan.angle_increment) as f32,
        angle_increment: scan.angle_increment as f32,
        time_increment: 0.0,
        scan_time: 0.0,
        range_min: 0.0,
        range_max,
        ranges,
        intensities: Vec::new(),
    }
}

/// A ROS scan as appeal's: invalid readings become `+inf` (no return).
pub fn laser_scan_from_msg(msg: &RosScan) -> LaserScan {
    let ranges = msg
        .ranges
        .iter()
        .map(|&r| {
            if r >= msg.range_min && r <= msg.range_max {
                f64::from(r)
            } else {
                f64::INFINITY
            }
        })
        .collect();
    LaserScan {
        angle_min: f64::from(msg.angle_min),
        angle_increment: f64::from(msg.angle_increment),
        range_max: f64::from(msg.range_max),
        ranges,
    }
}

/// Odometry: `pose` in `header.frame_id` (normally `odom`), `velocity` in the robot frame
/// `child_frame_id` (normally `base_link`); covariances all zero ("unknown").
pub fn odometry_msg(
    header: Header,
    child_frame_id: &str,
    pose: Pose2,
    velocity: Twist,
) -> Odometry {
    Odometry {
        header,
        child_frame_id: child_frame_id.to_owned(),
        pose: PoseWithCovariance {
            pose: pose_msg(pose),
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance {
            twist: twist_msg(velocity),
            covariance: [0.0; 36],
        },
    }
}

/// The transform that places frame `child_frame_id` at `pose` in `header.frame_id`.
pub fn transform_stamped(header: Header, child_frame_id: &str, pose: Pose2) -> TransformStamped {
    TransformStamped {
        header,
        child_frame_id: child_frame_id.to_owned(),
        transform: Transform {
            translation: Vector3 {
                x: pose.x,
                y: pose.y,
                z: 0.0,
            },
            rotation: yaw_quaternion(pose.theta),
        },
    }
}

/// `/tf` for the REP 105 chain: `map → odom` (the localisation's correction) and
/// `odom → base_link` (the odometry pose).
pub fn tf_message(stamp: Time, map_to_odom: Pose2, odom_to_base: Pose2) -> TFMessage {
    TFMessage {
        transforms: vec![
            transform_stamped(header(stamp, MAP_FRAME), ODOM_FRAME, map_to_odom),
            transform_stamped(header(stamp, ODOM_FRAME), BASE_FRAME, odom_to_base),
        ],
    }
}

/// appeal's grid as `nav_msgs/OccupancyGrid` (cells copied as they are, see the module docs).
pub fn occupancy_grid_msg(
    grid: &OccupancyGrid,
    header: Header,
    map_load_time: Time,
) -> Result<RosGrid, ConvertError> {
    let too_large = || ConvertError::GridTooLarge {
        width: grid.width(),
        height: grid.height(),
    };
    let width = u32::try_from(grid.width()).map_err(|_| too_large())?;
    let height = u32::try_from(grid.height()).map_err(|_| too_large())?;
    let resolution = grid.resolution() as f32;
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(ConvertError::BadResolution(grid.resolution()));
    }
    Ok(RosGrid {
        header,
        info: MapMetaData {
            map_load_time,
            resolution,
            width,
            height,
            origin: pose_msg(grid.origin()),
        },
        data: grid.data().to_vec(),
    })
}

/// A `nav_msgs/OccupancyGrid` as appeal's grid (the origin's roll and pitch are dropped).
pub fn occupancy_grid_from_msg(msg: &RosGrid) -> Result<OccupancyGrid, ConvertError> {
    let info = &msg.info;
    let resolution = f64::from(info.resolution);
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(ConvertError::BadResolution(resolution));
    }
    let origin = pose2_from_msg(&info.origin);
    if !origin.is_finite() {
        return Err(ConvertError::BadOrigin);
    }
    let (width, height) = (info.width as usize, info.height as usize);
    if width.checked_mul(height) != Some(msg.data.len()) {
        return Err(ConvertError::GridSizeMismatch {
            len: msg.data.len(),
            width: info.width,
            height: info.height,
        });
    }
    if let Some((index, &value)) = msg
        .data
        .iter()
        .enumerate()
        .find(|(_, v)| !(-1..=100).contains(*v))
    {
        return Err(ConvertError::BadCellValue { index, value });
    }
    let geometry = GridGeometry {
        width,
        height,
        resolution,
        origin,
    };
    // Every condition from_ros checks was checked above.
    OccupancyGrid::from_ros(geometry, msg.data.clone()).ok_or(ConvertError::BadOrigin)
}

/// A path through `points`, each pose facing the next distinct point (the last one keeps the
/// heading it arrived with; a single point faces +x). Every pose carries `header`.
pub fn path_msg(header: Header, points: &[Vec2]) -> Path {
    let mut poses = Vec::with_capacity(points.len());
    let mut yaw = 0.0;
    for (i, p) in points.iter().enumerate() {
        if let Some(next) = points[i + 1..].iter().find(|q| *q != p) {
            yaw = (*next - *p).angle();
        } else if i == 0 {
            yaw = 0.0;
        }
        poses.push(PoseStamped {
            header: header.clone(),
            pose: pose_msg(Pose2::new(p.x, p.y, yaw)),
        });
    }
    Path { header, poses }
}

/// `/clock`.
pub fn clock_msg(t: Time) -> Clock {
    Clock { clock: t }
}
