//! APPEAL's execution layer (Sections 3 and 4 of the paper).
//!
//! The execution layer decomposes a user's navigation task into tasks the behaviour layer can
//! execute, watches their execution, recovers from failures through alternative expansions, and
//! — the point of APPEAL — projects its own plans with learned models of its actions to pick
//! better intermediate target points while the robot drives.
//!
//! - [`World`]: the static world model of a map (grid, segmentation, cost map, policies per goal).
//! - [`domain`]: the navigation domain — MDPgoto → ApproachPoint (1 m / 2 m / 4 m) → SetTarget,
//!   TurnTo, MoveForward, MoveBackward — on the domain-agnostic HTN executor of `appeal-htn`.
//! - [`expansion`]: expansion policies (DEFAULT, RANDOM; [`coded`] CODED; [`projection`] PROJ(k)).
//! - [`cost_model`]: predicted ApproachPoint durations, learned (model trees) or analytic.
//! - [`projection`]: plan projection — the search over ApproachPoint sequences.
//! - [`errands`]: ordering a set of goals by projected task times (plan projection one level up).
//! - [`features`]: the path features an ApproachPoint's duration is predicted from.
//! - [`Executive`]: the control step — localize, monitor, expand lazily, act, log.
//! - [`run`](run::run): the one loop that ticks the executive against a [`appeal_core::Robot`].
//! - [`log`]: the execution log (one record per ApproachPoint) and task reports.
//! - [`world_model`]: unexpected obstacles from the laser.
//! - [`replan`]: replanning a task's navigation policy around them and around gaps too narrow.
//! - [`localizer`]: the pose-estimate seam: Monte Carlo localization or dead reckoning.

pub mod coded;
pub mod config;
pub mod cost_model;
pub mod domain;
pub mod errands;
pub mod executive;
pub mod expansion;
pub mod features;
pub mod localizer;
pub mod log;
pub mod policies;
pub mod projection;
pub mod replan;
pub mod run;
mod world;
pub mod world_model;

pub use coded::CodedPolicy;
pub use config::{AgentConfig, ConfigError};
pub use cost_model::{AnalyticModel, CostModel, LearnedModel, ModelError};
pub use domain::NavTask;
pub use executive::{ExecEvent, Executive, NavPlan, NavigationTask};
pub use expansion::{
    Candidate, Choice, DefaultPolicy, ExpansionPolicy, PolicyStats, RandomPolicy, Situation,
};
pub use features::{
    FEATURE_COUNT, FEATURE_NAMES, Features, PathIndex, path_features, path_features_between,
};
pub use localizer::{DeadReckoning, LocalizationConfig, Localizer, PoseEstimate};
pub use log::{ApproachRecord, TaskOutcome, TaskReport};
pub use policies::{PolicyError, PolicySpec};
pub use projection::{
    LocalProjector, Projected, ProjectedBy, ProjectionConfig, ProjectionMode, ProjectionPolicy,
    Projector,
};
pub use replan::{ReplanKind, Replanned};
pub use run::{Flow, RunEnd, StepView, run};
pub use world::World;
pub use world_model::WorldModelConfig;
