//! Where a projection search runs: the seam between the projecting policy and the search.
//!
//! A [`ProjectionPolicy`](super::ProjectionPolicy) asks its [`Projector`] for each decision. The
//! default, [`LocalProjector`], runs [`project`] in this process. Another implementation may
//! send the same problem elsewhere (appeal-zenoh's remote projection service) and answer from
//! there, falling back to the local search when no answer comes in time; it says which with
//! [`Projected::by`] so runs can count remote answers and fallbacks. Whatever the backend, the
//! answer for a problem must be the one [`project`] gives: the backend decides where the search
//! runs, never what it finds.

use super::search::{ProjectionProblem, ProjectionResult, project};

/// Who answered a projection request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProjectedBy {
    /// The search ran in this process (the only answer [`LocalProjector`] gives).
    Local,
    /// A remote service answered in time.
    Remote,
    /// The remote service did not answer in time (or answered with an error); the search ran
    /// here instead.
    Fallback,
}

/// A projection backend's answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Projected {
    /// What [`project`] finds for the problem (`None` when it finds nothing).
    pub result: Option<ProjectionResult>,
    pub by: ProjectedBy,
}

/// Runs projection searches for a projecting policy.
pub trait Projector: Send {
    /// The answer to `problem`, equal to [`project`]`(problem)`.
    fn project(&mut self, problem: &ProjectionProblem<'_>) -> Projected;
}

/// The search in this process: [`project`] itself.
#[derive(Clone, Copy, Debug, Default)]
pub struct LocalProjector;

impl Projector for LocalProjector {
    fn project(&mut self, problem: &ProjectionProblem<'_>) -> Projected {
        Projected {
            result: project(problem),
            by: ProjectedBy::Local,
        }
    }
}
