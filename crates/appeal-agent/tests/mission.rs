//! Missions end to end: the execution layer drives the simulated robot through the generated
//! office with DEFAULT and RANDOM expansions.

use appeal_agent::{
    AgentConfig, DefaultPolicy, ExecEvent, Executive, ExpansionPolicy, Flow, NavigationTask,
    RandomPolicy, RunEnd, TaskOutcome, World, run,
};
use appeal_core::Pose2;
use appeal_map::{OfficeParams, generate_office};
use appeal_sim::{SimConfig, SimRobot};
use std::sync::Arc;
use std::time::Duration;

fn mission(
    policy: Box<dyn ExpansionPolicy>,
    seed: u64,
    goals: &[usize],
) -> Vec<(f64, TaskOutcome, usize)> {
    let office = generate_office(&OfficeParams::default()).unwrap();
    let world = Arc::new(World::new(office.grid.clone(), AgentConfig::default()).unwrap());
    let g0 = office.goals[goals[0]].position();
    let start = Pose2::new(g0.x, g0.y, 0.0);
    let config = SimConfig::default();
    let keep: Vec<_> = office.goals.iter().map(|g| g.position()).collect();
    let mut robot = SimRobot::builder(&office.grid, &config)
        .start(start)
        .seed(seed)
        .keep_clear(&keep)
        .build()
        .unwrap();
    let localizer = world.localizer(start, seed).unwrap();
    let mut exec = Executive::new(world, localizer, policy).unwrap();
    for (i, &g) in goals[1..].iter().enumerate() {
        let goal = &office.goals[g];
        exec.push(NavigationTask {
            id: i as u64,
            name: goal.name.clone(),
            goal: goal.position(),
        });
    }
    let mut reports = Vec::new();
    let mut approaches = 0;
    let end = run(
        &mut robot,
        &mut exec,
        Duration::from_secs(3600),
        |_, step| {
            for e in step.events {
                match e {
                    ExecEvent::TaskFinished(r) => {
                        reports.push((r.seconds, r.outcome.clone(), r.approaches))
                    }
                    ExecEvent::ApproachFinished(_) => approaches += 1,
                    _ => {}
                }
            }
            Flow::Continue
        },
    )
    .unwrap();
    assert_eq!(end, RunEnd::Idle);
    assert!(approaches > 0);
    println!("{}", exec.last_plan().unwrap().render());
    reports
}

#[test]
fn default_policy_reaches_every_goal() {
    let r = mission(Box::new(DefaultPolicy::new(0)), 1, &[0, 3, 7, 1]);
    println!("{r:?}");
    assert_eq!(r.len(), 3);
    for (secs, outcome, approaches) in &r {
        assert_eq!(*outcome, TaskOutcome::Done, "{r:?}");
        assert!(*secs > 1.0 && *approaches >= 1);
    }
}

#[test]
fn random_policy_reaches_every_goal() {
    let r = mission(Box::new(RandomPolicy::new(5)), 2, &[2, 5, 0]);
    println!("{r:?}");
    for (_, outcome, _) in &r {
        assert_eq!(*outcome, TaskOutcome::Done, "{r:?}");
    }
}
