//! `--learn online`: the robot learns while it works (see `appeal_lab::online`).
//!
//! The data set (`--data DATA.csv`, the format `appeal collect` writes) is read when the run
//! starts — the learner starts from its examples and, with enough of them, fits its first model
//! before the robot moves — and every finished task's new examples are appended to it
//! atomically (what was there kept byte for byte, see `appeal_lab::collect::append_examples`).
//! So the next run with the same `--data` starts where this one stopped. A file that is not such
//! a data set is an error and is never touched, `--force` or not: it is the user's.
//!
//! `appeal serve` takes the same flags (`serve.rs`): its learner starts on the server's world
//! model ([`LearnArgs::read`] first, so a bad data set is refused before anything is built, then
//! [`DataSet::start`]), and appends after every task the page's robot ends.

use anyhow::{Context, bail};
use appeal_agent::{PolicySpec, World};
use appeal_lab::Scenario;
use appeal_lab::collect::{Example, append_examples, derive_seed, read_examples};
use appeal_lab::online::{
    DEFAULT_EXPLORE, DEFAULT_REFIT_EVERY, DEFAULT_SECONDS_PER_EXAMPLE, ExploreBy, LearnerHandle,
    OnlineConfig, OnlineLearner, Refit,
};
use appeal_learn::ModelTree;
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;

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

/// The data set of `--learn online`, read, before the learner starts.
pub struct DataSet {
    pub path: PathBuf,
    pub examples: Vec<Example>,
    /// The episode new examples are filed under: one past the data set's last.
    pub episode: u64,
    args: LearnArgs,
}

impl LearnArgs {
    /// The learner of `policy`, started from --data; none without --learn.
    pub fn start(
        &self,
        policy: PolicySpec,
        scenario: &Scenario,
        seed: u64,
    ) -> anyhow::Result<Option<OnlineRun>> {
        match self.read(seed)? {
            Some(data) => data.start(policy, &scenario.world, seed).map(Some),
            None => Ok(None),
        }
    }

    /// The options checked and the data set read (none without --learn): everything that can
    /// be refused before a world model is built (`appeal serve` builds its own).
    pub fn read(&self, seed: u64) -> anyhow::Result<Option<DataSet>> {
        let Some(LearnMode::Online) = self.learn else {
            return Ok(None);
        };
        let Some(path) = self.data.clone() else {
            bail!(
                "--learn online needs --data DATA.csv: the data set it starts from and appends to"
            );
        };
        self.config(seed).validate()?;
        let examples = if path.exists() {
            read_examples(&path)
                .with_context(|| format!("--data {} cannot be learned from", path.display()))?
        } else {
            Vec::new()
        };
        let episode = examples.iter().map(|e| e.episode + 1).max().unwrap_or(0);
        Ok(Some(DataSet {
            path,
            examples,
            episode,
            args: self.clone(),
        }))
    }

    fn config(&self, seed: u64) -> OnlineConfig {
        OnlineConfig {
            refit_every: self.refit_every,
            explore: self.explore,
            explore_by: self.explore_by,
            seconds_per_example: self.refit_cost,
            seed: derive_seed(seed, 11),
            params: ModelTree::params().seed(seed),
        }
    }
}

impl DataSet {
    /// The learner of `policy` on `world`, started from the examples (with enough of them it
    /// fits its first model now). The examples are copied: a failed start can be tried again.
    pub fn start(
        &self,
        policy: PolicySpec,
        world: &Arc<World>,
        seed: u64,
    ) -> anyhow::Result<OnlineRun> {
        let before = self.examples.len();
        let episode = self.episode;
        let learner = OnlineLearner::new(
            policy,
            world,
            self.args.config(seed),
            self.examples.clone(),
            episode,
        )?;
        println!(
            "learning online: {} examples in {} (new ones are episode {episode}){}",
            before,
            self.path.display(),
            match learner.model() {
                Some(m) => format!(
                    "; starting with a model of {} rules fitted on them",
                    m.n_leaves()
                ),
                None => format!("; {policy} expands by DEFAULT until a model exists"),
            }
        );
        Ok(OnlineRun {
            handle: learner.into_handle(),
            data: self.path.clone(),
            before,
            episode,
            added: 0,
            args: self.args.clone(),
        })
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
    /// Appends the examples learned since the last call to the data set. When that fails they
    /// stay in memory, and the next call appends them with the ones learned meanwhile.
    pub fn persist(&mut self) -> anyhow::Result<()> {
        let rows = self.handle.lock().untaken().to_vec();
        if rows.is_empty() && self.data.exists() {
            return Ok(());
        }
        append_examples(&self.data, &rows)
            .with_context(|| format!("cannot append to {}", self.data.display()))?;
        self.handle.lock().mark_taken(rows.len());
        self.added += rows.len();
        Ok(())
    }

    /// The examples the model deciding now was fitted on (none: no model yet).
    pub fn model_examples(&self) -> Option<usize> {
        model_examples(self.handle.lock().refits())
    }

    /// One line for people: "learning online: 412 examples (+212), model from 400 examples,
    /// 3 refits, 9 of 96 decisions explored".
    pub fn status(&self) -> String {
        let l = self.handle.lock();
        let (decisions, explored) = l.decisions();
        let total = l.examples().len();
        let model = model_examples(l.refits()).map_or("no model yet".to_owned(), |n| {
            format!("model from {n} examples")
        });
        format!(
            "learning online: {total} examples (+{}), {model}, {} refits, {explored} of \
             {decisions} decisions explored",
            total - self.before,
            l.refits().len()
        )
    }

    /// The learning's part of `summary.json`.
    pub fn report(&self) -> LearningReport {
        let l = self.handle.lock();
        let (decisions, explored) = l.decisions();
        let model_examples = model_examples(l.refits());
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

/// The examples of the last refit swapped in: what the model deciding now was fitted on.
fn model_examples(refits: &[Refit]) -> Option<usize> {
    refits
        .iter()
        .rev()
        .find(|r| r.tree.is_some() && r.swapped.is_some())
        .map(|r| r.examples)
}
