//! Plan projection per decision: PROJ and PROJ(1) on the generated office, by distance to the
//! goal, with the analytic cost model and with a model tree learned from collected data.
//!
//! `cargo bench -p appeal-agent --bench projection`. The paper's claim is that projection is
//! "negligible effort"; the targets are PROJ ≤ 2 ms median and PROJ(1) ≤ 0.2 ms per decision.

use appeal_agent::domain::NavTask;
use appeal_agent::projection::{ProjectionConfig, ProjectionProblem, project};
use appeal_agent::{AgentConfig, AnalyticModel, CostModel, FEATURE_NAMES, World};
use appeal_core::Vec2;
use appeal_learn::{Dataset, ModelTree};
use appeal_map::{OfficeParams, generate_office};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// A model tree fitted to the analytic model's predictions plus structure, so the bench measures
/// a real tree of realistic size without running the simulator.
fn learned_like(world: &World, pairs: &[(Vec2, Vec2)]) -> ModelTree {
    let analytic = AnalyticModel::default();
    let mut rows = Vec::new();
    let mut y = Vec::new();
    for &(a, b) in pairs {
        let policy = world.policy(b).unwrap();
        let path = policy.path_from(a).unwrap();
        let mut s = 0.0;
        while s + 1.0 < path.length() {
            for d in [1.0, 2.0, 4.0] {
                let end = (s + d).min(path.length());
                let here = path.point_at(s).unwrap();
                let f = appeal_agent::path_features_between(
                    world,
                    appeal_core::Pose2::new(here.x, here.y, path.heading_at(s)),
                    &path,
                    s,
                    end,
                );
                let mut r = f.as_slice().to_vec();
                r.push(d);
                let t =
                    analytic.raw_predict(&f, d) * (1.0 + 0.1 * f.narrow_passage_counter().min(5.0));
                rows.push(r);
                y.push(t);
            }
            s += 0.7;
        }
    }
    let mut names: Vec<String> = FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
    names.push("Expansion".into());
    let data = Dataset::new(names, "Duration", rows, y).unwrap();
    ModelTree::params().fit(&data).unwrap()
}

fn bench(c: &mut Criterion) {
    let office = generate_office(&OfficeParams::default()).unwrap();
    let world = World::new(office.grid.clone(), AgentConfig::default()).unwrap();
    let goals: Vec<Vec2> = office.goals.iter().map(|g| g.position()).collect();
    // Start/goal pairs grouped by the length of the optimal path between them.
    let mut by_length: Vec<(f64, Vec2, Vec2)> = Vec::new();
    for &a in &goals {
        for &b in &goals {
            if a != b {
                let len = world.policy(b).unwrap().path_from(a).unwrap().length();
                by_length.push((len, a, b));
            }
        }
    }
    let pairs: Vec<(Vec2, Vec2)> = by_length
        .iter()
        .step_by(7)
        .map(|&(_, a, b)| (a, b))
        .collect();
    let tree = learned_like(&world, &pairs);
    let learned = appeal_agent::LearnedModel::from_tree(tree, "bench").unwrap();
    let analytic = AnalyticModel::default();
    let models: [(&str, &dyn CostModel); 2] = [("tree", &learned), ("analytic", &analytic)];

    let mut group = c.benchmark_group("projection");
    for target in [5.0, 10.0, 20.0, 40.0] {
        let Some(&(len, a, b)) = by_length
            .iter()
            .min_by(|x, y| (x.0 - target).abs().total_cmp(&(y.0 - target).abs()))
        else {
            continue;
        };
        let policy = world.policy(b).unwrap();
        let path = policy.path_from(a).unwrap();
        for (name, model) in models {
            for (label, horizon) in [("PROJ", None), ("PROJ(1)", Some(1))] {
                let problem = ProjectionProblem {
                    world: &world,
                    model,
                    path: &path,
                    goal: b,
                    s0: 0.0,
                    theta0: 0.0,
                    config: ProjectionConfig {
                        horizon,
                        ..ProjectionConfig::default()
                    },
                };
                let nodes = project(&problem).map_or(0, |r| r.nodes);
                let id =
                    BenchmarkId::new(format!("{label}/{name}"), format!("{len:.0}m/{nodes}nodes"));
                group.bench_with_input(id, &problem, |bench, p| {
                    bench.iter(|| black_box(project(p)))
                });
            }
        }
    }
    group.finish();
    let _ = NavTask::MdpGoto { goal: Vec2::ZERO };
}

criterion_group!(benches, bench);
criterion_main!(benches);
