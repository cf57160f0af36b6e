//! `--record FILE`: the glue between a command and `appeal-record`.

use anyhow::{Context, bail};
use appeal_agent::{CostModel, LearnedModel, ProjectionMode};
use appeal_lab::collect::derive_seed;
use appeal_lab::experiment::ExperimentResult;
use appeal_lab::experiment::pipeline::{evaluation_policy, online_start};
use appeal_lab::{MissionOptions, Scenario, run_mission_observed};
use appeal_record::{RecordOptions, RecordedRun, Recorder, RunSource, RunSpec};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The flags of a recording command.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// Record the run as MCAP (ROS 2 messages; opens in Foxglove and `ros2 bag`). Refuses an
    /// existing file unless --force.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Record every N-th laser scan (1: every control step).
    #[arg(long, default_value_t = 1, value_name = "N",
          value_parser = clap::value_parser!(u32).range(1..))]
    pub record_scan_every: u32,
}

/// What a recorded mission was started with.
pub struct MissionSpec<'a> {
    pub scenario: &'a Scenario,
    pub sequence: &'a [usize],
    pub policy: String,
    /// The cost model file's text.
    pub model: Option<String>,
    pub seed: u64,
    pub policy_seed: u64,
    pub asynchronous: bool,
    /// The faults injected (recorded, so that replay injects them again).
    pub faults: &'a [appeal_sim::Fault],
}

/// Opens a recorder for a mission at `path` (its directory is created).
pub fn start(
    path: &Path,
    args: &RecordArgs,
    force: bool,
    m: &MissionSpec<'_>,
) -> anyhow::Result<Recorder> {
    let run = RecordedRun {
        run: RunSpec {
            source: RunSource::Mission,
            command: std::env::args().collect(),
            seed: m.seed,
            policy_seed: m.policy_seed,
            policy: m.policy.clone(),
            sequence: m.sequence.to_vec(),
            asynchronous: m.asynchronous,
            faults: m.faults.to_vec(),
        },
        grid: m.scenario.grid.clone(),
        goals: m.scenario.goals.clone(),
        sim: m.scenario.sim.clone(),
        agent: m.scenario.world.config().clone(),
        model: m.model.clone(),
    };
    create(path, args, force, &run)
}

/// Opens a recorder at `path` (its directory is created) for any run.
pub fn create(
    path: &Path,
    args: &RecordArgs,
    force: bool,
    run: &RecordedRun,
) -> anyhow::Result<Recorder> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let options = RecordOptions {
        scan_every: args.record_scan_every,
        force,
    };
    Ok(Recorder::create(path, run, options)?)
}

/// Closes a recorder, if there is one, and says where the file is.
pub fn finish(recorder: Option<Recorder>) -> anyhow::Result<()> {
    if let Some(r) = recorder {
        let path = r.finish()?;
        println!("recorded {}", path.display());
    }
    Ok(())
}

/// A model file's text, for the recording.
pub fn read_model(path: Option<&Path>) -> anyhow::Result<Option<String>> {
    path.map(|p| std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display())))
        .transpose()
}

/// Records evaluation tours of a finished experiment (all, or those with a failed task) into
/// `dir`, one MCAP per tour. Each tour is driven again from its seed with a recorder: runs are
/// deterministic, and the re-run is checked to report exactly what the experiment's run did.
pub fn record_experiment(
    result: &ExperimentResult,
    dir: &Path,
    failures_only: bool,
    force: bool,
) -> anyhow::Result<usize> {
    use rayon::prelude::*;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let model = result.model.tree.to_json();
    let cost: Arc<dyn CostModel> = Arc::new(LearnedModel::from_tree(
        result.model.tree.clone(),
        &result.model.origin,
    )?);
    let online_start = online_start(&result.config, &result.examples, &result.episodes_of);
    let mut closed = result.tour.clone();
    closed.push(result.tour[0]);
    let chosen: Vec<_> = result
        .runs
        .iter()
        .filter(|r| !failures_only || r.result.failures() > 0)
        .collect();
    let done: Vec<anyhow::Result<()>> = chosen
        .par_iter()
        .map(|run| {
            let name = run.method.to_string().to_lowercase().replace(':', "-");
            let path = dir.join(format!("{name}-run{}.mcap", run.run));
            let policy_seed = derive_seed(run.seed, 7);
            let spec = MissionSpec {
                scenario: &result.scenario,
                sequence: &closed,
                policy: run.method.to_string(),
                model: run.method.needs_model().then(|| model.clone()),
                seed: run.seed,
                policy_seed,
                asynchronous: false,
                faults: &[],
            };
            let args = RecordArgs {
                record: Some(path.clone()),
                record_scan_every: 1,
            };
            let mut recorder = start(&path, &args, force, &spec)?;
            let (policy, _) = evaluation_policy(
                &result.config,
                &result.scenario.world,
                run.method,
                run.seed,
                &cost,
                &online_start,
            )?;
            let again = run_mission_observed(
                &result.scenario,
                &closed,
                policy,
                run.seed,
                &MissionOptions::reports_only(),
                Vec::new(),
                |_| {},
                |robot, step| recorder.step(Some(robot.true_pose()), step),
            )?;
            recorder.finish()?;
            if again.reports != run.result.reports {
                bail!(
                    "{}: driving {} run {} again did not reproduce the experiment's run",
                    path.display(),
                    run.method,
                    run.run
                );
            }
            Ok(())
        })
        .collect();
    done.into_iter().collect::<anyhow::Result<Vec<()>>>()?;
    Ok(chosen.len())
}

/// Records the reproducer (`appeal run` with the failing task's goals, seed and policy) of each
/// failure of a stress run, as `dir/office<S>-episode<E>-task<I>.mcap`. With `faults` (a fault
/// campaign's variant) each episode is driven with the fault schedule it had — drawn again from
/// the episode seed, as `appeal run --faults F --fault K` draws it — and the schedule goes into
/// the recording, so the recording is the faulted run and replays as one. At most
/// `--record-limit` failures are recorded (each re-drives its episode up to the failing task);
/// the rest are said, with how to record any of them.
pub fn record_failures(
    report: &appeal_lab::stress::StressReport,
    args: &super::stress::StressArgs,
    dir: &Path,
    office: impl Fn(u64) -> anyhow::Result<Scenario>,
    model: &Option<Arc<dyn CostModel>>,
    faults: Option<(
        &appeal_lab::faults::FaultsFile,
        appeal_lab::faults::FaultMix,
    )>,
) -> anyhow::Result<()> {
    let model_text = read_model(args.model.as_deref().filter(|_| args.policy.needs_model()))?;
    // Building an office's world model takes a moment: one per office, not one per failure.
    let mut offices: std::collections::HashMap<u64, Scenario> = Default::default();
    let chosen = report.failures.len().min(args.record_limit);
    for (k, f) in report.failures.iter().take(chosen).enumerate() {
        let key = if args.scenario.map.is_some() {
            0
        } else {
            f.office_seed
        };
        let scenario = match offices.entry(key) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(match &args.scenario.map {
                Some(_) => args.scenario.load()?,
                None => office(f.office_seed)?,
            }),
        };
        let sequence = f
            .sequence
            .iter()
            .map(|g| scenario.goal_index(g))
            .collect::<Result<Vec<_>, _>>()?;
        let path = dir.join(format!(
            "office{}-episode{}-task{}.mcap",
            f.office_seed, f.episode, f.index
        ));
        let schedule = faults.map_or_else(Vec::new, |(file, mix)| {
            appeal_lab::faults::schedule(file, mix, scenario, &sequence, f.seed)
        });
        let spec = MissionSpec {
            scenario,
            sequence: &sequence,
            policy: args.policy.to_string(),
            model: model_text.clone(),
            seed: f.seed,
            policy_seed: f.seed,
            asynchronous: false,
            faults: &schedule,
        };
        let rec = RecordArgs {
            record: Some(path.clone()),
            record_scan_every: 1,
        };
        let mut recorder = start(&path, &rec, args.output.force, &spec)?;
        let policy = args.policy.build(
            &scenario.world,
            f.seed,
            model.clone(),
            ProjectionMode::Synchronous,
        )?;
        run_mission_observed(
            scenario,
            &sequence,
            policy,
            f.seed,
            &MissionOptions::reports_only(),
            schedule.clone(),
            |_| {},
            |robot, step| recorder.step(Some(robot.true_pose()), step),
        )?;
        recorder.finish()?;
        println!("recorded {} ({} of {chosen})", path.display(), k + 1);
    }
    let left = report.failures.len() - chosen;
    if left > 0 {
        println!(
            "{left} more failures not recorded (--record-limit {}): each command in failures.txt \
             records its failure with --record FILE.mcap added",
            args.record_limit
        );
    }
    Ok(())
}
