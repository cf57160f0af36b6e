//! A small experiment end to end: collect, learn, evaluate four methods, test, report — and the
//! same seed gives the same report byte for byte whatever the number of threads. When tasks fail,
//! the report says so first and compares only what every method completed, or nothing.

use appeal_lab::experiment::report::{OUTPUT_FILES, check_output, write_report};
use appeal_lab::experiment::{
    ExperimentConfig, ExperimentResult, Overrides, Silent, run_experiment,
};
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
    // 300 to fit on and 20 % of all held out as whole episodes: 375 collected.
    assert_eq!(result.examples.len(), 375);
    assert_eq!(result.episodes_of.len(), 375);
    let test = result.model.test.expect("held-out episodes");
    assert!(
        (60..=140).contains(&test.n),
        "{} held out: whole episodes of about 75 examples",
        test.n
    );
    assert_eq!(result.model.test_rows.map(|m| m.n), Some(test.n));
    assert_eq!(result.summaries.len(), 4);
    // Every method drove the 3-task tour twice.
    for s in &result.summaries {
        assert_eq!(s.run_totals.len(), 2);
        assert!(s.mean_total > 10.0, "{}: {}", s.method, s.mean_total);
    }
    let table = result
        .table
        .as_ref()
        .expect("no task failed: the comparison is made");
    assert_eq!(table.n, 6);
    for i in 0..4 {
        assert_eq!(table.p[i][i], 0.5);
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
        // No reliability plot when the held-out episodes were too few to calibrate intervals on.
        if f == "reliability.png" && !a.path().join(f).exists() {
            assert!(!b.path().join(f).exists());
            continue;
        }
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

/// A tiny experiment (the tour g0 → g2 → g0) comparing `methods` (a TOML list) over `runs` runs,
/// with `more` TOML appended after `[stats]`: its plain keys are statistics (`max_failure_rate`),
/// then sections (`[world.people]`).
fn tiny(methods: &str, runs: usize, more: &str) -> ExperimentResult {
    let text = format!(
        "seed = 3\n[scenario]\ntour = [\"g0\", \"g2\"]\n[collect]\nexamples = 30\n\
         tasks_per_episode = 2\n[evaluate]\nmethods = {methods}\nruns = {runs}\n\
         [stats]\nresamples = 99\n{more}"
    );
    let config = ExperimentConfig::parse(&text, Path::new("tiny.toml")).unwrap();
    run_experiment(config, Overrides::default(), &Silent).unwrap()
}

/// The training examples of a tiny experiment in `world` (TOML sections).
fn examples_in(world: &str) -> Vec<appeal_agent::ApproachRecord> {
    tiny("[\"default\"]", 1, world).examples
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

/// People who do not yield to the robot (`avoid_robot = false`, a stress setting) walk into it;
/// the training data come from the simulator's own world, where nobody walks.
fn non_yielding_people(count: usize) -> String {
    format!("[world.people]\ncount = {count}\navoid_robot = false\n[collect.world]\n")
}

#[test]
fn when_most_tasks_fail_the_comparison_is_withheld_and_the_report_says_why() {
    let result = tiny("[\"default\", \"proj\"]", 2, &non_yielding_people(40));
    for s in &result.summaries {
        assert!(
            s.failures * 20 > s.tasks,
            "{}: {} of {} failed",
            s.method,
            s.failures,
            s.tasks
        );
        assert_eq!(s.tasks, 4);
        assert_eq!(s.failures_by_reason.values().sum::<usize>(), s.failures);
        assert!(s.improvement.is_none() && s.mean_task_compared.is_none());
    }
    assert!(result.table.is_none());
    let why = result.comparison.withheld.clone().expect("withheld");
    assert!(
        why.contains("above the experiment's max_failure_rate 5 %"),
        "{why}"
    );
    for s in &result.summaries {
        let said = format!("{} failed {} of 4 tasks (", s.method, s.failures);
        assert!(why.contains(&said), "{why}");
    }

    let dir = tempfile::tempdir().unwrap();
    // An earlier run's pvalues.csv must not stay behind looking like this run's.
    std::fs::write(dir.path().join("pvalues.csv"), "stale").unwrap();
    write_report(&result, dir.path()).unwrap();
    assert!(!dir.path().join("pvalues.csv").exists());

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let c = &summary["comparison"];
    assert_eq!(c["withheld"].as_str(), Some(why.as_str()));
    assert_eq!(c["tasks_per_method"], 4);
    assert_eq!(
        c["compared_tasks"].as_u64().unwrap() + c["excluded_tasks"].as_u64().unwrap(),
        4
    );
    assert!(summary["pvalues"].is_null());
    for (m, s) in summary["methods"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&result.summaries)
    {
        assert_eq!(m["failed"], s.failures);
        assert_eq!(m["failures"], s.failures);
        assert!(m["improvement_percent"].is_null());
        let by = m["failures_by_reason"].as_object().unwrap();
        assert_eq!(
            by.values().map(|n| n.as_u64().unwrap()).sum::<u64>(),
            s.failures as u64
        );
    }

    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    // The failures come first, before anything else is said.
    let first_section = md.lines().find(|l| l.starts_with("## "));
    assert_eq!(first_section, Some("## Failed tasks"), "{md}");
    assert!(md.contains(&format!("Comparison withheld: {why}.")), "{md}");
    assert!(
        !md.contains("| A vs. B |") && !md.contains("faster than"),
        "{md}"
    );
    assert!(!md.contains("pvalues.csv"), "{md}");
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    let first_h2 = html.find("<h2>").map(|i| &html[i..i + 20]);
    assert_eq!(
        first_h2,
        Some("<h2>Failed tasks</h2"),
        "first section of the HTML"
    );
    assert!(!html.contains("A vs. B"));
}

#[test]
fn with_some_failures_only_tasks_every_method_completed_are_compared() {
    // A few non-yielding people make some tasks fail; allowing any failure rate, the comparison
    // is made on what is left.
    let more = format!("max_failure_rate = 1\n{}", non_yielding_people(4));
    let result = tiny("[\"default\", \"proj\"]", 3, &more);
    // Worked out here from the task reports, independently of the pipeline.
    let mut expected = Vec::new();
    for r in 0..3 {
        for t in 0..2 {
            let all_done = result.summaries.iter().all(|s| {
                result
                    .runs
                    .iter()
                    .find(|e| e.method == s.method && e.run == r)
                    .is_some_and(|e| e.result.reports[t].outcome.is_done())
            });
            if all_done {
                expected.push((r, t));
            }
        }
    }
    let failed: usize = result.summaries.iter().map(|s| s.failures).sum();
    assert!(
        failed > 0 && expected.len() >= 2,
        "this world should make some but not all tasks fail ({failed} failed, {} pairs): \
         choose another people count",
        expected.len()
    );
    let c = &result.comparison;
    assert_eq!(c.compared, expected);
    assert_eq!(c.withheld, None);
    assert_eq!(c.excluded(), 6 - expected.len());
    let table = result.table.as_ref().expect("compared");
    assert_eq!(table.n, expected.len());
    // The compared mean is over the kept pairs only.
    for s in &result.summaries {
        let times: Vec<f64> = expected
            .iter()
            .map(|&(r, t)| {
                let e = result
                    .runs
                    .iter()
                    .find(|e| e.method == s.method && e.run == r)
                    .unwrap();
                e.result.reports[t].seconds
            })
            .collect();
        let mean = times.iter().sum::<f64>() / times.len() as f64;
        assert!(
            (s.mean_task_compared.unwrap() - mean).abs() < 1e-9,
            "{}",
            s.method
        );
    }
    assert!(result.summaries[1].improvement.is_some());

    let dir = tempfile::tempdir().unwrap();
    write_report(&result, dir.path()).unwrap();
    assert!(dir.path().join("pvalues.csv").exists());
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert_eq!(
        md.lines().find(|l| l.starts_with("## ")),
        Some("## Failed tasks")
    );
    let said = format!(
        "Compared on {} of 6 tasks: {} excluded because some method failed them.",
        expected.len(),
        6 - expected.len()
    );
    assert!(md.contains(&said), "{md}");
    assert!(md.contains("| A vs. B |"), "{md}");
}
