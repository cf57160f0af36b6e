//! APPEAL's deliberation layer: a web page on which a person gives the simulated robot navigation
//! tasks and watches it plan, project and drive.
//!
//! In APPEAL "the top, deliberation, layer contains the user interface" with which "a user can
//! specify abstract navigation tasks" (Belker, Hammel & Hertzberg, Sections 1–2); the RHINO robots
//! it descends from were steered through web interfaces. This crate is that layer for appeal: one
//! simulated robot, its execution layer ([`appeal_agent::Executive`]) and one task queue, shown
//! live to any number of browsers.
//!
//! - [`start`] / [`serve_blocking`]: start the simulation thread and the web server;
//!   [`start_with_robot`] / [`serve_blocking_on`] with any [`Robot`] (a ROS 2 robot over zenoh)
//!   instead of the simulator.
//! - [`ServeOptions`]: the map, goals, start pose, configs, seed, policy, speed and limits.
//! - [`make_policy`]: expansion policies by name (`default`, `random`, `coded`, `proj`, `proj:K`).
//! - [`Learning`]: a robot that learns while it works (`appeal serve --learn online`) supplies
//!   the policies, saves its examples after every task and shows its status on the page.
//! - [`protocol`]: the commands viewers send; [`views`], [`plan_view`]: what they are sent.
//! - `server`: the endpoints (see its table); `sim`: the simulation thread.
//! - [`access`]: who may watch and steer — the access token ([`Access`]) and the Origin check.
//!
//! # How it runs
//!
//! One thread owns the robot and the executive and steps the control loop at `speed` × real time
//! (up to 50×; pause and resume). At 20 Hz it serializes one state message — poses (true and
//! estimated), laser scan, people and boxes, the task queue with predicted, elapsed and actual
//! times, the latest MDPgoto expansion with its optimal path, candidates and projection — and a
//! plan message whenever the HTN plan changed, and hands them to all viewers at once through a
//! `watch` channel; each viewer has a small queue of its own, and a frame that finds it full is
//! dropped for that viewer alone (`viewer`), so a slow viewer never slows the robot. Commands
//! from any viewer are checked in the async handlers (goals are planned to there, off the
//! simulation thread) and then applied between two control steps.
//!
//! ```no_run
//! use appeal_map::{OfficeParams, generate_office};
//! use appeal_core::Pose2;
//!
//! let office = generate_office(&OfficeParams::default()).unwrap();
//! let g0 = office.goals[0].position();
//! let options = appeal_web::ServeOptions::new(office.grid, office.goals, Pose2::new(g0.x, g0.y, 0.0));
//! appeal_web::serve_blocking(options, "127.0.0.1:8080".parse().unwrap(), |addr| {
//!     println!("http://{addr}/");
//! })
//! .unwrap();
//! ```

pub mod access;
mod app;
pub mod assets;
pub mod error;
pub mod learning;
pub mod options;
pub mod plan_view;
pub mod policy;
pub mod protocol;
mod server;
mod sim;
pub mod tasks;
mod viewer;
pub mod views;

pub use access::{Access, generate_token};
pub use error::{ApiError, SetupError};
pub use learning::Learning;
pub use options::{Limits, RecordTo, ServeOptions};
pub use policy::{POLICY_CHOICES, PolicyContext, make_policy, parse_policy};
pub use protocol::Command;

use appeal_core::Robot;
use appeal_sim::SimRobot;
use sim::{Remote, ServedRobot};
use std::net::SocketAddr;
use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// A running server. Dropping it leaves the server running until the runtime ends; call
/// [`Server::shutdown`] to stop it.
pub struct Server {
    addr: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    task: JoinHandle<std::io::Result<()>>,
    requests: std::sync::mpsc::Sender<sim::Request>,
    /// Where the robot is recorded, if it is.
    recording: Option<std::path::PathBuf>,
}

impl Server {
    /// The address it listens on (with the real port when started on port 0).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's URL.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Stops the robot and ends the simulation thread, finishing its recording; the page stays
    /// up, its robot no longer moves. Returns the recording's path, if there is one.
    pub async fn stop_robot(
        &self,
    ) -> Result<Option<std::path::PathBuf>, appeal_record::RecordError> {
        let (reply, answer) = oneshot::channel();
        let answered = match self.requests.send(sim::Request::Finish { reply }) {
            Ok(()) => answer.await.ok(),
            Err(_) => None,
        };
        match (answered, &self.recording) {
            (Some(result), _) => result,
            (None, None) => Ok(None),
            // Stopped twice, or the thread died: the recording cannot be vouched for.
            (None, Some(path)) => Err(appeal_record::RecordError::Io {
                path: path.clone(),
                message: "the simulation thread ended before the recording was finished".into(),
            }),
        }
    }

    /// Stops accepting connections and waits for the server task to end. The simulation thread
    /// ends when the last handle on it is gone.
    pub async fn shutdown(mut self) -> std::io::Result<()> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.task.await.unwrap_or(Ok(()))
    }
}

/// Builds the world model and the simulated robot, starts the simulation thread, binds `addr`
/// and serves the page. Call inside a Tokio runtime.
///
/// Refuses a non-loopback `addr` without an access token ([`Access::token`]).
pub async fn start(options: ServeOptions, addr: SocketAddr) -> Result<Server, SetupError> {
    start_on(options, addr, app::sim_robot).await
}

/// [`start`] with a robot elsewhere instead of the simulator (e.g. appeal-zenoh's `ZenohRobot`):
/// the page shows what the execution layer knows of it (no ground truth, people or boxes) and
/// its failures; `options.sim` only states its limits (`AgentConfig::for_robot`).
pub async fn start_with_robot<R: Robot + Send + 'static>(
    options: ServeOptions,
    addr: SocketAddr,
    robot: R,
) -> Result<Server, SetupError> {
    start_on(options, addr, move |_| Ok(Remote(robot))).await
}

async fn start_on<R: ServedRobot>(
    options: ServeOptions,
    addr: SocketAddr,
    robot: impl FnOnce(app::RobotSetup<'_>) -> Result<R, SetupError> + Send + 'static,
) -> Result<Server, SetupError> {
    if !addr.ip().is_loopback() && options.access.token.is_none() {
        return Err(SetupError::NeedsToken(addr));
    }
    let recording = options.record.as_ref().map(|r| r.path.clone());
    let app = tokio::task::spawn_blocking(move || app::build(options, robot))
        .await
        .map_err(|e| SetupError::Runtime(std::io::Error::other(e.to_string())))??;
    let listener = TcpListener::bind(addr)
        .await
        .map_err(|source| SetupError::Bind { addr, source })?;
    let addr = listener
        .local_addr()
        .map_err(|source| SetupError::Bind { addr, source })?;
    let (stop, stopped) = oneshot::channel::<()>();
    let requests = app.requests.clone();
    let router = server::router(app);
    let task = tokio::spawn(async move {
        axum::serve(listener, router)
            .with_graceful_shutdown(async move {
                let _ = stopped.await;
            })
            .await
    });
    Ok(Server {
        addr,
        stop: Some(stop),
        task,
        requests,
        recording,
    })
}

/// Waits for Ctrl-C, or SIGTERM (what `kill` and service managers send).
async fn interrupted() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        if let Ok(mut term) = signal(SignalKind::terminate()) {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            return;
        }
    }
    let _ = tokio::signal::ctrl_c().await;
}

/// Runs the server until Ctrl-C or SIGTERM, on a runtime of its own (two worker threads). `ready` is called with the bound
/// address once the server accepts connections. At Ctrl-C the robot is stopped and its recording
/// finished; returns the recording's path, if there is one.
pub fn serve_blocking(
    options: ServeOptions,
    addr: SocketAddr,
    ready: impl FnOnce(SocketAddr),
) -> Result<Option<std::path::PathBuf>, SetupError> {
    serve_blocking_on(options, addr, None::<SimRobot>, ready)
}

/// [`serve_blocking`] with `robot` (when given) instead of the simulator, as [`start_with_robot`].
pub fn serve_blocking_on<R: Robot + Send + 'static>(
    options: ServeOptions,
    addr: SocketAddr,
    robot: Option<R>,
    ready: impl FnOnce(SocketAddr),
) -> Result<Option<std::path::PathBuf>, SetupError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .thread_name("appeal-web")
        .build()
        .map_err(SetupError::Runtime)?;
    runtime.block_on(async move {
        let server = match robot {
            Some(r) => start_with_robot(options, addr, r).await?,
            None => start(options, addr).await?,
        };
        ready(server.addr());
        // Open WebSockets would hold up a graceful shutdown; the page reconnects to a new server.
        interrupted().await;
        Ok(server.stop_robot().await?)
    })
}
