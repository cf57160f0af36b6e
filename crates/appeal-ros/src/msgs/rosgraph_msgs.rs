//! `rosgraph_msgs`: the simulated clock on `/clock`.

use super::builtin_interfaces::{TIME, Time};
use serde::{Deserialize, Serialize};

/// `rosgraph_msgs/msg/Clock`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

ros_message!(
    Clock,
    CLOCK,
    "rosgraph_msgs/msg/Clock",
    "builtin_interfaces/Time clock\n",
    [TIME]
);
