//! The execution layer's control step: localize, monitor, expand, act.
//!
//! [`Executive::tick`] is called once per control period with the robot's newest observation
//! and returns the velocity command. In between it integrates the pose estimate, runs the running
//! elementary task of the current plan stub, reports its outcome to the HTN plan (which then tries
//! alternative expansions on failure), expands the plan lazily to the next elementary task, and
//! keeps the execution log. It never waits for anything: all planning it does per tick is bounded
//! (one MDP path extraction per expansion; policies are computed once per goal).
//!
//! Sans-IO: it never touches the robot. The run loop ([`crate::run()`]) feeds it.

use crate::config::ConfigError;
use crate::domain::{Classifier, ExpansionRecord, NavDomain, NavTask};
use crate::expansion::{ExpansionPolicy, Running};
use crate::localizer::Localizer;
use crate::log::{
    APPROACH_LOG_FORMAT, APPROACH_LOG_VERSION, ApproachRecord, TaskOutcome, TaskReport,
};
use crate::replan::{self, Route};
use crate::world::World;
use crate::world_model::WorldModel;
use appeal_behaviour::{
    ElementaryTask, MoveBackward, MoveForward, Perception, SetTarget, TaskStatus, TurnTo, Wait,
};
use appeal_core::{Failure, Observation, Pose2, Twist, Vec2};
use appeal_htn::{NodeId, Outcome, Plan, Step};
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub use crate::replan::{ReplanKind, Replanned};

/// A navigation task given by the user: go to `goal`.
#[derive(Clone, Debug, PartialEq)]
pub struct NavigationTask {
    pub id: u64,
    pub name: String,
    pub goal: Vec2,
}

/// Something the executive did in a tick, for logs, progress and the user interface.
#[derive(Clone, Debug)]
pub enum ExecEvent {
    TaskStarted {
        id: u64,
        name: String,
        goal: Vec2,
    },
    /// MDPgoto was expanded into an ApproachPoint.
    Expanded(Box<ExpansionRecord>),
    ApproachFinished(Box<ApproachRecord>),
    TaskFinished(Box<TaskReport>),
    /// The plan of the task that just ended, as it stood at the end.
    PlanFinished(Box<NavPlan>),
    /// The world model changed and the running task's policy was brought up to date.
    Replanned(Replanned),
}

/// The plan of the task being executed.
pub type NavPlan = Plan<NavTask, Failure>;

struct Active {
    task: NavigationTask,
    /// The navigation policy and the gaps shut in it.
    route: Route,
    plan: NavPlan,
    orders: HashMap<NodeId, Vec<usize>>,
    last_expansion: Option<ExpansionRecord>,
    running: Option<(NodeId, Box<dyn ElementaryTask + Send>)>,
    approach: Option<(NodeId, ApproachRecord)>,
    seq: usize,
    from: Pose2,
    started: Duration,
    deadline: Duration,
    /// The time bound the task started with; a gap shut extends the deadline up to three times it.
    bound: Duration,
    approaches: usize,
    recoveries: usize,
    distance: f64,
    /// The running ApproachPoint when the expansion policy chose it: its MDPgoto and expansion
    /// index, for projection while driving to replace.
    chosen: Option<(NodeId, usize)>,
    /// Since when MDPgoto has found the way to the goal shut by what the map lacks (it waits).
    shut_since: Option<Duration>,
}

/// MoveBackward is told of seen obstacles within its distance plus this (m) of the robot: the
/// robot's radius and its clear margin.
const BEHIND_NEAR: f64 = 0.6;

/// The execution layer of one robot.
pub struct Executive {
    world: Arc<World>,
    localizer: Box<dyn Localizer>,
    /// Chooses MDPgoto's expansions (the navigation policy is each task's, in its route).
    expansion: Box<dyn ExpansionPolicy>,
    queue: VecDeque<NavigationTask>,
    active: Option<Active>,
    pose: Pose2,
    now: Duration,
    /// Ticks in which the loop of tasks finishing at once hit its bound (diagnostic).
    saturated_ticks: u64,
    /// The plan of the task that ended last (for `plan.txt`).
    last_plan: Option<NavPlan>,
    world_model: Option<WorldModel>,
    /// Since when the localizer has been relocalizing (it found itself lost).
    relocalizing_since: Option<Duration>,
    /// Robot time synchronous projection has cost and the robot has not yet stood still for, s.
    owed: f64,
}

/// While the localizer relocalizes, the robot turns on the spot (fresh scans from every side, no
/// driving on a pose that is a guess) for at most this long before the plan goes on anyway.
const RELOCALIZE_TURN: Duration = Duration::from_secs(20);

/// How many elementary tasks may finish within one control step before the executive waits for
/// the next: bounds the work per tick when tasks end at once (e.g. a target already reached).
const MAX_TASKS_PER_TICK: usize = 8;

impl Executive {
    /// The executive of one robot. Fails only when the world model cannot be kept with the
    /// world's configuration (which `World::new` has validated already).
    pub fn new(
        world: Arc<World>,
        localizer: Box<dyn Localizer>,
        expansion: Box<dyn ExpansionPolicy>,
    ) -> Result<Self, ConfigError> {
        let config = world.config().world_model.clone();
        let world_model = match config.enabled {
            true => {
                Some(
                    WorldModel::new(world.grid(), config).map_err(|e| ConfigError::Field {
                        field: "world_model.update",
                        message: e.to_string(),
                    })?,
                )
            }
            false => None,
        };
        Ok(Executive {
            world_model,
            world,
            localizer,
            expansion,
            queue: VecDeque::new(),
            active: None,
            pose: Pose2::IDENTITY,
            now: Duration::ZERO,
            saturated_ticks: 0,
            last_plan: None,
            relocalizing_since: None,
            owed: 0.0,
        })
    }

    pub fn world(&self) -> &Arc<World> {
        &self.world
    }

    /// Adds a task to the queue; it starts when the tasks before it have ended.
    pub fn push(&mut self, task: NavigationTask) {
        self.queue.push_back(task);
    }

    /// The latest pose estimate (before the first control step: where the robot was told it
    /// starts, so a queue ordered before the robot moved starts from there).
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// The estimate before the first observation: the start pose the localizer was given.
    pub(crate) fn set_start(&mut self, start: Pose2) {
        self.pose = start;
    }

    /// Whether there is nothing to do.
    pub fn is_idle(&self) -> bool {
        self.active.is_none() && self.queue.is_empty()
    }

    /// The plan of the running task.
    pub fn plan(&self) -> Option<&NavPlan> {
        self.active.as_ref().map(|a| &a.plan)
    }

    /// The plan of the task that ended last.
    pub fn last_plan(&self) -> Option<&NavPlan> {
        self.last_plan.as_ref()
    }

    /// The running task.
    pub fn current(&self) -> Option<&NavigationTask> {
        self.active.as_ref().map(|a| &a.task)
    }

    /// The tasks waiting.
    pub fn queued(&self) -> impl Iterator<Item = &NavigationTask> {
        self.queue.iter()
    }

    /// Puts the waiting tasks in the order of `ids` (every queued task's id once); false, and
    /// nothing changed, when `ids` is not such a permutation. The running task is not touched.
    pub fn reorder(&mut self, ids: &[u64]) -> bool {
        let mut sorted: Vec<u64> = ids.to_vec();
        sorted.sort_unstable();
        let mut have: Vec<u64> = self.queue.iter().map(|t| t.id).collect();
        have.sort_unstable();
        if sorted != have {
            return false;
        }
        let mut old: Vec<NavigationTask> = self.queue.drain(..).collect();
        for id in ids {
            let k = old.iter().position(|t| t.id == *id).expect("a queued id");
            self.queue.push_back(old.swap_remove(k));
        }
        true
    }

    /// The policy choosing expansions.
    pub fn expansion_policy(&self) -> &dyn ExpansionPolicy {
        &*self.expansion
    }

    /// Replaces the expansion policy; takes effect at the next MDPgoto expansion.
    pub fn set_expansion_policy(&mut self, expansion: Box<dyn ExpansionPolicy>) {
        self.expansion = expansion;
    }

    /// Ticks in which more elementary tasks ended than one control step allows.
    pub fn saturated_ticks(&self) -> u64 {
        self.saturated_ticks
    }

    /// Cancels task `id`, running or queued. Returns whether it was found.
    pub fn cancel(&mut self, id: u64, events: &mut Vec<ExecEvent>) -> bool {
        if let Some(pos) = self.queue.iter().position(|t| t.id == id) {
            self.queue.remove(pos);
            return true;
        }
        if self.active.as_ref().is_some_and(|a| a.task.id == id) {
            let mut a = self.active.take().expect("checked");
            let _ = a.plan.cancel_all(self.now);
            self.finish(a, TaskOutcome::Cancelled, events);
            return true;
        }
        false
    }

    /// One control step: returns the velocity to command until the next one.
    pub fn tick(&mut self, obs: &Observation, events: &mut Vec<ExecEvent>) -> Twist {
        let estimate = self.localizer.update(obs);
        let moved = self.pose.position().distance(estimate.pose.position());
        self.pose = estimate.pose;
        self.now = obs.stamp;
        if let Some(a) = self.active.as_mut() {
            a.distance += moved;
        }
        // A guessed pose must not draw obstacles into the world model.
        let std_dev = match estimate.relocalizing {
            true => Some([f64::INFINITY; 3]),
            false => estimate.std_dev,
        };
        self.update_world_model(obs, std_dev, events);
        if self.active.is_none() && !self.start_next(events) {
            return Twist::STOP;
        }
        let Some(mut a) = self.active.take() else {
            return Twist::STOP;
        };
        if self.now > a.deadline {
            let _ = a.plan.cancel_all(self.now);
            self.finish(a, TaskOutcome::Failed(Failure::Timeout), events);
            return Twist::STOP;
        }
        if let Some(turn) = self.relocalize(&mut a, estimate.relocalizing, events) {
            self.active = Some(a);
            return turn;
        }
        self.swap_if_better(&mut a, events);
        let perception = Perception::new(obs, self.pose);
        let period = self.world.config().control_period;
        for _ in 0..MAX_TASKS_PER_TICK {
            if self.owed >= period / 2.0 {
                // Projecting synchronously: the robot stands still while the search runs, in
                // whole control periods, the remainder carried to the next search.
                self.owed -= period;
                self.active = Some(a);
                return Twist::STOP;
            }
            if let Some(cmd) = self.tick_running(&mut a, &perception, events) {
                self.active = Some(a);
                return cmd;
            }
            let step = {
                let mut domain = NavDomain {
                    world: &self.world,
                    nav_policy: &a.route.nav_policy,
                    pose: self.pose,
                    speed: obs.velocity.v,
                    expansion: &mut *self.expansion,
                    orders: &mut a.orders,
                    last: &mut a.last_expansion,
                    shut_since: &mut a.shut_since,
                };
                a.plan.next(&mut domain, self.now)
            };
            match step {
                Step::Execute { id, task } => {
                    self.open_approach_if_new(&mut a, id, obs, events);
                    let running = self.instantiate(&task, &a.route);
                    a.running = Some((id, running));
                }
                Step::Waiting { .. } => {
                    self.active = Some(a);
                    return Twist::STOP;
                }
                Step::Finished => {
                    self.finish(a, TaskOutcome::Done, events);
                    return Twist::STOP;
                }
                Step::Failed(f) => {
                    self.finish(a, TaskOutcome::Failed(f), events);
                    return Twist::STOP;
                }
                Step::Cancelled => {
                    self.finish(a, TaskOutcome::Cancelled, events);
                    return Twist::STOP;
                }
            }
        }
        self.saturated_ticks += 1;
        self.active = Some(a);
        Twist::STOP
    }

    /// The execution layer's reaction to a lost robot: when the localizer starts relocalizing,
    /// the running ApproachPoint (planned from a pose now known to be wrong) is dropped and the
    /// robot turns on the spot, for at most [`RELOCALIZE_TURN`], the task's deadline moving on by
    /// that time; when the localizer has its pose again, MDPgoto is expanded afresh from the new
    /// estimate with a fresh time bound for the way from there (capped, as for a shut gap, at
    /// three times the task's first bound, so the task still ends). Returns the turn command
    /// while turning.
    fn relocalize(
        &mut self,
        a: &mut Active,
        relocalizing: bool,
        events: &mut Vec<ExecEvent>,
    ) -> Option<Twist> {
        let cap = a.started + 3 * a.bound;
        match (self.relocalizing_since, relocalizing) {
            (None, false) => None,
            (None, true) => {
                self.relocalizing_since = Some(self.now);
                self.replan_from_here(a, events);
                Some(self.turn())
            }
            (Some(since), true) => {
                if self.now.saturating_sub(since) >= RELOCALIZE_TURN {
                    return None;
                }
                let dt = Duration::from_secs_f64(self.world.config().control_period);
                a.deadline = (a.deadline + dt).min(cap).max(a.deadline);
                Some(self.turn())
            }
            (Some(_), false) => {
                self.relocalizing_since = None;
                self.replan_from_here(a, events);
                let here = self.pose.position();
                if let Ok(path) = a.route.nav_policy.path_from(here) {
                    let config = self.world.config();
                    let fresh = config.task_time_base + config.task_time_per_metre * path.length();
                    let fresh = self.now + Duration::from_secs_f64(fresh);
                    a.deadline = a.deadline.max(fresh.min(cap));
                }
                None
            }
        }
    }

    /// Turning on the spot at half the top turn rate.
    fn turn(&self) -> Twist {
        Twist::new(0.0, 0.5 * self.world.behaviour().config().dwa.max_turn_rate)
    }

    /// Drops the running ApproachPoint (logged as cut short) and has MDPgoto expanded afresh.
    fn replan_from_here(&mut self, a: &mut Active, events: &mut Vec<ExecEvent>) {
        self.close_approach(a, Some(Failure::Timeout), events);
        a.running = None;
        a.last_expansion = None;
        let root = a.plan.root();
        // Not started yet (nothing expanded): nothing to throw away.
        let _ = a.plan.reexpand(root, self.now);
        a.chosen = None;
    }

    /// Projection while driving: when the expansion policy has found a better plan than the
    /// running ApproachPoint, the HTN's plan transformation throws away its MDPgoto's expansion
    /// (the ApproachPoint, its running elementary task, the MDPgoto after it) and has MDPgoto
    /// expanded afresh from where the robot is — by the swap's expansion. The replaced
    /// ApproachPoint is logged with the swap.
    fn swap_if_better(&mut self, a: &mut Active, events: &mut Vec<ExecEvent>) {
        let Some((goto, index)) = a.chosen else {
            return;
        };
        let running = Running {
            world: &self.world,
            goal: a.route.goal,
            pose: self.pose,
            now: self.now,
            index,
        };
        let Some(swap) = self.expansion.poll(&running) else {
            return;
        };
        if a.plan.reexpand(goto, self.now).is_err() {
            return;
        }
        // Halted: the elementary task of the new ApproachPoint commands from this tick on.
        a.running = None;
        if let Some((_, record)) = a.approach.as_mut() {
            record.swapped = Some(swap);
        }
        self.close_approach_if_settled(a, events);
    }

    /// Ticks the running elementary task: its command while it runs; when it ended, its outcome
    /// goes to the plan (after shutting the gap it failed in) and `None` is returned.
    fn tick_running(
        &mut self,
        a: &mut Active,
        perception: &Perception<'_>,
        events: &mut Vec<ExecEvent>,
    ) -> Option<Twist> {
        let (id, task) = a.running.as_mut()?;
        let id = *id;
        let waiting = task.name() == "Wait";
        let outcome = match task.tick(self.world.behaviour(), perception) {
            TaskStatus::Running(cmd) => {
                if waiting {
                    // Waiting for a shut way is not the robot's slowness: the time bound moves on
                    // (up to three times the first, so the task still ends).
                    let dt = Duration::from_secs_f64(self.world.config().control_period);
                    let cap = a.started + 3 * a.bound;
                    a.deadline = (a.deadline + dt).min(cap).max(a.deadline);
                }
                return Some(cmd);
            }
            TaskStatus::Done => Outcome::Done,
            TaskStatus::Failed(f) => Outcome::Failed(f),
        };
        a.running = None;
        if waiting {
            self.replan_after_wait(a, events);
        }
        // A Timeout too (regression `a_gap_the_robot_ran_out_of_time_in_is_shut`).
        if matches!(
            outcome,
            Outcome::Failed(Failure::Blocked | Failure::Stuck | Failure::Timeout)
        ) {
            self.shut_gap_ahead(a, events);
        }
        // The plan asked for this task, so reporting it cannot be out of order.
        let _ = a.plan.report(id, outcome, self.now);
        self.close_approach_if_settled(a, events);
        None
    }

    /// The behaviour-layer task for an elementary navigation task. SetTarget's local planning
    /// keeps out of the gaps this task has shut (the scan shows them open); MoveBackward is told
    /// what the world model saw behind the robot, where its laser cannot.
    fn instantiate(&self, task: &NavTask, route: &Route) -> Box<dyn ElementaryTask + Send> {
        let grid = self.world.grid();
        match *task {
            NavTask::SetTarget { target, precision } => {
                let shut = route.shut_cells().map(|c| grid.to_world(c)).collect();
                Box::new(SetTarget::new(target, precision).keep_out(shut))
            }
            NavTask::TurnTo { point } => Box::new(TurnTo::new(point)),
            NavTask::MoveForward { distance } => Box::new(MoveForward::new(distance)),
            NavTask::Wait { seconds } => Box::new(Wait::new(seconds)),
            NavTask::MoveBackward { distance } => {
                let here = self.pose.position();
                let seen = self
                    .world_model
                    .as_ref()
                    .map(|wm| wm.obstacles())
                    .unwrap_or_default()
                    .into_iter()
                    .map(|c| grid.to_world(c))
                    .filter(|w| w.distance(here) <= distance + BEHIND_NEAR)
                    .collect();
                Box::new(MoveBackward::new(distance).known_obstacles(seen))
            }
            // The HTN executor only hands out elementary tasks.
            NavTask::MdpGoto { .. } | NavTask::ApproachPoint { .. } => {
                unreachable!("compound task {task} handed out for execution")
            }
        }
    }

    /// Integrates the scan into the world model and replans the running task around what changed.
    fn update_world_model(
        &mut self,
        obs: &Observation,
        std_dev: Option<[f64; 3]>,
        events: &mut Vec<ExecEvent>,
    ) {
        let Some(wm) = self.world_model.as_mut() else {
            return;
        };
        let footprint = self.world.behaviour().config().dwa.robot_radius;
        let changes = wm.observe(obs.stamp, self.pose, std_dev, &obs.scan, footprint);
        let Some(a) = self.active.as_mut() else {
            return;
        };
        let started = Instant::now();
        let clear = wm.take_clear(obs.stamp);
        let here = self.pose.position();
        if let Some(mut r) =
            replan::after_changes(&self.world, &mut a.route, wm, changes.as_ref(), clear, here)
        {
            r.micros = started.elapsed().as_micros() as u64;
            events.push(ExecEvent::Replanned(r));
        }
    }

    /// After a Wait for a shut way: the policy is computed again from the static map's with what
    /// the world model holds now (and the gaps still shut), so MDPgoto plans with what the robot
    /// saw while it stood.
    fn replan_after_wait(&mut self, a: &mut Active, events: &mut Vec<ExecEvent>) {
        let Some(wm) = self.world_model.as_ref() else {
            return;
        };
        let started = Instant::now();
        let here = self.pose.position();
        if let Some(mut r) = replan::after_changes(&self.world, &mut a.route, wm, None, true, here)
        {
            r.micros = started.elapsed().as_micros() as u64;
            events.push(ExecEvent::Replanned(r));
        }
    }

    /// After SetTarget failed: shuts the gaps ahead it could not get through (see
    /// [`replan::shut_gap_ahead`]). The other way may be far longer: the time bound starts
    /// afresh for it from here, up to three times the task's first bound, so a task still ends.
    fn shut_gap_ahead(&mut self, a: &mut Active, events: &mut Vec<ExecEvent>) {
        let Some(wm) = self.world_model.as_ref() else {
            return;
        };
        let started = Instant::now();
        let seen = wm.obstacles();
        let here = self.pose.position();
        let Some(mut gap) = replan::shut_gap_ahead(&self.world, &mut a.route, &seen, here) else {
            return;
        };
        if let Some(way) = gap.way {
            let config = self.world.config();
            let fresh = config.task_time_base + config.task_time_per_metre * way;
            let cap = a.started + 3 * a.bound;
            let fresh = self.now + Duration::from_secs_f64(fresh);
            a.deadline = a.deadline.max(fresh.min(cap));
        }
        gap.replanned.micros = started.elapsed().as_micros() as u64;
        events.push(ExecEvent::Replanned(gap.replanned));
    }

    /// Starts the next queued task; false when there is none.
    fn start_next(&mut self, events: &mut Vec<ExecEvent>) -> bool {
        while let Some(task) = self.queue.pop_front() {
            let here = self.pose.position();
            let checked = self
                .world
                .policy(task.goal)
                .and_then(|p| p.path_from(here).map(|path| (p, path.length())));
            // Obstacles the world model already knows apply to the new task's policy too.
            let known = self
                .world_model
                .as_ref()
                .map(|w| w.obstacles())
                .unwrap_or_default();
            let checked = checked.map(|(p, length)| {
                if known.is_empty() {
                    return (p, length);
                }
                let mut own = (*p).clone();
                match own.add_obstacles(&known) {
                    Ok(_) if own.path_from(here).is_ok() => (Arc::new(own), length),
                    _ => (p, length),
                }
            });
            match checked {
                Ok((policy, length)) => {
                    let config = self.world.config();
                    let bound = config.task_time_base + config.task_time_per_metre * length;
                    events.push(ExecEvent::TaskStarted {
                        id: task.id,
                        name: task.name.clone(),
                        goal: task.goal,
                    });
                    let plan = Plan::new(&Classifier, NavTask::MdpGoto { goal: task.goal });
                    let route = Route {
                        goal: task.goal,
                        nav_policy: policy,
                        shut: Vec::new(),
                    };
                    self.active = Some(Active {
                        task,
                        route,
                        plan,
                        orders: HashMap::new(),
                        last_expansion: None,
                        running: None,
                        approach: None,
                        seq: 0,
                        from: self.pose,
                        started: self.now,
                        deadline: self.now + Duration::from_secs_f64(bound),
                        bound: Duration::from_secs_f64(bound),
                        approaches: 0,
                        recoveries: 0,
                        distance: 0.0,
                        chosen: None,
                        shut_since: None,
                    });
                    return true;
                }
                Err(e) => {
                    let report = TaskReport {
                        id: task.id,
                        name: task.name,
                        from: self.pose,
                        goal: task.goal,
                        started: self.now.as_secs_f64(),
                        ended: self.now.as_secs_f64(),
                        seconds: 0.0,
                        outcome: TaskOutcome::Rejected(e.to_string()),
                        approaches: 0,
                        recoveries: 0,
                        distance: 0.0,
                        end_pose: self.pose,
                    };
                    events.push(ExecEvent::TaskFinished(Box::new(report)));
                }
            }
        }
        false
    }

    /// When the plan's next elementary task belongs to an ApproachPoint not yet in the log, opens
    /// its record.
    fn open_approach_if_new(
        &mut self,
        a: &mut Active,
        id: NodeId,
        obs: &Observation,
        events: &mut Vec<ExecEvent>,
    ) {
        let Some(parent) = a.plan.get(id).and_then(|n| n.parent()) else {
            return;
        };
        if a.approach.as_ref().is_some_and(|(p, _)| *p == parent) {
            return;
        }
        // The previous ApproachPoint has settled inside the plan's expansion step (it failed and
        // its MDPgoto moved on to another expansion): log it before the new one opens.
        self.close_approach(a, Some(Failure::Blocked), events);
        let Some(exp) = a.last_expansion.take() else {
            return;
        };
        let predicted = exp
            .choice
            .as_ref()
            .and_then(|c| c.projection.as_ref())
            .and_then(|p| p.step_predictions.first().copied());
        let path = truncated_path(&exp);
        let record = ApproachRecord {
            format: APPROACH_LOG_FORMAT.into(),
            version: APPROACH_LOG_VERSION,
            task: a.task.id,
            seq: a.seq,
            policy: self.expansion.name(),
            start_time: obs.stamp.as_secs_f64(),
            start_pose: exp.pose,
            start_speed: exp.speed,
            expansion: exp.chosen.distance,
            goto_attempt: exp.attempt,
            target: exp.chosen.target,
            precision: exp.chosen.precision,
            path,
            s_end: exp.chosen.s_end,
            features: exp.features,
            predicted,
            methods: Vec::new(),
            duration: 0.0,
            failure: None,
            end_pose: exp.pose,
            swapped: None,
        };
        if exp.attempt > 0 {
            a.recoveries += 1;
        }
        a.chosen = exp
            .choice
            .as_ref()
            .filter(|_| exp.attempt == 0)
            .map(|_| (exp.node, exp.chosen.index));
        let charged = exp
            .choice
            .as_ref()
            .and_then(|c| c.projection.as_ref())
            .map_or(0.0, |p| p.charged);
        self.owed += charged;
        a.seq += 1;
        a.approaches += 1;
        events.push(ExecEvent::Expanded(Box::new(exp)));
        a.approach = Some((parent, record));
    }

    /// Closes the open ApproachPoint record when its node has settled.
    fn close_approach_if_settled(&mut self, a: &mut Active, events: &mut Vec<ExecEvent>) {
        self.close_approach(a, None, events);
    }

    /// Closes the open ApproachPoint record. Unless `cut_short` gives the failure to record for an
    /// approach that is still going (the task ended around it), only a settled one is closed.
    fn close_approach(
        &mut self,
        a: &mut Active,
        cut_short: Option<Failure>,
        events: &mut Vec<ExecEvent>,
    ) {
        let Some((node_id, _)) = a.approach.as_ref() else {
            return;
        };
        let Some(node) = a.plan.get(*node_id) else {
            return;
        };
        let failure = match (node.status().is_settled(), cut_short) {
            (true, _) => node.status().failure().copied(),
            (false, Some(f)) => Some(f),
            (false, None) => return,
        };
        let methods: Vec<String> = node
            .attempts()
            .iter()
            .map(|t| t.label.to_string())
            .collect();
        let (_, mut record) = a.approach.take().expect("checked");
        a.chosen = None;
        a.recoveries += methods.len().saturating_sub(1);
        record.methods = methods;
        record.failure = failure;
        record.duration = self.now.as_secs_f64() - record.start_time;
        record.end_pose = self.pose;
        self.expansion.observe(&record);
        events.push(ExecEvent::ApproachFinished(Box::new(record)));
    }

    fn finish(&mut self, mut a: Active, outcome: TaskOutcome, events: &mut Vec<ExecEvent>) {
        // An approach cut short (cancelled or timed out) is logged as failed, so the data stays
        // honest.
        let cut_short = match &outcome {
            TaskOutcome::Failed(f) => *f,
            _ => Failure::Timeout,
        };
        self.close_approach(&mut a, Some(cut_short), events);
        let report = TaskReport {
            id: a.task.id,
            name: a.task.name.clone(),
            from: a.from,
            goal: a.task.goal,
            started: a.started.as_secs_f64(),
            ended: self.now.as_secs_f64(),
            seconds: (self.now - a.started).as_secs_f64(),
            outcome,
            approaches: a.approaches,
            recoveries: a.recoveries,
            distance: a.distance,
            end_pose: self.pose,
        };
        events.push(ExecEvent::TaskFinished(Box::new(report)));
        events.push(ExecEvent::PlanFinished(Box::new(a.plan.clone())));
        self.last_plan = Some(a.plan);
    }
}

/// The planned path from the start pose to the target, as logged.
fn truncated_path(exp: &ExpansionRecord) -> Vec<Vec2> {
    let s_target = exp.chosen.s_target;
    let mut pts: Vec<Vec2> = exp
        .path
        .points()
        .iter()
        .zip(exp.path.arc_lengths())
        .take_while(|&(_, &s)| s < s_target)
        .map(|(&p, _)| p)
        .collect();
    if let Some(t) = exp.path.point_at(s_target) {
        pts.push(t);
    }
    pts
}
