//! `appeal experiment` and `appeal demo`: the paper's Section 5, from one command.

use anyhow::Context;
use anyhow::bail;
use appeal_lab::experiment::checkpoint::{
    CHECKPOINT_DIR, CheckpointDir, Manifest, MergeStore, NoStore, Shard, UnitStore,
};
use appeal_lab::experiment::pipeline::{Progress, Stage, reasons_text};
use appeal_lab::experiment::report::{check_output, write_report};
use appeal_lab::experiment::{ExperimentConfig, ExperimentResult, Overrides, run_experiment_in};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Run an experiment file: collect training data, learn the cost model, drive the tour with every
/// method, and write the report (tables, significance, pictures).
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub action: Option<ExperimentAction>,
    /// The experiment (e.g. experiments/exp2.toml).
    #[arg(required = true)]
    pub config: Option<PathBuf>,
    /// Drive on this map instead of the file's (ROS map_server YAML); needs --goals.
    #[arg(long, requires = "goals")]
    pub map: Option<PathBuf>,
    /// The goal points of --map; the tour is its first goals (as many as the file's tour has).
    #[arg(long, requires = "map")]
    pub goals: Option<PathBuf>,
    /// The execution layer's configuration (AGENT.toml), as for `appeal run` (overrides the
    /// file's `scenario.agent`).
    #[arg(long = "config", value_name = "AGENT.toml")]
    pub agent: Option<PathBuf>,
    /// Use this cost model instead of collecting data and learning one (e.g. a model learned on
    /// another map, to see how much of the gain transfers).
    #[arg(long, value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
    /// Seed of everything (overrides the file's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Drive the tour this many times with each method (overrides the file's `evaluate.runs`):
    /// more runs resolve smaller differences among people walking.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub runs: Option<u64>,
    /// Worker threads (default: all cores). The report does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(short = 'o', long = "out", value_name = "OUT", required = true)]
    pub out: Option<PathBuf>,
    /// Overwrite an earlier experiment's files in OUT.
    #[arg(long)]
    pub force: bool,
    /// Continue the killed run in OUT from its checkpoints (OUT/.checkpoints/): the finished
    /// collection episodes and evaluation runs are not driven again, and the report is the one an
    /// uninterrupted run writes. Refused when the experiment, seed, options or version differ.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Record every evaluation tour as MCAP, one file per tour, in OUT/recordings/.
    #[arg(long)]
    pub record: bool,
    /// Record only the evaluation tours with a failed task.
    #[arg(long, conflicts_with = "record")]
    pub record_failures: bool,
    /// Drive only the K-th of N deterministic slices of the evaluation runs (K from 1; e.g. a
    /// Slurm array task's index). Every shard collects and learns the same way; `appeal
    /// experiment merge` makes the report from the N outputs.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
}

#[derive(Debug, clap::Subcommand)]
pub enum ExperimentAction {
    /// Make the report from the outputs of `appeal experiment FILE --shard K/N` for K = 1..N:
    /// checks that they are one experiment's (file, options, seed, version), byte for byte the
    /// report of a single-machine run.
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shards' output directories, all N of them, in any order.
    #[arg(required = true, value_name = "SHARD_OUT")]
    pub shards: Vec<PathBuf>,
    /// Output directory of the report.
    #[arg(short = 'o', long = "out", value_name = "OUT")]
    pub out: PathBuf,
    /// Record every evaluation tour as MCAP, one file per tour, in OUT/recordings/.
    #[arg(long)]
    pub record: bool,
    /// Record only the evaluation tours with a failed task.
    #[arg(long, conflicts_with = "record")]
    pub record_failures: bool,
    /// Overwrite an earlier experiment's files in OUT.
    #[arg(long)]
    pub force: bool,
    /// Worker threads (default: all cores); merging drives nothing, it relearns the model.
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// The bundled demo: the paper's Experiment 2 on the generated office, start to finish.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Seed of everything.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory (the demo's own files in it are replaced on every run).
    #[arg(
        short = 'o',
        long = "out",
        value_name = "OUT",
        default_value = "out/demo"
    )]
    pub out: PathBuf,
}

/// The demo's experiment file, built into the binary so `appeal demo` works from anywhere.
const DEMO_CONFIG: &str = include_str!("../../experiments/exp2.toml");

struct Bars {
    bar: Mutex<Option<ProgressBar>>,
}

impl Progress for Bars {
    fn stage(&self, stage: Stage, total: u64) {
        let (name, unit) = match stage {
            Stage::Collect => ("collect", "examples"),
            Stage::Learn => ("learn", "model"),
            Stage::Evaluate => ("evaluate", "runs"),
            Stage::Statistics => ("statistics", "tables"),
        };
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{prefix:>10}} [{{bar:30}}] {{pos}}/{{len}} {unit}  {{elapsed}}"
            ))
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(name);
        let mut slot = self.bar.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(old) = slot.take() {
            old.finish();
        }
        *slot = Some(bar);
    }

    fn set(&self, done: u64) {
        if let Some(b) = self.bar.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
            b.set_position(done);
        }
    }
}

/// Where an experiment keeps its finished units, and whether it is one shard of many.
struct Units<'a> {
    store: &'a dyn UnitStore,
    /// The checkpoint folder to remove once the report is written (a single-machine run).
    checkpoints: Option<PathBuf>,
    shard: Option<Shard>,
}

fn execute(
    config: ExperimentConfig,
    overrides: Overrides,
    jobs: Option<usize>,
    out: &Path,
    units: Units,
    record: Option<(bool, bool)>,
) -> anyhow::Result<()> {
    let started = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let bars = Bars {
        bar: Mutex::new(None),
    };
    let result =
        pool.install(|| run_experiment_in(config, overrides, &bars, units.store, units.shard))?;
    if let Some(b) = bars.bar.lock().unwrap_or_else(|e| e.into_inner()).take() {
        b.finish();
    }
    let Some(result) = result else {
        let shard = units.shard.expect("only a shard has no result");
        println!(
            "shard {shard}: its evaluation runs are in {}; make the report with \
             `appeal experiment merge OUT_1 … OUT_{} -o OUT`; {:.1} s",
            out.join(CHECKPOINT_DIR).display(),
            shard.n,
            started.elapsed().as_secs_f64()
        );
        return Ok(());
    };
    write_report(&result, out)?;
    if let Some(dir) = units.checkpoints {
        // The report holds everything now; a later --resume has nothing to continue.
        std::fs::remove_dir_all(&dir)
            .with_context(|| format!("cannot remove {}", dir.display()))?;
    }
    print_summary(&result);
    if let Some((failures_only, force)) = record {
        let dir = out.join("recordings");
        let n =
            pool.install(|| super::record::record_experiment(&result, &dir, failures_only, force))?;
        println!("recorded {n} tours in {}", dir.display());
    }
    println!(
        "report: {} (and report.html, times.csv, {}summary.json); {:.1} s",
        out.join("report.md").display(),
        if result.table.is_some() {
            "pvalues.csv, "
        } else {
            ""
        },
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn print_summary(r: &ExperimentResult) {
    println!();
    // Failures first: they qualify every figure below.
    if r.summaries.iter().any(|s| s.failures > 0) {
        println!("failed tasks (a failed task's time is how long it took to give up):");
        println!("{:<10} {:>6} {:>7}  by reason", "method", "tasks", "failed");
        for s in &r.summaries {
            println!(
                "{:<10} {:>6} {:>7}  {}",
                s.method.to_string(),
                s.tasks,
                s.failures,
                reasons_text(&s.failures_by_reason)
            );
        }
        println!();
    }
    if let Some(t) = &r.model.test {
        println!(
            "cost model: {}, {} rules; held-out episodes RMSE {:.3} s, MAE {:.3} s, R² {:.3}{}",
            r.model.origin,
            r.model.tree.n_leaves(),
            t.rmse,
            t.mae,
            t.r2,
            r.model
                .test_rows
                .map(|m| format!(" (split by row: RMSE {:.3} s, R² {:.3})", m.rmse, m.r2))
                .unwrap_or_default()
        );
    } else {
        println!(
            "cost model: {}, {} rules",
            r.model.origin,
            r.model.tree.n_leaves()
        );
    }
    // As wide as the longest method name (PROJ(1)-ASYNC), so the columns stay aligned.
    let w = r
        .summaries
        .iter()
        .map(|s| s.method.to_string().chars().count())
        .max()
        .unwrap_or(0)
        .max(10);
    println!(
        "\n{:<w$} {:>18} {:>12} {:>26} {:>7}",
        "method", "tour time, s", "task, s", "faster than first", "failed"
    );
    for s in &r.summaries {
        let imp = match (&r.comparison.withheld, &s.improvement) {
            (Some(_), _) => "withheld".to_owned(),
            (None, Some(i)) => format!("{:.1} % [{:.1}, {:.1}]", i.estimate, i.lower, i.upper),
            (None, None) => "—".to_owned(),
        };
        println!(
            "{:<w$} {:>11.1} ± {:<5.1} {:>12.2} {:>26} {:>7}",
            s.method.to_string(),
            s.mean_total,
            s.sd_total,
            s.mean_task,
            imp,
            s.failures
        );
    }
    if r.comparison.excluded() > 0 {
        println!(
            "(tour and task times: all tasks, failed ones included; {})",
            if r.comparison.withheld.is_some() {
                "no comparison"
            } else {
                "faster than first: the compared tasks only"
            }
        );
    }
    println!("{}", r.comparison.describe());
    if let Some(table) = &r.table {
        println!(
            "\nsignificance (randomized paired t-test; entry: P(row not really faster than column)):"
        );
        print!("{}", table.to_markdown());
    }
}

pub fn run(args: ExperimentArgs) -> anyhow::Result<()> {
    if let Some(ExperimentAction::Merge(m)) = args.action {
        return merge(m);
    }
    let (Some(file), Some(out)) = (&args.config, &args.out) else {
        bail!("appeal experiment needs FILE and -o OUT");
    };
    if let Some(shard) = args.shard
        && (args.record || args.record_failures)
    {
        bail!(
            "--shard {shard} makes no report, so there is nothing to record yet: pass --record \
             (or --record-failures) to `appeal experiment merge`, which records the tours of the \
             merged report"
        );
    }
    let checkpoints = CheckpointDir::path(out);
    if !args.resume {
        check_output(out, args.force)?;
        if checkpoints.exists() && !args.force {
            bail!(
                "{} holds the checkpoints of an unfinished run: pass --resume to continue it, or \
                 --force to start over",
                checkpoints.display()
            );
        }
    }
    let mut config = ExperimentConfig::load(file)?;
    if let (Some(map), Some(goals)) = (&args.map, &args.goals) {
        config.scenario.map = Some(map.clone());
        config.scenario.goals = Some(goals.clone());
        // The file's tour names the bundled map's goals: use the first goals of the new file.
        if !config.scenario.tour.is_empty() {
            config.scenario.tour_length = config.scenario.tour.len();
            config.scenario.tour.clear();
        }
    }
    if let Some(agent) = &args.agent {
        config.scenario.agent = Some(agent.clone());
    }
    if let Some(runs) = args.runs {
        config.evaluate.runs = runs as usize;
    }
    let model = match &args.model {
        Some(p) => Some((
            appeal_learn::ModelTree::load(p)
                .with_context(|| format!("cannot load {}", p.display()))?,
            format!("given as {}", p.display()),
        )),
        None => None,
    };
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let mut resolved = config.clone();
    if let Some(seed) = args.seed {
        resolved.seed = seed;
    }
    if resolved.evaluate.robot.is_some() && (args.record || args.record_failures) {
        bail!(
            "--record replays the tours in appeal's simulator; this experiment drives them on \
             another robot (evaluate.robot), so there is nothing to replay"
        );
    }
    let robot = tour_robot(&resolved)?;
    let manifest = Manifest::new(&bytes, &resolved, model.as_ref(), args.shard);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    appeal_lab::atomic::remove_stray_temporaries(out)
        .with_context(|| format!("cannot clear {}", out.display()))?;
    let store = if args.resume {
        CheckpointDir::resume(out, &manifest)?
    } else {
        CheckpointDir::create(out, manifest)?
    };
    execute(
        resolved,
        Overrides {
            seed: None,
            model,
            robot,
        },
        args.jobs,
        out,
        Units {
            store: &store,
            checkpoints: args.shard.is_none().then_some(checkpoints),
            shard: args.shard,
        },
        (args.record || args.record_failures).then_some((args.record_failures, args.force)),
    )
}

/// The robot process of `evaluate.robot`, if the experiment has one.
fn tour_robot(
    config: &ExperimentConfig,
) -> anyhow::Result<Option<std::sync::Arc<dyn appeal_lab::experiment::TourRobot>>> {
    let Some(process) = &config.evaluate.robot else {
        return Ok(None);
    };
    let scenario = appeal_lab::experiment::pipeline::experiment_scenario(config)?;
    let robot = super::experiment_robot::ProcessRobot::new(process.clone(), &scenario)
        .context("cannot write the map for evaluate.robot")?;
    Ok(Some(std::sync::Arc::new(robot)))
}

/// `appeal experiment merge`: the report of N shards.
fn merge(args: MergeArgs) -> anyhow::Result<()> {
    check_output(&args.out, args.force)?;
    let store = MergeStore::open(&args.shards)?;
    let first = &store.shards[0];
    let config = first.manifest.config(&first.dir)?;
    let model = match &first.manifest.model_origin {
        Some(origin) => {
            let path = first.dir.join("model.json");
            let tree = appeal_learn::ModelTree::load(&path)
                .with_context(|| format!("cannot load {}", path.display()))?;
            Some((tree, origin.clone()))
        }
        None => None,
    };
    let robot = tour_robot(&config)?;
    execute(
        config,
        Overrides {
            seed: None,
            model,
            robot,
        },
        args.jobs,
        &args.out,
        Units {
            store: &store,
            checkpoints: None,
            shard: None,
        },
        (args.record || args.record_failures).then_some((args.record_failures, args.force)),
    )
}

pub fn demo(args: DemoArgs) -> anyhow::Result<()> {
    let mut config = ExperimentConfig::parse(DEMO_CONFIG, Path::new("experiments/exp2.toml"))?;
    config.name = "demo (exp2)".into();
    println!(
        "appeal demo: the paper's Experiment 2 on the bundled generated office — collect {} examples, \
         learn a model tree, drive a {}-task tour {} times with each of {}, and test the differences.",
        config.collect.examples,
        config.scenario.tour_length,
        config.evaluate.runs,
        config
            .evaluate
            .methods
            .iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    execute(
        config,
        Overrides {
            seed: Some(args.seed),
            model: None,
            robot: None,
        },
        args.jobs,
        &args.out,
        Units {
            store: &NoStore,
            checkpoints: None,
            shard: None,
        },
        None,
    )
}
