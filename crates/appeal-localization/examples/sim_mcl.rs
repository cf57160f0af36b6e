//! An MCL run in pictures: global localization on a generated office while the simulated
//! Pioneer drives between goals, then a kidnapping. Writes `/tmp/localize/sim_global_start.png`
//! (the cloud after the first scans), `/tmp/localize/sim_mcl.png` (truth, estimate, final cloud)
//! and prints the errors.
//!
//!     cargo run --release -p appeal-localization --example sim_mcl

use appeal_behaviour::{BehaviourConfig, BehaviourContext, SetTarget, run_task};
use appeal_core::{Pose2, Vec2};
use appeal_localization::{MclConfig, MonteCarloLocalizer, Particle};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{OfficeParams, generate_office};
use appeal_mdp::{CostMap, CostMapConfig, PolicySolver};
use appeal_sim::{NoiseConfig, SimConfig, SimRobot};
use appeal_viz::{Colour, MapPicture, Stroke};
use std::sync::Arc;
use std::time::Duration;

fn main() {
    let out = std::path::PathBuf::from("/tmp/localize");
    std::fs::create_dir_all(&out).unwrap();
    let sim = SimConfig {
        noise: NoiseConfig {
            alpha1: 2.5e-3,
            alpha2: 3e-4,
            alpha3: 4e-4,
            alpha4: 1e-5,
            ..NoiseConfig::default()
        },
        ..SimConfig::default()
    };
    let office = generate_office(&OfficeParams::default()).unwrap();
    let map = office.grid;
    let field = DistanceField::from_grid(&map, Obstacles::OccupiedOrUnknown);
    let mut c = BehaviourConfig::default();
    c.dwa = c.dwa.limited_to(sim.robot.v_max, sim.robot.omega_max());
    let ctx = BehaviourContext::new(&map, c).unwrap();
    let costmap = Arc::new(CostMap::new(&map, CostMapConfig::default()).unwrap());
    let goals: Vec<Vec2> = office.goals.iter().map(|g| g.position()).collect();
    let n = goals.len();
    let start = Pose2::new(goals[2 % n].x, goals[2 % n].y, 0.0);
    let mut robot = SimRobot::builder(&map, &sim)
        .start(start)
        .seed(3)
        .build()
        .unwrap();
    let mut mcl = MonteCarloLocalizer::global(&map, &field, MclConfig::default(), 3).unwrap();
    let (mut truth, mut est, mut first_cloud): (Vec<Pose2>, Vec<Pose2>, Option<Vec<Particle>>) =
        (vec![], vec![], None);
    let mut kidnapped_at = None;
    let route = [7 % n, 12 % n, 4 % n, 9 % n, 1 % n];
    for (leg, &g) in route.iter().enumerate() {
        if leg == 3 {
            // Kidnap: carry the robot to another goal; the odometry does not notice.
            let to = Pose2::new(goals[0].x, goals[0].y, 1.0);
            robot = SimRobot::builder(&map, &sim)
                .start(to)
                .odometry_start(robot.odometry())
                .seed(4)
                .build()
                .unwrap();
            kidnapped_at = Some(truth.len());
        }
        let policy = PolicySolver::default().solve(&costmap, goals[g]).unwrap();
        for _ in 0..40 {
            let here = robot.true_pose().position();
            if here.distance(goals[g]) < 0.5 {
                break;
            }
            let target = policy.point_ahead(here, 2.0).unwrap();
            let mut task = SetTarget::new(target, 0.3);
            run_task(
                &mut robot,
                &ctx,
                &mut task,
                Duration::from_secs(30),
                |r: &SimRobot, obs| {
                    let e = mcl.update(obs);
                    if e.updated && mcl.updates() == 3 {
                        first_cloud = Some(mcl.particles().to_vec());
                    }
                    truth.push(r.true_pose());
                    est.push(e.pose);
                    r.true_pose()
                },
                |_, _, _, _| {},
            )
            .unwrap();
        }
    }
    let err: Vec<f64> = truth
        .iter()
        .zip(&est)
        .map(|(t, e)| t.position().distance(e.position()))
        .collect();
    let k = kidnapped_at.unwrap();
    let conv = |from: usize| {
        (from..err.len())
            .find(|&i| err[i..].iter().all(|&e| e < 0.3))
            .map(|i| i - from)
    };
    println!(
        "{} control steps; localized from step {:?}; kidnapped at step {k}, recovered after {:?} steps",
        err.len(),
        conv(0),
        conv(k)
    );
    let after: Vec<f64> = err[k..]
        .iter()
        .copied()
        .skip(conv(k).unwrap_or(0))
        .collect();
    println!(
        "after recovery: mean error {:.1} cm",
        after.iter().sum::<f64>() / after.len().max(1) as f64 * 100.0
    );

    let cloud = |pic: &mut MapPicture, ps: &[Particle], colour: Colour| {
        for p in ps {
            pic.disc(p.pose.position(), 0.05, colour).unwrap();
        }
    };
    let mut pic = MapPicture::occupancy(&map).unwrap();
    cloud(
        &mut pic,
        first_cloud.as_deref().unwrap_or(&[]),
        Colour(120, 0, 160),
    );
    pic.pose(start, 0.6, Colour(30, 160, 60)).unwrap();
    pic.title("Global MCL: the cloud after 3 updates (purple), the true start (green)")
        .unwrap();
    pic.save_png(&out.join("sim_global_start.png")).unwrap();

    let mut pic = MapPicture::occupancy(&map).unwrap();
    let pts = |v: &[Pose2]| v.iter().map(|p| p.position()).collect::<Vec<_>>();
    pic.polyline(&pts(&truth[..k]), Stroke::new(Colour(30, 160, 60), 5))
        .unwrap();
    pic.polyline(&pts(&truth[k..]), Stroke::new(Colour(30, 160, 60), 5))
        .unwrap();
    pic.polyline(&pts(&est[..k]), Stroke::new(Colour(220, 30, 30), 2))
        .unwrap();
    pic.polyline(&pts(&est[k..]), Stroke::new(Colour(220, 30, 30), 2))
        .unwrap();
    cloud(&mut pic, mcl.particles(), Colour(120, 0, 160));
    pic.pose(*truth.last().unwrap(), 0.6, Colour(30, 160, 60))
        .unwrap();
    pic.pose(*est.last().unwrap(), 0.6, Colour(220, 30, 30))
        .unwrap();
    pic.title("MCL: truth (green), estimate (red; global start, kidnapped on leg 4), final particles (purple)").unwrap();
    pic.save_png(&out.join("sim_mcl.png")).unwrap();
}
