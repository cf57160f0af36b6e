//! PROJ and PROJ(k) as an expansion policy, synchronous or projecting while the robot drives.
//!
//! Synchronous: the search runs when MDPgoto is expanded and the robot stands still while it
//! "computes" — its nodes × [`ProjectionConfig::seconds_per_node`] of robot time.
//!
//! Background (deterministic) and asynchronous (a thread, wall clock) share one decision code:
//! when MDPgoto is expanded, the policy answers at once — the next step of the plan the last
//! answer found if the robot stands where that plan expected, else the default — and asks for a
//! projection from the robot's state then. While the ApproachPoint runs, [`ExpansionPolicy::poll`]
//! looks for the answer: the background mode computes it at the decision but lets it arrive only
//! when the robot clock has passed the decision's time plus its cost (so the same seed gives the
//! same swaps); the asynchronous mode takes it from its worker thread when the thread is done. If
//! the answer's best plan starts with another expansion and is predicted to save at least
//! [`ProjectionConfig::swap_gain`] over keeping the running step, the running ApproachPoint is
//! swapped for that expansion, expanded from where the robot is by then.

use super::backend::{LocalProjector, ProjectedBy, Projector};
use super::search::{
    ProjectionAnswer, ProjectionConfig, ProjectionProblem, ProjectionResult, answer,
};
use super::worker::{Request, Worker};
use crate::cost_model::CostModel;
use crate::expansion::{
    Choice, ExpansionPolicy, PolicyStats, ProjectionSummary, Running, Situation, Swap,
};
use crate::world::World;
use appeal_core::Vec2;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// When the projection runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProjectionMode {
    /// When MDPgoto is expanded, from the robot's actual state; the robot stands still for the
    /// search's robot-time cost. Deterministic. The paper's PROJ and PROJ(k).
    Synchronous,
    /// While the robot drives, with the search's cost in robot time computed from its node count:
    /// deterministic, for experiments and tests (`proj:async`).
    Background,
    /// While the robot drives, on a worker thread against the wall clock (for the web and a real
    /// robot); the control loop never waits for it. Not reproducible: answers arrive when the
    /// thread is done.
    Asynchronous,
}

/// How far (m) the robot may stand from where the last answer's plan expected the next decision
/// before the plan's next step counts as stale and is not used.
const STALE_DISTANCE: f64 = 0.5;

/// A projection asked for at a decision, for the ApproachPoint then started.
struct Job {
    id: u64,
    asked: Duration,
    goal: Vec2,
    /// The expansion the decision took: the running step the answer is compared with.
    keep: usize,
    /// Background mode: the answer, computed at the decision, and when it arrives.
    inline: Option<(ProjectionAnswer, Duration, u64)>,
}

/// The next step of the last answer's plan: expansion `index` when the robot stands at `at`.
struct Stub {
    at: Vec2,
    goal: Vec2,
    index: usize,
    summary: ProjectionSummary,
}

/// Plan projection with a cost model: PROJ (no horizon) or PROJ(k).
pub struct ProjectionPolicy {
    model: Arc<dyn CostModel>,
    config: ProjectionConfig,
    mode: ProjectionMode,
    worker: Option<Worker>,
    job: Option<Job>,
    stub: Option<Stub>,
    /// The expansion a swap asked for, for the decision that comes right after it.
    forced: Option<(Vec2, usize, ProjectionSummary)>,
    /// Where synchronous searches run.
    projector: Box<dyn Projector>,
    next_id: u64,
    stats: PolicyStats,
}

impl ProjectionPolicy {
    /// A projecting policy. Asynchronous mode needs the world to hand to its worker thread.
    pub fn new(
        model: Arc<dyn CostModel>,
        config: ProjectionConfig,
        mode: ProjectionMode,
        world: &Arc<World>,
    ) -> std::io::Result<Self> {
        let worker = match mode {
            ProjectionMode::Asynchronous => {
                Some(Worker::spawn(Arc::clone(world), Arc::clone(&model))?)
            }
            _ => None,
        };
        Ok(ProjectionPolicy {
            model,
            config,
            mode,
            worker,
            job: None,
            stub: None,
            forced: None,
            projector: Box::new(LocalProjector),
            next_id: 0,
            stats: PolicyStats::default(),
        })
    }

    /// Runs the synchronous searches through `projector` (e.g. a remote service) instead of in
    /// this process.
    pub fn with_projector(mut self, projector: Box<dyn Projector>) -> Self {
        self.projector = projector;
        self
    }

    fn summary(result: &ProjectionResult, micros: u64, charged: f64) -> ProjectionSummary {
        ProjectionSummary {
            predicted_total: result.total,
            predicted_default: result.default_total,
            nodes: result.nodes,
            sequence: result.sequence.clone(),
            step_predictions: result.step_predictions.clone(),
            waypoints: result.waypoints.clone(),
            micros,
            charged,
        }
    }

    fn default_index(s: &Situation<'_>) -> usize {
        s.world.config().default_index().min(s.candidates.len() - 1)
    }

    fn problem<'a>(&'a self, s: &Situation<'a>) -> ProjectionProblem<'a> {
        ProjectionProblem {
            world: s.world,
            model: &*self.model,
            path: s.path,
            goal: s.goal,
            s0: 0.0,
            theta0: s.pose.theta,
            config: self.config,
        }
    }

    /// Synchronous: search now; the robot stands still for its cost.
    fn choose_now(&mut self, s: &Situation<'_>) -> Choice {
        let started = Instant::now();
        // Built field by field (not `self.problem`): the projector is borrowed mutably beside it.
        let problem = ProjectionProblem {
            world: s.world,
            model: &*self.model,
            path: s.path,
            goal: s.goal,
            s0: 0.0,
            theta0: s.pose.theta,
            config: self.config,
        };
        let projected = self.projector.project(&problem);
        match projected.by {
            ProjectedBy::Local => {}
            ProjectedBy::Remote => self.stats.remote += 1,
            ProjectedBy::Fallback => self.stats.fallback += 1,
        }
        // The same answer `answer(problem, None)` gives: nothing is kept, so no keep cost.
        let found = ProjectionAnswer {
            nodes: projected.result.as_ref().map_or(0, |r| r.nodes),
            best: projected.result,
            keep_total: None,
        };
        let micros = started.elapsed().as_micros() as u64;
        self.stats.searches += 1;
        self.stats.micros.push(micros);
        self.stats.nodes += found.nodes as u64;
        match found.best {
            Some(r) => {
                let charged = r.nodes as f64 * self.config.seconds_per_node;
                Choice {
                    index: r.first().unwrap_or_else(|| Self::default_index(s)),
                    projection: Some(Self::summary(&r, micros, charged)),
                }
            }
            None => Choice::plain(Self::default_index(s)),
        }
    }

    /// Background modes: answer at once, and ask for a projection of the step now started.
    fn choose_driving(&mut self, s: &Situation<'_>) -> Choice {
        if self.job.take().is_some() {
            // Its ApproachPoint ended before the answer came.
            self.stats.late += 1;
        }
        let here = s.pose.position();
        let forced = self.forced.take().filter(|f| f.0 == s.goal);
        let choice = if let Some((_, index, summary)) = forced {
            Choice {
                index: index.min(s.candidates.len() - 1),
                projection: Some(summary),
            }
        } else {
            match self.stub.take() {
                Some(st) if st.goal == s.goal && st.at.distance(here) <= STALE_DISTANCE => Choice {
                    index: st.index.min(s.candidates.len() - 1),
                    projection: Some(st.summary),
                },
                Some(_) => {
                    self.stats.stale += 1;
                    Choice::plain(Self::default_index(s))
                }
                None => Choice::plain(Self::default_index(s)),
            }
        };
        // A step to the goal is the last one: nothing to improve on.
        if s.candidates
            .get(choice.index)
            .is_some_and(|c| !c.reaches_goal)
        {
            self.ask(s, choice.index);
        }
        choice
    }

    fn ask(&mut self, s: &Situation<'_>, keep: usize) {
        let id = self.next_id;
        self.next_id += 1;
        let inline = match &self.worker {
            Some(worker) => {
                worker.submit(Request {
                    id,
                    path: s.path.clone(),
                    goal: s.goal,
                    s0: 0.0,
                    theta0: s.pose.theta,
                    keep,
                    config: self.config,
                });
                None
            }
            None => {
                let started = Instant::now();
                let found = answer(&self.problem(s), Some(keep));
                let micros = started.elapsed().as_micros() as u64;
                let cost =
                    Duration::from_secs_f64(found.nodes as f64 * self.config.seconds_per_node);
                Some((found, s.now + cost, micros))
            }
        };
        self.job = Some(Job {
            id,
            asked: s.now,
            goal: s.goal,
            keep,
            inline,
        });
    }

    /// The job's answer if it has arrived by `now`.
    fn arrived(&mut self, now: Duration) -> Option<(Job, ProjectionAnswer, u64)> {
        let job = self.job.as_mut()?;
        let (found, micros) = match (&self.worker, &job.inline) {
            (_, Some((_, ready, _))) if now < *ready => return None,
            (_, Some(_)) => {
                let (found, _, micros) = job.inline.take().expect("matched");
                (found, micros)
            }
            (Some(worker), None) => {
                let r = worker.take(job.id)?;
                (r.answer, r.micros)
            }
            (None, None) => return None,
        };
        let job = self.job.take().expect("checked");
        Some((job, found, micros))
    }
}

impl ExpansionPolicy for ProjectionPolicy {
    fn name(&self) -> String {
        let base = match self.config.horizon {
            None => "PROJ".into(),
            Some(k) => format!("PROJ({k})"),
        };
        match self.mode {
            ProjectionMode::Synchronous => base,
            _ => format!("{base}-ASYNC"),
        }
    }

    fn choose(&mut self, s: &Situation<'_>) -> Choice {
        self.stats.decisions += 1;
        match self.mode {
            ProjectionMode::Synchronous => self.choose_now(s),
            _ => self.choose_driving(s),
        }
    }

    fn stats(&self) -> Option<PolicyStats> {
        Some(self.stats.clone())
    }

    fn poll(&mut self, running: &Running<'_>) -> Option<Swap> {
        let (job, found, micros) = self.arrived(running.now)?;
        if job.goal != running.goal || job.keep != running.index {
            self.stats.stale += 1;
            return None;
        }
        self.stats.searches += 1;
        self.stats.nodes += found.nodes as u64;
        self.stats.micros.push(micros);
        self.stats.used += 1;
        let gain = found.gain();
        let best = found.best?;
        let first = best.first()?;
        let summary = Self::summary(&best, micros, 0.0);
        if first == job.keep {
            // Confirmed: the plan's next step is ready for the next decision.
            self.stub = match (best.sequence.get(1), best.waypoints.first()) {
                (Some(&index), Some(&at)) => Some(Stub {
                    at,
                    goal: job.goal,
                    index,
                    summary: ProjectionSummary {
                        sequence: best.sequence[1..].to_vec(),
                        step_predictions: best.step_predictions[1..].to_vec(),
                        waypoints: best.waypoints[1..].to_vec(),
                        predicted_total: best.total - best.step_predictions[0],
                        ..summary
                    },
                }),
                _ => None,
            };
            return None;
        }
        if gain < self.config.swap_gain {
            return None;
        }
        self.stats.swaps += 1;
        self.forced = Some((job.goal, first, summary));
        Some(Swap {
            from: job.keep,
            to: first,
            gain,
            asked: job.asked.as_secs_f64(),
            arrived: running.now.as_secs_f64(),
            nodes: found.nodes,
        })
    }
}
