//! Shared helpers of the simulated localization runs: a generated office, a simulated Pioneer
//! with realistic odometry, and a route driver (MDP policy → 2 m ApproachPoint targets →
//! SetTarget) that feeds every observation to a localizer and records the error.
#![allow(dead_code)]

use appeal_behaviour::{BehaviourConfig, BehaviourContext, SetTarget, TaskStatus, run_task};
use appeal_core::{Pose2, Vec2};
use appeal_localization::{Estimate, MonteCarloLocalizer};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{OccupancyGrid, OfficeParams, generate_office};
use appeal_mdp::{CostMap, CostMapConfig, PolicySolver};
use appeal_sim::{NoiseConfig, SimConfig, SimRobot};
use std::sync::Arc;
use std::time::Duration;

/// A generated office and everything computed from it once.
pub struct Office {
    pub map: OccupancyGrid,
    /// Distance to non-free cells, for the likelihood field.
    pub field: DistanceField,
    pub goals: Vec<Vec2>,
    pub ctx: BehaviourContext,
    pub costmap: Arc<CostMap>,
}

pub fn office(seed: u64, sim: &SimConfig) -> Office {
    let office = generate_office(&OfficeParams {
        seed,
        ..OfficeParams::default()
    })
    .unwrap();
    let goals = office.goals.iter().map(|g| g.position()).collect();
    office_of(office.grid, goals, sim)
}

/// The same for any map and goal points.
pub fn office_of(map: OccupancyGrid, goals: Vec<Vec2>, sim: &SimConfig) -> Office {
    let field = DistanceField::from_grid(&map, Obstacles::OccupiedOrUnknown);
    let mut c = BehaviourConfig::default();
    c.dwa = c.dwa.limited_to(sim.robot.v_max, sim.robot.omega_max());
    let ctx = BehaviourContext::new(&map, c).unwrap();
    let costmap = Arc::new(CostMap::new(&map, CostMapConfig::default()).unwrap());
    Office {
        map,
        field,
        goals,
        ctx,
        costmap,
    }
}

/// Odometry as a real Pioneer's on an office floor, several times the simulator's gentle default:
/// σ 5 % of a turn, σ ≈ 1° of heading per √m driven, σ 2 % of the distance (variance per unit of
/// motion, see `NoiseConfig`).
pub fn realistic_noise() -> NoiseConfig {
    NoiseConfig {
        alpha1: 2.5e-3,
        alpha2: 3e-4,
        alpha3: 4e-4,
        alpha4: 1e-5,
        ..NoiseConfig::default()
    }
}

pub fn sim_config() -> SimConfig {
    SimConfig {
        noise: realistic_noise(),
        ..SimConfig::default()
    }
}

/// Which pose the behaviour layer drives on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DriveOn {
    /// The localizer's estimate: the closed loop the execution layer runs.
    Estimate,
    /// Ground truth: the localizer is only watched (global localization, kidnapping).
    Truth,
}

/// One control step: the true pose and the localizer's estimate.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub truth: Pose2,
    pub estimate: Estimate,
    /// The odometry pose; it starts at the true start, so it is dead reckoning in the map frame.
    pub odometry: Pose2,
}

impl Sample {
    pub fn position_error(&self) -> f64 {
        self.truth
            .position()
            .distance(self.estimate.pose.position())
    }

    pub fn heading_error(&self) -> f64 {
        appeal_core::normalize_angle(self.truth.theta - self.estimate.pose.theta).abs()
    }
}

/// How a route went.
#[derive(Debug, Default)]
pub struct Route {
    pub goals_reached: usize,
    pub tasks_failed: usize,
    pub collided: bool,
}

/// Drives to each goal in turn: each leg follows the MDP policy of its goal by SetTarget towards
/// the point 2 m ahead on the optimal path (the default ApproachPoint expansion), until within
/// 0.5 m of the goal or 40 targets. Every observation goes to `mcl`; `samples` gets one entry
/// per control step.
pub fn drive_route(
    office: &Office,
    robot: &mut SimRobot,
    mcl: &mut MonteCarloLocalizer,
    goals: &[Vec2],
    drive_on: DriveOn,
    samples: &mut Vec<Sample>,
) -> Route {
    let solver = PolicySolver::default();
    let mut route = Route::default();
    let mut last = samples.last().map(|s| match drive_on {
        DriveOn::Estimate => s.estimate.pose,
        DriveOn::Truth => s.truth,
    });
    for &goal in goals {
        let Ok(policy) = solver.solve(&office.costmap, goal) else {
            continue;
        };
        for _ in 0..40 {
            let here = last.unwrap_or(robot.true_pose());
            if here.position().distance(goal) < 0.5 {
                route.goals_reached += 1;
                break;
            }
            let Ok(target) = policy.point_ahead(here.position(), 2.0) else {
                break;
            };
            let mut task = SetTarget::new(target, 0.3);
            let outcome = run_task(
                robot,
                &office.ctx,
                &mut task,
                Duration::from_secs(30),
                |r: &SimRobot, obs| {
                    let estimate = mcl.update(obs);
                    let truth = r.true_pose();
                    samples.push(Sample {
                        truth,
                        estimate,
                        odometry: obs.odometry,
                    });
                    if obs.events.contains(&appeal_core::RobotEvent::Collision) {
                        route.collided = true;
                    }
                    let p = match drive_on {
                        DriveOn::Estimate => estimate.pose,
                        DriveOn::Truth => truth,
                    };
                    last = Some(p);
                    p
                },
                |_, _, _, _| {},
            )
            .expect("the simulator does not fail");
            if matches!(outcome.status, TaskStatus::Failed(_)) {
                route.tasks_failed += 1;
            }
        }
    }
    route
}

/// A start pose at goal `i`, facing along the first leg.
pub fn start_at(office: &Office, i: usize, towards: usize) -> Pose2 {
    let (a, b) = (office.goals[i], office.goals[towards]);
    Pose2::new(a.x, a.y, (b - a).angle())
}

/// Mean and 95th percentile.
pub fn mean_p95(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let k = ((v.len() as f64 * 0.95).ceil() as usize).clamp(1, v.len()) - 1;
    (mean, v[k])
}
