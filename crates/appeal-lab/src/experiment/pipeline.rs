//! Running an experiment: collect → learn → evaluate every method → statistics.
//!
//! Seeds. Everything derives from the experiment's `seed` through separate streams:
//! data collection uses stream 1, the learning splits stream 2, evaluation run `r` stream
//! `1000 + r`, the statistics stream 3. Collection episodes derive their own seeds from the
//! collection seed, so no evaluation run ever replays a training episode. All methods drive run
//! `r` with the same simulator seed (common random numbers), which is what makes the comparison
//! paired. The evaluation jobs run in parallel; their results are put back in (method, run)
//! order, so the report is the same byte for byte whatever the number of threads.

use super::config::ExperimentConfig;
use crate::collect::{CollectOptions, collect, dataset, derive_seed};
use crate::mission::{MissionError, MissionOptions, MissionResult, run_mission};
use crate::scenario::{Scenario, ScenarioError};
use crate::stats::{
    Better, Bootstrap, Interval, PairwiseTable, RandomizedConfig, StatsError, improvement_percent,
    pairwise_table,
};
use appeal_agent::{
    AgentConfig, ApproachRecord, CostModel, LearnedModel, PolicySpec, ProjectionMode, TaskOutcome,
};
use appeal_learn::{LearnError, Metrics, ModelTree};
use appeal_sim::{SimConfig, WorldFile};
use rayon::prelude::*;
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
    #[error("statistics: {0}")]
    Stats(#[from] StatsError),
    #[error("the tour names goal `{name}`, which the goals list does not have; it has: {known}")]
    UnknownGoal { name: String, known: String },
    #[error("the tour needs at least 2 goals and the scenario has {0}")]
    TooFewGoals(usize),
    #[error("data collection produced {0} examples; too few to learn from")]
    TooFewExamples(usize),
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
    /// Accuracy on the held-out examples (none when the model was given).
    pub test: Option<Metrics>,
    pub train: Option<Metrics>,
}

/// One evaluation run of one method.
pub struct EvalRun {
    pub method: PolicySpec,
    pub run: usize,
    pub seed: u64,
    pub result: MissionResult,
}

/// The summary of one method.
pub struct MethodSummary {
    pub method: PolicySpec,
    /// Per-run tour times, s.
    pub run_totals: Vec<f64>,
    pub mean_total: f64,
    pub sd_total: f64,
    /// Mean task time, s.
    pub mean_task: f64,
    /// Improvement over the first method (DEFAULT), %, with its interval.
    pub improvement: Option<Interval>,
    pub failures: usize,
    pub recoveries: usize,
    pub approaches: usize,
}

/// Everything an experiment produced.
pub struct ExperimentResult {
    pub config: ExperimentConfig,
    pub scenario: Scenario,
    /// The tour as goal indices (the robot returns to the first).
    pub tour: Vec<usize>,
    pub examples: Vec<ApproachRecord>,
    pub model: LearnedCost,
    /// Evaluation runs in (method, run) order.
    pub runs: Vec<EvalRun>,
    pub summaries: Vec<MethodSummary>,
    /// The paper's Table 1: pairwise significance probabilities over per-task times.
    pub table: PairwiseTable,
}

/// Sets up the scenario an experiment drives in.
pub fn experiment_scenario(config: &ExperimentConfig) -> Result<Scenario, ExperimentError> {
    scenario_in(config, &config.world)
}

/// The experiment's map and goals in `world`.
fn scenario_in(config: &ExperimentConfig, world: &WorldFile) -> Result<Scenario, ExperimentError> {
    let mut sim = SimConfig::default();
    world.apply_to(&mut sim);
    let agent = AgentConfig::default();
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
    mut config: ExperimentConfig,
    overrides: Overrides,
    progress: &dyn Progress,
) -> Result<ExperimentResult, ExperimentError> {
    if let Some(seed) = overrides.seed {
        config.seed = seed;
    }
    let scenario = experiment_scenario(&config)?;
    let tour = tour(&config, &scenario)?;
    let mut closed = tour.clone();
    closed.push(tour[0]);
    scenario.check_sequence(&closed)?;

    // 1. Training data and 2. the cost model.
    let (examples, model) = match overrides.model {
        Some((tree, origin)) => (
            Vec::new(),
            LearnedCost {
                tree,
                origin,
                test: None,
                train: None,
            },
        ),
        None => {
            let opts = CollectOptions {
                examples: config.collect.examples,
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
            let collection = collect(simulator.as_ref().unwrap_or(&scenario), &opts, |n| {
                progress.set(n as u64)
            })?;
            if collection.examples.len() < 10 {
                return Err(ExperimentError::TooFewExamples(collection.examples.len()));
            }
            progress.stage(Stage::Learn, 1);
            let model = learn(&config, &collection.examples)?;
            progress.set(1);
            (collection.examples, model)
        }
    };
    let cost: Arc<dyn CostModel> =
        Arc::new(LearnedModel::from_tree(model.tree.clone(), &model.origin)?);

    // 3. Evaluation: every method drives the closed tour `runs` times.
    let jobs: Vec<(usize, usize)> = (0..config.evaluate.methods.len())
        .flat_map(|m| (0..config.evaluate.runs).map(move |r| (m, r)))
        .collect();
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
            let policy = method
                .build(
                    &scenario.world,
                    derive_seed(seed, 7),
                    Some(Arc::clone(&cost)),
                    ProjectionMode::Synchronous,
                )
                .map_err(|source| ExperimentError::Policy { method, source })?;
            let result = run_mission(&scenario, &closed, policy, seed, &options, |_| {})?;
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress.set(n);
            Ok(EvalRun {
                method,
                run: r,
                seed,
                result,
            })
        })
        .collect();
    let runs: Vec<EvalRun> = runs.into_iter().collect::<Result<_, _>>()?;

    // 4. Statistics.
    progress.stage(Stage::Statistics, 1);
    let (summaries, table) = statistics(&config, &runs)?;
    progress.set(1);
    Ok(ExperimentResult {
        config,
        scenario,
        tour,
        examples,
        model,
        runs,
        summaries,
        table,
    })
}

/// Learns the cost model from the examples, holding out a test set.
pub fn learn(
    config: &ExperimentConfig,
    examples: &[ApproachRecord],
) -> Result<LearnedCost, ExperimentError> {
    let data = dataset(examples)?;
    let split_seed = derive_seed(config.seed, 2);
    let split = data.split(split_seed, 0.0, config.learn.test_fraction)?;
    let tree = config
        .model_params()
        .seed(split_seed)
        .fit(&split.train)?
        .with_target_unit(Some("s".into()));
    let train = tree.evaluate(&split.train, "training examples")?;
    let test = if split.test.is_empty() {
        None
    } else {
        Some(tree.evaluate(&split.test, "held-out examples")?)
    };
    Ok(LearnedCost {
        tree,
        origin: format!("learned from {} examples", split.train.len()),
        test,
        train: Some(train),
    })
}

/// Per-task times of a method in (run, task) order; failed tasks count with the time they took.
pub fn task_times(runs: &[EvalRun], method: PolicySpec) -> Vec<f64> {
    runs.iter()
        .filter(|r| r.method == method)
        .flat_map(|r| r.result.reports.iter().map(|t| t.seconds))
        .collect()
}

fn statistics(
    config: &ExperimentConfig,
    runs: &[EvalRun],
) -> Result<(Vec<MethodSummary>, PairwiseTable), ExperimentError> {
    let methods = &config.evaluate.methods;
    let per_task: Vec<(String, Vec<f64>)> = methods
        .iter()
        .map(|&m| (m.to_string(), task_times(runs, m)))
        .collect();
    let stats_seed = derive_seed(config.seed, 3);
    let rc = RandomizedConfig {
        resamples: config.stats.resamples,
        seed: stats_seed,
        ..RandomizedConfig::default()
    };
    let table = pairwise_table(&per_task, Better::Lower, &rc)?;
    let baseline = &per_task[0].1;
    let summaries = methods
        .iter()
        .enumerate()
        .map(|(i, &method)| {
            let mine: Vec<&EvalRun> = runs.iter().filter(|r| r.method == method).collect();
            let totals: Vec<f64> = mine.iter().map(|r| r.result.total_seconds()).collect();
            let times = &per_task[i].1;
            let improvement = if i == 0 || times.len() < 2 {
                None
            } else {
                Some(improvement_percent(
                    baseline,
                    times,
                    config.stats.confidence,
                    &Bootstrap {
                        resamples: config.stats.resamples,
                        seed: stats_seed,
                    },
                )?)
            };
            Ok(MethodSummary {
                method,
                mean_total: crate::stats::mean(&totals),
                sd_total: if totals.len() > 1 {
                    crate::stats::sd(&totals)
                } else {
                    0.0
                },
                mean_task: crate::stats::mean(times),
                run_totals: totals,
                improvement,
                failures: mine
                    .iter()
                    .flat_map(|r| &r.result.reports)
                    .filter(|t| t.outcome != TaskOutcome::Done)
                    .count(),
                recoveries: mine
                    .iter()
                    .flat_map(|r| &r.result.reports)
                    .map(|t| t.recoveries)
                    .sum(),
                approaches: mine.iter().map(|r| r.result.approaches.len()).sum(),
            })
        })
        .collect::<Result<Vec<_>, StatsError>>()?;
    Ok((summaries, table))
}
