//! Invariants of the policy on random maps: the Bellman equation holds at every reachable cell,
//! paths cost what the start's value says, never cut corners and only use traversable cells;
//! value iteration without slip equals Dijkstra; repairs equal full recomputations.

mod common;

use std::sync::Arc;

use appeal_core::{Pose2, Vec2};
use appeal_map::{Cell, Occupancy, OccupancyGrid};
use appeal_mdp::{CostMap, CostMapConfig, Move, Policy, PolicySolver, ValueIterationConfig};
use proptest::prelude::*;

/// A random map: a room with scattered blocks, from a seed (xorshift, so shrinking is simple).
fn random_grid(w: usize, h: usize, seed: u64, density: u64) -> OccupancyGrid {
    let mut g = common::room(w, h, 0.1);
    let mut s = seed | 1;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    for _ in 0..(w * h) as u64 * density / 400 {
        let (x, y) = ((rnd() % w as u64) as usize, (rnd() % h as u64) as usize);
        let (bw, bh) = (1 + (rnd() % 3) as usize, 1 + (rnd() % 3) as usize);
        for yy in y..(y + bh).min(h) {
            for xx in x..(x + bw).min(w) {
                g.set(
                    Cell::new(xx, yy),
                    if rnd() % 9 == 0 {
                        Occupancy::Unknown
                    } else {
                        Occupancy::Occupied
                    },
                );
            }
        }
    }
    g
}

fn cost_map(g: &OccupancyGrid, clearance: bool) -> Arc<CostMap> {
    Arc::new(if clearance {
        CostMap::new(
            g,
            CostMapConfig {
                robot_radius: 0.1,
                preferred_clearance: 0.4,
                clearance_weight: 3.0,
                ..Default::default()
            },
        )
        .unwrap()
    } else {
        CostMap::shortest_path(g).unwrap()
    })
}

fn cells(g: &OccupancyGrid) -> impl Iterator<Item = Cell> + '_ {
    (0..g.height()).flat_map(move |y| (0..g.width()).map(move |x| Cell::new(x, y)))
}

/// The `pick`-th traversable cell (modulo their number).
fn pick_cell(cm: &CostMap, pick: usize) -> Option<Cell> {
    let all: Vec<Cell> = cells(cm.grid()).filter(|&c| cm.is_traversable(c)).collect();
    (!all.is_empty()).then(|| all[pick % all.len()])
}

fn neighbour(c: Cell, m: Move) -> Cell {
    let (dx, dy) = m.delta();
    Cell::new((c.x as i64 + dx) as usize, (c.y as i64 + dy) as usize)
}

/// min over allowed moves of cost + V(neighbour), and whether any neighbour is reachable.
fn bellman_rhs(cm: &CostMap, p: &Policy, c: Cell) -> Option<f64> {
    Move::ALL
        .into_iter()
        .filter_map(|m| Some(cm.move_cost(c, m)? + p.value(neighbour(c, m))?))
        .min_by(f64::total_cmp)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn value_function_satisfies_the_bellman_equation(
        w in 8usize..40, h in 8usize..40, seed in any::<u64>(), density in 0u64..60,
        pick in any::<usize>(), clearance in any::<bool>(),
    ) {
        let g = random_grid(w, h, seed, density);
        let cm = cost_map(&g, clearance);
        let Some(goal) = pick_cell(&cm, pick) else { return Ok(()) };
        let p = PolicySolver::ShortestPath.solve(&cm, g.to_world(goal)).unwrap();
        let mut reachable = 0;
        for c in cells(&g) {
            match p.value(c) {
                Some(v) if c == goal => { prop_assert_eq!(v, 0.0); reachable += 1; }
                Some(v) => {
                    reachable += 1;
                    prop_assert!(cm.is_traversable(c));
                    let rhs = bellman_rhs(&cm, &p, c).unwrap();
                    prop_assert!((v - rhs).abs() <= 1e-12 * v, "{:?}: V = {} but min = {}", c, v, rhs);
                    // The action is a minimiser.
                    let m = p.action(c).unwrap();
                    let q = cm.move_cost(c, m).unwrap() + p.value(neighbour(c, m)).unwrap();
                    prop_assert!((q - v).abs() <= 1e-12 * v);
                }
                None => prop_assert!(bellman_rhs(&cm, &p, c).is_none() || !cm.is_traversable(c)),
            }
        }
        prop_assert_eq!(reachable, p.reachable_cells());
    }

    #[test]
    fn paths_cost_the_start_value_and_stay_on_traversable_cells(
        w in 8usize..40, h in 8usize..40, seed in any::<u64>(), density in 0u64..50,
        pick in any::<usize>(), pick2 in any::<usize>(), clearance in any::<bool>(),
        fx in 0.0f64..1.0, fy in 0.0f64..1.0,
    ) {
        let g = random_grid(w, h, seed, density);
        let cm = cost_map(&g, clearance);
        let (Some(goal), Some(start)) = (pick_cell(&cm, pick), pick_cell(&cm, pick2)) else { return Ok(()) };
        let p = PolicySolver::ShortestPath.solve(&cm, g.to_world(goal)).unwrap();
        // A start anywhere inside its cell.
        let sp = Vec2::new((start.x as f64 + fx) * 0.1, (start.y as f64 + fy) * 0.1);
        let Some(v) = p.value(start) else {
            prop_assert!(p.path_from(sp).is_err());
            return Ok(());
        };
        let path = p.path_from(sp).unwrap();
        prop_assert!((path.cost() - v).abs() <= 1e-9 * v.max(1.0));
        let cs = path.cells();
        prop_assert_eq!(cs[0], start);
        prop_assert_eq!(*cs.last().unwrap(), goal);
        for pair in cs.windows(2) {
            let m = Move::ALL.into_iter().find(|&m| neighbour(pair[0], m) == pair[1]);
            prop_assert!(m.is_some_and(|m| cm.move_allowed(pair[0], m)), "{:?} → {:?}", pair[0], pair[1]);
            if let Some(m) = m.filter(|m| m.is_diagonal()) {
                // no corner cutting: both orthogonal neighbours traversable
                let (dx, dy) = m.delta();
                let a = Cell::new((pair[0].x as i64 + dx) as usize, pair[0].y);
                let b = Cell::new(pair[0].x, (pair[0].y as i64 + dy) as usize);
                prop_assert!(cm.is_traversable(a) && cm.is_traversable(b));
            }
        }
        prop_assert!(cs.iter().all(|&c| cm.is_traversable(c)));
        // The smoothed polyline: interior samples lie on traversable cells; it never costs more
        // length than the chain; start and end are exact.
        prop_assert_eq!(path.start(), Some(sp));
        prop_assert_eq!(path.end(), Some(g.to_world(goal)));
        let chain_len: f64 = cs.windows(2).map(|w| g.to_world(w[0]).distance(g.to_world(w[1]))).sum();
        prop_assert!(path.length() <= chain_len + 0.1 * 2f64.sqrt() + 1e-9);
        let pts = path.points();
        for &q in pts.iter().take(pts.len().saturating_sub(1)).skip(1) {
            prop_assert!(cm.is_traversable(g.to_cell(q).unwrap()));
        }
        let (s_lo, s_hi) = (path.arc_lengths().get(1).copied().unwrap_or(0.0), path.arc_lengths().iter().rev().nth(1).copied().unwrap_or(0.0));
        let mut s = s_lo;
        while s < s_hi {
            let q = path.point_at(s).unwrap();
            prop_assert!(cm.is_traversable(g.to_cell(q).unwrap()), "{:?} at s = {}", q, s);
            s += 0.013;
        }
    }

    #[test]
    fn value_iteration_without_slip_equals_dijkstra_and_slip_never_helps(
        w in 6usize..22, h in 6usize..22, seed in any::<u64>(), density in 0u64..50,
        pick in any::<usize>(), clearance in any::<bool>(), slip in 0.05f64..0.5,
    ) {
        let g = random_grid(w, h, seed, density);
        let cm = cost_map(&g, clearance);
        let Some(goal) = pick_cell(&cm, pick) else { return Ok(()) };
        let gp = g.to_world(goal);
        let det = PolicySolver::ShortestPath.solve(&cm, gp).unwrap();
        let cold = ValueIterationConfig { slip: 0.0, epsilon: 1e-12, warm_start: false, ..Default::default() };
        let vi0 = PolicySolver::ValueIteration(cold).solve(&cm, gp).unwrap();
        let vis = PolicySolver::ValueIteration(ValueIterationConfig { slip, epsilon: 1e-10, ..Default::default() }).solve(&cm, gp).unwrap();
        let vis_cold = PolicySolver::ValueIteration(ValueIterationConfig { slip, epsilon: 1e-10, warm_start: false, ..Default::default() }).solve(&cm, gp).unwrap();
        for c in cells(&g) {
            match (det.value(c), vi0.value(c), vis.value(c), vis_cold.value(c)) {
                (Some(a), Some(b), Some(s), Some(sc)) => {
                    prop_assert!((a - b).abs() <= 1e-6 * a.max(1e-9), "{:?}: {} vs {}", c, a, b);
                    prop_assert!(s >= a - 1e-9, "{:?}: slip {} < det {}", c, s, a);
                    prop_assert!((s - sc).abs() <= 1e-6 * s.max(1.0), "warm {} vs cold {}", s, sc);
                }
                (None, None, None, None) => {}
                other => prop_assert!(false, "{:?}: reachability differs: {:?}", c, other),
            }
        }
        // The slipping policy's path still reaches the goal from every reachable cell.
        if let Some(start) = pick_cell(&cm, pick / 7 + 3).filter(|&c| vis.value(c).is_some()) {
            let path = vis.path_from(g.to_world(start)).unwrap();
            prop_assert_eq!(*path.cells().last().unwrap(), goal);
        }
    }

    #[test]
    fn repair_after_new_obstacles_equals_full_recomputation(
        w in 8usize..40, h in 8usize..40, seed in any::<u64>(), density in 0u64..40,
        pick in any::<usize>(), clearance in any::<bool>(),
        blobs in proptest::collection::vec((0usize..40, 0usize..40, 1usize..4), 1..4),
    ) {
        let mut g = random_grid(w, h, seed, density);
        let cm = cost_map(&g, clearance);
        let Some(goal) = pick_cell(&cm, pick) else { return Ok(()) };
        let mut p = PolicySolver::ShortestPath.solve(&cm, g.to_world(goal)).unwrap();
        let mut new = Vec::new();
        for (x, y, r) in blobs {
            for yy in y..y + r {
                for xx in x..x + r {
                    let c = Cell::new(xx % w, yy % h);
                    // keep the goal and its surroundings free so the policy stays defined
                    if c.x.abs_diff(goal.x) > 6 || c.y.abs_diff(goal.y) > 6 { new.push(c); }
                }
            }
        }
        p.add_obstacles(&new).unwrap();
        for &c in &new { g.set(c, Occupancy::Occupied); }
        let fresh = PolicySolver::ShortestPath.solve(&cost_map(&g, clearance), g.to_world(goal)).unwrap();
        for c in cells(&g) {
            prop_assert_eq!(p.value(c), fresh.value(c), "{:?}", c);
        }
        prop_assert_eq!(p.reachable_cells(), fresh.reachable_cells());
    }
}

#[test]
fn open_room_values_are_octile_distances() {
    let g = OccupancyGrid::filled(30, 20, 0.5, Pose2::IDENTITY, Occupancy::Free);
    let cm = Arc::new(CostMap::shortest_path(&g).unwrap());
    let p = PolicySolver::ShortestPath
        .solve(&cm, g.to_world(Cell::new(3, 4)))
        .unwrap();
    for c in cells(&g) {
        let (dx, dy) = (c.x.abs_diff(3) as f64, c.y.abs_diff(4) as f64);
        let octile = dx.max(dy) - dx.min(dy) + 2f64.sqrt() * dx.min(dy);
        assert!((p.value(c).unwrap() - 0.5 * octile).abs() < 1e-12, "{c:?}");
    }
}
