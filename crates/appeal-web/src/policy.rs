//! Expansion policies by name for the page: `appeal serve --policy` and the page's policy menu.
//!
//! The names are the execution layer's [`PolicySpec`]: `default`, `random`, `coded`, `proj`
//! (unlimited horizon), `proj:K` or `PROJ(K)`. Projecting policies need a learned model
//! (`--model model.json`). A policy the execution layer cannot build yet is refused with its
//! reason rather than silently replaced by another.

use appeal_agent::{CostModel, ExpansionPolicy, PolicySpec, ProjectionMode, World};
use std::sync::Arc;

/// The policy names the page offers, in menu order.
pub const POLICY_CHOICES: [&str; 5] = ["default", "random", "coded", "proj:1", "proj"];

/// What a policy may need besides its name.
#[derive(Clone, Copy)]
pub struct PolicyContext<'a> {
    /// The world model (its configuration says which expansion is the default; PROJ's worker
    /// thread plans on it).
    pub world: &'a Arc<World>,
    /// Seed of RANDOM's stream.
    pub seed: u64,
    /// The cost model for PROJ (`--model model.json`).
    pub model: Option<&'a Arc<dyn CostModel>>,
    /// Whether PROJ projects synchronously at each expansion or on a worker thread.
    pub mode: ProjectionMode,
}

/// The expansion policy called `name`, with the reasons a viewer can act on when it cannot be
/// built. Like every command's `--policy`, it ends in [`PolicySpec::build`].
pub fn make_policy(
    name: &str,
    ctx: &PolicyContext<'_>,
) -> Result<Box<dyn ExpansionPolicy>, String> {
    let spec = parse_policy(name)?;
    if spec.needs_model() && ctx.model.is_none() {
        return Err(format!(
            "{spec} needs a learned cost model: start the server with --model model.json (made by `appeal learn`)"
        ));
    }
    spec.build(ctx.world, ctx.seed, ctx.model.cloned(), ctx.mode)
        .map_err(|e| e.to_string())
}

/// The policy called `name`, or why there is none (quoting at most a short, printable part of
/// what a viewer sent).
pub fn parse_policy(name: &str) -> Result<PolicySpec, String> {
    name.parse()
        .map_err(|e: appeal_agent::policies::UnknownPolicy| {
            e.to_string()
                .replace(&e.0, &crate::protocol::truncate(&e.0, 40))
        })
}

/// The policy `name` as the server builds it: through `learning` when the robot learns while
/// it works, else [`make_policy`]. Unknown names are refused alike either way.
pub(crate) fn server_policy(
    name: &str,
    ctx: &PolicyContext<'_>,
    learning: Option<&dyn crate::Learning>,
) -> Result<Box<dyn ExpansionPolicy>, String> {
    match learning {
        Some(l) => l.policy(parse_policy(name)?, ctx),
        None => make_policy(name, ctx),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_and_random_are_made_and_the_rest_explained() {
        let grid = appeal_map::OccupancyGrid::filled(
            40,
            40,
            0.1,
            appeal_core::Pose2::IDENTITY,
            appeal_map::Occupancy::Free,
        );
        let world = Arc::new(World::new(grid, appeal_agent::AgentConfig::default()).unwrap());
        let ctx = PolicyContext {
            world: &world,
            seed: 1,
            model: None,
            mode: ProjectionMode::Synchronous,
        };
        assert_eq!(make_policy("default", &ctx).unwrap().name(), "DEFAULT");
        assert_eq!(make_policy("Random", &ctx).unwrap().name(), "RANDOM");
        assert!(
            make_policy("proj:2", &ctx)
                .err()
                .unwrap()
                .contains("--model")
        );
        let e = make_policy(&"fastest".repeat(20), &ctx).err().unwrap();
        assert!(
            e.contains("unknown expansion policy") && e.len() < 200,
            "{e}"
        );
        assert_eq!(make_policy("coded", &ctx).unwrap().name(), "CODED");
        let model: Arc<dyn CostModel> = Arc::new(appeal_agent::AnalyticModel::default());
        let with_model = PolicyContext {
            model: Some(&model),
            ..ctx
        };
        assert_eq!(
            make_policy("proj:1", &with_model).unwrap().name(),
            "PROJ(1)"
        );
        for name in POLICY_CHOICES {
            assert!(name.parse::<PolicySpec>().is_ok(), "{name}");
        }
    }
}
