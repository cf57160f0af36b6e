//! The learning curve: how much PROJ gains over DEFAULT as a function of the examples its model
//! was learned from, offline (RANDOM collection, the paper's way) against online (learning while
//! working, [`crate::online`]).
//!
//! Both arms use an experiment file's scenario, goals, `[learn]` parameters and evaluation tour
//! (`experiments/exp2.toml`):
//!
//! - **Offline**: one collection as the experiment makes it (same seed stream, so its examples
//!   are the first ones of the experiment's); the model at `n` is fitted on its first `n`
//!   examples, no examples held out.
//! - **Online**: one robot doing ordinary work — episodes of `collect.tasks_per_episode` tasks
//!   between random goals of the tour, one after another, its clock running on across them —
//!   with PROJ, ε-greedy exploration and refits every `refit_every` examples in robot time. The
//!   model at `n` is the one **in use** when the robot had learned its `n`-th example: fitted on
//!   fewer (the refit's own count is reported), since refits come every so many examples and
//!   take robot time. The tasks it had worked by then are reported too: the answer to "after how
//!   many tasks does online PROJ beat DEFAULT".
//!
//! Each model drives the closed tour `evaluate.runs` times with PROJ, against DEFAULT on the same
//! simulator seeds (the experiment's evaluation seeds); the methods are compared on the tasks
//! both completed: the improvement in mean task time with its bootstrap interval, and the
//! randomized paired t-test's one-sided p, P(PROJ not really faster than DEFAULT). Without a
//! model PROJ is DEFAULT (the learner's rule), so such a point drives DEFAULT, whose runs are
//! reused: the same policy on the same seeds drives the same tours.

use crate::collect::{
    CollectOptions, Example, collect, derive_seed, examples_dataset, random_sequence,
};
use crate::experiment::ExperimentConfig;
use crate::experiment::pipeline::{ExperimentError, experiment_scenario, tour};
use crate::mission::{MissionOptions, run_mission};
use crate::online::{ExploreBy, OnlineConfig, OnlineLearner, Refit};
use crate::scenario::Scenario;
use crate::stats::{Bootstrap, RandomizedConfig, improvement_percent, randomized_paired_test};
use appeal_agent::{
    CostModel, ExpansionPolicy, LearnedModel, PolicySpec, ProjectionMode, TaskReport,
};
use appeal_learn::ModelTree;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;
use std::time::Duration;

/// What to measure.
#[derive(Clone, Debug)]
pub struct CurveOptions {
    /// Example counts to evaluate at, increasing.
    pub points: Vec<usize>,
    /// Evaluation runs per model (default: the experiment's `evaluate.runs`).
    pub runs: Option<usize>,
    /// The online learner's settings (its seed and fit parameters are the experiment's).
    pub refit_every: usize,
    pub explore: f64,
    pub explore_by: ExploreBy,
    pub seconds_per_example: f64,
}

impl Default for CurveOptions {
    fn default() -> Self {
        CurveOptions {
            points: vec![0, 100, 300, 1000, 3000, 7000],
            runs: None,
            refit_every: crate::online::DEFAULT_REFIT_EVERY,
            explore: crate::online::DEFAULT_EXPLORE,
            explore_by: ExploreBy::Epsilon,
            seconds_per_example: crate::online::DEFAULT_SECONDS_PER_EXAMPLE,
        }
    }
}

/// Offline or online.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Arm {
    Offline,
    Online,
}

impl Arm {
    /// `offline` or `online`, as in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Offline => "offline",
            Arm::Online => "online",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Arm::Offline => "offline (RANDOM collection)",
            Arm::Online => "online (PROJ while working)",
        }
    }
}

/// One point of the curve.
#[derive(Clone, Debug, Serialize)]
pub struct CurveRow {
    pub arm: Arm,
    /// Examples the robot had collected.
    pub examples: usize,
    /// Examples the evaluated model was fitted on (0: no model, PROJ is DEFAULT).
    pub model_examples: usize,
    /// Tasks the robot had driven to collect them.
    pub tasks: usize,
    /// The model's rules.
    pub rules: Option<usize>,
    /// Tasks compared (completed by both), and PROJ's failed tasks.
    pub compared: usize,
    pub failures: usize,
    /// Mean task time on the compared tasks, s.
    pub default_seconds: f64,
    pub proj_seconds: f64,
    /// PROJ's improvement over DEFAULT, %, with its interval.
    pub gain: f64,
    pub gain_lower: f64,
    pub gain_upper: f64,
    /// Randomized paired t-test, one-sided: P(PROJ not really faster than DEFAULT).
    pub p: f64,
}

/// The whole measurement.
#[derive(Debug, Serialize)]
pub struct Curve {
    pub experiment: String,
    pub seed: u64,
    pub runs: usize,
    pub tour_tasks: usize,
    pub alpha: f64,
    pub refit_every: usize,
    pub explore: f64,
    pub explore_by: ExploreBy,
    pub seconds_per_example: f64,
    pub rows: Vec<CurveRow>,
    /// The online arm's work: tasks, examples, decisions and explorations, robot seconds, refits.
    pub online_tasks: usize,
    pub online_examples: usize,
    pub online_decisions: u64,
    pub online_explored: u64,
    pub online_seconds: f64,
    pub refits: Vec<Refit>,
    /// DEFAULT's failed tasks over its runs.
    pub default_failures: usize,
}

impl Curve {
    /// The first online point from which on every online point beats DEFAULT at `alpha`.
    pub fn online_significant_from(&self) -> Option<&CurveRow> {
        let online: Vec<&CurveRow> = self.rows.iter().filter(|r| r.arm == Arm::Online).collect();
        (0..online.len())
            .find(|&i| online[i..].iter().all(|r| r.p < self.alpha && r.gain > 0.0))
            .map(|i| online[i])
    }

    /// How much the online robot explored as it learned: for each stretch between two of the
    /// curve's example counts, (from, to, decisions, explored), from the refits' counts when they
    /// were asked for (a refit is asked for at every `refit_every` examples) and the totals.
    pub fn explored_by_stretch(&self) -> Vec<(usize, usize, u64, u64)> {
        // Cumulative (decisions, explored) when the robot had `n` examples: at the last refit
        // asked for by then (0 before the first), the totals at the end.
        let at = |n: usize| -> (u64, u64) {
            if n >= self.online_examples {
                return (self.online_decisions, self.online_explored);
            }
            self.refits
                .iter()
                .rfind(|r| r.examples <= n)
                .map_or((0, 0), |r| (r.decisions, r.explored))
        };
        let mut bounds: Vec<usize> = self.points().into_iter().filter(|&n| n > 0).collect();
        bounds.insert(0, 0);
        bounds
            .windows(2)
            .map(|w| {
                let ((d0, e0), (d1, e1)) = (at(w[0]), at(w[1]));
                (w[0], w[1], d1 - d0, e1 - e0)
            })
            .collect()
    }

    /// The example counts of the curve, increasing.
    fn points(&self) -> Vec<usize> {
        let mut p: Vec<usize> = self.rows.iter().map(|r| r.examples).collect();
        p.sort_unstable();
        p.dedup();
        p
    }

    /// The curve as CSV, one row per point.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let _ = w.write_record([
            "arm",
            "examples",
            "model_examples",
            "tasks",
            "rules",
            "compared",
            "proj_failures",
            "default_s",
            "proj_s",
            "gain_percent",
            "gain_lower",
            "gain_upper",
            "p",
        ]);
        for r in &self.rows {
            let _ = w.write_record([
                r.arm.name().to_owned(),
                r.examples.to_string(),
                r.model_examples.to_string(),
                r.tasks.to_string(),
                r.rules.map_or(String::new(), |n| n.to_string()),
                r.compared.to_string(),
                r.failures.to_string(),
                format!("{:.3}", r.default_seconds),
                format!("{:.3}", r.proj_seconds),
                format!("{:.2}", r.gain),
                format!("{:.2}", r.gain_lower),
                format!("{:.2}", r.gain_upper),
                format!("{:.4}", r.p),
            ]);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// A Markdown report: the table and the answer.
    pub fn to_markdown(&self) -> String {
        let mut s = format!(
            "# Learning curve: {}\n\nPROJ's gain over DEFAULT on the tour of {} tasks ({} runs, \
             seed {}) by the examples learned from. Offline: RANDOM collection, the model fitted \
             on the first n examples. Online: PROJ exploring by {} (ε = {}) while working, \
             refitted every {} \
             examples ({} robot s per example), the model in use when the robot had n examples. \
             p: randomized paired t-test, one-sided, P(PROJ not really faster than DEFAULT).\n\n\
             | arm | examples | model fitted on | tasks worked | rules | DEFAULT s/task | PROJ s/task | gain % [95 %] | p |\n\
             |---|---|---|---|---|---|---|---|---|\n",
            self.experiment,
            self.tour_tasks,
            self.runs,
            self.seed,
            self.explore_by,
            self.explore,
            self.refit_every,
            self.seconds_per_example
        );
        for r in &self.rows {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.1} [{:.1}, {:.1}] | {:.4} |\n",
                r.arm.name(),
                r.examples,
                r.model_examples,
                r.tasks,
                r.rules.map_or("–".into(), |n| n.to_string()),
                r.default_seconds,
                r.proj_seconds,
                r.gain,
                r.gain_lower,
                r.gain_upper,
                r.p
            ));
        }
        s.push_str(&format!(
            "\nOnline work: {} tasks, {} examples, {} decisions ({} explored), {:.0} robot s, {} \
             refits.\n\n",
            self.online_tasks,
            self.online_examples,
            self.online_decisions,
            self.online_explored,
            self.online_seconds,
            self.refits.len()
        ));
        let stretches: Vec<String> = self
            .explored_by_stretch()
            .iter()
            .filter(|(_, _, d, _)| *d > 0)
            .map(|(a, b, d, e)| format!("{a}–{b}: {:.1} % of {d}", 100.0 * *e as f64 / *d as f64))
            .collect();
        if !stretches.is_empty() {
            s.push_str(&format!(
                "Decisions explored while the robot learned its examples (by {}): {}.\n\n",
                self.explore_by,
                stretches.join("; ")
            ));
        }
        s.push_str(&match self.online_significant_from() {
            Some(r) => format!(
                "Online PROJ beats DEFAULT significantly (p < {}) from {} examples on, after {} \
                 tasks of ordinary work (its model then fitted on {}).\n",
                self.alpha, r.examples, r.tasks, r.model_examples
            ),
            None => format!(
                "Online PROJ does not beat DEFAULT significantly (p < {}) at every point from \
                 some point on within these points.\n",
                self.alpha
            ),
        });
        s
    }
}

/// One model to evaluate, and where it came from.
struct Model {
    tree: Option<Arc<ModelTree>>,
    examples: usize,
    rules: Option<usize>,
}

/// Measures the learning curve of `config` (an experiment file).
pub fn learning_curve(
    config: &ExperimentConfig,
    opts: &CurveOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Curve, ExperimentError> {
    let scenario = experiment_scenario(config)?;
    let tour = tour(config, &scenario)?;
    let mut closed = tour.clone();
    closed.push(tour[0]);
    scenario.check_sequence(&closed)?;
    let runs = opts.runs.unwrap_or(config.evaluate.runs).max(1);
    let max = opts.points.iter().copied().max().unwrap_or(0);
    let params = config.model_params().seed(derive_seed(config.seed, 2));
    let fit = |rows: &[Example]| -> Result<Model, ExperimentError> {
        if rows.len() < 10 {
            return Ok(Model {
                tree: None,
                examples: 0,
                rules: None,
            });
        }
        let tree = params.fit(&examples_dataset(rows)?)?;
        Ok(Model {
            rules: Some(tree.n_leaves()),
            tree: Some(Arc::new(tree)),
            examples: rows.len(),
        })
    };

    // Offline: the experiment's collection, its first n examples.
    progress(&format!(
        "offline: collecting {max} examples with RANDOM expansions"
    ));
    let collection = collect(
        &scenario,
        &CollectOptions {
            examples: max,
            seed: derive_seed(config.seed, 1),
            tasks_per_episode: config.collect.tasks_per_episode,
            goals: tour.clone(),
            ..CollectOptions::default()
        },
        |_| {},
    )?;
    let offline: Vec<Example> = collection
        .examples
        .iter()
        .zip(&collection.episodes_of)
        .map(|(a, &e)| Example::of(a, e))
        .collect();
    let tasks_in = |rows: &[Example]| {
        rows.iter()
            .map(|r| (r.episode, r.task))
            .collect::<std::collections::BTreeSet<_>>()
            .len()
    };
    let mut models: Vec<(Arm, usize, usize, Model)> = Vec::new();
    for &n in &opts.points {
        let rows = &offline[..n.min(offline.len())];
        models.push((Arm::Offline, n, tasks_in(rows), fit(rows)?));
    }

    // Online: one robot working episode after episode, learning as it goes.
    progress(&format!(
        "online: working with PROJ (exploring by {}, ε = {}) until it has {max} examples",
        opts.explore_by, opts.explore
    ));
    let stream = derive_seed(config.seed, 5);
    let online_config = OnlineConfig {
        refit_every: opts.refit_every,
        explore: opts.explore,
        explore_by: opts.explore_by,
        seconds_per_example: opts.seconds_per_example,
        seed: derive_seed(stream, 1),
        params: params.clone(),
    };
    let handle = OnlineLearner::new(
        PolicySpec::Proj(None),
        &scenario.world,
        online_config,
        Vec::new(),
        0,
    )
    .map_err(Box::new)?
    .into_handle();
    let mut clock = Duration::ZERO;
    let mut task_ends: Vec<f64> = Vec::new();
    let mut episode = 0u64;
    loop {
        let have = handle.lock().examples().len();
        if have >= max || episode > 100_000 {
            break;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(stream, 3 * episode + 2));
        let seq: Vec<usize> =
            random_sequence(tour.len(), config.collect.tasks_per_episode + 1, &mut rng)
                .into_iter()
                .map(|i| tour[i])
                .collect();
        handle.lock().begin_episode(episode, clock);
        let policy: Box<dyn ExpansionPolicy> = Box::new(handle.clone());
        let result = run_mission(
            &scenario,
            &seq,
            policy,
            derive_seed(stream, 3 * episode + 3),
            &MissionOptions::reports_only(),
            |_| {},
        )?;
        task_ends.extend(result.reports.iter().map(|r| clock.as_secs_f64() + r.ended));
        // The next episode starts a control period after this one ended.
        clock += Duration::from_secs_f64(result.seconds + scenario.world.config().control_period);
        handle.lock().take_new();
        episode += 1;
        let (examples, refits) = {
            let l = handle.lock();
            (l.examples().len(), l.refits().len())
        };
        progress(&format!(
            "online: {} tasks, {examples} examples, {refits} refits",
            task_ends.len()
        ));
    }
    let learner = handle.lock();
    for &n in &opts.points {
        let times = learner.learned_at();
        let at = match n {
            0 => f64::NEG_INFINITY,
            n => times
                .get(n - 1)
                .or(times.last())
                .copied()
                .unwrap_or(f64::NEG_INFINITY),
        };
        let in_use = learner
            .refits()
            .iter()
            .rev()
            .find(|r| r.swapped.is_some_and(|t| t <= at) && r.tree.is_some());
        let model = match in_use {
            Some(r) => Model {
                tree: r.tree.clone(),
                examples: r.examples,
                rules: r.rules,
            },
            None => Model {
                tree: None,
                examples: 0,
                rules: None,
            },
        };
        let tasks = task_ends.iter().filter(|&&t| t <= at).count();
        models.push((Arm::Online, n, tasks, model));
    }
    let (decisions, explored) = learner.decisions();
    let refits = learner.refits().to_vec();
    let online_examples = learner.examples().len();
    drop(learner);

    // Evaluation: DEFAULT once, each distinct model once, every run, in parallel.
    let mut distinct: Vec<Arc<ModelTree>> = Vec::new();
    for (_, _, _, m) in &models {
        if let Some(t) = &m.tree
            && !distinct.iter().any(|d| Arc::ptr_eq(d, t))
        {
            distinct.push(Arc::clone(t));
        }
    }
    progress(&format!(
        "evaluating DEFAULT and {} models, {runs} runs of {} tasks each",
        distinct.len(),
        tour.len()
    ));
    let jobs: Vec<(Option<usize>, usize)> = std::iter::once(None)
        .chain((0..distinct.len()).map(Some))
        .flat_map(|m| (0..runs).map(move |r| (m, r)))
        .collect();
    let driven: Vec<Result<Vec<TaskReport>, ExperimentError>> = jobs
        .par_iter()
        .map(|&(m, r)| {
            let seed = derive_seed(config.seed, 1000 + r as u64);
            let (spec, cost): (PolicySpec, Option<Arc<dyn CostModel>>) = match m {
                None => (PolicySpec::Default, None),
                Some(i) => (
                    PolicySpec::Proj(None),
                    Some(Arc::new(LearnedModel::from_tree(
                        (*distinct[i]).clone(),
                        "learning curve",
                    )?)),
                ),
            };
            let policy = spec
                .build(
                    &scenario.world,
                    derive_seed(seed, 7),
                    cost,
                    ProjectionMode::Synchronous,
                )
                .map_err(|source| ExperimentError::Policy {
                    method: spec,
                    source,
                })?;
            Ok(tour_reports(&scenario, &closed, policy, seed)?)
        })
        .collect();
    let driven: Vec<Vec<TaskReport>> = driven.into_iter().collect::<Result<_, _>>()?;
    let of = |m: Option<usize>| -> Vec<&Vec<TaskReport>> {
        let k = m.map_or(0, |i| i + 1);
        driven[k * runs..(k + 1) * runs].iter().collect()
    };
    let default = of(None);
    let rc = RandomizedConfig {
        resamples: config.stats.resamples,
        seed: derive_seed(config.seed, 3),
        ..RandomizedConfig::default()
    };
    let boot = Bootstrap {
        resamples: config.stats.resamples,
        seed: derive_seed(config.seed, 3),
    };
    let mut rows = Vec::new();
    for (arm, n, tasks, m) in &models {
        let proj = match &m.tree {
            None => default.clone(),
            Some(t) => of(Some(
                distinct
                    .iter()
                    .position(|d| Arc::ptr_eq(d, t))
                    .expect("listed"),
            )),
        };
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut failures = 0;
        for (dr, pr) in default.iter().zip(&proj) {
            // A task the mission never reported (it ended first) failed, as in experiments.
            failures += pr.iter().filter(|t| !t.outcome.is_done()).count() + tour.len() - pr.len();
            for (d, p) in dr.iter().zip(pr.iter()) {
                if d.outcome.is_done() && p.outcome.is_done() {
                    a.push(d.seconds);
                    b.push(p.seconds);
                }
            }
        }
        let gain = improvement_percent(&a, &b, config.stats.confidence, &boot)?;
        let test = randomized_paired_test(&b, &a, &rc)?;
        rows.push(CurveRow {
            arm: *arm,
            examples: *n,
            model_examples: m.examples,
            tasks: *tasks,
            rules: m.rules,
            compared: a.len(),
            failures,
            default_seconds: crate::stats::mean(&a),
            proj_seconds: crate::stats::mean(&b),
            gain: gain.estimate,
            gain_lower: gain.lower,
            gain_upper: gain.upper,
            p: test.p_less,
        });
    }
    Ok(Curve {
        experiment: config.name.clone(),
        seed: config.seed,
        runs,
        tour_tasks: tour.len(),
        alpha: config.stats.alpha,
        refit_every: opts.refit_every,
        explore: opts.explore,
        explore_by: opts.explore_by,
        seconds_per_example: opts.seconds_per_example,
        rows,
        online_tasks: task_ends.len(),
        online_examples,
        online_decisions: decisions,
        online_explored: explored,
        online_seconds: clock.as_secs_f64(),
        refits,
        default_failures: default
            .iter()
            .map(|r| r.iter().filter(|t| !t.outcome.is_done()).count() + tour.len() - r.len())
            .sum(),
    })
}

/// The task reports of one drive of the closed tour.
fn tour_reports(
    scenario: &Scenario,
    closed: &[usize],
    policy: Box<dyn ExpansionPolicy>,
    seed: u64,
) -> Result<Vec<TaskReport>, crate::mission::MissionError> {
    let result = run_mission(
        scenario,
        closed,
        policy,
        seed,
        &MissionOptions::reports_only(),
        |_| {},
    )?;
    Ok(result.reports)
}

/// The curve's picture: the gain against the examples (log scale), one line per arm; filled
/// points are significant at `alpha`. Points at 0 examples (no model) are in the table only.
pub fn curve_png(curve: &Curve) -> Result<Vec<u8>, appeal_viz::VizError> {
    let series: Vec<(String, Vec<appeal_viz::CurvePoint>)> = [Arm::Offline, Arm::Online]
        .iter()
        .map(|&arm| {
            (
                arm.label().to_owned(),
                curve
                    .rows
                    .iter()
                    .filter(|r| r.arm == arm && r.examples > 0)
                    .map(|r| appeal_viz::CurvePoint {
                        x: r.examples as f64,
                        y: r.gain,
                        lo: r.gain_lower,
                        hi: r.gain_upper,
                        significant: r.p < curve.alpha,
                    })
                    .collect(),
            )
        })
        .collect();
    let title = format!(
        "{}: PROJ's gain over DEFAULT by examples learned from ({} runs)",
        curve.experiment, curve.runs
    );
    let img = appeal_viz::learning_curve_chart(
        &title,
        "examples learned from (log scale)",
        "gain over DEFAULT, % (filled: p < alpha)",
        &series,
        (900, 600),
    )?;
    appeal_viz::png_bytes(&img)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_curve_has_both_arms_and_what_each_point_used() {
        let config = ExperimentConfig::parse(
            r#"
name = "tiny"
seed = 4
[scenario]
tour = ["g0", "g2"]
[collect]
examples = 40
tasks_per_episode = 2
[evaluate]
methods = ["default", "proj"]
runs = 2
[stats]
resamples = 99
"#,
            std::path::Path::new("tiny.toml"),
        )
        .unwrap();
        let opts = CurveOptions {
            points: vec![0, 12, 30],
            runs: None,
            refit_every: 10,
            explore: 0.2,
            explore_by: ExploreBy::Thompson,
            seconds_per_example: 0.01,
        };
        let curve = learning_curve(&config, &opts, &|_| {}).unwrap();
        assert_eq!(curve.rows.len(), 6);
        assert!(curve.online_examples >= 30 && curve.online_tasks > 0);
        assert!(!curve.refits.is_empty());
        assert_eq!(curve.refits[0].examples, 10);
        for r in &curve.rows {
            // No model: PROJ is DEFAULT, the same tours, no gain.
            if r.model_examples == 0 {
                assert_eq!((r.gain, r.proj_seconds), (0.0, r.default_seconds), "{r:?}");
            }
            assert!(r.model_examples <= r.examples, "{r:?}");
            assert!((0.0..=1.0).contains(&r.p) && r.compared > 0);
        }
        // Offline at n is fitted on n; online at 30 uses a model fitted on fewer (refits every
        // 10, in use only once ready).
        let at = |arm, n| {
            curve
                .rows
                .iter()
                .find(|r| r.arm == arm && r.examples == n)
                .unwrap()
        };
        assert_eq!(at(Arm::Offline, 30).model_examples, 30);
        let online = at(Arm::Online, 30);
        assert!((10..30).contains(&online.model_examples), "{online:?}");
        assert!(at(Arm::Online, 12).tasks <= online.tasks);
        // The explored decisions, stretch by stretch, add up to all of them.
        let stretches = curve.explored_by_stretch();
        assert_eq!(
            stretches.iter().map(|s| (s.0, s.1)).collect::<Vec<_>>(),
            [(0, 12), (12, 30)]
        );
        let (d, e) = stretches
            .iter()
            .fold((0, 0), |(d, e), s| (d + s.2, e + s.3));
        assert!(d <= curve.online_decisions && e <= curve.online_explored);
        assert!(curve.to_markdown().contains("Decisions explored while"));
        let csv = curve.to_csv();
        assert!(csv.starts_with("arm,examples,model_examples,tasks,"));
        assert_eq!(csv.lines().count(), 7);
        assert!(!curve_png(&curve).unwrap().is_empty());
    }
}
