//! The real log, in pictures and numbers: builds the CSAIL map from the corrected poses
//! (`/tmp/localize/csail_map.png`, and `csail.yaml` + `.pgm`), then localizes with drifting
//! odometry on a map of the other scans and draws the run (`/tmp/localize/csail_mcl.png`).
//!
//!     cargo run --release -p appeal-localization --example csail [-- LOG]

use appeal_core::{Pose2, normalize_angle};
use appeal_localization::replay::{OdometryNoise, noisy_odometry, observation};
use appeal_localization::{
    MappingConfig, MclConfig, MonteCarloLocalizer, RobotLaser, build_map, load_log,
};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{OccupancyGrid, SaveOptions, save_map};
use appeal_viz::{Colour, MapPicture, Stroke};
use std::path::PathBuf;
use std::time::Instant;

fn map_of(scans: &[&RobotLaser]) -> OccupancyGrid {
    let scans: Vec<(Pose2, appeal_core::LaserScan)> =
        scans.iter().map(|l| (l.laser_pose, l.scan())).collect();
    build_map(
        scans.iter().map(|(p, s)| (*p, s)),
        &MappingConfig::default(),
    )
    .unwrap()
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            appeal_testkit::shared_data("logs/mit_csail_robot_mapping_course/csail.log")
                .expect("shared data")
        });
    let out = PathBuf::from("/tmp/localize");
    std::fs::create_dir_all(&out).unwrap();
    let log = load_log(&path).unwrap();
    let lasers: Vec<&RobotLaser> = log.robot_lasers().collect();
    let t = Instant::now();
    let map = map_of(&lasers);
    println!(
        "map of all {} scans: {}x{} cells in {:.2} s, {:?}",
        lasers.len(),
        map.width(),
        map.height(),
        t.elapsed().as_secs_f64(),
        map.counts()
    );
    save_map(
        &map,
        &out.join("csail.yaml"),
        &SaveOptions {
            overwrite: true,
            ..SaveOptions::default()
        },
    )
    .unwrap();
    let mut pic = MapPicture::occupancy(&map).unwrap();
    let path_pts: Vec<_> = lasers.iter().map(|l| l.robot_pose.position()).collect();
    pic.polyline(&path_pts, Stroke::new(Colour(30, 90, 220), 2))
        .unwrap();
    pic.title("CSAIL: occupancy map from the corrected poses (blue: robot path)")
        .unwrap();
    pic.save_png(&out.join("csail_map.png")).unwrap();

    for (name, map_scans, run_scans) in [
        (
            "odd scans on the map of the even ones",
            lasers.iter().step_by(2).copied().collect::<Vec<_>>(),
            lasers
                .iter()
                .skip(1)
                .step_by(2)
                .copied()
                .collect::<Vec<_>>(),
        ),
        (
            "all scans on the map of all scans (optimistic)",
            lasers.clone(),
            lasers.clone(),
        ),
    ] {
        let map = map_of(&map_scans);
        let field = DistanceField::from_grid(&map, Obstacles::OccupiedOrUnknown);
        let truth: Vec<Pose2> = run_scans.iter().map(|l| l.robot_pose).collect();
        let odometry = noisy_odometry(&truth, &OdometryNoise::default(), 1);
        let mut params = MclConfig::default();
        params.sensor.max_range = Some(20.0);
        let mut mcl = MonteCarloLocalizer::tracking(&map, &field, params, truth[0], 1).unwrap();
        let t0 = run_scans[0].timestamp;
        let t = Instant::now();
        let (mut pos, mut head, mut est) = (Vec::new(), Vec::new(), Vec::new());
        for (l, &odom) in run_scans.iter().zip(&odometry) {
            let e = mcl.update(&observation(l, odom, t0));
            est.push(e.pose.position());
            pos.push(e.pose.position().distance(l.robot_pose.position()));
            head.push(
                normalize_angle(e.pose.theta - l.robot_pose.theta)
                    .abs()
                    .to_degrees(),
            );
        }
        let per = t.elapsed().as_secs_f64() / run_scans.len() as f64 * 1e3;
        let (pm, p95) = stats(pos);
        let (hm, h95) = stats(head);
        println!(
            "{name}: {} scans, position mean {:.1} cm p95 {:.1} cm, heading mean {:.2}° p95 {:.2}°, {per:.2} ms per scan",
            run_scans.len(),
            pm * 100.0,
            p95 * 100.0,
            hm,
            h95
        );
        if name.starts_with("odd") {
            let mut pic = MapPicture::occupancy(&map).unwrap();
            let odo: Vec<_> = odometry.iter().map(|p| p.position()).collect();
            let tru: Vec<_> = truth.iter().map(|p| p.position()).collect();
            pic.polyline(&odo, Stroke::new(Colour(230, 150, 20), 2))
                .unwrap();
            pic.polyline(&tru, Stroke::new(Colour(30, 160, 60), 4))
                .unwrap();
            pic.polyline(&est, Stroke::new(Colour(220, 30, 30), 2))
                .unwrap();
            for p in mcl.particles() {
                pic.disc(p.pose.position(), 0.08, Colour(120, 0, 160))
                    .unwrap();
            }
            pic.title("CSAIL MCL: truth (green), estimate (red), odometry (orange), final particles (purple)").unwrap();
            pic.save_png(&out.join("csail_mcl.png")).unwrap();
        }
    }
}

fn stats(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (
        v.iter().sum::<f64>() / v.len() as f64,
        v[((v.len() as f64 * 0.95).ceil() as usize).min(v.len()) - 1],
    )
}
