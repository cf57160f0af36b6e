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
use appeal_mdp::{CostMap, CostMapParams, PlanError, Policy, PolicySolver};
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
        let costmap_params = CostMapParams {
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
            config,
            solver: PolicySolver::default(),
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
        Executive::new(Arc::clone(self), localizer, policy)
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
