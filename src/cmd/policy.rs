//! Building an expansion policy from its command-line name and an optional model file.

use anyhow::Context;
use appeal_agent::{
    CostModel, ExpansionPolicy, LearnedModel, PolicySpec, ProjectionMode, Projector,
};
use appeal_lab::Scenario;
use std::path::Path;
use std::sync::Arc;

/// Loads a learned cost model file.
pub fn load_model(path: &Path) -> anyhow::Result<Arc<dyn CostModel>> {
    let model = LearnedModel::load(path)
        .with_context(|| format!("cannot use {} as a cost model", path.display()))?;
    Ok(Arc::new(model))
}

/// The policy named `spec` (its model loaded from `model` when it needs one), its projection
/// searches run by `projector` when given (`run --projection remote`), else in this process.
pub fn build_with(
    spec: &PolicySpec,
    model: Option<&Path>,
    scenario: &Scenario,
    seed: u64,
    mode: ProjectionMode,
    projector: Option<Box<dyn Projector>>,
) -> anyhow::Result<Box<dyn ExpansionPolicy>> {
    let model = if spec.needs_model() {
        model.map(load_model).transpose()?
    } else {
        if model.is_some() {
            eprintln!("note: {spec} does not use --model; ignoring it");
        }
        None
    };
    Ok(spec.build_with(&scenario.world, seed, model, mode, projector)?)
}
