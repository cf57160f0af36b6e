//! `appeal collect`: training data for the cost model, from the robot's own executions.

use super::common::{JobsArg, OutputArgs, ScenarioArgs, SeedArg, write_file};
use anyhow::{Context, bail};
use appeal_lab::collect::{CollectOptions, collect_with, write_csv};
use appeal_lab::collect_store::{CollectManifest, EpisodeStore};
use appeal_lab::experiment::checkpoint::sha256_hex;
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeMap;
use std::io::Write;
use std::time::Instant;

/// Collect training examples: random goals, random expansions, one row per ApproachPoint.
///
/// The robot repeatedly picks its next goal at random from the goal points and executes the
/// MDPgoto task with the RANDOM expansion policy (the paper's Section 5). Every ApproachPoint that
/// succeeded becomes one CSV row: the episode (one seeded robot; `appeal learn` holds out whole
/// episodes), the path features (PathLength, Curvature, InitialAngle, the
/// narrow/passage/free-passage counters, …), the chosen expansion and the measured Duration. The
/// full execution log goes beside it as OUT.jsonl. The default 8750 examples leave the paper's
/// 7000 to fit on after `appeal learn` holds out its default 20 %.
#[derive(Debug, clap::Args)]
#[command(mut_arg("out", |a| a
    .help("Output CSV")
    .value_name("DATA.csv")
    .default_value("out/data.csv")))]
pub struct CollectArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// How many examples to collect (8750: 7000 to fit on, the paper's count, and 1750 to test).
    #[arg(long, default_value_t = 8750)]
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
    /// Continue the killed collection of OUT from its checkpoints (OUT.checkpoints/, one file per
    /// finished episode): the data set is the one an uninterrupted run writes. Refused when the
    /// options, input files or version differ.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
}

/// The options and the SHA-256 of every input file: what a resumed collection must share.
fn inputs(args: &CollectArgs) -> anyhow::Result<BTreeMap<String, String>> {
    let mut m = BTreeMap::from([
        ("examples".to_string(), args.examples.to_string()),
        (
            "tasks_per_episode".into(),
            args.tasks_per_episode.to_string(),
        ),
        ("seed".into(), args.seed.seed.to_string()),
        ("office_seed".into(), args.scenario.office_seed.to_string()),
    ]);
    let s = &args.scenario;
    for (name, file) in [
        ("map", &s.map),
        ("goals", &s.goals),
        ("world", &s.world),
        ("sim", &s.sim),
        ("config", &s.config),
    ] {
        if let Some(p) = file {
            let bytes = std::fs::read(p).with_context(|| format!("cannot read {}", p.display()))?;
            m.insert(format!("{name} (SHA-256)"), sha256_hex(bytes));
        }
    }
    Ok(m)
}

pub fn run(args: CollectArgs) -> anyhow::Result<()> {
    if args.examples == 0 {
        bail!("--examples must be at least 1");
    }
    if args.tasks_per_episode == 0 {
        bail!("--tasks-per-episode must be at least 1");
    }
    let log_path = args.output.out.with_extension("jsonl");
    let checkpoints = EpisodeStore::path(&args.output.out);
    if !args.resume {
        for p in [&args.output.out, &log_path] {
            if p.exists() && !args.output.force {
                bail!("{} exists; pass --force to overwrite it", p.display());
            }
        }
        if checkpoints.exists() && !args.output.force {
            bail!(
                "{} holds the checkpoints of an unfinished collection: pass --resume to continue \
                 it, or --force to start over",
                checkpoints.display()
            );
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
    let dir = args
        .output
        .out
        .parent()
        .filter(|d| !d.as_os_str().is_empty());
    let dir = dir.unwrap_or(std::path::Path::new("."));
    appeal_lab::atomic::remove_stray_temporaries(dir)
        .with_context(|| format!("cannot clear {}", dir.display()))?;
    let manifest = CollectManifest::new(inputs(&args)?);
    let store = if args.resume {
        EpisodeStore::resume(&args.output.out, &manifest)?
    } else {
        EpisodeStore::create(&args.output.out, &manifest)?
    };
    let collection = pool.install(|| {
        collect_with(
            &scenario,
            &opts,
            |n| bar.set_position(n as u64),
            |e| Ok::<_, anyhow::Error>(store.episode(e)?),
            |e, out| Ok(store.save_episode(e, out)?),
        )
    })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();

    let mut csv = Vec::new();
    write_csv(&collection.examples, &collection.episodes_of, &mut csv)?;
    write_file(&args.output.out, csv)?;
    let mut log = Vec::new();
    for a in &collection.examples {
        serde_json::to_writer(&mut log, a)?;
        writeln!(log)?;
    }
    write_file(&log_path, log)?;
    // Both files are whole now; nothing is left to resume.
    store.remove()?;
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
