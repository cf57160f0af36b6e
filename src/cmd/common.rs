//! Arguments and helpers shared by the verbs that drive the robot.

use anyhow::{Context, bail};
use appeal_agent::AgentConfig;
use appeal_lab::Scenario;
use appeal_lab::scenario::load_agent_config;
use appeal_sim::SimConfig;
use std::path::{Path, PathBuf};

/// Where the robot drives: a map and its goals, or the bundled generated office.
#[derive(Debug, Clone, clap::Args)]
pub struct ScenarioArgs {
    /// The map (ROS map_server YAML). Without it: the bundled generated office.
    pub map: Option<PathBuf>,
    /// The goal points (YAML `goals: [{name, x, y}]`). Needed with MAP.
    #[arg(long, value_name = "GOALS.yaml")]
    pub goals: Option<PathBuf>,
    /// Seed of the generated office (without MAP); for `stress`, of the first office.
    #[arg(long, default_value_t = 1, value_name = "N", alias = "first-office")]
    pub office_seed: u64,
    /// How the world differs from the map: boxes, people, noise (WORLD.toml).
    #[arg(long, value_name = "WORLD.toml")]
    pub world: Option<PathBuf>,
    /// The simulated robot (SIM.toml); defaults to a Pioneer II.
    #[arg(long, value_name = "SIM.toml")]
    pub sim: Option<PathBuf>,
    /// The execution layer's configuration (AGENT.toml).
    #[arg(long, value_name = "AGENT.toml")]
    pub config: Option<PathBuf>,
}

/// Where a command writes and whether it may replace what is there: `-o` and `--force`, the same
/// on every command. A command that wants a default directory or another help text says so with
/// `#[command(mut_arg("out", …))]`.
#[derive(Debug, Clone, clap::Args)]
pub struct OutputArgs {
    /// Output directory.
    #[arg(short = 'o', long = "out", value_name = "OUT")]
    pub out: PathBuf,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

/// `--seed`: what every random choice of the command derives from (a command may change its
/// default or help with `mut_arg("seed", …)`).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct SeedArg {
    /// Seed of everything random: goals, expansions, the simulator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `--jobs`: worker threads of the commands that run episodes in parallel.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct JobsArg {
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
}

impl JobsArg {
    /// A thread pool of `--jobs` threads.
    pub fn pool(&self) -> anyhow::Result<rayon::ThreadPool> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(self.jobs.unwrap_or(0))
            .build()
            .context("cannot start worker threads")
    }
}

/// The simulated robot: SIM.toml (or a Pioneer II) with WORLD.toml's boxes, people and noise.
pub fn load_sim(sim: Option<&Path>, world: Option<&Path>) -> anyhow::Result<SimConfig> {
    let mut config = match sim {
        Some(p) => SimConfig::load(p)?,
        None => SimConfig::default(),
    };
    if let Some(w) = world {
        Scenario::apply_world_file(&mut config, w)?;
    }
    Ok(config)
}

/// The execution layer's configuration: AGENT.toml or the defaults.
pub fn load_agent(config: Option<&Path>) -> anyhow::Result<AgentConfig> {
    Ok(match config {
        Some(p) => load_agent_config(p)?,
        None => AgentConfig::default(),
    })
}

impl ScenarioArgs {
    pub fn load(&self) -> anyhow::Result<Scenario> {
        let sim = load_sim(self.sim.as_deref(), self.world.as_deref())?;
        let agent = load_agent(self.config.as_deref())?;
        let scenario = match (&self.map, &self.goals) {
            (Some(map), Some(goals)) => {
                let scenario = Scenario::from_files(map, goals, sim, agent)
                    .with_context(|| format!("cannot set up the scenario of {}", map.display()))?;
                warn_about_map(map, &scenario.grid);
                warn_about_goals(goals, &scenario);
                scenario
            }
            (Some(map), None) => bail!(
                "{} needs a goals file: pass --goals GOALS.yaml (YAML `goals: [{{name: g0, x: 1.5, y: 2.0}}, ...]`)",
                map.display()
            ),
            (None, Some(_)) => bail!("--goals needs a MAP argument"),
            (None, None) => Scenario::generated(self.office_seed, sim, agent)
                .context("cannot generate the default office")?,
        };
        Ok(scenario)
    }
}

/// Tells the user, on stderr, what about a map changes how appeal reads it.
pub fn warn_about_map(path: &Path, grid: &appeal_map::OccupancyGrid) {
    for w in appeal_map::map_warnings(grid) {
        eprintln!("warning: {}: {w}", path.display());
    }
}

/// Tells the user, on stderr, about goals from which the laser would see too little of the map
/// to localize by (the robot may still reach them; it drifts on the way).
pub fn warn_about_goals(path: &Path, scenario: &Scenario) {
    let field = appeal_map::distance::DistanceField::from_grid(
        &scenario.grid,
        appeal_map::distance::Obstacles::OccupiedOrUnknown,
    );
    let range = scenario.sim.laser.range_max;
    let need = appeal_map::laser_view::MIN_VIEW_SHARE;
    for goal in &scenario.goals {
        if let Err(e) =
            appeal_map::validate_goal_views(&field, range, need, std::slice::from_ref(goal))
        {
            eprintln!("warning: {}: {e}", path.display());
        }
    }
}

/// Goal indices from a comma-separated list of goal names, or every goal in order.
pub fn parse_sequence(scenario: &Scenario, list: Option<&str>) -> anyhow::Result<Vec<usize>> {
    let seq = match list {
        Some(s) => s
            .split(',')
            .map(|name| scenario.goal_index(name.trim()))
            .collect::<Result<Vec<_>, _>>()?,
        None => (0..scenario.goals.len()).collect(),
    };
    if seq.len() < 2 {
        bail!("--sequence needs at least two goals (a start and a destination)");
    }
    if let Some(w) = seq.windows(2).find(|w| w[0] == w[1]) {
        bail!(
            "--sequence visits goal `{}` twice in a row",
            scenario.goals[w[0]].name
        );
    }
    Ok(seq)
}

/// Creates `dir` and checks that none of `files` in it exists unless `force`.
pub fn prepare_out_dir(dir: &Path, files: &[&str], force: bool) -> anyhow::Result<()> {
    if let Some(f) = files
        .iter()
        .map(|f| dir.join(f))
        .find(|p| !force && p.exists())
    {
        bail!(
            "{} exists; pass --force to overwrite, or choose another -o directory",
            f.display()
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))
}

/// Writes a file atomically (a kill leaves the old file or the new one), naming it in the error.
pub fn write_file(path: &Path, contents: impl AsRef<[u8]>) -> anyhow::Result<()> {
    appeal_lab::atomic::write_atomic(path, contents)
        .with_context(|| format!("cannot write {}", path.display()))
}
