//! Every key expression appeal uses on zenoh, in one place.
//!
//! The format is zenoh-bridge-ros2dds's: a ROS 2 topic `/ns/name` is the key `ns/name` (the
//! topic name without its leading slash), and the bridge's own `namespace` option becomes an
//! optional prefix. So `--namespace bot1` puts the robot's `/cmd_vel` at `bot1/cmd_vel`, as a bridge
//! started with `-n /bot1` would. rmw_zenoh's format (`<domain>/<topic>/<type>/<type hash>`) is
//! not supported: its type hashes could not be checked here against values ROS publishes.

use crate::ZenohError;

/// A ROS 2 topic appeal publishes or subscribes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topic {
    /// `geometry_msgs/msg/Twist`, execution layer → robot.
    CmdVel,
    /// `sensor_msgs/msg/LaserScan`, robot → execution layer.
    Scan,
    /// `nav_msgs/msg/Odometry`, robot → execution layer.
    Odom,
    /// `rosgraph_msgs/msg/Clock`, the robot's (simulated) time.
    Clock,
    /// `tf2_msgs/msg/TFMessage`, `odom → base_link`.
    Tf,
    /// `nav_msgs/msg/OccupancyGrid`, the map.
    Map,
    /// `nav_msgs/msg/Path`, the execution layer's planned path.
    Plan,
    /// `geometry_msgs/msg/PoseStamped`, a navigation goal (RViz/Foxglove "2D goal").
    GoalPose,
}

impl Topic {
    pub const ALL: [Topic; 8] = [
        Topic::CmdVel,
        Topic::Scan,
        Topic::Odom,
        Topic::Clock,
        Topic::Tf,
        Topic::Map,
        Topic::Plan,
        Topic::GoalPose,
    ];

    /// The ROS 2 topic name without namespace or leading slash.
    pub fn name(self) -> &'static str {
        match self {
            Topic::CmdVel => "cmd_vel",
            Topic::Scan => "scan",
            Topic::Odom => "odom",
            Topic::Clock => "clock",
            Topic::Tf => "tf",
            Topic::Map => "map",
            Topic::Plan => "plan",
            Topic::GoalPose => "goal_pose",
        }
    }

    /// The ROS 2 message type carried.
    pub fn type_name(self) -> &'static str {
        use appeal_ros::RosMessage;
        use appeal_ros::{geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, tf2_msgs};
        match self {
            Topic::CmdVel => geometry_msgs::Twist::TYPE_NAME,
            Topic::Scan => sensor_msgs::LaserScan::TYPE_NAME,
            Topic::Odom => nav_msgs::Odometry::TYPE_NAME,
            Topic::Clock => rosgraph_msgs::Clock::TYPE_NAME,
            Topic::Tf => tf2_msgs::TFMessage::TYPE_NAME,
            Topic::Map => nav_msgs::OccupancyGrid::TYPE_NAME,
            Topic::Plan => nav_msgs::Path::TYPE_NAME,
            Topic::GoalPose => geometry_msgs::PoseStamped::TYPE_NAME,
        }
    }
}

/// The key expressions of one robot: the topics under an optional namespace.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Keys {
    namespace: String,
}

impl Keys {
    /// Keys under `namespace` (`""` for none; leading and trailing slashes are dropped, so
    /// `/bot1` and `bot1` are the same). A namespace must be a plain zenoh key: non-empty
    /// chunks of letters, digits, `_` and `-` separated by `/`.
    pub fn new(namespace: &str) -> Result<Self, ZenohError> {
        let ns = namespace.trim_matches('/');
        let ok = ns.is_empty()
            || ns.split('/').all(|chunk| {
                !chunk.is_empty()
                    && chunk
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            });
        if !ok {
            return Err(ZenohError::Namespace(namespace.to_owned()));
        }
        Ok(Keys {
            namespace: ns.to_owned(),
        })
    }

    /// The namespace, without slashes (`""` for none).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The key expression of `topic`.
    pub fn key(&self, topic: Topic) -> String {
        self.under(topic.name())
    }

    /// The key of the remote projection service (`crate::projection`): appeal's own queryable,
    /// not a ROS topic, so under an `appeal/` prefix no bridge uses: `appeal/projection`, or
    /// `bot1/appeal/projection` under a namespace.
    pub fn projection(&self) -> String {
        self.under("appeal/projection")
    }

    fn under(&self, name: &str) -> String {
        if self.namespace.is_empty() {
            name.to_owned()
        } else {
            format!("{}/{}", self.namespace, name)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bridge_format() {
        let plain = Keys::new("").unwrap();
        assert_eq!(plain.key(Topic::CmdVel), "cmd_vel");
        assert_eq!(plain.key(Topic::GoalPose), "goal_pose");
        let ns = Keys::new("/bot1/").unwrap();
        assert_eq!(ns.key(Topic::Scan), "bot1/scan");
        assert_eq!(Keys::new("a/b").unwrap().key(Topic::Tf), "a/b/tf");
        assert_eq!(plain.projection(), "appeal/projection");
        assert_eq!(ns.projection(), "bot1/appeal/projection");
        for t in Topic::ALL {
            assert!(zenoh::key_expr::KeyExpr::try_from(ns.key(t)).is_ok());
        }
    }

    #[test]
    fn bad_namespaces_are_errors() {
        for bad in ["a//b", "a*", "**", "a b", "$x", "a/#"] {
            assert!(Keys::new(bad).is_err(), "{bad}");
        }
    }
}
