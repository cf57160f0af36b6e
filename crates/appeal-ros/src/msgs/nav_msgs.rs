//! `nav_msgs`: odometry, maps and paths.

use super::builtin_interfaces::{TIME, Time};
use super::geometry_msgs::{
    POSE, POSE_STAMPED, POSE_WITH_COVARIANCE, Pose, PoseStamped, PoseWithCovariance,
    TWIST_WITH_COVARIANCE, TwistWithCovariance,
};
use super::std_msgs::{HEADER, Header};
use serde::{Deserialize, Serialize};

/// `nav_msgs/msg/Odometry`: `pose` in `header.frame_id`, `twist` in `child_frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

/// `nav_msgs/msg/MapMetaData`: `origin` is the pose of the corner of cell (0, 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MapMetaData {
    pub map_load_time: Time,
    pub resolution: f32,
    pub width: u32,
    pub height: u32,
    pub origin: Pose,
}

/// `nav_msgs/msg/OccupancyGrid`: row-major, row 0 the one at `info.origin`; `-1` unknown,
/// `0..=100` occupancy probability in percent.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    pub header: Header,
    pub info: MapMetaData,
    pub data: Vec<i8>,
}

/// `nav_msgs/msg/Path`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    pub header: Header,
    pub poses: Vec<PoseStamped>,
}

ros_message!(
    Odometry,
    ODOMETRY,
    "nav_msgs/msg/Odometry",
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n\
     geometry_msgs/TwistWithCovariance twist\n",
    [HEADER, POSE_WITH_COVARIANCE, TWIST_WITH_COVARIANCE]
);
ros_message!(
    MapMetaData,
    MAP_META_DATA,
    "nav_msgs/msg/MapMetaData",
    "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\n\
     geometry_msgs/Pose origin\n",
    [TIME, POSE]
);
ros_message!(
    OccupancyGrid,
    OCCUPANCY_GRID,
    "nav_msgs/msg/OccupancyGrid",
    "std_msgs/Header header\nnav_msgs/MapMetaData info\nint8[] data\n",
    [HEADER, MAP_META_DATA]
);
ros_message!(
    Path,
    PATH,
    "nav_msgs/msg/Path",
    "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
    [HEADER, POSE_STAMPED]
);
