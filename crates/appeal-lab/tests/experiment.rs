//! A small experiment end to end: collect, learn, evaluate four methods, test, report — and the
//! same seed gives the same report byte for byte whatever the number of threads.

use appeal_lab::experiment::report::{OUTPUT_FILES, check_output, write_report};
use appeal_lab::experiment::{ExperimentConfig, Overrides, Silent, run_experiment};
use std::path::Path;

const SMALL: &str = r#"
name = "small"
seed = 5
[scenario]
tour = ["g0", "g2", "g11"]
[collect]
examples = 300
tasks_per_episode = 4
[learn]
leaves = "multi"
[evaluate]
runs = 2
[stats]
resamples = 499
"#;

fn run_in(threads: usize, dir: &Path) {
    let config = ExperimentConfig::parse(SMALL, Path::new("small.toml")).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let result = pool
        .install(|| run_experiment(config, Overrides::default(), &Silent))
        .unwrap();
    assert_eq!(result.examples.len(), 300);
    assert_eq!(result.summaries.len(), 4);
    // Every method drove the 3-task tour twice.
    for s in &result.summaries {
        assert_eq!(s.run_totals.len(), 2);
        assert!(s.mean_total > 10.0, "{}: {}", s.method, s.mean_total);
    }
    assert_eq!(result.table.n, 6);
    for i in 0..4 {
        assert_eq!(result.table.p[i][i], 0.5);
    }
    write_report(&result, dir).unwrap();
}

#[test]
fn same_seed_same_report_whatever_the_threads() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    run_in(1, a.path());
    run_in(2, b.path());
    for f in OUTPUT_FILES {
        let x = std::fs::read(a.path().join(f)).unwrap();
        let y = std::fs::read(b.path().join(f)).unwrap();
        assert!(!x.is_empty(), "{f} is empty");
        assert!(x == y, "{f} differs between 1 and 2 threads");
    }
    let md = std::fs::read_to_string(a.path().join("report.md")).unwrap();
    assert!(md.contains("| A vs. B |") && md.contains("PROJ(1)"), "{md}");
    // A second run into the same directory is refused without --force.
    assert!(check_output(a.path(), false).is_err());
    assert!(check_output(a.path(), true).is_ok());
}

/// The training examples of a tiny experiment in `world` (TOML sections).
fn examples_in(world: &str) -> Vec<appeal_agent::ApproachRecord> {
    let text = format!(
        "seed = 3\n[scenario]\ntour = [\"g0\", \"g2\"]\n[collect]\nexamples = 30\n\
         tasks_per_episode = 2\n[evaluate]\nmethods = [\"default\"]\nruns = 1\n\
         [stats]\nresamples = 99\n{world}"
    );
    let config = ExperimentConfig::parse(&text, Path::new("tiny.toml")).unwrap();
    run_experiment(config, Overrides::default(), &Silent)
        .unwrap()
        .examples
}

#[test]
fn collect_world_is_where_the_training_data_come_from() {
    let people = "[world.people]\ncount = 3\n";
    let among_people = examples_in(people);
    let simulator = examples_in(&format!("{people}[collect.world]\n"));
    let nobody = examples_in("");
    assert!(!simulator.is_empty());
    // With `[collect.world]` the data come from the simulator's own world, not the one
    // evaluated in.
    assert_eq!(simulator, nobody);
    assert_ne!(simulator, among_people);
}
