//! `appeal replay`: re-simulate a recorded run and compare its decisions with the recording's.
//!
//! The simulation is deterministic, so the recorded seed, world and configs give the recorded
//! decisions again unless the code (or `--policy`) changed what the robot does: a regression
//! check that needs nothing but the recording.

use super::common::{prepare_out_dir, write_file};
use anyhow::{Context, bail};
use appeal_agent::{ExecEvent, LearnedModel, PolicySpec, ProjectionMode};
use appeal_lab::scenario::Source;
use appeal_lab::{MissionOptions, Scenario, run_mission_observed};
use appeal_record::{Decision, Recording, first_divergence};
use std::path::PathBuf;
use std::sync::Arc;

/// Re-run the execution layer on a recorded world (same seed: same decisions) and report the
/// first decision that differs. Exit status 1 when they differ. Writes OUT/replay.json.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The recording (made with `--record`).
    pub file: PathBuf,
    /// Replay with another expansion policy (default: the recorded one).
    #[arg(long)]
    pub policy: Option<PolicySpec>,
    /// Output directory.
    #[arg(
        short = 'o',
        long = "out",
        value_name = "OUT",
        default_value = "out/replay"
    )]
    pub out: PathBuf,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    prepare_out_dir(&args.out, &["replay.json"], args.force)?;
    let rec = Recording::open(&args.file)?;
    let recorded = rec.run()?;
    if recorded.run.source != appeal_record::RunSource::Mission {
        bail!(
            "{} was recorded by `appeal {}`; replay drives missions again (recordings of `appeal \
             run`, `experiment` and `stress`), whose tasks are fixed in advance",
            args.file.display(),
            recorded.run.source.command()
        );
    }
    if recorded.run.asynchronous {
        eprintln!(
            "note: the recorded run projected asynchronously; its decisions depend on timing"
        );
    }
    let source = Source::Files {
        map: args.file.clone(),
        goals: args.file.clone(),
    };
    let scenario = Scenario::assemble(
        source,
        recorded.grid.clone(),
        recorded.goals.clone(),
        recorded.sim.clone(),
        recorded.agent.clone(),
    )
    .with_context(|| format!("cannot rebuild the world of {}", args.file.display()))?;
    let recorded_spec: PolicySpec = recorded.run.policy.parse().with_context(|| {
        format!(
            "{}: unknown recorded policy `{}`",
            args.file.display(),
            recorded.run.policy
        )
    })?;
    let spec = args.policy.unwrap_or(recorded_spec);
    let model = match (&recorded.model, spec.needs_model()) {
        (Some(text), true) => {
            let source = format!("{} (recorded model)", args.file.display());
            let tree = appeal_learn::ModelTree::from_json(text, &source)?;
            Some(Arc::new(LearnedModel::from_tree(tree, &source)?)
                as Arc<dyn appeal_agent::CostModel>)
        }
        (None, true) => bail!(
            "{spec} needs a cost model, and {} has none",
            args.file.display()
        ),
        _ => None,
    };
    let seed = recorded.run.seed;
    let mode = if recorded.run.asynchronous {
        ProjectionMode::Asynchronous
    } else {
        ProjectionMode::Synchronous
    };
    let policy = spec.build(&scenario.world, recorded.run.policy_seed, model, mode)?;
    let options = MissionOptions {
        expansions: false,
        ..MissionOptions::reports_only()
    };
    let mut decisions = Vec::new();
    let mut task = 0;
    let result = run_mission_observed(
        &scenario,
        &recorded.run.sequence,
        policy,
        seed,
        &options,
        // A fault campaign's recording replays with its faults.
        recorded.run.faults.clone(),
        |_| {},
        |_, step| {
            for e in step.events {
                match e {
                    ExecEvent::TaskStarted { id, .. } => task = *id,
                    ExecEvent::Expanded(x) => decisions.push(Decision::new(task, x)),
                    _ => {}
                }
            }
        },
    )?;
    let divergence = first_divergence(rec.decisions(), &decisions);
    let report = serde_json::json!({
        "recording": args.file,
        "recorded_policy": recorded.run.policy,
        "policy": spec.to_string(),
        "seed": seed,
        "recorded_decisions": rec.decisions().len(),
        "replayed_decisions": decisions.len(),
        "agree": divergence.is_none(),
        "first_divergence": divergence.as_ref().map(|d| serde_json::json!({
            "index": d.index,
            "recorded": d.recorded,
            "replayed": d.replayed,
        })),
        "recorded_total_seconds": rec.info().tasks.iter().map(|t| t.seconds).sum::<f64>(),
        "replayed_total_seconds": result.total_seconds(),
    });
    write_file(
        &args.out.join("replay.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    println!(
        "replayed {} with {spec} (seed {seed}): {} decisions recorded, {} replayed",
        args.file.display(),
        rec.decisions().len(),
        decisions.len()
    );
    match divergence {
        None => {
            println!("the decisions agree, every one (time, task, attempt, expansion, target)");
            Ok(())
        }
        Some(d) => {
            let show = |x: &Option<Decision>| match x {
                Some(x) => format!(
                    "t={:.1} s task {} attempt {}: {} m → ({:.2}, {:.2})",
                    x.t, x.task, x.attempt, x.expansion, x.target.x, x.target.y
                ),
                None => "nothing (ended)".to_owned(),
            };
            println!("first divergence at decision {}:", d.index);
            println!("  recorded: {}", show(&d.recorded));
            println!("  replayed: {}", show(&d.replayed));
            std::process::exit(1);
        }
    }
}
