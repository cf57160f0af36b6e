//! Checkpoints: an experiment never loses finished work, and its work can be split over machines.
//!
//! The units of an experiment are the collection episodes and the evaluation runs (one method
//! driving the tour once). Each is deterministic given the experiment's seed, so a unit finished
//! once never needs driving again: [`CheckpointDir`] keeps every finished unit as one JSON file in
//! `OUT/.checkpoints/` (written atomically; floats round-trip exactly), beside a [`Manifest`] that
//! says which experiment they belong to. `--resume` loads what is there and drives the rest;
//! the report is then byte for byte an uninterrupted run's.
//!
//! Shards. The learn step needs every collection episode, and evaluation needs the learned model,
//! so with one synchronisation point (the merge) collection cannot be split: each shard collects
//! and learns identically (same seed, same build) and evaluates only its [`Shard`] of the runs.
//! [`MergeStore`] then reads the shards' units, relearns, checks that every shard learned the
//! same model, and the report is computed as if on one machine.

use super::config::ExperimentConfig;
use super::record::RunRecord;
use crate::atomic::write_atomic;
use crate::collect::EpisodeOut;
use appeal_learn::ModelTree;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The folder of checkpoints inside an experiment's output directory.
pub const CHECKPOINT_DIR: &str = ".checkpoints";
const MANIFEST: &str = "manifest.json";
const MODEL: &str = "model.json";
/// Bumped when the layout or the unit records change.
const FORMAT: u32 = 1;

/// Why checkpoints could not be written, read or combined.
#[derive(Debug, Error)]
pub enum CheckpointError {
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a readable checkpoint: {message}")]
    Parse { path: PathBuf, message: String },
    #[error(
        "{0} has no checkpoint to resume (no {CHECKPOINT_DIR}/{MANIFEST}); run without --resume"
    )]
    NoCheckpoint(PathBuf),
    #[error(
        "{path}: the checkpoint belongs to another run: its {field} is {theirs}, this run's is {ours}"
    )]
    Mismatch {
        path: PathBuf,
        field: String,
        theirs: String,
        ours: String,
    },
    #[error("{unit} is in none of the shard outputs ({dirs}); did every shard finish?")]
    Missing { unit: String, dirs: String },
    #[error("{0}")]
    Shards(String),
    #[error("--shard {0}: expected K/N with 1 ≤ K ≤ N (e.g. 2/8)")]
    ShardSyntax(String),
}

/// One of N deterministic slices of an experiment's evaluation runs (K counts from 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    /// Whether unit `index` (evaluation runs in (method, run) order) is this shard's: round
    /// robin, so every shard gets a share of every method.
    pub fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl std::str::FromStr for Shard {
    type Err = CheckpointError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || CheckpointError::ShardSyntax(s.to_owned());
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// SHA-256 of `bytes`, in hex.
pub fn sha256_hex(bytes: impl AsRef<[u8]>) -> String {
    Sha256::digest(bytes.as_ref())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Which experiment a checkpoint belongs to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: u32,
    /// appeal's version.
    pub version: String,
    /// SHA-256 of the experiment file as given.
    pub experiment_file_sha256: String,
    /// SHA-256 of the resolved experiment (the file with the command line's options applied).
    pub config_sha256: String,
    pub seed: u64,
    /// SHA-256 of a cost model given instead of learning one, and what the report calls it.
    pub model_sha256: Option<String>,
    pub model_origin: Option<String>,
    pub shard: Option<Shard>,
    /// The resolved experiment as TOML (exact for every float, `inf` included), so that a merge
    /// needs nothing but the shards' outputs.
    pub config: String,
}

impl Manifest {
    /// The manifest of `config` (overrides applied) read from a file with `file_bytes`.
    pub fn new(
        file_bytes: &[u8],
        config: &ExperimentConfig,
        model: Option<&(ModelTree, String)>,
        shard: Option<Shard>,
    ) -> Self {
        let text = toml::to_string(config).unwrap_or_default();
        Manifest {
            format: FORMAT,
            version: env!("CARGO_PKG_VERSION").to_owned(),
            experiment_file_sha256: sha256_hex(file_bytes),
            config_sha256: sha256_hex(&text),
            seed: config.seed,
            model_sha256: model.map(|(t, _)| sha256_hex(t.to_json())),
            model_origin: model.map(|(_, o)| o.clone()),
            shard,
            config: text,
        }
    }

    /// The resolved experiment the checkpoint was made for.
    pub fn config(&self, path: &Path) -> Result<ExperimentConfig, CheckpointError> {
        toml::from_str(&self.config).map_err(|e| CheckpointError::Parse {
            path: path.join(MANIFEST),
            message: format!("config: {e}"),
        })
    }

    /// The first field in which `self` (a checkpoint's) and `ours` differ, with both values.
    /// `shard` is compared only when `with_shard`.
    pub fn differs(
        &self,
        ours: &Manifest,
        with_shard: bool,
    ) -> Option<(&'static str, String, String)> {
        let opt = |o: &Option<String>| o.clone().unwrap_or_else(|| "none".into());
        let shard = |s: &Option<Shard>| s.map_or("none".into(), |s| s.to_string());
        let fields: [(&'static str, String, String); 7] = [
            ("format", self.format.to_string(), ours.format.to_string()),
            ("version", self.version.clone(), ours.version.clone()),
            (
                "experiment file (SHA-256)",
                self.experiment_file_sha256.clone(),
                ours.experiment_file_sha256.clone(),
            ),
            ("seed", self.seed.to_string(), ours.seed.to_string()),
            (
                "options (SHA-256 of the resolved experiment)",
                self.config_sha256.clone(),
                ours.config_sha256.clone(),
            ),
            (
                "cost model (SHA-256)",
                opt(&self.model_sha256),
                opt(&ours.model_sha256),
            ),
            (
                "shard",
                if with_shard {
                    shard(&self.shard)
                } else {
                    String::new()
                },
                if with_shard {
                    shard(&ours.shard)
                } else {
                    String::new()
                },
            ),
        ];
        fields.into_iter().find(|(_, a, b)| a != b)
    }
}

/// Where finished units are kept and found again.
pub trait UnitStore: Sync {
    /// Collection episode `e`, if kept.
    fn episode(&self, e: u64) -> Result<Option<EpisodeOut>, CheckpointError>;
    fn save_episode(&self, e: u64, out: &EpisodeOut) -> Result<(), CheckpointError>;
    /// Evaluation run `r` of the `m`-th method, if kept.
    fn run(&self, m: usize, r: usize) -> Result<Option<RunRecord>, CheckpointError>;
    fn save_run(&self, m: usize, r: usize, record: &RunRecord) -> Result<(), CheckpointError>;
    /// The cost model the evaluation drives with, as JSON.
    fn model(&self, json: &str) -> Result<(), CheckpointError>;
}

/// Keeps nothing: an experiment that is not checkpointed.
pub struct NoStore;

impl UnitStore for NoStore {
    fn episode(&self, _: u64) -> Result<Option<EpisodeOut>, CheckpointError> {
        Ok(None)
    }
    fn save_episode(&self, _: u64, _: &EpisodeOut) -> Result<(), CheckpointError> {
        Ok(())
    }
    fn run(&self, _: usize, _: usize) -> Result<Option<RunRecord>, CheckpointError> {
        Ok(None)
    }
    fn save_run(&self, _: usize, _: usize, _: &RunRecord) -> Result<(), CheckpointError> {
        Ok(())
    }
    fn model(&self, _: &str) -> Result<(), CheckpointError> {
        Ok(())
    }
}

/// `OUT/.checkpoints/`: the manifest, `collect/episode-E.json`, `evaluate/method-M-run-R.json`
/// and the model.
pub struct CheckpointDir {
    pub dir: PathBuf,
    pub manifest: Manifest,
}

pub(crate) fn write_json(path: &Path, value: &impl Serialize) -> Result<(), CheckpointError> {
    let text = serde_json::to_string(value).map_err(|e| CheckpointError::Parse {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    write_atomic(path, text).map_err(|source| CheckpointError::Write {
        path: path.to_owned(),
        source,
    })
}

pub(crate) fn read_json<T: for<'de> Deserialize<'de>>(
    path: &Path,
) -> Result<Option<T>, CheckpointError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(CheckpointError::Read {
                path: path.to_owned(),
                source,
            });
        }
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| CheckpointError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })
}

pub(crate) fn mkdir(dir: &Path) -> Result<(), CheckpointError> {
    std::fs::create_dir_all(dir).map_err(|source| CheckpointError::Write {
        path: dir.to_owned(),
        source,
    })
}

impl CheckpointDir {
    /// The checkpoint folder of output directory `out`.
    pub fn path(out: &Path) -> PathBuf {
        out.join(CHECKPOINT_DIR)
    }

    /// Starts a fresh checkpoint in `out`, removing an earlier one (the caller has checked that
    /// this is allowed: `--force`).
    pub fn create(out: &Path, manifest: Manifest) -> Result<Self, CheckpointError> {
        let dir = Self::path(out);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|source| CheckpointError::Write {
                path: dir.clone(),
                source,
            })?;
        }
        for sub in ["collect", "evaluate"] {
            mkdir(&dir.join(sub))?;
        }
        write_json(&dir.join(MANIFEST), &manifest)?;
        Ok(CheckpointDir { dir, manifest })
    }

    /// The checkpoint in `out`, as it was written.
    pub fn open(out: &Path) -> Result<Self, CheckpointError> {
        let dir = Self::path(out);
        let path = dir.join(MANIFEST);
        let manifest: Manifest =
            read_json(&path)?.ok_or_else(|| CheckpointError::NoCheckpoint(path.clone()))?;
        Ok(CheckpointDir { dir, manifest })
    }

    /// Opens the checkpoint in `out` to continue the run of `ours`; refuses one of another run.
    pub fn resume(out: &Path, ours: &Manifest) -> Result<Self, CheckpointError> {
        let cp = Self::open(out)?;
        if let Some((field, theirs, ours)) = cp.manifest.differs(ours, true) {
            return Err(CheckpointError::Mismatch {
                path: cp.dir.join(MANIFEST),
                field: field.into(),
                theirs,
                ours,
            });
        }
        Ok(cp)
    }

    fn episode_path(&self, e: u64) -> PathBuf {
        self.dir
            .join("collect")
            .join(format!("episode-{e:06}.json"))
    }

    fn run_path(&self, m: usize, r: usize) -> PathBuf {
        self.dir
            .join("evaluate")
            .join(format!("method-{m}-run-{r:05}.json"))
    }

    /// The cost model this checkpoint's evaluation drove with, if it got that far.
    pub fn model_json(&self) -> Result<Option<String>, CheckpointError> {
        let path = self.dir.join(MODEL);
        match std::fs::read_to_string(&path) {
            Ok(t) => Ok(Some(t)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(CheckpointError::Read { path, source }),
        }
    }
}

impl UnitStore for CheckpointDir {
    fn episode(&self, e: u64) -> Result<Option<EpisodeOut>, CheckpointError> {
        read_json(&self.episode_path(e))
    }
    fn save_episode(&self, e: u64, out: &EpisodeOut) -> Result<(), CheckpointError> {
        write_json(&self.episode_path(e), out)
    }
    fn run(&self, m: usize, r: usize) -> Result<Option<RunRecord>, CheckpointError> {
        read_json(&self.run_path(m, r))
    }
    fn save_run(&self, m: usize, r: usize, record: &RunRecord) -> Result<(), CheckpointError> {
        write_json(&self.run_path(m, r), record)
    }
    fn model(&self, json: &str) -> Result<(), CheckpointError> {
        let path = self.dir.join(MODEL);
        write_atomic(&path, json).map_err(|source| CheckpointError::Write { path, source })
    }
}

/// The shards of one experiment, read together; it drives nothing (a missing unit is an error).
pub struct MergeStore {
    pub shards: Vec<CheckpointDir>,
}

impl MergeStore {
    /// Opens the outputs of the N shards of one experiment and checks that they belong together:
    /// the same experiment file, options, seed, version and model, and each of 1..=N once.
    pub fn open(outs: &[PathBuf]) -> Result<Self, CheckpointError> {
        let shards: Vec<CheckpointDir> = outs
            .iter()
            .map(|o| CheckpointDir::open(o))
            .collect::<Result<_, _>>()?;
        let first = shards
            .first()
            .ok_or_else(|| CheckpointError::Shards("merge needs the shards' outputs".into()))?;
        let mut seen = Vec::new();
        for cp in &shards {
            if let Some((field, theirs, ours)) = cp.manifest.differs(&first.manifest, false) {
                return Err(CheckpointError::Mismatch {
                    path: cp.dir.join(MANIFEST),
                    field: field.into(),
                    theirs,
                    ours: format!("{ours} in {}", first.dir.join(MANIFEST).display()),
                });
            }
            let shard = cp.manifest.shard.ok_or_else(|| {
                CheckpointError::Shards(format!(
                    "{}: not a shard (run with --shard K/N)",
                    cp.dir.display()
                ))
            })?;
            seen.push(shard);
        }
        let n = seen[0].n;
        for k in 1..=n {
            let with_k = seen.iter().filter(|s| s.n == n && s.k == k).count();
            if with_k != 1 {
                return Err(CheckpointError::Shards(format!(
                    "merge needs each of the {n} shards exactly once; shard {k}/{n} is given \
                     {with_k} times (given: {})",
                    seen.iter()
                        .map(|s| s.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
        if seen.len() != n {
            return Err(CheckpointError::Shards(format!(
                "{} outputs given for {n} shards",
                seen.len()
            )));
        }
        Ok(MergeStore { shards })
    }

    fn dirs(&self) -> String {
        self.shards
            .iter()
            .map(|s| s.dir.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl UnitStore for MergeStore {
    fn episode(&self, e: u64) -> Result<Option<EpisodeOut>, CheckpointError> {
        // Every shard collected every episode; any one will do.
        for s in &self.shards {
            if let Some(out) = s.episode(e)? {
                return Ok(Some(out));
            }
        }
        Err(CheckpointError::Missing {
            unit: format!("collection episode {e}"),
            dirs: self.dirs(),
        })
    }
    fn save_episode(&self, _: u64, _: &EpisodeOut) -> Result<(), CheckpointError> {
        Ok(())
    }
    fn run(&self, m: usize, r: usize) -> Result<Option<RunRecord>, CheckpointError> {
        for s in &self.shards {
            if let Some(rec) = s.run(m, r)? {
                return Ok(Some(rec));
            }
        }
        Err(CheckpointError::Missing {
            unit: format!("evaluation run {r} of method {}", m + 1),
            dirs: self.dirs(),
        })
    }
    fn save_run(&self, _: usize, _: usize, _: &RunRecord) -> Result<(), CheckpointError> {
        Ok(())
    }
    /// Every shard must have driven with the model the merge learned.
    fn model(&self, json: &str) -> Result<(), CheckpointError> {
        for s in &self.shards {
            match s.model_json()? {
                Some(theirs) if theirs == json => {}
                Some(_) => {
                    return Err(CheckpointError::Shards(format!(
                        "{} drove with another cost model than the one learned from the \
                         collected data (a different build or floating-point behaviour?)",
                        s.dir.display()
                    )));
                }
                None => {
                    return Err(CheckpointError::Missing {
                        unit: "the cost model".into(),
                        dirs: s.dir.display().to_string(),
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_split_the_units_without_overlap() {
        let shards: Vec<Shard> = ["1/3", "2/3", "3/3"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        for i in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.owns(i)).count(), 1);
        }
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_checkpoint_of_another_run_is_refused_naming_the_field() {
        let dir = tempfile::tempdir().unwrap();
        let config = ExperimentConfig::default();
        let m = Manifest::new(b"file", &config, None, None);
        CheckpointDir::create(dir.path(), m.clone()).unwrap();
        assert!(CheckpointDir::resume(dir.path(), &m).is_ok());
        let other = ExperimentConfig {
            seed: 9,
            ..config.clone()
        };
        let err = CheckpointDir::resume(dir.path(), &Manifest::new(b"file", &other, None, None))
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("its seed is 1, this run's is 9"), "{err}");
        let err = CheckpointDir::resume(dir.path(), &Manifest::new(b"edited", &config, None, None))
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("experiment file"), "{err}");
        let empty = tempfile::tempdir().unwrap();
        assert!(matches!(
            CheckpointDir::resume(empty.path(), &m),
            Err(CheckpointError::NoCheckpoint(_))
        ));
    }
}
