//! CDR: known bytes, typed errors, and no panic on any input.

mod samples;

use appeal_ros::builtin_interfaces::Time;
use appeal_ros::geometry_msgs::{Pose, Twist};
use appeal_ros::nav_msgs::{OccupancyGrid, Odometry, Path};
use appeal_ros::sensor_msgs::LaserScan;
use appeal_ros::std_msgs::Header;
use appeal_ros::tf2_msgs::TFMessage;
use appeal_ros::visualization_msgs::{Marker, MarkerArray};
use appeal_ros::{ByteOrder, CdrError, RosMessage, decode, encode, encode_with};
use proptest::prelude::*;

#[test]
fn time_and_header_have_the_ros2_layout() {
    let t = Time {
        sec: 1,
        nanosec: 0x0102_0304,
    };
    assert_eq!(encode(&t).unwrap(), [0, 1, 0, 0, 1, 0, 0, 0, 4, 3, 2, 1]);
    assert_eq!(
        encode_with(&t, ByteOrder::Big).unwrap(),
        [0, 0, 0, 0, 0, 0, 0, 1, 1, 2, 3, 4]
    );
    let h = Header {
        stamp: t,
        frame_id: "map".into(),
    };
    // Length 4 includes the NUL terminator.
    assert_eq!(
        encode(&h).unwrap(),
        [
            0, 1, 0, 0, 1, 0, 0, 0, 4, 3, 2, 1, 4, 0, 0, 0, b'm', b'a', b'p', 0
        ]
    );
}

#[test]
fn doubles_align_to_8_relative_to_the_body() {
    // Header with "base" (4 + 4 + 4 + 5 = 17 bytes) then float32 fields, then LaserScan's
    // sequences; Pose after a 4-byte field in MapMetaData must be padded to 8.
    let s = samples::build();
    let bytes = encode(&s.map_meta_data).unwrap();
    // Time (8) + f32 (4) + u32 (4) + u32 (4) = 20, padded to 24, then 7 doubles.
    assert_eq!(bytes.len(), 4 + 24 + 7 * 8);
    assert_eq!(&bytes[4 + 20..4 + 24], &[0, 0, 0, 0]);
}

fn roundtrip<M: RosMessage + PartialEq + std::fmt::Debug>(m: &M) {
    for order in [ByteOrder::Little, ByteOrder::Big] {
        let bytes = encode_with(m, order).unwrap();
        assert_eq!(&decode::<M>(&bytes).unwrap(), m, "{}", M::TYPE_NAME);
        // Up to 3 bytes of DDS padding are accepted, 4 are not.
        let mut padded = bytes.clone();
        padded.extend_from_slice(&[0, 0, 0]);
        assert_eq!(&decode::<M>(&padded).unwrap(), m);
        padded.push(0);
        assert!(matches!(
            decode::<M>(&padded),
            Err(CdrError::TrailingBytes { count: 4, .. })
        ));
    }
}

#[test]
fn every_sample_round_trips_in_both_byte_orders() {
    let s = samples::build();
    roundtrip(&s.time);
    roundtrip(&s.header);
    roundtrip(&s.pose_with_covariance);
    roundtrip(&s.twist_with_covariance);
    roundtrip(&s.transform_stamped);
    roundtrip(&s.compressed_image);
    roundtrip(&s.odometry);
    roundtrip(&s.occupancy_grid);
    roundtrip(&s.path);
    roundtrip(&s.clock);
    roundtrip(&s.tf);
    roundtrip(&s.marker_array);
    // LaserScan holds +inf and so compares equal; NaN-free by construction of the sample.
    roundtrip(&s.laser_scan);
}

#[test]
fn bad_input_is_a_typed_error() {
    assert!(matches!(
        decode::<Time>(&[]),
        Err(CdrError::TooShort { len: 0 })
    ));
    assert!(matches!(
        decode::<Time>(&[0, 1, 0]),
        Err(CdrError::TooShort { len: 3 })
    ));
    assert!(matches!(
        decode::<Time>(&[0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]),
        Err(CdrError::BadEncapsulation([0, 2]))
    ));
    // Truncated body.
    let bytes = encode(&samples::build().odometry).unwrap();
    for cut in 4..bytes.len() {
        assert!(
            matches!(
                decode::<Odometry>(&bytes[..cut]),
                Err(CdrError::Invalid { .. })
            ),
            "cut at {cut}"
        );
    }
    // A bool must be 0 or 1; a string must be UTF-8.
    let mut m = encode(&samples::build().marker).unwrap();
    let last = m.len() - 1;
    m[last] = 2;
    assert!(matches!(
        decode::<Marker>(&m),
        Err(CdrError::Invalid { .. })
    ));
    let mut h = encode(&samples::build().header).unwrap();
    h[16] = 0xff;
    assert!(matches!(
        decode::<Header>(&h),
        Err(CdrError::Invalid { .. })
    ));
    // A sequence length far beyond the data fails cleanly (no huge allocation, no panic).
    let mut g = encode(&OccupancyGrid::default()).unwrap();
    let n = g.len();
    g[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        decode::<OccupancyGrid>(&g),
        Err(CdrError::Invalid { .. })
    ));
}

fn arb_f64() -> impl Strategy<Value = f64> {
    // Any bit pattern but NaN (NaN != NaN would fail equality, not the codec).
    any::<f64>().prop_filter("not NaN", |x| !x.is_nan())
}

fn arb_f32() -> impl Strategy<Value = f32> {
    any::<f32>().prop_filter("not NaN", |x| !x.is_nan())
}

fn arb_header() -> impl Strategy<Value = Header> {
    (any::<i32>(), any::<u32>(), ".{0,12}").prop_map(|(sec, nanosec, frame_id)| Header {
        stamp: Time { sec, nanosec },
        frame_id,
    })
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = decode::<Time>(&bytes);
        let _ = decode::<Header>(&bytes);
        let _ = decode::<LaserScan>(&bytes);
        let _ = decode::<Odometry>(&bytes);
        let _ = decode::<OccupancyGrid>(&bytes);
        let _ = decode::<Path>(&bytes);
        let _ = decode::<TFMessage>(&bytes);
        let _ = decode::<Marker>(&bytes);
        let _ = decode::<MarkerArray>(&bytes);
    }

    #[test]
    fn valid_header_then_any_body_never_panics(
        le in any::<bool>(),
        body in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        let mut bytes = vec![0, u8::from(le), 0, 0];
        bytes.extend(body);
        let _ = decode::<LaserScan>(&bytes);
        let _ = decode::<Odometry>(&bytes);
        let _ = decode::<Marker>(&bytes);
        let _ = decode::<MarkerArray>(&bytes);
        let _ = decode::<TFMessage>(&bytes);
    }

    #[test]
    fn truncated_messages_are_errors(cut in 0usize..1000) {
        let bytes = encode(&samples::build().marker_array).unwrap();
        let cut = cut % bytes.len();
        prop_assert!(decode::<MarkerArray>(&bytes[..cut]).is_err());
    }

    #[test]
    fn scans_round_trip(
        header in arb_header(),
        a in arb_f32(), b in arb_f32(),
        ranges in proptest::collection::vec(arb_f32(), 0..40),
        intensities in proptest::collection::vec(arb_f32(), 0..5),
        big in any::<bool>(),
    ) {
        let m = LaserScan {
            header, angle_min: a, angle_max: b, angle_increment: a, time_increment: b,
            scan_time: a, range_min: b, range_max: a, ranges, intensities,
        };
        let order = if big { ByteOrder::Big } else { ByteOrder::Little };
        prop_assert_eq!(decode::<LaserScan>(&encode_with(&m, order).unwrap()).unwrap(), m);
    }

    #[test]
    fn odometry_and_tf_round_trip(
        header in arb_header(), child in ".{0,9}",
        p in proptest::array::uniform7(arb_f64()), cov in proptest::array::uniform32(arb_f64()),
    ) {
        let mut o = Odometry { header: header.clone(), child_frame_id: child.clone(), ..Default::default() };
        o.pose.pose = Pose {
            position: appeal_ros::geometry_msgs::Point { x: p[0], y: p[1], z: p[2] },
            orientation: appeal_ros::geometry_msgs::Quaternion { x: p[3], y: p[4], z: p[5], w: p[6] },
        };
        o.pose.covariance[..32].copy_from_slice(&cov);
        o.twist.covariance[4..].copy_from_slice(&cov);
        o.twist.twist = Twist::default();
        o.twist.twist.angular.z = p[0];
        prop_assert_eq!(decode::<Odometry>(&encode(&o).unwrap()).unwrap(), o);
        let tf = appeal_ros::convert::tf_message(
            header.stamp,
            appeal_core::Pose2::new(p[0].clamp(-1e6, 1e6), 0.0, 0.0),
            appeal_core::Pose2::IDENTITY,
        );
        prop_assert_eq!(decode::<TFMessage>(&encode(&tf).unwrap()).unwrap(), tf);
    }
}
