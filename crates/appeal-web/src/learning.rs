//! The seam for a robot that learns while it works (`appeal serve --learn online`).
//!
//! Learning online lives in `appeal-lab` (an experiment crate, above this one): the learner is
//! an expansion policy that decides, collects its examples and refits its model. This crate
//! must not depend on it, so it asks for what it needs through [`Learning`], which the binary
//! implements: the policies (at start and from the page's menu) come from the learner instead
//! of [`crate::make_policy`], the simulation thread tells it when a task ended (so the
//! examples are saved as the robot goes) and shows its status line to viewers.

use crate::policy::PolicyContext;
use appeal_agent::{ExpansionPolicy, PolicySpec};

/// A robot that learns while it works. Shared by the handlers (which build policies) and the
/// simulation thread (which tells it about tasks and shows its status).
pub trait Learning: Send + Sync {
    /// The policy that decides while the robot learns, for `spec` (at start and from the
    /// page's menu; the name is already parsed, unknown names refused as without learning).
    /// The error is shown to the viewer as it is.
    fn policy(
        &self,
        spec: PolicySpec,
        ctx: &PolicyContext<'_>,
    ) -> Result<Box<dyn ExpansionPolicy>, String>;

    /// After every task that ended (and once when the simulation stops): persist what was
    /// learned. An error is shown on the page and the robot keeps working, so this must not
    /// lose what it could not save: the next call tries again.
    fn task_ended(&self) -> Result<(), String>;

    /// One line for the page, e.g. "learning online: 412 examples (+212), model from 400
    /// examples, 3 refits, 9 of 96 decisions explored".
    fn status(&self) -> String;
}
