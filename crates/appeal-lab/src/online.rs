//! Learning while working: the L of APPEAL.
//!
//! Offline, the robot first collects thousands of ApproachPoints with RANDOM expansions and then
//! learns its cost model (`appeal collect`, `appeal learn`). Online, it learns from the work it is
//! doing: every ApproachPoint that ends becomes an example (the same rows, by the same rule
//! [`is_example`], as a collection), the model is refitted every [`OnlineConfig::refit_every`]
//! examples while the robot drives, and the new model is swapped in between two ApproachPoints.
//! Until the first model exists the robot expands by DEFAULT.
//!
//! **Background in robot time.** A refit is asked for when the `refit_every`-th example since
//! the last one arrives, at robot time `t`, on all examples so far. It runs on a thread (the
//! robot does not wait for it), but its model counts as ready only at `t + n ×`
//! [`OnlineConfig::seconds_per_example`] of robot time (`n` examples: the fit's cost, as
//! projection's cost is its nodes × `seconds_per_node`), and is swapped in at the first decision
//! (MDPgoto expansion) after that; if the thread is not done by then, the decision waits for it.
//! So which model decides what is a function of robot time alone, and the same seed gives the same
//! run bit for bit, however fast the computer (the scheme of `proj:async`).
//!
//! **Exploration.** A policy that always takes what its model thinks best never learns about the
//! expansions it does not take, and a model fitted on its own choices is wrong exactly where it
//! would have to be right to change its mind. Two ways ([`ExploreBy`]), both from a seeded stream
//! drawn at every decision whether it explores or not:
//! - **ε-greedy** (the default): with probability ε = [`OnlineConfig::explore`] (default 0.1) the
//!   expansion is drawn uniformly instead. Simple, and it never stops paying for exploration.
//! - **Thompson sampling by the model's uncertainty** (`thompson`): every refit also fits
//!   [`ENSEMBLE`] trees on bootstrap resamples of the examples, and every decision is taken by the
//!   base policy with one of them, drawn at random (bootstrapped Thompson sampling: Eckles and
//!   Kaptein 2014; Osband et al. 2016). Where the data leave the durations uncertain the resampled
//!   trees disagree and the decisions vary; where they are clear the trees agree and the robot
//!   takes what the model thinks best. So exploration goes where the model is unsure *and* it
//!   matters to the decision, and fades as the data pile up, with no ε to tune. An explored
//!   decision is counted when the drawn tree's choice differs from the full model's (which is
//!   computed for the count only, never charged). The fits cost `1 + ENSEMBLE` times the robot
//!   time of one. Until the first model exists it explores ε-greedily.
//!
//! **The fit.** Every refit fits a model tree on all examples with the given parameters (`appeal
//! learn`'s defaults for `appeal run`, the experiment's `[learn]` in a learning curve), with no
//! examples held out: the robot uses what it has. An online model therefore has no calibrated
//! prediction intervals (it claims none, see `appeal_learn::Intervals`); `appeal learn` on the
//! data set gives the held-out figures.

use crate::collect::{Example, examples_dataset, is_example};
use appeal_agent::{
    ApproachRecord, Choice, CostModel, ExpansionPolicy, LearnedModel, PolicySpec, PolicyStats,
    ProjectionMode, Situation, World,
    expansion::{Running, Swap},
};
use appeal_learn::{LearnError, ModelTree, ModelTreeParams};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

/// How the robot learns while it works.
#[derive(Clone, Debug)]
pub struct OnlineConfig {
    /// Refit after this many new examples (≥ 1).
    pub refit_every: usize,
    /// ε: the chance each decision takes a uniformly drawn expansion instead (0 ≤ ε ≤ 1).
    pub explore: f64,
    /// Robot seconds a refit takes per example it is fitted on (≥ 0): when its model is ready.
    pub seconds_per_example: f64,
    /// How decisions explore.
    pub explore_by: ExploreBy,
    /// Seed of the exploration stream.
    pub seed: u64,
    /// How each refit fits its model tree.
    pub params: ModelTreeParams,
}

/// The default ε.
pub const DEFAULT_EXPLORE: f64 = 0.1;

/// How a learning robot explores (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExploreBy {
    /// ε-greedy: a share ε of the decisions take a uniformly drawn expansion.
    #[default]
    Epsilon,
    /// Thompson sampling: each decision by a tree fitted on a bootstrap resample.
    Thompson,
}

impl std::fmt::Display for ExploreBy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ExploreBy::Epsilon => "epsilon",
            ExploreBy::Thompson => "thompson",
        })
    }
}

impl std::str::FromStr for ExploreBy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "epsilon" | "epsilon-greedy" => Ok(ExploreBy::Epsilon),
            "thompson" => Ok(ExploreBy::Thompson),
            _ => Err(format!(
                "`{}`: expected epsilon or thompson",
                s.chars().take(40).collect::<String>()
            )),
        }
    }
}

/// Trees fitted on bootstrap resamples at every refit, for Thompson sampling.
pub const ENSEMBLE: usize = 5;
/// The default number of new examples between refits.
pub const DEFAULT_REFIT_EVERY: usize = 100;
/// The default robot-time cost of a refit per example, s: 7 s of robot time for 7000 examples.
/// Measured here (release build, loaded 2 cores): `appeal learn` on 7000 rows, which fits two
/// trees and calibrates, takes 0.24 s wall, 0.05 s CPU; the default is that times 30–100 for a
/// robot's on-board computer, like `projection.seconds_per_node` (a stated assumption, and a
/// generous one: it only delays when a new model is used).
pub const DEFAULT_SECONDS_PER_EXAMPLE: f64 = 1e-3;

impl OnlineConfig {
    /// The defaults with `seed` and `params`.
    pub fn new(seed: u64, params: ModelTreeParams) -> Self {
        OnlineConfig {
            refit_every: DEFAULT_REFIT_EVERY,
            explore: DEFAULT_EXPLORE,
            explore_by: ExploreBy::Epsilon,
            seconds_per_example: DEFAULT_SECONDS_PER_EXAMPLE,
            seed,
            params,
        }
    }

    /// Checks the ranges; the error names the option.
    pub fn validate(&self) -> Result<(), OnlineError> {
        let bad = |field: &'static str, value: String, expected: &'static str| {
            Err(OnlineError::Config {
                field,
                value,
                expected,
            })
        };
        if self.refit_every == 0 {
            return bad("refit-every", "0".into(), "at least 1 example");
        }
        if !(0.0..=1.0).contains(&self.explore) {
            return bad("explore", self.explore.to_string(), "a share in [0, 1]");
        }
        if !(self.seconds_per_example.is_finite() && self.seconds_per_example >= 0.0) {
            return bad(
                "refit-cost",
                self.seconds_per_example.to_string(),
                "a finite number of seconds ≥ 0",
            );
        }
        Ok(())
    }
}

/// Why online learning could not start.
#[derive(Debug, thiserror::Error)]
pub enum OnlineError {
    #[error("--{field} {value}: expected {expected}")]
    Config {
        field: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error("learning while working: {0}")]
    Learn(#[from] LearnError),
    #[error("the online model: {0}")]
    Model(#[from] appeal_agent::ModelError),
    #[error("building {method}: {source}")]
    Policy {
        method: PolicySpec,
        source: appeal_agent::PolicyError,
    },
}

/// One refit, as it happened.
#[derive(Clone, Debug, Serialize)]
pub struct Refit {
    /// Examples it was fitted on (the first `examples` of the data set).
    pub examples: usize,
    /// Robot time it was asked for and its model was ready, s (on the learner's clock: robot
    /// time summed over the episodes it worked).
    pub asked: f64,
    pub ready: f64,
    /// When it was swapped in, s; none when the work ended first or the fit failed.
    pub swapped: Option<f64>,
    /// The tree's rules (leaves), when it was fitted.
    pub rules: Option<usize>,
    /// Why the fit failed (the robot kept the model it had).
    pub error: Option<String>,
    /// Decisions taken and explored when it was asked for (how exploration went over time).
    pub decisions: u64,
    pub explored: u64,
    /// The fitted tree.
    #[serde(skip)]
    pub tree: Option<Arc<ModelTree>>,
}

/// A refit's trees: the model on all examples, and the bootstrap ones (Thompson sampling only).
struct Fitted {
    tree: ModelTree,
    members: Vec<ModelTree>,
}

/// Fits the model on `data` and `members` trees on bootstrap resamples of it (resample `k` drawn
/// from `seed` and `k`, so a refit's trees depend on its examples and the seed only).
fn fit_all(
    params: &ModelTreeParams,
    data: &appeal_learn::Dataset,
    members: usize,
    seed: u64,
) -> Result<Fitted, LearnError> {
    let tree = params.fit(data)?;
    let members = (0..members)
        .map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(crate::collect::derive_seed(seed, k as u64));
            let rows: Vec<usize> = (0..data.len())
                .map(|_| rng.random_range(0..data.len()))
                .collect();
            params.fit(&data.subset(&rows))
        })
        .collect::<Result<_, _>>()?;
    Ok(Fitted { tree, members })
}

/// A refit on its way.
struct Pending {
    refit: usize,
    ready: Duration,
    job: JoinHandle<Result<Fitted, LearnError>>,
}

/// The robot learning while it works. Share it as a [`LearnerHandle`]: one clone is the
/// executive's expansion policy, another lets the caller take the new examples (to append them
/// to the data set) and read the refits.
pub struct OnlineLearner {
    base: PolicySpec,
    world: Arc<World>,
    config: OnlineConfig,
    rng: ChaCha8Rng,
    /// Every example: those the robot started with, then the new ones.
    examples: Vec<Example>,
    /// How many of `examples` the caller has not taken yet ([`OnlineLearner::take_new`]).
    untaken: usize,
    /// When each new example ended, s on the learner's clock (the examples it started with have
    /// none).
    learned_at: Vec<f64>,
    /// The episode new examples are filed under.
    episode: u64,
    /// Robot time of the episode's start on the learner's clock.
    offset: Duration,
    /// Examples when the last refit was asked for (or the model the robot started with fitted).
    fitted_at: usize,
    pending: Option<Pending>,
    /// The policy deciding now: DEFAULT until a model exists, then `base` with the newest model.
    inner: Box<dyn ExpansionPolicy>,
    model: Option<Arc<ModelTree>>,
    /// The same model as the policies use it.
    learned: Option<Arc<LearnedModel>>,
    /// Thompson sampling: the bootstrap trees of the last refit, and the base policy with each.
    member_models: Vec<Arc<LearnedModel>>,
    members: Vec<Box<dyn ExpansionPolicy>>,
    /// The member that took the last decision (it answers `poll`).
    member_last: Option<usize>,
    /// Whether the last decision explored (the inner policy did not choose it).
    explored_last: bool,
    refits: Vec<Refit>,
    decisions: u64,
    explored: u64,
    /// The statistics of the inner policies swapped out.
    retired: Option<PolicyStats>,
}

/// An [`OnlineLearner`] shared between the executive and its caller.
#[derive(Clone)]
pub struct LearnerHandle(Arc<Mutex<OnlineLearner>>);

impl OnlineLearner {
    /// A learner that decides by `base` (DEFAULT until it has a model) and starts from
    /// `examples` (an earlier run's data set; new examples are filed under `episode`). With at
    /// least `refit_every` examples it fits its first model now, before the robot moves, so a
    /// run with the same data set starts where the last one stopped.
    pub fn new(
        base: PolicySpec,
        world: &Arc<World>,
        config: OnlineConfig,
        examples: Vec<Example>,
        episode: u64,
    ) -> Result<Self, OnlineError> {
        config.validate()?;
        let mut learner = OnlineLearner {
            base,
            world: Arc::clone(world),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            untaken: 0,
            learned_at: Vec::new(),
            episode,
            offset: Duration::ZERO,
            fitted_at: 0,
            pending: None,
            inner: PolicySpec::Default
                .build(world, 0, None, ProjectionMode::Synchronous)
                .map_err(|source| OnlineError::Policy {
                    method: PolicySpec::Default,
                    source,
                })?,
            model: None,
            learned: None,
            member_models: Vec::new(),
            members: Vec::new(),
            member_last: None,
            explored_last: false,
            refits: Vec::new(),
            decisions: 0,
            explored: 0,
            retired: None,
            examples,
            config,
        };
        if !base.needs_model() {
            learner.inner = learner.build(None)?;
        }
        if learner.examples.len() >= learner.config.refit_every {
            let n = learner.examples.len();
            learner.fitted_at = n;
            learner.refits.push(Refit {
                examples: n,
                asked: 0.0,
                ready: 0.0,
                swapped: None,
                rules: None,
                error: None,
                decisions: 0,
                explored: 0,
                tree: None,
            });
            // A fit that fails (too few distinct examples, say) leaves the robot without a model,
            // as before it had data; the refit says why.
            let members = learner.ensemble_size();
            let fitted = examples_dataset(&learner.examples)
                .and_then(|data| {
                    fit_all(
                        &learner.config.params,
                        &data,
                        members,
                        learner.refit_seed(0),
                    )
                })
                .map_err(OnlineError::from)
                .and_then(|fitted| {
                    let rules = fitted.tree.n_leaves();
                    learner.install(fitted, 0).map(|()| rules)
                });
            match fitted {
                Ok(rules) => {
                    learner.refits[0].rules = Some(rules);
                    learner.refits[0].swapped = Some(0.0);
                }
                Err(e) => learner.refits[0].error = Some(e.to_string()),
            }
        }
        Ok(learner)
    }

    /// Shares it.
    pub fn into_handle(self) -> LearnerHandle {
        LearnerHandle(Arc::new(Mutex::new(self)))
    }

    fn build(
        &self,
        model: Option<Arc<dyn CostModel>>,
    ) -> Result<Box<dyn ExpansionPolicy>, OnlineError> {
        let seed = crate::collect::derive_seed(self.config.seed, 1);
        self.base
            .build(&self.world, seed, model, ProjectionMode::Synchronous)
            .map_err(|source| OnlineError::Policy {
                method: self.base,
                source,
            })
    }

    /// Bootstrap trees per refit: [`ENSEMBLE`] for Thompson sampling, none for ε-greedy.
    fn ensemble_size(&self) -> usize {
        match self.config.explore_by {
            ExploreBy::Epsilon => 0,
            ExploreBy::Thompson => ENSEMBLE,
        }
    }

    /// The seed of refit `refit`'s bootstrap resamples.
    fn refit_seed(&self, refit: usize) -> u64 {
        crate::collect::derive_seed(self.config.seed, 100 + refit as u64)
    }

    /// Swaps the refit number `refit`'s trees in: the base policy with them decides from now on.
    fn install(&mut self, fitted: Fitted, refit: usize) -> Result<(), OnlineError> {
        let tree = Arc::new(fitted.tree.with_target_unit(Some("s".into())));
        let source = format!(
            "learned online from {} examples",
            self.refits[refit].examples
        );
        let learned = Arc::new(LearnedModel::from_tree((*tree).clone(), &source)?);
        let inner = self.build(Some(Arc::clone(&learned) as Arc<dyn CostModel>))?;
        let member_models = fitted
            .members
            .into_iter()
            .enumerate()
            .map(|(k, t)| {
                LearnedModel::from_tree(
                    t.with_target_unit(Some("s".into())),
                    &format!("{source}, bootstrap resample {k}"),
                )
                .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let members = self.build_members(&member_models)?;
        self.replace_inner(inner);
        self.replace_members(members);
        self.member_models = member_models;
        self.refits[refit].tree = Some(Arc::clone(&tree));
        self.model = Some(tree);
        self.learned = Some(learned);
        Ok(())
    }

    /// Starts a refit at robot time `now` (learner's clock) when enough new examples came.
    fn maybe_refit(&mut self, now: Duration) {
        if self.pending.is_some() || self.examples.len() < self.fitted_at + self.config.refit_every
        {
            return;
        }
        let n = self.examples.len();
        self.fitted_at = n;
        let members = self.ensemble_size();
        let cost = Duration::from_secs_f64(
            n as f64 * self.config.seconds_per_example * (1 + members) as f64,
        );
        let params = self.config.params.clone();
        let data = examples_dataset(&self.examples);
        let seed = self.refit_seed(self.refits.len());
        let job = std::thread::spawn(move || fit_all(&params, &data?, members, seed));
        self.refits.push(Refit {
            examples: n,
            asked: now.as_secs_f64(),
            ready: (now + cost).as_secs_f64(),
            swapped: None,
            rules: None,
            error: None,
            decisions: self.decisions,
            explored: self.explored,
            tree: None,
        });
        self.pending = Some(Pending {
            refit: self.refits.len() - 1,
            ready: now + cost,
            job,
        });
    }

    /// At a decision at robot time `now`: the pending refit's model, when it is ready by then.
    fn swap_if_ready(&mut self, now: Duration) {
        if self.pending.as_ref().is_none_or(|p| p.ready > now) {
            return;
        }
        let p = self.pending.take().expect("checked");
        let fitted = p
            .job
            .join()
            .unwrap_or_else(|_| Err(LearnError::InvalidData("the refit thread panicked".into())));
        let result = fitted.map_err(OnlineError::from).and_then(|fitted| {
            let rules = fitted.tree.n_leaves();
            self.install(fitted, p.refit).map(|()| rules)
        });
        match result {
            Ok(rules) => {
                self.refits[p.refit].rules = Some(rules);
                self.refits[p.refit].swapped = Some(now.as_secs_f64());
            }
            Err(e) => self.refits[p.refit].error = Some(e.to_string()),
        }
        self.maybe_refit(now);
    }

    /// A new episode (a fresh robot run whose clock starts at 0) that starts `offset` into the
    /// learner's clock; its examples are filed under `episode`. For work split over missions.
    pub fn begin_episode(&mut self, episode: u64, offset: Duration) {
        self.episode = episode;
        self.offset = offset;
    }

    /// The examples not yet taken, in order (to append to the data set); taken once.
    pub fn take_new(&mut self) -> Vec<Example> {
        let from = self.examples.len() - self.untaken;
        self.untaken = 0;
        self.examples[from..].to_vec()
    }

    /// The examples not yet taken, in order, left untaken: append them, then
    /// [`OnlineLearner::mark_taken`] — so a failed append loses none of them.
    pub fn untaken(&self) -> &[Example] {
        &self.examples[self.examples.len() - self.untaken..]
    }

    /// The first `n` of [`OnlineLearner::untaken`] are taken (examples that arrived since stay
    /// untaken).
    pub fn mark_taken(&mut self, n: usize) {
        self.untaken -= n.min(self.untaken);
    }

    /// Every example: the ones it started with and the new ones.
    pub fn examples(&self) -> &[Example] {
        &self.examples
    }

    /// When each new example ended, s on the learner's clock, in order.
    pub fn learned_at(&self) -> &[f64] {
        &self.learned_at
    }

    /// The policy it decides by once it has a model (DEFAULT until then, when that needs one).
    pub fn base(&self) -> PolicySpec {
        self.base
    }

    /// The model deciding now, if any.
    pub fn model(&self) -> Option<&Arc<ModelTree>> {
        self.model.as_ref()
    }

    /// The refits so far (the first is the model fitted at the start when there was data).
    pub fn refits(&self) -> &[Refit] {
        &self.refits
    }

    /// Decisions taken, and how many of them explored.
    pub fn decisions(&self) -> (u64, u64) {
        (self.decisions, self.explored)
    }

    /// The policy that decides from now on is `base` (with the model it has; DEFAULT until one
    /// exists when `base` needs one): the page's policy menu while the robot learns. The
    /// examples, the refits and the exploration stream go on.
    pub fn set_base(&mut self, base: PolicySpec) -> Result<(), OnlineError> {
        let model = self
            .learned
            .as_ref()
            .map(|m| Arc::clone(m) as Arc<dyn CostModel>);
        let old = self.base;
        self.base = base;
        let inner = if base.needs_model() && model.is_none() {
            PolicySpec::Default.build(&self.world, 0, None, ProjectionMode::Synchronous)
        } else {
            match self.build(model) {
                Ok(p) => Ok(p),
                Err(e) => {
                    self.base = old;
                    return Err(e);
                }
            }
        };
        let inner = inner.map_err(|source| OnlineError::Policy {
            method: PolicySpec::Default,
            source,
        })?;
        let members = self.build_members(&self.member_models)?;
        self.replace_inner(inner);
        self.replace_members(members);
        Ok(())
    }

    /// The base policy with each bootstrap tree.
    fn build_members(
        &self,
        models: &[Arc<LearnedModel>],
    ) -> Result<Vec<Box<dyn ExpansionPolicy>>, OnlineError> {
        models
            .iter()
            .map(|m| self.build(Some(Arc::clone(m) as Arc<dyn CostModel>)))
            .collect()
    }

    fn replace_members(&mut self, members: Vec<Box<dyn ExpansionPolicy>>) {
        for old in std::mem::replace(&mut self.members, members) {
            self.retire(old);
        }
        self.member_last = None;
    }

    /// `inner` decides from now on; the old one's statistics are kept.
    fn replace_inner(&mut self, inner: Box<dyn ExpansionPolicy>) {
        let old = std::mem::replace(&mut self.inner, inner);
        // Beside Thompson members the full model only counted explorations: not its searches.
        if self.members.is_empty() {
            self.retire(old);
        }
    }

    /// Keeps the statistics of a policy that decides no more.
    fn retire(&mut self, old: Box<dyn ExpansionPolicy>) {
        if let Some(s) = old.stats() {
            self.retired = Some(match self.retired.take() {
                Some(r) => r + s,
                None => s,
            });
        }
    }
}

impl LearnerHandle {
    /// The learner, locked (the executive only holds it within one of its calls).
    pub fn lock(&self) -> MutexGuard<'_, OnlineLearner> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl ExpansionPolicy for LearnerHandle {
    fn name(&self) -> String {
        format!("{}-ONLINE", self.lock().base)
    }

    fn choose(&mut self, s: &Situation<'_>) -> Choice {
        let mut l = self.lock();
        let now = l.offset + s.now;
        l.swap_if_ready(now);
        l.decisions += 1;
        let draw: f64 = l.rng.random();
        let pick = l.rng.random_range(0..s.candidates.len());
        l.explored_last = false;
        l.member_last = None;
        if !l.members.is_empty() {
            // Thompson sampling: a bootstrap tree decides; explored when the full model would
            // not have chosen the same (its choice is for the count only: nothing is charged).
            let n = l.members.len();
            let k = l.rng.random_range(0..n);
            l.member_last = Some(k);
            let choice = l.members[k].choose(s);
            if l.inner.choose(s).index != choice.index {
                l.explored += 1;
            }
            return choice;
        }
        if draw < l.config.explore {
            l.explored_last = true;
            l.explored += 1;
            return Choice::plain(pick);
        }
        l.inner.choose(s)
    }

    fn stats(&self) -> Option<PolicyStats> {
        let l = self.lock();
        // With Thompson sampling the members decided; the full model only counted.
        let live: Vec<PolicyStats> = if l.members.is_empty() {
            l.inner.stats().into_iter().collect()
        } else {
            l.members.iter().filter_map(|m| m.stats()).collect()
        };
        live.into_iter()
            .chain(l.retired.clone())
            .reduce(|a, b| a + b)
    }

    fn poll(&mut self, running: &Running<'_>) -> Option<Swap> {
        let mut l = self.lock();
        if l.explored_last {
            return None;
        }
        match l.member_last {
            Some(k) => l.members[k].poll(running),
            None => l.inner.poll(running),
        }
    }

    fn observe(&mut self, record: &ApproachRecord) {
        let mut l = self.lock();
        l.inner.observe(record);
        if !is_example(record) {
            return;
        }
        let example = Example::of(record, l.episode);
        l.examples.push(example);
        l.untaken += 1;
        let now = l.offset + Duration::from_secs_f64(record.start_time + record.duration);
        l.learned_at.push(now.as_secs_f64());
        l.maybe_refit(now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_agent::Features;

    fn world() -> Arc<World> {
        let scenario = crate::Scenario::generated(
            1,
            appeal_sim::SimConfig::default(),
            appeal_agent::AgentConfig::default(),
        )
        .unwrap();
        Arc::clone(&scenario.world)
    }

    fn example(i: usize) -> Example {
        let len = 0.5 + (i % 7) as f64 * 0.5;
        let mut f = [0.0; appeal_agent::FEATURE_COUNT];
        f[0] = len;
        f[1] = (i % 3) as f64 * 0.1;
        Example {
            episode: (i / 10) as u64,
            task: (i % 10) as u64,
            features: Features(f),
            expansion: [1.0, 2.0, 4.0][i % 3],
            duration: 1.0 + 2.0 * len + 0.01 * (i % 5) as f64,
        }
    }

    #[test]
    fn bad_options_are_named() {
        let mut c = OnlineConfig::new(1, ModelTreeParams::default());
        c.explore = 1.5;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("--explore 1.5")
        );
        c.explore = 0.1;
        c.refit_every = 0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("--refit-every")
        );
        c.refit_every = 5;
        c.seconds_per_example = f64::NAN;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("--refit-cost")
        );
    }

    #[test]
    fn starts_from_its_data_and_refits_in_robot_time() {
        let w = world();
        let mut c = OnlineConfig::new(3, ModelTreeParams::default());
        c.refit_every = 20;
        c.seconds_per_example = 0.5;
        // Too few examples for a model: DEFAULT decides, no refit yet.
        let few: Vec<Example> = (0..10).map(example).collect();
        let l = OnlineLearner::new(PolicySpec::Proj(None), &w, c.clone(), few, 1).unwrap();
        assert!(l.model().is_none() && l.refits().is_empty());
        let h = l.into_handle();
        assert_eq!(ExpansionPolicy::name(&h), "PROJ-ONLINE");
        // Enough: fitted before the robot moves.
        let many: Vec<Example> = (0..40).map(example).collect();
        let l = OnlineLearner::new(PolicySpec::Proj(None), &w, c.clone(), many, 4).unwrap();
        assert_eq!(l.refits().len(), 1);
        assert_eq!(l.refits()[0].examples, 40);
        assert!(l.model().is_some());
        let mut l = l;
        // 20 new examples at robot time 100 s: a refit on 60, ready 30 s later.
        for i in 0..20 {
            l.examples.push(example(100 + i));
            l.untaken += 1;
        }
        l.maybe_refit(Duration::from_secs(100));
        assert_eq!(l.refits().len(), 2);
        assert_eq!((l.refits()[1].asked, l.refits()[1].ready), (100.0, 130.0));
        let first = Arc::clone(l.model().unwrap());
        l.swap_if_ready(Duration::from_secs(129));
        assert!(
            Arc::ptr_eq(l.model().unwrap(), &first),
            "not ready before 130 s"
        );
        l.swap_if_ready(Duration::from_secs(130));
        assert_eq!(l.refits()[1].swapped, Some(130.0));
        assert!(!Arc::ptr_eq(l.model().unwrap(), &first));
        assert_eq!(l.untaken().len(), 20);
        l.mark_taken(5);
        assert_eq!(l.untaken()[0].task, example(105).task);
        let new = l.take_new();
        assert_eq!(new.len(), 15);
        assert!(l.take_new().is_empty());
        assert_eq!(l.examples().len(), 60);
    }

    #[test]
    fn thompson_sampling_decides_by_bootstrap_trees_fitted_in_robot_time() {
        let w = world();
        let mut c = OnlineConfig::new(3, ModelTreeParams::default());
        c.refit_every = 20;
        c.seconds_per_example = 0.5;
        c.explore_by = ExploreBy::Thompson;
        let many: Vec<Example> = (0..40).map(example).collect();
        let make =
            || OnlineLearner::new(PolicySpec::Proj(None), &w, c.clone(), many.clone(), 0).unwrap();
        let mut l = make();
        assert_eq!(
            (l.members.len(), l.member_models.len()),
            (ENSEMBLE, ENSEMBLE)
        );
        let json = |l: &OnlineLearner| -> Vec<String> {
            l.member_models.iter().map(|m| m.tree().to_json()).collect()
        };
        // The resamples come from the seed: the same trees again; not all the full model.
        assert_eq!(json(&l), json(&make()));
        let full = l.model().unwrap().to_json();
        assert!(json(&l).iter().any(|t| *t != full));
        // A refit fits 1 + ENSEMBLE trees and takes that much robot time.
        for i in 0..20 {
            l.examples.push(example(100 + i));
        }
        l.maybe_refit(Duration::from_secs(100));
        let ready = 100.0 + 60.0 * 0.5 * (1 + ENSEMBLE) as f64;
        assert_eq!(l.refits()[1].ready, ready);
        let before = json(&l);
        l.swap_if_ready(Duration::from_secs_f64(ready));
        assert!(l.refits()[1].swapped.is_some());
        assert_ne!(json(&l), before, "the members are refitted too");
        // The members follow the base policy.
        l.set_base(PolicySpec::Proj(Some(1))).unwrap();
        assert!(l.members.iter().all(|m| m.name() == "PROJ(1)"));
        // ε-greedy fits no members.
        c.explore_by = ExploreBy::Epsilon;
        let eps = OnlineLearner::new(PolicySpec::Proj(None), &w, c, many.clone(), 0).unwrap();
        assert!(eps.members.is_empty());
        assert_eq!("Thompson".parse::<ExploreBy>(), Ok(ExploreBy::Thompson));
        assert!(
            "luck"
                .parse::<ExploreBy>()
                .unwrap_err()
                .contains("thompson")
        );
    }

    #[test]
    fn the_base_policy_changes_and_the_learning_goes_on() {
        let w = world();
        let mut c = OnlineConfig::new(3, ModelTreeParams::default());
        c.refit_every = 20;
        let many: Vec<Example> = (0..40).map(example).collect();
        let mut l = OnlineLearner::new(PolicySpec::Proj(None), &w, c.clone(), many, 0).unwrap();
        let model = Arc::clone(l.model().unwrap());
        l.set_base(PolicySpec::Coded).unwrap();
        assert_eq!(l.base(), PolicySpec::Coded);
        assert_eq!(l.inner.name(), "CODED");
        l.set_base(PolicySpec::Proj(Some(1))).unwrap();
        assert_eq!(l.inner.name(), "PROJ(1)");
        assert!(Arc::ptr_eq(l.model().unwrap(), &model), "the model is kept");
        assert_eq!(l.examples().len(), 40);
        // Without a model a projecting base decides by DEFAULT, as at the start.
        let mut fresh = OnlineLearner::new(PolicySpec::Coded, &w, c, Vec::new(), 0).unwrap();
        fresh.set_base(PolicySpec::Proj(None)).unwrap();
        assert_eq!(fresh.inner.name(), "DEFAULT");
    }
}
