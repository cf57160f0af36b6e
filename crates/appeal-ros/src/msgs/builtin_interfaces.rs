//! `builtin_interfaces`: time stamps and durations.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: `sec + nanosec·10⁻⁹` seconds, `nanosec` in `[0, 10⁹)`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

/// `builtin_interfaces/msg/Duration`: `sec + nanosec·10⁻⁹` seconds, `nanosec` in `[0, 10⁹)`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

ros_message!(
    Time,
    TIME,
    "builtin_interfaces/msg/Time",
    "int32 sec\nuint32 nanosec\n",
    []
);
ros_message!(
    Duration,
    DURATION,
    "builtin_interfaces/msg/Duration",
    "int32 sec\nuint32 nanosec\n",
    []
);
