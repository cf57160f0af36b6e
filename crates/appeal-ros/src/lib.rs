//! ROS 2 messages for appeal: what MCAP recordings and ROS 2 robots (over zenoh) both speak.
//!
//! * **Types** ([`msgs`]): plain serde structs, one module per ROS package, fields in the order
//!   and of the types of the ROS 2 **Jazzy** `.msg` files. `visualization_msgs/Marker` is Jazzy's
//!   (with `texture_resource`, `texture`, `uv_coordinates`, `mesh_file`); rosbags 0.11.9's Humble
//!   store has the same fields for every type here, and lacks only Marker's constant
//!   `ARROW_STRIP=12`, which is not on the wire.
//! * **CDR** ([`encode`], [`decode`]): ROS 2's wire format is plain CDR behind a 4-byte
//!   encapsulation header. The body is done by `cdr-encoding` (0.11, Atostek: the serializer
//!   RustDDS uses on real DDS traffic, still developed) rather than `cdr` 0.2, older and less
//!   active; `cdr`'s one extra, writing the encapsulation header, is four bytes we write
//!   ourselves (`00 01 00 00`, little endian). We read either byte order. Decoding never panics: short, malformed or trailing input is a
//!   [`CdrError`].
//! * **Definitions** ([`RosMessage::definition`]): the `ros2msg` schema text MCAP stores
//!   (see [`schema`]).
//! * **Conversions** ([`convert`]): appeal's scans, velocities, poses, grids and robot time to
//!   (and where useful from) ROS messages, with ROS conventions: REP 103 frames (x forward, y left,
//!   yaw counter-clockwise), REP 105 frame names `map` → `odom` → `base_link`, REP 117 ranges.
//!
//! Checked byte for byte against rosbags (an independent Python implementation) by
//! `tests/interop.rs` and `scripts/interop/check_ros_messages.py`.

mod cdr;
pub mod convert;
mod fixed;
pub mod msgs;
pub mod schema;

pub use cdr::{
    ByteOrder, CDR_BE, CDR_LE, CdrError, ENCAPSULATION_LEN, byte_order, decode, encode, encode_with,
};
pub use msgs::{
    builtin_interfaces, geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs,
    visualization_msgs,
};
pub use schema::MsgSchema;

use serde::Serialize;
use serde::de::DeserializeOwned;

/// A ROS 2 message type: its name, its definition, and (through serde) its CDR layout.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// The full ROS 2 type name, e.g. `sensor_msgs/msg/LaserScan`.
    const TYPE_NAME: &'static str;

    /// The type's own definition and its dependencies.
    fn schema() -> &'static MsgSchema;

    /// The complete `ros2msg` definition, as an MCAP schema record carries it.
    fn definition() -> String {
        Self::schema().definition()
    }
}
