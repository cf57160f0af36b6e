//! Where the robot believes it is: the `Localizer` seam.
//!
//! The execution layer integrates "the pose estimation computed by the localization component"
//! into its world model (Section 3). Every decision reads the estimate, never the simulator's
//! ground truth. The default is Monte Carlo localization (RHINO's, Fox et al. 1999) from
//! `appeal-localization`, tracking from the known start pose; [`DeadReckoning`] integrates
//! odometry alone, for tests and for robots without a laser.

use appeal_core::{Observation, Pose2};
use appeal_localization::{MclConfig, MonteCarloLocalizer};
use serde::{Deserialize, Serialize};

/// A pose estimate in the map frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseEstimate {
    pub pose: Pose2,
    /// Standard deviations of x, y (m) and θ (rad), when the localizer knows them.
    pub std_dev: Option<[f64; 3]>,
    /// The localizer found itself lost and is relocalizing: the pose is a guess until this
    /// clears (the execution layer then stops the plan, turns on the spot for fresh scans, and
    /// replans from the new estimate).
    #[serde(default)]
    pub relocalizing: bool,
}

/// Turns observations into a map-frame pose estimate.
///
/// # Protocol
/// Call [`update`](Localizer::update) once per control step with the newest observation, in order.
pub trait Localizer: Send {
    fn update(&mut self, obs: &Observation) -> PoseEstimate;
    /// The localizer's name for reports.
    fn name(&self) -> &'static str;
}

/// Dead reckoning: the map pose is the start pose composed with the odometry travelled since.
#[derive(Clone, Debug)]
pub struct DeadReckoning {
    start: Pose2,
    odom_start: Option<Pose2>,
}

impl DeadReckoning {
    /// A localizer that knows the robot starts at `start` (map frame).
    pub fn new(start: Pose2) -> Self {
        DeadReckoning {
            start,
            odom_start: None,
        }
    }
}

impl Localizer for DeadReckoning {
    fn update(&mut self, obs: &Observation) -> PoseEstimate {
        let odom0 = *self.odom_start.get_or_insert(obs.odometry);
        let travelled = obs.odometry.relative_to(odom0);
        PoseEstimate {
            pose: self.start.compose(travelled),
            std_dev: None,
            relocalizing: false,
        }
    }

    fn name(&self) -> &'static str {
        "dead-reckoning"
    }
}

impl Localizer for MonteCarloLocalizer {
    fn update(&mut self, obs: &Observation) -> PoseEstimate {
        let e = MonteCarloLocalizer::update(self, obs);
        PoseEstimate {
            pose: e.pose,
            std_dev: Some(e.std_dev),
            relocalizing: self.relocalizing(),
        }
    }

    fn name(&self) -> &'static str {
        "monte-carlo"
    }
}

/// Which localizer the execution layer runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LocalizationConfig {
    /// Odometry only: drifts without bound.
    DeadReckoning,
    /// Monte Carlo localization on the map with the laser, tracking from the start pose.
    MonteCarlo(Box<MclConfig>),
}

impl Default for LocalizationConfig {
    /// Monte Carlo localization with 300 particles: tracking from a known start needs far fewer
    /// than global localization (KLD sampling adapts the count within its bounds). Random
    /// particle injection is off, as in ROS AMCL's defaults (`recovery_alpha_slow = 0`): the
    /// execution layer starts at a known pose and its robot is never carried off, while on a real
    /// building's map a stretch of poor fit (people around the robot in a corridor, a box the map
    /// lacks) lets an injected particle in a look-alike place take the estimate away. Measured on
    /// the Yujin office, noisy robot among people (`exp1`'s world), 8 seeded tours of 4 tasks: 8
    /// of 32 tasks failed with injection on (after the estimate jumped), 2 with it off.
    fn default() -> Self {
        let mut p = MclConfig {
            particles: 300,
            ..MclConfig::default()
        };
        p.recovery.alpha_slow = 0.0;
        p.sensor.beam_skip.enabled = true;
        // Instead of injection: lost after 8 poorly fitting updates in a row (0.8 m of travel or
        // 80° of turn with under half the scan on the map), then a global relocalization.
        p.lost.updates = 8;
        // Before that, from the second poorly fitting prediction in a row on: fresh particles
        // around the estimate with a wide heading spread (a wheel slip the odometry missed).
        p.local_reset.updates = 2;
        LocalizationConfig::MonteCarlo(Box::new(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_reckoning_maps_odometry_into_the_map_frame() {
        let mut loc = DeadReckoning::new(Pose2::new(10.0, 5.0, std::f64::consts::FRAC_PI_2));
        let mut obs = Observation {
            odometry: Pose2::new(1.0, 1.0, 0.0),
            ..Observation::default()
        };
        assert_eq!(
            loc.update(&obs).pose,
            Pose2::new(10.0, 5.0, std::f64::consts::FRAC_PI_2)
        );
        obs.odometry = Pose2::new(2.0, 1.0, 0.0); // 1 m forward in odometry
        let p = loc.update(&obs).pose;
        assert!((p.x - 10.0).abs() < 1e-12 && (p.y - 6.0).abs() < 1e-12);
    }
}
