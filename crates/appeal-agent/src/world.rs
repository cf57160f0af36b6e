//! What the execution layer knows about a building before the robot moves.
//!
//! Everything here is computed once per map and shared read-only (across the parallel episodes
//! of data collection, too): the grid, its distance field, the passage segmentation the path
//! features count, the MDP cost map, the behaviour layer's context, and a cache of navigation
//! policies per goal — MDPgoto "computes an optimal navigation policy for the given task"
//! (Section 3), and the same goal always gives the same policy, so it is computed once.

use crate::config::{AgentConfig, ConfigError};
use crate::executive::Executive;
use crate::expansion::ExpansionPolicy;
use crate::localizer::{DeadReckoning, LocalizationConfig, Localizer};
use appeal_behaviour::BehaviourContext;
use appeal_core::Pose2;
use appeal_core::Vec2;
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{Cell, OccupancyGrid, Segmentation};
use appeal_mdp::{CostMap, CostMapConfig, PlanError, Policy, PolicySolver};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The static world model of one map.
pub struct World {
    grid: OccupancyGrid,
    segmentation: Segmentation,
    costmap: Arc<CostMap>,
    behaviour: BehaviourContext,
    config: AgentConfig,
    solver: PolicySolver,
    policies: Mutex<HashMap<Cell, Arc<Policy>>>,
    /// Distance to the nearest non-free cell: the planner's clearance and Monte Carlo
    /// localization's likelihood field.
    field: DistanceField,
}

impl World {
    /// Builds the world model; validates the configuration first.
    pub fn new(grid: OccupancyGrid, config: AgentConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let field = DistanceField::from_grid(&grid, Obstacles::OccupiedOrUnknown);
        let segmentation = Segmentation::compute(&grid, &config.segmentation)
            .map_err(ConfigError::Segmentation)?;
        let radius = config.planning_radius(grid.resolution());
        let costmap_params = CostMapConfig {
            robot_radius: radius,
            preferred_clearance: config.costmap.preferred_clearance.max(radius),
            ..config.costmap
        };
        let costmap =
            CostMap::from_distance(&grid, &field, costmap_params).map_err(ConfigError::CostMap)?;
        let behaviour = BehaviourContext::with_field(&field, config.behaviour.clone())
            .map_err(ConfigError::Behaviour)?;
        Ok(World {
            field,
            grid,
            segmentation,
            costmap: Arc::new(costmap),
            behaviour,
            solver: config.planner,
            config,
            policies: Mutex::new(HashMap::new()),
        })
    }

    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    pub fn segmentation(&self) -> &Segmentation {
        &self.segmentation
    }

    pub fn costmap(&self) -> &Arc<CostMap> {
        &self.costmap
    }

    pub fn behaviour(&self) -> &BehaviourContext {
        &self.behaviour
    }

    pub fn config(&self) -> &AgentConfig {
        &self.config
    }

    /// The navigation policy for a goal, from the cache or computed now.
    ///
    /// Fails before the robot moves when the goal is off the map, in or too near an obstacle.
    pub fn policy(&self, goal: Vec2) -> Result<Arc<Policy>, PlanError> {
        let cell = self.costmap.check_point(goal, appeal_mdp::Endpoint::Goal)?;
        if let Some(p) = self.lock().get(&cell) {
            return Ok(Arc::clone(p));
        }
        // Computed outside the lock so parallel episodes do not wait on each other; two threads
        // asking for the same new goal compute the same policy and the second insert is a no-op.
        let policy = Arc::new(self.solver.solve(&self.costmap, goal)?);
        Ok(Arc::clone(self.lock().entry(cell).or_insert(policy)))
    }

    /// The configured localizer for a robot starting at `start` (map frame); `seed` feeds Monte
    /// Carlo localization.
    pub fn localizer(&self, start: Pose2, seed: u64) -> Result<Box<dyn Localizer>, ConfigError> {
        match &self.config.localization {
            LocalizationConfig::MonteCarlo(params) => {
                let mcl = appeal_localization::MonteCarloLocalizer::tracking(
                    &self.grid,
                    &self.field,
                    (**params).clone(),
                    start,
                    seed,
                )
                .map_err(ConfigError::Localization)?;
                Ok(Box::new(mcl))
            }
            _ => Ok(Box::new(DeadReckoning::new(start))),
        }
    }

    /// An execution layer on this world for a robot known to start at `start`, with the configured
    /// localizer (seeded by `seed`) and `policy` for MDPgoto's expansions. The one way every
    /// command and the web build an [`Executive`]; the robot itself is the caller's (any
    /// [`Robot`](appeal_core::Robot)).
    pub fn executive(
        self: &Arc<Self>,
        start: Pose2,
        policy: Box<dyn ExpansionPolicy>,
        seed: u64,
    ) -> Result<Executive, ConfigError> {
        let localizer = self.localizer(start, seed)?;
        let mut exec = Executive::new(Arc::clone(self), localizer, policy)?;
        exec.set_start(start);
        Ok(exec)
    }

    /// Checks before the robot moves that `goal` can be reached from `start`.
    pub fn check_task(&self, start: Vec2, goal: Vec2) -> Result<(), PlanError> {
        self.policy(goal)?.path_from(start).map(|_| ())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<Cell, Arc<Policy>>> {
        // A panic while holding the lock cannot leave the map inconsistent (inserts are atomic).
        self.policies.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_map::Occupancy;
    use appeal_mdp::ValueIterationConfig;

    const RES: f64 = 0.05;

    /// An 8 m × 5 m room split at x ≈ 4 m by a wall `thick` cells thick with a door `door` cells
    /// wide on the straight line y = 2.5 m and a 1.5 m opening whose centre is `offset` cells
    /// below it.
    fn door_or_opening(door: usize, thick: usize, offset: usize) -> OccupancyGrid {
        let (w, h) = (160, 100);
        let mut g = OccupancyGrid::filled(w, h, RES, Pose2::IDENTITY, Occupancy::Free);
        for y in 0..h {
            for x in 0..w {
                let border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
                let in_wall = (80 - thick / 2..80 + thick.div_ceil(2)).contains(&x);
                let in_door = (50 - door / 2..50 + door.div_ceil(2)).contains(&y);
                let in_opening = (50 - offset - 15..50 - offset + 15).contains(&y);
                if border || (in_wall && !in_door && !in_opening) {
                    g.set(Cell::new(x, y), Occupancy::Occupied);
                }
            }
        }
        g
    }

    /// Whether the path from the left room to the right crosses the wall in the door (not in
    /// the opening), and whether the policy was solved with `solver`.
    fn through_door(world: &World, solver: PolicySolver) -> bool {
        let (start, goal) = (Vec2::new(2.0, 2.5), Vec2::new(6.0, 2.5));
        let policy = world.policy(goal).unwrap();
        assert_eq!(*policy.solver(), solver);
        let path = policy.path_from(start).unwrap();
        let crossings: Vec<_> = path.cells().iter().filter(|c| c.x == 80).collect();
        assert!(!crossings.is_empty());
        crossings.iter().all(|c| (41..59).contains(&c.y))
    }

    #[test]
    fn the_planner_setting_reaches_the_policy_and_slip_avoids_the_door() {
        // A 0.9 m door on the straight line and a 1.5 m opening 1.7 m below it: the deterministic
        // planner squeezes through the door, value iteration with slip takes the opening, where
        // a slipping move does not end against the door posts.
        let g = door_or_opening(18, 4, 34);
        let det = World::new(g.clone(), AgentConfig::default()).unwrap();
        assert!(through_door(&det, PolicySolver::ShortestPath));
        let vi = PolicySolver::ValueIteration(ValueIterationConfig {
            slip: 0.2,
            ..Default::default()
        });
        let config: AgentConfig =
            toml::from_str("[planner]\nsolver = \"value-iteration\"\nslip = 0.2\n").unwrap();
        assert_eq!(config.planner, vi);
        let slipping = World::new(g, config).unwrap();
        assert!(!through_door(&slipping, vi));
    }
}
