//! Conversions between appeal's types and ROS messages.

use appeal_core::{LaserScan as Scan, Pose2, Twist, Vec2};
use appeal_map::{Cell, Occupancy, OccupancyGrid};
use appeal_ros::builtin_interfaces::Time;
use appeal_ros::convert::*;
use std::f64::consts::PI;
use std::time::Duration;

#[test]
fn time_from_seconds_floors_and_keeps_nanosec_in_range() {
    let t = |s| time_from_secs_f64(s).unwrap();
    assert_eq!(t(0.0), Time { sec: 0, nanosec: 0 });
    assert_eq!(
        t(1.5),
        Time {
            sec: 1,
            nanosec: 500_000_000
        }
    );
    assert_eq!(
        t(-1.7),
        Time {
            sec: -2,
            nanosec: 300_000_000
        }
    );
    // Rounds up to a whole second instead of nanosec = 10⁹.
    assert_eq!(t(2.999_999_999_9), Time { sec: 3, nanosec: 0 });
    assert_eq!(t(-1e-12), Time { sec: 0, nanosec: 0 });
    assert_eq!(t(2_147_483_647.0).sec, i32::MAX);
    assert_eq!(
        time_from_secs_f64(2_147_483_648.0),
        Err(ConvertError::TimeOutOfRange(2_147_483_648.0))
    );
    assert!(time_from_secs_f64(-2_147_483_649.0).is_err());
    assert!(matches!(
        time_from_secs_f64(f64::NAN),
        Err(ConvertError::TimeNotFinite(_))
    ));
    assert!(time_from_secs_f64(f64::INFINITY).is_err());
    for s in [0.001, 12.345_678_9, -3.25, 100_000.000_001] {
        assert!((time_to_secs_f64(t(s)) - s).abs() < 1e-9, "{s}");
    }
}

#[test]
fn time_from_robot_time_is_exact() {
    let d = Duration::new(42, 123_456_789);
    assert_eq!(
        time_from_duration(d).unwrap(),
        Time {
            sec: 42,
            nanosec: 123_456_789
        }
    );
    assert!(time_from_duration(Duration::from_secs(1 << 31)).is_err());
    let r = duration_msg(Duration::from_millis(1500)).unwrap();
    assert_eq!((r.sec, r.nanosec), (1, 500_000_000));
}

#[test]
fn poses_and_twists_round_trip() {
    for theta in [0.0, 0.3, -2.0, PI, -PI + 1e-9, 3.0] {
        let p = Pose2::new(1.0, -2.0, theta);
        let m = pose_msg(p);
        let q = &m.orientation;
        assert!((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0).abs() < 1e-12);
        let back = pose2_from_msg(&m);
        assert_eq!((back.x, back.y), (1.0, -2.0));
        let d = appeal_core::normalize_angle(back.theta - p.theta);
        assert!(d.abs() < 1e-12, "{theta}: {}", back.theta);
    }
    // A quarter turn about z.
    let q = yaw_quaternion(PI / 2.0);
    assert!((q.z - 0.5f64.sqrt()).abs() < 1e-15 && (q.w - 0.5f64.sqrt()).abs() < 1e-15);
    let t = Twist::new(0.4, -0.7);
    let m = twist_msg(t);
    assert_eq!(
        (m.linear.x, m.angular.z, m.linear.y, m.angular.x),
        (0.4, -0.7, 0.0, 0.0)
    );
    assert_eq!(twist_from_msg(&m), t);
}

#[test]
fn laser_misses_become_infinity_and_hits_stay_below_range_max() {
    let scan = Scan {
        angle_min: -1.0,
        angle_increment: 0.5,
        range_max: 8.0,
        ranges: vec![1.25, 8.0, 9.0, f64::INFINITY, f64::NAN, 7.999_999_99],
    };
    let m = laser_scan_msg(&scan, header(Time::default(), BASE_FRAME));
    assert_eq!(m.angle_min, -1.0);
    assert_eq!(m.angle_max, 1.5); // -1 + 5 · 0.5
    assert_eq!((m.range_min, m.range_max), (0.0, 8.0));
    assert_eq!(
        &m.ranges[..5],
        &[
            1.25,
            f32::INFINITY,
            f32::INFINITY,
            f32::INFINITY,
            f32::INFINITY
        ]
    );
    assert!(m.ranges[5] < 8.0, "a hit rounded to f32 must stay a hit");
    let back = laser_scan_from_msg(&m);
    assert_eq!(back.ranges.len(), 6);
    for i in 0..6 {
        assert_eq!(back.is_hit(i), scan.is_hit(i), "beam {i}");
    }
    // ROS readings outside [range_min, range_max] are misses in appeal.
    let mut ros = m.clone();
    ros.range_min = 0.2;
    ros.ranges = vec![0.1, f32::NEG_INFINITY, f32::NAN, 0.2, 8.5];
    let b = laser_scan_from_msg(&ros);
    assert_eq!(
        (0..5).map(|i| b.is_hit(i)).collect::<Vec<_>>(),
        [false, false, false, true, false]
    );
    let empty = laser_scan_msg(&Scan::default(), header(Time::default(), BASE_FRAME));
    assert_eq!((empty.angle_max, empty.ranges.len()), (0.0, 0));
}

#[test]
fn odometry_and_tf_follow_rep_105() {
    let stamp = Time { sec: 5, nanosec: 7 };
    let o = odometry_msg(
        header(stamp, ODOM_FRAME),
        BASE_FRAME,
        Pose2::new(3.0, 4.0, 1.0),
        Twist::new(0.5, 0.2),
    );
    assert_eq!(
        (o.header.frame_id.as_str(), o.child_frame_id.as_str()),
        ("odom", "base_link")
    );
    assert_eq!(o.pose.pose.position.x, 3.0);
    assert_eq!(
        (o.twist.twist.linear.x, o.twist.twist.angular.z),
        (0.5, 0.2)
    );
    let tf = tf_message(stamp, Pose2::new(0.1, 0.0, 0.0), Pose2::new(3.0, 4.0, 1.0));
    let chain: Vec<(&str, &str)> = tf
        .transforms
        .iter()
        .map(|t| (t.header.frame_id.as_str(), t.child_frame_id.as_str()))
        .collect();
    assert_eq!(chain, [("map", "odom"), ("odom", "base_link")]);
    assert!(tf.transforms.iter().all(|t| t.header.stamp == stamp));
    assert_eq!(tf.transforms[1].transform.translation.y, 4.0);
}

#[test]
fn occupancy_grid_round_trips_with_row_zero_at_the_origin() {
    let origin = Pose2::new(-1.0, -0.5, 0.25);
    let mut g = OccupancyGrid::filled(4, 3, 0.25, origin, Occupancy::Free);
    g.set(Cell::new(0, 0), Occupancy::Occupied); // bottom-left, at the origin
    g.set(Cell::new(3, 2), Occupancy::Unknown); // top-right
    g.set_value(Cell::new(1, 2), 42);
    let m = occupancy_grid_msg(&g, header(Time::default(), MAP_FRAME), Time::default()).unwrap();
    assert_eq!(
        (m.info.width, m.info.height, m.info.resolution),
        (4, 3, 0.25)
    );
    assert_eq!(m.data.len(), 12);
    assert_eq!(m.data[0], 100);
    assert_eq!(m.data[11], -1);
    assert_eq!(m.data[2 * 4 + 1], 42);
    assert_eq!(m.info.origin.position.x, -1.0);
    let back = occupancy_grid_from_msg(&m).unwrap();
    assert_eq!(back.data(), g.data());
    assert_eq!(
        (back.width(), back.height(), back.resolution()),
        (4, 3, 0.25)
    );
    assert!((back.origin().theta - 0.25).abs() < 1e-12);
    // The cell under a world point is the same cell on both sides.
    let w = g.to_world(Cell::new(1, 2));
    assert_eq!(back.to_cell(w), Some(Cell::new(1, 2)));

    // 0.05 m narrows to the nearest f32.
    let g = OccupancyGrid::filled(2, 2, 0.05, Pose2::IDENTITY, Occupancy::Free);
    let m = occupancy_grid_msg(&g, header(Time::default(), MAP_FRAME), Time::default()).unwrap();
    assert_eq!(
        occupancy_grid_from_msg(&m).unwrap().resolution(),
        f64::from(0.05f32)
    );

    let mut bad = m.clone();
    bad.data.pop();
    assert!(matches!(
        occupancy_grid_from_msg(&bad),
        Err(ConvertError::GridSizeMismatch { .. })
    ));
    let mut bad = m.clone();
    bad.data[3] = 101;
    assert_eq!(
        occupancy_grid_from_msg(&bad).unwrap_err(),
        ConvertError::BadCellValue {
            index: 3,
            value: 101
        }
    );
    let mut bad = m.clone();
    bad.info.resolution = 0.0;
    assert!(matches!(
        occupancy_grid_from_msg(&bad),
        Err(ConvertError::BadResolution(_))
    ));
    let mut bad = m;
    bad.info.width = u32::MAX;
    bad.info.height = u32::MAX;
    assert!(occupancy_grid_from_msg(&bad).is_err());
}

#[test]
fn path_poses_face_the_next_distinct_point() {
    let pts = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 2.0),
    ];
    let p = path_msg(header(Time::default(), MAP_FRAME), &pts);
    let yaws: Vec<f64> = p
        .poses
        .iter()
        .map(|s| pose2_from_msg(&s.pose).theta)
        .collect();
    let want = [0.0, PI / 2.0, PI / 2.0, PI / 2.0];
    for (y, w) in yaws.iter().zip(want) {
        assert!((y - w).abs() < 1e-12, "{yaws:?}");
    }
    assert!(p.poses.iter().all(|s| s.header.frame_id == "map"));
    assert_eq!(p.poses[3].pose.position.y, 2.0);
    assert!(
        path_msg(header(Time::default(), MAP_FRAME), &[])
            .poses
            .is_empty()
    );
}
