//! What `appeal stress` found on real building maps nobody tuned for, each fixed since. The maps
//! are drawn here with the trait that mattered (a gap narrower than the robot needs, walls drawn
//! in the unknown grey), so the tests run without `../shared`.

use appeal_agent::{AgentConfig, DefaultPolicy, TaskOutcome};
use appeal_core::Vec2;
use appeal_lab::{MissionOptions, Scenario, run_mission};
use appeal_map::{Cell, Goal, Occupancy, OccupancyGrid, SaveOptions, save_goals, save_map};
use appeal_sim::SimConfig;
use std::path::Path;

const RES: f64 = 0.05;

/// Two rooms side by side, 10 m × 6 m, joined by a wide door near the top and by a gap of
/// `gap` metres at mid-height, on the straight line between the goals `a` (left room) and `b`.
/// `wall` is what the walls are drawn as.
fn two_rooms(gap: f64, wall: Occupancy) -> (OccupancyGrid, Vec<Goal>) {
    let (w, h) = (200, 120);
    let mut g = OccupancyGrid::filled(w, h, RES, Default::default(), Occupancy::Free);
    let mut set = |x: usize, y: usize| g.set(Cell::new(x, y), wall);
    for x in 0..w {
        for t in 0..3 {
            set(x, t);
            set(x, h - 1 - t);
        }
    }
    for y in 0..h {
        for t in 0..3 {
            set(t, y);
            set(w - 1 - t, y);
        }
    }
    let cells = |m: f64| (m / RES).round() as usize;
    let (gap_lo, gap_hi) = (cells(3.0 - gap / 2.0), cells(3.0 + gap / 2.0));
    let (door_lo, door_hi) = (cells(4.6), cells(5.8));
    for y in 0..h {
        let open = (gap_lo..gap_hi).contains(&y) || (door_lo..door_hi).contains(&y);
        if !open {
            for x in 99..102 {
                set(x, y);
            }
        }
    }
    let goal = |name: &str, x: f64, y: f64| Goal {
        name: name.into(),
        x,
        y,
    };
    (g, vec![goal("a", 2.5, 3.0), goal("b", 7.5, 3.0)])
}

/// The scenario of a map and goals written as map_server and goals files, as a user has them.
fn scenario(dir: &Path, grid: &OccupancyGrid, goals: &[Goal]) -> Scenario {
    let (map, goals_file) = (dir.join("map.yaml"), dir.join("goals.yaml"));
    save_map(grid, &map, &SaveOptions::default()).unwrap();
    save_goals(&goals_file, goals, false).unwrap();
    Scenario::from_files(
        &map,
        &goals_file,
        SimConfig::default(),
        AgentConfig::default(),
    )
    .unwrap()
}

/// The closest the planned path from `a` to `b` (a polyline) comes to `p`.
fn path_distance_to(scenario: &Scenario, p: Vec2) -> f64 {
    let (a, b) = (scenario.goals[0].position(), scenario.goals[1].position());
    let path = scenario.world.policy(b).unwrap().path_from(a).unwrap();
    path.points()
        .windows(2)
        .map(|w| {
            let (u, v) = (w[0], w[1]);
            let d = v - u;
            let t = ((p - u).dot(d) / d.dot(d).max(1e-12)).clamp(0.0, 1.0);
            (u + d * t).distance(p)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Willow Garage, random goals: the planner (radius 0.25 m between cell centres) led the robot
/// into a 0.58 m opening between a wall's end and an unmapped corner, where the dynamic window
/// keeps at least 0.30 m from every surface; every alternative expansion ended "blocked" there,
/// task after task. The planner now requires what the controller drives: the dynamic window's
/// floor radius plus half a cell.
#[test]
fn the_planner_does_not_route_through_a_gap_the_dynamic_window_will_not_drive() {
    let dir = tempfile::tempdir().unwrap();
    let (grid, goals) = two_rooms(0.55, Occupancy::Occupied);
    let s = scenario(dir.path(), &grid, &goals);
    let config = AgentConfig::default();
    let radius = config.planning_radius(RES);
    assert!(radius >= config.behaviour.dwa.floor_radius() + 0.5 * RES - 1e-12);
    // The gap is 0.55 m: narrower than twice the radius, so the path goes round by the door.
    let through_gap = path_distance_to(&s, Vec2::new(5.0, 3.0));
    assert!(
        through_gap > 1.0,
        "the path passes {through_gap:.2} m from the 0.55 m gap"
    );
    let result = run_mission(
        &s,
        &[0, 1],
        Box::new(DefaultPolicy::new(s.world.config().default_index())),
        1,
        &MissionOptions::reports_only(),
        |_| {},
    )
    .unwrap();
    assert_eq!(result.reports[0].outcome, TaskOutcome::Done);
}

/// A gap the robot fits through is still used: the radius is not padded beyond what the
/// controller needs.
#[test]
fn a_gap_the_robot_fits_through_is_planned_through() {
    let dir = tempfile::tempdir().unwrap();
    let (grid, goals) = two_rooms(0.9, Occupancy::Occupied);
    let s = scenario(dir.path(), &grid, &goals);
    assert!(path_distance_to(&s, Vec2::new(5.0, 3.0)) < 0.1);
}

/// The radius follows the map's resolution: at 0.1 m a cell's centre lies 5 cm from its surface.
#[test]
fn the_planning_radius_follows_the_resolution() {
    let c = AgentConfig::default();
    let floor = c.behaviour.dwa.floor_radius();
    assert!((c.planning_radius(0.1) - (floor + 0.05)).abs() < 1e-12);
    assert!(c.planning_radius(0.1) > c.planning_radius(0.05));
    let mut wide = c.clone();
    wide.costmap.robot_radius = 1.0;
    assert_eq!(wide.planning_radius(0.05), 1.0);
}
