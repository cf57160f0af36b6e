//! Expansion policies by name, as users write them on the command line and in experiment files.
//!
//! `default`, `random`, `coded`, `proj` (no horizon) and `proj:K` (horizon K); `proj:async` and
//! `proj:K:async` project while the robot drives (deterministic in robot time, see
//! [`ProjectionMode::Background`]).

use crate::coded::CodedPolicy;
use crate::config::AgentConfig;
use crate::cost_model::CostModel;
use crate::expansion::{DefaultPolicy, ExpansionPolicy, RandomPolicy};
use crate::projection::{ProjectionConfig, ProjectionMode, ProjectionPolicy, Projector};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use thiserror::Error;

/// Which expansion policy to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum PolicySpec {
    /// The default expansion every time (the paper's DEFAULT).
    Default,
    /// Uniform over the expansions (for collecting training data).
    Random,
    /// Hand-written transformation rules (the paper's CODED).
    Coded,
    /// Plan projection with a learned cost model; `None` = no horizon (PROJ), `Some(k)` = PROJ(k).
    Proj(Option<u32>),
    /// The same, projecting while the robot drives and swapping the running ApproachPoint when a
    /// better plan is found (`proj:async`, `proj:K:async`).
    ProjAsync(Option<u32>),
}

/// A policy name that is not one of the known ones.
#[derive(Debug, Error, PartialEq, Eq)]
#[error(
    "unknown expansion policy `{0}`: expected default, random, coded, proj, proj:K, proj:async or proj:K:async (K a whole number)"
)]
pub struct UnknownPolicy(pub String);

impl FromStr for PolicySpec {
    type Err = UnknownPolicy;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        if let Some(sync) = lower
            .strip_suffix(":async")
            .or_else(|| lower.strip_suffix("-async"))
        {
            return match sync.parse::<PolicySpec>() {
                Ok(PolicySpec::Proj(k)) => Ok(PolicySpec::ProjAsync(k)),
                _ => Err(UnknownPolicy(s.to_owned())),
            };
        }
        match lower.as_str() {
            "default" => Ok(PolicySpec::Default),
            "random" => Ok(PolicySpec::Random),
            "coded" => Ok(PolicySpec::Coded),
            "proj" => Ok(PolicySpec::Proj(None)),
            _ => {
                let k = lower
                    .strip_prefix("proj:")
                    .or_else(|| {
                        lower
                            .strip_prefix("proj(")
                            .and_then(|r| r.strip_suffix(')'))
                    })
                    .and_then(|k| k.parse::<u32>().ok());
                k.map(|k| PolicySpec::Proj(Some(k)))
                    .ok_or_else(|| UnknownPolicy(s.to_owned()))
            }
        }
    }
}

impl TryFrom<String> for PolicySpec {
    type Error = UnknownPolicy;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<PolicySpec> for String {
    fn from(p: PolicySpec) -> String {
        match p {
            PolicySpec::ProjAsync(k) => format!("{}:async", String::from(PolicySpec::Proj(k))),
            _ => p
                .to_string()
                .to_ascii_lowercase()
                .replace('(', ":")
                .replace(')', ""),
        }
    }
}

impl fmt::Display for PolicySpec {
    /// The paper's names: DEFAULT, RANDOM, CODED, PROJ, PROJ(k).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PolicySpec::Default => f.write_str("DEFAULT"),
            PolicySpec::Random => f.write_str("RANDOM"),
            PolicySpec::Coded => f.write_str("CODED"),
            PolicySpec::Proj(None) => f.write_str("PROJ"),
            PolicySpec::Proj(Some(k)) => write!(f, "PROJ({k})"),
            PolicySpec::ProjAsync(k) => write!(f, "{}-ASYNC", PolicySpec::Proj(*k)),
        }
    }
}

/// Why a policy could not be built.
#[derive(Debug, Error)]
pub enum PolicyError {
    #[error("{0} needs a learned cost model: pass --model MODEL.json (made by `appeal learn`)")]
    NeedsModel(PolicySpec),
    #[error("cannot start the projection worker thread: {0}")]
    Worker(#[from] std::io::Error),
}

impl PolicySpec {
    /// Whether the policy needs a learned cost model.
    pub fn needs_model(&self) -> bool {
        matches!(self, PolicySpec::Proj(_) | PolicySpec::ProjAsync(_))
    }

    /// Builds the policy. `seed` feeds RANDOM; `model` and `mode` serve PROJ (PROJ-ASYNC is always
    /// [`ProjectionMode::Background`]).
    pub fn build(
        &self,
        world: &Arc<World>,
        seed: u64,
        model: Option<Arc<dyn CostModel>>,
        mode: ProjectionMode,
    ) -> Result<Box<dyn ExpansionPolicy>, PolicyError> {
        self.build_with(world, seed, model, mode, None)
    }

    /// [`PolicySpec::build`] with PROJ's synchronous searches run by `projector` (a remote
    /// service) instead of in this process; ignored by the policies that do not project.
    pub fn build_with(
        &self,
        world: &Arc<World>,
        seed: u64,
        model: Option<Arc<dyn CostModel>>,
        mode: ProjectionMode,
        projector: Option<Box<dyn Projector>>,
    ) -> Result<Box<dyn ExpansionPolicy>, PolicyError> {
        let config: &AgentConfig = world.config();
        match self {
            PolicySpec::Default => Ok(Box::new(DefaultPolicy::new(config.default_index()))),
            PolicySpec::Random => Ok(Box::new(RandomPolicy::new(seed))),
            PolicySpec::Coded => Ok(Box::new(CodedPolicy::new(config.coded))),
            PolicySpec::Proj(horizon) | PolicySpec::ProjAsync(horizon) => {
                let model = model.ok_or(PolicyError::NeedsModel(*self))?;
                let config = ProjectionConfig {
                    horizon: *horizon,
                    ..config.projection
                };
                let mode = match self {
                    PolicySpec::ProjAsync(_) => ProjectionMode::Background,
                    _ => mode,
                };
                let policy = ProjectionPolicy::new(model, config, mode, world)?;
                Ok(Box::new(match projector {
                    Some(p) => policy.with_projector(p),
                    None => policy,
                }))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in [
            "default",
            "random",
            "coded",
            "proj",
            "proj:1",
            "proj:12",
            "proj:async",
            "proj:1:async",
        ] {
            let p: PolicySpec = s.parse().unwrap();
            assert_eq!(String::from(p), s);
        }
        assert_eq!(
            "PROJ(3)".parse::<PolicySpec>().unwrap(),
            PolicySpec::Proj(Some(3))
        );
        assert!("proj:x".parse::<PolicySpec>().is_err());
        assert_eq!(
            "PROJ(1)-ASYNC".parse::<PolicySpec>().unwrap(),
            PolicySpec::ProjAsync(Some(1))
        );
        assert_eq!(PolicySpec::ProjAsync(None).to_string(), "PROJ-ASYNC");
        assert!("coded:async".parse::<PolicySpec>().is_err());
        assert!(
            "fast"
                .parse::<PolicySpec>()
                .unwrap_err()
                .to_string()
                .contains("default")
        );
    }
}
