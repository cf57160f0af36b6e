//! The simulation thread: one robot, one executive, one task queue, paced against the wall clock.
//!
//! The robot is any [`Robot`] ([`ServedRobot`]): the simulator, whose ground truth, people and
//! boxes the page shows, or a robot elsewhere (e.g. over zenoh, [`Remote`]), of which the page
//! shows what the execution layer knows. A robot that fails (a lost connection, a malformed
//! message) is told to stop and the page shows why.
//!
//! The thread owns the robot and the execution layer and drives the one control loop's
//! [`step`](appeal_agent::run::step) (observe → executive tick → command → advance) at `speed` ×
//! real time. Between control steps it
//! takes requests from the web handlers over a channel and publishes what happened to every viewer
//! at the publish rate through a `watch` channel: the latest state, serialized once, shared by all
//! viewers, so a slow viewer skips frames instead of slowing the robot down.
//!
//! Requests arrive already checked (goals planned, policies built) by the handlers, off this
//! thread, so a viewer's mistake or an expensive new goal never stalls the robot. When the
//! simulation falls behind the requested speed (a slow machine at 50×) it runs as fast as it can
//! and reports the speed it achieves; it never skips control steps, which would change what the
//! robot does.

use crate::error::ApiError;
use crate::plan_view::{KEEP_APPROACHES, PlanView};
use crate::tasks::TaskBook;
use crate::views::{
    ApproachView, BoxView, ExpansionView, PersonView, PoseView, ScanView, TaskView, TwistView, r2,
    r3,
};
use appeal_agent::run::StepView;
use appeal_agent::{ExecEvent, Executive, ExpansionPolicy};
use appeal_core::{Observation, Pose2, Robot, RobotEvent, Twist, Vec2};
use appeal_htn::{PlanSnapshot, RenderOptions};
use appeal_record::{RecordError, Recorder};
use appeal_sim::SimRobot;
use axum::extract::ws::Utf8Bytes;
use serde::Serialize;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};
use tokio::sync::{oneshot, watch};

/// A robot the page drives: any [`Robot`], and what a viewer may see of its world beyond what it
/// senses — only the simulator knows the truth (never used for decisions, as everywhere).
pub trait ServedRobot: Robot + Send + 'static {
    /// The true pose, when known.
    fn truth(&self) -> Option<Pose2> {
        None
    }
    fn people(&self) -> Vec<PersonView> {
        Vec::new()
    }
    fn boxes(&self) -> Vec<BoxView> {
        Vec::new()
    }
}

impl ServedRobot for SimRobot {
    fn truth(&self) -> Option<Pose2> {
        Some(self.true_pose())
    }
    fn people(&self) -> Vec<PersonView> {
        SimRobot::people(self)
            .iter()
            .map(|p| PersonView {
                x: r3(p.position().x),
                y: r3(p.position().y),
                r: r3(p.radius()),
                vx: r3(p.velocity().x),
                vy: r3(p.velocity().y),
            })
            .collect()
    }
    fn boxes(&self) -> Vec<BoxView> {
        SimRobot::boxes(self)
            .iter()
            .map(|b| BoxView {
                x: r3(b.centre.x),
                y: r3(b.centre.y),
                width: r3(b.width),
                depth: r3(b.depth),
            })
            .collect()
    }
}

/// A robot of which the page knows only what the execution layer knows (a ROS 2 robot over
/// zenoh): no truth, no people, no boxes.
pub struct Remote<R>(pub R);

impl<R: Robot> Robot for Remote<R> {
    type Error = R::Error;
    fn observe(&mut self) -> Result<Observation, Self::Error> {
        self.0.observe()
    }
    fn command(&mut self, cmd: Twist) -> Result<(), Self::Error> {
        self.0.command(cmd)
    }
    fn advance(&mut self, dt: Duration) -> Result<(), Self::Error> {
        self.0.advance(dt)
    }
}

impl<R: Robot + Send + 'static> ServedRobot for Remote<R> {}

/// A checked change for the simulation thread.
pub(crate) enum Action {
    Add {
        name: Option<String>,
        goal: Vec2,
    },
    Cancel(u64),
    Pause,
    Resume,
    Speed(f64),
    Policy(Box<dyn ExpansionPolicy>),
    /// Put the queued tasks in this order, each with its projected time and interval; refused
    /// when the queue changed since the order was computed.
    Reorder(Vec<crate::tasks::Projected>),
}

/// What the handlers ask the simulation thread.
pub(crate) enum Request {
    Act {
        action: Action,
        reply: oneshot::Sender<Result<serde_json::Value, ApiError>>,
    },
    /// The full plan snapshot and its text rendering.
    Plan {
        reply: oneshot::Sender<Option<(PlanSnapshot, String)>>,
    },
    /// Stop the robot, finish the recording and end the thread (the server is shutting down).
    Finish { reply: FinishReply },
    /// Where the queue starts (the running task's goal, else the pose estimate) and the queued
    /// tasks' ids and goals, for ordering them off this thread.
    Queue {
        reply: oneshot::Sender<(Vec2, Vec<(u64, Vec2)>)>,
    },
}

/// The answer to [`Request::Finish`]: the recording's path, if there was one.
pub(crate) type FinishReply = oneshot::Sender<Result<Option<PathBuf>, RecordError>>;

/// One publication: the state and plan messages as JSON text, shared by all viewers (cloning the
/// text shares it; nothing is copied per viewer).
#[derive(Debug, Default)]
pub struct Published {
    pub state: Utf8Bytes,
    pub plan: Utf8Bytes,
    pub plan_rev: u64,
    /// The state message's `seq`, so viewers can count the frames they skipped.
    pub seq: u64,
    /// The pose estimate, for checking new goals from where the robot is.
    pub estimate: Pose2,
}

/// Settings of the loop.
pub(crate) struct LoopConfig {
    pub speed: f64,
    pub paused: bool,
    pub publish_period: Duration,
    pub max_queue: usize,
    /// The cost model, for the intervals of the predicted times (none: no intervals shown).
    pub model: Option<Arc<dyn appeal_agent::CostModel>>,
    /// Learning while working: told when a task ended, its status shown.
    pub learning: Option<Arc<dyn crate::Learning>>,
}

/// Plan messages are sent at most this often (the tree changes a few times a second at most
/// at real time, but at 50× it would change every frame).
const PLAN_PERIOD: Duration = Duration::from_millis(250);
/// Finished ApproachPoints listed on the page.
const RECENT_APPROACHES: usize = 10;

#[derive(Serialize)]
struct StateMessage<'a> {
    r#type: &'static str,
    seq: u64,
    /// Robot time, s.
    time: f64,
    paused: bool,
    /// Requested and achieved simulated seconds per wall-clock second.
    speed: f64,
    achieved_speed: f64,
    policy: String,
    /// The true pose (the simulator only).
    truth: Option<PoseView>,
    estimate: PoseView,
    velocity: TwistView,
    /// Laser scan, in the frame of the pose estimate.
    scan: ScanView,
    people: Vec<PersonView>,
    boxes: Vec<BoxView>,
    /// The running task first, then the queue.
    tasks: Vec<TaskView>,
    finished: Vec<&'a TaskView>,
    expansion: Option<&'a ExpansionView>,
    approaches: &'a VecDeque<ApproachView>,
    plan_rev: u64,
    collisions: u64,
    /// Why the simulation stopped, if it did.
    fault: Option<&'a str>,
    /// Learning while working: its status line (none: the robot does not learn).
    learning: Option<String>,
    /// Why the last saving of what was learned failed (the robot goes on; retried after the
    /// next task).
    learning_error: Option<&'a str>,
}

#[derive(Serialize)]
struct PlanMessage<'a> {
    r#type: &'static str,
    rev: u64,
    plan: Option<&'a PlanView>,
}

/// The simulation thread's state.
pub(crate) struct SimLoop<R: ServedRobot> {
    robot: R,
    exec: Executive,
    book: TaskBook,
    config: LoopConfig,
    dt: Duration,
    obs: Observation,
    events: Vec<ExecEvent>,
    expansion: Option<ExpansionView>,
    approaches: VecDeque<ApproachView>,
    /// The task whose plan `exec.last_plan()` is.
    last_plan_task: Option<u64>,
    collisions: u64,
    fault: Option<String>,
    /// The error of the last [`crate::Learning::task_ended`], until one succeeds.
    learning_error: Option<String>,
    seq: u64,
    plan_rev: u64,
    plan_json: Utf8Bytes,
    /// The plan view last sent, without its revision.
    last_plan_body: String,
    plan_due: Instant,
    /// Pacing: wall time and step count since the last change of speed or pause.
    anchor: Instant,
    anchor_steps: u64,
    /// (wall, robot time) at recent publications, for the achieved speed.
    samples: VecDeque<(Instant, f64)>,
    publisher: watch::Sender<Arc<Published>>,
    /// Every control step goes to the recording, when there is one.
    recorder: Option<Recorder>,
}

impl<R: ServedRobot> SimLoop<R> {
    pub fn new(
        mut robot: R,
        exec: Executive,
        config: LoopConfig,
        publisher: watch::Sender<Arc<Published>>,
    ) -> Result<Self, R::Error> {
        let dt = appeal_agent::run::control_period(&exec);
        let obs = robot.observe()?;
        let now = Instant::now();
        let mut s = SimLoop {
            robot,
            exec,
            book: TaskBook::default(),
            config,
            dt,
            obs,
            events: Vec::new(),
            expansion: None,
            approaches: VecDeque::new(),
            last_plan_task: None,
            collisions: 0,
            fault: None,
            learning_error: None,
            seq: 0,
            plan_rev: 0,
            plan_json: Utf8Bytes::default(),
            last_plan_body: String::new(),
            plan_due: now,
            anchor: now,
            anchor_steps: 0,
            samples: VecDeque::new(),
            publisher,
            recorder: None,
        };
        s.publish(now);
        Ok(s)
    }

    /// Records every control step from now on into `recorder`.
    pub fn recording(mut self, recorder: Option<Recorder>) -> Self {
        self.recorder = recorder;
        self
    }

    /// Runs until every request sender is gone or [`Request::Finish`]; the robot is stopped
    /// and the recording finished either way.
    pub fn run(mut self, requests: Receiver<Request>) {
        let finished = self.serve(&requests);
        let _ = self.robot.command(Twist::STOP);
        self.save_learning();
        let result = self.recorder.take().map(Recorder::finish).transpose();
        if let Some(reply) = finished {
            let _ = reply.send(result);
        }
    }

    /// The loop of [`Self::run`]; returns the reply of a [`Request::Finish`], if one came.
    fn serve(&mut self, requests: &Receiver<Request>) -> Option<FinishReply> {
        let mut next_publish = Instant::now() + self.config.publish_period;
        loop {
            loop {
                match requests.try_recv() {
                    Ok(r) => {
                        if let Some(reply) = self.handle(r) {
                            return Some(reply);
                        }
                    }
                    Err(std::sync::mpsc::TryRecvError::Empty) => break,
                    Err(std::sync::mpsc::TryRecvError::Disconnected) => return None,
                }
            }
            let now = Instant::now();
            if !self.config.paused && self.fault.is_none() {
                self.step_due(now, next_publish);
            }
            let now = Instant::now();
            if now >= next_publish {
                self.publish(now);
                next_publish += self.config.publish_period;
                if next_publish < now {
                    next_publish = now + self.config.publish_period;
                }
            }
            let wake = if self.config.paused || self.fault.is_some() {
                next_publish
            } else {
                next_publish.min(self.step_time(self.anchor_steps + 1))
            };
            let wait = wake.saturating_duration_since(Instant::now());
            match requests.recv_timeout(wait) {
                Ok(r) => {
                    if let Some(reply) = self.handle(r) {
                        return Some(reply);
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return None,
            }
        }
    }

    /// The wall time at which control step `n` after the anchor is due.
    fn step_time(&self, n: u64) -> Instant {
        let secs = n as f64 * self.dt.as_secs_f64() / self.config.speed;
        self.anchor + Duration::from_secs_f64(secs)
    }

    /// Runs the control steps that are due, but never past the next publication, so viewers and
    /// requests are served on time even when the simulation cannot keep up.
    fn step_due(&mut self, now: Instant, next_publish: Instant) {
        let due =
            ((now - self.anchor).as_secs_f64() * self.config.speed / self.dt.as_secs_f64()) as u64;
        let mut n = due.saturating_sub(self.anchor_steps);
        // More than half a second behind: the machine cannot keep up; run flat out from here.
        let behind_limit = (0.5 * self.config.speed / self.dt.as_secs_f64()).max(5.0) as u64;
        if n > behind_limit {
            self.reanchor(now);
            n = 1;
        }
        for _ in 0..n {
            if let Err(e) = self.step() {
                self.fault = Some(format!("the robot failed: {e}"));
                // Whatever went wrong, the robot is told to stop (it may not hear it).
                let _ = self.robot.command(Twist::STOP);
                return;
            }
            self.anchor_steps += 1;
            if Instant::now() >= next_publish {
                break;
            }
        }
    }

    fn reanchor(&mut self, now: Instant) {
        self.anchor = now;
        self.anchor_steps = 0;
    }

    /// One control step: the control loop's [`step`](appeal_agent::run::step), then the
    /// robot time of a control period.
    fn step(&mut self) -> Result<(), R::Error> {
        let obs = self.robot.observe()?;
        if obs.events.contains(&RobotEvent::Collision) {
            self.collisions += 1;
        }
        let mut events = std::mem::take(&mut self.events);
        let command = appeal_agent::run::step(&mut self.robot, &mut self.exec, &obs, &mut events)?;
        if let Some(recorder) = self.recorder.as_mut() {
            let view = StepView {
                observation: &obs,
                command,
                estimate: self.exec.pose(),
                events: &events,
            };
            recorder.step(self.robot.truth(), &view);
        }
        self.absorb(&events);
        self.events = events;
        self.obs = obs;
        self.robot.advance(self.dt)
    }

    fn now(&self) -> f64 {
        self.obs.stamp.as_secs_f64()
    }

    /// Mirrors the executive's events into the task book and the views.
    fn absorb(&mut self, events: &[ExecEvent]) {
        let now = self.now();
        for e in events {
            match e {
                ExecEvent::TaskStarted { id, .. } => {
                    let policy = self.exec.expansion_policy().name();
                    self.book.started(*id, now, policy);
                    self.expansion = None;
                }
                ExecEvent::Expanded(rec) => {
                    let id = self.exec.current().map_or(0, |t| t.id);
                    let view = ExpansionView::new(id, rec);
                    self.book.expanded(id, &view);
                    if let Some(m) = &self.config.model {
                        self.book.predicted_interval(id, |total| {
                            m.task_interval(total, appeal_learn::NOMINAL)
                        });
                    }
                    self.expansion = Some(view);
                }
                ExecEvent::ApproachFinished(a) => {
                    self.approaches.push_front(ApproachView::from(&**a));
                    self.approaches.truncate(RECENT_APPROACHES);
                }
                ExecEvent::TaskFinished(r) => {
                    self.book.finished(r);
                    if self.exec.last_plan().is_some() && self.exec.current().is_none() {
                        self.last_plan_task = Some(r.id);
                    }
                    if self.expansion.as_ref().is_some_and(|x| x.task == r.id) {
                        self.expansion = None;
                    }
                    self.save_learning();
                }
                // The same plan is at `exec.last_plan()`, where the plan view reads it.
                ExecEvent::PlanFinished(_) => {}
                // The new path shows in the next expansion's view.
                ExecEvent::Replanned(_) => {}
            }
        }
    }

    /// Saves what the robot learned. A failure is shown on the page and printed, and the robot
    /// goes on: the learner keeps its examples and the next call tries again.
    fn save_learning(&mut self) {
        let Some(learning) = &self.config.learning else {
            return;
        };
        match learning.task_ended() {
            Ok(()) => self.learning_error = None,
            Err(e) => {
                eprintln!(
                    "appeal serve: {e} (the examples are kept; tried again after the next task)"
                );
                self.learning_error = Some(e);
            }
        }
    }

    /// Answers a request; a [`Request::Finish`] is handed back for [`Self::run`] to answer.
    fn handle(&mut self, r: Request) -> Option<FinishReply> {
        match r {
            Request::Act { action, reply } => {
                let result = self.act(action);
                // Show the change at once rather than at the next frame, and before the reply:
                // a viewer that asks for the state once answered sees what it changed.
                self.publish(Instant::now());
                let _ = reply.send(result);
            }
            Request::Finish { reply } => return Some(reply),
            Request::Plan { reply } => {
                let plan = self.exec.plan().or(self.exec.last_plan()).map(|p| {
                    (
                        p.snapshot(),
                        p.render_with(RenderOptions { flatten_tail: true }),
                    )
                });
                let _ = reply.send(plan);
            }
            Request::Queue { reply } => {
                let from = self
                    .exec
                    .current()
                    .map_or(self.exec.pose().position(), |t| t.goal);
                let queued = self.exec.queued().map(|t| (t.id, t.goal)).collect();
                let _ = reply.send((from, queued));
            }
        }
        None
    }

    fn act(&mut self, action: Action) -> Result<serde_json::Value, ApiError> {
        let now = self.now();
        match action {
            Action::Add { name, goal } => {
                if self.book.queued_len() >= self.config.max_queue {
                    return Err(ApiError::QueueFull(self.config.max_queue));
                }
                let task = self.book.add(name, goal, now);
                self.exec.push(appeal_agent::NavigationTask {
                    id: task.id,
                    name: task.name.clone(),
                    goal,
                });
                Ok(serde_json::json!({ "task": task }))
            }
            Action::Cancel(id) => {
                if !self.book.is_open(id) {
                    return Err(ApiError::UnknownTask(id));
                }
                let running = self.exec.current().is_some_and(|t| t.id == id);
                let mut events = Vec::new();
                if !self.exec.cancel(id, &mut events) {
                    return Err(ApiError::UnknownTask(id));
                }
                self.absorb(&events);
                if running {
                    // Stop now, not at the next tick: a cancelled robot must not roll on.
                    let _ = self.robot.command(Twist::STOP);
                } else {
                    self.book.cancelled_queued(id, now);
                }
                Ok(serde_json::json!({ "cancelled": id }))
            }
            Action::Pause => {
                self.config.paused = true;
                let _ = self.robot.command(Twist::STOP);
                Ok(serde_json::json!({ "paused": true }))
            }
            Action::Resume => {
                self.config.paused = false;
                self.reanchor(Instant::now());
                Ok(serde_json::json!({ "paused": false }))
            }
            Action::Speed(f) => {
                self.config.speed = f;
                self.reanchor(Instant::now());
                Ok(serde_json::json!({ "speed": f }))
            }
            Action::Policy(p) => {
                let name = p.name();
                self.exec.set_expansion_policy(p);
                Ok(serde_json::json!({ "policy": name }))
            }
            Action::Reorder(order) => {
                let ids: Vec<u64> = order.iter().map(|p| p.id).collect();
                if !self.exec.reorder(&ids) {
                    return Err(ApiError::Unavailable(
                        "the queue changed while it was being ordered; reorder again".into(),
                    ));
                }
                self.book.reorder(&order);
                Ok(serde_json::json!({ "order": ids }))
            }
        }
    }

    /// The speed achieved over the last second or so of wall time.
    fn achieved_speed(&mut self, now: Instant) -> f64 {
        let t = self.now();
        self.samples.push_back((now, t));
        while self.samples.len() > 2
            && now.duration_since(self.samples[0].0) > Duration::from_millis(1500)
        {
            self.samples.pop_front();
        }
        let (w0, t0) = self.samples[0];
        let dw = now.duration_since(w0).as_secs_f64();
        if dw < 0.2 { 0.0 } else { r2((t - t0) / dw) }
    }

    fn publish(&mut self, now: Instant) {
        self.seq += 1;
        if now >= self.plan_due {
            self.refresh_plan();
            self.plan_due = now + PLAN_PERIOD;
        }
        let achieved = if self.config.paused {
            self.samples.clear();
            0.0
        } else {
            self.achieved_speed(now)
        };
        let time = self.now();
        let estimate = self.exec.pose();
        let msg = StateMessage {
            r#type: "state",
            seq: self.seq,
            time: r3(time),
            paused: self.config.paused,
            speed: self.config.speed,
            achieved_speed: achieved,
            policy: self.exec.expansion_policy().name(),
            truth: self.robot.truth().map(PoseView::from),
            estimate: estimate.into(),
            velocity: self.obs.velocity.into(),
            scan: ScanView::from(&self.obs.scan),
            people: self.robot.people(),
            boxes: self.robot.boxes(),
            tasks: self.book.open_at(time),
            finished: self.book.finished_tasks().collect(),
            expansion: self.expansion.as_ref(),
            approaches: &self.approaches,
            plan_rev: self.plan_rev,
            collisions: self.collisions,
            fault: self.fault.as_deref(),
            learning: self.config.learning.as_ref().map(|l| l.status()),
            learning_error: self.learning_error.as_deref(),
        };
        let state = serde_json::to_string(&msg).unwrap_or_default();
        let published = Published {
            state: state.into(),
            plan: self.plan_json.clone(),
            plan_rev: self.plan_rev,
            seq: self.seq,
            estimate,
        };
        // No receivers is fine: nobody is watching yet.
        self.publisher.send_replace(Arc::new(published));
    }

    /// Recomputes the plan message; bumps its revision when it changed.
    fn refresh_plan(&mut self) {
        let (task, plan) = match (self.exec.current(), self.exec.plan()) {
            (Some(t), Some(p)) => (Some(t.id), Some(p)),
            _ => (self.last_plan_task, self.exec.last_plan()),
        };
        let view = plan.map(|p| PlanView::new(task, &p.snapshot(), KEEP_APPROACHES));
        let body = serde_json::to_string(&view).unwrap_or_default();
        // Compare without the revision, which is not part of the plan.
        if body != self.last_plan_body {
            self.plan_rev += 1;
            let msg = PlanMessage {
                r#type: "plan",
                rev: self.plan_rev,
                plan: view.as_ref(),
            };
            self.plan_json = serde_json::to_string(&msg).unwrap_or_default().into();
            self.last_plan_body = body;
        }
    }
}
