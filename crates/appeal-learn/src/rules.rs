//! Rules: a model tree read as one `IF … THEN …` rule per leaf, the paper's human-readable
//! form ("14 rules with one to six preconditions").
//!
//! ```text
//! IF NarrowPassageCounter > 12 AND path_length <= 3.4 THEN time = 0.91 * path_length + 1.7  [n=412, rmse=0.8 s]
//! ```
//!
//! Repeated tests of one feature along a path are merged into the tightest bounds, so a rule
//! has at most one lower (`>`) and one upper (`<=`) bound per feature. A [`RuleSet`] is usable
//! on its own: [`RuleSet::to_text`] prints every number in its shortest exact form, and
//! [`RuleSet::parse`] reads that text back into rules that predict bit for bit what the tree
//! predicts (same thresholds, same coefficients, same order of evaluation). A lower bound is
//! tested as `!(x <= t)`, exactly the tree's "go right", so even a NaN input takes the same
//! rule. [`RuleSet::to_text_rounded`] is the short form for people; it is not exact.

use serde::{Deserialize, Serialize};

use crate::linear::LinearModel;
use crate::tree::{ModelTree, Node, bounded};

/// The bounds a rule puts on one feature: `lower < x <= upper` (either may be absent).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    pub feature: usize,
    /// `x > lower`.
    pub lower: Option<f64>,
    /// `x <= upper`.
    pub upper: Option<f64>,
}

impl Condition {
    /// True when `x` meets both bounds (a lower bound as `!(x <= lower)`, like the tree).
    #[inline]
    // `!(v <= l)` on purpose: it is the tree's "go right", true for NaN as well.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn holds(&self, x: &[f64]) -> bool {
        let v = x[self.feature];
        self.lower.is_none_or(|l| !(v <= l)) && self.upper.is_none_or(|u| v <= u)
    }
}

/// How many training examples a leaf had and its error on them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeafStats {
    pub n: usize,
    pub rmse: f64,
}

/// One rule: preconditions, and the linear model that predicts when they hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rule {
    pub conditions: Vec<Condition>,
    pub model: LinearModel,
    pub stats: Option<LeafStats>,
    /// The interval the rule's predictions are clamped into (the tree leaf's bounds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<[f64; 2]>,
}

impl Rule {
    /// True when every precondition holds for `x`.
    pub fn covers(&self, x: &[f64]) -> bool {
        self.conditions.iter().all(|c| c.holds(x))
    }

    /// The number of preconditions as printed (a two-sided bound counts twice).
    pub fn n_preconditions(&self) -> usize {
        self.conditions
            .iter()
            .map(|c| c.lower.is_some() as usize + c.upper.is_some() as usize)
            .sum()
    }
}

/// A model tree as rules, with the feature list the rules index into.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSet {
    pub feature_names: Vec<String>,
    pub target_name: String,
    pub target_unit: Option<String>,
    /// In tree order (left to right); the rules of a tree never overlap.
    pub rules: Vec<Rule>,
}

impl RuleSet {
    /// The prediction of the first rule that covers `x` (features in `feature_names` order);
    /// `None` if no rule does (impossible for a tree's rules, possible for edited ones).
    pub fn predict(&self, x: &[f64]) -> Option<f64> {
        assert_eq!(
            x.len(),
            self.feature_names.len(),
            "RuleSet::predict needs one value per feature"
        );
        self.rules
            .iter()
            .find(|r| r.covers(x))
            .map(|r| bounded(r.model.predict(x), r.bounds))
    }

    /// The rules as exact text (parse it back with [`RuleSet::parse`]).
    pub fn to_text(&self) -> String {
        self.render(None)
    }

    /// The rules with every number rounded to `digits` significant digits (for reading).
    pub fn to_text_rounded(&self, digits: usize) -> String {
        self.render(Some(digits.clamp(1, 17)))
    }

    fn render(&self, digits: Option<usize>) -> String {
        let num = |v: f64| format_number(v, digits);
        let name = |j: usize| quote_name(&self.feature_names[j]);
        let mut out = String::new();
        out.push_str(HEADER);
        out.push('\n');
        out.push_str(&format!("# target: {}\n", quote_name(&self.target_name)));
        if let Some(u) = &self.target_unit {
            out.push_str(&format!("# unit: {u}\n"));
        }
        let feats: Vec<String> = self.feature_names.iter().map(|f| quote_name(f)).collect();
        out.push_str(&format!("# features: {}\n", feats.join(" ")));
        for rule in &self.rules {
            let mut conds = Vec::new();
            for c in &rule.conditions {
                if let Some(l) = c.lower {
                    conds.push(format!("{} > {}", name(c.feature), num(l)));
                }
                if let Some(u) = c.upper {
                    conds.push(format!("{} <= {}", name(c.feature), num(u)));
                }
            }
            let conds = if conds.is_empty() {
                "TRUE".to_string()
            } else {
                conds.join(" AND ")
            };
            let mut rhs = String::new();
            for (k, t) in rule.model.terms.iter().enumerate() {
                let term = format!("{} * {}", num(t.coef.abs()), name(t.feature));
                push_signed(&mut rhs, k == 0, t.coef, &term);
            }
            // A zero intercept is left out (it parses back as +0, the same bits).
            let c = rule.model.intercept;
            if rule.model.terms.is_empty() || c != 0.0 || c.is_sign_negative() {
                push_signed(&mut rhs, rule.model.terms.is_empty(), c, &num(c.abs()));
            }
            out.push_str(&format!(
                "IF {conds} THEN {} = {rhs}",
                quote_name(&self.target_name)
            ));
            if let Some(s) = rule.stats {
                let unit = self
                    .target_unit
                    .as_ref()
                    .map(|u| format!(" {u}"))
                    .unwrap_or_default();
                let bounds = rule
                    .bounds
                    .map(|[lo, hi]| format!(", within={}..{}{unit}", num(lo), num(hi)))
                    .unwrap_or_default();
                out.push_str(&format!(
                    "  [n={}, rmse={}{unit}{bounds}]",
                    s.n,
                    num(s.rmse)
                ));
            }
            out.push('\n');
        }
        out
    }
}

impl std::fmt::Display for RuleSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.to_text())
    }
}

/// The first line of a rules text.
pub(crate) const HEADER: &str = "# appeal model-tree rules, format 1";

/// `a` then ` + b` / ` - b`; the first item carries its own sign.
fn push_signed(out: &mut String, first: bool, value: f64, abs_text: &str) {
    let neg = value.is_sign_negative();
    match (first, neg) {
        (true, false) => out.push_str(abs_text),
        (true, true) => {
            out.push('-');
            out.push_str(abs_text);
        }
        (false, false) => {
            out.push_str(" + ");
            out.push_str(abs_text);
        }
        (false, true) => {
            out.push_str(" - ");
            out.push_str(abs_text);
        }
    }
}

/// The shortest text that reads back as exactly `v` (or `v` rounded to `digits` significant
/// digits); plain decimals for ordinary magnitudes, exponent form for tiny and huge ones.
pub(crate) fn format_number(v: f64, digits: Option<usize>) -> String {
    let v = match digits {
        Some(d) if v.is_finite() => format!("{:.*e}", d - 1, v).parse().unwrap_or(v),
        _ => v,
    };
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Words the rule grammar uses, which a bare name may not be.
const RESERVED: [&str; 10] = ["IF", "AND", "THEN", "TRUE", "=", "*", "+", "-", "<=", ">"];

/// A name as printed in rules: bare when unambiguous, else in double quotes with `\"`, `\\`.
pub(crate) fn quote_name(name: &str) -> String {
    let plain = !name.is_empty()
        && !name
            .chars()
            .any(|c| c.is_whitespace() || c.is_control() || c == '"' || c == '\\')
        && !name.starts_with(['[', '#'])
        && !RESERVED.iter().any(|r| r.eq_ignore_ascii_case(name))
        && name.parse::<f64>().is_err();
    if plain {
        return name.to_string();
    }
    let mut s = String::with_capacity(name.len() + 2);
    s.push('"');
    for c in name.chars() {
        if c == '"' || c == '\\' {
            s.push('\\');
        }
        s.push(c);
    }
    s.push('"');
    s
}

impl ModelTree {
    /// The tree as rules, one per leaf, left to right.
    pub fn rules(&self) -> RuleSet {
        let mut rules = Vec::new();
        let mut path: Vec<Condition> = Vec::new();
        collect(self, 0, &mut path, &mut rules);
        RuleSet {
            feature_names: self.feature_names.clone(),
            target_name: self.target_name.clone(),
            target_unit: self.target_unit.clone(),
            rules,
        }
    }
}

fn collect(tree: &ModelTree, i: usize, path: &mut Vec<Condition>, rules: &mut Vec<Rule>) {
    match &tree.nodes[i] {
        Node::Leaf {
            model,
            n,
            rmse,
            bounds,
        } => rules.push(Rule {
            conditions: path.clone(),
            model: model.clone(),
            stats: Some(LeafStats { n: *n, rmse: *rmse }),
            bounds: *bounds,
        }),
        Node::Split {
            feature,
            threshold,
            left,
            right,
        } => {
            for (child, is_left) in [(*left, true), (*right, false)] {
                let saved = path.clone();
                tighten(path, *feature, *threshold, is_left);
                collect(tree, child, path, rules);
                *path = saved;
            }
        }
    }
}

/// Adds `x <= t` (left) or `x > t` (right) to the path, merged into the feature's bounds.
pub(crate) fn tighten(path: &mut Vec<Condition>, feature: usize, t: f64, upper: bool) {
    let c = match path.iter_mut().find(|c| c.feature == feature) {
        Some(c) => c,
        None => {
            path.push(Condition {
                feature,
                lower: None,
                upper: None,
            });
            path.last_mut().expect("just pushed")
        }
    };
    if upper {
        c.upper = Some(c.upper.map_or(t, |u| u.min(t)));
    } else {
        c.lower = Some(c.lower.map_or(t, |l| l.max(t)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_exactly_and_names_quote_when_needed() {
        for v in [0.1, -2.5, 1e-7, 12.0, 1.5e300, 0.91, -0.0, 123456.789] {
            assert_eq!(
                format_number(v, None).parse::<f64>().unwrap().to_bits(),
                v.to_bits()
            );
        }
        assert_eq!(format_number(12.0, None), "12");
        assert_eq!(format_number(0.912345, Some(2)), "0.91");
        assert_eq!(quote_name("path_length"), "path_length");
        assert_eq!(quote_name("motor=E"), "motor=E");
        assert_eq!(quote_name("a b"), "\"a b\"");
        assert_eq!(quote_name("and"), "\"and\"");
        assert_eq!(quote_name("12"), "\"12\"");
        assert_eq!(quote_name("q\"x"), "\"q\\\"x\"");
    }

    #[test]
    fn repeated_tests_merge_into_the_tightest_bounds() {
        let mut p = Vec::new();
        tighten(&mut p, 0, 5.0, true);
        tighten(&mut p, 1, 1.0, false);
        tighten(&mut p, 0, 3.0, true);
        tighten(&mut p, 0, 1.0, false);
        tighten(&mut p, 0, 2.0, false);
        tighten(&mut p, 0, 4.0, true); // looser than 3: ignored
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].lower, p[0].upper), (Some(2.0), Some(3.0)));
        assert_eq!((p[1].lower, p[1].upper), (Some(1.0), None));
    }
}
