//! Reliability under stress: many random navigation tasks on several generated offices whose true
//! world has boxes and walking people the map does not know.
//!
//! The paper's claim this measures (Section 4): "Due to the exception handling performed in
//! APPEAL, complete action failures are very rare. In the experiments, an unrecoverable failure
//! occurred with a probability of less than 0.001." A task fails unrecoverably when its MDPgoto
//! ends in a failure after every alternative expansion was tried, or when it is rejected.
//!
//! Work is split into independent episodes, each one seeded robot driving a random walk over the
//! goals of one office (episode `e` on office `e mod offices`). Offices are built one at a time
//! and dropped when their episodes are done (a scenario caches a navigation policy per goal, tens
//! of megabytes). Every episode goes through the same
//! [`run_mission`] as `appeal run`, with the episode seed as both the simulator seed and the
//! expansion policy's seed, so any failure reproduces with
//! `appeal run --office-seed O --sequence g…,g… --seed S` (see [`StressFailure::sequence`]).
//! Episodes run in parallel (rayon) and are reported in episode order: the report depends on the
//! seed alone, not on the number of threads.
//!
//! Nothing may hang: every navigation task has a robot-time bound (the execution layer's
//! `task_time_base + task_time_per_metre × path length`), and every elementary task its own. The
//! mission is given a robot-time limit of twice the sum of its tasks' bounds; a task that has not
//! ended by then is reported as [`HUNG`].

use crate::collect::{derive_seed, random_sequence};
use crate::fault_stats::{LocalizationStats, TaskTime, hit, localization};
use crate::faults::{FaultMix, FaultsFile, schedule};
use crate::mission::{MissionError, MissionOptions, run_mission_with_faults};
use crate::scenario::{Scenario, ScenarioError};
use appeal_agent::{ExpansionPolicy, PolicyError, RunEnd, TaskOutcome, TaskReport};
use appeal_core::{Pose2, Vec2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use thiserror::Error;

/// The reason recorded for a task that did not end within its mission's robot-time limit.
pub const HUNG: &str = "hung";

/// Boxes within this distance (m) of a failed task's end pose are listed with it.
pub const NEARBY: f64 = 2.0;

/// A failed task whose pose estimate ended farther than this (m) from the true pose is counted
/// as `lost`: the localizer failed, and the driving went wrong because of it.
pub const LOST: f64 = 1.0;

/// The paper's bound on the rate of unrecoverable failures.
pub const TARGET_RATE: f64 = 0.001;

/// How many tasks, and how they are split.
#[derive(Clone, Debug)]
pub struct StressOptions {
    /// Navigation tasks in all.
    pub tasks: usize,
    /// Navigation tasks per episode (one seeded robot each).
    pub tasks_per_episode: usize,
    /// Seed of the episodes' seeds and goal sequences.
    pub seed: u64,
    /// Where to draw a picture of every failed task (`None`: no pictures).
    pub pictures: Option<PathBuf>,
    /// Faults to inject (a FAULTS.toml and which of its kinds), drawn per episode from its seed.
    pub faults: Option<(Arc<FaultsFile>, FaultMix)>,
}

impl Default for StressOptions {
    fn default() -> Self {
        StressOptions {
            tasks: 1000,
            tasks_per_episode: 10,
            seed: 1,
            pictures: None,
            faults: None,
        }
    }
}

/// One office of a stress run: the seed it was generated from and the scenario.
struct Office {
    seed: u64,
    scenario: Scenario,
}

/// Why a stress run could not run (tasks failing are its result, not errors).
#[derive(Debug, Error)]
pub enum StressError {
    #[error("a stress run needs at least one office")]
    NoOffices,
    #[error("--tasks and --tasks-per-episode must be at least 1")]
    NoTasks,
    #[error("cannot build the expansion policy: {0}")]
    Policy(#[from] PolicyError),
    #[error("office {seed}: {source}")]
    Office { seed: u64, source: ScenarioError },
    #[error("cannot create the pictures directory {path}: {source}")]
    Pictures {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("episode {episode} (office {office_seed}, seed {seed}): {source}")]
    Mission {
        episode: usize,
        office_seed: u64,
        seed: u64,
        source: MissionError,
    },
}

/// A task that did not end in `done`, with what it takes to reproduce it.
#[derive(Clone, Debug, Serialize)]
pub struct StressFailure {
    /// The reason: `timeout`, `blocked`, `stuck`, `collision`, `no_path`, `rejected`,
    /// `cancelled` or [`HUNG`].
    pub reason: String,
    /// The rejection message, for `rejected`.
    pub detail: Option<String>,
    pub office_seed: u64,
    pub episode: usize,
    /// The episode seed: simulator and expansion policy (`appeal run --seed`).
    pub seed: u64,
    /// The task's name, `g3→g7`.
    pub task: String,
    /// Its position in the episode (0 = first).
    pub index: usize,
    /// The goal names the episode visited up to the end of this task (`appeal run --sequence`).
    pub sequence: Vec<String>,
    pub seconds: f64,
    pub approaches: usize,
    pub recoveries: usize,
    pub from: Option<Pose2>,
    /// The execution layer's pose estimate at the end, and the true pose (ground truth).
    pub end_pose: Option<Pose2>,
    pub true_end_pose: Option<Pose2>,
    /// Distance between the two (m): a large one means localization failed, not driving.
    pub localization_error: Option<f64>,
    /// Centres of the unexpected boxes within [`NEARBY`] of the end pose (ground truth, for
    /// diagnosis: a box in a doorway looks different from a controller stuck in an empty one).
    pub boxes_nearby: Vec<Vec2>,
    /// The task's HTN plan as it stood at the end (which elementary tasks failed, and why).
    pub plan: Option<String>,
    /// A command line that reproduces it; filled in by the caller, which knows its own flags.
    pub reproduce: Option<String>,
    /// The picture of its trajectory, relative to the pictures directory.
    pub picture: Option<String>,
    /// Why the picture could not be drawn (a missing picture must not cost the other results).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub picture_error: Option<String>,
}

/// An episode in which the robot's bumper fired.
#[derive(Clone, Debug, Serialize)]
pub struct CollisionEpisode {
    pub office_seed: u64,
    pub episode: usize,
    pub seed: u64,
    pub collisions: usize,
    /// The tasks whose plan shows a task that failed with `collision`.
    pub tasks: Vec<String>,
    /// The whole episode's goal sequence.
    pub sequence: Vec<String>,
    pub reproduce: Option<String>,
}

/// Per-office counts.
#[derive(Clone, Debug, Default, Serialize)]
pub struct OfficeStats {
    pub office_seed: u64,
    pub tasks: usize,
    pub failures: usize,
    pub collisions: usize,
}

/// What a stress run found.
#[derive(Clone, Debug, Serialize)]
pub struct StressReport {
    pub policy: String,
    pub seed: u64,
    pub tasks: usize,
    pub done: usize,
    /// Tasks that did not end in `done`: the unrecoverable failures.
    pub failed: usize,
    /// `failed / tasks`.
    pub failure_rate: f64,
    /// Whether the rate is below the paper's 0.001.
    pub meets_target: bool,
    /// Failed tasks by reason.
    pub by_reason: BTreeMap<String, usize>,
    /// Failed tasks that ended with the pose estimate more than [`LOST`] from the truth.
    pub lost: usize,
    /// Bumper events in all.
    pub collisions: usize,
    /// Navigation tasks during which some elementary task failed with `collision` (recovered or
    /// not).
    pub tasks_with_collision: usize,
    /// Alternative expansions used, in all.
    pub recoveries: usize,
    pub approaches: usize,
    /// Mean robot time per task, over all tasks and over the tasks done (s).
    pub mean_seconds: f64,
    pub mean_seconds_done: f64,
    pub simulated_seconds: f64,
    pub episodes: usize,
    pub offices: Vec<OfficeStats>,
    pub failures: Vec<StressFailure>,
    pub collision_episodes: Vec<CollisionEpisode>,
    /// The injected fault variant (`None`: fault-free).
    pub fault: Option<String>,
    /// Injected faults that started, in all.
    pub faults_started: usize,
    /// The pose estimate lost and regained (against ground truth), over every episode.
    pub localization: LocalizationStats,
    /// Every task's time, for pairing with a fault-free run.
    #[serde(skip)]
    pub task_times: Vec<TaskTime>,
}

/// One episode's share of the report.
struct EpisodeOut {
    office: usize,
    tasks: usize,
    done: usize,
    seconds: f64,
    seconds_done: f64,
    recoveries: usize,
    approaches: usize,
    collisions: usize,
    tasks_with_collision: usize,
    simulated: f64,
    failures: Vec<StressFailure>,
    collision_episode: Option<CollisionEpisode>,
    task_times: Vec<TaskTime>,
    localization: LocalizationStats,
    faults_started: usize,
}

/// Whether a rendered plan shows a task or an expansion that failed with `collision`.
fn mentions_collision(plan: &str) -> bool {
    plan.lines().any(|l| l.contains(": collision"))
}

/// The reason key and detail of a task outcome, `None` for done (the experiment report counts
/// failures by the same keys).
pub(crate) fn reason(outcome: &TaskOutcome) -> Option<(String, Option<String>)> {
    match outcome {
        TaskOutcome::Done => None,
        TaskOutcome::Failed(f) => Some((f.as_str().to_owned(), None)),
        TaskOutcome::Cancelled => Some(("cancelled".to_owned(), None)),
        TaskOutcome::Rejected(why) => Some(("rejected".to_owned(), Some(why.clone()))),
    }
}

/// The robot-time limit of a mission: twice the sum of its tasks' bounds plus a minute.
fn mission_limit(scenario: &Scenario, sequence: &[usize]) -> Duration {
    let config = scenario.world.config();
    let mut total = 60.0;
    for w in sequence.windows(2) {
        let length = scenario
            .world
            .policy(scenario.goals[w[1]].position())
            .ok()
            .and_then(|p| p.path_from(scenario.goals[w[0]].position()).ok())
            .map_or(0.0, |path| path.length());
        total += 2.0 * (config.task_time_base + config.task_time_per_metre * length);
    }
    Duration::from_secs_f64(total)
}

/// Draws a failed task's trajectory into `dir`; the file name.
fn failure_picture(
    scenario: &Scenario,
    trajectory: &[crate::mission::TrajectoryPoint],
    report: &TaskReport,
    f: &StressFailure,
    dir: &std::path::Path,
) -> Result<String, appeal_viz::VizError> {
    let from = trajectory.partition_point(|t| t.t < report.started - 1e-9);
    let to = trajectory.partition_point(|t| t.t <= report.ended + 1e-9);
    let name = format!("episode{:05}-task{:02}.png", f.episode, f.index);
    let place = match &scenario.source {
        crate::scenario::Source::Files { map, .. } => map
            .file_name()
            .map_or_else(|| map.display().to_string(), |n| n.to_string_lossy().into()),
        crate::scenario::Source::Generated { seed } => format!("office {seed}"),
    };
    let title = format!(
        "{} — {} after {:.1} s ({place}, seed {})",
        f.task, f.reason, f.seconds, f.seed
    );
    crate::pictures::save_failure_picture(
        &scenario.grid,
        &trajectory[from..to.max(from)],
        report.goal,
        &title,
        &dir.join(&name),
    )?;
    Ok(name)
}

#[allow(clippy::too_many_arguments)]
fn episode<F>(
    office: &Office,
    k: usize,
    opts: &StressOptions,
    make_policy: &F,
    e: usize,
    len: usize,
    done_tasks: &AtomicUsize,
    progress: &(impl Fn(usize) + Sync),
) -> Result<EpisodeOut, StressError>
where
    F: Fn(&Scenario, u64) -> Result<Box<dyn ExpansionPolicy>, PolicyError> + Sync,
{
    let scenario = &office.scenario;
    let seed = derive_seed(opts.seed, e as u64);
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, 1));
    let sequence = random_sequence(scenario.goals.len(), len + 1, &mut rng);
    let names: Vec<String> = sequence
        .iter()
        .map(|&g| scenario.goals[g].name.clone())
        .collect();
    let policy = make_policy(scenario, seed)?;
    let options = MissionOptions {
        limit: mission_limit(scenario, &sequence),
        trajectory: true,
        expansions: false,
        plans: true,
    };
    let faults = opts.faults.as_ref().map_or_else(Vec::new, |(file, mix)| {
        schedule(file, *mix, scenario, &sequence, seed)
    });
    let result =
        run_mission_with_faults(scenario, &sequence, policy, seed, &options, faults, |_| {
            progress(done_tasks.fetch_add(1, Ordering::Relaxed) + 1);
        })
        .map_err(|source| StressError::Mission {
            episode: e,
            office_seed: office.seed,
            seed,
            source,
        })?;

    let failure = |index: usize, reason: String, detail, r: Option<&TaskReport>| StressFailure {
        reason,
        detail,
        office_seed: office.seed,
        episode: e,
        seed,
        task: r.map_or_else(
            || crate::mission::task_name(scenario, sequence[index], sequence[index + 1]),
            |r| r.name.clone(),
        ),
        index,
        // With faults, the whole episode: its schedule is drawn from all of its tasks.
        sequence: if opts.faults.is_some() {
            names.clone()
        } else {
            names[..index + 2].to_vec()
        },
        seconds: r.map_or(0.0, |r| r.seconds),
        approaches: r.map_or(0, |r| r.approaches),
        recoveries: r.map_or(0, |r| r.recoveries),
        from: r.map(|r| r.from),
        end_pose: r.map(|r| r.end_pose),
        true_end_pose: None,
        localization_error: None,
        boxes_nearby: Vec::new(),
        plan: None,
        reproduce: None,
        picture: None,
        picture_error: None,
    };
    // Plans are recorded for tasks that started (rejected ones have none), in report order.
    let mut plans = result.plans.iter();
    let mut out = EpisodeOut {
        office: k,
        tasks: len,
        done: 0,
        seconds: 0.0,
        seconds_done: 0.0,
        recoveries: 0,
        approaches: 0,
        collisions: result.collisions,
        tasks_with_collision: 0,
        simulated: result.seconds,
        failures: Vec::new(),
        collision_episode: None,
        task_times: Vec::new(),
        localization: localization(&result.trajectory),
        faults_started: result.faults.len(),
    };
    let mut collided_tasks = Vec::new();
    // The boxes of this episode's world (the same seed places the same boxes), for diagnosis.
    let boxes: Vec<Vec2> = scenario
        .robot(scenario.start_pose(sequence[0], sequence[1]), seed)
        .map(|r| r.boxes().iter().map(|b| b.centre).collect())
        .unwrap_or_default();
    for (index, r) in result.reports.iter().enumerate() {
        let plan = if matches!(r.outcome, TaskOutcome::Rejected(_)) {
            None
        } else {
            plans.next()
        };
        out.task_times.push(TaskTime {
            episode: e,
            index,
            seconds: r.seconds,
            done: r.outcome.is_done(),
            hit: hit(r, &result.faults),
        });
        out.seconds += r.seconds;
        out.recoveries += r.recoveries;
        out.approaches += r.approaches;
        if plan.is_some_and(|p| mentions_collision(p)) {
            out.tasks_with_collision += 1;
            collided_tasks.push(r.name.clone());
        }
        match reason(&r.outcome) {
            None => {
                out.done += 1;
                out.seconds_done += r.seconds;
            }
            Some((why, detail)) => {
                let mut f = failure(index, why, detail, Some(r));
                f.plan = plan.cloned();
                // The trajectory point at the task's end: the last one not after it.
                let k = result.trajectory.partition_point(|t| t.t <= r.ended + 1e-9);
                if let Some(t) = k.checked_sub(1).map(|k| &result.trajectory[k]) {
                    f.true_end_pose = Some(t.truth);
                    f.localization_error = Some(t.truth.position().distance(r.end_pose.position()));
                }
                f.boxes_nearby = boxes
                    .iter()
                    .copied()
                    .filter(|b| b.distance(r.end_pose.position()) <= NEARBY)
                    .collect();
                if let Some(dir) = &opts.pictures {
                    match failure_picture(scenario, &result.trajectory, r, &f, dir) {
                        Ok(name) => f.picture = Some(name),
                        Err(e) => f.picture_error = Some(e.to_string()),
                    }
                }
                out.failures.push(f);
            }
        }
    }
    // Tasks never reported: the mission ran out of its limit.
    if result.end == RunEnd::TimeLimit || result.reports.len() < len {
        for index in result.reports.len()..len {
            out.failures
                .push(failure(index, HUNG.to_owned(), None, None));
            progress(done_tasks.fetch_add(1, Ordering::Relaxed) + 1);
        }
    }
    if out.collisions > 0 {
        out.collision_episode = Some(CollisionEpisode {
            office_seed: office.seed,
            episode: e,
            seed,
            collisions: out.collisions,
            tasks: collided_tasks,
            sequence: names,
            reproduce: None,
        });
    }
    Ok(out)
}

/// Runs `opts.tasks` random navigation tasks over the offices `make_office(seed)` builds for
/// `office_seeds`. `make_policy(scenario, seed)` builds each episode's expansion policy (the seed
/// is the episode's); `progress` gets the number of tasks finished so far, from any thread.
pub fn stress<O, F>(
    office_seeds: &[u64],
    mut make_office: O,
    opts: &StressOptions,
    make_policy: F,
    progress: impl Fn(usize) + Sync,
) -> Result<StressReport, StressError>
where
    O: FnMut(u64) -> Result<Scenario, ScenarioError>,
    F: Fn(&Scenario, u64) -> Result<Box<dyn ExpansionPolicy>, PolicyError> + Sync,
{
    if office_seeds.is_empty() {
        return Err(StressError::NoOffices);
    }
    if opts.tasks == 0 || opts.tasks_per_episode == 0 {
        return Err(StressError::NoTasks);
    }
    let per = opts.tasks_per_episode;
    let episodes = opts.tasks.div_ceil(per);
    let lengths: Vec<usize> = (0..episodes)
        .map(|e| per.min(opts.tasks - e * per))
        .collect();
    let done_tasks = AtomicUsize::new(0);
    let mut outs: Vec<Option<Result<EpisodeOut, StressError>>> =
        (0..episodes).map(|_| None).collect();
    let mut policy_name = String::new();
    for (k, &seed) in office_seeds.iter().enumerate() {
        let mine: Vec<usize> = (k..episodes).step_by(office_seeds.len()).collect();
        if mine.is_empty() {
            continue;
        }
        let office = Office {
            seed,
            scenario: make_office(seed).map_err(|source| StressError::Office { seed, source })?,
        };
        if policy_name.is_empty() {
            policy_name = make_policy(&office.scenario, opts.seed)?.name();
        }
        let results: Vec<(usize, Result<EpisodeOut, StressError>)> = mine
            .par_iter()
            .map(|&e| {
                let r = episode(
                    &office,
                    k,
                    opts,
                    &make_policy,
                    e,
                    lengths[e],
                    &done_tasks,
                    &progress,
                );
                (e, r)
            })
            .collect();
        for (e, r) in results {
            outs[e] = Some(r);
        }
    }

    let mut report = StressReport {
        policy: policy_name,
        seed: opts.seed,
        tasks: 0,
        done: 0,
        failed: 0,
        failure_rate: 0.0,
        meets_target: false,
        by_reason: BTreeMap::new(),
        lost: 0,
        collisions: 0,
        tasks_with_collision: 0,
        recoveries: 0,
        approaches: 0,
        mean_seconds: 0.0,
        mean_seconds_done: 0.0,
        simulated_seconds: 0.0,
        episodes,
        offices: office_seeds
            .iter()
            .map(|&office_seed| OfficeStats {
                office_seed,
                ..OfficeStats::default()
            })
            .collect(),
        failures: Vec::new(),
        collision_episodes: Vec::new(),
        fault: opts.faults.as_ref().map(|(_, m)| m.name().to_owned()),
        faults_started: 0,
        localization: LocalizationStats::default(),
        task_times: Vec::new(),
    };
    let (mut seconds, mut seconds_done) = (0.0, 0.0);
    for out in outs.into_iter().flatten() {
        let out = out?;
        report.tasks += out.tasks;
        report.done += out.done;
        report.collisions += out.collisions;
        report.tasks_with_collision += out.tasks_with_collision;
        report.recoveries += out.recoveries;
        report.approaches += out.approaches;
        report.simulated_seconds += out.simulated;
        seconds += out.seconds;
        seconds_done += out.seconds_done;
        let o = &mut report.offices[out.office];
        o.tasks += out.tasks;
        o.failures += out.failures.len();
        o.collisions += out.collisions;
        for f in &out.failures {
            *report.by_reason.entry(f.reason.clone()).or_default() += 1;
        }
        report.failures.extend(out.failures);
        report.faults_started += out.faults_started;
        report.localization.add(&out.localization);
        report.task_times.extend(out.task_times);
        report.collision_episodes.extend(out.collision_episode);
    }
    report.failed = report.failures.len();
    report.lost = report
        .failures
        .iter()
        .filter(|f| f.localization_error.is_some_and(|e| e > LOST))
        .count();
    report.failure_rate = report.failed as f64 / report.tasks as f64;
    report.meets_target = report.failure_rate < TARGET_RATE;
    report.mean_seconds = seconds / report.tasks as f64;
    report.mean_seconds_done = seconds_done / report.done.max(1) as f64;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_core::Failure;

    #[test]
    fn outcomes_map_to_reason_keys() {
        assert_eq!(reason(&TaskOutcome::Done), None);
        assert_eq!(
            reason(&TaskOutcome::Failed(Failure::NoPath)).unwrap().0,
            "no_path"
        );
        let (why, detail) = reason(&TaskOutcome::Rejected("in a wall".into())).unwrap();
        assert_eq!(
            (why.as_str(), detail.as_deref()),
            ("rejected", Some("in a wall"))
        );
    }

    #[test]
    fn collisions_are_found_in_the_plan() {
        let plan = "✗ MDPgoto(1.00, 2.00) [alt 1/3: 1 m]: blocked  0.00–3.00 s\n  ✗ SetTarget(1.00, 2.00, 0.50): collision  0.00–1.00 s\n  ✓ SetTarget(1.00, 2.00, 0.50)  1.00–3.00 s\n";
        assert!(mentions_collision(plan));
        assert!(!mentions_collision(&plan.replace("collision", "stuck")));
    }
}
