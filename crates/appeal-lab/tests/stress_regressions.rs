//! The tasks `appeal stress` found failing, each fixed since: the busy world on a generated office,
//! driven through the whole execution layer with MCL and the world model. Each names the cause
//! and the fix; run `appeal run` with the same arguments (given with each) to watch one.

use appeal_agent::{AgentConfig, RandomPolicy, TaskOutcome};
use appeal_lab::{MissionOptions, Scenario, run_mission};
use appeal_sim::SimConfig;
use std::path::Path;

/// Drives `sequence` (goal names) in generated office `office` with the busy world and RANDOM
/// expansions seeded `seed` — as `appeal run --office-seed OFFICE --world
/// experiments/worlds/busy.toml --policy random --seed SEED --sequence SEQUENCE` — and asserts
/// that every task ends done.
fn every_task_done(office: u64, seed: u64, sequence: &str) {
    let mut sim = SimConfig::default();
    let world = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/worlds/busy.toml");
    Scenario::apply_world_file(&mut sim, &world).unwrap();
    let scenario = Scenario::generated(office, sim, AgentConfig::default()).unwrap();
    let order: Vec<usize> = sequence
        .split(',')
        .map(|n| scenario.goals.iter().position(|g| g.name == n).unwrap())
        .collect();
    let options = MissionOptions::reports_only();
    let policy = Box::new(RandomPolicy::new(seed));
    let result = run_mission(&scenario, &order, policy, seed, &options, |_| {}).unwrap();
    for r in &result.reports {
        assert_eq!(
            r.outcome,
            TaskOutcome::Done,
            "office {office}, seed {seed}: {} ended {:?} after {:.1} s",
            r.name,
            r.outcome,
            r.seconds
        );
    }
    assert_eq!(result.reports.len(), order.len() - 1);
}

/// A box leaves 0.65 m on either side in a corridor. After the execution layer shut the gap the
/// robot failed in, SetTarget's local planning (which sees it open) led the robot back into it;
/// now it keeps out of the task's shut gaps, and the time bound grows for the longer way round.
#[test]
fn a_shut_gap_is_kept_out_of_by_local_planning() {
    every_task_done(9, 17324768710734710378, "g21,g20");
}

/// A person standing by the goal: every recomputed policy had no way to the goal, the old one
/// had the robot's own cell occupied, and MDPgoto failed with no path. Now what was seen under
/// the robot is cleared, and MDPgoto plans from the nearest usable cell.
#[test]
fn a_robot_in_a_stale_obstacle_cell_still_plans() {
    every_task_done(6, 971004324327697712, "g35,g9,g6,g28,g12");
}

/// A person in a small room kept walking back to the door the robot waited in (and stood still
/// there when every way they drew led past it). People who turned round keep away from the robot
/// for a while and look for somewhere near to go.
#[test]
fn people_held_up_at_a_door_get_out_of_the_way() {
    every_task_done(5, 18222838587935865399, "g3,g26");
    every_task_done(32, 17514592818950949378, "g22,g18,g13,g21,g33");
}

/// A person in one passage into a room, a box across the door of the other: with both kept in the
/// world model every new policy was rejected and the robot stood at the box until its time ran
/// out. Shut gaps open again once what narrowed them is gone, and when nothing seen leaves a way,
/// what lies out of sight is left out and the robot goes to look.
#[test]
fn what_lies_out_of_sight_is_left_out_when_nothing_else_leaves_a_way() {
    every_task_done(
        1,
        17339294586683693369,
        "g24,g18,g9,g15,g13,g11,g15,g5,g23,g15",
    );
    every_task_done(9, 17324768710734710378, "g21,g20,g28,g6,g17,g12,g7");
}

/// A box leaving two gaps of 0.6 m in a corridor, neither passable: the robot was Blocked in the
/// first, which was shut; it ran out of time in the second, which was not (only Blocked and Stuck
/// shut gaps), and it tried that one again until the task failed. A Timeout shuts the gap too.
#[test]
fn a_gap_the_robot_ran_out_of_time_in_is_shut() {
    every_task_done(
        10,
        2960489775304127449,
        "g24,g12,g34,g0,g21,g23,g15,g30,g0,g18",
    );
}

/// Two boxes staggered across a corridor: each leaves room to the wall, but the way between them
/// is 0.55 m. The gap was measured only from a seen obstacle to the wall, so it was never shut and
/// the robot tried it until Blocked for good. A gap is now measured to whatever lies across it.
#[test]
fn a_gap_between_two_boxes_is_shut() {
    every_task_done(13, 16783131949025324476, "g28,g35,g0");
}

/// The Yujin office (1.25 m corridors) with exp1's world (the noisier robot, four people), CODED
/// (`appeal stress MAP --goals experiments/goals/yujin_rnd_office.yaml --world W --policy coded`,
/// W being exp1.toml's `[world]`): a person walking towards the robot along the corridor from the
/// upper room closed it in the world model; the repaired policy left no way from where the robot
/// stood and MDPgoto failed `no_path` at once (4 of 300 tasks so). MDPgoto now waits for a way
/// that only what the map lacks shuts, facing it, up to `world_model.wait_for_way` (30 s), and
/// goes on once the person has walked on. Needs `../shared` (skipped without it).
#[test]
fn a_person_in_a_yujin_corridor_is_waited_for() {
    use appeal_agent::PolicySpec;
    use appeal_agent::ProjectionMode;
    use appeal_lab::experiment::ExperimentConfig;
    let Some(map) = appeal_testkit::shared_data("maps/yujin_rnd_office/yujin_rnd_hokuyo.yaml")
    else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let exp1 = ExperimentConfig::load(&root.join("experiments/exp1.toml")).unwrap();
    let goals = root.join("experiments/goals/yujin_rnd_office.yaml");
    let drive = |wait_for_way: f64| {
        let mut sim = SimConfig::default();
        exp1.world.apply_to(&mut sim);
        let mut agent = AgentConfig::default();
        agent.world_model.wait_for_way = wait_for_way;
        let scenario = Scenario::from_files(&map, &goals, sim, agent).unwrap();
        let order: Vec<usize> = ["corridor_east", "upper_room", "corridor_west"]
            .iter()
            .map(|n| scenario.goal_index(n).unwrap())
            .collect();
        let seed = 14227474075805957884;
        let policy = PolicySpec::Coded
            .build(&scenario.world, seed, None, ProjectionMode::Synchronous)
            .unwrap();
        let options = MissionOptions::reports_only();
        let result = run_mission(&scenario, &order, policy, seed, &options, |_| {}).unwrap();
        result.reports[1].outcome.clone()
    };
    // The control: without waiting, the task fails as it did.
    assert_eq!(
        drive(0.0),
        TaskOutcome::Failed(appeal_core::Failure::NoPath)
    );
    assert_eq!(drive(30.0), TaskOutcome::Done);
}
