//! `appeal learning-curve`: PROJ's gain over DEFAULT by the examples learned from, offline
//! against online (see `appeal_lab::learning_curve`).

use super::common::{prepare_out_dir, write_file};
use anyhow::{Context, bail};
use appeal_lab::experiment::ExperimentConfig;
use appeal_lab::learning_curve::{CurveOptions, curve_png, learning_curve};
use appeal_lab::online::{
    DEFAULT_EXPLORE, DEFAULT_REFIT_EVERY, DEFAULT_SECONDS_PER_EXAMPLE, ExploreBy,
};
use std::path::PathBuf;
use std::time::Instant;

/// Measure the learning curve of an experiment file: PROJ's gain over DEFAULT on its tour as a
/// function of the examples learned from, for a model learned offline from RANDOM collection
/// and for the model a robot learning online (PROJ with ε-greedy exploration, refits in robot
/// time) is using. Writes OUT/curve.csv, OUT/curve.png, OUT/curve.md and OUT/curve.json.
#[derive(Debug, clap::Args)]
pub struct LearningCurveArgs {
    /// The experiment (e.g. experiments/exp2.toml): scenario, tour, [learn], runs, [stats].
    pub config: PathBuf,
    /// Example counts to measure at.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,100,300,1000,3000,7000"
    )]
    pub points: Vec<usize>,
    /// Drive the tour this many times per model (default: the file's `evaluate.runs`).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub runs: Option<u64>,
    /// The online learner: refit after this many new examples.
    #[arg(long, default_value_t = DEFAULT_REFIT_EVERY, value_name = "N")]
    pub refit_every: usize,
    /// The online learner's ε: the share of decisions with a random expansion (with
    /// --explore-by thompson: only until the first model).
    #[arg(long, default_value_t = DEFAULT_EXPLORE, value_name = "EPS")]
    pub explore: f64,
    /// How the online learner explores: epsilon (ε-greedy, uniform) or thompson (by the model's
    /// uncertainty: each decision by one of 5 trees fitted on bootstrap resamples).
    #[arg(long, default_value_t = ExploreBy::Epsilon, value_name = "HOW")]
    pub explore_by: ExploreBy,
    /// Robot seconds a refit takes per example.
    #[arg(long, default_value_t = DEFAULT_SECONDS_PER_EXAMPLE, value_name = "S")]
    pub refit_cost: f64,
    /// Seed of everything (overrides the file's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(short = 'o', long = "out", value_name = "OUT")]
    pub out: PathBuf,
    /// Overwrite an earlier curve's files in OUT.
    #[arg(long)]
    pub force: bool,
}

const FILES: [&str; 4] = ["curve.csv", "curve.png", "curve.md", "curve.json"];

pub fn run(args: LearningCurveArgs) -> anyhow::Result<()> {
    if args.points.is_empty() || args.points.windows(2).any(|w| w[0] >= w[1]) {
        bail!("--points must be increasing example counts, e.g. 0,100,300,1000");
    }
    prepare_out_dir(&args.out, &FILES, args.force)?;
    let mut config = ExperimentConfig::load(&args.config)?;
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    let opts = CurveOptions {
        points: args.points.clone(),
        runs: args.runs.map(|r| r as usize),
        refit_every: args.refit_every,
        explore: args.explore,
        explore_by: args.explore_by,
        seconds_per_example: args.refit_cost,
    };
    appeal_lab::online::OnlineConfig {
        refit_every: opts.refit_every,
        explore: opts.explore,
        explore_by: opts.explore_by,
        seconds_per_example: opts.seconds_per_example,
        seed: 0,
        params: appeal_learn::ModelTree::params(),
    }
    .validate()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let started = Instant::now();
    let progress = |s: &str| eprintln!("[{:>6.1} s] {s}", started.elapsed().as_secs_f64());
    let curve = pool.install(|| learning_curve(&config, &opts, &progress))?;
    write_file(&args.out.join("curve.csv"), curve.to_csv())?;
    write_file(&args.out.join("curve.md"), curve.to_markdown())?;
    write_file(
        &args.out.join("curve.json"),
        serde_json::to_string_pretty(&curve)?,
    )?;
    write_file(&args.out.join("curve.png"), curve_png(&curve)?)?;
    print!("{}", curve.to_markdown());
    println!(
        "wrote {} ({:.0} s)",
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
