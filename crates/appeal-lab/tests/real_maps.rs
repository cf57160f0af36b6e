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

/// Two rooms side by side, 10 m × 6 m at 0.05 m per cell, joined by a wide door near the top
/// and by a gap of `gap` metres at mid-height, on the straight line between the goals `a` (left
/// room) and `b`. `wall` is what the walls are drawn as.
fn two_rooms(gap: f64, wall: Occupancy) -> (OccupancyGrid, Vec<Goal>) {
    two_rooms_at(RES, gap, wall)
}

/// [`two_rooms`] at `res` metres per cell.
fn two_rooms_at(res: f64, gap: f64, wall: Occupancy) -> (OccupancyGrid, Vec<Goal>) {
    let (w, h) = ((10.0 / res).round() as usize, (6.0 / res).round() as usize);
    let t = (0.15 / res).round().max(1.0) as usize;
    let mut g = OccupancyGrid::filled(w, h, res, Default::default(), Occupancy::Free);
    let mut set = |x: usize, y: usize| g.set(Cell::new(x, y), wall);
    for x in 0..w {
        for k in 0..t {
            set(x, k);
            set(x, h - 1 - k);
        }
    }
    for y in 0..h {
        for k in 0..t {
            set(k, y);
            set(w - 1 - k, y);
        }
    }
    let cells = |m: f64| (m / res).round() as usize;
    let (gap_lo, gap_hi) = (cells(3.0 - gap / 2.0), cells(3.0 + gap / 2.0));
    let (door_lo, door_hi) = (cells(4.6), cells(5.8));
    for y in 0..h {
        let open = (gap_lo..gap_hi).contains(&y) || (door_lo..door_hi).contains(&y);
        if !open {
            for x in w / 2 - t / 2..w / 2 - t / 2 + t {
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
    std::fs::create_dir_all(dir).unwrap();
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
/// floor radius, measured as the behaviour layer measures the map's clearance.
#[test]
fn the_planner_does_not_route_through_a_gap_the_dynamic_window_will_not_drive() {
    let dir = tempfile::tempdir().unwrap();
    let (grid, goals) = two_rooms(0.55, Occupancy::Occupied);
    let s = scenario(dir.path(), &grid, &goals);
    let config = AgentConfig::default();
    let radius = config.planning_radius(RES);
    let margin = appeal_behaviour::clearance::CELL_MARGIN * RES;
    assert!(radius >= config.behaviour.dwa.floor_radius() + margin - 1e-12);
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

/// The radius follows the map's resolution: the behaviour layer's clearance of a cell is its
/// centre distance less `CELL_MARGIN` cells.
#[test]
fn the_planning_radius_follows_the_resolution() {
    let c = AgentConfig::default();
    let floor = c.behaviour.dwa.floor_radius();
    let margin = appeal_behaviour::clearance::CELL_MARGIN * 0.1;
    assert!((c.planning_radius(0.1) - (floor + margin)).abs() < 1e-12);
    assert!(c.planning_radius(0.1) > c.planning_radius(0.05));
    let mut wide = c.clone();
    wide.costmap.robot_radius = 1.0;
    assert_eq!(wide.planning_radius(0.05), 1.0);
}

/// The same at 0.1 m per cell (the Intel lab's resolution): a 0.6 m gap stays closed, a 0.9 m
/// door open.
#[test]
fn at_a_coarse_resolution_too_the_planner_keeps_out_of_gaps_the_robot_will_not_drive() {
    let dir = tempfile::tempdir().unwrap();
    let (grid, goals) = two_rooms_at(0.1, 0.6, Occupancy::Occupied);
    let s = scenario(dir.path(), &grid, &goals);
    let through_gap = path_distance_to(&s, Vec2::new(5.0, 3.0));
    assert!(
        through_gap > 1.0,
        "the path passes {through_gap:.2} m from the 0.6 m gap"
    );
    let (grid, goals) = two_rooms_at(0.1, 0.9, Occupancy::Occupied);
    let s = scenario(dir.path().join("wide").as_path(), &grid, &goals);
    assert!(path_distance_to(&s, Vec2::new(5.0, 3.0)) < 0.1);
}

/// The class the tests above stand for: the two rooms turned by an odd angle and resampled to
/// 0.1 m, so the gap's jambs are staircases and its clearance falls between the lattice's
/// distances. Whatever the gap, the planned path is one the robot drives: every task ends done.
/// (Willow Garage resampled to 0.1 m: 13 of 20 tasks failed "blocked" or "stuck" at such gaps
/// while the planner asked for half a cell beyond the floor radius instead of the behaviour
/// layer's `CELL_MARGIN`; here the 0.8 m gap timed out.)
#[test]
fn rotated_and_coarse_gaps_are_driven_or_avoided_never_given_up_at() {
    let angle = 23f64.to_radians();
    let turn = |p: Vec2| {
        let c = Vec2::new(5.0, 3.0);
        let d = p - c;
        let (s, k) = angle.sin_cos();
        c + Vec2::new(k * d.x - s * d.y, s * d.x + k * d.y)
    };
    for gap in [0.6, 0.65, 0.7, 0.75, 0.8] {
        let dir = tempfile::tempdir().unwrap();
        let (grid, goals) = two_rooms(gap, Occupancy::Occupied);
        let turned = appeal_map::variant::rotate(&grid, angle).unwrap();
        let coarse = appeal_map::variant::resample(&turned, 0.1).unwrap();
        let goals: Vec<Goal> = goals
            .iter()
            .map(|g| {
                let p = turn(g.position());
                Goal {
                    name: g.name.clone(),
                    x: p.x,
                    y: p.y,
                }
            })
            .collect();
        let s = scenario(dir.path(), &coarse, &goals);
        let policy = Box::new(DefaultPolicy::new(s.world.config().default_index()));
        let options = MissionOptions::reports_only();
        let result = run_mission(&s, &[0, 1], policy, 1, &options, |_| {}).unwrap();
        let r = &result.reports[0];
        assert_eq!(
            r.outcome,
            TaskOutcome::Done,
            "gap {gap} m: {:?} after {:.1} s, passing {:.2} m from the gap",
            r.outcome,
            r.seconds,
            path_distance_to(&s, turn(Vec2::new(5.0, 3.0)))
        );
    }
}

/// A 14 m × 10 m building of four rooms (walls 0.15 m, doors 1.2 m, one out of the building to
/// the west) in the middle of a 50 m × 40 m field that reads free out to the map's edge, as a
/// SLAM map saved with a `free_thresh` above its unknown grey loads (uos_rilo, uos_cic).
fn building_in_a_free_field(res: f64) -> OccupancyGrid {
    let cells = |m: f64| (m / res).round() as usize;
    let (w, h) = (cells(50.0), cells(40.0));
    let mut g = OccupancyGrid::filled(w, h, res, Default::default(), Occupancy::Free);
    let t = cells(0.15).max(1);
    let (x0, x1, y0, y1) = (cells(18.0), cells(32.0), cells(15.0), cells(25.0));
    let (xm, ym) = ((x0 + x1) / 2, (y0 + y1) / 2);
    let door = |lo: f64, v: usize| {
        let c = cells(lo);
        (c..c + cells(1.2)).contains(&v)
    };
    for y in y0..=y1 {
        for x in x0..=x1 {
            let on = |a: usize, v: usize| (a..a + t).contains(&v);
            let outer = on(x0, x) || on(x1 - t + 1, x) || on(y0, y) || on(y1 - t + 1, y);
            let inner = on(xm, x) || on(ym, y);
            let open = (on(x0, x) && door(16.5, y))
                || (on(ym, y) && (door(20.0, x) || door(28.0, x)))
                || (on(xm, x) && (door(16.5, y) || door(22.0, y)));
            if (outer || inner) && !open {
                g.set(Cell::new(x, y), Occupancy::Occupied);
            }
        }
    }
    g
}

/// uos_cic and uos_rilo load with the whole outside free: goals spread over the largest region
/// the robot can roam lay out in the field, where an 8 m laser sees nothing, Monte Carlo
/// localization drifted and the robot drove off the map's edge (307 of 1000 tasks on uos_cic).
/// Goals are now kept where a scan sees mapped structure in most directions, and a mission over
/// them with Monte Carlo localization ends every task done.
#[test]
fn goals_on_a_map_whose_outside_reads_free_stay_where_the_laser_sees_the_building() {
    let res = 0.1;
    let grid = building_in_a_free_field(res);
    assert!(appeal_map::warnings::free_border_share(&grid) > 0.99);
    let sim = SimConfig::default();
    let spread = appeal_map::GoalSpread {
        count: 8,
        clearance: appeal_map::goals::DEFAULT_SPREAD_CLEARANCE,
        robot_radius: AgentConfig::default().planning_radius(res),
        seed: 1,
        laser_range: sim.laser.range_max,
        min_view_share: appeal_map::laser_view::MIN_VIEW_SHARE,
    };
    let out = appeal_map::spread_goals(&grid, &spread).unwrap();
    let field = appeal_map::distance::DistanceField::from_grid(
        &grid,
        appeal_map::distance::Obstacles::OccupiedOrUnknown,
    );
    for g in &out.goals {
        // Within the laser's reach of the building (its walls span x 18–32 m, y 15–25 m).
        assert!(
            (10.0..40.0).contains(&g.x) && (7.0..33.0).contains(&g.y),
            "{g:?}"
        );
        let share = appeal_map::laser_view::view_share(
            &field,
            grid.to_cell(g.position()).unwrap(),
            sim.laser.range_max,
            appeal_map::laser_view::VIEW_RAYS,
        );
        assert!(share > 0.5, "{g:?} sees {share}");
    }
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), &grid, &out.goals);
    let sequence: Vec<usize> = (0..out.goals.len()).collect();
    let result = run_mission(
        &s,
        &sequence,
        Box::new(DefaultPolicy::new(s.world.config().default_index())),
        3,
        &MissionOptions::reports_only(),
        |_| {},
    )
    .unwrap();
    for r in &result.reports {
        assert_eq!(r.outcome, TaskOutcome::Done, "{}: {:?}", r.name, r.outcome);
    }
}
