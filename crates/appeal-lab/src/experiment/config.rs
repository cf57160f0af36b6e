//! Experiment files: `experiments/*.toml`.
//!
//! One file describes one of the paper's experiments: where the robot drives (the bundled
//! generated office, or a map file with a goals file), the tour of goal points, how the world
//! differs from the map, how much training data to collect, how to learn the cost model, which
//! methods to compare over how many runs, and the statistics. Every field has a default; unknown
//! fields are an error. Paths are relative to the experiment file.

use super::method::Method;
use crate::online::ExploreBy;
use appeal_agent::PolicySpec;
use appeal_learn::{LeafModel, ModelTree, ModelTreeParams, NodeFeatures, Pruning};
use appeal_sim::WorldFile;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// An experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// Short name, used in titles (`exp1`).
    pub name: String,
    /// One paragraph: what the experiment reproduces.
    pub description: String,
    /// Seed of everything: data collection, the splits, the evaluation runs, the statistics.
    pub seed: u64,
    pub scenario: ScenarioSection,
    /// How the world differs from the map (the `WORLD.toml` format: boxes, people, noise).
    pub world: WorldFile,
    pub collect: CollectSection,
    pub learn: LearnSection,
    pub evaluate: EvaluateSection,
    /// How the methods that learn while they work (`proj:online`) learn.
    pub online: OnlineSection,
    pub stats: StatsSection,
}

/// Where the robot drives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioSection {
    /// A ROS map_server map; without it, the generated office of `office_seed`.
    pub map: Option<PathBuf>,
    /// The goals file of `map`.
    pub goals: Option<PathBuf>,
    /// The execution layer's configuration (an `AGENT.toml`); without it, the defaults.
    pub agent: Option<PathBuf>,
    /// Seed of the generated office.
    pub office_seed: u64,
    /// The goal points of the tour, by name, in order; the tour returns to the first. Without
    /// it, the first `tour_length` goals of the goals list.
    pub tour: Vec<String>,
    /// Length of the tour when `tour` is empty.
    pub tour_length: usize,
}

/// Training data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollectSection {
    /// Training examples (the paper: about 7000): the model is fitted on about this many (the
    /// pruning set included), and whole episodes with `learn.test_fraction` of all the examples
    /// are collected on top and held out, so `examples / (1 − test_fraction)` are collected.
    pub examples: usize,
    /// Navigation tasks per episode.
    pub tasks_per_episode: usize,
    /// The world the training data are collected in (the `[world]` format); without it, the
    /// experiment's `[world]`. The paper's Experiment 1 learned in the simulator and drove the
    /// physical robot with what it learned: an empty `[collect.world]` is the simulator's own
    /// world (its default noise, nobody walking) while `[world]` stands for the physical robot.
    pub world: Option<WorldFile>,
}

/// How the cost model is learned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnSection {
    /// `single` (the best single feature; Experiment 1) or `multi` (multivariate; Experiment 2).
    pub leaves: Leaves,
    /// Depth limit (the paper: 7).
    pub max_depth: usize,
    /// Fewest examples in a leaf.
    pub min_leaf: usize,
    /// `reduced-error` (the paper's) or `m5`.
    pub pruning: PruningChoice,
    /// Fraction of the training examples held out for reduced-error pruning.
    pub prune_fraction: f64,
    /// Fraction of the examples held out to measure the model's accuracy.
    pub test_fraction: f64,
    /// M5 smoothing of the leaves.
    pub smoothing: bool,
    /// The features a node's model may use: `all` or `tested-below` (M5's: those tested in
    /// its subtree).
    pub node_features: NodeFeatures,
    /// The smallest share of a node's examples each side of a split keeps.
    pub min_split_share: f64,
    /// How far a leaf's predictions may go beyond its training targets, as a share of their
    /// range (`inf`: unbounded, as M5).
    pub extrapolation: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Leaves {
    Single,
    Multi,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PruningChoice {
    ReducedError,
    M5,
    None,
}

/// The comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluateSection {
    /// The methods compared (the paper: DEFAULT, CODED, PROJ(1), PROJ; `proj:online` learns
    /// while it works, see [`OnlineSection`]).
    pub methods: Vec<Method>,
    /// How often each method drives the tour.
    pub runs: usize,
    /// Evaluate on a robot in another process instead of the in-process simulator (the
    /// paper's transfer to the physical robot); see [`RobotProcess`].
    pub robot: Option<RobotProcess>,
}

/// A robot served on zenoh by another program, started once per evaluation tour (e.g.
/// `scripts/irsim/irsim_robot.py`, ir-sim behind the wire of `appeal robot serve --lockstep`).
///
/// The command runs in the experiment file's folder. appeal appends `--map MAP.yaml` (the
/// scenario's map, written as a map_server map), `--start X,Y,THETA`, `--seed N` (the run's
/// seed: every method meets the same robot noise in run `r`), `--listen ENDPOINT`,
/// `--lockstep --period S --exit-on-eof`, and the robot's footprint, limits and laser from the
/// simulator's configuration (`--radius --v-max --omega-max-deg --accel --angular-accel-deg
/// --beams --fov-deg --range-max`). The program must serve `clock`, `scan`, `odom`, `tf` and obey
/// `cmd_vel` one period per command, and stop when its standard input closes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProcess {
    /// The program and its first arguments.
    pub command: Vec<String>,
    /// Wall-clock seconds without news from the robot after which it is gone (its first
    /// contact may take this long too, on top of 60 s for the program to start). Default 30.
    #[serde(default = "RobotProcess::default_timeout")]
    pub timeout: f64,
    /// Where the command runs: the experiment file's folder (set when the file is loaded).
    #[serde(skip)]
    pub dir: PathBuf,
}

impl RobotProcess {
    fn default_timeout() -> f64 {
        30.0
    }
}

/// Learning while working, for the methods named `…:online` (see [`crate::online`]). Each of
/// their evaluation runs is one robot learning from its own tour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnlineSection {
    /// Refit after this many new examples (default 100).
    pub refit_every: usize,
    /// ε (default 0.1): see `explore_by`.
    pub explore: f64,
    /// `epsilon` (ε-greedy) or `thompson` (Thompson sampling over bootstrap trees).
    pub explore_by: ExploreBy,
    /// Robot seconds a refit takes per example (default 0.001).
    pub refit_cost: f64,
    /// What each run's robot starts from: `empty` (nothing: DEFAULT until its first model) or
    /// `collection` (the experiment's training examples, so its first model is fitted on them
    /// before it moves and it goes on learning from there).
    pub start: OnlineStart,
}

/// What a learning robot starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnlineStart {
    Empty,
    Collection,
}

/// The statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StatsSection {
    /// Monte Carlo resamples of the randomized paired t-test (when exact enumeration is too big).
    pub resamples: usize,
    /// Significance level of the verdicts.
    pub alpha: f64,
    /// Coverage of the confidence intervals.
    pub confidence: f64,
    /// The largest share of a method's tasks that may fail for the comparison to be made at all
    /// (default 0.05). Above it the report shows the failures and withholds the improvements and
    /// the significance table: the times of the few tasks every method completed would not
    /// describe the methods.
    pub max_failure_rate: f64,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            name: "experiment".into(),
            description: String::new(),
            seed: 1,
            scenario: ScenarioSection::default(),
            world: WorldFile::default(),
            collect: CollectSection::default(),
            learn: LearnSection::default(),
            evaluate: EvaluateSection::default(),
            online: OnlineSection::default(),
            stats: StatsSection::default(),
        }
    }
}

impl Default for ScenarioSection {
    fn default() -> Self {
        ScenarioSection {
            map: None,
            goals: None,
            agent: None,
            office_seed: 1,
            tour: Vec::new(),
            tour_length: 20,
        }
    }
}

impl Default for CollectSection {
    fn default() -> Self {
        CollectSection {
            examples: 7000,
            tasks_per_episode: 10,
            world: None,
        }
    }
}

impl Default for LearnSection {
    fn default() -> Self {
        LearnSection {
            leaves: Leaves::Multi,
            max_depth: 7,
            min_leaf: 4,
            pruning: PruningChoice::ReducedError,
            prune_fraction: 0.25,
            test_fraction: 0.2,
            smoothing: false,
            node_features: NodeFeatures::All,
            min_split_share: appeal_learn::DEFAULT_MIN_SPLIT_SHARE,
            extrapolation: appeal_learn::DEFAULT_EXTRAPOLATION,
        }
    }
}

impl Default for EvaluateSection {
    fn default() -> Self {
        EvaluateSection {
            methods: [
                PolicySpec::Default,
                PolicySpec::Coded,
                PolicySpec::Proj(Some(1)),
                PolicySpec::Proj(None),
            ]
            .map(Method::fixed)
            .to_vec(),
            runs: 5,
            robot: None,
        }
    }
}

impl Default for OnlineSection {
    fn default() -> Self {
        OnlineSection {
            refit_every: crate::online::DEFAULT_REFIT_EVERY,
            explore: crate::online::DEFAULT_EXPLORE,
            explore_by: ExploreBy::Epsilon,
            refit_cost: crate::online::DEFAULT_SECONDS_PER_EXAMPLE,
            start: OnlineStart::Empty,
        }
    }
}

impl Default for StatsSection {
    fn default() -> Self {
        StatsSection {
            resamples: 9999,
            alpha: 0.05,
            confidence: 0.95,
            max_failure_rate: 0.05,
        }
    }
}

/// A bad experiment file.
#[derive(Debug, Error)]
pub enum ExperimentConfigError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: field `{field}`: {message}")]
    Field {
        path: PathBuf,
        field: &'static str,
        message: String,
    },
}

impl ExperimentConfig {
    /// Reads and checks an experiment file; relative paths in it become relative to its folder.
    pub fn load(path: &Path) -> Result<Self, ExperimentConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentConfigError::Read {
            path: path.to_owned(),
            source,
        })?;
        let mut config = Self::parse(&text, path)?;
        let base = path.parent().unwrap_or(Path::new(""));
        let sc = &mut config.scenario;
        for p in [&mut sc.map, &mut sc.goals, &mut sc.agent]
            .into_iter()
            .flatten()
        {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        }
        if let Some(robot) = &mut config.evaluate.robot {
            robot.dir = base.to_owned();
        }
        Ok(config)
    }

    /// Parses and checks an experiment from text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ExperimentConfigError> {
        let config: ExperimentConfig =
            toml::from_str(text).map_err(|e| ExperimentConfigError::Parse {
                path: path.to_owned(),
                message: e.to_string(),
            })?;
        config.validate(path)?;
        Ok(config)
    }

    fn validate(&self, path: &Path) -> Result<(), ExperimentConfigError> {
        let err = |field: &'static str, message: String| ExperimentConfigError::Field {
            path: path.to_owned(),
            field,
            message,
        };
        if self.scenario.map.is_some() != self.scenario.goals.is_some() {
            return Err(err(
                "scenario.goals",
                "a map needs a goals file and a goals file needs a map".into(),
            ));
        }
        if self.scenario.tour.is_empty() && self.scenario.tour_length < 2 {
            return Err(err(
                "scenario.tour_length",
                "a tour needs at least 2 goals".into(),
            ));
        }
        if !self.scenario.tour.is_empty() && self.scenario.tour.len() < 2 {
            return Err(err("scenario.tour", "a tour needs at least 2 goals".into()));
        }
        if self.collect.examples < 10 {
            return Err(err(
                "collect.examples",
                "collect at least 10 examples".into(),
            ));
        }
        if self.collect.tasks_per_episode == 0 {
            return Err(err(
                "collect.tasks_per_episode",
                "must be at least 1".into(),
            ));
        }
        if self.evaluate.methods.is_empty() {
            return Err(err("evaluate.methods", "name at least one method".into()));
        }
        if self.evaluate.runs == 0 {
            return Err(err("evaluate.runs", "must be at least 1".into()));
        }
        if let Some(robot) = &self.evaluate.robot {
            if robot.command.first().is_none_or(|c| c.trim().is_empty()) {
                return Err(err(
                    "evaluate.robot.command",
                    "name the program to start, e.g. [\"python3\", \"../scripts/irsim/irsim_robot.py\"]"
                        .into(),
                ));
            }
            if !(robot.timeout.is_finite() && robot.timeout > 0.0) {
                return Err(err(
                    "evaluate.robot.timeout",
                    format!(
                        "must be a positive number of seconds, got {}",
                        robot.timeout
                    ),
                ));
            }
        }
        if self.online.refit_every == 0 {
            return Err(err("online.refit_every", "must be at least 1".into()));
        }
        if !(0.0..=1.0).contains(&self.online.explore) {
            return Err(err(
                "online.explore",
                format!("must be in [0, 1], got {}", self.online.explore),
            ));
        }
        if !(self.online.refit_cost.is_finite() && self.online.refit_cost >= 0.0) {
            return Err(err(
                "online.refit_cost",
                format!(
                    "must be a finite number of seconds ≥ 0, got {}",
                    self.online.refit_cost
                ),
            ));
        }
        for (field, f) in [
            ("learn.prune_fraction", self.learn.prune_fraction),
            ("learn.test_fraction", self.learn.test_fraction),
        ] {
            if !(0.0..0.9).contains(&f) {
                return Err(err(field, format!("must be in [0, 0.9), got {f}")));
            }
        }
        if !(self.stats.alpha > 0.0 && self.stats.alpha < 0.5) {
            return Err(err(
                "stats.alpha",
                format!("must be in (0, 0.5), got {}", self.stats.alpha),
            ));
        }
        if !(self.stats.confidence > 0.5 && self.stats.confidence < 1.0) {
            return Err(err(
                "stats.confidence",
                format!("must be in (0.5, 1), got {}", self.stats.confidence),
            ));
        }
        if !(0.0..=1.0).contains(&self.stats.max_failure_rate) {
            return Err(err(
                "stats.max_failure_rate",
                format!("must be in [0, 1], got {}", self.stats.max_failure_rate),
            ));
        }
        if self.stats.resamples == 0 {
            return Err(err("stats.resamples", "must be at least 1".into()));
        }
        self.model_params()
            .check()
            .map_err(|e| err("learn", e.to_string()))?;
        Ok(())
    }

    /// How many examples the collection gathers: the training examples plus the held-out
    /// share (see [`CollectSection::examples`]).
    pub fn collected_examples(&self) -> usize {
        let keep = 1.0 - self.learn.test_fraction;
        (self.collect.examples as f64 / keep).round() as usize
    }

    /// The model-tree hyper-parameters of the `[learn]` section.
    pub fn model_params(&self) -> ModelTreeParams {
        let l = &self.learn;
        ModelTree::params()
            .leaves(match l.leaves {
                Leaves::Single => LeafModel::SingleVariate,
                Leaves::Multi => LeafModel::MultiVariate,
            })
            .max_depth(l.max_depth)
            .min_leaf(l.min_leaf)
            .pruning(match l.pruning {
                PruningChoice::ReducedError => Pruning::ReducedError {
                    fraction: l.prune_fraction,
                },
                PruningChoice::M5 => Pruning::M5,
                PruningChoice::None => Pruning::None,
            })
            .smoothing(l.smoothing)
            .node_features(l.node_features)
            .min_split_share(l.min_split_share)
            .extrapolation(l.extrapolation)
    }

    /// The config as TOML (written beside every report).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialize: {e}\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_parse_and_round_trip() {
        let c = ExperimentConfig::parse("", Path::new("x.toml")).unwrap();
        assert_eq!(c.evaluate.methods.len(), 4);
        let back = ExperimentConfig::parse(&c.to_toml(), Path::new("x.toml")).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn errors_name_the_field() {
        let e = ExperimentConfig::parse("[evaluate]\nruns = 0\n", Path::new("e.toml")).unwrap_err();
        assert!(e.to_string().contains("evaluate.runs"), "{e}");
        let e = ExperimentConfig::parse("[evaluate]\nmethods = [\"fast\"]\n", Path::new("e.toml"))
            .unwrap_err();
        assert!(e.to_string().contains("fast"), "{e}");
        for bad in ["1.5", "-0.1", "nan"] {
            let e = ExperimentConfig::parse(
                &format!("[stats]\nmax_failure_rate = {bad}\n"),
                Path::new("e.toml"),
            )
            .unwrap_err();
            let e = e.to_string();
            assert!(
                e.contains("e.toml") && e.contains("stats.max_failure_rate"),
                "{e}"
            );
        }
        let c = ExperimentConfig::parse("[stats]\nmax_failure_rate = 1\n", Path::new("e.toml"));
        assert_eq!(c.unwrap().stats.max_failure_rate, 1.0);
        let e =
            ExperimentConfig::parse("[online]\nexplore = 2\n", Path::new("e.toml")).unwrap_err();
        assert!(e.to_string().contains("online.explore"), "{e}");
        let e = ExperimentConfig::parse("[online]\nexplore_by = \"luck\"\n", Path::new("e.toml"))
            .unwrap_err();
        assert!(e.to_string().contains("luck"), "{e}");
        let c = ExperimentConfig::parse(
            "[evaluate]\nmethods = [\"default\", \"proj:online\"]\n[online]\nexplore_by = \"thompson\"\nstart = \"collection\"\n",
            Path::new("e.toml"),
        )
        .unwrap();
        assert!(c.evaluate.methods[1].online && c.online.start == OnlineStart::Collection);
        let back = ExperimentConfig::parse(&c.to_toml(), Path::new("x.toml")).unwrap();
        assert_eq!(back, c);
        let e = ExperimentConfig::parse("colour = 1\n", Path::new("e.toml")).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = ExperimentConfig::parse("[collect.world.people]\ncrowd = 3\n", Path::new("e.toml"))
            .unwrap_err();
        assert!(e.to_string().contains("crowd"), "{e}");
    }

    #[test]
    fn an_empty_collect_world_is_the_simulators_own() {
        let c =
            ExperimentConfig::parse("[world.people]\ncount = 4\n", Path::new("x.toml")).unwrap();
        assert_eq!(c.collect.world, None);
        let c = ExperimentConfig::parse(
            "[world.people]\ncount = 4\n[collect.world]\n",
            Path::new("x.toml"),
        )
        .unwrap();
        assert_eq!(c.collect.world, Some(WorldFile::default()));
        assert_eq!(c.world.people.count, 4);
        let back = ExperimentConfig::parse(&c.to_toml(), Path::new("x.toml")).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn a_robot_process_runs_in_the_files_folder_and_bad_ones_name_the_field() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.toml");
        std::fs::write(
            &path,
            "[evaluate.robot]\ncommand = [\"python3\", \"../robot.py\"]\n",
        )
        .unwrap();
        let c = ExperimentConfig::load(&path).unwrap();
        let robot = c.evaluate.robot.as_ref().unwrap();
        assert_eq!(robot.command, ["python3", "../robot.py"]);
        assert_eq!(robot.timeout, 30.0);
        assert_eq!(robot.dir, dir.path());
        // Written beside the report and read back: the same experiment (the folder is the
        // loader's, not part of the file).
        let back = ExperimentConfig::parse(&c.to_toml(), &path).unwrap();
        assert_eq!(back.evaluate.robot.unwrap().command, robot.command);
        for (text, field) in [
            ("[evaluate.robot]\ncommand = []\n", "evaluate.robot.command"),
            (
                "[evaluate.robot]\ncommand = [\" \"]\n",
                "evaluate.robot.command",
            ),
            (
                "[evaluate.robot]\ncommand = [\"x\"]\ntimeout = 0\n",
                "evaluate.robot.timeout",
            ),
        ] {
            let e = ExperimentConfig::parse(text, Path::new("e.toml")).unwrap_err();
            assert!(e.to_string().contains(field), "{text}: {e}");
        }
        let e = ExperimentConfig::parse("[evaluate.robot]\ntimeout = 3\n", Path::new("e.toml"))
            .unwrap_err();
        assert!(e.to_string().contains("command"), "{e}");
    }
}
