//! `--learn online`: the robot learns while it works (see `appeal_lab::online`).
//!
//! The data set (`--data DATA.csv`, the format `appeal collect` writes) is read when the run
//! starts — the learner starts from its examples and, with enough of them, fits its first model
//! before the robot moves — and every finished task's new examples are appended to it
//! atomically (what was there kept byte for byte, see `appeal_lab::collect::append_examples`).
//! So the next run with the same `--data` starts where this one stopped. A file that is not such
//! a data set is an error and is never touched, `--force` or not: it is the user's.

use anyhow::{Context, bail};
use appeal_agent::PolicySpec;
use appeal_lab::Scenario;
use appeal_lab::collect::{append_examples, derive_seed, read_examples};
use appeal_lab::online::{
    DEFAULT_EXPLORE, DEFAULT_REFIT_EVERY, DEFAULT_SECONDS_PER_EXAMPLE, ExploreBy, LearnerHandle,
    OnlineConfig, OnlineLearner, Refit,
};
use appeal_learn::ModelTree;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LearnMode {
    /// Learn from every finished ApproachPoint while working.
    Online,
}

/// Learning while working.
#[derive(Debug, Clone, clap::Args)]
pub struct LearnArgs {
    /// Learn while working: every finished ApproachPoint is appended to --data, the model is
    /// refitted every --refit-every examples in the background (ready after --refit-cost robot
    /// seconds per example, swapped in between ApproachPoints), and --explore of the decisions
    /// take a random expansion. A projecting --policy expands by DEFAULT until it has a model.
    #[arg(long, value_enum)]
    pub learn: Option<LearnMode>,
    /// The robot's data set (CSV as `appeal collect` writes it): read at the start, appended to
    /// after every task; created when missing. Never overwritten.
    #[arg(long, value_name = "DATA.csv", requires = "learn")]
    pub data: Option<PathBuf>,
    /// Refit the model after this many new examples.
    #[arg(long, default_value_t = DEFAULT_REFIT_EVERY, value_name = "N", requires = "learn")]
    pub refit_every: usize,
    /// Share of decisions that take a uniformly drawn expansion (ε-greedy), seeded by --seed
    /// (with --explore-by thompson: only until the first model).
    #[arg(long, default_value_t = DEFAULT_EXPLORE, value_name = "EPS", requires = "learn")]
    pub explore: f64,
    /// How decisions explore: epsilon (ε-greedy, uniform) or thompson (by the model's
    /// uncertainty: each decision by one of 5 trees fitted on bootstrap resamples, so the robot
    /// explores where the data leave the choice open, less and less as they pile up).
    #[arg(long, default_value_t = ExploreBy::Epsilon, value_name = "HOW", requires = "learn")]
    pub explore_by: ExploreBy,
    /// Robot seconds a refit takes per example it is fitted on (when its model is ready).
    #[arg(long, default_value_t = DEFAULT_SECONDS_PER_EXAMPLE, value_name = "S", requires = "learn")]
    pub refit_cost: f64,
}

/// A run that learns.
pub struct OnlineRun {
    pub handle: LearnerHandle,
    pub data: PathBuf,
    pub before: usize,
    pub episode: u64,
    pub added: usize,
    args: LearnArgs,
}

/// What `summary.json` says about the learning.
#[derive(Serialize)]
pub struct LearningReport {
    data: String,
    episode: u64,
    examples_before: usize,
    examples_added: usize,
    examples_after: usize,
    refit_every: usize,
    explore: f64,
    explore_by: ExploreBy,
    refit_cost: f64,
    decisions: u64,
    explored: u64,
    refits: Vec<Refit>,
    /// The examples the model in use at the end was fitted on (none: no model yet).
    model_examples: Option<usize>,
}

impl LearnArgs {
    /// The learner of `policy`, started from --data; none without --learn.
    pub fn start(
        &self,
        policy: PolicySpec,
        scenario: &Scenario,
        seed: u64,
    ) -> anyhow::Result<Option<OnlineRun>> {
        let Some(LearnMode::Online) = self.learn else {
            return Ok(None);
        };
        let Some(data) = self.data.clone() else {
            bail!(
                "--learn online needs --data DATA.csv: the data set it starts from and appends to"
            );
        };
        let examples = if data.exists() {
            read_examples(&data)
                .with_context(|| format!("--data {} cannot be learned from", data.display()))?
        } else {
            Vec::new()
        };
        let episode = examples.iter().map(|e| e.episode + 1).max().unwrap_or(0);
        let before = examples.len();
        let config = OnlineConfig {
            refit_every: self.refit_every,
            explore: self.explore,
            explore_by: self.explore_by,
            seconds_per_example: self.refit_cost,
            seed: derive_seed(seed, 11),
            params: ModelTree::params().seed(seed),
        };
        let learner = OnlineLearner::new(policy, &scenario.world, config, examples, episode)?;
        println!(
            "learning online: {} examples in {} (new ones are episode {episode}){}",
            before,
            data.display(),
            match learner.model() {
                Some(m) => format!(
                    "; starting with a model of {} rules fitted on them",
                    m.n_leaves()
                ),
                None => format!("; {policy} expands by DEFAULT until a model exists"),
            }
        );
        Ok(Some(OnlineRun {
            handle: learner.into_handle(),
            data,
            before,
            episode,
            added: 0,
            args: self.clone(),
        }))
    }
}

impl LearningReport {
    pub fn data(&self) -> &str {
        &self.data
    }
    pub fn examples_before(&self) -> usize {
        self.examples_before
    }
    pub fn examples_after(&self) -> usize {
        self.examples_after
    }
    pub fn examples_added(&self) -> usize {
        self.examples_added
    }
    pub fn refits(&self) -> usize {
        self.refits.len()
    }
    pub fn decisions(&self) -> u64 {
        self.decisions
    }
    pub fn explored(&self) -> u64 {
        self.explored
    }
    pub fn model_examples(&self) -> Option<usize> {
        self.model_examples
    }
}

impl OnlineRun {
    /// Appends the examples learned since the last call to the data set.
    pub fn persist(&mut self) -> anyhow::Result<()> {
        let rows = self.handle.lock().take_new();
        if rows.is_empty() && self.data.exists() {
            return Ok(());
        }
        append_examples(&self.data, &rows)
            .with_context(|| format!("cannot append to {}", self.data.display()))?;
        self.added += rows.len();
        Ok(())
    }

    /// The learning's part of `summary.json`.
    pub fn report(&self) -> LearningReport {
        let l = self.handle.lock();
        let (decisions, explored) = l.decisions();
        let model_examples = l
            .refits()
            .iter()
            .rev()
            .find(|r| r.tree.is_some() && r.swapped.is_some())
            .map(|r| r.examples);
        LearningReport {
            data: self.data.display().to_string(),
            episode: self.episode,
            examples_before: self.before,
            examples_added: self.added,
            examples_after: self.before + self.added,
            refit_every: self.args.refit_every,
            explore: self.args.explore,
            explore_by: self.args.explore_by,
            refit_cost: self.args.refit_cost,
            decisions,
            explored,
            refits: l.refits().to_vec(),
            model_examples,
        }
    }

    /// The model in use at the end, as a model file.
    pub fn model_json(&self) -> Option<String> {
        self.handle.lock().model().map(|m| m.to_json())
    }
}
