//! Every path through expansion and recovery, with scripted elementary tasks.

mod common;

use appeal_htn::{
    AttemptOutcome, ExpansionEnd, NodeId, Outcome, Plan, PlanError, PlanState, Status, Step,
};
use common::{Fail, Nav, NavDomain, run, secs};

fn labels(plan: &Plan<Nav, Fail>, id: NodeId) -> Vec<String> {
    plan.get(id)
        .unwrap()
        .attempts()
        .iter()
        .map(|a| a.label.to_string())
        .collect()
}

fn find(plan: &Plan<Nav, Fail>, task: &Nav) -> Vec<NodeId> {
    plan.nodes()
        .filter(|(_, n)| n.task() == task)
        .map(|(id, _)| id)
        .collect()
}

#[test]
fn default_expansion_works() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(3));
    let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
    assert_eq!(r.end, Step::Finished);
    assert_eq!(
        r.executed
            .iter()
            .map(|(_, t)| t.clone())
            .collect::<Vec<_>>(),
        vec![Nav::SetTarget(3)]
    );
    let root = plan.get(plan.root()).unwrap();
    assert_eq!(root.status(), &Status::Done);
    assert_eq!(labels(&plan, plan.root()), ["default"]);
    assert_eq!(root.attempts()[0].outcome, AttemptOutcome::Done);
    assert_eq!(plan.state(), &PlanState::Finished);
}

#[test]
fn default_fails_then_alternative_works() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(3));
    let r = run(&mut plan, &mut d, |_, k| {
        if k == 0 {
            Outcome::Failed(Fail::Blocked)
        } else {
            Outcome::Done
        }
    });
    assert_eq!(r.end, Step::Finished);
    let tasks: Vec<Nav> = r.executed.iter().map(|(_, t)| t.clone()).collect();
    assert_eq!(
        tasks,
        [Nav::SetTarget(3), Nav::TurnTo(3), Nav::SetTarget(3)]
    );
    assert_eq!(labels(&plan, plan.root()), ["default", "turn-then-target"]);
    let root = plan.get(plan.root()).unwrap();
    assert_eq!(
        root.attempts()[0].outcome,
        AttemptOutcome::Failed(Fail::Blocked)
    );
    assert_eq!(root.attempts()[1].outcome, AttemptOutcome::Done);
    // The alternative was asked for with the failure that ended the default.
    assert_eq!(
        d.calls,
        [
            (Nav::ApproachPoint(3), 0, None),
            (Nav::ApproachPoint(3), 1, Some(Fail::Blocked))
        ]
    );
    // The failed SetTarget keeps its record.
    let first = r.executed[0].0;
    assert_eq!(
        plan.get(first).unwrap().status(),
        &Status::Failed(Fail::Blocked)
    );
}

#[test]
fn failure_in_the_middle_of_an_alternative_moves_on() {
    // The default's SetTarget fails; in the second alternative TurnTo fails; the third works.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(3));
    let r = run(&mut plan, &mut d, |t, k| match (t, k) {
        (_, 0) => Outcome::Failed(Fail::Blocked),
        (Nav::TurnTo(_), 1) => Outcome::Failed(Fail::Stuck),
        _ => Outcome::Done,
    });
    assert_eq!(r.end, Step::Finished);
    assert_eq!(
        labels(&plan, plan.root()),
        ["default", "turn-then-target", "back-turn-target"]
    );
    let a = plan.get(plan.root()).unwrap().attempts();
    assert_eq!(a[1].outcome, AttemptOutcome::Failed(Fail::Stuck));
    // The SetTarget after the failed TurnTo never started.
    let never = a[1].children[1];
    assert_eq!(plan.get(never).unwrap().status(), &Status::Pending);
    assert_eq!(plan.get(never).unwrap().start(), None);
    assert_eq!(r.executed.len(), 2 + 3);
}

#[test]
fn all_alternatives_fail_then_parent_tries_its_next() {
    // Every SetTarget to 1 is blocked: all three ApproachPoint(1) alternatives fail, so MDPgoto
    // falls back to its second expansion (2 m ahead), which works.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(2));
    let r = run(&mut plan, &mut d, |t, _| match t {
        Nav::SetTarget(1) => Outcome::Failed(Fail::Blocked),
        _ => Outcome::Done,
    });
    assert_eq!(r.end, Step::Finished);
    assert_eq!(d.pos, 2);
    let root = plan.root();
    assert_eq!(labels(&plan, root), ["1 m", "2 m"]);
    let a = plan.get(root).unwrap().attempts();
    assert_eq!(a[0].outcome, AttemptOutcome::Failed(Fail::Blocked));
    let ap1 = a[0].children[0];
    assert_eq!(
        plan.get(ap1).unwrap().status(),
        &Status::Failed(Fail::Blocked)
    );
    assert_eq!(
        labels(&plan, ap1),
        ["default", "turn-then-target", "back-turn-target"]
    );
    assert_eq!(
        plan.get(ap1).unwrap().expansion_end(),
        Some(&ExpansionEnd::Exhausted)
    );
    // The domain was asked for a fourth ApproachPoint method and said none is left.
    assert!(
        d.calls
            .contains(&(Nav::ApproachPoint(1), 3, Some(Fail::Blocked)))
    );
    assert!(d.calls.contains(&(Nav::MdpGoto(2), 1, Some(Fail::Blocked))));
}

#[test]
fn failure_at_the_root() {
    // An elementary root.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::TurnTo(1));
    let r = run(&mut plan, &mut d, |_, _| Outcome::Failed(Fail::Stuck));
    assert_eq!(r.end, Step::Failed(Fail::Stuck));
    assert_eq!(plan.state(), &PlanState::Failed(Fail::Stuck));
    assert_eq!(
        plan.next(&mut d, r.now),
        Step::Failed(Fail::Stuck),
        "the end is sticky"
    );

    // A compound root whose every alternative fails: the last attempt's failure comes out.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(1));
    let r = run(&mut plan, &mut d, |t, _| match t {
        Nav::SetTarget(_) => Outcome::Failed(Fail::Blocked),
        Nav::MoveBackward => Outcome::Failed(Fail::Stuck),
        _ => Outcome::Done,
    });
    assert_eq!(r.end, Step::Failed(Fail::Stuck));
    assert_eq!(r.executed.len(), 1 + 2 + 1);
}

#[test]
fn failure_goes_all_the_way_up() {
    // No SetTarget ever works: every MDPgoto alternative fails, then the mission.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::Mission(vec![2, 0]));
    let r = run(&mut plan, &mut d, |t, _| match t {
        Nav::SetTarget(_) => Outcome::Failed(Fail::Blocked),
        _ => Outcome::Done,
    });
    assert_eq!(r.end, Step::Failed(Fail::Blocked));
    // 3 MDPgoto alternatives × (1 + 2 + 3) elementary tasks each.
    assert_eq!(r.executed.len(), 3 * 6);
    let goto = find(&plan, &Nav::MdpGoto(2))[0];
    assert_eq!(labels(&plan, goto), ["1 m", "2 m", "4 m"]);
    // The second goal was never expanded.
    assert_eq!(d.calls_for(|t| *t == Nav::MdpGoto(0)), 0);
}

#[test]
fn expansion_without_any_method() {
    let mut d = NavDomain::new();
    d.methodless = vec![5];
    let mut plan = Plan::new(&d, Nav::Mission(vec![5, 1]));
    let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
    // MDPgoto(5) fails with the domain's no-method failure; the mission has no alternative.
    assert_eq!(r.end, Step::Failed(Fail::NoMethod));
    assert!(r.executed.is_empty());
    let goto = find(&plan, &Nav::MdpGoto(5))[0];
    let n = plan.get(goto).unwrap();
    assert_eq!(n.status(), &Status::Failed(Fail::NoMethod));
    assert_eq!(n.expansion_end(), Some(&ExpansionEnd::Exhausted));
    assert!(n.attempts().is_empty());
    assert_eq!(n.start(), Some(secs(0)));
    assert_eq!(n.end(), Some(secs(0)));
}

#[test]
fn expansion_failing_goes_to_the_parent() {
    // MDPgoto(9) has no path: the failure ends the MDPgoto at once (no further alternatives asked).
    let mut d = NavDomain::new();
    d.unreachable = vec![9];
    let mut plan = Plan::new(&d, Nav::Mission(vec![1, 9]));
    let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
    assert_eq!(r.end, Step::Failed(Fail::NoPath));
    assert_eq!(d.calls_for(|t| *t == Nav::MdpGoto(9)), 1);
    let goto = find(&plan, &Nav::MdpGoto(9))[0];
    assert_eq!(
        plan.get(goto).unwrap().expansion_end(),
        Some(&ExpansionEnd::Failed(Fail::NoPath))
    );
    // The first goal was reached before.
    assert_eq!(d.pos, 1);
    let mission = plan.get(plan.root()).unwrap();
    assert_eq!(
        mission.attempts()[0].outcome,
        AttemptOutcome::Failed(Fail::NoPath)
    );
    // The mission's domain said it has no alternative.
    assert!(
        d.calls
            .contains(&(Nav::Mission(vec![1, 9]), 1, Some(Fail::NoPath)))
    );
}

#[test]
fn empty_expansion_is_done_at_once() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(0));
    assert_eq!(plan.next(&mut d, secs(4)), Step::Finished);
    let root = plan.get(plan.root()).unwrap();
    assert_eq!(root.status(), &Status::Done);
    assert_eq!((root.start(), root.end()), (Some(secs(4)), Some(secs(4))));
    assert_eq!(labels(&plan, plan.root()), ["at goal"]);
}

#[test]
fn mdpgoto_recursion_unfolds_one_approach_point_at_a_time() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(7));
    // Steps 1 then 2 then 4 would overshoot: target capped at the goal.
    d.order = [4, 2, 1];
    let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
    assert_eq!(r.end, Step::Finished);
    let targets: Vec<Nav> = r.executed.iter().map(|(_, t)| t.clone()).collect();
    assert_eq!(targets, [Nav::SetTarget(4), Nav::SetTarget(7)]);
    // MDPgoto at 0, at 4, at 7 (done: "at goal"); two ApproachPoints.
    assert_eq!(d.calls_for(|t| matches!(t, Nav::MdpGoto(_))), 3);
    assert_eq!(d.calls_for(|t| matches!(t, Nav::ApproachPoint(_))), 2);
}

#[test]
fn lazy_expansion_is_really_lazy() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::Mission(vec![2, 0]));
    let Step::Execute { id, task } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    assert_eq!(task, Nav::SetTarget(1));
    // Only the way to the first elementary task is expanded: Mission, MDPgoto(2), ApproachPoint(1).
    assert_eq!(d.calls.len(), 3);
    assert_eq!(plan.len(), 1 + 2 + 2 + 1);
    // The inner MDPgoto(2) and the second goal are in the plan, unexpanded.
    let front: Vec<Nav> = plan
        .pending_front()
        .iter()
        .map(|&i| plan.get(i).unwrap().task().clone())
        .collect();
    assert_eq!(front, [Nav::MdpGoto(2), Nav::MdpGoto(0)]);
    let next = plan.peek_next_compound().unwrap();
    assert_eq!(plan.get(next).unwrap().task(), &Nav::MdpGoto(2));
    assert_eq!(plan.get(next).unwrap().status(), &Status::Pending);
    // Asking again while the task runs expands nothing.
    assert_eq!(plan.next(&mut d, secs(0)), Step::Waiting { id });
    assert_eq!(d.calls.len(), 3);
    d.pos = 1;
    plan.report(id, Outcome::Done, secs(1)).unwrap();
    assert_eq!(d.calls.len(), 3, "report expands nothing");
    let Step::Execute { task, .. } = plan.next(&mut d, secs(1)) else {
        panic!()
    };
    assert_eq!(task, Nav::SetTarget(2));
    // ApproachPoint(1) done, then the inner MDPgoto(2) and its ApproachPoint(2).
    assert_eq!(d.calls.len(), 5);
    assert_eq!(d.calls_for(|t| *t == Nav::MdpGoto(0)), 0);
}

#[test]
fn peek_sees_past_pending_elementary_tasks() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(3));
    // Make the default fail so the back-turn-target alternative is in use.
    let mut k = 0;
    loop {
        let Step::Execute { id, task } = plan.next(&mut d, secs(k)) else {
            panic!()
        };
        k += 1;
        if task == Nav::MoveBackward {
            // MoveBackward runs; TurnTo and SetTarget are pending; next compound is MDPgoto(3).
            let front: Vec<Nav> = plan
                .pending_front()
                .iter()
                .map(|&i| plan.get(i).unwrap().task().clone())
                .collect();
            assert_eq!(front, [Nav::TurnTo(1), Nav::SetTarget(1), Nav::MdpGoto(3)]);
            let c = plan.peek_next_compound().unwrap();
            assert_eq!(plan.get(c).unwrap().task(), &Nav::MdpGoto(3));
            break;
        }
        plan.report(id, Outcome::Failed(Fail::Blocked), secs(k))
            .unwrap();
    }
}

#[test]
fn peek_after_a_failure_names_the_task_about_to_be_re_expanded() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(1));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    plan.report(id, Outcome::Failed(Fail::Blocked), secs(1))
        .unwrap();
    assert_eq!(plan.peek_next_compound(), Some(plan.root()));
    assert_eq!(plan.get(plan.root()).unwrap().status(), &Status::Pending);
}

#[test]
fn times_are_recorded() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(1));
    // Default SetTarget fails (0–1 s), TurnTo (1–2 s), SetTarget (2–3 s).
    let r = run(&mut plan, &mut d, |_, k| {
        if k == 0 {
            Outcome::Failed(Fail::Blocked)
        } else {
            Outcome::Done
        }
    });
    assert_eq!(r.end, Step::Finished);
    let root = plan.get(plan.root()).unwrap();
    assert_eq!((root.start(), root.end()), (Some(secs(0)), Some(secs(3))));
    let ap = root.attempts()[0].children[0];
    let ap = plan.get(ap).unwrap();
    assert_eq!((ap.start(), ap.end()), (Some(secs(0)), Some(secs(3))));
    let a = ap.attempts();
    assert_eq!((a[0].start, a[0].end), (secs(0), Some(secs(1))));
    assert_eq!((a[1].start, a[1].end), (secs(1), Some(secs(3))));
    let times: Vec<_> = r
        .executed
        .iter()
        .map(|(id, _)| {
            let n = plan.get(*id).unwrap();
            (n.start().unwrap().as_secs(), n.end().unwrap().as_secs())
        })
        .collect();
    assert_eq!(times, [(0, 1), (1, 2), (2, 3)]);
    // The inner MDPgoto(1) was expanded (into nothing) at 3 s.
    let inner = root.attempts()[0].children[1];
    let inner = plan.get(inner).unwrap();
    assert_eq!((inner.start(), inner.end()), (Some(secs(3)), Some(secs(3))));
}

#[test]
fn recursion_of_depth_ten_thousand_needs_no_stack() {
    // A small stack: a recursive executor or printer would overflow it long before the end.
    let handle = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(|| {
            let mut d = NavDomain::new();
            let mut plan = Plan::new(&d, Nav::MdpGoto(10_000));
            let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
            assert_eq!(r.end, Step::Finished);
            assert_eq!(r.executed.len(), 10_000);
            assert_eq!(d.calls.len(), 10_001 + 10_000);
            let deepest = plan.nodes().map(|(_, n)| n.depth()).max().unwrap();
            assert_eq!(deepest, 10_001);
            let flat = plan.render_with(appeal_htn::RenderOptions { flatten_tail: true });
            assert_eq!(flat.lines().count(), plan.len());
            assert!(
                flat.lines().all(|l| l.len() < 80),
                "tail recursion prints flat"
            );
            let snapshot = plan.snapshot();
            assert_eq!(snapshot.nodes.len(), plan.len());
            drop(plan);
        })
        .unwrap();
    handle.join().unwrap();
}

#[test]
fn depth_one_thousand_prints_as_a_staircase() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(1000));
    let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
    assert_eq!(r.end, Step::Finished);
    let tree = plan.render();
    let last = tree.lines().last().unwrap();
    assert_eq!(
        last,
        format!(
            "{}✓ MDPgoto(1000) [alt 1/1: at goal]  1000.00–1000.00 s",
            "  ".repeat(1000)
        )
    );
}

#[test]
fn report_misuse_is_an_error_not_a_panic() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(1));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    assert_eq!(
        plan.report(plan.root(), Outcome::Done, secs(1)),
        Err(PlanError::NotRunning {
            id: plan.root(),
            running: Some(id)
        })
    );
    let msg = plan
        .report(plan.root(), Outcome::Done, secs(1))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("not the running task"), "{msg}");
    plan.report(id, Outcome::Done, secs(1)).unwrap();
    assert_eq!(
        plan.report(id, Outcome::Done, secs(1)),
        Err(PlanError::NotActive { state: "finished" })
    );
    assert_eq!(plan.next(&mut d, secs(1)), Step::Finished);
}

#[test]
fn cancel_the_whole_plan() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::Mission(vec![2, 0]));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    assert_eq!(plan.cancel_all(secs(1)), Ok(Some(id)));
    assert_eq!(plan.state(), &PlanState::Cancelled);
    assert_eq!(plan.running(), None);
    assert_eq!(plan.next(&mut d, secs(1)), Step::Cancelled);
    assert_eq!(plan.get(id).unwrap().status(), &Status::Cancelled);
    assert_eq!(plan.get(id).unwrap().end(), Some(secs(1)));
    // Everything not settled is cancelled: nothing is left pending in the live plan.
    assert!(plan.pending_front().is_empty());
    let second = find(&plan, &Nav::MdpGoto(0))[0];
    assert_eq!(plan.get(second).unwrap().status(), &Status::Cancelled);
    assert_eq!(plan.get(second).unwrap().end(), None, "it never started");
    assert_eq!(
        plan.report(id, Outcome::Done, secs(2)),
        Err(PlanError::NotActive {
            state: "been cancelled"
        })
    );
}

#[test]
fn user_cancels_one_goal_and_the_mission_goes_on() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::Mission(vec![2, 5, 0]));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    // Cancel the running goal: its SetTarget is stopped.
    let goto2 = find(&plan, &Nav::MdpGoto(2))[0];
    assert_eq!(plan.cancel(goto2, secs(1)), Ok(Some(id)));
    // Cancel a goal that has not started: it is skipped.
    let goto5 = find(&plan, &Nav::MdpGoto(5))[0];
    assert_eq!(plan.cancel(goto5, secs(1)), Ok(None));
    assert_eq!(
        plan.cancel(goto5, secs(1)),
        Err(PlanError::Settled { id: goto5 })
    );
    let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
    assert_eq!(r.end, Step::Finished);
    // The robot was at 0 and goal 0 is reached at once.
    assert!(r.executed.is_empty());
    assert_eq!(d.calls_for(|t| *t == Nav::MdpGoto(5)), 0);
    assert_eq!(plan.get(plan.root()).unwrap().status(), &Status::Done);
}

#[test]
fn cancelling_the_last_subtask_completes_the_parent() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::Mission(vec![1]));
    let Step::Execute { .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    let goto = find(&plan, &Nav::MdpGoto(1))[0];
    plan.cancel(goto, secs(2)).unwrap();
    assert_eq!(plan.state(), &PlanState::Finished);
    let root = plan.get(plan.root()).unwrap();
    assert_eq!(root.end(), Some(secs(2)));
    assert_eq!(plan.next(&mut d, secs(2)), Step::Finished);
}

#[test]
fn cancel_only_tasks_of_the_live_plan() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(1));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    plan.report(id, Outcome::Failed(Fail::Blocked), secs(1))
        .unwrap();
    // The failed default's SetTarget is settled.
    assert_eq!(plan.cancel(id, secs(1)), Err(PlanError::Settled { id }));
    let Step::Execute { id: turn, .. } = plan.next(&mut d, secs(1)) else {
        panic!()
    };
    plan.report(turn, Outcome::Failed(Fail::Stuck), secs(2))
        .unwrap();
    // The SetTarget after the failed TurnTo never ran, but its expansion has ended.
    let stale = plan.get(plan.root()).unwrap().attempts()[1].children[1];
    assert_eq!(
        plan.cancel(stale, secs(2)),
        Err(PlanError::NotLive { id: stale })
    );
    let unknown = plan
        .report(appeal_htn_node(999), Outcome::Done, secs(2))
        .unwrap_err();
    assert!(matches!(unknown, PlanError::UnknownNode { .. }));
}

fn appeal_htn_node(k: usize) -> NodeId {
    serde_json::from_str(&k.to_string()).unwrap()
}

#[test]
fn abort_a_compound_task_triggers_recovery_above_it() {
    // Execution monitoring aborts the ApproachPoint (timeout) while its TurnTo runs: the MDPgoto
    // goes on with its next alternative.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(4));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    plan.report(id, Outcome::Failed(Fail::Blocked), secs(1))
        .unwrap();
    let Step::Execute { id: turn, task } = plan.next(&mut d, secs(1)) else {
        panic!()
    };
    assert_eq!(task, Nav::TurnTo(1));
    let ap = plan.get(turn).unwrap().parent().unwrap();
    assert_eq!(plan.abort(ap, Fail::Timeout, secs(5)), Ok(Some(turn)));
    assert_eq!(plan.get(turn).unwrap().status(), &Status::Cancelled);
    let apn = plan.get(ap).unwrap();
    assert_eq!(apn.status(), &Status::Failed(Fail::Timeout));
    assert_eq!(apn.expansion_end(), Some(&ExpansionEnd::Aborted));
    assert_eq!(
        apn.attempts()[1].outcome,
        AttemptOutcome::Failed(Fail::Timeout)
    );
    let Step::Execute { task, .. } = plan.next(&mut d, secs(5)) else {
        panic!()
    };
    assert_eq!(
        task,
        Nav::SetTarget(2),
        "MDPgoto's second expansion: 2 m ahead"
    );
    assert!(d.calls.contains(&(Nav::MdpGoto(4), 1, Some(Fail::Timeout))));
    // Aborting a task that has not started is refused.
    let pending = plan.peek_next_compound().unwrap();
    assert_eq!(
        plan.abort(pending, Fail::Timeout, secs(5)),
        Err(PlanError::NotStarted { id: pending })
    );
}

#[test]
fn abort_the_running_task_is_a_failure_report() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::ApproachPoint(1));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    assert_eq!(plan.abort(id, Fail::Timeout, secs(3)), Ok(Some(id)));
    assert_eq!(plan.running(), None);
    let Step::Execute { task, .. } = plan.next(&mut d, secs(3)) else {
        panic!()
    };
    assert_eq!(task, Nav::TurnTo(1));
    assert_eq!(
        d.calls.last(),
        Some(&(Nav::ApproachPoint(1), 1, Some(Fail::Timeout)))
    );
}

#[test]
fn reexpand_swaps_in_a_new_expansion() {
    // The projection finds that 4 m is better while the robot drives to the 1 m target.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(4));
    let Step::Execute { id, task } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    assert_eq!(task, Nav::SetTarget(1));
    d.order = [4, 2, 1];
    assert_eq!(plan.reexpand(plan.root(), secs(1)), Ok(Some(id)));
    assert_eq!(plan.get(id).unwrap().status(), &Status::Cancelled);
    let Step::Execute { id, task } = plan.next(&mut d, secs(1)) else {
        panic!()
    };
    assert_eq!(task, Nav::SetTarget(4));
    assert_eq!(d.calls.last(), Some(&(Nav::ApproachPoint(4), 0, None)));
    // Attempt numbering starts again at 0, without a previous failure.
    assert!(d.calls.contains(&(Nav::MdpGoto(4), 0, None)));
    assert_eq!(d.calls_for(|t| *t == Nav::MdpGoto(4)), 2);
    d.pos = 4;
    plan.report(id, Outcome::Done, secs(4)).unwrap();
    assert_eq!(plan.next(&mut d, secs(4)), Step::Finished);
    let a = plan.get(plan.root()).unwrap().attempts();
    assert_eq!(
        a.iter()
            .map(|a| (a.index, a.label.to_string()))
            .collect::<Vec<_>>(),
        [(0, "1 m".into()), (0, "4 m".into())]
    );
    assert_eq!(a[0].outcome, AttemptOutcome::Superseded);
    assert_eq!(a[1].outcome, AttemptOutcome::Done);
    // Elementary tasks cannot be re-expanded.
    let mut plan = Plan::new(&d, Nav::TurnTo(1));
    let Step::Execute { id, .. } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    assert_eq!(
        plan.reexpand(id, secs(0)),
        Err(PlanError::Elementary { id })
    );
}

#[test]
fn reexpand_a_nested_mdpgoto_swaps_the_running_approach_point_mid_plan() {
    // Projection while driving (issue 15): the second ApproachPoint is running, in its recovery
    // alternative, when a better plan is found. Only its MDPgoto's expansion is thrown away; the
    // steps already driven and the expansions above stay as they were.
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(9));
    let Step::Execute { id: first, task } = plan.next(&mut d, secs(0)) else {
        panic!()
    };
    assert_eq!(task, Nav::SetTarget(1));
    d.pos = 1;
    plan.report(first, Outcome::Done, secs(1)).unwrap();
    let Step::Execute { id, task } = plan.next(&mut d, secs(1)) else {
        panic!()
    };
    assert_eq!(task, Nav::SetTarget(2));
    plan.report(id, Outcome::Failed(Fail::Stuck), secs(2))
        .unwrap();
    let Step::Execute { id: turning, task } = plan.next(&mut d, secs(2)) else {
        panic!()
    };
    assert_eq!(task, Nav::TurnTo(2));
    let approach = plan.get(turning).unwrap().parent().unwrap();
    let nested = plan.get(approach).unwrap().parent().unwrap();
    assert_ne!(nested, plan.root());
    assert_eq!(plan.get(nested).unwrap().task(), &Nav::MdpGoto(9));
    // The swap: the running TurnTo is stopped, its ApproachPoint and the MDPgoto after it are
    // cancelled, and the nested MDPgoto is expanded afresh by the 4 m step.
    d.order = [4, 2, 1];
    assert_eq!(plan.reexpand(nested, secs(3)), Ok(Some(turning)));
    assert_eq!(plan.get(turning).unwrap().status(), &Status::Cancelled);
    assert_eq!(plan.get(approach).unwrap().status(), &Status::Cancelled);
    let Step::Execute { id, task } = plan.next(&mut d, secs(3)) else {
        panic!()
    };
    assert_eq!(task, Nav::SetTarget(5));
    assert!(d.calls.contains(&(Nav::MdpGoto(9), 0, None)));
    let n = plan.get(nested).unwrap().attempts();
    assert_eq!(
        n.iter()
            .map(|a| (a.label.to_string(), a.outcome.clone()))
            .collect::<Vec<_>>()[0],
        ("1 m".to_string(), AttemptOutcome::Superseded)
    );
    assert_eq!(n[1].label, "4 m");
    // Above it, nothing changed: the first step is done, the root's expansion still running.
    assert_eq!(plan.get(first).unwrap().status(), &Status::Done);
    let root = plan.get(plan.root()).unwrap().attempts();
    assert_eq!(root.len(), 1);
    assert!(root[0].outcome.is_in_progress());
    // A task of the settled first step cannot be re-expanded: it is no longer live.
    let done_approach = plan.get(first).unwrap().parent().unwrap();
    assert_eq!(
        plan.reexpand(done_approach, secs(3)),
        Err(PlanError::Settled { id: done_approach })
    );
    d.pos = 5;
    plan.report(id, Outcome::Done, secs(5)).unwrap();
    d.pos = 5;
    let r = run(&mut plan, &mut d, |_, _| Outcome::Done);
    assert_eq!(r.end, Step::Finished);
    assert_eq!(d.pos, 9);
}

#[test]
fn snapshot_serializes_and_reads_back() {
    let mut d = NavDomain::new();
    let mut plan = Plan::new(&d, Nav::MdpGoto(2));
    run(&mut plan, &mut d, |t, _| match t {
        Nav::SetTarget(1) => Outcome::Failed(Fail::Blocked),
        _ => Outcome::Done,
    });
    let s = plan.snapshot();
    assert_eq!(s.state, "finished");
    assert_eq!(s.nodes[0].task, "MDPgoto(2)");
    assert_eq!(s.nodes[0].attempts[0].outcome, "failed");
    assert_eq!(s.nodes[0].attempts[0].failure.as_deref(), Some("blocked"));
    assert_eq!(s.nodes[0].attempts[1].label, "2 m");
    let json = serde_json::to_string(&s).unwrap();
    let back: appeal_htn::PlanSnapshot = serde_json::from_str(&json).unwrap();
    assert_eq!(back, s);
    let ap = &s.nodes[s.nodes[0].attempts[0].children[0].index()];
    assert_eq!(ap.expansion_end.as_deref(), Some("exhausted"));
    assert_eq!((ap.start_s, ap.end_s), (Some(0.0), Some(6.0)));
}
