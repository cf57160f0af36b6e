//! Faults the execution layer must recover from, through the whole execution layer with MCL on a
//! generated office: a kidnapped robot notices it is lost, relocalizes and completes its task; a
//! wheel slipping for a second does not end the task, nor the ones after it. Each runs a short mission with one fault at
//! a fixed time (`appeal run --office-seed 1 --sequence … --seed …` without the fault shows the
//! same tasks fault-free).

use appeal_agent::{AgentConfig, DefaultPolicy, LocalizationConfig, TaskOutcome};
use appeal_lab::fault_stats::localization;
use appeal_lab::{MissionOptions, MissionResult, Scenario, run_mission_with_faults};
use appeal_sim::{Fault, FaultEffect, SimConfig};

fn mission(agent: AgentConfig, sequence: &[&str], seed: u64, fault: Fault) -> MissionResult {
    let scenario = Scenario::generated(1, SimConfig::default(), agent).unwrap();
    let order: Vec<usize> = sequence
        .iter()
        .map(|n| scenario.goal_index(n).unwrap())
        .collect();
    let options = MissionOptions {
        trajectory: true,
        ..MissionOptions::reports_only()
    };
    run_mission_with_faults(
        &scenario,
        &order,
        Box::new(DefaultPolicy::new(scenario.world.config().default_index())),
        seed,
        &options,
        vec![fault],
        |_| {},
    )
    .unwrap()
}

fn fault(effect: FaultEffect, start: f64, duration: f64) -> Fault {
    Fault {
        label: effect.name().to_owned(),
        effect,
        start,
        duration,
        near: None,
    }
}

fn outcomes(r: &MissionResult) -> Vec<(String, TaskOutcome)> {
    r.reports
        .iter()
        .map(|t| (t.name.clone(), t.outcome.clone()))
        .collect()
}

const KIDNAP: (&[&str], u64) = (&["g0", "g5", "g9"], 3);

fn kidnapped(agent: AgentConfig) -> MissionResult {
    let (sequence, seed) = KIDNAP;
    mission(
        agent,
        sequence,
        seed,
        fault(FaultEffect::Kidnap { distance: 4.0 }, 10.0, 0.0),
    )
}

/// Carried 4 m while driving: the scan stops fitting the estimate, the localizer resets to a
/// global cloud, the execution layer turns on the spot until it has its pose again and replans
/// from there. Without lost detection (the localizer tracking on) the same mission fails.
#[test]
fn a_kidnapped_robot_relocalizes_and_completes_its_task() {
    let r = kidnapped(AgentConfig::default());
    assert_eq!(r.faults.len(), 1);
    assert!(r.faults[0].moved.unwrap() > 3.0, "{:?}", r.faults);
    let loc = localization(&r.trajectory);
    assert!(loc.lost >= 1, "the kidnapping went unnoticed: {loc:?}");
    assert_eq!(loc.lost, loc.regained, "{loc:?}");
    for (name, outcome) in outcomes(&r) {
        assert_eq!(outcome, TaskOutcome::Done, "{name}");
    }

    let mut tracking_only = AgentConfig::default();
    let LocalizationConfig::MonteCarlo(p) = &mut tracking_only.localization else {
        panic!("the default localizer is MCL");
    };
    p.lost.updates = 0;
    let r = kidnapped(tracking_only);
    assert!(
        outcomes(&r).iter().any(|(_, o)| *o != TaskOutcome::Done),
        "the mission does not test recovery: it succeeds without it"
    );
}

/// One wheel at 20 % traction for a second while the encoders count the full turn: the robot
/// turns by what the odometry does not see; the task still ends done.
#[test]
fn a_slipping_wheel_does_not_end_the_task() {
    let r = mission(
        AgentConfig::default(),
        &["g0", "g5", "g9"],
        3,
        fault(
            FaultEffect::WheelSlip {
                left: true,
                traction: 0.2,
            },
            10.0,
            1.0,
        ),
    );
    assert_eq!(r.faults.len(), 1);
    let loc = localization(&r.trajectory);
    assert_eq!(loc.lost, loc.regained, "{loc:?}");
    for (name, outcome) in outcomes(&r) {
        assert_eq!(outcome, TaskOutcome::Done, "{name}");
    }
}

/// The right wheel at 30 % traction for a second, 25 s into a tour of three tasks: the robot turns
/// by tens of degrees the odometry does not see. The localizer's local reset (fresh particles
/// around the estimate, wide in heading) finds the pose again within a few updates, the estimate
/// never strays half a metre and every task ends done. Without the local reset the estimate is
/// lost by metres (lost detection's global relocalization converges in the wrong place) and all
/// three tasks fail (the stress campaign's cascade).
#[test]
fn a_wheel_slip_mid_task_is_corrected_and_the_tour_completes() {
    let slip = |agent| {
        mission(
            agent,
            &["g0", "g5", "g9", "g2"],
            3,
            fault(
                FaultEffect::WheelSlip {
                    left: false,
                    traction: 0.3,
                },
                25.0,
                1.0,
            ),
        )
    };
    let worst = |r: &MissionResult| {
        r.trajectory
            .iter()
            .map(|p| p.truth.position().distance(p.estimate.position()))
            .fold(0.0f64, f64::max)
    };
    let r = slip(AgentConfig::default());
    assert_eq!(r.faults.len(), 1);
    assert!(worst(&r) < 0.5, "the estimate strayed {:.2} m", worst(&r));
    assert_eq!(r.reports.len(), 3);
    for (name, outcome) in outcomes(&r) {
        assert_eq!(outcome, TaskOutcome::Done, "{name}");
    }

    let mut no_local_reset = AgentConfig::default();
    let LocalizationConfig::MonteCarlo(p) = &mut no_local_reset.localization else {
        panic!("the default localizer is MCL");
    };
    p.local_reset.updates = 0;
    let r = slip(no_local_reset);
    assert!(
        outcomes(&r).iter().any(|(_, o)| *o != TaskOutcome::Done),
        "the mission does not test the local reset: it succeeds without it (worst {:.2} m)",
        worst(&r)
    );
}
