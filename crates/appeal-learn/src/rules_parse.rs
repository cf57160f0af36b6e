//! Reading rules text back: the grammar [`RuleSet::to_text`] writes.
//!
//! ```text
//! # appeal model-tree rules, format 1
//! # target: NAME          # unit: UNIT (optional)        # features: NAME NAME …
//! IF (TRUE | NAME (<= | >) NUMBER (AND NAME (<= | >) NUMBER)*) THEN NAME = EXPR  [n=N, rmse=NUMBER UNIT?]
//! EXPR := NUMBER [* NAME] ((+ | -) NUMBER [* NAME])*
//! ```
//! Names are bare words or double-quoted strings (`\"`, `\\` escapes). Other `#` lines and
//! blank lines are ignored; the statistics in brackets are optional. Errors give the line.

use crate::error::LearnError;
use crate::linear::{LinearModel, Term};
use crate::rules::{HEADER, LeafStats, Rule, RuleSet, tighten};

#[derive(Debug)]
struct Token {
    text: String,
    quoted: bool,
    /// Byte offset in the line.
    at: usize,
}

impl RuleSet {
    /// Parses rules text (see the module docs of `rules_parse`): the `# target:` and
    /// `# features:` header lines, then one `IF … THEN …` line per rule.
    pub fn parse(text: &str) -> Result<RuleSet, LearnError> {
        let mut target: Option<String> = None;
        let mut unit: Option<String> = None;
        let mut features: Option<Vec<String>> = None;
        let mut rules = Vec::new();
        let mut saw_header = false;
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let err = |message: String| LearnError::Rules { line, message };
            let s = raw.trim();
            if s.is_empty() {
                continue;
            }
            if s == HEADER {
                saw_header = true;
                continue;
            }
            if let Some(rest) = s.strip_prefix('#') {
                let rest = rest.trim();
                if let Some(v) = rest.strip_prefix("target:") {
                    let toks = tokenize(v).map_err(err)?;
                    match toks.as_slice() {
                        [t] => target = Some(t.text.clone()),
                        _ => return Err(err("`# target:` needs exactly one name".into())),
                    }
                } else if let Some(v) = rest.strip_prefix("unit:") {
                    unit = Some(v.trim().to_string()).filter(|u| !u.is_empty());
                } else if let Some(v) = rest.strip_prefix("features:") {
                    features = Some(
                        tokenize(v)
                            .map_err(err)?
                            .into_iter()
                            .map(|t| t.text)
                            .collect(),
                    );
                }
                continue;
            }
            let (Some(target), Some(features)) = (&target, &features) else {
                return Err(err(
                    "a rule before the `# target:` and `# features:` lines; rules text starts with them".into(),
                ));
            };
            rules.push(parse_rule(s, target, features).map_err(err)?);
        }
        let (Some(target_name), Some(feature_names)) = (target, features) else {
            return Err(LearnError::Rules {
                line: text.lines().count().max(1),
                message: if saw_header {
                    "the `# target:` or `# features:` line is missing".into()
                } else {
                    "not rules text: the `# target:` and `# features:` lines are missing".into()
                },
            });
        };
        Ok(RuleSet {
            feature_names,
            target_name,
            target_unit: unit,
            rules,
        })
    }
}

fn parse_rule(s: &str, target: &str, features: &[String]) -> Result<Rule, String> {
    let toks = tokenize(s)?;
    let mut p = Parser { toks: &toks, i: 0 };
    p.keyword("IF")?;
    let mut conditions = Vec::new();
    if p.peek_bare("TRUE") {
        p.i += 1;
    } else {
        loop {
            let f = p.feature(features)?;
            let op = p.next("`<=` or `>`")?;
            let upper = match (op.quoted, op.text.as_str()) {
                (false, "<=") => true,
                (false, ">") => false,
                _ => {
                    return Err(format!(
                        "expected `<=` or `>` after a feature, found `{}`",
                        op.text
                    ));
                }
            };
            let t = p.number()?;
            tighten(&mut conditions, f, t, upper);
            if p.peek_bare("AND") {
                p.i += 1;
            } else {
                break;
            }
        }
    }
    p.keyword("THEN")?;
    let name = p.next("the target name")?;
    if name.text != target {
        return Err(format!(
            "the rule predicts `{}` but the target is `{target}`",
            name.text
        ));
    }
    p.keyword("=")?;
    let mut intercept: Option<f64> = None;
    let mut terms = Vec::new();
    let mut sign = 1.0;
    loop {
        let v = sign * p.number()?;
        if p.peek_bare("*") {
            p.i += 1;
            let f = p.feature(features)?;
            if terms.iter().any(|t: &Term| t.feature == f) {
                return Err(format!("`{}` appears twice in the model", features[f]));
            }
            terms.push(Term {
                feature: f,
                coef: v,
            });
        } else if intercept.replace(v).is_some() {
            return Err("the model has two constant terms".into());
        }
        if p.peek_bare("+") {
            sign = 1.0;
        } else if p.peek_bare("-") {
            sign = -1.0;
        } else {
            break;
        }
        p.i += 1;
    }
    let (stats, bounds) = match p.toks.get(p.i) {
        None => (None, None),
        Some(t) if !t.quoted && t.text.starts_with('[') => {
            let (stats, bounds) = parse_stats(&s[t.at..])?;
            (Some(stats), bounds)
        }
        Some(t) => return Err(format!("unexpected `{}` after the model", t.text)),
    };
    Ok(Rule {
        conditions,
        model: LinearModel {
            intercept: intercept.unwrap_or(0.0),
            terms,
        },
        stats,
        bounds,
    })
}

/// `[n=412, rmse=0.8 s]` or `[n=412, rmse=0.8 s, within=0.5..13.5 s]` (the unit is optional
/// and not checked).
fn parse_stats(s: &str) -> Result<(LeafStats, Option<[f64; 2]>), String> {
    let bad = || {
        format!(
            "expected `[n=COUNT, rmse=NUMBER]` or `[n=COUNT, rmse=NUMBER, within=LOW..HIGH]`, found `{s}`"
        )
    };
    let inner = s
        .trim()
        .strip_prefix('[')
        .and_then(|x| x.strip_suffix(']'))
        .ok_or_else(bad)?;
    let mut parts = inner.split(',');
    let (Some(n), Some(rmse)) = (parts.next(), parts.next()) else {
        return Err(bad());
    };
    let n = n
        .trim()
        .strip_prefix("n=")
        .and_then(|v| v.parse().ok())
        .ok_or_else(bad)?;
    let rmse = rmse.trim().strip_prefix("rmse=").ok_or_else(bad)?;
    let rmse = rmse
        .split_whitespace()
        .next()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .ok_or_else(bad)?;
    let bounds = match parts.next() {
        None => None,
        Some(w) => {
            let (lo, hi) = w
                .trim()
                .strip_prefix("within=")
                .and_then(|v| v.split_once(".."))
                .ok_or_else(bad)?;
            // The number, then the unit if any.
            let num = |v: &str| {
                v.split_whitespace()
                    .next()
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
            };
            match (num(lo), num(hi)) {
                (Some(lo), Some(hi)) if lo <= hi => Some([lo, hi]),
                _ => return Err(bad()),
            }
        }
    };
    if parts.next().is_some() {
        return Err(bad());
    }
    Ok((LeafStats { n, rmse }, bounds))
}

struct Parser<'a> {
    toks: &'a [Token],
    i: usize,
}

impl Parser<'_> {
    fn next(&mut self, what: &str) -> Result<&Token, String> {
        let t = self
            .toks
            .get(self.i)
            .ok_or_else(|| format!("the line ends where {what} is expected"))?;
        self.i += 1;
        Ok(t)
    }

    fn peek_bare(&self, word: &str) -> bool {
        self.toks
            .get(self.i)
            .is_some_and(|t| !t.quoted && t.text.eq_ignore_ascii_case(word))
    }

    fn keyword(&mut self, word: &str) -> Result<(), String> {
        let t = self.next(&format!("`{word}`"))?;
        if t.quoted || !t.text.eq_ignore_ascii_case(word) {
            return Err(format!("expected `{word}`, found `{}`", t.text));
        }
        Ok(())
    }

    fn number(&mut self) -> Result<f64, String> {
        let t = self.next("a number")?;
        match t.text.parse::<f64>() {
            Ok(v) if !t.quoted && v.is_finite() => Ok(v),
            _ => Err(format!("expected a finite number, found `{}`", t.text)),
        }
    }

    fn feature(&mut self, features: &[String]) -> Result<usize, String> {
        let t = self.next("a feature name")?;
        features.iter().position(|f| *f == t.text).ok_or_else(|| {
            format!(
                "`{}` is not one of the features listed in `# features:`",
                t.text
            )
        })
    }
}

/// Splits on whitespace; a token starting with `"` runs to the closing quote.
fn tokenize(s: &str) -> Result<Vec<Token>, String> {
    let mut toks = Vec::new();
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if b[i] == b'"' {
            let mut text = String::new();
            let mut chars = s[i + 1..].char_indices();
            let mut end = None;
            while let Some((k, c)) = chars.next() {
                match c {
                    '\\' => match chars.next() {
                        Some((_, e)) => text.push(e),
                        None => break,
                    },
                    '"' => {
                        end = Some(i + 1 + k + 1);
                        break;
                    }
                    c => text.push(c),
                }
            }
            let Some(e) = end else {
                return Err(format!(
                    "unterminated quoted name starting `{}`",
                    &s[start..]
                ));
            };
            toks.push(Token {
                text,
                quoted: true,
                at: start,
            });
            i = e;
        } else {
            while i < b.len() && !b[i].is_ascii_whitespace() {
                i += 1;
            }
            toks.push(Token {
                text: s[start..i].to_string(),
                quoted: false,
                at: start,
            });
        }
    }
    Ok(toks)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "# appeal model-tree rules, format 1\n# target: time\n# unit: s\n# features: NarrowPassageCounter path_length \"a b\"\nIF NarrowPassageCounter > 12 AND path_length <= 3.4 THEN time = 0.91 * path_length + 1.7  [n=412, rmse=0.8 s]\nIF NarrowPassageCounter <= 12 THEN time = -2 * \"a b\" - 0.5 * path_length - 3\nIF NarrowPassageCounter > 12 AND path_length > 3.4 THEN time = 4\n";

    #[test]
    fn parses_the_paper_style_rule() {
        let rs = RuleSet::parse(TEXT).unwrap();
        assert_eq!(
            rs.feature_names,
            ["NarrowPassageCounter", "path_length", "a b"]
        );
        assert_eq!(rs.target_unit.as_deref(), Some("s"));
        assert_eq!(rs.rules.len(), 3);
        let r = &rs.rules[0];
        assert_eq!(r.stats, Some(LeafStats { n: 412, rmse: 0.8 }));
        assert_eq!(r.n_preconditions(), 2);
        assert_eq!(rs.predict(&[13.0, 2.0, 0.0]), Some(0.91 * 2.0 + 1.7));
        assert_eq!(
            rs.predict(&[1.0, 2.0, 1.0]),
            Some(-3.0 + -2.0 * 1.0 + -0.5 * 2.0)
        );
        assert_eq!(rs.predict(&[13.0, 5.0, 1.0]), Some(4.0));
        // Printing and parsing again gives the same rules.
        assert_eq!(RuleSet::parse(&rs.to_text()).unwrap(), rs);
    }

    #[test]
    fn errors_name_the_line() {
        let bad = TEXT.replace("<= 3.4 THEN", "< 3.4 THEN");
        let e = RuleSet::parse(&bad).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("`<=` or `>`"), "{e}");
        let bad = TEXT.replace("* path_length + 1.7", "* speed + 1.7");
        let e = RuleSet::parse(&bad).unwrap_err().to_string();
        assert!(e.contains("`speed` is not one of the features"), "{e}");
        let bad = TEXT.replace("THEN time =", "THEN duration =");
        assert!(
            RuleSet::parse(&bad)
                .unwrap_err()
                .to_string()
                .contains("target is `time`")
        );
        assert!(RuleSet::parse("IF TRUE THEN y = 1\n").is_err());
        assert!(RuleSet::parse("").is_err());
        // Leaf bounds: read back, and refused the wrong way round.
        let within = TEXT.replace(
            "[n=412, rmse=0.8 s]",
            "[n=412, rmse=0.8 s, within=0.5..13.5 s]",
        );
        let rs = RuleSet::parse(&within).unwrap();
        assert_eq!(rs.rules[0].bounds, Some([0.5, 13.5]));
        assert_eq!(rs.rules[1].bounds, None);
        let bad = TEXT.replace("[n=412, rmse=0.8 s]", "[n=412, rmse=0.8 s, within=9..1]");
        assert!(
            RuleSet::parse(&bad)
                .unwrap_err()
                .to_string()
                .contains("within=LOW..HIGH")
        );
        let bad = TEXT.replace("[n=412, rmse=0.8 s]", "[n=x]");
        assert!(
            RuleSet::parse(&bad)
                .unwrap_err()
                .to_string()
                .contains("n=COUNT")
        );
        let bad = TEXT.replace("\"a b\"\n", "\"a b\n");
        assert!(
            RuleSet::parse(&bad)
                .unwrap_err()
                .to_string()
                .contains("unterminated")
        );
    }
}
