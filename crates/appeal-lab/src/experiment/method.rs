//! A method an experiment compares: an expansion policy, and whether it learns while it works.
//!
//! `evaluate.methods` names them as every command's `--policy` does (`default`, `coded`,
//! `proj:1`, `proj`, `proj:async`, …) and a policy followed by `:online` (`proj:online`,
//! `proj:1:online`) is that policy learning online ([`crate::online`]): each evaluation run is a
//! robot that starts from the examples `[online] start` says (none, by default) and learns from
//! every ApproachPoint of its own tour, refitting its model as it drives. Its tasks are compared
//! with the other methods' like any method's; the runs stay independent, so shards, checkpoints
//! and `--resume` treat them as any other run.

use appeal_agent::{PolicySpec, policies::UnknownPolicy};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// An expansion policy, learning online or not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Method {
    pub policy: PolicySpec,
    /// Learns while it works (`:online`).
    pub online: bool,
}

impl Method {
    /// `policy`, not learning.
    pub const fn fixed(policy: PolicySpec) -> Self {
        Method {
            policy,
            online: false,
        }
    }

    /// Whether it needs the experiment's learned model: a projecting policy that does not learn
    /// its own.
    pub fn needs_model(&self) -> bool {
        self.policy.needs_model() && !self.online
    }
}

impl From<PolicySpec> for Method {
    fn from(policy: PolicySpec) -> Self {
        Method::fixed(policy)
    }
}

/// A method name that is not one.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("{0}; a policy may end in `:online` to learn while it works (e.g. proj:online)")]
pub struct UnknownMethod(pub UnknownPolicy);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        let (name, online) = match lower
            .strip_suffix(":online")
            .or_else(|| lower.strip_suffix("-online"))
        {
            Some(base) => (base, true),
            None => (lower.as_str(), false),
        };
        let policy = name
            .parse::<PolicySpec>()
            .map_err(|_| UnknownMethod(UnknownPolicy(s.to_owned())))?;
        Ok(Method { policy, online })
    }
}

impl TryFrom<String> for Method {
    type Error = UnknownMethod;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<Method> for String {
    fn from(m: Method) -> String {
        let base = String::from(m.policy);
        if m.online {
            format!("{base}:online")
        } else {
            base
        }
    }
}

impl fmt::Display for Method {
    /// The paper's names, and `-ONLINE` for a learning one: `PROJ-ONLINE`, as the learner calls
    /// itself in execution logs.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.online {
            write!(f, "{}-ONLINE", self.policy)
        } else {
            write!(f, "{}", self.policy)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_ones_say_what_is_expected() {
        for (text, shown) in [
            ("default", "DEFAULT"),
            ("proj:1", "PROJ(1)"),
            ("proj:online", "PROJ-ONLINE"),
            ("PROJ:1:online", "PROJ(1)-ONLINE"),
            ("proj-online", "PROJ-ONLINE"),
            ("coded:online", "CODED-ONLINE"),
        ] {
            let m: Method = text.parse().unwrap();
            assert_eq!(m.to_string(), shown);
            assert_eq!(String::from(m).parse::<Method>().unwrap(), m, "{text}");
        }
        let m: Method = "proj:online".parse().unwrap();
        assert!(m.online && !m.needs_model());
        assert!(Method::fixed(PolicySpec::Proj(None)).needs_model());
        let e = "fast:online".parse::<Method>().unwrap_err().to_string();
        assert!(
            e.contains("`fast:online`") && e.contains("proj:online"),
            "{e}"
        );
        assert!("online".parse::<Method>().is_err());
    }
}
