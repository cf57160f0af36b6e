//! PROJ and PROJ(k) as an expansion policy.

use super::backend::{LocalProjector, ProjectedBy, Projector};
use super::search::{ProjectionConfig, ProjectionProblem, ProjectionResult};
use super::worker::{Request, Worker};
use crate::cost_model::CostModel;
use crate::expansion::{Choice, ExpansionPolicy, PolicyStats, ProjectionSummary, Situation};
use crate::world::World;
use std::sync::Arc;
use std::time::Instant;

/// When the projection runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProjectionMode {
    /// When MDPgoto is expanded, from the robot's actual state; the control loop waits for it.
    /// Deterministic: the same seed gives the same run. For experiments.
    Synchronous,
    /// On a worker thread, from the predicted end of the running ApproachPoint, while the robot
    /// drives; a result that is not ready when MDPgoto is expanded is not waited for (the default
    /// expansion is used and the result counted as late).
    Asynchronous,
}

/// How far (m) the robot may end from where an asynchronous projection assumed it would before
/// the result counts as stale and is not used.
const STALE_DISTANCE: f64 = 0.5;

/// Plan projection with a cost model: PROJ (no horizon) or PROJ(k).
pub struct ProjectionPolicy {
    model: Arc<dyn CostModel>,
    config: ProjectionConfig,
    worker: Option<Worker>,
    /// Where synchronous searches run.
    projector: Box<dyn Projector>,
    /// The request whose answer the next decision may use.
    pending: Option<u64>,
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
            ProjectionMode::Synchronous => None,
            ProjectionMode::Asynchronous => {
                Some(Worker::spawn(Arc::clone(world), Arc::clone(&model))?)
            }
        };
        Ok(ProjectionPolicy {
            model,
            config,
            worker,
            projector: Box::new(LocalProjector),
            pending: None,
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

    fn summary(result: &ProjectionResult, micros: u64) -> ProjectionSummary {
        ProjectionSummary {
            predicted_total: result.total,
            predicted_default: result.default_total,
            nodes: result.nodes,
            sequence: result.sequence.clone(),
            step_predictions: result.step_predictions.clone(),
            waypoints: result.waypoints.clone(),
            micros,
        }
    }

    fn default_index(s: &Situation<'_>) -> usize {
        s.world.config().default_index().min(s.candidates.len() - 1)
    }

    fn choose_now(&mut self, s: &Situation<'_>) -> Choice {
        let started = Instant::now();
        let problem = ProjectionProblem {
            world: s.world,
            model: &*self.model,
            path: s.path,
            goal: s.goal,
            s0: 0.0,
            theta0: s.pose.theta,
            config: self.config,
        };
        let answer = self.projector.project(&problem);
        match answer.by {
            ProjectedBy::Local => {}
            ProjectedBy::Remote => self.stats.remote += 1,
            ProjectedBy::Fallback => self.stats.fallback += 1,
        }
        let result = answer.result;
        let micros = started.elapsed().as_micros() as u64;
        self.stats.searches += 1;
        self.stats.micros.push(micros);
        match result {
            Some(r) => {
                self.stats.nodes += r.nodes as u64;
                Choice {
                    index: r.first().unwrap_or_else(|| Self::default_index(s)),
                    projection: Some(Self::summary(&r, micros)),
                }
            }
            None => Choice::plain(Self::default_index(s)),
        }
    }

    fn choose_from_worker(&mut self, s: &Situation<'_>) -> Choice {
        let worker = self
            .worker
            .as_ref()
            .expect("asynchronous mode has a worker");
        let answer = self.pending.take().and_then(|id| {
            let r = worker.take(id);
            if r.is_none() {
                self.stats.late += 1;
            }
            r
        });
        let choice = match answer {
            Some(r)
                if r.goal == s.goal && r.start.distance(s.pose.position()) <= STALE_DISTANCE =>
            {
                self.stats.searches += 1;
                self.stats.micros.push(r.micros);
                match r.result {
                    Some(res) => {
                        self.stats.nodes += res.nodes as u64;
                        self.stats.used += 1;
                        Choice {
                            index: res.first().unwrap_or_else(|| Self::default_index(s)),
                            projection: Some(Self::summary(&res, r.micros)),
                        }
                    }
                    None => Choice::plain(Self::default_index(s)),
                }
            }
            Some(_) => {
                self.stats.stale += 1;
                Choice::plain(Self::default_index(s))
            }
            None => Choice::plain(Self::default_index(s)),
        };
        // Project the next decision from where this ApproachPoint is predicted to end.
        if let Some(c) = s.candidates.get(choice.index).filter(|c| !c.reaches_goal) {
            let (_, theta0) = c.end_state(s.path);
            let id = self.next_id;
            self.next_id += 1;
            worker.submit(Request {
                id,
                path: s.path.clone(),
                goal: s.goal,
                s0: c.s_end,
                theta0,
                config: self.config,
            });
            self.pending = Some(id);
        }
        choice
    }
}

impl ExpansionPolicy for ProjectionPolicy {
    fn name(&self) -> String {
        match self.config.horizon {
            None => "PROJ".into(),
            Some(k) => format!("PROJ({k})"),
        }
    }

    fn choose(&mut self, s: &Situation<'_>) -> Choice {
        self.stats.decisions += 1;
        if self.worker.is_some() {
            self.choose_from_worker(s)
        } else {
            self.choose_now(s)
        }
    }

    fn stats(&self) -> Option<PolicyStats> {
        Some(self.stats.clone())
    }
}
