//! ROS 2 message types, one module per ROS package, fields in the order and of the types of the
//! Jazzy `.msg` files (Humble's are the same for every type here; see the crate docs on Marker).
//!
//! Plain data: the struct is the wire layout, CDR follows field order. `float32` is `f32`, arrays
//! `T[]` are `Vec<T>`, `T[N]` is `[T; N]`.

/// Implements [`crate::RosMessage`] and defines the type's [`crate::MsgSchema`] static.
macro_rules! ros_message {
    ($ty:ident, $schema:ident, $name:literal, $text:expr, [$($dep:path),* $(,)?]) => {
        #[doc = concat!("The definition of `", $name, "`.")]
        pub static $schema: $crate::MsgSchema = $crate::MsgSchema {
            type_name: $name,
            text: $text,
            deps: &[$(&$dep),*],
        };
        impl $crate::RosMessage for $ty {
            const TYPE_NAME: &'static str = $name;
            fn schema() -> &'static $crate::MsgSchema {
                &$schema
            }
        }
    };
}

pub mod builtin_interfaces;
pub mod geometry_msgs;
pub mod nav_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod visualization_msgs;
