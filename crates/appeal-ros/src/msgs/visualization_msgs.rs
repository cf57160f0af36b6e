//! `visualization_msgs`: markers for RViz and Foxglove.
//!
//! The Jazzy definition of Marker, which has `texture_resource`, `texture`, `uv_coordinates` and
//! `mesh_file` (rosbags' ROS2_HUMBLE and ROS2_JAZZY stores agree on it). Older distros' Marker
//! lacks those four fields and cannot read these bytes.

use super::builtin_interfaces::{DURATION, Duration};
use super::geometry_msgs::{POINT, POSE, Point, Pose, VECTOR3, Vector3};
use super::sensor_msgs::{COMPRESSED_IMAGE, CompressedImage};
use super::std_msgs::{COLOR_RGBA, ColorRGBA, HEADER, Header};
use serde::{Deserialize, Serialize};

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UVCoordinate {
    pub u: f32,
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`: a mesh sent inline.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker` (Jazzy). `type` and `action` take the constants below.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    #[serde(rename = "type")]
    pub r#type: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRGBA,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRGBA>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UVCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    pub const ARROW: i32 = 0;
    pub const CUBE: i32 = 1;
    pub const SPHERE: i32 = 2;
    pub const CYLINDER: i32 = 3;
    pub const LINE_STRIP: i32 = 4;
    pub const LINE_LIST: i32 = 5;
    pub const CUBE_LIST: i32 = 6;
    pub const SPHERE_LIST: i32 = 7;
    pub const POINTS: i32 = 8;
    pub const TEXT_VIEW_FACING: i32 = 9;
    pub const MESH_RESOURCE: i32 = 10;
    pub const TRIANGLE_LIST: i32 = 11;
    pub const ARROW_STRIP: i32 = 12;
    pub const ADD: i32 = 0;
    pub const MODIFY: i32 = 0;
    pub const DELETE: i32 = 2;
    pub const DELETEALL: i32 = 3;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}

ros_message!(
    UVCoordinate,
    UV_COORDINATE,
    "visualization_msgs/msg/UVCoordinate",
    "float32 u\nfloat32 v\n",
    []
);
ros_message!(
    MeshFile,
    MESH_FILE,
    "visualization_msgs/msg/MeshFile",
    "string filename\nuint8[] data\n",
    []
);
ros_message!(
    Marker,
    MARKER,
    "visualization_msgs/msg/Marker",
    "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n\
     int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n\
     int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n\
     int32 ARROW_STRIP=12\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\
     std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
     geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
     builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
     std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n\
     visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n\
     visualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
    [
        HEADER,
        POSE,
        VECTOR3,
        COLOR_RGBA,
        DURATION,
        POINT,
        COMPRESSED_IMAGE,
        UV_COORDINATE,
        MESH_FILE
    ]
);
ros_message!(
    MarkerArray,
    MARKER_ARRAY,
    "visualization_msgs/msg/MarkerArray",
    "visualization_msgs/Marker[] markers\n",
    [MARKER]
);
