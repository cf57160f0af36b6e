//! `appeal run`: a mission through the simulator with one expansion policy.

use super::common::{
    OutputArgs, ScenarioArgs, SeedArg, parse_sequence, prepare_out_dir, write_file,
};
use super::zenoh_args::{DEFAULT_ENDPOINT, PROJECTION_ENDPOINT, ZenohArgs, interrupt_flag};
use anyhow::Context;
use appeal_agent::{PolicySpec, PolicyStats, ProjectionMode, TaskReport};
use appeal_lab::faults::{FaultsFile, schedule};
use appeal_lab::mission::localizer_seed;
use appeal_lab::pictures::save_mission_picture;
use appeal_lab::{MissionOptions, drive_mission_observed, run_mission_observed};
use appeal_zenoh::RemoteProjector;
use appeal_zenoh::projection::fingerprint;
use appeal_zenoh::{RobotOptions, ZenohRobot};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Execute a sequence of navigation tasks in the simulator and report how it went.
///
/// Each task is an MDPgoto expanded lazily into ApproachPoints (1, 2 or 4 m ahead on the optimal
/// path, chosen by the expansion policy) and those into the behaviour layer's elementary tasks,
/// with alternative expansions when one fails. Writes OUT/summary.json, OUT/approach_points.jsonl
/// (the execution log), OUT/plan.txt (the HTN plan of every task) and OUT/trajectory.png.
#[derive(Debug, clap::Args)]
#[command(mut_arg("out", |a| a.default_value("out/run")))]
#[command(mut_arg("seed", |a| a.help("Seed of the simulator (noise, boxes, people) and of RANDOM")))]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The goals to visit, by name, comma-separated (the robot starts at the first).
    /// Default: every goal in file order.
    #[arg(long, value_name = "g0,g3,g1")]
    pub sequence: Option<String>,
    /// A delivery round instead of --sequence: the robot starts at the first goal and visits the
    /// others once each, in the order --order picks.
    #[arg(long, value_name = "g3,g7,g1", conflicts_with = "sequence")]
    pub visit: Option<String>,
    /// How to order --visit: given (as listed), nearest (shortest MDP path next) or projected
    /// (least total projected time: exact up to 10 goals to visit, 2-opt/or-opt beyond; needs
    /// --model).
    #[arg(long, default_value = "given", requires = "visit")]
    pub order: appeal_lab::errands::Order,
    /// With --visit: return to the first goal at the end.
    #[arg(long = "return", requires = "visit")]
    pub return_to_start: bool,
    /// Expansion policy: default, random, coded, proj or proj:K.
    #[arg(long, default_value = "default")]
    pub policy: PolicySpec,
    /// Learned cost model for proj (made by `appeal learn`).
    #[arg(long, value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
    /// Run plan projection on a worker thread while the robot drives (the control loop never
    /// waits for it) instead of synchronously at each decision. Asynchronous runs depend on
    /// timing and are not reproducible.
    #[arg(long = "async")]
    pub asynchronous: bool,
    #[command(flatten)]
    pub seed: SeedArg,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub record: super::record::RecordArgs,
    /// Inject faults from a FAULTS.toml (see `appeal stress --faults`), drawn from --seed and the
    /// sequence as a stress episode draws them; needs --fault.
    #[arg(long, value_name = "FAULTS.toml", requires = "fault")]
    pub faults: Option<PathBuf>,
    /// Which of the file's fault kinds (e.g. kidnap), or `mixed`.
    #[arg(long, value_name = "KIND", requires = "faults")]
    pub fault: Option<String>,
    /// The robot: the in-process simulator, or a ROS 2 robot over zenoh (`appeal robot serve`,
    /// or a real one behind zenoh-bridge-ros2dds) standing where the simulator's would start
    /// (at the first goal, facing the way to the second).
    #[arg(long, value_enum, default_value_t = RobotKind::Sim)]
    pub robot: RobotKind,
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// With --robot zenoh: the robot steps once per cmd_vel (`appeal robot serve --lockstep`).
    #[arg(long)]
    pub lockstep: bool,
    /// With --robot zenoh: wall-clock seconds without news after which the robot is gone.
    #[arg(long, default_value_t = 2.0, value_name = "S")]
    pub robot_timeout: f64,
    /// Where plan projection runs: here, or on `appeal projection serve` reached over zenoh
    /// (--zenoh; default tcp/127.0.0.1:7448), projecting here whenever no answer comes within
    /// --projection-timeout. The decisions are the same either way.
    #[arg(long, value_enum, default_value_t = ProjectionAt::Local)]
    pub projection: ProjectionAt,
    /// With --projection remote: milliseconds to wait for each answer.
    #[arg(long, default_value_t = 200, value_name = "MS", value_parser = clap::value_parser!(u64).range(1..=60_000))]
    pub projection_timeout: u64,
    #[command(flatten)]
    pub learning: super::online::LearnArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProjectionAt {
    Local,
    Remote,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RobotKind {
    Sim,
    Zenoh,
}

const FILES: [&str; 5] = [
    "summary.json",
    "approach_points.jsonl",
    "plan.txt",
    "trajectory.png",
    "config.json",
];

#[derive(Serialize)]
struct Summary<'a> {
    policy: String,
    seed: u64,
    tasks: &'a [TaskReport],
    total_seconds: f64,
    failures: usize,
    approaches: usize,
    recoveries: usize,
    collisions: usize,
    /// Projection statistics (projecting policies only).
    projection: Option<ProjectionReport>,
    /// `--learn online`: the data set, the examples added, the refits.
    #[serde(skip_serializing_if = "Option::is_none")]
    learning: Option<super::online::LearningReport>,
}

#[derive(Serialize)]
struct ProjectionReport {
    decisions: u64,
    searches: u64,
    nodes_per_search: f64,
    median_micros: Option<u64>,
    p99_micros: Option<u64>,
    max_micros: Option<u64>,
    used: u64,
    late: u64,
    stale: u64,
    /// --projection remote: decisions the remote service answered, and those projected here
    /// because it did not answer in time.
    remote: u64,
    fallback: u64,
}

impl ProjectionReport {
    fn new(s: &PolicyStats) -> Self {
        ProjectionReport {
            decisions: s.decisions,
            searches: s.searches,
            nodes_per_search: s.nodes as f64 / (s.searches.max(1)) as f64,
            median_micros: s.quantile_micros(0.5),
            p99_micros: s.quantile_micros(0.99),
            max_micros: s.quantile_micros(1.0),
            used: s.used,
            late: s.late,
            stale: s.stale,
            remote: s.remote,
            fallback: s.fallback,
        }
    }
}

/// The one zenoh session of a run, for the robot and the projection service: the given endpoints,
/// or the defaults of each (the robot's tcp/127.0.0.1:7447, the service's 7448).
fn zenoh_session(args: &RunArgs) -> anyhow::Result<appeal_zenoh::Session> {
    let mut options = args.zenoh.session(None, None);
    let z = &args.zenoh;
    if z.connect.is_empty() && z.listen.is_empty() && z.zenoh_config.is_none() {
        if args.robot == RobotKind::Zenoh {
            options.connect.push(DEFAULT_ENDPOINT.to_owned());
        }
        if args.projection == ProjectionAt::Remote {
            options.connect.push(PROJECTION_ENDPOINT.to_owned());
        }
    }
    Ok(options.open()?)
}

type FallbackReason = Arc<Mutex<Option<appeal_zenoh::projection::RemoteError>>>;

/// `--projection remote`: the projector on the service, and where it keeps why it last fell back.
fn remote_projector(
    args: &RunArgs,
    scenario: &appeal_lab::Scenario,
    session: &appeal_zenoh::Session,
) -> anyhow::Result<(Box<dyn appeal_agent::Projector>, FallbackReason)> {
    if !args.policy.needs_model() {
        anyhow::bail!(
            "--projection remote serves the projecting policies: pass --policy proj or proj:K"
        );
    }
    if args.asynchronous {
        anyhow::bail!(
            "--projection remote runs the synchronous searches remotely; drop --async (the \
             background worker projects here)"
        );
    }
    let Some(model) = &args.model else {
        anyhow::bail!(
            "{} needs a learned cost model: pass --model MODEL.json",
            args.policy
        );
    };
    let bytes = std::fs::read(model).with_context(|| format!("cannot read {}", model.display()))?;
    let projector = RemoteProjector::new(
        session,
        &args.zenoh.keys()?,
        Duration::from_millis(args.projection_timeout),
        &scenario.world,
        fingerprint(&bytes),
    )?;
    let reason = projector.last_error();
    Ok((Box::new(projector), reason))
}

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let learning = args.learning.learn.is_some();
    let mut files = FILES.to_vec();
    if learning {
        files.push("model.json");
        if args.model.is_some() {
            anyhow::bail!(
                "--learn online fits its own model from --data; drop --model (or learn offline \
                 with `appeal learn`)"
            );
        }
        if args.asynchronous || args.projection == ProjectionAt::Remote {
            anyhow::bail!(
                "--learn online projects synchronously here; drop --async and --projection remote"
            );
        }
    }
    prepare_out_dir(&args.output.out, &files, args.output.force)?;
    let scenario = args.scenario.load()?;
    let sequence = match &args.visit {
        Some(list) => super::errands::visit_sequence(
            &scenario,
            list,
            args.order,
            args.model.as_deref(),
            args.return_to_start,
        )?,
        None => parse_sequence(&scenario, args.sequence.as_deref())?,
    };
    scenario.check_sequence(&sequence)?;
    let mode = if args.asynchronous {
        ProjectionMode::Asynchronous
    } else {
        ProjectionMode::Synchronous
    };
    // --model may serve the order alone; then the policy is not told about it.
    let ordered_only = args.visit.is_some() && !args.policy.needs_model();
    let remote = args.projection == ProjectionAt::Remote;
    let session = if args.robot == RobotKind::Zenoh || remote {
        Some(zenoh_session(&args)?)
    } else {
        None
    };
    let (projector, fallback_reason) = match (&session, remote) {
        (Some(session), true) => {
            let (p, reason) = remote_projector(&args, &scenario, session)?;
            (Some(p), Some(reason))
        }
        _ => (None, None),
    };
    let mut online = args
        .learning
        .start(args.policy, &scenario, args.seed.seed)?;
    let policy: Box<dyn appeal_agent::ExpansionPolicy> = match &online {
        Some(o) => Box::new(o.handle.clone()),
        None => super::policy::build_with(
            &args.policy,
            args.model.as_deref().filter(|_| !ordered_only),
            &scenario,
            args.seed.seed,
            mode,
            projector,
        )?,
    };

    // Faults into the simulator, drawn from --seed and the sequence as a stress episode draws
    // them; recorded with the run.
    let faults = match (&args.faults, &args.fault) {
        (Some(path), Some(kind)) => {
            if args.robot == RobotKind::Zenoh {
                anyhow::bail!(
                    "--faults injects faults into appeal's simulator; with --robot zenoh the robot is \
                     another process (give the faults to `appeal robot serve`'s world instead)"
                );
            }
            let file = FaultsFile::load(path)?;
            let mix = file.mix(kind)?;
            schedule(&file, mix, &scenario, &sequence, args.seed.seed)
        }
        _ => Vec::new(),
    };
    let mut recorder = match &args.record.record {
        Some(path) => Some(super::record::start(
            path,
            &args.record,
            args.output.force,
            &super::record::MissionSpec {
                scenario: &scenario,
                sequence: &sequence,
                policy: args.policy.to_string(),
                model: super::record::read_model(
                    args.model.as_deref().filter(|_| args.policy.needs_model()),
                )?,
                seed: args.seed.seed,
                policy_seed: args.seed.seed,
                asynchronous: args.asynchronous,
                faults: &faults,
            },
        )?),
        None => None,
    };
    let bar = ProgressBar::new((sequence.len() - 1) as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} tasks  {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(args.policy.to_string());
    let mut persist_error = None;
    let on_task = |r: &TaskReport| {
        bar.println(format!(
            "{:>12}  {:>7.1} s  {:>3} ApproachPoints  {}",
            r.name,
            r.seconds,
            r.approaches,
            r.outcome.label()
        ));
        bar.inc(1);
        // The task's examples go to the data set as it ends (a kill loses the running task's).
        if let Some(o) = online.as_mut()
            && persist_error.is_none()
            && let Err(e) = o.persist()
        {
            persist_error = Some(e);
        }
    };
    let seed = args.seed.seed;
    let options = MissionOptions::default();
    let result = match args.robot {
        RobotKind::Sim => run_mission_observed(
            &scenario,
            &sequence,
            policy,
            seed,
            &options,
            faults,
            on_task,
            |robot, step| {
                if let Some(r) = &mut recorder {
                    r.step(Some(robot.true_pose()), step);
                }
            },
        )?,
        RobotKind::Zenoh => {
            if !(args.robot_timeout.is_finite() && args.robot_timeout > 0.0) {
                anyhow::bail!("--robot-timeout must be a positive number of seconds");
            }
            let session = session.clone().expect("opened for --robot zenoh");
            let robot_options = RobotOptions {
                lockstep: args.lockstep,
                timeout: std::time::Duration::from_secs_f64(args.robot_timeout),
                ..RobotOptions::default()
            };
            let mut robot = ZenohRobot::connect(session, args.zenoh.keys()?, robot_options)?
                .with_interrupt(interrupt_flag("the robot")?);
            // The execution layer is told where the robot stands, as a real robot's initial pose.
            let start = scenario.start_pose(sequence[0], sequence[1]);
            let exec = scenario.executive(start, policy, localizer_seed(seed))?;
            let estimate = |_: &ZenohRobot, s: &appeal_agent::StepView<'_>| s.estimate;
            drive_mission_observed(
                &scenario,
                &mut robot,
                exec,
                &sequence,
                &options,
                estimate,
                on_task,
                |_, step| {
                    // No ground truth on a real robot: the recording has the estimate only.
                    if let Some(r) = &mut recorder {
                        r.step(None, step);
                    }
                },
            )?
        }
    };
    bar.finish_and_clear();
    if let Some(e) = persist_error {
        return Err(e);
    }
    if let Some(o) = online.as_mut() {
        o.persist()?;
    }
    for f in &result.faults {
        let end = f.ended.map_or("on".to_owned(), |e| format!("{e:.1} s"));
        println!(
            "fault {} ({}) {:.1} s – {end}",
            f.label, f.effect, f.started
        );
    }
    super::record::finish(recorder)?;

    let summary = Summary {
        policy: result.policy.clone(),
        seed: args.seed.seed,
        tasks: &result.reports,
        total_seconds: result.total_seconds(),
        failures: result.failures(),
        approaches: result.approaches.len(),
        recoveries: result.reports.iter().map(|r| r.recoveries).sum(),
        collisions: result.collisions,
        projection: result.policy_stats.as_ref().map(ProjectionReport::new),
        learning: online.as_ref().map(|o| o.report()),
    };
    if let Some(o) = &online {
        let path = args.output.out.join("model.json");
        match o.model_json() {
            Some(json) => write_file(&path, json)?,
            // --force: no model was fitted this time, so an earlier run's must not stay.
            None if path.exists() => std::fs::remove_file(&path)
                .with_context(|| format!("cannot remove {}", path.display()))?,
            None => {}
        }
    }
    write_file(
        &args.output.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    let log_path = args.output.out.join("approach_points.jsonl");
    let mut log = Vec::new();
    for a in &result.approaches {
        serde_json::to_writer(&mut log, a)?;
        writeln!(log)?;
    }
    write_file(&log_path, log)?;
    write_file(&args.output.out.join("plan.txt"), result.plans.join("\n"))?;
    write_file(
        &args.output.out.join("config.json"),
        serde_json::to_string_pretty(&serde_json::json!({
            "agent": scenario.world.config(),
            "sim": scenario.sim,
        }))?,
    )?;
    let title = format!(
        "appeal run, {}: {:.1} s for {} tasks (seed {})",
        result.policy,
        result.total_seconds(),
        result.reports.len(),
        args.seed.seed
    );
    save_mission_picture(
        &scenario,
        &result,
        &title,
        &args.output.out.join("trajectory.png"),
    )?;
    println!(
        "{}: {} tasks, {:.1} s in all, {} failed, {} ApproachPoints, {} recoveries, {} collisions",
        result.policy,
        result.reports.len(),
        summary.total_seconds,
        summary.failures,
        summary.approaches,
        summary.recoveries,
        summary.collisions
    );
    if let Some(p) = &summary.projection {
        println!(
            "projection: {} decisions, {:.0} nodes per search, median {} µs, p99 {} µs; \
             asynchronous results used {}, late {}, stale {}",
            p.decisions,
            p.nodes_per_search,
            p.median_micros.unwrap_or(0),
            p.p99_micros.unwrap_or(0),
            p.used,
            p.late,
            p.stale
        );
        if remote {
            let reason = fallback_reason
                .as_ref()
                .and_then(|r| r.lock().ok().and_then(|e| e.clone()))
                .map_or(String::new(), |e| format!(" (latest: {e})"));
            println!(
                "remote projection: {} answered remotely, {} projected here{reason}",
                p.remote, p.fallback
            );
        }
    }
    if let Some(l) = &summary.learning {
        println!(
            "learned online: {} → {} examples in {} ({} added), {} refits, {} of {} decisions \
             explored; the model in use at the end was fitted on {}",
            l.examples_before(),
            l.examples_after(),
            l.data(),
            l.examples_added(),
            l.refits(),
            l.explored(),
            l.decisions(),
            l.model_examples()
                .map_or("nothing (no model yet)".into(), |n| format!("{n} examples"))
        );
    }
    println!("wrote {}", args.output.out.display());
    Ok(())
}
