//! Message definitions in MCAP's `ros2msg` schema encoding.
//!
//! A reader that does not know a type (Foxglove, mcap-ros2-support, rosbags) rebuilds its decoder
//! from the recorded schema: the type's `.msg` text, then each type it uses, transitively and once,
//! behind a line of 80 `=` and `MSG: pkg/Type`. We keep each type's text without comments and the
//! dependencies in order of first use (depth first), which is exactly what rosbags'
//! `generate_msgdef(…, ros_version=2)` produces; rosbag2 orders dependencies alphabetically and
//! keeps comments, which readers treat the same.

/// One message type's own definition and the message types its fields use.
#[derive(Debug)]
pub struct MsgSchema {
    /// Full ROS 2 name, e.g. `std_msgs/msg/Header`.
    pub type_name: &'static str,
    /// The `.msg` text (constants, then fields), one line each, every line ending in `\n`.
    pub text: &'static str,
    /// The complex types the fields use, in order of first use in `text`.
    pub deps: &'static [&'static MsgSchema],
}

/// The delimiter line between definitions.
pub const DELIMITER: &str =
    "================================================================================";

impl MsgSchema {
    /// The name as `.msg` files and `MSG:` lines spell it: `std_msgs/Header`.
    pub fn short_name(&self) -> String {
        self.type_name.replacen("/msg/", "/", 1)
    }

    /// The complete `ros2msg` definition: own text, then every dependency once.
    pub fn definition(&self) -> String {
        let mut out = String::from(self.text);
        let mut seen: Vec<&'static str> = vec![self.type_name];
        append_deps(self, &mut seen, &mut out);
        out
    }
}

fn append_deps(schema: &MsgSchema, seen: &mut Vec<&'static str>, out: &mut String) {
    for dep in schema.deps {
        if seen.contains(&dep.type_name) {
            continue;
        }
        seen.push(dep.type_name);
        out.push_str(DELIMITER);
        out.push_str("\nMSG: ");
        out.push_str(&dep.short_name());
        out.push('\n');
        out.push_str(dep.text);
        append_deps(dep, seen, out);
    }
}
