//! The background projection worker: projects from the state at the decision while the robot
//! drives the ApproachPoint then started, against the wall clock (the web, a real robot).

use super::search::{ProjectionAnswer, ProjectionConfig, ProjectionProblem, answer};
use crate::cost_model::CostModel;
use crate::world::World;
use appeal_core::Vec2;
use appeal_mdp::Path;
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;
use std::time::Instant;

/// A projection to run in the background.
pub(crate) struct Request {
    pub id: u64,
    pub path: Path,
    pub goal: Vec2,
    pub s0: f64,
    pub theta0: f64,
    /// The expansion taken at the decision (the running step the answer is compared with).
    pub keep: usize,
    pub config: ProjectionConfig,
}

/// Its answer.
pub(crate) struct Response {
    pub id: u64,
    pub answer: ProjectionAnswer,
    pub micros: u64,
}

/// A thread that runs projections one after another.
pub(crate) struct Worker {
    requests: Option<Sender<Request>>,
    responses: Receiver<Response>,
    handle: Option<JoinHandle<()>>,
}

impl Worker {
    pub fn spawn(world: Arc<World>, model: Arc<dyn CostModel>) -> std::io::Result<Self> {
        let (req_tx, req_rx) = mpsc::channel::<Request>();
        let (resp_tx, resp_rx) = mpsc::channel::<Response>();
        let handle = std::thread::Builder::new()
            .name("appeal-projection".into())
            .spawn(move || {
                while let Ok(mut req) = req_rx.recv() {
                    // Only the newest request matters: older ones are for decisions already taken.
                    while let Ok(newer) = req_rx.try_recv() {
                        req = newer;
                    }
                    let started = Instant::now();
                    let problem = ProjectionProblem {
                        world: &world,
                        model: &*model,
                        path: &req.path,
                        goal: req.goal,
                        s0: req.s0,
                        theta0: req.theta0,
                        config: req.config,
                    };
                    let response = Response {
                        id: req.id,
                        answer: answer(&problem, Some(req.keep)),
                        micros: started.elapsed().as_micros() as u64,
                    };
                    if resp_tx.send(response).is_err() {
                        return;
                    }
                }
            })?;
        Ok(Worker {
            requests: Some(req_tx),
            responses: resp_rx,
            handle: Some(handle),
        })
    }

    pub fn submit(&self, req: Request) {
        if let Some(tx) = &self.requests {
            // A dead worker only means no background answers; the policy falls back to default.
            let _ = tx.send(req);
        }
    }

    /// The newest response for request `id`, if it has arrived; older ones are dropped.
    pub fn take(&self, id: u64) -> Option<Response> {
        let mut found = None;
        loop {
            match self.responses.try_recv() {
                Ok(r) if r.id == id => found = Some(r),
                Ok(_) => {}
                Err(TryRecvError::Empty) | Err(TryRecvError::Disconnected) => return found,
            }
        }
    }
}

impl Drop for Worker {
    /// Closes the request channel and lets the thread go: it ends after the search it may be
    /// running. Not joined, because the robot must never wait for a projection, not even when
    /// shutting down.
    fn drop(&mut self) {
        self.requests.take();
        self.handle.take();
    }
}
