//! The execution layer's world model beside the static map: unexpected obstacles seen by the
//! laser. Replanning around them is [`crate::replan`]'s.
//!
//! "The execution layer of APPEAL integrates the pose estimation computed by the localization
//! component, the continuously updated environment map and the status information of the
//! behavioral system into a global world model" (Section 3). The map update is occupancy-grid
//! mapping with log-odds beside the static map (`appeal_localization::MapUpdate`): a box the map
//! does not have becomes known after a few scans, and a person who walked on decays back to free.
//! When obstacles appear, the running MDPgoto's policy is repaired around them (the MDP planner's
//! exact local repair); when they disappear, the policy is recomputed from the static one.
//!
//! Scans are integrated only every [`WorldModelConfig::period`] seconds and only while the pose
//! estimate is confident: a map updated from a wrong pose grows walls where there are none.

use appeal_core::{LaserScan, Pose2};
use appeal_localization::{Changes, LocalizationError, MapUpdate, MapUpdateConfig};
use appeal_map::{Cell, OccupancyGrid};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// How the world model is kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldModelConfig {
    /// Whether the laser updates the world model at all. Default true.
    pub enabled: bool,
    /// Seconds of robot time between two integrated scans. Default 0.3 (≈ 3 Hz): an obstacle is
    /// known within a second, at a tenth of the cost of integrating every scan.
    pub period: f64,
    /// Scans are integrated only while the estimate's position standard deviation is below this
    /// (m). Default 0.1.
    pub max_position_std: f64,
    /// Recompute the policy when obstacles cleared at most this often, s. Default 2.
    pub clear_period: f64,
    /// How long the robot waits, standing, for a way to the goal that only obstacles the map does
    /// not have shut (people standing or walking in a corridor too narrow to pass them) to open
    /// again, s; it plans again every second and fails with `no_path` when the way is still shut
    /// after this long. Default 30. A way the static map shuts fails at once; 0 never waits.
    /// Waiting moves the task's time bound on, as a shut gap does, up to three times the first.
    pub wait_for_way: f64,
    /// The log-odds map update.
    pub update: MapUpdateConfig,
}

impl Default for WorldModelConfig {
    fn default() -> Self {
        WorldModelConfig {
            enabled: true,
            period: 0.3,
            max_position_std: 0.1,
            clear_period: 2.0,
            wait_for_way: 30.0,
            update: MapUpdateConfig::default(),
        }
    }
}

/// The live part of the world model.
pub(crate) struct WorldModel {
    config: WorldModelConfig,
    update: MapUpdate,
    last: Option<Duration>,
    /// Cells cleared since the policy was last recomputed for them.
    pending_clear: bool,
    /// Cells under the robot cleared: the policy is recomputed at once (see
    /// [`MapUpdate::clear_footprint`]).
    urgent_clear: bool,
    last_clear: Option<Duration>,
}

impl WorldModel {
    /// Fails only on map-update parameters that [`crate::AgentConfig::validate`] rejects too.
    pub fn new(
        static_grid: &OccupancyGrid,
        config: WorldModelConfig,
    ) -> Result<Self, LocalizationError> {
        let update = MapUpdate::new(static_grid, config.update.clone())?;
        Ok(WorldModel {
            config,
            update,
            last: None,
            pending_clear: false,
            urgent_clear: false,
            last_clear: None,
        })
    }

    /// Integrates the scan when it is time and the estimate is good enough.
    ///
    /// Whatever was seen within `footprint` (m) of the robot is cleared at every call.
    pub fn observe(
        &mut self,
        now: Duration,
        pose: Pose2,
        std_dev: Option<[f64; 3]>,
        scan: &LaserScan,
        footprint: f64,
    ) -> Option<Changes> {
        let due = self
            .last
            .is_none_or(|t| (now.saturating_sub(t)).as_secs_f64() >= self.config.period);
        let confident = std_dev.is_none_or(|s| s[0].max(s[1]) <= self.config.max_position_std);
        let mut changes = Changes::default();
        if due && confident {
            self.last = Some(now);
            changes = self.update.integrate(pose, scan);
        }
        let integrated = changes.cleared.len();
        if confident {
            self.update
                .clear_footprint(pose.position(), footprint, &mut changes);
        }
        if changes.cleared.len() > integrated {
            self.urgent_clear = true;
        }
        if !changes.cleared.is_empty() {
            self.pending_clear = true;
        }
        (!changes.is_empty()).then_some(changes)
    }

    /// Whether obstacles cleared and the policy is due to be recomputed.
    pub fn take_clear(&mut self, now: Duration) -> bool {
        let due = self
            .last_clear
            .is_none_or(|t| now.saturating_sub(t).as_secs_f64() >= self.config.clear_period);
        if self.pending_clear && (due || self.urgent_clear) {
            self.pending_clear = false;
            self.urgent_clear = false;
            self.last_clear = Some(now);
            true
        } else {
            false
        }
    }

    /// Every unexpected obstacle cell known now.
    pub fn obstacles(&self) -> Vec<Cell> {
        self.update.unexpected().collect()
    }
}
