//! Typed configuration of the behaviour layer, with documented defaults and one validation step.
//!
//! The defaults are the reference values of the dynamic window approach on RHINO (Fox, Burgard,
//! Thrun 1997) and of a Pioneer 2-DX, adapted where our loop differs (we control at 10 Hz rather
//! than 4 Hz). Every value is SI: metres, seconds, radians.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use thiserror::Error;

/// A configuration value out of its range.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ConfigError {
    #[error("behaviour config: `{field}` = {value} is invalid: {reason}")]
    Invalid {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
}

/// The dynamic window: limits, window size, lattice, objective weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DwaConfig {
    /// Top forward speed (m/s). Default 0.9: RHINO drove at up to 0.95 m/s (Fox et al. 1997), a
    /// Pioneer 2-DX at about 0.9. The robot's own limit wins: see [`DwaConfig::limited_to`]
    /// (the simulated Pioneer II drives at 0.75).
    pub max_speed: f64,
    /// Top turn rate (rad/s). Default π/2 (90°/s).
    pub max_turn_rate: f64,
    /// Translational acceleration and braking deceleration (m/s²). Default 0.5. Must not exceed
    /// what the robot really brakes with: admissibility relies on it.
    pub acc_speed: f64,
    /// Rotational acceleration (rad/s²). Default π/3 (60°/s²).
    pub acc_turn: f64,
    /// The time over which the dynamic window spans reachable velocities (s). Default 0.25, the
    /// control interval of Fox et al.; we re-decide every [`control_period`](Self::control_period)
    /// but keep the window as wide as theirs, so one decision can still ask for a real change.
    pub window_interval: f64,
    /// How often the behaviour layer decides (s). Default 0.1 (10 Hz). Admissibility adds the
    /// distance driven during one period before the next decision can brake.
    pub control_period: f64,
    /// Spacing of the velocity lattice in v (m/s). Default 0.05. The window is the part of a
    /// fixed lattice it covers, so arcs can be tabulated once.
    pub speed_resolution: f64,
    /// Spacing of the velocity lattice in ω (rad/s). Default 3°/s.
    pub turn_resolution: f64,
    /// Arc length over which arcs are checked for obstacles (m); it caps the clearance term.
    /// Default 2.0, well beyond the braking distance at top speed (0.81 m at 0.9 m/s).
    pub horizon: f64,
    /// Spacing of the tabulated points along each arc (m). Default 0.05.
    pub arc_step: f64,
    /// Weight of the heading term (α). Default 2.0 (Fox et al. 1997).
    pub heading_weight: f64,
    /// Weight of the clearance term (β). Default 0.2 (Fox et al. 1997).
    pub clearance_weight: f64,
    /// Weight of the velocity term (γ). Default 0.2 (Fox et al. 1997).
    pub velocity_weight: f64,
    /// Whether the weighted sum is smoothed over the window (σ in Fox et al.; a 3 × 3 binomial
    /// kernel here). Default true: inadmissible neighbours pull a velocity's score down, which
    /// keeps the robot off obstacles' edges.
    pub smoothing: bool,
    /// Radius of the robot's circular footprint (m). Default 0.25 (Pioneer 2-DX / II).
    pub robot_radius: f64,
    /// Extra distance kept from obstacles (m). Default 0.1: it covers laser noise, the map's
    /// cell size and scan points attributed to the map within `explain_distance`.
    pub safety_margin: f64,
    /// A scan point within this distance (m) of a map obstacle is taken to be that obstacle, so
    /// only the other ("new") points are checked arc by arc. Default 0.1.
    pub explain_distance: f64,
}

impl Default for DwaConfig {
    fn default() -> Self {
        DwaConfig {
            max_speed: 0.9,
            max_turn_rate: PI / 2.0,
            acc_speed: 0.5,
            acc_turn: PI / 3.0,
            window_interval: 0.25,
            control_period: 0.1,
            speed_resolution: 0.05,
            turn_resolution: 4f64.to_radians(),
            horizon: 2.0,
            arc_step: 0.05,
            heading_weight: 2.0,
            clearance_weight: 0.2,
            velocity_weight: 0.2,
            smoothing: true,
            robot_radius: 0.25,
            safety_margin: 0.1,
            explain_distance: 0.1,
        }
    }
}

impl DwaConfig {
    /// The config with its speed and turn-rate limits lowered to the robot's own.
    pub fn limited_to(mut self, max_speed: f64, max_turn_rate: f64) -> Self {
        self.max_speed = self.max_speed.min(max_speed);
        self.max_turn_rate = self.max_turn_rate.min(max_turn_rate);
        self
    }

    /// [`limited_to`](Self::limited_to) the robot's [`RobotLimits`](appeal_core::RobotLimits).
    pub fn for_robot(self, limits: appeal_core::RobotLimits) -> Self {
        self.limited_to(limits.max_speed, limits.max_turn_rate)
    }

    /// Radius kept clear of obstacles: footprint plus margin.
    pub fn clear_radius(&self) -> f64 {
        self.robot_radius + self.safety_margin
    }

    /// The least distance kept from obstacles when the robot has to (already inside the margin, or
    /// planning through a passage narrower than twice the clear radius): footprint plus half the
    /// margin.
    pub fn floor_radius(&self) -> f64 {
        self.robot_radius + 0.5 * self.safety_margin
    }

    /// The distance a path must keep from an obstacle that is `current` metres away now.
    ///
    /// Normally the clear radius. A robot already inside the margin (it came close while slow,
    /// or the obstacle moved, or it is in a passage narrower than twice the clear radius) may go
    /// on down to half the margin — a fixed floor, so it cannot creep ever closer decision by
    /// decision. Below the floor (pushed there) it may only move away (1 mm of slack keeps motion
    /// along the obstacle possible).
    ///
    /// The floor holds right down to the floor itself: a robot let to plan arcs down to the
    /// floor ends up a hair above it, and a narrower allowance there would leave it unable to
    /// move along the obstacle it was allowed to approach (beside a box in a corridor, every
    /// motion but straight away from the box).
    pub fn contact_threshold(&self, current: f64) -> f64 {
        const BAND: f64 = 0.02;
        let clear = self.clear_radius();
        let floor = self.floor_radius();
        if current >= clear + BAND {
            clear
        } else if current >= floor {
            floor
        } else {
            current - 0.001
        }
    }

    /// The distance a path must keep from an obstacle that is `own` metres away now, when the
    /// nearest obstacle of any kind (map or scan) is `nearest` metres away.
    ///
    /// Inside the margin of anything, the floor holds for everything: beside a box in a corridor
    /// the robot is inside the box's margin, and the wall across the gap must then allow the floor
    /// as well, or a gap narrower than twice the clear radius (and wide enough for the floor) is
    /// closed to every arc. Below the floor each obstacle keeps its own "move away only"
    /// threshold: one obstacle pressed close must not lower the threshold of another.
    pub fn contact_threshold_among(&self, own: f64, nearest: f64) -> f64 {
        let shared = self.contact_threshold(nearest).max(self.floor_radius());
        shared.min(self.contact_threshold(own))
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("dwa.max_speed", self.max_speed)?;
        positive("dwa.max_turn_rate", self.max_turn_rate)?;
        positive("dwa.acc_speed", self.acc_speed)?;
        positive("dwa.acc_turn", self.acc_turn)?;
        positive("dwa.window_interval", self.window_interval)?;
        positive("dwa.control_period", self.control_period)?;
        positive("dwa.speed_resolution", self.speed_resolution)?;
        positive("dwa.turn_resolution", self.turn_resolution)?;
        positive("dwa.horizon", self.horizon)?;
        positive("dwa.arc_step", self.arc_step)?;
        positive("dwa.robot_radius", self.robot_radius)?;
        non_negative("dwa.heading_weight", self.heading_weight)?;
        non_negative("dwa.clearance_weight", self.clearance_weight)?;
        non_negative("dwa.velocity_weight", self.velocity_weight)?;
        non_negative("dwa.safety_margin", self.safety_margin)?;
        non_negative("dwa.explain_distance", self.explain_distance)?;
        if self.speed_resolution > self.max_speed {
            return invalid(
                "dwa.speed_resolution",
                self.speed_resolution,
                "must not exceed max_speed",
            );
        }
        if self.turn_resolution > self.max_turn_rate {
            return invalid(
                "dwa.turn_resolution",
                self.turn_resolution,
                "must not exceed max_turn_rate",
            );
        }
        if self.max_speed / self.speed_resolution > 400.0
            || self.max_turn_rate / self.turn_resolution > 400.0
        {
            return invalid(
                "dwa.speed_resolution",
                self.speed_resolution,
                "lattice too fine (over 400 steps)",
            );
        }
        if self.horizon / self.arc_step > 2000.0 {
            return invalid(
                "dwa.arc_step",
                self.arc_step,
                "too many points per arc (over 2000)",
            );
        }
        Ok(())
    }
}

/// The local planner of Belker & Schulz (2002): a small grid around the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LocalPlanConfig {
    /// Whether the dynamic window is extended by local planning. Default true.
    pub enabled: bool,
    /// Side of the square local grid centred on the robot (m). Default 6.0.
    pub size: f64,
    /// Cell size of the local grid (m). Default 0.1.
    pub resolution: f64,
    /// Cells closer than this to an obstacle beyond the clear radius cost extra, so paths keep
    /// to the middle of passages (m). Default 0.3.
    pub inflation: f64,
    /// The dynamic window heads for the path point this far along the local path (m). Default 1.0.
    pub lookahead: f64,
    /// A local path is replanned after this much robot time (s). Default 1.0.
    pub replan_period: f64,
    /// New scan points are remembered this long (s) for local planning: the laser sees a box's
    /// near face only, and the faces seen on the way in must still count when the robot is
    /// beside it. A remembered point the scan sees through, with nothing hit near it, is
    /// forgotten at once: a person who walked on. Default 3.0.
    pub memory: f64,
}

impl Default for LocalPlanConfig {
    fn default() -> Self {
        LocalPlanConfig {
            enabled: true,
            size: 6.0,
            resolution: 0.1,
            inflation: 0.3,
            lookahead: 1.0,
            replan_period: 1.0,
            memory: 3.0,
        }
    }
}

impl LocalPlanConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("local.size", self.size)?;
        positive("local.resolution", self.resolution)?;
        non_negative("local.inflation", self.inflation)?;
        positive("local.lookahead", self.lookahead)?;
        positive("local.replan_period", self.replan_period)?;
        non_negative("local.memory", self.memory)?;
        let cells = self.size / self.resolution;
        if !(4.0..=400.0).contains(&cells) {
            return invalid(
                "local.size",
                self.size,
                "must span 4 to 400 cells of local.resolution",
            );
        }
        Ok(())
    }
}

/// Monitoring of the elementary tasks: when they give up, all in robot time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// A task fails with `Stuck` when it made less than `progress_distance` of progress (metres
    /// towards the target; for turns, radians ÷ `progress_distance` × 0.1 rad) during this long (s).
    /// Default 10.
    pub stuck_time: f64,
    /// What counts as progress (m). Default 0.1.
    pub progress_distance: f64,
    /// A task's time bound is `timeout_base + timeout_factor × (distance ÷ max_speed)` (for turns,
    /// the angle ÷ max_turn_rate) (s). Default 20.
    pub timeout_base: f64,
    /// Default 4: four times the time at full speed, on top of the base.
    pub timeout_factor: f64,
    /// How long the robot waits in front of a shut way before it reports `Blocked` (s): people
    /// step aside. Default 3.
    pub blocked_wait: f64,
    /// TurnTo is done when the heading is within this angle of the point (rad). Default 5°.
    pub turn_tolerance: f64,
    /// MoveForward / MoveBackward are done within this distance of their length (m). Default 0.02.
    pub move_tolerance: f64,
    /// Speed of MoveForward (m/s). Default 0.4.
    pub forward_speed: f64,
    /// Speed of MoveBackward (m/s). Default 0.2: the laser looks forward only, so backing up
    /// relies on the map.
    pub backward_speed: f64,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            stuck_time: 10.0,
            progress_distance: 0.1,
            timeout_base: 20.0,
            timeout_factor: 4.0,
            blocked_wait: 3.0,
            turn_tolerance: 5f64.to_radians(),
            move_tolerance: 0.02,
            forward_speed: 0.4,
            backward_speed: 0.2,
        }
    }
}

impl TaskConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("tasks.stuck_time", self.stuck_time)?;
        positive("tasks.progress_distance", self.progress_distance)?;
        positive("tasks.timeout_base", self.timeout_base)?;
        non_negative("tasks.timeout_factor", self.timeout_factor)?;
        non_negative("tasks.blocked_wait", self.blocked_wait)?;
        positive("tasks.turn_tolerance", self.turn_tolerance)?;
        positive("tasks.move_tolerance", self.move_tolerance)?;
        positive("tasks.forward_speed", self.forward_speed)?;
        positive("tasks.backward_speed", self.backward_speed)?;
        Ok(())
    }
}

/// Everything the behaviour layer is configured with (a `[behaviour]` table in a run's TOML).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BehaviourConfig {
    pub dwa: DwaConfig,
    pub local: LocalPlanConfig,
    pub tasks: TaskConfig,
}

impl BehaviourConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.dwa.validate()?;
        self.local.validate()?;
        self.tasks.validate()
    }
}

fn invalid(field: &'static str, value: f64, reason: &'static str) -> Result<(), ConfigError> {
    Err(ConfigError::Invalid {
        field,
        value,
        reason,
    })
}

fn positive(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        invalid(field, value, "must be a positive finite number")
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        invalid(field, value, "must be a finite number ≥ 0")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_named_values_hold() {
        let c = BehaviourConfig::default();
        c.validate().unwrap();
        assert_eq!(c.dwa.heading_weight, 2.0);
        assert!((c.dwa.max_turn_rate.to_degrees() - 90.0).abs() < 1e-9);
        assert!((c.dwa.acc_turn.to_degrees() - 60.0).abs() < 1e-9);
    }

    #[test]
    fn bad_values_name_their_field() {
        let mut c = BehaviourConfig::default();
        c.dwa.acc_speed = -1.0;
        let e = c.validate().unwrap_err();
        assert!(e.to_string().contains("dwa.acc_speed"), "{e}");
        let mut c = BehaviourConfig::default();
        c.local.size = 1000.0;
        assert!(c.validate().unwrap_err().to_string().contains("local.size"));
    }

    #[test]
    fn unknown_fields_are_rejected_and_partial_tables_default() {
        let c: BehaviourConfig = serde_json::from_str(r#"{"dwa":{"max_speed":0.5}}"#).unwrap();
        assert_eq!(c.dwa.max_speed, 0.5);
        assert_eq!(c.dwa.acc_speed, 0.5);
        assert!(serde_json::from_str::<BehaviourConfig>(r#"{"dwa":{"max_sped":0.5}}"#).is_err());
    }

    #[test]
    fn the_floor_holds_down_to_the_floor_and_for_every_obstacle_inside_a_margin() {
        let c = DwaConfig::default();
        let (clear, floor) = (c.clear_radius(), c.floor_radius());
        assert_eq!(c.contact_threshold(1.0), clear);
        assert_eq!(c.contact_threshold(clear + 0.01), floor);
        // Right above the floor the floor still holds (not "move away only").
        assert_eq!(c.contact_threshold(floor + 0.005), floor);
        assert!((c.contact_threshold(floor - 0.01) - (floor - 0.011)).abs() < 1e-12);
        // Beside a box 0.31 m away, the wall 0.38 m across the gap gets the floor too.
        assert_eq!(c.contact_threshold_among(0.38, 0.31), floor);
        // Far from everything: the clear radius.
        assert_eq!(c.contact_threshold_among(2.0, 1.0), clear);
        // Pressed against a wall (0.2 m), a box 0.6 m away keeps the floor, and the wall its own
        // "move away only" threshold.
        assert_eq!(c.contact_threshold_among(0.6, 0.2), floor);
        assert!((c.contact_threshold_among(0.2, 0.2) - 0.199).abs() < 1e-12);
    }

    #[test]
    fn limited_to_keeps_the_lower_limit() {
        let c = DwaConfig::default().limited_to(0.75, 10.0);
        assert_eq!(c.max_speed, 0.75);
        assert!((c.max_turn_rate - PI / 2.0).abs() < 1e-12);
    }
}
