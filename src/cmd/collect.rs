//! `appeal collect`: training data for the cost model, from the robot's own executions.

use super::common::{JobsArg, OutputArgs, ScenarioArgs, SeedArg, write_file};
use anyhow::{Context, bail};
use appeal_lab::collect::{CollectOptions, collect, write_csv};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::time::Instant;

/// Collect training examples: random goals, random expansions, one row per ApproachPoint.
///
/// The robot repeatedly picks its next goal at random from the goal points and executes the
/// MDPgoto task with the RANDOM expansion policy (the paper's Section 5). Every ApproachPoint that
/// succeeded becomes one CSV row: the path features (PathLength, Curvature, InitialAngle, the
/// narrow/passage/free-passage counters, …), the chosen expansion and the measured Duration. The
/// full execution log goes beside it as OUT.jsonl.
#[derive(Debug, clap::Args)]
#[command(mut_arg("out", |a| a
    .help("Output CSV")
    .value_name("DATA.csv")
    .default_value("out/data.csv")))]
pub struct CollectArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// How many examples to collect.
    #[arg(long, default_value_t = 7000)]
    pub examples: usize,
    /// Navigation tasks per episode (each episode is one seeded robot).
    #[arg(long, default_value_t = 10)]
    pub tasks_per_episode: usize,
    #[command(flatten)]
    pub seed: SeedArg,
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub output: OutputArgs,
}

pub fn run(args: CollectArgs) -> anyhow::Result<()> {
    if args.examples == 0 {
        bail!("--examples must be at least 1");
    }
    if args.tasks_per_episode == 0 {
        bail!("--tasks-per-episode must be at least 1");
    }
    let log_path = args.output.out.with_extension("jsonl");
    for p in [&args.output.out, &log_path] {
        if p.exists() && !args.output.force {
            bail!("{} exists; pass --force to overwrite it", p.display());
        }
    }
    if let Some(dir) = args
        .output
        .out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
    {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let scenario = args.scenario.load()?;
    let opts = CollectOptions {
        examples: args.examples,
        seed: args.seed.seed,
        tasks_per_episode: args.tasks_per_episode,
        ..CollectOptions::default()
    };
    let bar = ProgressBar::new(args.examples as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "collect [{bar:30}] {pos}/{len} examples  {elapsed} (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let started = Instant::now();
    let pool = args.jobs.pool()?;
    let collection = pool.install(|| collect(&scenario, &opts, |n| bar.set_position(n as u64)))?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();

    let mut csv = Vec::new();
    write_csv(&collection.examples, &mut csv)?;
    write_file(&args.output.out, csv)?;
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(&log_path)
            .with_context(|| format!("cannot write {}", log_path.display()))?,
    );
    for a in &collection.examples {
        serde_json::to_writer(&mut log, a)?;
        writeln!(log)?;
    }
    log.flush()
        .with_context(|| format!("cannot write {}", log_path.display()))?;
    println!(
        "{} examples from {} episodes ({} tasks, {} failed; {} ApproachPoints failed completely), \
         {:.0} s simulated in {:.1} s ({:.0}× real time)",
        collection.examples.len(),
        collection.episodes,
        collection.tasks,
        collection.failed_tasks,
        collection.failed_approaches,
        collection.simulated_seconds,
        wall,
        collection.simulated_seconds / wall.max(1e-9)
    );
    println!(
        "wrote {} and {}",
        args.output.out.display(),
        log_path.display()
    );
    Ok(())
}
