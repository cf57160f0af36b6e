//! Remote projection over loopback against the local search, in the same run: the round trip
//! of `RemoteProjector::request` (serialize, zenoh query over tcp/127.0.0.1, the server's search,
//! the reply) and `project` itself, on the same problems, interleaved so both see the same
//! machine. Prints median and p99 of each and their ratio.
//!
//! `cargo bench -p appeal-zenoh --bench projection_round_trip [-- ROUNDS]`

use appeal_agent::projection::{ProjectionProblem, project};
use appeal_agent::{AgentConfig, AnalyticModel, CostModel, ProjectionConfig};
use appeal_lab::Scenario;
use appeal_sim::SimConfig;
use appeal_zenoh::{Keys, ProjectionService, RemoteProjector, SessionOptions, serve_projection};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let rounds: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(20);
    let scenario = Scenario::generated(1, SimConfig::default(), AgentConfig::default()).unwrap();
    let model: Arc<dyn CostModel> = Arc::new(AnalyticModel::default());
    // Every ordered pair of the first goals: paths of a few metres to across the office.
    let n = scenario.goals.len().min(5);
    let mut paths = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let start = scenario.start_pose(i, j);
            let goal = scenario.goals[j].position();
            if let Ok(path) = scenario
                .world
                .policy(goal)
                .and_then(|p| p.path_from(start.position()))
            {
                paths.push((path, goal, start.theta));
            }
        }
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let (stop, world, model) = (
            Arc::clone(&stop),
            Arc::clone(&scenario.world),
            Arc::clone(&model),
        );
        let session = SessionOptions::listen_on(&ep).open().unwrap();
        std::thread::spawn(move || {
            let service = ProjectionService::new(world, model, "analytic".into());
            serve_projection(&session, &Keys::default(), &service, &stop, |_, _| {}).unwrap()
        })
    };
    let session = SessionOptions::connect_to(&ep).open().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let remote = RemoteProjector::new(
        &session,
        &Keys::default(),
        Duration::from_secs(5),
        &scenario.world,
        "analytic".into(),
    )
    .unwrap();
    let (mut local_ms, mut remote_ms, mut nodes) = (Vec::new(), Vec::new(), 0usize);
    for round in 0..=rounds {
        for (path, goal, theta0) in &paths {
            let p = ProjectionProblem {
                world: &scenario.world,
                model: &*model,
                path,
                goal: *goal,
                s0: 0.0,
                theta0: *theta0,
                config: ProjectionConfig::default(),
            };
            let t = Instant::now();
            let here = project(&p);
            let local = t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            let there = remote.request(&p).expect("the server answers");
            let trip = t.elapsed().as_secs_f64() * 1e3;
            assert_eq!(here, there, "the remote answer differs from the local one");
            // Round 0 warms caches and the connection.
            if round > 0 {
                local_ms.push(local);
                remote_ms.push(trip);
                nodes += here.map_or(0, |r| r.nodes);
            }
        }
    }
    stop.store(true, Ordering::SeqCst);
    let report = server.join().unwrap();
    let count = local_ms.len();
    let (lm, lp) = (quantile(&mut local_ms, 0.5), quantile(&mut local_ms, 0.99));
    let (rm, rp) = (
        quantile(&mut remote_ms, 0.5),
        quantile(&mut remote_ms, 0.99),
    );
    println!(
        "{count} projections timed ({} problems × {rounds} rounds, {:.0} nodes each); the server answered {} (round 0 warms up, untimed)",
        paths.len(),
        nodes as f64 / count as f64,
        report.answered
    );
    println!("local search:              median {lm:.3} ms, p99 {lp:.3} ms");
    println!("remote round trip (tcp/127.0.0.1): median {rm:.3} ms, p99 {rp:.3} ms");
    println!(
        "remote / local: median {:.2}×, p99 {:.2}×; round-trip overhead at the median {:.3} ms",
        rm / lm,
        rp / lp,
        rm - lm
    );
}
