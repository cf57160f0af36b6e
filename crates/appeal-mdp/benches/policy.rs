//! Policy computation for MDPgoto on a real building map, against the `pathfinding` crate's
//! Dijkstra on the same grid and costs, plus value iteration, path extraction and replanning.
//!
//! Map: ../shared/data/maps/willow_garage_full_0.05 (1165 × 945 cells, real SLAM map of the
//! Willow Garage office) when present; otherwise a generated office of similar size.
//! Run: `cargo bench -p appeal-mdp --bench policy`. The summary lines printed first give the
//! problem size and the path-extraction cost per metre.

use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

use appeal_core::{Pose2, Vec2};
use appeal_map::{Cell, Occupancy, OccupancyGrid};
use appeal_mdp::{CostMap, CostMapConfig, Move, Policy, PolicySolver, ValueIterationConfig};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

fn load_grid() -> (OccupancyGrid, &'static str) {
    if let Some(dir) = appeal_testkit::shared_data("maps/willow_garage_full_0.05") {
        match appeal_map::load_map(&dir.join("willow-full-0.05.yaml")) {
            Ok(m) => return (m.grid, "willow_garage_full_0.05"),
            Err(e) => {
                eprintln!("cannot load the Willow Garage map ({e}); using a generated office")
            }
        }
    }
    (generated_office(1165, 945), "generated office 1165x945")
}

/// Rooms of 4 m × 4 m behind 0.1 m walls, each wall with a 1 m door at a seeded position.
fn generated_office(w: usize, h: usize) -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(w, h, 0.05, Pose2::IDENTITY, Occupancy::Free);
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = |n: usize| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % n as u64) as usize
    };
    for y in 0..h {
        for x in 0..w {
            if x < 2 || y < 2 || x >= w - 2 || y >= h - 2 || x % 80 < 2 || y % 80 < 2 {
                g.set(Cell::new(x, y), Occupancy::Occupied);
            }
        }
    }
    for by in 0..h / 80 {
        for bx in 0..w / 80 {
            let (x0, y0) = (bx * 80, by * 80);
            let (dx, dy) = (x0 + 10 + rnd(50), y0 + 10 + rnd(50));
            for t in 0..20 {
                for k in 0..2 {
                    if x0 + 80 + k < w - 2 && y0 + 2 + t < h {
                        g.set(Cell::new(x0 + 80 + k, (dy + t).min(h - 3)), Occupancy::Free);
                    }
                    if y0 + 80 + k < h - 2 {
                        g.set(Cell::new((dx + t).min(w - 3), y0 + 80 + k), Occupancy::Free);
                    }
                }
            }
        }
    }
    g
}

/// A goal in the largest reachable region: the traversable cell nearest the map centre whose
/// policy reaches at least half of the traversable cells (else the best found).
fn pick_goal(cm: &Arc<CostMap>) -> (Vec2, Policy) {
    let geo = *cm.geometry();
    let mut best: Option<(Vec2, Policy)> = None;
    for k in 0..40 {
        let f = 0.5 + 0.1 * ((k % 7) as f64 - 3.0);
        let g = 0.5 + 0.1 * ((k / 7) as f64 - 3.0);
        let p = geo.to_world(Cell::new(
            (f * geo.width as f64) as usize,
            (g * geo.height as f64) as usize,
        ));
        let Some(c) = cm.nearest_traversable(p) else {
            continue;
        };
        let goal = geo.to_world(c);
        let policy = PolicySolver::ShortestPath.solve(cm, goal).unwrap();
        let better = best
            .as_ref()
            .is_none_or(|(_, b)| policy.reachable_cells() > b.reachable_cells());
        let enough = policy.reachable_cells() * 2 >= cm.traversable_cells();
        if better {
            best = Some((goal, policy));
        }
        if enough {
            break;
        }
    }
    best.expect("the map has traversable cells")
}

/// Fixed-point step costs (2^-32 m) for the `pathfinding` baseline, which needs `Ord` costs.
fn fixed(c: f64) -> u64 {
    (c * 4_294_967_296.0).round() as u64
}

fn neighbour(c: Cell, m: Move) -> Cell {
    let (dx, dy) = m.delta();
    Cell::new((c.x as i64 + dx) as usize, (c.y as i64 + dy) as usize)
}

/// Seeded reachable start cells far from the goal.
fn starts(policy: &Policy, cm: &CostMap, n: usize) -> Vec<Vec2> {
    let geo = *cm.geometry();
    let mut s = 12345u64;
    let mut out = Vec::new();
    while out.len() < n {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let c = Cell::new(
            (s % geo.width as u64) as usize,
            ((s >> 32) % geo.height as u64) as usize,
        );
        if policy.value(c).is_some_and(|v| v > 10.0) {
            out.push(geo.to_world(c));
        }
    }
    out
}

/// CPU time this thread has run (Linux `CLOCK_THREAD_CPUTIME_ID`), so the figures printed below
/// do not count time spent waiting for a core on a busy machine. `None` elsewhere.
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
fn thread_cpu_time() -> Option<Duration> {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid, exclusively borrowed `ts`.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then(|| Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32))
}

#[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
fn thread_cpu_time() -> Option<Duration> {
    None
}

/// Median CPU time of `runs` calls of `f` (wall time where CPU time is unavailable).
fn cpu_median<T>(runs: usize, mut f: impl FnMut() -> T) -> Duration {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let (c0, w0) = (thread_cpu_time(), Instant::now());
            black_box(f());
            match (c0, thread_cpu_time()) {
                (Some(a), Some(b)) => b - a,
                _ => w0.elapsed(),
            }
        })
        .collect();
    times.sort();
    times[runs / 2]
}

fn bench(c: &mut Criterion) {
    let (grid, name) = load_grid();
    let t = Instant::now();
    let cm = Arc::new(CostMap::new(&grid, CostMapConfig::default()).unwrap());
    let build = t.elapsed();
    let (goal, policy) = pick_goal(&cm);
    eprintln!(
        "map {name}: {}x{} = {} cells, {} traversable, {} reachable from goal ({:.2}, {:.2}); cost map built in {:.1} ms",
        grid.width(),
        grid.height(),
        grid.width() * grid.height(),
        cm.traversable_cells(),
        policy.reachable_cells(),
        goal.x,
        goal.y,
        build.as_secs_f64() * 1e3
    );

    // CPU-time medians first (the criterion figures below are wall time).
    let goal_cell = grid.to_cell(goal).unwrap();
    let build_cpu = cpu_median(5, || CostMap::new(&grid, CostMapConfig::default()).unwrap());
    let ours = cpu_median(15, || PolicySolver::ShortestPath.solve(&cm, goal).unwrap());
    let theirs = cpu_median(5, || {
        pathfinding::directed::dijkstra::dijkstra_all(&goal_cell, |&c: &Cell| {
            let cm = &cm;
            Move::ALL
                .into_iter()
                .filter_map(move |m| cm.move_cost(c, m).map(|k| (neighbour(c, m), fixed(k))))
        })
    });
    eprintln!(
        "CPU time, median: cost map {:.1} ms; shortest-path policy {:.2} ms, pathfinding::dijkstra_all {:.2} ms: {:.1}x faster",
        build_cpu.as_secs_f64() * 1e3,
        ours.as_secs_f64() * 1e3,
        theirs.as_secs_f64() * 1e3,
        theirs.as_secs_f64() / ours.as_secs_f64()
    );

    let mut g = c.benchmark_group("policy");
    g.sample_size(20).measurement_time(Duration::from_secs(8));
    g.bench_function("cost_map (distance transform + costs)", |b| {
        b.iter(|| CostMap::new(black_box(&grid), CostMapConfig::default()).unwrap())
    });
    g.bench_function("shortest_path policy (radix-heap Dijkstra)", |b| {
        b.iter(|| {
            PolicySolver::ShortestPath
                .solve(black_box(&cm), goal)
                .unwrap()
        })
    });
    g.bench_function("pathfinding::dijkstra_all (same grid and costs)", |b| {
        b.iter(|| {
            pathfinding::directed::dijkstra::dijkstra_all(&goal_cell, |&c: &Cell| {
                let cm = &cm;
                Move::ALL
                    .into_iter()
                    .filter_map(move |m| cm.move_cost(c, m).map(|k| (neighbour(c, m), fixed(k))))
            })
        })
    });
    g.finish();

    let mut g = c.benchmark_group("value_iteration");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    let vi = PolicySolver::ValueIteration(ValueIterationConfig::default());
    let p = vi.solve(&cm, goal).unwrap();
    eprintln!(
        "value iteration (slip 0.1, warm start, ε 1e-6 m): {} sweeps, residual {:e}",
        p.sweep_stats().sweeps,
        p.sweep_stats().residual
    );
    let vi_cpu = cpu_median(3, || vi.solve(&cm, goal).unwrap());
    eprintln!(
        "CPU time, median: value iteration {:.1} ms ({:.0}x the shortest-path policy)",
        vi_cpu.as_secs_f64() * 1e3,
        vi_cpu.as_secs_f64() / ours.as_secs_f64()
    );
    g.bench_function("slip 0.1, warm start", |b| {
        b.iter(|| vi.solve(black_box(&cm), goal).unwrap())
    });
    g.finish();

    let from = starts(&policy, &cm, 32);
    let metres: f64 = from
        .iter()
        .map(|&s| policy.path_from(s).unwrap().length())
        .sum();
    let cells: usize = from
        .iter()
        .map(|&s| policy.path_from(s).unwrap().cells().len())
        .sum();
    eprintln!(
        "path_from: {} starts, {:.1} m of path in total ({:.1} m each, {} chain cells); divide the time below by {:.1} for the time per metre",
        from.len(),
        metres,
        metres / from.len() as f64,
        cells / from.len(),
        metres
    );
    let mut scratch = appeal_mdp::Path::default();
    let pf = cpu_median(15, || {
        for &s in &from {
            policy.path_from_into(s, &mut scratch).unwrap();
        }
    });
    eprintln!(
        "CPU time, median: path_from {:.2} µs per metre ({:.1} µs per path)",
        pf.as_secs_f64() * 1e6 / metres,
        pf.as_secs_f64() * 1e6 / from.len() as f64
    );
    let mut g = c.benchmark_group("path_from");
    g.bench_function("32 paths (reusing one Path)", |b| {
        let mut path = appeal_mdp::Path::default();
        b.iter(|| {
            for &s in &from {
                policy.path_from_into(s, &mut path).unwrap();
                black_box(path.length());
            }
        })
    });
    g.finish();

    // Replanning: a person (0.5 m × 0.5 m) appears on the optimal path 3 m ahead of a start.
    let start = from[0];
    let path = policy.path_from(start).unwrap();
    let centre = grid.to_cell(path.point_at(3.0).unwrap()).unwrap();
    let person: Vec<Cell> = (0..10)
        .flat_map(|dy| (0..10).map(move |dx| Cell::new(centre.x + dx - 5, centre.y + dy - 5)))
        .collect();
    let owned = || {
        PolicySolver::ShortestPath
            .solve(&Arc::new((*cm).clone()), goal)
            .unwrap()
    };
    let repair = {
        let mut times: Vec<Duration> = (0..9)
            .map(|_| {
                let mut p = owned();
                let t0 = thread_cpu_time();
                let r = p.add_obstacles(&person).unwrap();
                let dt = thread_cpu_time()
                    .zip(t0)
                    .map(|(b, a)| b - a)
                    .unwrap_or_default();
                black_box(r);
                dt
            })
            .collect();
        times.sort();
        times[4]
    };
    let full = cpu_median(9, || {
        let mut m = (*cm).clone();
        m.add_obstacles(&person);
        PolicySolver::ShortestPath
            .solve(&Arc::new(m), goal)
            .unwrap()
    });
    let mut probe = owned();
    eprintln!(
        "CPU time, median: replanning after a 0.5 m obstacle on the path: local repair {:.2} ms ({:?}), full recompute {:.2} ms",
        repair.as_secs_f64() * 1e3,
        probe.add_obstacles(&person).unwrap(),
        full.as_secs_f64() * 1e3
    );
    let mut g = c.benchmark_group("replan");
    g.sample_size(20).measurement_time(Duration::from_secs(8));
    g.bench_function("local repair (add_obstacles on the policy)", |b| {
        // Set up a policy that owns its cost map, so the repair does not copy a shared one.
        b.iter_batched(
            || {
                PolicySolver::ShortestPath
                    .solve(&Arc::new((*cm).clone()), goal)
                    .unwrap()
            },
            |mut p| {
                black_box(p.add_obstacles(&person).unwrap());
                p
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("full recompute (cost map update + new policy)", |b| {
        b.iter_batched(
            || (*cm).clone(),
            |mut m| {
                m.add_obstacles(&person);
                let m = Arc::new(m);
                PolicySolver::ShortestPath.solve(&m, goal).unwrap()
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
