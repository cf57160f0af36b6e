//! Global localization from a uniform start and the kidnapped robot, on generated offices. The
//! robot drives on ground truth here (the localizer is only watched: a controller driving on a
//! wrong estimate would run a different route).

mod common;

use appeal_core::Pose2;
use appeal_localization::{MclConfig, MonteCarloLocalizer};
use appeal_sim::SimRobot;
use common::*;

/// "Localized": within 0.3 m and 10° of the truth.
fn localized(s: &Sample) -> bool {
    s.position_error() < 0.3 && s.heading_error().to_degrees() < 10.0
}

/// The first filter update from which the estimate stays localized to the end, counted from
/// `from` (an index into the filter updates).
fn converged_at(samples: &[Sample], from: usize) -> Option<usize> {
    let ups: Vec<&Sample> = samples.iter().filter(|s| s.estimate.updated).collect();
    (from..ups.len())
        .find(|&i| ups[i..].iter().all(|s| localized(s)))
        .map(|i| i - from)
}

pub fn global_run(
    office: &Office,
    sim: &appeal_sim::SimConfig,
    seed: u64,
) -> (Option<usize>, usize) {
    let n = office.goals.len();
    let order: Vec<usize> = (0..=3).map(|k| ((seed as usize) * 7 + k * 5) % n).collect();
    let start = start_at(office, order[0], order[1]);
    let goals: Vec<_> = order[1..].iter().map(|&i| office.goals[i]).collect();
    let mut robot = SimRobot::builder(&office.map, sim)
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
    let mut mcl =
        MonteCarloLocalizer::global(&office.map, &office.field, MclConfig::default(), seed)
            .unwrap();
    assert_eq!(
        mcl.particles().len(),
        MclConfig::default().kld.max_particles
    );
    let mut samples = Vec::new();
    drive_route(
        office,
        &mut robot,
        &mut mcl,
        &goals,
        DriveOn::Truth,
        &mut samples,
    );
    let updates = samples.iter().filter(|s| s.estimate.updated).count();
    (converged_at(&samples, 0), updates)
}

#[test]
fn global_localization_converges_and_shrinks_the_cloud() {
    let sim = sim_config();
    let office = office(1, &sim);
    // Ten runs from a uniform start on office 1: measured, 7 converge within 9 updates, 2 more
    // after 45 m of driving (the generated rooms look alike), 1 not on its 73 m route. Most
    // must converge within 20 updates.
    let mut quick = 0;
    for seed in 100u64..110 {
        let (conv, updates) = global_run(&office, &sim, seed);
        eprintln!("seed {seed}: converged after {conv:?} of {updates} updates");
        quick += usize::from(conv.is_some_and(|c| c <= 20));
    }
    assert!(
        quick >= 6,
        "only {quick} of 10 runs converged within 20 updates"
    );
}

#[test]
fn a_kidnapped_robot_is_recovered_by_random_particles() {
    let sim = sim_config();
    let office = office(1, &sim);
    let n = office.goals.len();
    let (a, b) = (0, 5 % n);
    let start = start_at(&office, a, b);
    let mut robot = SimRobot::builder(&office.map, &sim)
        .start(start)
        .seed(4)
        .build()
        .unwrap();
    let mut mcl =
        MonteCarloLocalizer::tracking(&office.map, &office.field, MclConfig::default(), start, 4)
            .unwrap();
    let mut samples = Vec::new();
    drive_route(
        &office,
        &mut robot,
        &mut mcl,
        &[office.goals[b]],
        DriveOn::Estimate,
        &mut samples,
    );
    assert!(
        localized(samples.last().unwrap()),
        "tracking failed before the kidnapping"
    );
    let before = samples.iter().filter(|s| s.estimate.updated).count();
    // Carry the robot elsewhere: a new true pose, the odometry goes on where it was.
    let (c, d, e) = (9 % n, 2 % n, 7 % n);
    let elsewhere = start_at(&office, c, d);
    assert!(elsewhere.position().distance(robot.true_pose().position()) > 5.0);
    let mut robot = SimRobot::builder(&office.map, &sim)
        .start(elsewhere)
        .odometry_start(robot.odometry())
        .seed(5)
        .build()
        .unwrap();
    drive_route(
        &office,
        &mut robot,
        &mut mcl,
        &[office.goals[d], office.goals[e], office.goals[c]],
        DriveOn::Truth,
        &mut samples,
    );
    let lost_right_after = samples
        .iter()
        .filter(|s| s.estimate.updated)
        .nth(before + 1)
        .unwrap();
    assert!(
        !localized(lost_right_after),
        "the kidnapping went unnoticed: {:?}",
        lost_right_after.truth
    );
    let recovered = converged_at(&samples, before);
    let total = samples.iter().filter(|s| s.estimate.updated).count() - before;
    eprintln!("kidnapped: recovered after {recovered:?} of {total} updates");
    assert!(
        recovered.is_some_and(|r| r < total - 20),
        "not recovered: {recovered:?} of {total}"
    );
}

#[test]
fn global_start_samples_only_free_space() {
    let sim = sim_config();
    let office = office(1, &sim);
    let mcl =
        MonteCarloLocalizer::global(&office.map, &office.field, MclConfig::default(), 1).unwrap();
    for p in mcl.particles() {
        assert!(office.map.at_world(p.pose.position()) == appeal_map::Occupancy::Free);
    }
    let blank = appeal_map::OccupancyGrid::filled(
        10,
        10,
        0.1,
        Pose2::IDENTITY,
        appeal_map::Occupancy::Occupied,
    );
    let f = appeal_map::distance::DistanceField::from_grid(
        &blank,
        appeal_map::distance::Obstacles::Occupied,
    );
    assert!(MonteCarloLocalizer::global(&blank, &f, MclConfig::default(), 1).is_err());
}

/// The report's figures: global localization on 100 runs (10 offices × 10 seeds) and 20
/// kidnappings.
#[test]
#[ignore = "a measurement (minutes): cargo test -p appeal-localization --release -- --ignored measure_global"]
fn measure_global_localization_over_100_runs() {
    let sim = sim_config();
    let mut conv = Vec::new();
    let mut failed = 0;
    for office_seed in 1..=10u64 {
        let office = office(office_seed, &sim);
        for seed in 0..10u64 {
            match global_run(&office, &sim, office_seed * 100 + seed).0 {
                Some(c) => conv.push(c as f64),
                None => failed += 1,
            }
        }
    }
    conv.sort_by(f64::total_cmp);
    let within = |k: f64| conv.iter().filter(|&&c| c <= k).count();
    let median = conv.get(conv.len() / 2).copied().unwrap_or(f64::NAN);
    eprintln!(
        "global: {} of 100 converged (median {} updates); within 10 updates: {}, within 50: {}, within 200: {}; never: {failed}",
        conv.len(),
        median,
        within(10.0),
        within(50.0),
        within(200.0)
    );
    assert!(conv.len() > 50);
}
