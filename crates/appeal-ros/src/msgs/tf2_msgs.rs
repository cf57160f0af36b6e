//! `tf2_msgs`: the transform tree on `/tf` and `/tf_static`.

use super::geometry_msgs::{TRANSFORM_STAMPED, TransformStamped};
use serde::{Deserialize, Serialize};

/// `tf2_msgs/msg/TFMessage`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}

ros_message!(
    TFMessage,
    TF_MESSAGE,
    "tf2_msgs/msg/TFMessage",
    "geometry_msgs/TransformStamped[] transforms\n",
    [TRANSFORM_STAMPED]
);
