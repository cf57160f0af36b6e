//! Running an experiment: collect → learn → evaluate every method → statistics.
//!
//! Seeds. Everything derives from the experiment's `seed` through separate streams:
//! data collection uses stream 1, the learning splits stream 2, evaluation run `r` stream
//! `1000 + r`, the statistics stream 3. Collection episodes derive their own seeds from the
//! collection seed, so no evaluation run ever replays a training episode. The halves of the held-out
//! episodes that calibrate and check the prediction intervals come from stream 4. All methods drive run
//! `r` with the same simulator seed (common random numbers), which is what makes the comparison
//! paired. The evaluation jobs run in parallel; their results are put back in (method, run)
//! order, so the report is the same byte for byte whatever the number of threads.
//!
//! Failed tasks. A failed task's time measures how long the robot took to give up, not how fast
//! the method drives, so the comparison (improvements, mean task times compared, Table 1) uses
//! only the (run, task) pairs that *every* method completed. Dropping each method's failures on
//! its own would break the pairing and favour a method that fails the hard tasks. When a method
//! fails more than `stats.max_failure_rate` of its tasks, or fewer than 2 pairs are left, the
//! comparison is withheld altogether ([`Comparison::withheld`]).

use super::checkpoint::{CheckpointError, NoStore, Shard, UnitStore};
use super::config::{ExperimentConfig, OnlineStart};
use super::method::Method;
use super::record::{RunLearning, RunRecord};
use crate::collect::{
    CollectOptions, Example, collect_with, dataset, derive_seed, is_example, task_labels,
};
use crate::mission::{MissionError, MissionOptions, MissionResult, localizer_seed, run_mission};
use crate::online::{LearnerHandle, OnlineConfig, OnlineLearner};
use crate::scenario::{Scenario, ScenarioError};
use crate::stats::{
    Better, Bootstrap, Interval, PairwiseTable, RandomizedConfig, StatsError, improvement_percent,
    pairwise_table,
};
use appeal_agent::{
    AgentConfig, ApproachRecord, CostModel, ExpansionPolicy, LearnedModel, PolicySpec,
    ProjectionMode, World,
};
use appeal_learn::{Calibration, LearnError, Metrics, ModelTree};
use appeal_sim::{SimConfig, WorldFile};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::Arc;
use thiserror::Error;

/// Why an experiment could not run.
#[derive(Debug, Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Scenario(#[from] Box<ScenarioError>),
    #[error(transparent)]
    Mission(#[from] Box<MissionError>),
    #[error("learning the cost model: {0}")]
    Learn(#[from] LearnError),
    #[error("the given cost model: {0}")]
    Model(#[from] appeal_agent::ModelError),
    #[error("building {method}: {source}")]
    Policy {
        method: PolicySpec,
        source: appeal_agent::PolicyError,
    },
    #[error("{method}: {source}")]
    Learner {
        method: Method,
        source: Box<crate::online::OnlineError>,
    },
    #[error("statistics: {0}")]
    Stats(#[from] StatsError),
    #[error("the tour names goal `{name}`, which the goals list does not have; it has: {known}")]
    UnknownGoal { name: String, known: String },
    #[error("the tour needs at least 2 goals and the scenario has {0}")]
    TooFewGoals(usize),
    #[error("data collection produced {0} examples; too few to learn from")]
    TooFewExamples(usize),
    #[error("checkpoint: {0}")]
    Checkpoint(#[from] CheckpointError),
    #[error(transparent)]
    Online(#[from] Box<crate::online::OnlineError>),
    #[error(
        "the experiment evaluates on a robot in another process (`evaluate.robot`) and nobody \
         said how to start it here: run it with `appeal experiment`"
    )]
    NoTourRobot,
}

/// The robot of the evaluation tours when it is not the in-process simulator
/// (`evaluate.robot`): another process behind a wire, which this crate does not speak. The
/// experiment sets up the execution layer as for the simulator; the robot drives one tour.
pub trait TourRobot: Send + Sync {
    /// Drives `sequence` with `exec` on a fresh robot standing at `start` (the execution layer
    /// was told so); `seed` seeds the robot's own noise.
    fn drive(
        &self,
        scenario: &Scenario,
        sequence: &[usize],
        exec: appeal_agent::Executive,
        start: appeal_core::Pose2,
        seed: u64,
        options: &MissionOptions,
    ) -> Result<MissionResult, MissionError>;
}

impl std::fmt::Debug for dyn TourRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("TourRobot")
    }
}

impl From<ScenarioError> for ExperimentError {
    fn from(e: ScenarioError) -> Self {
        ExperimentError::Scenario(Box::new(e))
    }
}

impl From<MissionError> for ExperimentError {
    fn from(e: MissionError) -> Self {
        ExperimentError::Mission(Box::new(e))
    }
}

/// What the command line may change in an experiment file.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub seed: Option<u64>,
    /// Use this model instead of collecting and learning (e.g. trained on another map).
    pub model: Option<(ModelTree, String)>,
    /// How to drive a tour on `evaluate.robot` (required when the file has one).
    pub robot: Option<Arc<dyn TourRobot>>,
}

/// The stages, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Collect,
    Learn,
    Evaluate,
    Statistics,
}

/// Progress of a long experiment.
pub trait Progress: Sync {
    /// A stage starts with `total` units of work.
    fn stage(&self, stage: Stage, total: u64);
    /// `done` units of the current stage are finished (monotone).
    fn set(&self, done: u64);
}

/// No progress output.
pub struct Silent;

impl Progress for Silent {
    fn stage(&self, _: Stage, _: u64) {}
    fn set(&self, _: u64) {}
}

/// The learned cost model and how good it is.
pub struct LearnedCost {
    pub tree: ModelTree,
    /// Where it came from: "learned from N examples" or the file given.
    pub origin: String,
    /// Accuracy on the held-out episodes' examples (none when the model was given).
    pub test: Option<Metrics>,
    /// Accuracy of a tree fitted the same way on a split by row, on as many held-out rows:
    /// optimistic, since rows of one episode are then on both sides (for comparison only).
    pub test_rows: Option<Metrics>,
    pub train: Option<Metrics>,
    /// Coverage of the model's intervals on the half of the held-out episodes they were not
    /// calibrated on (none when the model was given).
    pub calibration: Option<Calibration>,
}

/// One evaluation run of one method.
pub struct EvalRun {
    pub method: Method,
    pub run: usize,
    pub seed: u64,
    pub result: RunRecord,
}

/// The summary of one method.
pub struct MethodSummary {
    pub method: Method,
    /// Per-run tour times, s (failed tasks included).
    pub run_totals: Vec<f64>,
    pub mean_total: f64,
    pub sd_total: f64,
    /// Mean task time over all its tasks, failed ones included, s: a raw figure, not the
    /// comparison.
    pub mean_task: f64,
    /// Mean task time over the compared tasks (those every method completed), s; none when the
    /// comparison is withheld.
    pub mean_task_compared: Option<f64>,
    /// Improvement over the first method (DEFAULT) on the compared tasks, %, with its interval;
    /// none when the comparison is withheld.
    pub improvement: Option<Interval>,
    /// Tasks it was given (runs × tasks of the tour).
    pub tasks: usize,
    /// Tasks that did not end in `done` (a task a mission never reported counts as `hung`).
    pub failures: usize,
    /// The failed tasks by reason (the keys of `appeal stress`: `timeout`, `blocked`, …).
    pub failures_by_reason: BTreeMap<String, usize>,
    pub recoveries: usize,
    pub approaches: usize,
    /// A projecting method's counts over its runs (searches, nodes, background answers used,
    /// swaps).
    pub projection: Option<crate::experiment::record::ProjectionCounts>,
}

/// Everything an experiment produced.
pub struct ExperimentResult {
    pub config: ExperimentConfig,
    pub scenario: Scenario,
    /// The tour as goal indices (the robot returns to the first).
    pub tour: Vec<usize>,
    pub examples: Vec<ApproachRecord>,
    /// The episode of each example (as [`crate::collect::Collection::episodes_of`]).
    pub episodes_of: Vec<u64>,
    pub model: LearnedCost,
    /// Evaluation runs in (method, run) order.
    pub runs: Vec<EvalRun>,
    pub summaries: Vec<MethodSummary>,
    /// Which tasks were compared, and whether the comparison was withheld.
    pub comparison: Comparison,
    /// The paper's Table 1: pairwise significance probabilities over the compared tasks' times;
    /// none when the comparison is withheld.
    pub table: Option<PairwiseTable>,
}

/// Which tasks the methods are compared on.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Tasks per method (runs × tasks of the tour).
    pub tasks: usize,
    /// The (run, task) pairs every method completed, in (run, task) order.
    pub compared: Vec<(usize, usize)>,
    /// Why there is no comparison (e.g. `PROJ failed 78 of 100 tasks (…), above …`), if so.
    pub withheld: Option<String>,
}

impl Comparison {
    /// Tasks left out because some method failed them.
    pub fn excluded(&self) -> usize {
        self.tasks - self.compared.len()
    }

    /// One sentence: how many tasks were compared, or why nothing was.
    pub fn describe(&self) -> String {
        match &self.withheld {
            Some(why) => format!("Comparison withheld: {why}."),
            None if self.excluded() == 0 => format!(
                "Compared on all {} tasks: every method completed every task.",
                self.tasks
            ),
            None => format!(
                "Compared on {} of {} tasks: {} excluded because some method failed them.",
                self.compared.len(),
                self.tasks,
                self.excluded()
            ),
        }
    }
}

/// The failed tasks by reason, most frequent first: `blocked 38, timeout 30`.
pub fn reasons_text(by_reason: &BTreeMap<String, usize>) -> String {
    let mut v: Vec<(&String, &usize)> = by_reason.iter().collect();
    v.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    v.iter()
        .map(|(k, n)| format!("{k} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A share as a percentage without trailing zeros: 0.05 → `5 %`, 0.125 → `12.5 %`.
pub fn percent_text(share: f64) -> String {
    let s = format!("{:.2}", 100.0 * share);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s} %")
}

/// Sets up the scenario an experiment drives in.
pub fn experiment_scenario(config: &ExperimentConfig) -> Result<Scenario, ExperimentError> {
    scenario_in(config, &config.world)
}

/// The experiment's map and goals in `world`.
fn scenario_in(config: &ExperimentConfig, world: &WorldFile) -> Result<Scenario, ExperimentError> {
    let mut sim = SimConfig::default();
    world.apply_to(&mut sim);
    let agent = match &config.scenario.agent {
        Some(path) => crate::scenario::load_agent_config(path)?,
        None => AgentConfig::default(),
    };
    let scenario = match (&config.scenario.map, &config.scenario.goals) {
        (Some(map), Some(goals)) => Scenario::from_files(map, goals, sim, agent)?,
        _ => Scenario::generated(config.scenario.office_seed, sim, agent)?,
    };
    Ok(scenario)
}

/// The tour's goal indices.
pub fn tour(config: &ExperimentConfig, scenario: &Scenario) -> Result<Vec<usize>, ExperimentError> {
    let goals = &scenario.goals;
    let tour: Vec<usize> = if config.scenario.tour.is_empty() {
        (0..config.scenario.tour_length.min(goals.len())).collect()
    } else {
        config
            .scenario
            .tour
            .iter()
            .map(|name| {
                goals.iter().position(|g| &g.name == name).ok_or_else(|| {
                    ExperimentError::UnknownGoal {
                        name: name.clone(),
                        known: goals
                            .iter()
                            .map(|g| g.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", "),
                    }
                })
            })
            .collect::<Result<_, _>>()?
    };
    if tour.len() < 2 {
        return Err(ExperimentError::TooFewGoals(tour.len()));
    }
    Ok(tour)
}

/// Runs an experiment.
pub fn run_experiment(
    config: ExperimentConfig,
    overrides: Overrides,
    progress: &dyn Progress,
) -> Result<ExperimentResult, ExperimentError> {
    let result = run_experiment_in(config, overrides, progress, &NoStore, None)?;
    Ok(result.expect("an experiment without a shard has every run"))
}

/// Runs an experiment with its finished units kept in (and taken from) `store`. With a `shard`
/// only that shard's evaluation runs are driven (collection and learning are whole: see
/// [`checkpoint`](super::checkpoint)) and there is no result: the merge of the shards makes it.
pub fn run_experiment_in(
    mut config: ExperimentConfig,
    overrides: Overrides,
    progress: &dyn Progress,
    store: &dyn UnitStore,
    shard: Option<Shard>,
) -> Result<Option<ExperimentResult>, ExperimentError> {
    if let Some(seed) = overrides.seed {
        config.seed = seed;
    }
    let scenario = experiment_scenario(&config)?;
    let tour = tour(&config, &scenario)?;
    let tour_robot = match (&config.evaluate.robot, overrides.robot) {
        (None, _) => None,
        (Some(_), Some(r)) => Some(r),
        (Some(_), None) => return Err(ExperimentError::NoTourRobot),
    };
    let mut closed = tour.clone();
    closed.push(tour[0]);
    scenario.check_sequence(&closed)?;

    // 1. Training data and 2. the cost model.
    let (examples, episodes_of, model) = match overrides.model {
        Some((tree, origin)) => (
            Vec::new(),
            Vec::new(),
            LearnedCost {
                tree,
                origin,
                test: None,
                test_rows: None,
                train: None,
                calibration: None,
            },
        ),
        None => {
            let opts = CollectOptions {
                examples: config.collected_examples(),
                seed: derive_seed(config.seed, 1),
                tasks_per_episode: config.collect.tasks_per_episode,
                goals: tour.clone(),
                ..CollectOptions::default()
            };
            // In the simulator, when the experiment says so (the paper's Experiment 1).
            let simulator = match &config.collect.world {
                Some(world) => Some(scenario_in(&config, world)?),
                None => None,
            };
            progress.stage(Stage::Collect, opts.examples as u64);
            let collection = collect_with(
                simulator.as_ref().unwrap_or(&scenario),
                &opts,
                |n| progress.set(n as u64),
                |e| store.episode(e).map_err(ExperimentError::from),
                |e, out| store.save_episode(e, out).map_err(ExperimentError::from),
            )?;
            if collection.examples.len() < 10 {
                return Err(ExperimentError::TooFewExamples(collection.examples.len()));
            }
            progress.stage(Stage::Learn, 1);
            let model = learn(&config, &collection.examples, &collection.episodes_of)?;
            progress.set(1);
            (collection.examples, collection.episodes_of, model)
        }
    };
    store.model(&model.tree.to_json())?;
    let cost: Arc<dyn CostModel> =
        Arc::new(LearnedModel::from_tree(model.tree.clone(), &model.origin)?);

    // 3. Evaluation: every method drives the closed tour `runs` times (a shard: its share).
    let online_start = online_start(&config, &examples, &episodes_of);
    let jobs: Vec<(usize, usize)> = (0..config.evaluate.methods.len())
        .flat_map(|m| (0..config.evaluate.runs).map(move |r| (m, r)))
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|s| s.owns(*i)))
        .map(|(_, job)| job)
        .collect();
    let default_index = scenario.world.config().default_index();
    progress.stage(Stage::Evaluate, jobs.len() as u64);
    let done = std::sync::atomic::AtomicU64::new(0);
    let options = MissionOptions {
        expansions: true,
        ..MissionOptions::default()
    };
    let runs: Vec<Result<EvalRun, ExperimentError>> = jobs
        .par_iter()
        .map(|&(m, r)| {
            let method = config.evaluate.methods[m];
            let seed = derive_seed(config.seed, 1000 + r as u64);
            let done_unit = |result| {
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress.set(n);
                Ok(EvalRun {
                    method,
                    run: r,
                    seed,
                    result,
                })
            };
            if let Some(kept) = store.run(m, r)? {
                return done_unit(kept);
            }
            let (policy, learner) =
                evaluation_policy(&config, &scenario.world, method, seed, &cost, &online_start)?;
            let result = match &tour_robot {
                None => run_mission(&scenario, &closed, policy, seed, &options, |_| {})?,
                Some(robot) => {
                    let start = scenario.start_pose(closed[0], closed[1]);
                    let exec = scenario.executive(start, policy, localizer_seed(seed))?;
                    robot.drive(&scenario, &closed, exec, start, seed, &options)?
                }
            };
            let mut record = RunRecord::of(&result, default_index);
            record.learning = learner.map(|l| {
                let before = online_start.len();
                RunLearning::of(&l.lock(), before, &result.reports)
            });
            store.save_run(m, r, &record)?;
            done_unit(record)
        })
        .collect();
    let runs: Vec<EvalRun> = runs.into_iter().collect::<Result<_, _>>()?;
    if shard.is_some() {
        return Ok(None);
    }

    // 4. Statistics.
    progress.stage(Stage::Statistics, 1);
    let (summaries, comparison, table) = statistics(&config, &runs, tour.len())?;
    progress.set(1);
    Ok(Some(ExperimentResult {
        config,
        scenario,
        tour,
        examples,
        episodes_of,
        model,
        runs,
        summaries,
        comparison,
        table,
    }))
}

/// The examples a learning method's robot starts from (`[online] start`): none, or the training
/// examples of the collection.
pub fn online_start(
    config: &ExperimentConfig,
    examples: &[ApproachRecord],
    episodes_of: &[u64],
) -> Vec<Example> {
    if config.online.start == OnlineStart::Empty
        || !config.evaluate.methods.iter().any(|m| m.online)
    {
        return Vec::new();
    }
    examples
        .iter()
        .zip(episodes_of)
        .filter(|(r, _)| is_example(r))
        .map(|(r, &e)| Example::of(r, e))
        .collect()
}

/// The expansion policy of `method` in the evaluation run with `seed` (for the experiment, and
/// to drive a run again): the policy with the experiment's model `cost`, or, learning online, a
/// learner started from `start` ([`online_start`]), whose handle comes with it.
pub fn evaluation_policy(
    config: &ExperimentConfig,
    world: &Arc<World>,
    method: Method,
    seed: u64,
    cost: &Arc<dyn CostModel>,
    start: &[Example],
) -> Result<(Box<dyn ExpansionPolicy>, Option<LearnerHandle>), ExperimentError> {
    if method.online {
        let learner = OnlineLearner::new(
            method.policy,
            world,
            online_config(config, seed),
            start.to_vec(),
            0,
        )
        .map_err(|source| ExperimentError::Learner {
            method,
            source: Box::new(source),
        })?;
        let handle = learner.into_handle();
        return Ok((Box::new(handle.clone()), Some(handle)));
    }
    let policy = method
        .policy
        .build(
            world,
            derive_seed(seed, 7),
            Some(Arc::clone(cost)),
            ProjectionMode::Synchronous,
        )
        .map_err(|source| ExperimentError::Policy {
            method: method.policy,
            source,
        })?;
    Ok((policy, None))
}

/// The online learner of a learning method's run with `seed`: the `[online]` settings, its own
/// exploration stream, the `[learn]` parameters.
fn online_config(config: &ExperimentConfig, seed: u64) -> OnlineConfig {
    let o = &config.online;
    OnlineConfig {
        refit_every: o.refit_every,
        explore: o.explore,
        explore_by: o.explore_by,
        seconds_per_example: o.refit_cost,
        seed: derive_seed(seed, 8),
        params: config.model_params().seed(derive_seed(seed, 9)),
    }
}

/// Learns the cost model from the examples, holding out whole episodes (`episodes_of`, one per
/// example) as the test set; a second tree fitted on a split by row gives the optimistic
/// figure that split would report, for comparison. The held-out episodes also calibrate the
/// model's prediction intervals: half of them (by episode) give the split-conformal quantiles,
/// per ApproachPoint and per task, the other half checks their coverage. The tree's point
/// predictions are the same with or without them.
pub fn learn(
    config: &ExperimentConfig,
    examples: &[ApproachRecord],
    episodes_of: &[u64],
) -> Result<LearnedCost, ExperimentError> {
    let data = dataset(examples)?;
    let split_seed = derive_seed(config.seed, 2);
    let groups: Vec<f64> = episodes_of.iter().map(|&e| e as f64).collect();
    let (train_idx, test_idx) =
        data.split_group_indices(&groups, split_seed, config.learn.test_fraction)?;
    let (train_set, test_set) = (data.subset(&train_idx), data.subset(&test_idx));
    let params = config.model_params().seed(split_seed);
    let mut tree = params.fit(&train_set)?.with_target_unit(Some("s".into()));
    let train = tree.evaluate(&train_set, "training examples")?;
    let (test, test_rows, calibration) = if test_set.is_empty() {
        (None, None, None)
    } else {
        let rows = data.split(split_seed, 0.0, test_set.len() as f64 / data.len() as f64)?;
        let by_row = params.fit(&rows.train)?;
        let tasks = task_labels(examples, episodes_of);
        let pick = |v: &[f64]| test_idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        // One held-out episode cannot be split into a calibration and a check half: then the
        // model claims no intervals rather than calibrating and checking on the same episode.
        let calibration = match appeal_learn::calibrate_held_out(
            &tree,
            &test_set,
            &pick(&groups),
            Some(&pick(&tasks)),
            derive_seed(config.seed, 4),
            "held-out episodes",
        ) {
            Ok((intervals, calibration)) => {
                tree = tree.with_intervals(Some(intervals));
                Some(calibration)
            }
            Err(LearnError::TooFewRows { .. }) => None,
            Err(e) => return Err(e.into()),
        };
        (
            Some(tree.evaluate(&test_set, "held-out episodes")?),
            Some(by_row.evaluate(&rows.test, "held-out rows")?),
            calibration,
        )
    };
    Ok(LearnedCost {
        tree,
        origin: format!("learned from {} examples", train_set.len()),
        test,
        test_rows,
        train: Some(train),
        calibration,
    })
}

/// Per-task times of a method in (run, task) order, failed tasks with the time they took to give
/// up: the raw figures, not what the methods are compared on (see [`compare`]).
pub fn task_times(runs: &[EvalRun], method: Method) -> Vec<f64> {
    runs.iter()
        .filter(|r| r.method == method)
        .flat_map(|r| r.result.reports.iter().map(|t| t.seconds))
        .collect()
}

/// What became of each task of one method: `outcomes[run][task]` is `None` when the task was
/// completed, else why not (the keys of `appeal stress`). A task the mission never reported (it
/// ended first) counts as [`HUNG`](crate::stress::HUNG).
pub fn task_outcomes(
    runs: &[EvalRun],
    method: Method,
    n_runs: usize,
    n_tasks: usize,
) -> Vec<Vec<Option<String>>> {
    (0..n_runs)
        .map(|r| {
            let reports = runs
                .iter()
                .find(|e| e.method == method && e.run == r)
                .map_or(&[][..], |e| &e.result.reports[..]);
            (0..n_tasks)
                .map(|t| match reports.get(t) {
                    Some(report) => crate::stress::reason(&report.outcome).map(|(why, _)| why),
                    None => Some(crate::stress::HUNG.to_owned()),
                })
                .collect()
        })
        .collect()
}

/// A method's failed tasks by reason.
pub fn failures_by_reason(outcomes: &[Vec<Option<String>>]) -> BTreeMap<String, usize> {
    let mut by = BTreeMap::new();
    for why in outcomes.iter().flatten().flatten() {
        *by.entry(why.clone()).or_insert(0) += 1;
    }
    by
}

/// Decides what the methods are compared on: `methods` are (name, [`task_outcomes`]), all of the
/// same shape. The compared tasks are the (run, task) pairs every method completed; the
/// comparison is withheld when some method failed more than `max_failure_rate` of its tasks, or
/// when fewer than 2 pairs are left (no paired test or interval can be made on fewer).
pub fn compare(
    methods: &[(String, Vec<Vec<Option<String>>>)],
    max_failure_rate: f64,
) -> Comparison {
    let shape: Vec<usize> = methods
        .first()
        .map(|(_, o)| o.iter().map(Vec::len).collect())
        .unwrap_or_default();
    let tasks = shape.iter().sum();
    let compared: Vec<(usize, usize)> = shape
        .iter()
        .enumerate()
        .flat_map(|(r, &n)| (0..n).map(move |t| (r, t)))
        .filter(|&(r, t)| {
            methods.iter().all(|(_, o)| {
                o.get(r)
                    .and_then(|run| run.get(t))
                    .is_some_and(Option::is_none)
            })
        })
        .collect();
    let over: Vec<String> = methods
        .iter()
        .filter_map(|(name, o)| {
            let by = failures_by_reason(o);
            let failed: usize = by.values().sum();
            (tasks > 0 && failed as f64 / tasks as f64 > max_failure_rate).then(|| {
                format!(
                    "{name} failed {failed} of {tasks} tasks ({})",
                    reasons_text(&by)
                )
            })
        })
        .collect();
    let withheld = if !over.is_empty() {
        Some(format!(
            "{}, above the experiment's max_failure_rate {}",
            over.join(" and "),
            percent_text(max_failure_rate)
        ))
    } else if compared.len() < 2 {
        Some(format!(
            "only {} of {tasks} tasks were completed by every method, and a paired comparison \
             needs at least 2",
            compared.len()
        ))
    } else {
        None
    };
    Comparison {
        tasks,
        compared,
        withheld,
    }
}

/// A method's task times on the compared (run, task) pairs, in their order.
fn compared_times(runs: &[EvalRun], method: Method, pairs: &[(usize, usize)]) -> Vec<f64> {
    pairs
        .iter()
        .filter_map(|&(r, t)| {
            runs.iter()
                .find(|e| e.method == method && e.run == r)
                .and_then(|e| e.result.reports.get(t))
                .map(|report| report.seconds)
        })
        .collect()
}

type Statistics = (Vec<MethodSummary>, Comparison, Option<PairwiseTable>);

fn statistics(
    config: &ExperimentConfig,
    runs: &[EvalRun],
    n_tasks: usize,
) -> Result<Statistics, ExperimentError> {
    let methods = &config.evaluate.methods;
    let outcomes: Vec<(String, Vec<Vec<Option<String>>>)> = methods
        .iter()
        .map(|&m| {
            let o = task_outcomes(runs, m, config.evaluate.runs, n_tasks);
            (m.to_string(), o)
        })
        .collect();
    let comparison = compare(&outcomes, config.stats.max_failure_rate);
    // Only the compared tasks' times, and only when the comparison is made at all.
    let per_task: Option<Vec<(String, Vec<f64>)>> = comparison.withheld.is_none().then(|| {
        methods
            .iter()
            .map(|&m| (m.to_string(), compared_times(runs, m, &comparison.compared)))
            .collect()
    });
    let stats_seed = derive_seed(config.seed, 3);
    let rc = RandomizedConfig {
        resamples: config.stats.resamples,
        seed: stats_seed,
        ..RandomizedConfig::default()
    };
    let table = per_task
        .as_ref()
        .map(|t| pairwise_table(t, Better::Lower, &rc))
        .transpose()?;
    let summaries = methods
        .iter()
        .enumerate()
        .map(|(i, &method)| {
            let mine: Vec<&EvalRun> = runs.iter().filter(|r| r.method == method).collect();
            let totals: Vec<f64> = mine.iter().map(|r| r.result.total_seconds()).collect();
            let compared = per_task.as_ref().map(|t| &t[i].1);
            let improvement = match (&per_task, compared) {
                (Some(t), Some(times)) if i > 0 => Some(improvement_percent(
                    &t[0].1,
                    times,
                    config.stats.confidence,
                    &Bootstrap {
                        resamples: config.stats.resamples,
                        seed: stats_seed,
                    },
                )?),
                _ => None,
            };
            let failures_by_reason = failures_by_reason(&outcomes[i].1);
            Ok(MethodSummary {
                method,
                mean_total: crate::stats::mean(&totals),
                sd_total: if totals.len() > 1 {
                    crate::stats::sd(&totals)
                } else {
                    0.0
                },
                mean_task: crate::stats::mean(&task_times(runs, method)),
                mean_task_compared: compared.map(|t| crate::stats::mean(t)),
                run_totals: totals,
                improvement,
                tasks: comparison.tasks,
                failures: failures_by_reason.values().sum(),
                failures_by_reason,
                recoveries: mine
                    .iter()
                    .flat_map(|r| &r.result.reports)
                    .map(|t| t.recoveries)
                    .sum(),
                approaches: mine.iter().map(|r| r.result.approaches).sum(),
                projection: mine
                    .iter()
                    .filter_map(|r| r.result.projection)
                    .reduce(|a, b| a.plus(b)),
            })
        })
        .collect::<Result<Vec<_>, StatsError>>()?;
    Ok((summaries, comparison, table))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A method's outcomes from rows like "..t.": `.` done, `t` timeout, `b` blocked, `c` collision.
    fn method(name: &str, runs: &[&str]) -> (String, Vec<Vec<Option<String>>>) {
        let outcomes = runs
            .iter()
            .map(|row| {
                row.chars()
                    .map(|c| match c {
                        '.' => None,
                        't' => Some("timeout".to_owned()),
                        'b' => Some("blocked".to_owned()),
                        _ => Some("collision".to_owned()),
                    })
                    .collect()
            })
            .collect();
        (name.to_owned(), outcomes)
    }

    #[test]
    fn only_tasks_every_method_completed_are_compared() {
        let methods = [
            method("DEFAULT", &[".....", "....."]),
            method("CODED", &["..t..", "....."]),
            method("PROJ", &[".....", "b...c"]),
        ];
        let c = compare(&methods, 0.5);
        assert_eq!(c.withheld, None);
        assert_eq!(c.tasks, 10);
        // (0, 2) failed by CODED, (1, 0) and (1, 4) by PROJ: gone for every method.
        assert_eq!(
            c.compared,
            [(0, 0), (0, 1), (0, 3), (0, 4), (1, 1), (1, 2), (1, 3)]
        );
        assert_eq!(c.excluded(), 3);
        assert_eq!(
            c.describe(),
            "Compared on 7 of 10 tasks: 3 excluded because some method failed them."
        );
        let by = failures_by_reason(&methods[2].1);
        assert_eq!(reasons_text(&by), "blocked 1, collision 1");
    }

    #[test]
    fn too_many_failures_withhold_the_comparison() {
        let methods = [
            method("DEFAULT", &["....", "...."]),
            method("PROJ", &["tt.b", "t..."]),
        ];
        // PROJ failed 4 of 8: 50 % > 5 %, although 4 pairs are left.
        let c = compare(&methods, 0.05);
        assert_eq!(c.compared, [(0, 2), (1, 1), (1, 2), (1, 3)]);
        assert_eq!(
            c.withheld.as_deref(),
            Some(
                "PROJ failed 4 of 8 tasks (timeout 3, blocked 1), above the experiment's \
                 max_failure_rate 5 %"
            )
        );
        assert!(c.describe().starts_with("Comparison withheld: PROJ failed"));
        // Exactly at the rate is allowed, just above it is not.
        assert_eq!(compare(&methods, 0.5).withheld, None);
        assert!(compare(&methods, 0.45).withheld.is_some());
    }

    #[test]
    fn all_failed_is_withheld_even_when_every_rate_is_allowed() {
        let methods = [
            method("DEFAULT", &["c.", "cc"]),
            method("PROJ", &[".c", "cc"]),
        ];
        let c = compare(&methods, 1.0);
        assert!(c.compared.is_empty());
        assert_eq!(c.excluded(), 4);
        let why = c.withheld.unwrap();
        assert!(why.starts_with("only 0 of 4 tasks"), "{why}");
        // One pair is not enough either.
        let methods = [
            method("DEFAULT", &["c.", "cc"]),
            method("PROJ", &["c.", "cc"]),
        ];
        assert!(
            compare(&methods, 1.0)
                .withheld
                .unwrap()
                .starts_with("only 1 of 4")
        );
    }

    #[test]
    fn a_task_never_reported_is_hung() {
        // No evaluation run at all for the method: every task is missing.
        let o = task_outcomes(&[], Method::fixed(PolicySpec::Default), 2, 3);
        assert_eq!(o.len(), 2);
        assert!(o.iter().flatten().all(|w| w.as_deref() == Some("hung")));
        assert_eq!(failures_by_reason(&o)["hung"], 6);
    }

    #[test]
    fn percentages_read_plainly() {
        assert_eq!(percent_text(0.05), "5 %");
        assert_eq!(percent_text(0.125), "12.5 %");
        assert_eq!(percent_text(0.0), "0 %");
        assert_eq!(percent_text(1.0), "100 %");
    }
}
