//! The remote projection service on two zenoh sessions over 127.0.0.1: the remote answers are
//! the local ones (the same mission, decision for decision), a server that goes away mid-run
//! leaves the run to the local search (counted), a malformed request gets an error reply and
//! the server goes on, and a server that never answers costs at most the timeout.

mod common;

use appeal_agent::projection::{ProjectionProblem, project};
use appeal_agent::{
    AgentConfig, AnalyticModel, CostModel, ExpansionPolicy, PolicySpec, ProjectedBy,
    ProjectionConfig, ProjectionMode, Projector,
};
use appeal_lab::{MissionOptions, MissionResult, Scenario, run_mission_observed};
use appeal_sim::SimConfig;
use appeal_zenoh::projection::{ProjectionRequest, RemoteError, fingerprint};
use appeal_zenoh::{
    Keys, ProjectionService, RemoteProjector, Session, SessionOptions, serve_projection,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use zenoh::Wait;

const SEED: u64 = 5;
const MODEL: &str = "analytic";
const TIMEOUT: Duration = Duration::from_millis(2000);

fn scenario() -> Scenario {
    Scenario::generated(3, SimConfig::default(), AgentConfig::default()).unwrap()
}

fn model() -> Arc<dyn CostModel> {
    Arc::new(AnalyticModel::default())
}

/// A projection server on its own session listening at `ep`, until the flag is set.
struct Server {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<(u64, u64)>>,
}

impl Server {
    fn start(scenario: &Scenario, ep: &str) -> Server {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let world = Arc::clone(&scenario.world);
        let session = SessionOptions::listen_on(ep).open().unwrap();
        let handle = std::thread::spawn(move || {
            let service = ProjectionService::new(world, model(), MODEL.into());
            let report =
                serve_projection(&session, &Keys::default(), &service, &flag, |_, _| {}).unwrap();
            drop(session);
            (report.answered, report.refused)
        });
        Server {
            stop,
            handle: Some(handle),
        }
    }

    /// Stops it (its queryable and session close) and says how many it answered and refused.
    fn stop(&mut self) -> (u64, u64) {
        self.stop.store(true, Ordering::SeqCst);
        self.handle
            .take()
            .map(|h| h.join().unwrap())
            .unwrap_or((0, 0))
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop();
    }
}

fn client(ep: &str) -> Session {
    let session = SessionOptions::connect_to(ep).open().unwrap();
    // Until the two sessions have met, queries find no queryable.
    std::thread::sleep(Duration::from_millis(300));
    session
}

fn remote(session: &Session, scenario: &Scenario, model: &str) -> RemoteProjector {
    RemoteProjector::new(
        session,
        &Keys::default(),
        TIMEOUT,
        &scenario.world,
        model.into(),
    )
    .unwrap()
}

fn policy(scenario: &Scenario, projector: Option<Box<dyn Projector>>) -> Box<dyn ExpansionPolicy> {
    PolicySpec::Proj(None)
        .build_with(
            &scenario.world,
            SEED,
            Some(model()),
            ProjectionMode::Synchronous,
            projector,
        )
        .unwrap()
}

/// g0 → g1 → g2 on the simulator; `at_step(robot seconds)` is called every control step.
fn mission(
    scenario: &Scenario,
    policy: Box<dyn ExpansionPolicy>,
    mut at_step: impl FnMut(f64),
) -> MissionResult {
    run_mission_observed(
        scenario,
        &[0, 1, 2],
        policy,
        SEED,
        &MissionOptions::default(),
        Vec::new(),
        |_| {},
        |_, s| at_step(s.observation.stamp.as_secs_f64()),
    )
    .unwrap()
}

/// Everything of a mission that decisions shape (not the search times).
fn assert_same_mission(a: &MissionResult, b: &MissionResult) {
    assert_eq!(a.reports, b.reports);
    assert_eq!(a.approaches, b.approaches);
    assert_eq!(a.trajectory, b.trajectory);
    assert_eq!(a.seconds.to_bits(), b.seconds.to_bits());
    let (sa, sb) = (
        a.policy_stats.clone().unwrap(),
        b.policy_stats.clone().unwrap(),
    );
    assert_eq!(
        (sa.decisions, sa.searches, sa.nodes),
        (sb.decisions, sb.searches, sb.nodes)
    );
}

#[test]
fn remote_equals_local_and_falls_back_when_the_server_goes() {
    let scenario = scenario();
    let local = mission(&scenario, policy(&scenario, None), |_| {});
    let stats = local.policy_stats.clone().unwrap();
    assert!(stats.searches >= 4, "{stats:?}");
    assert_eq!((stats.remote, stats.fallback), (0, 0));

    let ep = common::endpoint(common::free_port());
    let mut server = Server::start(&scenario, &ep);
    let session = client(&ep);
    let all_remote = mission(
        &scenario,
        policy(
            &scenario,
            Some(Box::new(remote(&session, &scenario, MODEL))),
        ),
        |_| {},
    );
    assert_same_mission(&local, &all_remote);
    let s = all_remote.policy_stats.unwrap();
    assert_eq!((s.remote, s.fallback), (s.searches, 0), "{s:?}");

    // The server goes away after the first task's first seconds: the rest is projected here,
    // and the mission is still the same one.
    let killed_at = local.reports[0].seconds / 2.0;
    let mut answered = None;
    let halfway = mission(
        &scenario,
        policy(
            &scenario,
            Some(Box::new(remote(&session, &scenario, MODEL))),
        ),
        |t| {
            if t >= killed_at && answered.is_none() {
                answered = Some(server.stop());
            }
        },
    );
    assert_same_mission(&local, &halfway);
    let s = halfway.policy_stats.unwrap();
    let (answered, refused) = answered.expect("the server was stopped mid-run");
    assert!(s.remote >= 1 && s.fallback >= 1, "{s:?}");
    assert_eq!(s.remote + s.fallback, s.searches);
    assert_eq!(refused, 0);
    // The first mission's answers and these.
    assert_eq!(answered, stats.searches + s.remote);
}

/// A problem from g0 to g2 of the scenario, and the local answer.
fn problem_parts(scenario: &Scenario) -> (appeal_mdp::Path, appeal_core::Vec2, f64) {
    let goal = scenario.goals[2].position();
    let start = scenario.start_pose(0, 2);
    let path = scenario
        .world
        .policy(goal)
        .unwrap()
        .path_from(start.position())
        .unwrap();
    (path, goal, start.theta)
}

#[test]
fn malformed_or_foreign_requests_get_error_replies_and_the_server_goes_on() {
    let scenario = scenario();
    let ep = common::endpoint(common::free_port());
    let mut server = Server::start(&scenario, &ep);
    let session = client(&ep);
    let key = Keys::default().projection();
    let ask = |payload: Vec<u8>| -> Result<Vec<u8>, String> {
        let replies = session
            .get(&key)
            .payload(payload)
            .timeout(TIMEOUT)
            .wait()
            .unwrap();
        let reply = replies.recv().expect("a reply");
        match reply.into_result() {
            Ok(s) => Ok(s.payload().to_bytes().into_owned()),
            Err(e) => Err(String::from_utf8_lossy(&e.payload().to_bytes()).into_owned()),
        }
    };
    let err = ask(b"{ not json".to_vec()).unwrap_err();
    assert!(err.contains("malformed projection request"), "{err}");

    let (path, goal, theta0) = problem_parts(&scenario);
    let model = model();
    let p = ProjectionProblem {
        world: &scenario.world,
        model: &*model,
        path: &path,
        goal,
        s0: 0.0,
        theta0,
        config: ProjectionConfig::default(),
    };
    let world = appeal_zenoh::projection::world_fingerprint(&scenario.world);
    let good = ProjectionRequest::new(&p, &world, MODEL);
    let mut bad = good.clone();
    bad.path.cells[3] = [1_000_000, 2];
    let err = ask(serde_json::to_vec(&bad).unwrap()).unwrap_err();
    assert!(
        err.contains("path.cells") && err.contains("outside the map"),
        "{err}"
    );
    let mut bad = good.clone();
    bad.s0 = f64::NAN; // written as null: not a number at all
    assert!(ask(serde_json::to_vec(&bad).unwrap()).is_err());
    let mut bad = good.clone();
    bad.path.cell_arc_lengths.pop();
    let err = ask(serde_json::to_vec(&bad).unwrap()).unwrap_err();
    assert!(err.contains("cell arc lengths"), "{err}");
    let err = ask(serde_json::to_vec(&ProjectionRequest::new(&p, &world, "another")).unwrap())
        .unwrap_err();
    assert!(err.contains("another model"), "{err}");

    // Still serving, and the answer is the local search's, bit for bit.
    let answer: appeal_zenoh::projection::ProjectionAnswer =
        serde_json::from_slice(&ask(serde_json::to_vec(&good).unwrap()).unwrap()).unwrap();
    assert_eq!(answer.result, project(&p));
    assert!(answer.result.is_some());

    // A projector with the wrong model is refused and falls back to the same answer.
    let mut wrong = remote(&session, &scenario, "another");
    let got = wrong.project(&p);
    assert_eq!((got.by, got.result), (ProjectedBy::Fallback, project(&p)));
    assert!(matches!(
        wrong.last_error().lock().unwrap().clone(),
        Some(RemoteError::Refused(m)) if m.contains("another model")
    ));
    assert_eq!(server.stop(), (1, 6));
}

#[test]
fn a_server_that_never_answers_costs_at_most_the_timeout() {
    let scenario = scenario();
    let ep = common::endpoint(common::free_port());
    let server = SessionOptions::listen_on(&ep).open().unwrap();
    let key = Keys::default().projection();
    // Takes every query and never replies.
    let held = Arc::new(std::sync::Mutex::new(Vec::new()));
    let keep = Arc::clone(&held);
    let _queryable = server
        .declare_queryable(&key)
        .callback(move |q| keep.lock().unwrap().push(q))
        .wait()
        .unwrap();
    let session = client(&ep);
    let (path, goal, theta0) = problem_parts(&scenario);
    let model = model();
    let p = ProjectionProblem {
        world: &scenario.world,
        model: &*model,
        path: &path,
        goal,
        s0: 0.0,
        theta0,
        config: ProjectionConfig::default(),
    };
    for ms in [50, 300] {
        let timeout = Duration::from_millis(ms);
        let mut r = RemoteProjector::new(
            &session,
            &Keys::default(),
            timeout,
            &scenario.world,
            MODEL.into(),
        )
        .unwrap();
        let t = Instant::now();
        let got = r.project(&p);
        let took = t.elapsed();
        assert_eq!((got.by, got.result), (ProjectedBy::Fallback, project(&p)));
        assert!(
            took >= timeout && took < timeout + Duration::from_millis(1500),
            "{took:?} for a timeout of {timeout:?}"
        );
        assert_eq!(
            r.last_error().lock().unwrap().clone(),
            Some(RemoteError::Timeout(timeout))
        );
    }
    assert_eq!(
        held.lock().unwrap().len(),
        2,
        "both queries reached the server"
    );
}

#[test]
fn fingerprints_tell_worlds_and_models_apart() {
    let a = scenario();
    let other = Scenario::generated(4, SimConfig::default(), AgentConfig::default()).unwrap();
    let w = appeal_zenoh::projection::world_fingerprint;
    assert_eq!(w(&a.world), w(&scenario().world));
    assert_ne!(w(&a.world), w(&other.world));
    let slower = SimConfig {
        robot: appeal_sim::RobotConfig {
            v_max: 0.3,
            ..SimConfig::default().robot
        },
        ..SimConfig::default()
    };
    let slow = Scenario::generated(3, slower, AgentConfig::default()).unwrap();
    assert_ne!(
        w(&a.world),
        w(&slow.world),
        "the robot's limits shape the world's config"
    );
    assert_ne!(fingerprint(b"{}"), fingerprint(b"{ }"));
    assert_eq!(fingerprint(b"").len(), 64);
}
