//! The live map layer on a simulated run: boxes the map does not have are found from the scans
//! at the localizer's estimate, and nothing else is (the walls of the map never show up).

mod common;

/// A seed whose boxes stand along the route (on others the route passes none of them).
const SEED: u64 = 16;

use appeal_localization::{MapUpdate, MapUpdateConfig, MclConfig, MonteCarloLocalizer};
use appeal_sim::SimRobot;
use common::*;

#[test]
fn unexpected_boxes_are_found_at_the_estimated_pose_and_walls_are_not() {
    let mut sim = sim_config();
    sim.world.boxes.count = 3;
    let office = office(1, &sim);
    let n = office.goals.len();
    let order = [3 % n, 8 % n, 13 % n, 5 % n];
    let start = start_at(&office, order[0], order[1]);
    let goals: Vec<_> = order[1..].iter().map(|&i| office.goals[i]).collect();
    let mut robot = SimRobot::builder(&office.map, &sim)
        .start(start)
        .seed(SEED)
        .keep_clear(&goals)
        .build()
        .unwrap();
    let boxes = robot.boxes().to_vec();
    assert_eq!(boxes.len(), 3);
    let mut mcl = MonteCarloLocalizer::tracking(
        &office.map,
        &office.field,
        MclConfig::default(),
        start,
        SEED,
    )
    .unwrap();
    let mut samples = Vec::new();
    let route = drive_route(
        &office,
        &mut robot,
        &mut mcl,
        &goals,
        DriveOn::Estimate,
        &mut samples,
    );
    // (The route driver is naive — SetTarget along the MDP path, no replanning — so on some seeds
    // a box leaves it pressing against the box for minutes; this one gets past all three.)
    assert_eq!(route.goals_reached, goals.len(), "{route:?}");
    let (pm, p95) = mean_p95(samples.iter().map(Sample::position_error).collect());
    let (hm, h95) = mean_p95(
        samples
            .iter()
            .map(|s| s.heading_error().to_degrees())
            .collect(),
    );
    eprintln!("localization: {pm:.3} m mean, {p95:.3} p95, heading {hm:.2}° mean {h95:.2}° p95");
    // Replay the run's scans through the live layer at the estimates, at 3.3 Hz (every 3rd step).
    // The run keeps no scans: a probe robot in the true world (the map with the boxes drawn in,
    // no further boxes) at each true pose sees what the driving robot saw there.
    let world = robot.world_grid().clone();
    let mut probe_sim = sim.clone();
    probe_sim.world.boxes.count = 0;
    probe_sim.world.people.count = 0;
    let mut live = MapUpdate::new(&office.map, MapUpdateConfig::default()).unwrap();
    let mut found = Vec::new();
    let mut scans = 0;
    for s in samples.iter().step_by(3) {
        let Ok(mut probe) = SimRobot::builder(&world, &probe_sim)
            .start(s.truth)
            .seed(scans)
            .build()
        else {
            continue;
        };
        let obs = appeal_core::Robot::observe(&mut probe).unwrap();
        let ch = live.integrate(s.estimate.pose, &obs.scan);
        found.extend(ch.newly_occupied);
        scans += 1;
    }
    let near_box = |p: appeal_core::Vec2| {
        boxes.iter().any(|b| {
            (p.x - b.centre.x).abs() <= b.width / 2.0 + 0.1
                && (p.y - b.centre.y).abs() <= b.depth / 2.0 + 0.1
                || p.distance(b.centre) <= 0.5 * b.width.hypot(b.depth) + 0.1
        })
    };
    let current: Vec<_> = live.unexpected().collect();
    let on_boxes = current
        .iter()
        .filter(|&&c| near_box(office.map.to_world(c)))
        .count();
    eprintln!(
        "{scans} scans: {} cells reported, {} still occupied, {on_boxes} of them on a box",
        found.len(),
        current.len()
    );
    assert!(on_boxes >= 10, "the boxes were not seen: {on_boxes}");
    // The rest are stray hits beside furniture from the estimate's error (the boxes in view bias
    // it to ~10 cm here); with ground-truth poses every reported cell is on a box.
    assert!(
        on_boxes as f64 >= 0.7 * current.len() as f64,
        "{} of {} reported cells are not on a box",
        current.len() - on_boxes,
        current.len()
    );
    assert!(
        pm < 0.3,
        "localization was lost among the boxes: {pm} m mean error"
    );
}
