//! What a fault campaign measures beyond a stress run's failures: localization lost and
//! regained (against ground truth, which only the harness sees), which tasks a fault hit, and the
//! campaign table — every fault kind alone and mixed, against the same tasks fault-free.

use crate::faults::{FaultMix, FaultsFile};
use crate::mission::TrajectoryPoint;
use crate::scenario::{Scenario, ScenarioError};
use crate::stress::{HUNG, StressError, StressOptions, StressReport, stress};
use appeal_agent::{ExpansionPolicy, PolicyError, TaskReport};
use appeal_sim::FaultRecord;
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

/// The pose estimate is lost when it is farther than this (m) from the true pose …
pub const LOST_AT: f64 = 1.0;
/// … and regained when it comes back within this (m).
pub const REGAINED_AT: f64 = 0.3;

/// Localization lost and regained over some episodes.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LocalizationStats {
    /// Times the estimate went more than [`LOST_AT`] off.
    pub lost: usize,
    /// Times it came back within [`REGAINED_AT`] afterwards.
    pub regained: usize,
    /// How long each regained loss lasted (s).
    pub regain_seconds: Vec<f64>,
    /// The largest estimate error seen (m).
    pub worst_error: f64,
}

impl LocalizationStats {
    pub fn add(&mut self, o: &LocalizationStats) {
        self.lost += o.lost;
        self.regained += o.regained;
        self.regain_seconds.extend_from_slice(&o.regain_seconds);
        self.worst_error = self.worst_error.max(o.worst_error);
    }
}

/// Losses and regains along one trajectory (hysteresis between the two thresholds).
pub fn localization(trajectory: &[TrajectoryPoint]) -> LocalizationStats {
    let mut s = LocalizationStats::default();
    let mut lost_since = None;
    for t in trajectory {
        let e = t.truth.position().distance(t.estimate.position());
        s.worst_error = s.worst_error.max(e);
        match lost_since {
            None if e > LOST_AT => {
                s.lost += 1;
                lost_since = Some(t.t);
            }
            Some(t0) if e < REGAINED_AT => {
                s.regained += 1;
                s.regain_seconds.push(t.t - t0);
                lost_since = None;
            }
            _ => {}
        }
    }
    s
}

/// One task's time, for pairing with the same task fault-free.
#[derive(Clone, Debug)]
pub struct TaskTime {
    pub episode: usize,
    pub index: usize,
    pub seconds: f64,
    pub done: bool,
    /// Whether a fault acted during the task.
    pub hit: bool,
}

/// Whether a fault acted during `report`'s task.
pub fn hit(report: &TaskReport, faults: &[FaultRecord]) -> bool {
    faults
        .iter()
        .any(|f| f.started <= report.ended && f.ended.is_none_or(|end| end >= report.started))
}

/// One row of the campaign table.
#[derive(Clone, Debug, Serialize)]
pub struct CampaignRow {
    pub fault: String,
    pub tasks: usize,
    pub done: usize,
    /// Unrecoverable failures (every task not done, hangs included).
    pub failed: usize,
    pub failure_rate: f64,
    pub by_reason: BTreeMap<String, usize>,
    pub hung: usize,
    /// Alternative expansions used.
    pub recoveries: usize,
    pub collisions: usize,
    /// Faults that started, and tasks during which one acted.
    pub faults_started: usize,
    pub tasks_hit: usize,
    pub localization: LocalizationStats,
    /// Median time (s) of the tasks done both here and fault-free, here and fault-free.
    pub median_seconds: f64,
    pub median_seconds_fault_free: f64,
    /// Median of (time here − time fault-free) over the tasks a fault hit that were done in both.
    pub median_lost_on_hit: f64,
}

/// The campaign: the fault-free run first, then each variant of the file.
#[derive(Clone, Debug, Serialize)]
pub struct CampaignReport {
    pub rows: Vec<CampaignRow>,
    pub reports: Vec<StressReport>,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The row of `r`, paired with the fault-free run `base` on the same tasks.
pub fn row(r: &StressReport, base: &StressReport) -> CampaignRow {
    let free: HashMap<(usize, usize), &TaskTime> = base
        .task_times
        .iter()
        .map(|t| ((t.episode, t.index), t))
        .collect();
    let (mut here, mut there, mut lost) = (Vec::new(), Vec::new(), Vec::new());
    for t in &r.task_times {
        let Some(b) = free.get(&(t.episode, t.index)) else {
            continue;
        };
        if t.done && b.done {
            here.push(t.seconds);
            there.push(b.seconds);
            if t.hit {
                lost.push(t.seconds - b.seconds);
            }
        }
    }
    CampaignRow {
        fault: r.fault.clone().unwrap_or_else(|| "none".to_owned()),
        tasks: r.tasks,
        done: r.done,
        failed: r.failed,
        failure_rate: r.failure_rate,
        by_reason: r.by_reason.clone(),
        hung: r.by_reason.get(HUNG).copied().unwrap_or(0),
        recoveries: r.recoveries,
        collisions: r.collisions,
        faults_started: r.faults_started,
        tasks_hit: r.task_times.iter().filter(|t| t.hit).count(),
        localization: r.localization.clone(),
        median_seconds: median(here),
        median_seconds_fault_free: median(there),
        median_lost_on_hit: median(lost),
    }
}

/// Runs the campaign of `file`: the stress run `opts` fault-free, then once per variant (each
/// kind alone, then mixed) on the same seeds. `progress(variant, tasks done)`.
pub fn campaign<O, F>(
    file: &Arc<FaultsFile>,
    office_seeds: &[u64],
    mut make_office: O,
    opts: &StressOptions,
    make_policy: F,
    progress: impl Fn(&str, usize) + Sync,
) -> Result<CampaignReport, StressError>
where
    O: FnMut(u64) -> Result<Scenario, ScenarioError>,
    F: Fn(&Scenario, u64) -> Result<Box<dyn ExpansionPolicy>, PolicyError> + Sync,
{
    // Each office is built once and shared by every variant: the navigation policies its world
    // caches are the same functions of the goal whatever faults a robot meets.
    let mut built: HashMap<u64, Scenario> = HashMap::new();
    let mut office = |seed: u64| -> Result<Scenario, ScenarioError> {
        let s = match built.entry(seed) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(make_office(seed)?),
        };
        Ok(Scenario {
            source: s.source.clone(),
            grid: s.grid.clone(),
            goals: s.goals.clone(),
            sim: s.sim.clone(),
            world: Arc::clone(&s.world),
        })
    };
    let mut variants = vec![None];
    variants.extend(file.mixes().into_iter().map(Some));
    let mut reports = Vec::new();
    for v in variants {
        let name = v.map_or("none", FaultMix::name);
        // Each variant's failure pictures in a directory of its own.
        let pictures = opts.pictures.as_ref().map(|p| p.join(name));
        if let Some(p) = &pictures {
            std::fs::create_dir_all(p).map_err(|source| StressError::Pictures {
                path: p.clone(),
                source,
            })?;
        }
        let o = StressOptions {
            faults: v.map(|m| (Arc::clone(file), m)),
            pictures,
            ..opts.clone()
        };
        let mut r = stress(office_seeds, &mut office, &o, &make_policy, |n| {
            progress(name, n)
        })?;
        for f in &mut r.failures {
            if let Some(p) = &mut f.picture {
                *p = format!("{name}/{p}");
            }
        }
        reports.push(r);
    }
    let rows = reports.iter().map(|r| row(r, &reports[0])).collect();
    Ok(CampaignReport { rows, reports })
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_core::Pose2;

    fn at(t: f64, err: f64) -> TrajectoryPoint {
        TrajectoryPoint {
            t,
            truth: Pose2::new(err, 0.0, 0.0),
            estimate: Pose2::IDENTITY,
            expansion: None,
        }
    }

    #[test]
    fn losses_and_regains_follow_the_thresholds() {
        let traj: Vec<_> = [0.0, 0.5, 1.2, 0.8, 0.5, 0.2, 1.5, 0.9]
            .iter()
            .enumerate()
            .map(|(i, &e)| at(i as f64, e))
            .collect();
        let s = localization(&traj);
        assert_eq!((s.lost, s.regained), (2, 1));
        assert_eq!(s.regain_seconds, [3.0]);
        assert_eq!(s.worst_error, 1.5);
    }

    #[test]
    fn medians() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(Vec::new()).is_nan());
    }
}
