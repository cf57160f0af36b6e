//! `geometry_msgs`: points, orientations, poses, velocities and transforms in 3-D.

use super::std_msgs::{HEADER, Header};
use serde::{Deserialize, Serialize};

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`. The `.msg` default is the identity (w = 1); so is ours.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `geometry_msgs/msg/PoseWithCovariance`: row-major 6×6 covariance over (x, y, z, rot x, rot y,
/// rot z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    #[serde(with = "crate::fixed")]
    pub covariance: [f64; 36],
}

/// `geometry_msgs/msg/Twist`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

/// `geometry_msgs/msg/TwistWithCovariance`: row-major 6×6 covariance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    #[serde(with = "crate::fixed")]
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        PoseWithCovariance {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        TwistWithCovariance {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `geometry_msgs/msg/Transform`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`: the pose of `child_frame_id` in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

const XYZ: &str = "float64 x\nfloat64 y\nfloat64 z\n";

ros_message!(Vector3, VECTOR3, "geometry_msgs/msg/Vector3", XYZ, []);
ros_message!(Point, POINT, "geometry_msgs/msg/Point", XYZ, []);
ros_message!(
    Quaternion,
    QUATERNION,
    "geometry_msgs/msg/Quaternion",
    "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    []
);
ros_message!(
    Pose,
    POSE,
    "geometry_msgs/msg/Pose",
    "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    [POINT, QUATERNION]
);
ros_message!(
    PoseStamped,
    POSE_STAMPED,
    "geometry_msgs/msg/PoseStamped",
    "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
    [HEADER, POSE]
);
ros_message!(
    PoseWithCovariance,
    POSE_WITH_COVARIANCE,
    "geometry_msgs/msg/PoseWithCovariance",
    "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
    [POSE]
);
ros_message!(
    Twist,
    TWIST,
    "geometry_msgs/msg/Twist",
    "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
    [VECTOR3]
);
ros_message!(
    TwistWithCovariance,
    TWIST_WITH_COVARIANCE,
    "geometry_msgs/msg/TwistWithCovariance",
    "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
    [TWIST]
);
ros_message!(
    Transform,
    TRANSFORM,
    "geometry_msgs/msg/Transform",
    "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    [VECTOR3, QUATERNION]
);
ros_message!(
    TransformStamped,
    TRANSFORM_STAMPED,
    "geometry_msgs/msg/TransformStamped",
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    [HEADER, TRANSFORM]
);
