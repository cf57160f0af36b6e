//! `appeal serve`: the deliberation layer — the simulated robot behind a web page.
//!
//! Starts the simulated robot, its execution layer and a web server, and prints the URL. On the
//! page a person adds navigation tasks (click the map or pick a named goal), cancels them, pauses,
//! changes the speed and the expansion policy, and watches the robot, its laser, the people and
//! boxes, the optimal path, the target point and the projected alternatives, and the HTN plan.
//! Without a MAP the bundled generated office (with its goals) is used.
//!
//! `--learn online --data DATA.csv` (the flags of `appeal run`, [`super::online::LearnArgs`]):
//! the robot learns while it works. One learner decides whichever policy is picked (at start and
//! from the page's menu it only changes the learner's base policy, so its examples and model go
//! on), its new examples are appended to the data set after every task and at the end, and the
//! page shows its status line. The data set is read before anything is built (one that is not a
//! data set is refused and left alone) and never overwritten, as for `run`.

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;

use anyhow::{Context, bail};
use appeal_agent::{ExpansionPolicy, LearnedModel, PolicySpec, ProjectionMode};
use appeal_core::Pose2;
use appeal_map::{OfficeParams, generate_office, load_goals, load_map, validate_goals_for_radius};
use appeal_web::{PolicyContext, ServeOptions};
use std::sync::{Arc, Mutex, MutexGuard};

use super::common::{ScenarioArgs, SeedArg, load_agent, load_sim};
use super::online::{DataSet, LearnArgs, OnlineRun};
use super::run::RobotKind;
use super::zenoh_args::{DEFAULT_ENDPOINT, ZenohArgs, interrupt_flag};
use appeal_zenoh::{RobotOptions, ZenohRobot};
use std::time::Duration;

/// Serve the simulated robot on a web page: give it navigation tasks and watch it plan.
#[derive(Debug, clap::Args)]
#[command(mut_arg("seed", |a| a
    .help("Seed of the simulator's noise, boxes and people, and of RANDOM")
    .default_value("0")))]
pub struct ServeArgs {
    /// The map and its goals (offered on the page by name; optional with a MAP), the world, the
    /// robot and the execution layer's configuration, as for `appeal run`.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Where the robot starts, X,Y,THETA in the map frame (metres, radians). Default: the first
    /// goal, facing +x.
    #[arg(long, value_name = "X,Y,THETA")]
    pub start: Option<Pose2>,
    /// A learned model of ApproachPoint durations (for the projecting policies).
    #[arg(long, value_name = "model.json")]
    pub model: Option<PathBuf>,
    /// Project at each expansion (sync, reproducible) or on a worker thread while the robot
    /// drives (async; at high speeds its answers come late and the default expansion is used).
    #[arg(long, value_enum, default_value_t = Projection::Sync)]
    pub projection: Projection,
    /// The expansion policy at start: default, random, coded, proj or proj:K.
    #[arg(long, default_value = "default", value_name = "POLICY")]
    pub policy: String,
    /// TCP port; 0 picks a free one.
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on. Keep 127.0.0.1 unless others on the network should steer the robot:
    /// any other address needs an access token (--token, $APPEAL_TOKEN, or one generated and
    /// printed with the URL).
    #[arg(long, default_value = "127.0.0.1", value_name = "ADDR")]
    pub bind: IpAddr,
    /// The access token (16-256 characters of A-Z a-z 0-9 - _ . ~). Commands and task changes
    /// without it get 401, and so does viewing unless --public-view. Optional on 127.0.0.1 but
    /// honoured when given. Prefer $APPEAL_TOKEN: a command line is visible to other users.
    #[arg(long, value_name = "TOKEN")]
    pub token: Option<String>,
    /// With a token: let anyone watch (page, map, live stream) without it; steering still needs it.
    #[arg(long)]
    pub public_view: bool,
    /// A further origin whose pages may use the API (scheme://host[:port]); repeatable. The
    /// server's own page is always allowed, requests without Origin (curl) too; others get 403.
    #[arg(long, value_name = "ORIGIN")]
    pub allow_origin: Vec<String>,
    /// Most viewers connected at once; more get 503.
    #[arg(long, default_value_t = 128, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub max_viewers: u64,
    /// Most tasks waiting in the queue; a task beyond it gets 409 (queue_full).
    #[arg(long, default_value_t = 100, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub max_queue: u64,
    #[command(flatten)]
    pub seed: SeedArg,
    /// Simulated seconds per wall-clock second at start (0.1 to 50).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Start with the simulation paused.
    #[arg(long)]
    pub paused: bool,
    /// People walking about (without --world).
    #[arg(long, default_value_t = 2)]
    pub people: usize,
    /// Unexpected boxes in corridors and doorways (without --world).
    #[arg(long, default_value_t = 2)]
    pub boxes: usize,
    /// State messages per second to each viewer (10 to 60).
    #[arg(long, default_value_t = 20.0, value_name = "HZ")]
    pub publish_hz: f64,
    /// Record what the robot does, as `appeal run --record` (finished at Ctrl-C).
    #[command(flatten)]
    pub record: super::record::RecordArgs,
    /// Overwrite an existing recording.
    #[arg(long)]
    pub force: bool,
    /// The robot: the in-process simulator, or a ROS 2 robot over zenoh (`appeal robot serve`, or
    /// a real one behind zenoh-bridge-ros2dds) standing at --start; the page then shows what the
    /// execution layer knows of it (no ground truth, people or boxes).
    #[arg(long, value_enum, default_value_t = RobotKind::Sim)]
    pub robot: RobotKind,
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// With --robot zenoh: the robot steps once per cmd_vel (`appeal robot serve --lockstep`).
    #[arg(long)]
    pub lockstep: bool,
    /// With --robot zenoh: wall-clock seconds without news after which the robot is gone.
    #[arg(long, default_value_t = 2.0, value_name = "S")]
    pub robot_timeout: f64,
    // Learning while working: the flags of `appeal run --learn online`, one definition.
    #[command(flatten)]
    pub learning: LearnArgs,
}

/// `--learn online` behind the page: one learner, started at the first policy the server asks
/// for (it needs the server's world model) and given every later one as its new base policy.
struct ServeLearning {
    data: DataSet,
    seed: u64,
    run: Mutex<Option<OnlineRun>>,
}

impl ServeLearning {
    fn lock(&self) -> MutexGuard<'_, Option<OnlineRun>> {
        // A panic elsewhere must not cost the examples: the state is still consistent.
        self.run.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl appeal_web::Learning for ServeLearning {
    fn policy(
        &self,
        spec: PolicySpec,
        ctx: &PolicyContext<'_>,
    ) -> Result<Box<dyn ExpansionPolicy>, String> {
        let mut run = self.lock();
        let handle = match run.as_mut() {
            Some(r) => {
                r.handle.lock().set_base(spec).map_err(|e| e.to_string())?;
                r.handle.clone()
            }
            None => {
                let started = self
                    .data
                    .start(spec, ctx.world, self.seed)
                    .map_err(|e| format!("{e:#}"))?;
                let handle = started.handle.clone();
                *run = Some(started);
                handle
            }
        };
        Ok(Box::new(handle))
    }

    fn task_ended(&self) -> Result<(), String> {
        match &mut *self.lock() {
            Some(r) => r.persist().map_err(|e| format!("{e:#}")),
            None => Ok(()),
        }
    }

    fn status(&self) -> String {
        match &*self.lock() {
            Some(r) => r.status(),
            None => "learning online: not started".into(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Projection {
    Sync,
    Async,
}

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    // The token first: a bad one is refused before the world model is built.
    let from_env = std::env::var("APPEAL_TOKEN").ok().filter(|t| !t.is_empty());
    let token = match args.token.clone().or(from_env) {
        Some(t) => Some(t),
        None if !args.bind.is_loopback() => Some(appeal_web::generate_token()?),
        None => None,
    };
    let query = token
        .as_ref()
        .map_or_else(String::new, |t| format!("?token={t}"));
    let access = appeal_web::Access {
        token,
        public_view: args.public_view,
        allowed_origins: args.allow_origin.clone(),
    };
    access.check()?;
    // The learning's options and data set next: a file that is not a data set is refused (and
    // left alone) before the world model is built.
    let learning = match args.learning.read(args.seed.seed)? {
        Some(data) => {
            if args.model.is_some() {
                bail!(
                    "--learn online fits its own model from --data; drop --model (or learn \
                     offline with `appeal learn`)"
                );
            }
            if args.projection == Projection::Async {
                bail!("--learn online projects synchronously; drop --projection async");
            }
            Some(Arc::new(ServeLearning {
                data,
                seed: args.seed.seed,
                run: Mutex::new(None),
            }))
        }
        None => None,
    };
    let sc = &args.scenario;
    let (grid, goals, map_name) = match &sc.map {
        Some(path) => {
            let map =
                load_map(path).with_context(|| format!("cannot load map {}", path.display()))?;
            let goals = match &sc.goals {
                Some(g) => {
                    load_goals(g).with_context(|| format!("cannot load goals {}", g.display()))?
                }
                None => Vec::new(),
            };
            let name = path
                .file_name()
                .map_or_else(|| "map".into(), |n| n.to_string_lossy().into_owned());
            (map.grid, goals, name)
        }
        None => {
            if sc.goals.is_some() {
                bail!("--goals needs a MAP: the bundled office comes with its own goals");
            }
            let office = generate_office(&OfficeParams::with_seed(sc.office_seed))
                .context("cannot generate the bundled office")?;
            (office.grid, office.goals, "generated office".to_owned())
        }
    };
    let mut sim = load_sim(sc.sim.as_deref(), sc.world.as_deref())?;
    if sc.world.is_none() {
        sim.world.people.count = args.people;
        sim.world.boxes.count = args.boxes;
    }
    if !goals.is_empty() {
        validate_goals_for_radius(&grid, sim.robot.radius, &goals)
            .context("the goals do not fit the map")?;
    }
    let start = match (args.start, goals.first()) {
        (Some(p), _) => p,
        (None, Some(g)) => Pose2::new(g.x, g.y, 0.0),
        (None, None) => bail!("give --start X,Y,THETA (or --goals, whose first goal is the start)"),
    };
    let mut options = ServeOptions::new(grid, goals, start);
    options.map_name = map_name;
    options.sim = sim;
    options.agent = load_agent(sc.config.as_deref())?;
    options.seed = args.seed.seed;
    options.policy = args.policy;
    if let Some(path) = &args.model {
        let model = LearnedModel::load(path)
            .with_context(|| format!("cannot use {} as a cost model", path.display()))?;
        options.model = Some(std::sync::Arc::new(model));
    }
    options.projection = match args.projection {
        Projection::Sync => ProjectionMode::Synchronous,
        Projection::Async => ProjectionMode::Asynchronous,
    };
    options.speed = args.speed;
    options.paused = args.paused;
    options.publish_hz = args.publish_hz;
    options.limits.max_viewers = args.max_viewers as usize;
    options.limits.max_queue = args.max_queue as usize;
    options.learning = learning.clone().map(|l| l as Arc<dyn appeal_web::Learning>);
    if let Some(path) = &args.record.record {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        options.record = Some(appeal_web::RecordTo {
            path: path.clone(),
            options: appeal_record::RecordOptions {
                scan_every: args.record.record_scan_every,
                force: args.force,
            },
            command: std::env::args().collect(),
            model: super::record::read_model(args.model.as_deref())?,
        });
    }
    let addr = SocketAddr::new(args.bind, args.port);
    options.access = access;
    let robot = match args.robot {
        RobotKind::Sim => None,
        RobotKind::Zenoh => {
            if !(args.robot_timeout.is_finite() && args.robot_timeout > 0.0) {
                bail!("--robot-timeout must be a positive number of seconds");
            }
            let session = args.zenoh.session(None, Some(DEFAULT_ENDPOINT)).open()?;
            let robot_options = RobotOptions {
                lockstep: args.lockstep,
                timeout: Duration::from_secs_f64(args.robot_timeout),
                ..RobotOptions::default()
            };
            Some(
                ZenohRobot::connect(session, args.zenoh.keys()?, robot_options)?
                    .with_interrupt(interrupt_flag("the robot")?),
            )
        }
    };
    let remote = robot.is_some();
    println!("building the world model (segmentation, cost map) …");
    let recorded = appeal_web::serve_blocking_on(options, addr, robot, |addr| {
        println!("appeal serve: open http://{addr}/{query}  (Ctrl-C stops)");
    });
    // What was learned is saved (the simulation thread did at its end; this retries a failure
    // there) and told before a failure to finish the recording is.
    if let Some(run) = learning.as_ref().and_then(|l| l.lock().take()) {
        finish_learning(run)?;
    }
    let recorded = recorded?;
    if remote {
        // Ctrl-C also reached the robot's interrupt flag: give the simulation thread a few
        // control periods to see it and publish the zero twist (the robot's watchdog covers
        // the rest).
        std::thread::sleep(Duration::from_millis(300));
    }
    if let Some(path) = recorded {
        println!("recorded {}", path.display());
    }
    Ok(())
}

/// Appends what is left to the data set and says what was learned.
fn finish_learning(mut run: OnlineRun) -> anyhow::Result<()> {
    let unsaved = run.handle.lock().untaken().len();
    run.persist().with_context(|| {
        format!("{unsaved} examples learned since the last task could not be saved")
    })?;
    println!(
        "learned {} examples, appended to {}; {}",
        run.added,
        run.data.display(),
        run.model_examples()
            .map_or("no model yet".into(), |n| format!(
                "model from {n} examples"
            ))
    );
    Ok(())
}
