//! Model files: a fitted tree as versioned JSON.
//!
//! ```json
//! {"format": "appeal-model-tree", "version": 1, "target": "time", "target_unit": "s",
//!  "features": ["path_length", …], "params": {…}, "summary": {…}, "nodes": [{"kind": "split", …}, …]}
//! ```
//! Floats are written with `serde_json`'s `float_roundtrip`, so a loaded model predicts bit for
//! bit what the saved one did. Loading checks, in order: JSON syntax (a truncated file fails
//! here), the format name, the version, the structure (unknown fields are errors), and that
//! the nodes form one tree over the listed features (every child after its parent, every node
//! reached once, feature indices in range) and, when the file has `intervals`, that their levels
//! increase in (0, 1) with one finite lower ≤ upper quantile pair each. Only then is it a `ModelTree`, so `predict` on a
//! loaded model can neither loop nor index out of bounds.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::LearnError;
use crate::interval::Intervals;
use crate::params::ModelTreeParams;
use crate::tree::{FitSummary, ModelTree, Node};

/// The `format` field of every model file.
pub const MODEL_FORMAT: &str = "appeal-model-tree";
/// The model-file version this build writes and reads.
pub const MODEL_VERSION: u64 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileV1 {
    format: String,
    version: u64,
    target: String,
    target_unit: Option<String>,
    features: Vec<String>,
    params: ModelTreeParams,
    summary: FitSummary,
    nodes: Vec<Node>,
    /// Split-conformal intervals (absent in files written before them: no intervals claimed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    intervals: Option<Intervals>,
}

impl ModelTree {
    /// The model as JSON text (pretty-printed).
    pub fn to_json(&self) -> String {
        let file = FileV1 {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            target: self.target_name.clone(),
            target_unit: self.target_unit.clone(),
            features: self.feature_names.clone(),
            params: self.params.clone(),
            summary: self.summary.clone(),
            nodes: self.nodes.clone(),
            intervals: self.intervals.clone(),
        };
        let mut s = serde_json::to_string_pretty(&file).expect("a model tree serialises");
        s.push('\n');
        s
    }

    /// Reads a model from JSON text; `file` names it in errors.
    pub fn from_json(text: &str, file: &str) -> Result<ModelTree, LearnError> {
        let bad = |message: String| LearnError::ModelFile {
            file: file.to_string(),
            message,
        };
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            bad(if e.is_eof() {
                format!("the file ends early (truncated?): {e}")
            } else {
                e.to_string()
            })
        })?;
        let format = value.get("format").and_then(|f| f.as_str());
        if format != Some(MODEL_FORMAT) {
            return Err(LearnError::ModelVersion {
                file: file.to_string(),
                message: match format {
                    Some(f) => format!("a `{f}` file, not an appeal model tree (`{MODEL_FORMAT}`)"),
                    None => format!(
                        "not an appeal model tree: the `\"format\": \"{MODEL_FORMAT}\"` field is missing"
                    ),
                },
            });
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(MODEL_VERSION) => {}
            Some(v) => {
                return Err(LearnError::ModelVersion {
                    file: file.to_string(),
                    message: format!(
                        "model-file version {v}, but this build of appeal reads version {MODEL_VERSION}; {}",
                        if v > MODEL_VERSION {
                            "use a newer appeal"
                        } else {
                            "retrain the model"
                        }
                    ),
                });
            }
            None => {
                return Err(LearnError::ModelVersion {
                    file: file.to_string(),
                    message: "the `version` field is missing or not a whole number".into(),
                });
            }
        }
        let f: FileV1 = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
        validate(&f.nodes, f.features.len()).map_err(bad)?;
        if let Some(iv) = &f.intervals {
            iv.validate().map_err(bad)?;
        }
        let mut seen = std::collections::HashSet::new();
        for name in f.features.iter().chain(std::iter::once(&f.target)) {
            if name.is_empty() || !seen.insert(name.as_str()) {
                return Err(bad(format!(
                    "the column name `{name}` is empty or repeated"
                )));
            }
        }
        Ok(ModelTree {
            feature_names: f.features,
            target_name: f.target,
            target_unit: f.target_unit,
            params: f.params,
            nodes: f.nodes,
            summary: f.summary,
            intervals: f.intervals,
        })
    }

    /// Writes the model to `path`; refuses to replace an existing file unless `overwrite`.
    pub fn save(&self, path: impl AsRef<Path>, overwrite: bool) -> Result<(), LearnError> {
        use std::io::Write;
        let path = path.as_ref();
        let file = path.display().to_string();
        let mut opts = std::fs::OpenOptions::new();
        opts.write(true);
        if overwrite {
            opts.create(true).truncate(true);
        } else {
            opts.create_new(true);
        }
        let mut out = opts.open(path).map_err(|source| {
            if source.kind() == std::io::ErrorKind::AlreadyExists {
                LearnError::AlreadyExists { file: file.clone() }
            } else {
                LearnError::Io {
                    file: file.clone(),
                    action: "cannot write the file",
                    source,
                }
            }
        })?;
        out.write_all(self.to_json().as_bytes())
            .map_err(|source| LearnError::Io {
                file,
                action: "cannot write the file",
                source,
            })
    }

    /// Reads a model file.
    pub fn load(path: impl AsRef<Path>) -> Result<ModelTree, LearnError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| LearnError::Io {
            file: file.clone(),
            action: "cannot read the file",
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|_| LearnError::ModelFile {
            file: file.clone(),
            message: "the file is not UTF-8 text".into(),
        })?;
        Self::from_json(&text, &file)
    }
}

/// The nodes form one tree: node 0 is the root, each child comes after its parent and is
/// reached exactly once, all feature indices are below `d`, all numbers finite.
fn validate(nodes: &[Node], d: usize) -> Result<(), String> {
    if nodes.is_empty() {
        return Err("the tree has no nodes".into());
    }
    let mut parents = vec![0usize; nodes.len()];
    for (i, node) in nodes.iter().enumerate() {
        match node {
            Node::Split {
                feature,
                threshold,
                left,
                right,
            } => {
                if *feature >= d {
                    return Err(format!(
                        "node {i} tests feature {feature}, but there are {d} features"
                    ));
                }
                if !threshold.is_finite() {
                    return Err(format!("node {i} has a non-finite threshold"));
                }
                for c in [*left, *right] {
                    if c <= i || c >= nodes.len() {
                        return Err(format!(
                            "node {i} has child {c}; children must come after their parent and exist"
                        ));
                    }
                    parents[c] += 1;
                }
            }
            Node::Leaf {
                model,
                rmse,
                bounds,
                ..
            } => {
                if !model.intercept.is_finite() || !rmse.is_finite() {
                    return Err(format!("leaf {i} has a non-finite number"));
                }
                if let Some([lo, hi]) = bounds
                    && !(lo.is_finite() && hi.is_finite() && lo <= hi)
                {
                    return Err(format!(
                        "leaf {i} has bounds [{lo}, {hi}]; they must be finite, low before high"
                    ));
                }
                for t in &model.terms {
                    if t.feature >= d || !t.coef.is_finite() {
                        return Err(format!(
                            "leaf {i} has a term on feature {} (of {d}) or a non-finite coefficient",
                            t.feature
                        ));
                    }
                }
            }
        }
    }
    if let Some(i) = (1..nodes.len()).find(|&i| parents[i] != 1) {
        return Err(format!(
            "node {i} is reached {} times; every node but the root once",
            parents[i]
        ));
    }
    Ok(())
}
