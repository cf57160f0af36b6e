//! One message of every type, with values that exercise the layout: odd string lengths (padding
//! before the next field), non-ASCII text, negative numbers, `true` booleans, +inf ranges, and
//! f64 fields after 4-byte ones (8-byte alignment). Most come from the conversions, so the interop
//! check covers them too.

use appeal_core::{LaserScan as Scan, Pose2, Twist as AppealTwist, Vec2};
use appeal_map::{Cell, Occupancy, OccupancyGrid as Grid};
use appeal_ros::builtin_interfaces::{Duration, Time};
use appeal_ros::convert;
use appeal_ros::geometry_msgs::*;
use appeal_ros::nav_msgs::{MapMetaData, OccupancyGrid, Odometry, Path};
use appeal_ros::rosgraph_msgs::Clock;
use appeal_ros::sensor_msgs::{CompressedImage, LaserScan};
use appeal_ros::std_msgs::{ColorRGBA, Header};
use appeal_ros::tf2_msgs::TFMessage;
use appeal_ros::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};

// Each test binary reads only some of the samples.
#[allow(dead_code)]
pub struct Samples {
    pub time: Time,
    pub duration: Duration,
    pub header: Header,
    pub color: ColorRGBA,
    pub vector3: Vector3,
    pub point: Point,
    pub quaternion: Quaternion,
    pub pose: Pose,
    pub pose_stamped: PoseStamped,
    pub pose_with_covariance: PoseWithCovariance,
    pub twist: Twist,
    pub twist_with_covariance: TwistWithCovariance,
    pub transform: Transform,
    pub transform_stamped: TransformStamped,
    pub laser_scan: LaserScan,
    pub compressed_image: CompressedImage,
    pub odometry: Odometry,
    pub map_meta_data: MapMetaData,
    pub occupancy_grid: OccupancyGrid,
    pub path: Path,
    pub clock: Clock,
    pub tf: TFMessage,
    pub uv: UVCoordinate,
    pub mesh_file: MeshFile,
    pub marker: Marker,
    pub marker_array: MarkerArray,
}

fn covariance(k: f64) -> [f64; 36] {
    std::array::from_fn(|i| if i % 7 == 0 { k } else { -(i as f64) / 8.0 })
}

pub fn build() -> Samples {
    let time = convert::time_from_secs_f64(12.345_678_9).unwrap();
    let duration = convert::duration_msg(std::time::Duration::new(3, 250_000_000)).unwrap();
    let header = convert::header(time, "base"); // 5 bytes with NUL: 3 bytes of padding follow
    let pose = convert::pose_msg(Pose2::new(1.5, -2.25, 2.0));
    let twist = convert::twist_msg(AppealTwist::new(0.4, -0.7));
    let scan = Scan {
        angle_min: -std::f64::consts::FRAC_PI_2,
        angle_increment: std::f64::consts::PI / 6.0,
        range_max: 8.0,
        ranges: vec![1.25, 8.0, f64::INFINITY, 0.3, f64::NAN, 7.999_999_9, 3.0],
    };
    let laser_scan = convert::laser_scan_msg(&scan, convert::header(time, convert::BASE_FRAME));
    let mut grid = Grid::filled(5, 3, 0.05, Pose2::new(-1.0, -0.5, 0.3), Occupancy::Free);
    grid.set(Cell::new(0, 0), Occupancy::Occupied);
    grid.set(Cell::new(4, 2), Occupancy::Unknown);
    grid.set_value(Cell::new(2, 1), 65);
    let occupancy_grid = convert::occupancy_grid_msg(
        &grid,
        convert::header(time, convert::MAP_FRAME),
        Time { sec: 1, nanosec: 2 },
    )
    .unwrap();
    let odometry = convert::odometry_msg(
        convert::header(time, convert::ODOM_FRAME),
        convert::BASE_FRAME,
        Pose2::new(3.0, 4.0, -1.0),
        AppealTwist::new(0.5, 0.25),
    );
    let tf = convert::tf_message(time, Pose2::new(0.1, 0.2, 0.05), Pose2::new(3.0, 4.0, -1.0));
    let path = convert::path_msg(
        convert::header(time, convert::MAP_FRAME),
        &[
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 3.0),
        ],
    );
    let color = ColorRGBA {
        r: 0.1,
        g: 0.2,
        b: 0.3,
        a: 1.0,
    };
    let compressed_image = CompressedImage {
        header: convert::header(time, "camera"),
        format: "png".into(),
        data: vec![0x89, b'P', b'N', b'G', 0, 255],
    };
    let uv = UVCoordinate { u: 0.25, v: -0.75 };
    let mesh_file = MeshFile {
        filename: "robot.stl".into(),
        data: vec![1, 2, 3],
    };
    let marker = Marker {
        header: convert::header(time, "map"),
        ns: "plan".into(),
        id: -7,
        r#type: Marker::LINE_STRIP,
        action: Marker::ADD,
        pose,
        scale: Vector3 {
            x: 0.05,
            y: 0.0,
            z: 0.0,
        },
        color,
        lifetime: duration,
        frame_locked: true,
        points: vec![
            Point {
                x: 1.0,
                y: 2.0,
                z: 0.0,
            },
            Point {
                x: -1.0,
                y: 0.5,
                z: 0.25,
            },
        ],
        colors: vec![color, ColorRGBA::default()],
        texture_resource: "é".into(),
        texture: compressed_image.clone(),
        uv_coordinates: vec![uv],
        text: "Gang zum Büro 3".into(),
        mesh_resource: String::new(),
        mesh_file: mesh_file.clone(),
        mesh_use_embedded_materials: true,
    };
    let mut second = marker.clone();
    second.id = 8;
    second.r#type = Marker::TEXT_VIEW_FACING;
    second.points.clear();
    Samples {
        time,
        duration,
        header: header.clone(),
        color,
        vector3: Vector3 {
            x: 1e-300,
            y: -0.0,
            z: 6.02e23,
        },
        point: Point {
            x: -3.5,
            y: 0.125,
            z: 9.0,
        },
        quaternion: convert::yaw_quaternion(-2.5),
        pose,
        pose_stamped: PoseStamped {
            header: header.clone(),
            pose,
        },
        pose_with_covariance: PoseWithCovariance {
            pose,
            covariance: covariance(0.01),
        },
        twist,
        twist_with_covariance: TwistWithCovariance {
            twist,
            covariance: covariance(0.5),
        },
        transform: tf.transforms[0].transform,
        transform_stamped: tf.transforms[1].clone(),
        laser_scan,
        compressed_image,
        odometry,
        map_meta_data: occupancy_grid.info,
        occupancy_grid,
        path,
        clock: convert::clock_msg(time),
        tf,
        uv,
        mesh_file,
        marker: marker.clone(),
        marker_array: MarkerArray {
            markers: vec![marker, second],
        },
    }
}
