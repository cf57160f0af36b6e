//! Monte Carlo localization on simulated runs through generated offices: tracking in the closed
//! loop, global localization, the kidnapped robot, determinism. The 100-run measurement of the
//! report is `measure_tracking_over_100_runs` (ignored; run it with `--ignored`).

mod common;

use appeal_core::Pose2;
use appeal_localization::{MclConfig, MonteCarloLocalizer};
use appeal_sim::SimRobot;
use common::*;

fn tracking_run(office_seed: u64, seed: u64, legs: usize) -> (Vec<Sample>, Route) {
    let sim = sim_config();
    let office = office(office_seed, &sim);
    run_tracking(&office, &sim, seed, legs)
}

fn run_tracking(
    office: &Office,
    sim: &appeal_sim::SimConfig,
    seed: u64,
    legs: usize,
) -> (Vec<Sample>, Route) {
    let n = office.goals.len();
    let order: Vec<usize> = (0..=legs)
        .map(|k| ((seed as usize).wrapping_mul(7) + k * 5) % n)
        .collect();
    let start = start_at(office, order[0], order[1]);
    let mut robot = SimRobot::builder(&office.map, sim)
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
    let mut mcl = MonteCarloLocalizer::tracking(
        &office.map,
        &office.field,
        MclConfig::default(),
        start,
        seed,
    )
    .unwrap();
    let goals: Vec<_> = order[1..].iter().map(|&i| office.goals[i]).collect();
    let mut samples = Vec::new();
    let route = drive_route(
        office,
        &mut robot,
        &mut mcl,
        &goals,
        DriveOn::Estimate,
        &mut samples,
    );
    (samples, route)
}

#[test]
fn tracking_keeps_the_estimate_within_centimetres_while_driving_on_it() {
    for seed in [1u64, 2] {
        let (samples, route) = tracking_run(1, seed, 2);
        assert!(
            samples.len() > 200,
            "seed {seed}: only {} steps",
            samples.len()
        );
        assert!(route.goals_reached >= 1, "seed {seed}: {route:?}");
        let (pos, pos95) = mean_p95(samples.iter().map(Sample::position_error).collect());
        let (head, head95) = mean_p95(samples.iter().map(Sample::heading_error).collect());
        let worst = samples
            .iter()
            .map(Sample::position_error)
            .fold(0.0, f64::max);
        eprintln!(
            "seed {seed}: {} steps, {route:?}, position mean {:.1} cm p95 {:.1} cm max {:.1} cm, heading mean {:.2}° p95 {:.2}°",
            samples.len(),
            pos * 100.0,
            pos95 * 100.0,
            worst * 100.0,
            head.to_degrees(),
            head95.to_degrees()
        );
        assert!(
            pos < 0.05 && head.to_degrees() < 2.0,
            "seed {seed}: {pos} m, {head} rad"
        );
        assert!(worst < 0.3, "seed {seed}: worst {worst} m");
    }
}

/// Walls drawn in the unknown grey (ipa office, much of Willow Garage): the simulated laser, as a
/// real one, ends on them. A likelihood field of the occupied cells alone read every such beam
/// as a miss and the estimate slid along the corridors; built from the free space's boundary it
/// tracks as on a map with black walls.
#[test]
fn tracking_holds_on_a_map_whose_walls_are_drawn_grey() {
    let sim = sim_config();
    let black = office(1, &sim);
    let grey = office_of(
        appeal_map::variant::grey_walls(&black.map),
        black.goals.clone(),
        &sim,
    );
    let (samples, route) = run_tracking(&grey, &sim, 1, 6);
    assert!(route.goals_reached >= 3, "{route:?}");
    let (pos, _) = mean_p95(samples.iter().map(Sample::position_error).collect());
    let worst_grey = samples
        .iter()
        .map(Sample::position_error)
        .fold(0.0, f64::max);
    eprintln!("boundary field on grey walls: mean {pos:.3} m, worst {worst_grey:.2} m");
    assert!(pos < 0.05, "grey walls: mean error {pos} m");
    // The control: the same run with the field of occupied cells only (none are left).
    let mut occupied_only = office_of(grey.map.clone(), grey.goals.clone(), &sim);
    occupied_only.field = appeal_map::distance::DistanceField::from_grid(
        &occupied_only.map,
        appeal_map::distance::Obstacles::Occupied,
    );
    let (samples, _) = run_tracking(&occupied_only, &sim, 1, 6);
    let (mean, _) = mean_p95(samples.iter().map(Sample::position_error).collect());
    let worst = samples
        .iter()
        .map(Sample::position_error)
        .fold(0.0, f64::max);
    eprintln!("occupied-only field on grey walls: mean {mean:.3} m, worst {worst:.2} m");
    assert!(mean > 3.0 * pos, "occupied-only field: mean {mean} m");
}

#[test]
fn dead_reckoning_alone_drifts_far_more() {
    // The reason for MCL: on the same run, odometry (started at the true pose) ends far off.
    let (samples, _) = tracking_run(1, 3, 2);
    let last = samples.last().unwrap();
    let drift = last.odometry.position().distance(last.truth.position());
    assert!(
        drift > 0.2 && drift > 4.0 * last.position_error(),
        "odometry {drift} m vs MCL {} m",
        last.position_error()
    );
}

#[test]
fn same_seed_same_estimates() {
    let a = tracking_run(2, 5, 1).0;
    let b = tracking_run(2, 5, 1).0;
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.estimate, y.estimate);
        assert_eq!(x.truth, y.truth);
    }
}

#[test]
fn start_spread_is_honoured() {
    let sim = sim_config();
    let office = office(1, &sim);
    let start = start_at(&office, 0, 1);
    let mcl =
        MonteCarloLocalizer::tracking(&office.map, &office.field, MclConfig::default(), start, 9)
            .unwrap();
    let n = mcl.particles().len() as f64;
    let sx = (mcl
        .particles()
        .iter()
        .map(|p| (p.pose.x - start.x).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    assert!((sx - 0.1).abs() < 0.02, "{sx}");
    assert!(
        MonteCarloLocalizer::tracking(
            &office.map,
            &office.field,
            MclConfig::default(),
            Pose2::new(f64::NAN, 0.0, 0.0),
            1
        )
        .is_err()
    );
}

/// The report's figure: 100 seeded runs (10 offices × 10 seeds), 3 legs each.
#[test]
#[ignore = "a measurement (minutes): cargo test -p appeal-localization --release -- --ignored measure_tracking"]
fn measure_tracking_over_100_runs() {
    let sim = sim_config();
    let (mut pos, mut head, mut worst_runs) = (Vec::new(), Vec::new(), Vec::new());
    let (mut reached, mut legs) = (0, 0);
    for office_seed in 1..=10u64 {
        let office = office(office_seed, &sim);
        for seed in 0..10u64 {
            let (samples, route) = run_tracking(&office, &sim, office_seed * 100 + seed, 3);
            reached += route.goals_reached;
            legs += 3;
            let w = samples
                .iter()
                .map(Sample::position_error)
                .fold(0.0, f64::max);
            worst_runs.push(w);
            pos.extend(samples.iter().map(Sample::position_error));
            head.extend(samples.iter().map(Sample::heading_error));
        }
    }
    let (pm, p95) = mean_p95(pos);
    let (hm, h95) = mean_p95(head.iter().map(|h| h.to_degrees()).collect());
    let lost = worst_runs.iter().filter(|&&w| w > 0.5).count();
    eprintln!(
        "100 runs: position mean {:.2} cm p95 {:.2} cm; heading mean {:.3}° p95 {:.3}°; goals reached {reached}/{legs}; runs with an error > 0.5 m: {lost}",
        pm * 100.0,
        p95 * 100.0,
        hm,
        h95
    );
    assert!(pm < 0.05 && hm < 2.0);
}
