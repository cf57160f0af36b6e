//! Typed, validated configuration of the planner: the cost map and the policy solver.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// How the cost map is built from the grid and its distance transform.
///
/// The step-cost factor of a traversable cell at clearance `d` (metres to the nearest occupied or
/// unknown cell, centre to centre) is
///
/// ```text
/// f(d) = 1 + w · max(0, (c_pref − d) / (c_pref − r))²
/// ```
///
/// so it is `1 + w` right at the robot radius `r`, falls quadratically and is exactly 1 from
/// `c_pref` on: paths run through the middle of corridors narrower than `2·c_pref` and are plain
/// shortest paths in open space — the "stay away from walls" cost of the RHINO planner (Thrun
/// et al., 1998), which APPEAL inherits. Cells with `d < r` are not traversable.
///
/// Coastal navigation (Roy, Burgard, Fox & Thrun, 1999) adds to it where the laser would see
/// little: a cell from which a scan meets mapped structure in a share `s` of directions within
/// `laser_range` ([`appeal_map::laser_view`]) costs
///
/// ```text
/// + w_v · max(0, 1 − s / s_min)²
/// ```
///
/// more, `w_v` in a void where the laser sees nothing. Inside a building every cell sees its
/// walls and nothing changes; on a map whose outside reads free, paths keep to where Monte Carlo
/// localization has something to match instead of cutting across the open field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostMapConfig {
    /// Robot radius `r`, metres (default 0.25: a Pioneer II is about 0.45 m wide, plus margin).
    pub robot_radius: f64,
    /// Clearance `c_pref` from which on a cell costs no more than its length, metres (default 0.8).
    pub preferred_clearance: f64,
    /// Weight `w` of the clearance term (default 3: a cell at the radius costs 4× its length).
    pub clearance_weight: f64,
    /// Weight `w_v` of the coastal term (default 4: a cell from which the laser sees nothing
    /// costs 4 more per length); 0 turns it off.
    pub coastal_weight: f64,
    /// The laser's range for the coastal term, metres (default 8: the simulated SICK LMS 200).
    pub laser_range: f64,
    /// `s_min`: from this share of directions seeing mapped structure on, a cell costs no more
    /// (default [`appeal_map::laser_view::MIN_VIEW_SHARE`]).
    pub min_view_share: f64,
}

impl Default for CostMapConfig {
    fn default() -> Self {
        CostMapConfig {
            robot_radius: 0.25,
            preferred_clearance: 0.8,
            clearance_weight: 3.0,
            coastal_weight: 4.0,
            laser_range: 8.0,
            min_view_share: appeal_map::laser_view::MIN_VIEW_SHARE,
        }
    }
}

impl CostMapConfig {
    /// Checks every field once; the cost map only accepts validated parameters.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: &'static str, value: f64, expected: &'static str| {
            Err(ConfigError::Invalid {
                field,
                value,
                expected,
            })
        };
        if !(self.robot_radius.is_finite() && self.robot_radius >= 0.0) {
            return bad("robot_radius", self.robot_radius, "a finite radius ≥ 0 m");
        }
        if !(self.preferred_clearance.is_finite() && self.preferred_clearance >= self.robot_radius)
        {
            return bad(
                "preferred_clearance",
                self.preferred_clearance,
                "a finite clearance ≥ robot_radius",
            );
        }
        if !(self.clearance_weight.is_finite() && (0.0..=1000.0).contains(&self.clearance_weight)) {
            return bad(
                "clearance_weight",
                self.clearance_weight,
                "a weight in [0, 1000]",
            );
        }
        if !(self.coastal_weight.is_finite() && (0.0..=1000.0).contains(&self.coastal_weight)) {
            return bad(
                "coastal_weight",
                self.coastal_weight,
                "a weight in [0, 1000]",
            );
        }
        if !(self.laser_range.is_finite() && self.laser_range > 0.0) {
            return bad("laser_range", self.laser_range, "a finite range > 0 m");
        }
        if !(self.min_view_share > 0.0 && self.min_view_share <= 1.0) {
            return bad("min_view_share", self.min_view_share, "a share in (0, 1]");
        }
        Ok(())
    }

    /// Whether the coastal term can add anything.
    pub fn coastal(&self) -> bool {
        self.coastal_weight > 0.0
    }

    /// The coastal term for a cell whose view share is `s` (≥ 0; 0 from `min_view_share` on).
    pub fn coastal_cost(&self, s: f64) -> f64 {
        let t = (1.0 - s / self.min_view_share).max(0.0);
        self.coastal_weight * t * t
    }

    /// The step-cost factor at clearance `d` metres (≥ 1), or `None` when `d` is below the radius.
    pub fn factor(&self, d: f64) -> Option<f64> {
        // A hair of tolerance so that "exactly the radius" (5 cells × 0.05 m) counts as enough.
        if d + 1e-9 < self.robot_radius {
            return None;
        }
        let span = self.preferred_clearance - self.robot_radius;
        if span <= 0.0 || d >= self.preferred_clearance {
            return Some(1.0);
        }
        let t = ((self.preferred_clearance - d) / span).clamp(0.0, 1.0);
        Some(1.0 + self.clearance_weight * t * t)
    }
}

/// Value iteration for the stochastic action model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValueIterationConfig {
    /// Probability that a move ends in one of the two neighbouring directions instead (split
    /// evenly), in [0, 1). A slip into a blocked cell leaves the robot where it was, having paid
    /// for the step. Default 0.1.
    pub slip: f64,
    /// Stop when the largest change of a value in a Gauss–Seidel sweep is below this, metres
    /// (default 1e-6).
    pub epsilon: f64,
    /// Give up after this many sweeps (default 100 000).
    pub max_sweeps: usize,
    /// Start from the deterministic shortest-path values (a lower bound of the stochastic ones)
    /// instead of from zero. Much faster; the result is the same fixed point. Default true.
    pub warm_start: bool,
}

impl Default for ValueIterationConfig {
    fn default() -> Self {
        ValueIterationConfig {
            slip: 0.1,
            epsilon: 1e-6,
            max_sweeps: 100_000,
            warm_start: true,
        }
    }
}

impl ValueIterationConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.slip.is_finite() && (0.0..1.0).contains(&self.slip)) {
            return Err(ConfigError::Invalid {
                field: "slip",
                value: self.slip,
                expected: "a probability in [0, 1)",
            });
        }
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return Err(ConfigError::Invalid {
                field: "epsilon",
                value: self.epsilon,
                expected: "a finite tolerance > 0 m",
            });
        }
        if self.max_sweeps == 0 {
            return Err(ConfigError::Invalid {
                field: "max_sweeps",
                value: 0.0,
                expected: "at least 1 sweep",
            });
        }
        Ok(())
    }
}

/// How the navigation policy of an MDPgoto is computed.
///
/// Both solve the same MDP — states are cells, actions the eight moves, costs the cost map's
/// step costs, the goal absorbing. With deterministic moves its exact solution is a
/// shortest-path value function, which Dijkstra computes in one pass; with slipping moves it
/// is the fixed point of the Bellman equation, which value iteration approaches.
///
/// The two differ where a slip costs: next to walls (a slip into a blocked cell wastes the step)
/// and above all in doors and gaps one or two cells wider than the robot, whose cells have
/// blocked neighbours on both sides. There value iteration prices every step at about
/// `1/(1 − slip)` times its cost and prefers a wider passage when the detour costs less than
/// that; in open space and in corridors wider than the preferred clearance the paths coincide.
///
/// As a config section: `solver = "shortest"` (default) or `solver = "value-iteration"` with the
/// [`ValueIterationConfig`] fields beside it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", tag = "solver")]
pub enum PolicySolver {
    /// Deterministic moves, exact: Dijkstra with a radix heap (the default).
    #[default]
    #[serde(rename = "shortest", alias = "shortest-path", alias = "shortest_path")]
    ShortestPath,
    /// Slipping moves: Gauss–Seidel value iteration.
    #[serde(alias = "value_iteration")]
    ValueIteration(ValueIterationConfig),
}

impl PolicySolver {
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self {
            PolicySolver::ShortestPath => Ok(()),
            PolicySolver::ValueIteration(p) => p.validate(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_is_one_plus_weight_at_radius_and_one_from_preferred_clearance() {
        let p = CostMapConfig::default();
        p.validate().unwrap();
        assert_eq!(p.factor(0.2), None);
        assert!((p.factor(0.25).unwrap() - 4.0).abs() < 1e-12);
        assert_eq!(p.factor(0.8), Some(1.0));
        assert_eq!(p.factor(5.0), Some(1.0));
        let mid = p.factor(0.525).unwrap(); // halfway: 1 + 3 · 0.25
        assert!((mid - 1.75).abs() < 1e-12);
        // radius exactly 5 cells of 0.05 m
        assert!(p.factor(5.0f32 as f64 * 0.05).is_some());
    }

    #[test]
    fn validation_names_the_field() {
        let p = CostMapConfig {
            preferred_clearance: 0.1,
            ..Default::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("preferred_clearance"), "{e}");
        let v = ValueIterationConfig {
            slip: 1.0,
            ..Default::default()
        };
        assert!(v.validate().unwrap_err().to_string().contains("slip"));
    }

    #[test]
    fn serde_defaults_and_unknown_fields() {
        let p: CostMapConfig = serde_json::from_str(r#"{"robot_radius": 0.3}"#).unwrap();
        assert_eq!(p.robot_radius, 0.3);
        assert_eq!(p.preferred_clearance, 0.8);
        assert!(serde_json::from_str::<CostMapConfig>(r#"{"radius": 0.3}"#).is_err());
        let s: PolicySolver =
            serde_json::from_str(r#"{"solver": "value_iteration", "slip": 0.2}"#).unwrap();
        assert_eq!(
            s,
            PolicySolver::ValueIteration(ValueIterationConfig {
                slip: 0.2,
                ..Default::default()
            })
        );
        let s: PolicySolver = serde_json::from_str(r#"{"solver": "value-iteration"}"#).unwrap();
        assert_eq!(s, PolicySolver::ValueIteration(Default::default()));
        let s: PolicySolver = serde_json::from_str(r#"{"solver": "shortest"}"#).unwrap();
        assert_eq!(s, PolicySolver::ShortestPath);
    }
}
