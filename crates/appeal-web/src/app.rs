//! Putting it together: the world model, the simulation thread and the shared state of the
//! handlers, built from [`ServeOptions`].

use crate::access::Access;
use crate::assets::{MapImages, MapInfo, MapInfoParts};
use crate::error::{ApiError, SetupError};
use crate::learning::Learning;
use crate::options::{Limits, ServeOptions};
use crate::policy::{PolicyContext, server_policy};
use crate::protocol::{MAX_SPEED, MIN_SPEED};
use crate::sim::{Action, LoopConfig, Published, Request, ServedRobot, SimLoop};
use crate::viewer::Stats;
use appeal_agent::{CostModel, ExpansionPolicy, ProjectionMode, World};
use appeal_core::Vec2;
use appeal_map::Goal;
use appeal_mdp::{Endpoint, PlanError};
use appeal_record::{RecordedRun, Recorder, RunSource, RunSpec};
use appeal_sim::SimRobot;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::Duration;
use tokio::sync::{oneshot, watch};

/// What every handler shares.
pub(crate) struct AppState {
    pub world: Arc<World>,
    pub goals: Vec<Goal>,
    pub map_info: String,
    pub images: MapImages,
    pub frames: watch::Receiver<Arc<Published>>,
    pub requests: mpsc::Sender<Request>,
    pub seed: u64,
    pub model: Option<Arc<dyn CostModel>>,
    pub projection: ProjectionMode,
    pub limits: Limits,
    pub viewers: AtomicUsize,
    pub access: Access,
    pub stats: Stats,
    /// Learning while working: every policy comes from it.
    pub learning: Option<Arc<dyn Learning>>,
}

/// What building a robot may look at: the world, the simulator's configuration, the start pose,
/// the seed and the goals to keep clear of boxes.
pub(crate) struct RobotSetup<'a> {
    pub world: &'a World,
    pub sim: &'a appeal_sim::SimConfig,
    pub start: appeal_core::Pose2,
    pub seed: u64,
    pub keep: &'a [Vec2],
}

/// The simulated robot of the options.
pub(crate) fn sim_robot(s: RobotSetup<'_>) -> Result<SimRobot, SetupError> {
    Ok(SimRobot::builder(s.world.grid(), s.sim)
        .start(s.start)
        .seed(s.seed)
        .keep_clear(s.keep)
        .build()?)
}

/// Builds the world, the robot (`robot`: the simulator, [`sim_robot`], or one elsewhere) and the
/// executive, and starts the simulation thread.
pub(crate) fn build<R: ServedRobot>(
    options: ServeOptions,
    robot: impl FnOnce(RobotSetup<'_>) -> Result<R, SetupError>,
) -> Result<Arc<AppState>, SetupError> {
    let ServeOptions {
        grid,
        map_name,
        goals,
        start,
        agent,
        sim,
        seed,
        policy,
        model,
        projection,
        speed,
        paused,
        publish_hz,
        limits,
        access,
        record,
        learning,
    } = options;
    access.check()?;
    if !(speed.is_finite() && (MIN_SPEED..=MAX_SPEED).contains(&speed)) {
        return Err(SetupError::Speed(speed));
    }
    if !(publish_hz.is_finite() && (10.0..=60.0).contains(&publish_hz)) {
        return Err(SetupError::PublishRate(publish_hz));
    }
    let agent = agent.for_robot(sim.robot.limits());
    let world = Arc::new(World::new(grid, agent.clone())?);
    world
        .costmap()
        .check_point(start.position(), Endpoint::Start)
        .map_err(|e| SetupError::Start {
            x: start.x,
            y: start.y,
            reason: e.to_string(),
        })?;
    let ctx = PolicyContext {
        world: &world,
        seed,
        model: model.as_ref(),
        mode: projection,
    };
    let expansion =
        server_policy(&policy, &ctx, learning.as_deref()).map_err(|reason| SetupError::Policy {
            name: policy.clone(),
            reason,
        })?;
    let keep: Vec<Vec2> = goals.iter().map(Goal::position).collect();
    let robot = robot(RobotSetup {
        world: &world,
        sim: &sim,
        start,
        seed,
        keep: &keep,
    })?;
    let exec = world.executive(start, expansion, seed)?;
    let images = MapImages::new(world.grid(), world.segmentation())?;
    let info = MapInfo::new(
        world.grid(),
        world.segmentation(),
        MapInfoParts {
            name: map_name,
            model: model.as_ref().map(|m| m.describe()),
            goals: &goals,
            robot_radius: sim.robot.radius,
            control_period: agent.control_period,
            expansions: &agent.expansions,
            seed,
            start,
        },
    );
    let (publisher, frames) = watch::channel(Arc::new(Published::default()));
    let config = LoopConfig {
        speed,
        paused,
        publish_period: Duration::from_secs_f64(1.0 / publish_hz),
        max_queue: limits.max_queue,
        model: model.clone(),
        learning: learning.clone(),
    };
    let recorder = record
        .map(|r| {
            let run = RecordedRun {
                run: RunSpec {
                    source: RunSource::Serve,
                    command: r.command,
                    seed,
                    policy_seed: seed,
                    policy: policy.clone(),
                    sequence: Vec::new(),
                    asynchronous: projection == ProjectionMode::Asynchronous,
                    // The page injects no faults.
                    faults: Vec::new(),
                },
                grid: world.grid().clone(),
                goals: goals.clone(),
                sim: sim.clone(),
                agent: agent.clone(),
                model: r.model,
            };
            Recorder::create(&r.path, &run, r.options)
        })
        .transpose()?;
    let sim_loop = SimLoop::new(robot, exec, config, publisher)
        .map_err(|e| SetupError::Robot(e.to_string()))?
        .recording(recorder);
    let (requests, inbox) = mpsc::channel();
    std::thread::Builder::new()
        .name("appeal-sim".into())
        .spawn(move || sim_loop.run(inbox))
        .map_err(SetupError::Thread)?;
    warm_policies(&world, &goals);
    Ok(Arc::new(AppState {
        world,
        goals,
        map_info: serde_json::to_string(&info).unwrap_or_default(),
        images,
        frames,
        requests,
        seed,
        model,
        projection,
        limits,
        viewers: AtomicUsize::new(0),
        access,
        stats: Stats::default(),
        learning,
    }))
}

/// Computes the navigation policies of the named goals in the background, so that picking one
/// on the page is answered at once.
fn warm_policies(world: &Arc<World>, goals: &[Goal]) {
    let world = Arc::clone(world);
    let points: Vec<Vec2> = goals.iter().map(Goal::position).collect();
    // Best effort: if the thread cannot start, goals are planned on first use instead.
    let _ = std::thread::Builder::new()
        .name("appeal-policies".into())
        .spawn(move || {
            for p in points {
                let _ = world.policy(p);
            }
        });
}

impl AppState {
    /// Hands an action to the simulation thread and waits for its answer.
    pub async fn act(&self, action: Action) -> Result<serde_json::Value, ApiError> {
        let (reply, answer) = oneshot::channel();
        self.requests
            .send(Request::Act { action, reply })
            .map_err(|_| ApiError::Unavailable("the simulation thread has stopped".into()))?;
        answer
            .await
            .map_err(|_| ApiError::Unavailable("the simulation thread has stopped".into()))?
    }

    /// The queued tasks in the order of least projected time (`appeal_agent::errands`: exact
    /// Held–Karp up to its limit, 2-opt beyond), each with its projected duration from the task
    /// before it and that duration's interval. Computed on a blocking thread from a snapshot of
    /// the queue; the simulation thread refuses the order if the queue changed meanwhile.
    pub async fn reorder_by_projection(self: &Arc<Self>) -> Result<Action, ApiError> {
        let Some(model) = self.model.clone() else {
            return Err(ApiError::BadPolicy(if self.learning.is_some() {
                "reordering by projected time needs a model file (--model), which a robot that \
                 learns while it works does not take: its model changes as it learns"
                    .into()
            } else {
                "reordering by projected time needs a learned cost model: start the server with \
                 --model model.json (made by `appeal learn`)"
                    .into()
            }));
        };
        let (reply, answer) = oneshot::channel();
        self.requests
            .send(Request::Queue { reply })
            .map_err(|_| ApiError::Unavailable("the simulation thread has stopped".into()))?;
        let (from, queued) = answer
            .await
            .map_err(|_| ApiError::Unavailable("the simulation thread has stopped".into()))?;
        let app = Arc::clone(self);
        tokio::task::spawn_blocking(move || {
            use appeal_agent::errands::{best_route, cost_matrix, projected_seconds};
            let stops: Vec<Vec2> = std::iter::once(from)
                .chain(queued.iter().map(|q| q.1))
                .collect();
            let config = appeal_agent::ProjectionConfig {
                horizon: None,
                ..app.world.config().projection
            };
            let cost = cost_matrix(stops.len(), |i, j| {
                projected_seconds(&app.world, &*model, config, stops[i], stops[j])
            })
            .map_err(|e| ApiError::BadGoal(format!("cannot project the queue: {e}")))?;
            let route = best_route(stops.len(), |i, j| cost[i][j], false);
            let order = route
                .order
                .windows(2)
                .map(|w| {
                    let seconds = cost[w[0]][w[1]];
                    crate::tasks::Projected {
                        id: queued[w[1] - 1].0,
                        seconds,
                        interval: model.task_interval(seconds, appeal_learn::NOMINAL),
                    }
                })
                .collect();
            Ok(Action::Reorder(order))
        })
        .await
        .map_err(|e| ApiError::Unavailable(format!("ordering the queue failed: {e}")))?
    }

    /// Checks that `goal` can be planned to, from where the robot believes it is.
    ///
    /// The policy of a new goal takes a moment to compute, so this runs on a blocking thread; the
    /// policy is cached, and the executive uses the same one when the task starts.
    pub async fn check_goal(self: &Arc<Self>, goal: Vec2) -> Result<(), ApiError> {
        if !goal.is_finite() {
            return Err(ApiError::BadField(
                "the goal's `x` and `y` must be finite numbers (metres)".into(),
            ));
        }
        let from = self.frames.borrow().estimate.position();
        let app = Arc::clone(self);
        let checked = tokio::task::spawn_blocking(move || {
            let policy = app.world.policy(goal)?;
            match policy.path_from(from) {
                Ok(_) => Ok(()),
                // The estimate grazes an obstacle (squeezing through a door): the goal itself is
                // fine, and the executive checks the path again when the task starts.
                Err(PlanError::Blocked {
                    which: Endpoint::Start,
                    ..
                }) => Ok(()),
                Err(e) => Err(e),
            }
        })
        .await
        .map_err(|e| ApiError::Unavailable(format!("goal check failed: {e}")))?;
        checked.map_err(|e| ApiError::BadGoal(format!("goal rejected: {e}")))
    }

    /// The named goal.
    pub fn goal(&self, name: &str) -> Result<&Goal, ApiError> {
        self.goals
            .iter()
            .find(|g| g.name == name)
            .ok_or_else(|| ApiError::UnknownGoal {
                name: crate::protocol::truncate(name, 40),
                known: if self.goals.is_empty() {
                    "none (start the server with --goals GOALS.yaml)".into()
                } else {
                    let names: Vec<&str> = self
                        .goals
                        .iter()
                        .take(12)
                        .map(|g| g.name.as_str())
                        .collect();
                    let more = if self.goals.len() > 12 { ", …" } else { "" };
                    format!("{}{more}", names.join(", "))
                },
            })
    }

    /// Builds the expansion policy `name` (through the learner, when the robot learns).
    pub async fn policy(
        self: &Arc<Self>,
        name: String,
    ) -> Result<Box<dyn ExpansionPolicy>, ApiError> {
        let app = Arc::clone(self);
        tokio::task::spawn_blocking(move || {
            let ctx = PolicyContext {
                world: &app.world,
                seed: app.seed,
                model: app.model.as_ref(),
                mode: app.projection,
            };
            server_policy(&name, &ctx, app.learning.as_deref())
        })
        .await
        .map_err(|e| ApiError::Unavailable(format!("policy construction failed: {e}")))?
        .map_err(ApiError::BadPolicy)
    }

    /// Registers a viewer; `None` when the limit is reached.
    pub fn join(self: &Arc<Self>) -> Option<ViewerGuard> {
        let n = self.viewers.fetch_add(1, Ordering::SeqCst);
        if n >= self.limits.max_viewers {
            self.viewers.fetch_sub(1, Ordering::SeqCst);
            return None;
        }
        Some(ViewerGuard(Arc::clone(self)))
    }
}

/// Counts a connected viewer while it lives.
pub(crate) struct ViewerGuard(Arc<AppState>);

impl Drop for ViewerGuard {
    fn drop(&mut self) {
        self.0.viewers.fetch_sub(1, Ordering::SeqCst);
    }
}
