//! ros2msg definitions: each schema lists exactly the complex types its text uses, and the full
//! definition has the rosbag2 layout. (tests/interop.rs compares them with rosbags' text.)

use appeal_ros::schema::DELIMITER;
use appeal_ros::*;

fn all() -> Vec<&'static MsgSchema> {
    use builtin_interfaces as b;
    use geometry_msgs as g;
    use nav_msgs as n;
    use visualization_msgs as v;
    vec![
        &b::TIME,
        &b::DURATION,
        &std_msgs::HEADER,
        &std_msgs::COLOR_RGBA,
        &g::VECTOR3,
        &g::POINT,
        &g::QUATERNION,
        &g::POSE,
        &g::POSE_STAMPED,
        &g::POSE_WITH_COVARIANCE,
        &g::TWIST,
        &g::TWIST_WITH_COVARIANCE,
        &g::TRANSFORM,
        &g::TRANSFORM_STAMPED,
        &sensor_msgs::LASER_SCAN,
        &sensor_msgs::COMPRESSED_IMAGE,
        &n::ODOMETRY,
        &n::MAP_META_DATA,
        &n::OCCUPANCY_GRID,
        &n::PATH,
        &rosgraph_msgs::CLOCK,
        &tf2_msgs::TF_MESSAGE,
        &v::UV_COORDINATE,
        &v::MESH_FILE,
        &v::MARKER,
        &v::MARKER_ARRAY,
    ]
}

/// The complex field types a `.msg` text uses, in order of first use.
fn used_types(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for line in text.lines() {
        let ty = line.split_whitespace().next().unwrap_or("");
        let ty = ty.split('[').next().unwrap_or("");
        if line.contains('=') || !ty.contains('/') {
            continue;
        }
        if !out.iter().any(|t| t == ty) {
            out.push(ty.to_owned());
        }
    }
    out
}

#[test]
fn each_schema_lists_the_types_its_fields_use() {
    for s in all() {
        let deps: Vec<String> = s.deps.iter().map(|d| d.short_name()).collect();
        assert_eq!(deps, used_types(s.text), "{}", s.type_name);
        assert!(
            s.text.ends_with('\n') && !s.text.contains("\n\n"),
            "{}",
            s.type_name
        );
    }
}

#[test]
fn trait_names_match_schemas() {
    assert_eq!(
        sensor_msgs::LaserScan::TYPE_NAME,
        "sensor_msgs/msg/LaserScan"
    );
    assert_eq!(
        <visualization_msgs::Marker as RosMessage>::schema().type_name,
        "visualization_msgs/msg/Marker"
    );
    assert_eq!(tf2_msgs::TFMessage::TYPE_NAME, "tf2_msgs/msg/TFMessage");
}

#[test]
fn full_definition_has_every_dependency_once_behind_a_delimiter() {
    let def = nav_msgs::Odometry::definition();
    assert_eq!(DELIMITER.len(), 80);
    let sections: Vec<&str> = def.split(&format!("{DELIMITER}\n")).collect();
    let names: Vec<&str> = sections[1..]
        .iter()
        .map(|s| s.lines().next().unwrap().strip_prefix("MSG: ").unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ]
    );
    assert!(def.starts_with("std_msgs/Header header\nstring child_frame_id\n"));
    // Vector3 is used twice by Twist, and Point/Vector3 again by Marker: still once each.
    let marker = visualization_msgs::MarkerArray::definition();
    assert_eq!(marker.matches("MSG: geometry_msgs/Point\n").count(), 1);
    assert_eq!(marker.matches("MSG: std_msgs/Header\n").count(), 1);
    assert_eq!(marker.matches(DELIMITER).count(), 12);
}
