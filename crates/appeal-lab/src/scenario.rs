//! A scenario: the map, the goal points, the simulated robot's world and the execution layer's
//! world model — everything a run, a data collection or an experiment starts from.
//!
//! Without files it is the bundled generated office ([`Scenario::generated`]), so every command
//! works on a fresh clone; with files it is a ROS map_server map plus a goals file.

use appeal_agent::{AgentConfig, Executive, ExpansionPolicy, World};
use appeal_core::{Pose2, Vec2};
use appeal_map::{Goal, OccupancyGrid, OfficeParams, generate_office, load_goals, load_map};
use appeal_sim::{SimConfig, SimRobot, WorldFile};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;

/// Why a scenario could not be set up. Each names the file or the goal.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error(transparent)]
    Map(#[from] Box<appeal_map::MapError>),
    /// A simulator or world file (the error names the file).
    #[error(transparent)]
    Sim(Box<appeal_sim::ConfigError>),
    #[error("{path}: cannot read: {source}")]
    ReadAgentConfig {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    AgentConfig {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("the execution layer's configuration: {0}")]
    Agent(#[from] appeal_agent::ConfigError),
    #[error("office generator: {0}")]
    Office(#[from] appeal_map::OfficeParamsError),
    #[error("the scenario needs at least two goal points, found {0}")]
    TooFewGoals(usize),
    #[error("no goal named `{name}`; the goals are: {known}")]
    UnknownGoal { name: String, known: String },
    #[error("cannot place the robot at goal `{goal}`: {source}")]
    Robot {
        goal: String,
        source: appeal_sim::SimError,
    },
    #[error("goal `{to}` cannot be reached from goal `{from}`: {source}")]
    Unreachable {
        from: String,
        to: String,
        source: Box<appeal_mdp::PlanError>,
    },
}

impl From<appeal_map::MapError> for ScenarioError {
    fn from(e: appeal_map::MapError) -> Self {
        ScenarioError::Map(Box::new(e))
    }
}

/// Where a scenario came from, for reports.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// The bundled generated office with this seed.
    Generated { seed: u64 },
    /// A map file and a goals file.
    Files { map: PathBuf, goals: PathBuf },
}

/// Everything a run starts from.
pub struct Scenario {
    pub source: Source,
    pub grid: OccupancyGrid,
    pub goals: Vec<Goal>,
    pub sim: SimConfig,
    pub world: Arc<World>,
}

/// Loads an [`AgentConfig`] from a TOML file.
pub fn load_agent_config(path: &Path) -> Result<AgentConfig, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::ReadAgentConfig {
        path: path.to_owned(),
        source,
    })?;
    toml::from_str(&text).map_err(|e| ScenarioError::AgentConfig {
        path: path.to_owned(),
        source: Box::new(e),
    })
}

impl Scenario {
    /// The bundled default: a generated office floor (`OfficeParams::default()` with `seed`) and
    /// its room goals.
    pub fn generated(seed: u64, sim: SimConfig, agent: AgentConfig) -> Result<Self, ScenarioError> {
        let params = OfficeParams {
            seed,
            ..OfficeParams::default()
        };
        let office = generate_office(&params)?;
        Self::assemble(
            Source::Generated { seed },
            office.grid,
            office.goals,
            sim,
            agent,
        )
    }

    /// A map_server map and a goals file.
    pub fn from_files(
        map: &Path,
        goals: &Path,
        sim: SimConfig,
        agent: AgentConfig,
    ) -> Result<Self, ScenarioError> {
        let grid = load_map(map)?.grid;
        let goal_list = load_goals(goals)?;
        Self::assemble(
            Source::Files {
                map: map.to_owned(),
                goals: goals.to_owned(),
            },
            grid,
            goal_list,
            sim,
            agent,
        )
    }

    fn assemble(
        source: Source,
        grid: OccupancyGrid,
        goals: Vec<Goal>,
        sim: SimConfig,
        agent: AgentConfig,
    ) -> Result<Self, ScenarioError> {
        if goals.len() < 2 {
            return Err(ScenarioError::TooFewGoals(goals.len()));
        }
        let agent = agent.for_robot(sim.robot.limits());
        let radius = agent.planning_radius(grid.resolution());
        appeal_map::validate_goals_for_radius(&grid, radius, &goals)?;
        let world = Arc::new(World::new(grid.clone(), agent)?);
        Ok(Scenario {
            source,
            grid,
            goals,
            sim,
            world,
        })
    }

    /// Reads a WORLD.toml (boxes, people, noise) into the simulator config.
    pub fn apply_world_file(sim: &mut SimConfig, path: &Path) -> Result<(), ScenarioError> {
        let file = WorldFile::load(path).map_err(|e| ScenarioError::Sim(Box::new(e)))?;
        file.apply_to(sim);
        Ok(())
    }

    /// The index of the goal named `name`.
    pub fn goal_index(&self, name: &str) -> Result<usize, ScenarioError> {
        self.goals
            .iter()
            .position(|g| g.name == name)
            .ok_or_else(|| ScenarioError::UnknownGoal {
                name: name.to_owned(),
                known: self
                    .goals
                    .iter()
                    .map(|g| g.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Checks before the robot moves that each task of a sequence of goal indices is reachable.
    pub fn check_sequence(&self, sequence: &[usize]) -> Result<(), ScenarioError> {
        for w in sequence.windows(2) {
            let (a, b) = (&self.goals[w[0]], &self.goals[w[1]]);
            self.world
                .check_task(a.position(), b.position())
                .map_err(|source| ScenarioError::Unreachable {
                    from: a.name.clone(),
                    to: b.name.clone(),
                    source: Box::new(source),
                })?;
        }
        Ok(())
    }

    /// The pose at goal `from` facing along the optimal path to goal `to`.
    pub fn start_pose(&self, from: usize, to: usize) -> Pose2 {
        let p = self.goals[from].position();
        let heading = self
            .world
            .policy(self.goals[to].position())
            .ok()
            .and_then(|pol| pol.path_from(p).ok())
            .and_then(|path| path.point_at(0.5))
            .filter(|q| q.distance(p) > 1e-6)
            .map_or(0.0, |q: Vec2| (q - p).angle());
        Pose2::new(p.x, p.y, heading)
    }

    /// The simulated robot at `start`, seeded; the goal points are kept clear of boxes.
    pub fn robot(&self, start: Pose2, seed: u64) -> Result<SimRobot, appeal_sim::SimError> {
        let keep: Vec<Vec2> = self.goals.iter().map(|g| g.position()).collect();
        SimRobot::builder(&self.grid, &self.sim)
            .start(start)
            .seed(seed)
            .keep_clear(&keep)
            .build()
    }

    /// An execution layer that knows the robot starts at `start`, with the configured localizer
    /// (seeded by `seed`).
    pub fn executive(
        &self,
        start: Pose2,
        policy: Box<dyn ExpansionPolicy>,
        seed: u64,
    ) -> Result<Executive, ScenarioError> {
        Ok(self.world.executive(start, policy, seed)?)
    }
}
