//! The HTN plan as the page draws it: a compact, bounded view of `appeal_htn::PlanSnapshot`.
//!
//! MDPgoto is recursive (`MDPgoto → [ApproachPoint, MDPgoto]`), so a long task's plan holds
//! hundreds of nodes, most of them finished. The page needs the running part and the recent
//! history, not every node of a 60 m drive 20 times a second: the view keeps the root and the
//! nodes from the MDPgoto of the `keep`-th last ApproachPoint on, and says how many earlier
//! ApproachPoints it left out. The full snapshot stays available at `GET /api/plan`.

use appeal_htn::PlanSnapshot;
use serde::Serialize;

/// ApproachPoints kept in the view by default.
pub const KEEP_APPROACHES: usize = 12;

/// One node of the plan view.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanNodeView {
    pub id: usize,
    /// The parent in the view (the root for the first node after an elision).
    pub parent: Option<usize>,
    /// The task, e.g. `ApproachPoint(3.10, 4.00, 0.50) by 2 m`.
    pub task: String,
    /// `MDPgoto`, `ApproachPoint`, `SetTarget`, `TurnTo`, `MoveForward`, `MoveBackward`, `Wait`.
    pub kind: String,
    pub elementary: bool,
    /// `pending`, `expanded`, `running`, `done`, `failed` or `cancelled`.
    pub status: String,
    pub failure: Option<String>,
    /// Robot time, s.
    pub start: Option<f64>,
    pub end: Option<f64>,
    /// The label of the expansion in use (compound tasks).
    pub method: Option<String>,
    /// Which attempt is in use (0 = the first choice; more = an alternative after a failure).
    pub attempt: usize,
    /// How many methods the task has, if known.
    pub alternatives: Option<usize>,
    /// Labels and failures of earlier attempts that failed, oldest first.
    pub failed_attempts: Vec<(String, Option<String>)>,
}

/// The plan of one task.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanView {
    /// The navigation task the plan belongs to.
    pub task: Option<u64>,
    /// `active`, `finished`, `failed` or `cancelled`.
    pub state: String,
    pub failure: Option<String>,
    /// The elementary task running now.
    pub running: Option<usize>,
    /// Nodes in the whole plan.
    pub total_nodes: usize,
    /// Earlier ApproachPoints left out of the view.
    pub hidden_approaches: usize,
    pub nodes: Vec<PlanNodeView>,
}

fn kind(task: &str) -> String {
    task.split('(').next().unwrap_or(task).trim().to_owned()
}

impl PlanView {
    /// The view of `snap`, keeping the last `keep` ApproachPoints.
    pub fn new(task: Option<u64>, snap: &PlanSnapshot, keep: usize) -> Self {
        let approaches: Vec<usize> = snap
            .nodes
            .iter()
            .filter(|n| kind(&n.task) == "ApproachPoint")
            .map(|n| n.id.index())
            .collect();
        let hidden = approaches.len().saturating_sub(keep);
        // Ids grow along the MDPgoto chain, so everything from the parent of the first kept
        // ApproachPoint on is the recent part of the plan.
        let cutoff = approaches
            .get(hidden)
            .and_then(|&a| snap.nodes.get(a))
            .and_then(|n| n.parent)
            .map_or(0, |p| p.index());
        let root = snap.root.index();
        // Parents have smaller ids than their children, so one pass in id order decides: a node
        // is shown if it is the root, the cutoff MDPgoto (hung under the root), or its parent is
        // shown. That drops the late children of hidden ApproachPoints too.
        let mut shown = vec![false; snap.nodes.len()];
        for n in &snap.nodes {
            let i = n.id.index();
            shown[i] = i == root
                || i == cutoff
                || (i > cutoff
                    && n.parent
                        .is_some_and(|p| shown.get(p.index()) == Some(&true)));
        }
        let nodes = snap
            .nodes
            .iter()
            .filter(|n| shown[n.id.index()])
            .map(|n| {
                let parent = n
                    .parent
                    .map(|p| if shown[p.index()] { p.index() } else { root });
                let current = n.attempts.last();
                PlanNodeView {
                    id: n.id.index(),
                    parent,
                    kind: kind(&n.task),
                    task: n.task.clone(),
                    elementary: n.elementary,
                    status: n.status.clone(),
                    failure: n.failure.clone(),
                    start: n.start_s,
                    end: n.end_s,
                    method: current.map(|a| a.label.clone()),
                    attempt: current.map_or(0, |a| a.index),
                    alternatives: current.and_then(|a| a.alternatives),
                    failed_attempts: n
                        .attempts
                        .iter()
                        .filter(|a| a.outcome == "failed")
                        .map(|a| (a.label.clone(), a.failure.clone()))
                        .collect(),
                }
            })
            .collect();
        PlanView {
            task,
            state: snap.state.clone(),
            failure: snap.failure.clone(),
            running: snap.running.map(|r| r.index()),
            total_nodes: snap.nodes.len(),
            hidden_approaches: hidden,
            nodes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_htn::{Domain, ExpandContext, Expansion, Method, Outcome, Plan, Step};
    use std::time::Duration;

    /// A miniature of the navigation domain: `MDPgoto(n) → [ApproachPoint(n), MDPgoto(n-1)]`.
    #[derive(Clone, Debug, PartialEq)]
    enum T {
        Goto(u32),
        Approach(u32),
        Target(u32),
    }
    impl std::fmt::Display for T {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            match self {
                T::Goto(n) => write!(f, "MDPgoto({n})"),
                T::Approach(n) => write!(f, "ApproachPoint({n})"),
                T::Target(n) => write!(f, "SetTarget({n})"),
            }
        }
    }
    struct D;
    impl Domain for D {
        type Task = T;
        type Failure = String;
        fn is_elementary(&self, t: &T) -> bool {
            matches!(t, T::Target(_))
        }
        fn expand(
            &mut self,
            t: &T,
            attempt: usize,
            _: &ExpandContext<'_, T, String>,
        ) -> Expansion<T, String> {
            match (t, attempt) {
                (T::Goto(0), 0) => Method::new("arrived", vec![]).into(),
                (T::Goto(n), 0) => Method::new("1 m", vec![T::Approach(*n), T::Goto(n - 1)]).into(),
                (T::Approach(n), a) if a < 2 => {
                    Method::new(["default", "turn-then-target"][a], vec![T::Target(*n)])
                        .of(2)
                        .into()
                }
                _ => Expansion::Exhausted,
            }
        }
        fn no_method(&self, _: &T) -> String {
            "no method".into()
        }
    }

    #[test]
    fn long_plans_keep_the_recent_approaches_and_show_alternatives() {
        let mut d = D;
        let mut plan = Plan::new(&d, T::Goto(20));
        let mut t = Duration::ZERO;
        let mut failed_once = false;
        loop {
            match plan.next(&mut d, t) {
                Step::Execute { id, task } => {
                    t += Duration::from_secs(1);
                    let fail = task == T::Target(3) && !failed_once;
                    failed_once |= fail;
                    let o = if fail {
                        Outcome::Failed("blocked".into())
                    } else {
                        Outcome::Done
                    };
                    plan.report(id, o, t).unwrap();
                }
                Step::Finished => break,
                other => panic!("{other:?}"),
            }
        }
        let snap = plan.snapshot();
        let v = PlanView::new(Some(9), &snap, 5);
        assert_eq!(v.hidden_approaches, 15);
        assert_eq!(v.total_nodes, snap.nodes.len());
        let aps: Vec<_> = v
            .nodes
            .iter()
            .filter(|n| n.kind == "ApproachPoint")
            .collect();
        assert_eq!(aps.len(), 5);
        assert_eq!(v.nodes[0].kind, "MDPgoto");
        // Every parent is in the view.
        for n in &v.nodes[1..] {
            let p = n.parent.unwrap();
            assert!(
                v.nodes.iter().any(|m| m.id == p),
                "parent {p} of {} missing",
                n.id
            );
        }
        // Only the kept ApproachPoints' subtasks: AP(5)..AP(1), AP(3) with a retry; none of
        // the hidden ones' (their SetTargets are created after the next MDPgoto).
        let targets: Vec<&str> = v
            .nodes
            .iter()
            .filter(|n| n.kind == "SetTarget")
            .map(|n| n.task.as_str())
            .collect();
        assert_eq!(targets.len(), 6, "{targets:?}");
        assert!(!targets.contains(&"SetTarget(6)"), "{targets:?}");
        let ap3 = aps.iter().find(|n| n.task == "ApproachPoint(3)").unwrap();
        assert_eq!(ap3.attempt, 1);
        assert_eq!(ap3.method.as_deref(), Some("turn-then-target"));
        assert_eq!(
            ap3.failed_attempts,
            vec![("default".into(), Some("blocked".into()))]
        );
        assert_eq!(v.state, "finished");
        let all = PlanView::new(None, &snap, 100);
        assert_eq!(
            (all.hidden_approaches, all.nodes.len()),
            (0, snap.nodes.len())
        );
    }
}
