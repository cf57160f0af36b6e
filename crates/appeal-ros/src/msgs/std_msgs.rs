//! `std_msgs`: the header every stamped message starts with, and colours.

use super::builtin_interfaces::{TIME, Time};
use serde::{Deserialize, Serialize};

/// `std_msgs/msg/Header` (ROS 2: no `seq`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `std_msgs/msg/ColorRGBA`, components in `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

ros_message!(
    Header,
    HEADER,
    "std_msgs/msg/Header",
    "builtin_interfaces/Time stamp\nstring frame_id\n",
    [TIME]
);
ros_message!(
    ColorRGBA,
    COLOR_RGBA,
    "std_msgs/msg/ColorRGBA",
    "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    []
);
