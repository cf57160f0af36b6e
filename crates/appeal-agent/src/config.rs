//! The execution layer's configuration: one typed, documented file section per concern.

use crate::coded::CodedRules;
use crate::localizer::LocalizationConfig;
use crate::projection::ProjectionConfig;
use crate::world_model::WorldModelConfig;
use appeal_behaviour::BehaviourConfig;
use appeal_map::SegmentationConfig;
use appeal_mdp::{CostMapConfig, PolicySolver};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Everything that shapes how the execution layer decomposes and monitors navigation tasks.
///
/// Serialized as TOML or JSON with every field optional (defaults below); unknown fields are an
/// error so a typo never goes unnoticed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AgentConfig {
    /// Control period of the run loop in seconds. Default 0.1 s: 10 Hz, the rate of the SICK laser
    /// on a Pioneer II and of RHINO's collision avoidance.
    pub control_period: f64,
    /// The distances ahead on the optimal path, in metres, of MDPgoto's expansions into an
    /// ApproachPoint. Default `[1, 2, 4]`, the paper's (Section 3).
    pub expansions: Vec<f64>,
    /// The default expansion (one of `expansions`). Default 1 m: the basic RHINO behaviour of
    /// following the path through nearby target points, which the paper's DEFAULT method keeps.
    pub default_expansion: f64,
    /// Precision `d` of ApproachPoint(x, y, d) for intermediate targets, metres. Default 0.5 m:
    /// wide enough that the robot re-targets before it has to brake hard for the point.
    pub approach_precision: f64,
    /// How close to an MDPgoto goal counts as arrived, metres. Default 0.3 m.
    pub goal_tolerance: f64,
    /// MoveBackward distance of ApproachPoint's last alternative expansion, metres. Default 0.3 m
    /// (the paper's MoveBackward(30)).
    pub backoff_distance: f64,
    /// Time bound of a whole navigation task: `task_time_base + task_time_per_metre × path
    /// length` seconds, after which it fails with Timeout. Defaults 60 s + 5 s/m — ten times
    /// slower than the robot normally is, so only a hopeless task hits it. When the execution
    /// layer shuts a gap and the way gets longer, the bound starts afresh for the new way, up to
    /// three times the first.
    pub task_time_base: f64,
    pub task_time_per_metre: f64,
    /// The MDP planner's cost map (robot radius, clearance preference). The radius it plans with
    /// is at least [`planning_radius`](Self::planning_radius): what the dynamic window drives.
    pub costmap: CostMapConfig,
    /// How MDPgoto computes its navigation policy: `solver = "shortest"` (default: deterministic
    /// moves, Dijkstra) or `solver = "value-iteration"` with its motion uncertainty (`slip`, the
    /// chance a move ends 45° off) and `epsilon`, `max_sweeps`, `warm_start`. Slip changes paths
    /// near walls and in narrow doors (see [`PolicySolver`]).
    pub planner: PolicySolver,
    /// The passage segmentation the path features count cells of.
    pub segmentation: SegmentationConfig,
    /// The behaviour layer (dynamic window, local planning, elementary tasks).
    pub behaviour: BehaviourConfig,
    /// The localizer: `method = "monte-carlo"` (default, with its parameters) or
    /// `method = "dead-reckoning"`.
    pub localization: LocalizationConfig,
    /// The world model beside the static map: unexpected obstacles from the laser, replanning.
    pub world_model: WorldModelConfig,
    /// The thresholds of CODED's hand-written rules.
    pub coded: CodedRules,
    /// How PROJ(k) searches. Its `horizon` is not set here but by the policy's name (`proj:K`).
    pub projection: ProjectionConfig,
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            control_period: 0.1,
            expansions: vec![1.0, 2.0, 4.0],
            default_expansion: 1.0,
            approach_precision: 0.5,
            goal_tolerance: 0.3,
            backoff_distance: 0.3,
            task_time_base: 60.0,
            task_time_per_metre: 5.0,
            costmap: CostMapConfig::default(),
            planner: PolicySolver::default(),
            segmentation: SegmentationConfig::default(),
            behaviour: BehaviourConfig::default(),
            localization: LocalizationConfig::default(),
            world_model: WorldModelConfig::default(),
            coded: CodedRules::default(),
            projection: ProjectionConfig::default(),
        }
    }
}

/// An invalid [`AgentConfig`] field.
#[derive(Debug, Error, PartialEq)]
pub enum ConfigError {
    #[error("agent config field `{field}`: {message}")]
    Field {
        field: &'static str,
        message: String,
    },
    #[error("agent config field `costmap`: {0}")]
    CostMap(#[source] appeal_mdp::ConfigError),
    #[error("agent config field `planner`: {0}")]
    Planner(#[source] appeal_mdp::ConfigError),
    #[error("agent config field `segmentation`: {0}")]
    Segmentation(#[source] appeal_map::SegmentationConfigError),
    #[error("agent config field `behaviour`: {0}")]
    Behaviour(#[source] appeal_behaviour::ConfigError),
    #[error("agent config field `localization`: {0}")]
    Localization(#[source] appeal_localization::LocalizationError),
    #[error("agent config field `world_model.update`: {0}")]
    MapUpdate(#[source] appeal_localization::ParamsError),
}

fn field(field: &'static str, message: impl Into<String>) -> ConfigError {
    ConfigError::Field {
        field,
        message: message.into(),
    }
}

impl AgentConfig {
    /// The config fitted to a robot: the behaviour layer never commands more than the robot can
    /// do. Every setup (the lab's scenarios, `drive`, the web) goes through this before building
    /// the [`World`](crate::World), whatever the [`Robot`](appeal_core::Robot) is.
    pub fn for_robot(mut self, limits: appeal_core::RobotLimits) -> Self {
        self.behaviour.dwa = self.behaviour.dwa.for_robot(limits);
        self
    }

    /// The clearance (m, between cell centres, as the cost map measures it) the MDP planner
    /// requires of every cell of a path on a map of `resolution`: the cost map's radius, but never
    /// less than the least distance the dynamic window keeps from an obstacle
    /// ([`DwaConfig::floor_radius`](appeal_behaviour::DwaConfig::floor_radius)) as the behaviour
    /// layer measures it from the same cells (their centre distance less
    /// [`CELL_MARGIN`](appeal_behaviour::clearance::CELL_MARGIN) cells). A path through a gap the
    /// controller will not drive through is a planning error: on a real map it ends "blocked" in
    /// front of the gap, every alternative expansion tried, instead of going the long way or
    /// being rejected before the robot moves.
    pub fn planning_radius(&self, resolution: f64) -> f64 {
        let margin = appeal_behaviour::clearance::CELL_MARGIN * resolution;
        self.costmap
            .robot_radius
            .max(self.behaviour.dwa.floor_radius() + margin)
    }

    /// Checks every field once; after this the run loop trusts the values.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(field(name, format!("must be a positive number, got {v}")))
            }
        };
        positive("control_period", self.control_period)?;
        positive("approach_precision", self.approach_precision)?;
        positive("goal_tolerance", self.goal_tolerance)?;
        positive("backoff_distance", self.backoff_distance)?;
        positive("task_time_base", self.task_time_base)?;
        positive("task_time_per_metre", self.task_time_per_metre)?;
        if self.control_period > 1.0 {
            return Err(field("control_period", "must be at most 1 s"));
        }
        if self.expansions.is_empty() {
            return Err(field("expansions", "needs at least one distance"));
        }
        for &d in &self.expansions {
            positive("expansions", d)?;
        }
        if self.expansions.windows(2).any(|w| w[0] >= w[1]) {
            return Err(field(
                "expansions",
                "distances must be strictly increasing, e.g. [1, 2, 4]",
            ));
        }
        if !self.expansions.contains(&self.default_expansion) {
            return Err(field(
                "default_expansion",
                format!(
                    "{} is not one of the expansions {:?}",
                    self.default_expansion, self.expansions
                ),
            ));
        }
        self.costmap.validate().map_err(ConfigError::CostMap)?;
        self.planner.validate().map_err(ConfigError::Planner)?;
        self.segmentation
            .validate()
            .map_err(ConfigError::Segmentation)?;
        self.behaviour.validate().map_err(ConfigError::Behaviour)?;
        positive("world_model.period", self.world_model.period)?;
        positive(
            "world_model.max_position_std",
            self.world_model.max_position_std,
        )?;
        positive("world_model.clear_period", self.world_model.clear_period)?;
        let wait = self.world_model.wait_for_way;
        if !(wait.is_finite() && wait >= 0.0) {
            return Err(field(
                "world_model.wait_for_way",
                format!("must be a non-negative number of seconds, got {wait}"),
            ));
        }
        self.world_model
            .update
            .validate()
            .map_err(ConfigError::MapUpdate)?;
        if let LocalizationConfig::MonteCarlo(p) = &self.localization {
            p.validate()
                .map_err(|e| ConfigError::Localization(e.into()))?;
        }
        let c = &self.coded;
        for (name, v) in [
            ("coded.near", c.near),
            ("coded.mid", c.mid),
            ("coded.far", c.far),
            ("coded.sharp_turn", c.sharp_turn),
            ("coded.gentle_turn", c.gentle_turn),
            ("coded.straight_far", c.straight_far),
            ("coded.straight_mid", c.straight_mid),
        ] {
            positive(name, v)?;
        }
        let p = &self.projection;
        if p.horizon.is_some() {
            return Err(field(
                "projection.horizon",
                "is set by the policy's name (--policy proj:K), not in the config",
            ));
        }
        positive("projection.position_tolerance", p.position_tolerance)?;
        positive("projection.heading_tolerance", p.heading_tolerance)?;
        if p.max_nodes == 0 {
            return Err(field("projection.max_nodes", "must be at least 1"));
        }
        Ok(())
    }

    /// Index of the default expansion in [`expansions`](Self::expansions).
    pub fn default_index(&self) -> usize {
        self.expansions
            .iter()
            .position(|&d| d == self.default_expansion)
            .unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        AgentConfig::default().validate().unwrap();
        assert_eq!(AgentConfig::default().default_index(), 0);
    }

    #[test]
    fn bad_fields_are_named() {
        let c = AgentConfig {
            expansions: vec![2.0, 1.0],
            ..AgentConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("expansions"));
        let c = AgentConfig {
            default_expansion: 3.0,
            ..AgentConfig::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("default_expansion")
        );
        let c = AgentConfig {
            control_period: f64::NAN,
            ..AgentConfig::default()
        };
        assert!(c.validate().is_err());
    }

    #[test]
    fn coded_and_projection_settings_are_read_and_checked() {
        let c: AgentConfig =
            serde_json::from_str(r#"{"coded": {"near": 1.0}, "projection": {"max_nodes": 500}}"#)
                .unwrap();
        assert_eq!(c.coded.near, 1.0);
        assert_eq!(c.coded.far, CodedRules::default().far);
        assert_eq!(c.projection.max_nodes, 500);
        c.validate().unwrap();
        let c: AgentConfig = serde_json::from_str(r#"{"projection": {"horizon": 2}}"#).unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("projection.horizon"), "{e}");
        let c: AgentConfig = serde_json::from_str(r#"{"coded": {"mid": -1.0}}"#).unwrap();
        assert!(c.validate().unwrap_err().to_string().contains("coded.mid"));
    }

    #[test]
    fn the_wait_for_a_shut_way_is_read_and_checked() {
        assert_eq!(AgentConfig::default().world_model.wait_for_way, 30.0);
        let c: AgentConfig = toml::from_str("[world_model]\nwait_for_way = 0").unwrap();
        assert_eq!(c.world_model.wait_for_way, 0.0);
        c.validate().unwrap();
        for bad in ["-1", "nan", "inf"] {
            let c: AgentConfig =
                toml::from_str(&format!("[world_model]\nwait_for_way = {bad}")).unwrap();
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains("world_model.wait_for_way"), "{e}");
        }
    }

    #[test]
    fn planner_section_is_read_and_checked() {
        let c: AgentConfig = toml::from_str("").unwrap();
        assert_eq!(c.planner, PolicySolver::ShortestPath);
        let c: AgentConfig = toml::from_str("[planner]\nsolver = \"shortest\"").unwrap();
        assert_eq!(c.planner, PolicySolver::ShortestPath);
        let c: AgentConfig =
            toml::from_str("[planner]\nsolver = \"value-iteration\"\nslip = 0.3").unwrap();
        let PolicySolver::ValueIteration(p) = c.planner else {
            panic!("{:?}", c.planner)
        };
        assert_eq!(p.slip, 0.3);
        assert_eq!(
            p.max_sweeps,
            appeal_mdp::ValueIterationConfig::default().max_sweeps
        );
        c.validate().unwrap();
        let c: AgentConfig =
            toml::from_str("[planner]\nsolver = \"value-iteration\"\nslip = 1.5").unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("planner") && e.contains("slip"), "{e}");
        let e =
            toml::from_str::<AgentConfig>("[planner]\nsolver = \"value-iteration\"\nslipp = 0.1")
                .unwrap_err()
                .to_string();
        assert!(e.contains("slipp"), "{e}");
        assert!(toml::from_str::<AgentConfig>("[planner]\nsolver = \"astar\"").is_err());
    }
}
