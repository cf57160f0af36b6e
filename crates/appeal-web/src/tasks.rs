//! The task book: every navigation task a viewer gave, from queued to finished, with the times
//! the page shows (predicted when it started, elapsed, actual).
//!
//! The executive owns the queue; the book mirrors it from the executive's events, adds what the
//! user interface needs (submission time, the prediction at the start) and keeps a bounded
//! history of finished tasks.

use crate::views::{ExpansionView, TaskState, TaskView, r3};
use appeal_agent::TaskReport;
use appeal_core::Vec2;
use std::collections::VecDeque;

/// A queued task's place after reordering by projected time: its projected duration from the
/// task before it, and that duration's interval when the model has calibrated ones.
#[derive(Clone, Debug, PartialEq)]
pub struct Projected {
    pub id: u64,
    pub seconds: f64,
    pub interval: Option<[f64; 2]>,
}

/// Finished tasks kept for the page.
pub const HISTORY: usize = 50;

/// The tasks of the one robot.
#[derive(Debug, Default)]
pub struct TaskBook {
    next_id: u64,
    /// Queued and running tasks, in queue order (the running one first).
    open: Vec<TaskView>,
    /// Finished tasks, newest first.
    finished: VecDeque<TaskView>,
}

impl TaskBook {
    /// Registers a new task; returns it (with its id).
    pub fn add(&mut self, name: Option<String>, goal: Vec2, now: f64) -> TaskView {
        self.next_id += 1;
        let id = self.next_id;
        let name = name
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("({:.1}, {:.1})", goal.x, goal.y));
        let t = TaskView::queued(id, name, goal, now);
        self.open.push(t.clone());
        t
    }

    /// The executive started task `id`.
    pub fn started(&mut self, id: u64, now: f64, policy: String) {
        if let Some(t) = self.open_mut(id) {
            t.state = TaskState::Running;
            t.started = Some(r3(now));
            t.policy = Some(policy);
        }
    }

    /// MDPgoto of task `id` was expanded; a projecting policy's prediction updates the forecast.
    pub fn expanded(&mut self, id: u64, e: &ExpansionView) {
        let Some(t) = self.open_mut(id) else {
            return;
        };
        t.approaches += 1;
        if e.attempt > 0 {
            t.recoveries += 1;
        }
        if let Some(p) = &e.projection {
            let elapsed = e.time - t.started.unwrap_or(e.time);
            if t.predicted_at_start.is_none() && t.approaches == 1 {
                t.predicted_at_start = Some(r3(p.predicted_total));
            }
            t.predicted_now = Some(r3(elapsed + p.predicted_total));
        }
    }

    /// Gives the prediction of task `id` at its start its interval, `interval(predicted)` (the
    /// model's, at the nominal level), once.
    pub fn predicted_interval(&mut self, id: u64, interval: impl FnOnce(f64) -> Option<[f64; 2]>) {
        if let Some(t) = self.open_mut(id)
            && t.predicted_interval.is_none()
            && let Some(p) = t.predicted_at_start
        {
            t.predicted_interval = interval(p).map(|[a, b]| [r3(a), r3(b)]);
        }
    }

    /// The queue was reordered (the executive's queue already is): the queued tasks in `order`,
    /// each with its projected time; the running task stays first.
    pub fn reorder(&mut self, order: &[Projected]) {
        let (mut queued, running): (Vec<TaskView>, Vec<TaskView>) = self
            .open
            .drain(..)
            .partition(|t| t.state == TaskState::Queued);
        self.open = running;
        for p in order {
            if let Some(k) = queued.iter().position(|t| t.id == p.id) {
                let mut t = queued.remove(k);
                t.projected = Some(r3(p.seconds));
                t.projected_interval = p.interval.map(|[a, b]| [r3(a), r3(b)]);
                self.open.push(t);
            }
        }
        // Whatever was not in the order (none, when the executive accepted it) keeps its place.
        self.open.extend(queued);
    }

    /// Task `report.id` ended (done, failed, cancelled or rejected).
    pub fn finished(&mut self, report: &TaskReport) {
        let Some(pos) = self.open.iter().position(|t| t.id == report.id) else {
            return;
        };
        let mut t = self.open.remove(pos);
        t.finish(report);
        self.push_finished(t);
    }

    /// A queued task was cancelled before it started (the executive reports no event for it).
    pub fn cancelled_queued(&mut self, id: u64, now: f64) {
        let Some(pos) = self.open.iter().position(|t| t.id == id) else {
            return;
        };
        let mut t = self.open.remove(pos);
        t.state = TaskState::Cancelled;
        t.ended = Some(r3(now));
        self.push_finished(t);
    }

    fn push_finished(&mut self, t: TaskView) {
        self.finished.push_front(t);
        self.finished.truncate(HISTORY);
    }

    fn open_mut(&mut self, id: u64) -> Option<&mut TaskView> {
        self.open.iter_mut().find(|t| t.id == id)
    }

    /// Whether `id` is queued or running.
    pub fn is_open(&self, id: u64) -> bool {
        self.open.iter().any(|t| t.id == id)
    }

    /// Queued and running tasks, with elapsed times as of `now`.
    pub fn open_at(&self, now: f64) -> Vec<TaskView> {
        self.open
            .iter()
            .map(|t| {
                let mut t = t.clone();
                if let Some(s) = t.started {
                    t.elapsed = Some(r3(now - s));
                }
                t
            })
            .collect()
    }

    /// Finished tasks, newest first.
    pub fn finished_tasks(&self) -> impl Iterator<Item = &TaskView> {
        self.finished.iter()
    }

    /// How many tasks wait (not counting the running one).
    pub fn queued_len(&self) -> usize {
        self.open
            .iter()
            .filter(|t| t.state == TaskState::Queued)
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_agent::TaskOutcome;
    use appeal_core::Pose2;

    fn report(id: u64, outcome: TaskOutcome) -> TaskReport {
        TaskReport {
            id,
            name: String::new(),
            from: Pose2::IDENTITY,
            goal: Vec2::ZERO,
            started: 1.0,
            ended: 11.5,
            seconds: 10.5,
            outcome,
            approaches: 4,
            recoveries: 1,
            distance: 7.25,
            end_pose: Pose2::IDENTITY,
        }
    }

    #[test]
    fn a_task_goes_from_queued_to_done() {
        let mut b = TaskBook::default();
        let a = b.add(Some("printer".into()), Vec2::new(1.0, 2.0), 0.5);
        let c = b.add(None, Vec2::new(3.0, 4.0), 0.6);
        assert_eq!((a.id, c.id), (1, 2));
        assert_eq!(c.name, "(3.0, 4.0)");
        assert_eq!(b.queued_len(), 2);
        b.started(1, 1.0, "DEFAULT".into());
        let open = b.open_at(3.5);
        assert_eq!(open[0].state, TaskState::Running);
        assert_eq!(open[0].elapsed, Some(2.5));
        b.finished(&report(1, TaskOutcome::Done));
        b.cancelled_queued(2, 12.0);
        let f: Vec<_> = b.finished_tasks().collect();
        assert_eq!(f[0].state, TaskState::Cancelled);
        assert_eq!(f[1].state, TaskState::Done);
        assert_eq!(f[1].actual, Some(10.5));
        assert!(!b.is_open(1) && !b.is_open(2));
    }

    #[test]
    fn reordering_keeps_the_running_task_first_and_shows_projections() {
        let mut b = TaskBook::default();
        for k in 0..4 {
            b.add(None, Vec2::new(k as f64, 0.0), 0.0);
        }
        b.started(1, 1.0, "PROJ".into());
        let p = |id, seconds| Projected {
            id,
            seconds,
            interval: Some([seconds - 1.0, seconds + 2.0]),
        };
        b.reorder(&[p(4, 5.0), p(2, 7.5), p(3, 3.25)]);
        let open = b.open_at(2.0);
        let ids: Vec<u64> = open.iter().map(|t| t.id).collect();
        assert_eq!(ids, [1, 4, 2, 3]);
        assert_eq!(open[1].projected, Some(5.0));
        assert_eq!(open[3].projected_interval, Some([2.25, 5.25]));
        assert_eq!(open[0].projected, None);
    }

    #[test]
    fn failures_have_no_actual_time() {
        let mut b = TaskBook::default();
        b.add(None, Vec2::ZERO, 0.0);
        b.started(1, 1.0, "DEFAULT".into());
        b.finished(&report(1, TaskOutcome::Failed(appeal_core::Failure::Stuck)));
        let t = b.finished_tasks().next().unwrap();
        assert_eq!(t.state, TaskState::Failed);
        assert_eq!(t.reason.as_deref(), Some("stuck"));
        assert_eq!(t.actual, None);
        assert_eq!(t.elapsed, Some(10.5));
    }
}
