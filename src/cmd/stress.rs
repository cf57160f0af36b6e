//! `appeal stress`: how reliable is navigation when the world is not the map?

use super::common::{
    JobsArg, OutputArgs, ScenarioArgs, SeedArg, load_agent, load_sim, prepare_out_dir, write_file,
};
use anyhow::{Context, bail};
use appeal_agent::{PolicySpec, ProjectionMode};
use appeal_lab::Scenario;
use appeal_lab::stress::{StressOptions, StressReport, TARGET_RATE, stress};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Measure reliability: many random navigation tasks, on generated offices or on a map of yours.
///
/// Each episode is one seeded robot driving a random walk over the goals, through the full
/// execution layer with alternative expansions. Without MAP the episodes are spread over generated
/// offices (office seeds N, N+1, … from --office-seed); with MAP and --goals they all drive that
/// building (without --goals, --goal-count goals spread over it as `appeal map goals` spreads
/// them, written to OUT/goals.yaml). Pass a WORLD.toml with boxes and people (e.g. experiments/worlds/busy.toml) to make
/// the world differ from the map. Prints the tasks that failed unrecoverably, by reason, with a
/// command that reproduces each; the paper reports fewer than 1 in 1000. Writes OUT/stress.json,
/// OUT/failures.txt (the HTN plan of every failed task) and OUT/failures/*.png (its trajectory).
#[derive(Debug, clap::Args)]
#[command(mut_arg("out", |a| a.default_value("out/stress")))]
#[command(mut_arg("seed", |a| a
    .help("Seed of the episodes (their simulator seeds, policies and goal sequences)")))]
pub struct StressArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Navigation tasks in all.
    #[arg(long, default_value_t = 1000)]
    pub tasks: usize,
    /// How many generated offices the tasks are spread over (without MAP).
    #[arg(long, default_value_t = 10)]
    pub offices: u64,
    /// Navigation tasks per episode (one seeded robot each).
    #[arg(long, default_value_t = 10)]
    pub tasks_per_episode: usize,
    /// With MAP and no --goals: how many goals to spread over the building.
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub goal_count: usize,
    /// Expansion policy: default, random, coded, proj or proj:K.
    #[arg(long, default_value = "random")]
    pub policy: PolicySpec,
    /// Learned cost model for proj (made by `appeal learn`).
    #[arg(long, value_name = "MODEL.json")]
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub seed: SeedArg,
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Do not record failures (by default each failing task's reproducer is recorded as
    /// OUT/failures/*.mcap).
    #[arg(long)]
    pub no_record: bool,
    /// Record at most this many failures (per fault kind in a campaign); each recording drives
    /// its episode again.
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub record_limit: usize,
    /// A fault campaign (e.g. experiments/worlds/faults.toml): the tasks fault-free, then with
    /// each of the file's fault kinds alone, then mixed; writes OUT/faults.json, OUT/faults.md.
    #[arg(long, value_name = "FAULTS.toml")]
    pub faults: Option<PathBuf>,
    /// With --faults: only this kind (or `mixed`), besides the fault-free run.
    #[arg(long, value_name = "KIND", requires = "faults")]
    pub fault: Option<String>,
}

const FILES: [&str; 5] = [
    "stress.json",
    "failures.txt",
    "failures",
    "faults.json",
    "faults.md",
];

impl StressArgs {
    /// The `appeal run` command line that replays one episode's goals up to a task.
    pub(super) fn reproduce(&self, office_seed: u64, seed: u64, sequence: &[String]) -> String {
        let sc = &self.scenario;
        let mut s = match (&sc.map, &sc.goals) {
            (Some(map), Some(goals)) => {
                format!("appeal run {} --goals {}", map.display(), goals.display())
            }
            _ => format!("appeal run --office-seed {office_seed}"),
        };
        for (flag, path) in [
            ("--world", &sc.world),
            ("--sim", &sc.sim),
            ("--config", &sc.config),
        ] {
            if let Some(p) = path {
                let _ = write!(s, " {flag} {}", p.display());
            }
        }
        let _ = write!(s, " --policy {}", String::from(self.policy));
        if let Some(m) = &self.model {
            let _ = write!(s, " --model {}", m.display());
        }
        let _ = write!(
            s,
            " --seed {seed} --sequence {} -o out/repro --force",
            sequence.join(",")
        );
        s
    }
}

pub fn run(mut args: StressArgs) -> anyhow::Result<()> {
    if args.tasks == 0 || args.tasks_per_episode == 0 {
        bail!("--tasks and --tasks-per-episode must be at least 1");
    }
    if args.offices == 0 {
        bail!("--offices must be at least 1");
    }
    let spread = args.scenario.map.is_some() && args.scenario.goals.is_none();
    if spread {
        prepare_out_dir(&args.output.out, &["goals.yaml"], args.output.force)?;
    }
    prepare_out_dir(&args.output.out, &FILES, args.output.force)?;
    if spread {
        args.scenario.goals = Some(spread_goals(&args)?);
    }
    // A map of the user's own: every episode drives it (loaded once, checked before any robot
    // moves); otherwise the generated offices.
    let mut map = match args.scenario.map {
        Some(_) => Some(args.scenario.load()?),
        None => None,
    };
    let sim = load_sim(args.scenario.sim.as_deref(), args.scenario.world.as_deref())?;
    let agent = load_agent(args.scenario.config.as_deref())?;
    let model = match (&args.model, args.policy.needs_model()) {
        (Some(m), true) => Some(super::policy::load_model(m)?),
        (None, true) => bail!("--policy {} needs --model MODEL.json", args.policy),
        (Some(_), false) => {
            eprintln!("note: {} does not use --model; ignoring it", args.policy);
            None
        }
        (None, false) => None,
    };
    let pool = args.jobs.pool()?;
    let first = args.scenario.office_seed;
    let seeds: Vec<u64> = match &map {
        Some(_) => vec![first],
        None => (0..args.offices).map(|k| first + k).collect(),
    };
    let pictures = args.output.out.join("failures");
    clear_old_pictures(&pictures)?;
    std::fs::create_dir_all(&pictures)
        .with_context(|| format!("cannot create {}", pictures.display()))?;
    let opts = StressOptions {
        tasks: args.tasks,
        tasks_per_episode: args.tasks_per_episode,
        seed: args.seed.seed,
        pictures: Some(pictures),
        faults: None,
    };
    if let Some(path) = &args.faults {
        let setup = super::stress_faults::Setup {
            seeds: &seeds,
            map,
            sim: &sim,
            agent: &agent,
            model,
            pool: &pool,
        };
        return super::stress_faults::run(&args, path, setup, &opts);
    }

    let bar = ProgressBar::new(args.tasks as u64);
    bar.set_style(
        ProgressStyle::with_template("stress [{bar:30}] {pos}/{len} tasks  {elapsed} (eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let started = Instant::now();
    let spec = args.policy;
    let mut report = pool.install(|| {
        stress(
            &seeds,
            |seed| match map.take() {
                Some(scenario) => Ok(scenario),
                None => Scenario::generated(seed, sim.clone(), agent.clone()),
            },
            &opts,
            |scenario, seed| {
                spec.build(
                    &scenario.world,
                    seed,
                    model.clone(),
                    ProjectionMode::Synchronous,
                )
            },
            |n| bar.set_position(n as u64),
        )
    })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();

    for f in &mut report.failures {
        f.reproduce = Some(args.reproduce(f.office_seed, f.seed, &f.sequence));
    }
    for c in &mut report.collision_episodes {
        c.reproduce = Some(args.reproduce(c.office_seed, c.seed, &c.sequence));
    }
    write_file(
        &args.output.out.join("stress.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    let site = args.scenario.map.as_deref();
    write_file(
        &args.output.out.join("failures.txt"),
        failures_text(&report, site),
    )?;
    print_report(&report, wall, site);
    // After the report: recording re-drives episodes, and the figures should not wait for it.
    if !args.no_record {
        let office = |seed| Ok(Scenario::generated(seed, sim.clone(), agent.clone())?);
        super::record::record_failures(
            &report,
            &args,
            &args.output.out.join("failures"),
            office,
            &model,
            None,
        )?;
    }
    println!("wrote {}", args.output.out.display());
    Ok(())
}

/// Where a failure happened: the map's file name, or the generated office's seed.
fn place(site: Option<&Path>, office_seed: u64) -> String {
    match site {
        Some(map) => map
            .file_name()
            .map_or_else(|| map.display().to_string(), |n| n.to_string_lossy().into()),
        None => format!("office {office_seed}"),
    }
}

/// Removes the failure pictures an earlier run (`--force`) left in `dir`, and nothing else: a
/// picture of a task that no longer fails must not look current.
fn clear_old_pictures(dir: &Path) -> anyhow::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with("episode") && name.ends_with(".png") {
            std::fs::remove_file(e.path())
                .with_context(|| format!("cannot remove the old {}", e.path().display()))?;
        }
    }
    Ok(())
}

/// Spreads `--goal-count` goals over MAP for the robot the run drives (its planning radius) and
/// writes them to OUT/goals.yaml, so the reproducing commands can name them.
fn spread_goals(args: &StressArgs) -> anyhow::Result<PathBuf> {
    let map_path = args.scenario.map.as_deref().expect("called with a map");
    let map = appeal_map::load_map(map_path)?;
    let agent = load_agent(args.scenario.config.as_deref())?;
    let sim = load_sim(args.scenario.sim.as_deref(), args.scenario.world.as_deref())?;
    let spread = appeal_map::GoalSpread {
        count: args.goal_count,
        clearance: appeal_map::goals::DEFAULT_SPREAD_CLEARANCE,
        robot_radius: agent.planning_radius(map.grid.resolution()),
        seed: args.seed.seed,
        laser_range: sim.laser.range_max,
        min_view_share: appeal_map::laser_view::MIN_VIEW_SHARE,
    };
    let out = appeal_map::spread_goals(&map.grid, &spread)
        .with_context(|| format!("cannot spread goals over {}", map_path.display()))?;
    let path = args.output.out.join("goals.yaml");
    appeal_map::save_goals(&path, &out.goals, true)?;
    println!(
        "spread {} goals over {:.0} m² of {} → {}",
        out.goals.len(),
        out.region_area_m2,
        map_path.display(),
        path.display()
    );
    Ok(path)
}

pub(super) fn failures_text(report: &StressReport, site: Option<&Path>) -> String {
    let mut s = String::new();
    for f in &report.failures {
        let _ = writeln!(
            s,
            "## {} — {} ({}, episode {}, seed {}), {:.1} s, {} recoveries",
            f.task,
            f.reason,
            place(site, f.office_seed),
            f.episode,
            f.seed,
            f.seconds,
            f.recoveries
        );
        if let Some(p) = &f.picture {
            let _ = writeln!(s, "picture: failures/{p}");
        }
        if let Some(d) = &f.detail {
            let _ = writeln!(s, "{d}");
        }
        if let (Some(a), Some(b)) = (f.from, f.end_pose) {
            let _ = write!(
                s,
                "from ({:.2}, {:.2}), ended at ({:.2}, {:.2}, {:.0}°)",
                a.x,
                a.y,
                b.x,
                b.y,
                b.theta.to_degrees()
            );
            if let (Some(t), Some(e)) = (f.true_end_pose, f.localization_error) {
                let _ = write!(
                    s,
                    "; truly at ({:.2}, {:.2}), localization error {e:.2} m",
                    t.x, t.y
                );
            }
            for c in &f.boxes_nearby {
                let _ = write!(s, "; box at ({:.2}, {:.2})", c.x, c.y);
            }
            s.push('\n');
        }
        if let Some(r) = &f.reproduce {
            let _ = writeln!(s, "{r}");
        }
        if let Some(p) = &f.plan {
            let _ = writeln!(s, "\n{p}");
        }
        s.push('\n');
    }
    s
}

fn print_report(r: &StressReport, wall: f64, site: Option<&Path>) {
    let on = match site {
        Some(_) => place(site, 0),
        None => format!("{} offices", r.offices.len()),
    };
    println!(
        "{}: {} tasks on {on} ({} episodes), {} done, {} failed unrecoverably (rate {:.4}; the paper: < {TARGET_RATE}) — {}",
        r.policy,
        r.tasks,
        r.episodes,
        r.done,
        r.failed,
        r.failure_rate,
        if r.meets_target {
            "meets it"
        } else {
            "does NOT meet it"
        }
    );
    let reasons = [
        "timeout",
        "blocked",
        "stuck",
        "collision",
        "no_path",
        "rejected",
        "cancelled",
        appeal_lab::stress::HUNG,
    ];
    let counts: Vec<String> = reasons
        .iter()
        .map(|k| format!("{k} {}", r.by_reason.get(*k).copied().unwrap_or(0)))
        .collect();
    println!(
        "failures by reason: {}; {} of them with the robot lost (pose estimate > {} m off)",
        counts.join(", "),
        r.lost,
        appeal_lab::stress::LOST
    );
    println!(
        "collisions: {} bumper events; {} tasks saw an elementary task fail with collision",
        r.collisions, r.tasks_with_collision
    );
    println!(
        "{:.1} s per task ({:.1} s per task done), {} ApproachPoints, {} recoveries; {:.0} s simulated in {:.1} s ({:.0}× real time)",
        r.mean_seconds,
        r.mean_seconds_done,
        r.approaches,
        r.recoveries,
        r.simulated_seconds,
        wall,
        r.simulated_seconds / wall.max(1e-9)
    );
    for f in r.failures.iter().take(20) {
        println!(
            "  {:>9}  {:>10}  {:<10} {:>6.1} s  {}",
            f.reason,
            place(site, f.office_seed),
            f.task,
            f.seconds,
            f.reproduce.as_deref().unwrap_or("")
        );
    }
    if r.failures.len() > 20 {
        println!(
            "  … {} more in stress.json and failures.txt",
            r.failures.len() - 20
        );
    }
}
