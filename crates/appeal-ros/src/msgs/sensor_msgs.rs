//! `sensor_msgs`: laser scans, and the compressed image a Marker can carry as texture.

use super::std_msgs::{HEADER, Header};
use serde::{Deserialize, Serialize};

/// `sensor_msgs/msg/LaserScan`. Beam `i` points at `angle_min + i·angle_increment` (radians,
/// counter-clockwise from the frame's x axis). Per REP 117 a range of `+inf` is "no return within
/// `range_max`", `-inf` "too close", NaN "no valid measurement".
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    pub header: Header,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}

/// `sensor_msgs/msg/CompressedImage` (`format` e.g. `"png"`, `data` the file bytes).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}

ros_message!(
    LaserScan,
    LASER_SCAN,
    "sensor_msgs/msg/LaserScan",
    "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n\
     float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n\
     float32[] ranges\nfloat32[] intensities\n",
    [HEADER]
);
ros_message!(
    CompressedImage,
    COMPRESSED_IMAGE,
    "sensor_msgs/msg/CompressedImage",
    "std_msgs/Header header\nstring format\nuint8[] data\n",
    [HEADER]
);
