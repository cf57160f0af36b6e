//! Scenario tests on small drawn maps: what the MDPgoto planner does in corridors, doors, near
//! walls, with slipping moves and when an obstacle appears.

mod common;

use std::sync::Arc;

use appeal_core::Vec2;
use appeal_map::{Cell, Occupancy};
use appeal_mdp::{
    Blocked, CostMap, CostMapConfig, Endpoint, PlanError, PolicySolver, Replan,
    ValueIterationConfig,
};
use common::{fill, find, grid, room};

const RES: f64 = 0.05;

fn clearance_map(g: &appeal_map::OccupancyGrid) -> Arc<CostMap> {
    Arc::new(CostMap::new(g, CostMapConfig::default()).unwrap())
}

#[test]
fn corridor_path_moves_to_the_middle_while_shortest_path_hugs_the_wall() {
    // 10 m × 2 m corridor; start and goal 0.45 m from the lower wall.
    let g = room(200, 40, RES);
    let (start, goal) = (Vec2::new(0.5, 0.45), Vec2::new(9.5, 0.45));
    let cm = clearance_map(&g);
    let path = PolicySolver::ShortestPath
        .solve(&cm, goal)
        .unwrap()
        .path_from(start)
        .unwrap();
    let mid = path.point_at(path.length() / 2.0).unwrap();
    assert!(
        mid.y > 0.75,
        "the clearance path should run near the middle, got {mid:?}"
    );
    assert_eq!(path.start(), Some(start));
    assert_eq!(path.end(), Some(goal));

    let plain = Arc::new(
        CostMap::new(
            &g,
            CostMapConfig {
                clearance_weight: 0.0,
                ..Default::default()
            },
        )
        .unwrap(),
    );
    let straight = PolicySolver::ShortestPath
        .solve(&plain, goal)
        .unwrap()
        .path_from(start)
        .unwrap();
    // Smoothing pulls the plain path into one straight segment along y = 0.45.
    assert_eq!(straight.points().len(), 2, "{:?}", straight.points());
    assert!((straight.length() - 9.0).abs() < 1e-9);
    assert!(path.length() > straight.length());
}

/// Two rooms joined by a door in a wall; returns the grid and the door's centre y.
fn two_rooms(door_cells: usize) -> (appeal_map::OccupancyGrid, f64) {
    let mut g = room(120, 80, RES);
    fill(&mut g, 59, 61, 0, 80, Occupancy::Occupied); // the wall at x ≈ 3 m
    let y0 = 20;
    fill(&mut g, 59, 61, y0, y0 + door_cells, Occupancy::Free);
    (g, (y0 as f64 + door_cells as f64 / 2.0) * RES)
}

#[test]
fn path_goes_through_the_middle_of_a_door() {
    let (g, door_y) = two_rooms(18); // 0.9 m door
    let cm = clearance_map(&g);
    let policy = PolicySolver::ShortestPath
        .solve(&cm, Vec2::new(5.0, 3.0))
        .unwrap();
    let path = policy.path_from(Vec2::new(1.0, 3.0)).unwrap();
    // Where the path crosses the wall (x = 3.0 m), it is in the middle of the door.
    let (mut lo, mut hi) = (0.0, path.length());
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        if path.point_at(m).unwrap().x < 3.0 {
            lo = m
        } else {
            hi = m
        }
    }
    let at_door = path.point_at(lo).unwrap();
    assert!(
        (at_door.y - door_y).abs() < 0.06,
        "crossed the wall at {at_door:?}, door centre y {door_y}"
    );
    // Every cell of the chain is traversable and the chain costs the start's value.
    assert!(path.cells().iter().all(|&c| cm.is_traversable(c)));
    let v = policy.value_at(Vec2::new(1.0, 3.0)).unwrap();
    assert!((path.cost() - v).abs() <= 1e-9 * v);
}

#[test]
fn a_door_narrower_than_the_robot_is_reported_before_moving() {
    let (g, _) = two_rooms(8); // 0.4 m: the robot (radius 0.25 m) does not fit
    let cm = clearance_map(&g);
    let (start, goal) = (Vec2::new(1.0, 3.0), Vec2::new(5.0, 3.0));
    let err = PolicySolver::ShortestPath
        .check(&cm, start, goal)
        .unwrap_err();
    assert_eq!(err, PlanError::Unreachable { start, goal });
    assert!(err.to_string().contains("cannot be reached"), "{err}");
}

#[test]
fn goals_in_and_near_obstacles_name_the_nearest_usable_point() {
    let rows = [
        "##########",
        "#........#",
        "#........#",
        "#...??...#",
        "#........#",
        "#........#",
        "##########",
    ];
    let g = grid(&rows, 0.1);
    let cm = Arc::new(
        CostMap::new(
            &g,
            CostMapConfig {
                robot_radius: 0.1,
                preferred_clearance: 0.2,
                clearance_weight: 1.0,
                ..Default::default()
            },
        )
        .unwrap(),
    );
    let solve = |p: Vec2| PolicySolver::ShortestPath.solve(&cm, p).map(|_| ());
    match solve(Vec2::new(0.05, 0.35)) {
        Err(PlanError::Blocked {
            which: Endpoint::Goal,
            reason: Blocked::Occupied,
            nearest: Some(n),
            ..
        }) => assert!(
            (n.x - 0.15).abs() < 1e-9 && (n.y - 0.35).abs() < 1e-9,
            "{n:?}"
        ),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        solve(Vec2::new(0.45, 0.35)),
        Err(PlanError::Blocked {
            reason: Blocked::Unknown,
            ..
        })
    ));
    // Everything is ≥ 0.1 m from a wall except the walls; radius 0.15 makes the border cells
    // too close.
    let tight = Arc::new(
        CostMap::new(
            &g,
            CostMapConfig {
                robot_radius: 0.15,
                preferred_clearance: 0.2,
                clearance_weight: 1.0,
                ..Default::default()
            },
        )
        .unwrap(),
    );
    let err = PolicySolver::ShortestPath
        .solve(&tight, Vec2::new(0.15, 0.15))
        .unwrap_err();
    match &err {
        PlanError::Blocked {
            reason:
                Blocked::TooClose {
                    clearance,
                    required,
                },
            ..
        } => assert!((clearance - 0.1).abs() < 1e-6 && *required == 0.15),
        other => panic!("{other:?}"),
    }
    assert!(
        err.to_string().contains("only 0.100 m from an obstacle"),
        "{err}"
    );
    let off = solve(Vec2::new(-1.0, 0.3)).unwrap_err();
    assert!(matches!(
        off,
        PlanError::OffMap {
            which: Endpoint::Goal,
            ..
        }
    ));
}

#[test]
fn a_start_inside_the_wall_margin_steps_out_first() {
    let g = room(100, 60, RES);
    let cm = clearance_map(&g);
    let policy = PolicySolver::ShortestPath
        .solve(&cm, Vec2::new(4.0, 1.5))
        .unwrap();
    // 0.15 m from the left wall's centre: free, but inside the 0.25 m margin.
    let start = Vec2::new(0.175, 1.5);
    assert!(!cm.is_traversable(cm.grid().to_cell(start).unwrap()));
    let path = policy.path_from(start).unwrap();
    assert_eq!(path.start(), Some(start));
    let first = path.cells()[0];
    assert!(cm.is_traversable(first));
    assert!((cm.grid().to_world(first) - path.points()[1]).norm() < 1e-12);
    assert!(
        (path.points()[1].x - 0.275).abs() < 1e-9,
        "{:?}",
        path.points()
    );
    // In the wall itself it is an error.
    let err = policy.path_from(Vec2::new(0.02, 1.5)).unwrap_err();
    assert!(matches!(
        err,
        PlanError::Blocked {
            which: Endpoint::Start,
            reason: Blocked::Occupied,
            nearest: Some(_),
            ..
        }
    ));
}

#[test]
fn approach_point_targets_lie_on_the_path() {
    let (g, _) = two_rooms(18);
    let cm = clearance_map(&g);
    let policy = PolicySolver::ShortestPath
        .solve(&cm, Vec2::new(5.0, 3.0))
        .unwrap();
    let start = Vec2::new(1.0, 0.8);
    let path = policy.path_from(start).unwrap();
    for d in [1.0, 2.0, 4.0] {
        let t = policy.point_ahead(start, d).unwrap();
        assert_eq!(Some(t), path.point_at(d));
        assert!((path.project(t) - d).abs() < 1e-6);
        assert!(
            path.first_within(t, 0.0)
                .is_some_and(|s| (s - d).abs() < 1e-6)
        );
    }
    assert_eq!(policy.point_ahead(start, 1e6).unwrap(), Vec2::new(5.0, 3.0));
    // Reusing a path's memory gives the same path.
    let mut again = path.clone();
    policy
        .path_from_into(Vec2::new(2.0, 3.5), &mut again)
        .unwrap();
    assert_eq!(again, policy.path_from(Vec2::new(2.0, 3.5)).unwrap());
    // Cells are in path order with monotone arc lengths, and cells_between slices them.
    let s = path.cell_arc_lengths();
    assert!(s.windows(2).all(|w| w[0] <= w[1]));
    let first_two_m = path.cells_between(0.0, 2.0);
    assert!(!first_two_m.is_empty() && first_two_m.len() < path.cells().len());
}

/// A 40-cell slit, one cell wide, straight through a block (short), and a 5-cell-wide corridor
/// over the block (longer): S on the left, G on the right.
fn slit_map() -> Vec<String> {
    const W: usize = 48;
    let wall = "#".repeat(W);
    let open = format!("#{}#", ".".repeat(W - 2));
    let block = format!("#...{}...#", "#".repeat(W - 8));
    let slit = format!("#.S{}G.#", ".".repeat(W - 6));
    let mut rows = vec![wall.clone()];
    rows.extend(std::iter::repeat_n(open, 5));
    rows.extend([
        block.clone(),
        block.clone(),
        slit,
        block.clone(),
        block,
        wall,
    ]);
    rows
}

#[test]
fn slipping_moves_avoid_the_narrow_slit() {
    let rows = slit_map();
    let rows: Vec<&str> = rows.iter().map(|r| r.as_str()).collect();
    let g = grid(&rows, 1.0);
    let cm = Arc::new(CostMap::shortest_path(&g).unwrap());
    let (start, goal) = (find(&rows, 'S', 1.0), find(&rows, 'G', 1.0));
    let det = PolicySolver::ShortestPath.solve(&cm, goal).unwrap();
    let slip = PolicySolver::ValueIteration(ValueIterationConfig {
        slip: 0.3,
        epsilon: 1e-9,
        ..Default::default()
    })
    .solve(&cm, goal)
    .unwrap();
    let through_slit = |p: &appeal_mdp::Path| p.cells().iter().any(|c| c.y == 3 && c.x == 24);
    let det_path = det.path_from(start).unwrap();
    assert!(through_slit(&det_path));
    assert!((det_path.cost() - 43.0).abs() < 1e-9);
    let slip_path = slip.path_from(start).unwrap();
    assert!(!through_slit(&slip_path), "{:?}", slip_path.cells());
    assert!(
        slip_path.cells().iter().any(|c| c.y >= 6),
        "goes over the block"
    );
    // In the slit only east and west are allowed and every slip hits a wall and wastes the
    // step, so a slit cell's Bellman equation is V = 1/(1 − 0.3) + min(V(west), V(east)).
    let v = |x| slip.value(Cell::new(x, 3)).unwrap();
    assert!((v(24) - (1.0 / 0.7 + v(23).min(v(25)))).abs() < 1e-6);
    // Never cheaper than the deterministic values.
    for y in 0..g.height() {
        for x in 0..g.width() {
            let c = Cell::new(x, y);
            if let (Some(a), Some(b)) = (det.value(c), slip.value(c)) {
                assert!(b >= a - 1e-9, "{c:?}: {b} < {a}");
            }
        }
    }
    assert!(slip.sweep_stats().sweeps > 1);
}

#[test]
fn an_obstacle_in_the_door_reroutes_through_the_other_door() {
    let mut g = room(120, 80, RES);
    fill(&mut g, 59, 61, 0, 80, Occupancy::Occupied);
    fill(&mut g, 59, 61, 15, 33, Occupancy::Free); // lower door, y 0.75..1.65
    fill(&mut g, 59, 61, 55, 73, Occupancy::Free); // upper door, y 2.75..3.65
    let cm = clearance_map(&g);
    let (start, goal) = (Vec2::new(1.0, 1.2), Vec2::new(5.0, 1.2));
    let mut policy = PolicySolver::ShortestPath.solve(&cm, goal).unwrap();
    let before = policy.path_from(start).unwrap();
    assert!(before.points().iter().all(|p| p.y < 2.0));
    // Someone stands in the lower door.
    let person: Vec<Cell> = (56..64)
        .flat_map(|x| (18..30).map(move |y| Cell::new(x, y)))
        .collect();
    let replan = policy.add_obstacles(&person).unwrap();
    assert!(matches!(replan, Replan::Repaired(s) if s.invalidated > 0));
    let after = policy.path_from(start).unwrap();
    assert!(
        after.points().iter().any(|p| p.y > 2.7),
        "{:?}",
        after.points()
    );
    // Exactly what a full recomputation gives.
    for &c in &person {
        g.set(c, Occupancy::Occupied);
    }
    let fresh = PolicySolver::ShortestPath
        .solve(&clearance_map(&g), goal)
        .unwrap();
    for y in 0..80 {
        for x in 0..120 {
            let c = Cell::new(x, y);
            assert_eq!(policy.value(c), fresh.value(c), "{c:?}");
        }
    }
    assert_eq!(policy.reachable_cells(), fresh.reachable_cells());
    // The original cost map (shared before) is untouched.
    assert!(cm.is_traversable(Cell::new(60, 24)));
    // Blocking the goal is an error, reported as such.
    let near_goal: Vec<Cell> = (98..102).map(|x| Cell::new(x, 24)).collect();
    assert!(matches!(
        policy.add_obstacles(&near_goal),
        Err(PlanError::Blocked {
            which: Endpoint::Goal,
            ..
        })
    ));
}

/// A U-shaped building open to the north in a field that reads free out to the map's edge, 0.1 m
/// cells (60 m × 40 m): the U's arms (x = 15 m and 45 m, from y = 5 m to 15 m) end near A (west)
/// and B (east), 27 m apart; the straight line between them crosses the field 9 m from the
/// nearest wall, where an 8 m laser sees nothing.
fn u_in_a_free_field() -> (appeal_map::OccupancyGrid, Vec2, Vec2) {
    let mut g = appeal_map::OccupancyGrid::filled(
        600,
        400,
        0.1,
        appeal_core::Pose2::IDENTITY,
        Occupancy::Free,
    );
    fill(&mut g, 150, 152, 50, 150, Occupancy::Occupied);
    fill(&mut g, 450, 452, 50, 150, Occupancy::Occupied);
    fill(&mut g, 150, 452, 50, 52, Occupancy::Occupied);
    (g, Vec2::new(16.5, 14.0), Vec2::new(43.5, 14.0))
}

#[test]
fn coastal_paths_keep_within_the_lasers_sight_of_the_walls() {
    let (g, a, b) = u_in_a_free_field();
    let far_from_walls = |cm: &Arc<CostMap>| {
        let path = PolicySolver::ShortestPath
            .solve(cm, b)
            .unwrap()
            .path_from(a)
            .unwrap();
        let field = appeal_map::distance::DistanceField::from_grid(
            &g,
            appeal_map::distance::Obstacles::OccupiedOrUnknown,
        );
        let worst = (0..=100)
            .map(|k| path.point_at(path.length() * k as f64 / 100.0).unwrap())
            .map(|p| field.metres(g.to_cell(p).unwrap()))
            .fold(0.0, f64::max);
        (worst, path.length())
    };
    let coastal = clearance_map(&g);
    assert!(coastal.view_share(g.to_cell(Vec2::new(30.0, 14.0)).unwrap()) < Some(0.05));
    let (worst, length) = far_from_walls(&coastal);
    // Down the inside of the U along its walls: never more than a few metres from one.
    assert!(
        worst < 6.0,
        "{worst} m from the nearest wall, path {length} m"
    );
    assert!(length > 30.0, "{length}");
    // Without the coastal term the path is the straight line across the void.
    let blind = Arc::new(
        CostMap::new(
            &g,
            CostMapConfig {
                coastal_weight: 0.0,
                ..Default::default()
            },
        )
        .unwrap(),
    );
    assert_eq!(blind.view_share(Cell::new(300, 240)), None);
    let (worst, length) = far_from_walls(&blind);
    assert!(worst > 8.0 && length < 28.0, "{worst} m, {length} m");
}

#[test]
fn inside_a_building_the_coastal_term_changes_nothing() {
    // A closed 10 m × 2 m corridor: every cell sees its walls.
    let g = room(200, 40, RES);
    let cm = clearance_map(&g);
    assert_eq!(cm.view_share(Cell::new(100, 20)), None);
    let off = CostMap::new(
        &g,
        CostMapConfig {
            coastal_weight: 0.0,
            ..Default::default()
        },
    )
    .unwrap();
    for c in [Cell::new(100, 20), Cell::new(5, 5), Cell::new(190, 30)] {
        assert_eq!(cm.factor(c), off.factor(c));
    }
}
