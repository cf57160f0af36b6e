//! The remote projection service: plan projection answered by another process over zenoh.
//!
//! The search of Section 4 is the execution layer's heaviest computation; a robot with a weak
//! computer can have it answered elsewhere. [`serve_projection`] answers requests on a zenoh
//! queryable ([`Keys::projection`]) with the model loaded once; [`RemoteProjector`] is the
//! execution layer's [`Projector`] that sends them and, when no answer arrives within its
//! timeout (no server, a slow one, an error reply), runs the same search locally. The policy
//! counts both (`remote`, `fallback` in `summary.json`).
//!
//! # The protocol (ours, not a ROS message)
//! One zenoh query per decision; the payload is a [`ProjectionRequest`] and a good reply a
//! [`ProjectionAnswer`], both **JSON** (serde_json with exact `f64` round trip: the numbers the
//! server searches with are bit for bit the client's, so the remote answer equals the local one).
//! A request the server cannot use gets an error reply (zenoh `reply_err`) whose payload is a
//! UTF-8 message; the server goes on serving.
//!
//! A request carries the search's whole input but the map: the initial state (arc length `s0`
//! on the path and heading `theta0`; the robot's speed is not an input, see
//! `appeal_agent::features`), the optimal path (points, cells and cell arc lengths, from which
//! the server rebuilds the same [`Path`]), the goal and the [`ProjectionConfig`] (horizon,
//! tolerances, node bound). The map and the execution layer's configuration are large and fixed
//! for a run, so both sides load them and the request carries fingerprints of the world and of
//! the model ([`world_fingerprint`], [`fingerprint`]); a server with another map,
//! configuration or model answers with an error instead of a different plan.

use crate::{Keys, ZenohError};
use appeal_agent::projection::{ProjectionProblem, ProjectionResult, project};
use appeal_agent::{CostModel, Projected, ProjectedBy, ProjectionConfig, Projector, World};
use appeal_core::Vec2;
use appeal_map::Cell;
use appeal_mdp::Path;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use thiserror::Error;
use zenoh::query::{Querier, QueryTarget};
use zenoh::{Session, Wait};

/// The version of [`ProjectionRequest`]; a server refuses others.
pub const PROTOCOL: u32 = 1;

/// One projection request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectionRequest {
    /// [`PROTOCOL`].
    pub protocol: u32,
    /// [`world_fingerprint`] of the requester's world.
    pub world: String,
    /// [`fingerprint`] of the requester's model file.
    pub model: String,
    /// The optimal path from the robot to the goal.
    pub path: WirePath,
    pub goal: Vec2,
    /// The initial state: its arc length on `path` and its heading (rad).
    pub s0: f64,
    pub theta0: f64,
    pub config: ProjectionConfig,
}

/// A [`Path`] as sent: what [`Path::from_parts`] rebuilds it from. Cells are `[x, y]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WirePath {
    pub points: Vec<[f64; 2]>,
    pub cells: Vec<[usize; 2]>,
    pub cell_arc_lengths: Vec<f64>,
}

/// A good reply: what [`project`] found (`None`: no way to the goal).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectionAnswer {
    pub result: Option<ProjectionResult>,
}

impl WirePath {
    pub fn new(path: &Path) -> Self {
        WirePath {
            points: path.points().iter().map(|p| [p.x, p.y]).collect(),
            cells: path.cells().iter().map(|c| [c.x, c.y]).collect(),
            cell_arc_lengths: path.cell_arc_lengths().to_vec(),
        }
    }

    fn rebuild(&self) -> Result<Path, appeal_mdp::PathPartsError> {
        Path::from_parts(
            self.points.iter().map(|&[x, y]| Vec2::new(x, y)).collect(),
            self.cells.iter().map(|&[x, y]| Cell::new(x, y)).collect(),
            self.cell_arc_lengths.clone(),
        )
    }
}

impl ProjectionRequest {
    /// The request for `problem`, from a world and model with these fingerprints.
    pub fn new(problem: &ProjectionProblem<'_>, world: &str, model: &str) -> Self {
        ProjectionRequest {
            protocol: PROTOCOL,
            world: world.to_owned(),
            model: model.to_owned(),
            path: WirePath::new(problem.path),
            goal: problem.goal,
            s0: problem.s0,
            theta0: problem.theta0,
            config: problem.config,
        }
    }
}

/// SHA-256 (hex) of some bytes: of a model file, for [`ProjectionRequest::model`].
pub fn fingerprint(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// SHA-256 (hex) of everything a projection depends on in a [`World`]: the grid (size,
/// resolution, origin, cells) and the execution layer's configuration.
pub fn world_fingerprint(world: &World) -> String {
    let g = world.grid();
    let mut h = Sha256::new();
    h.update(b"appeal-world-1");
    h.update((g.width() as u64).to_le_bytes());
    h.update((g.height() as u64).to_le_bytes());
    let o = g.origin();
    for v in [g.resolution(), o.x, o.y, o.theta] {
        h.update(v.to_bits().to_le_bytes());
    }
    h.update(g.data().iter().map(|&v| v as u8).collect::<Vec<u8>>());
    // A configuration that cannot be written as JSON (it always can) would only make every
    // request mismatch, never a wrong plan.
    h.update(serde_json::to_vec(world.config()).unwrap_or_default());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Why a request got an error reply.
#[derive(Debug, Error, PartialEq)]
pub enum RequestError {
    #[error("malformed projection request (expected JSON of appeal's ProjectionRequest): {0}")]
    Malformed(String),
    #[error("projection request of protocol {0}; this server speaks protocol {PROTOCOL}")]
    Protocol(u32),
    #[error(
        "projection request for another world (map or execution-layer configuration): start the \
         server with the map and --config of the run"
    )]
    World,
    #[error("projection request for another model: start the server with the run's --model")]
    Model,
    #[error("projection request field `{0}`: {1}")]
    Field(&'static str, String),
}

/// What a projection server answers with: the world and the model, loaded once.
pub struct ProjectionService {
    world: Arc<World>,
    model: Arc<dyn CostModel>,
    world_fingerprint: String,
    model_fingerprint: String,
}

/// Largest node bound a request may ask for (the configuration's default is 100 000).
const MAX_NODES: usize = 10_000_000;

impl ProjectionService {
    pub fn new(world: Arc<World>, model: Arc<dyn CostModel>, model_fingerprint: String) -> Self {
        ProjectionService {
            world_fingerprint: world_fingerprint(&world),
            world,
            model,
            model_fingerprint,
        }
    }

    /// The answer to one request's payload (the same search [`project`] runs for a local
    /// request), or why there is none.
    pub fn answer(&self, payload: &[u8]) -> Result<ProjectionAnswer, RequestError> {
        let req: ProjectionRequest =
            serde_json::from_slice(payload).map_err(|e| RequestError::Malformed(e.to_string()))?;
        if req.protocol != PROTOCOL {
            return Err(RequestError::Protocol(req.protocol));
        }
        if req.world != self.world_fingerprint {
            return Err(RequestError::World);
        }
        if req.model != self.model_fingerprint {
            return Err(RequestError::Model);
        }
        let finite = |name, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(RequestError::Field(name, "not a finite number".into()))
            }
        };
        finite("s0", req.s0)?;
        finite("theta0", req.theta0)?;
        finite("goal", req.goal.x)?;
        finite("goal", req.goal.y)?;
        let c = &req.config;
        for (name, v) in [
            ("config.position_tolerance", c.position_tolerance),
            ("config.heading_tolerance", c.heading_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RequestError::Field(
                    name,
                    "must be a positive number".into(),
                ));
            }
        }
        if c.max_nodes > MAX_NODES {
            return Err(RequestError::Field(
                "config.max_nodes",
                format!("at most {MAX_NODES}"),
            ));
        }
        let geometry = self.world.grid().geometry();
        if let Some(i) = req
            .path
            .cells
            .iter()
            .position(|&[x, y]| !geometry.contains(x as i64, y as i64))
        {
            return Err(RequestError::Field(
                "path.cells",
                format!("cell {i} lies outside the map"),
            ));
        }
        let path = req
            .path
            .rebuild()
            .map_err(|e| RequestError::Field("path", e.to_string()))?;
        let problem = ProjectionProblem {
            world: &self.world,
            model: &*self.model,
            path: &path,
            goal: req.goal,
            s0: req.s0,
            theta0: req.theta0,
            config: req.config,
        };
        Ok(ProjectionAnswer {
            result: project(&problem),
        })
    }
}

/// What a projection server did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ServiceReport {
    /// Requests answered with a projection.
    pub answered: u64,
    /// Requests answered with an error.
    pub refused: u64,
}

/// Serves projection requests on `keys`' projection key until `stop` is set (checked every
/// 100 ms); `on_request` is told about each one (for a log).
pub fn serve_projection(
    session: &Session,
    keys: &Keys,
    service: &ProjectionService,
    stop: &AtomicBool,
    mut on_request: impl FnMut(&Result<ProjectionAnswer, RequestError>, Duration),
) -> Result<ServiceReport, ZenohError> {
    let key = keys.projection();
    let io = |action, e: zenoh::Error| ZenohError::Io {
        action,
        key: key.clone(),
        message: e.to_string(),
    };
    let queryable = session
        .declare_queryable(&key)
        .wait()
        .map_err(|e| io("declaring the queryable", e))?;
    let mut report = ServiceReport::default();
    while !stop.load(Ordering::Relaxed) {
        let query = match queryable.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(q)) => q,
            Ok(None) => continue,
            Err(e) => return Err(io("receiving a query", e)),
        };
        let started = Instant::now();
        let payload = query.payload().map(|p| p.to_bytes()).unwrap_or_default();
        let answer = service.answer(&payload);
        // A reply that cannot be sent (the client gave up and left) only loses that reply.
        let sent = match &answer {
            Ok(a) => match serde_json::to_vec(a) {
                Ok(bytes) => query.reply(query.key_expr().clone(), bytes).wait(),
                Err(e) => query.reply_err(e.to_string()).wait(),
            },
            Err(e) => query.reply_err(e.to_string()).wait(),
        };
        let _ = sent;
        match &answer {
            Ok(_) => report.answered += 1,
            Err(_) => report.refused += 1,
        }
        on_request(&answer, started.elapsed());
    }
    Ok(report)
}

/// Why a remote projection got no usable answer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RemoteError {
    #[error("no projection server answered within {0:?}")]
    Timeout(Duration),
    #[error("the projection server refused the request: {0}")]
    Refused(String),
    #[error("the projection server's answer is not appeal's ProjectionAnswer: {0}")]
    BadAnswer(String),
    #[error("zenoh query: {0}")]
    Query(String),
}

/// How long after a request's own deadline zenoh keeps its query open.
const QUERY_GRACE: Duration = Duration::from_secs(1);

/// The execution layer's [`Projector`] on a remote projection service, with the local search as
/// fallback.
pub struct RemoteProjector {
    // Keeps the session open as long as the querier is used.
    _session: Session,
    querier: Querier<'static>,
    timeout: Duration,
    world: String,
    model: String,
    /// Why the last fallback happened (shared, so the caller can read it after handing the
    /// projector to the policy).
    last_error: Arc<Mutex<Option<RemoteError>>>,
}

impl RemoteProjector {
    /// Sends requests on `keys`' projection key of `session`; waits at most `timeout` for each
    /// answer. `model_fingerprint` is [`fingerprint`] of the model file the server loaded.
    /// Waits (at most `timeout`) for a server to be seen, so that the first decision of a run
    /// does not fall back only because the sessions have not met yet; without one it returns
    /// all the same (every decision will fall back until one appears).
    pub fn new(
        session: &Session,
        keys: &Keys,
        timeout: Duration,
        world: &World,
        model_fingerprint: String,
    ) -> Result<Self, ZenohError> {
        let key = keys.projection();
        let querier = session
            .declare_querier(key.clone())
            .target(QueryTarget::BestMatching)
            // Our own deadline (`request`) decides; zenoh's timeout only cleans up after it. With
            // both equal, zenoh's "Timeout" error reply could win the race and read as a refusal.
            .timeout(timeout + QUERY_GRACE)
            .wait()
            .map_err(|e| ZenohError::Io {
                action: "declaring the querier",
                key,
                message: e.to_string(),
            })?;
        let seen_by = Instant::now() + timeout;
        while Instant::now() < seen_by
            && !querier.matching_status().wait().is_ok_and(|m| m.matching())
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(RemoteProjector {
            _session: session.clone(),
            querier,
            timeout,
            world: world_fingerprint(world),
            model: model_fingerprint,
            last_error: Arc::default(),
        })
    }

    /// Where the reason of the latest fallback is kept.
    pub fn last_error(&self) -> Arc<Mutex<Option<RemoteError>>> {
        Arc::clone(&self.last_error)
    }

    /// One round trip: the server's answer to `problem`, or why there is none within the
    /// timeout.
    pub fn request(
        &self,
        problem: &ProjectionProblem<'_>,
    ) -> Result<Option<ProjectionResult>, RemoteError> {
        let deadline = Instant::now() + self.timeout;
        let request = ProjectionRequest::new(problem, &self.world, &self.model);
        let bytes = serde_json::to_vec(&request).map_err(|e| RemoteError::Query(e.to_string()))?;
        let replies = self
            .querier
            .get()
            .payload(bytes)
            .wait()
            .map_err(|e| RemoteError::Query(e.to_string()))?;
        // Ok(None): the deadline passed; Err: every reply is in and none was good.
        match replies.recv_deadline(deadline) {
            Ok(Some(reply)) => match reply.into_result() {
                Ok(sample) => {
                    serde_json::from_slice::<ProjectionAnswer>(&sample.payload().to_bytes())
                        .map(|a| a.result)
                        .map_err(|e| RemoteError::BadAnswer(e.to_string()))
                }
                Err(e) => Err(RemoteError::Refused(
                    String::from_utf8_lossy(&e.payload().to_bytes()).into_owned(),
                )),
            },
            Ok(None) | Err(_) => Err(RemoteError::Timeout(self.timeout)),
        }
    }
}

impl Projector for RemoteProjector {
    fn project(&mut self, problem: &ProjectionProblem<'_>) -> Projected {
        match self.request(problem) {
            Ok(result) => Projected {
                result,
                by: ProjectedBy::Remote,
            },
            Err(e) => {
                *self.last_error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                Projected {
                    result: project(problem),
                    by: ProjectedBy::Fallback,
                }
            }
        }
    }
}
