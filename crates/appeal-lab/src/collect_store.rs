//! Checkpoints of `appeal collect`: one file per finished episode beside the data set, so that a
//! killed collection continues with `--resume` where it stopped and writes the same data.
//!
//! An episode is the unit because it is what [`collect_with`](crate::collect::collect_with)
//! drives independently from its own seeds. The manifest names the inputs (options, and the
//! SHA-256 of every file the scenario was read from); resuming with other inputs is refused.

use crate::collect::EpisodeOut;
use crate::experiment::checkpoint::{CheckpointError, mkdir, read_json, write_json};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const MANIFEST: &str = "manifest.json";
const FORMAT: u32 = 1;

/// What a collection was made from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollectManifest {
    pub format: u32,
    pub version: String,
    /// Option or input file → its value or the file's SHA-256.
    pub inputs: BTreeMap<String, String>,
}

impl CollectManifest {
    pub fn new(inputs: BTreeMap<String, String>) -> Self {
        CollectManifest {
            format: FORMAT,
            version: env!("CARGO_PKG_VERSION").to_owned(),
            inputs,
        }
    }
}

/// `DATA.csv.checkpoints/`: the manifest and `episode-E.json`.
pub struct EpisodeStore {
    pub dir: PathBuf,
}

impl EpisodeStore {
    /// The checkpoint folder of the data set `out`.
    pub fn path(out: &Path) -> PathBuf {
        let mut name = out.as_os_str().to_owned();
        name.push(".checkpoints");
        PathBuf::from(name)
    }

    /// A fresh checkpoint for `out`, replacing an earlier one (the caller checked `--force`).
    pub fn create(out: &Path, manifest: &CollectManifest) -> Result<Self, CheckpointError> {
        let dir = Self::path(out);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|source| CheckpointError::Write {
                path: dir.clone(),
                source,
            })?;
        }
        mkdir(&dir)?;
        write_json(&dir.join(MANIFEST), manifest)?;
        Ok(EpisodeStore { dir })
    }

    /// The checkpoint of the killed collection of `out`; refused when its inputs differ.
    pub fn resume(out: &Path, ours: &CollectManifest) -> Result<Self, CheckpointError> {
        let dir = Self::path(out);
        let path = dir.join(MANIFEST);
        let theirs: CollectManifest =
            read_json(&path)?.ok_or_else(|| CheckpointError::NoCheckpoint(path.clone()))?;
        let mut fields: Vec<(String, String, String)> = vec![
            (
                "format".into(),
                theirs.format.to_string(),
                ours.format.to_string(),
            ),
            (
                "version".into(),
                theirs.version.clone(),
                ours.version.clone(),
            ),
        ];
        let keys: std::collections::BTreeSet<&String> =
            theirs.inputs.keys().chain(ours.inputs.keys()).collect();
        let get = |m: &BTreeMap<String, String>, k: &String| {
            m.get(k).cloned().unwrap_or_else(|| "none".into())
        };
        for k in keys {
            fields.push((k.clone(), get(&theirs.inputs, k), get(&ours.inputs, k)));
        }
        if let Some((field, theirs, ours)) = fields.into_iter().find(|(_, a, b)| a != b) {
            return Err(CheckpointError::Mismatch {
                path,
                field,
                theirs,
                ours,
            });
        }
        Ok(EpisodeStore { dir })
    }

    fn episode_path(&self, e: u64) -> PathBuf {
        self.dir.join(format!("episode-{e:06}.json"))
    }

    pub fn episode(&self, e: u64) -> Result<Option<EpisodeOut>, CheckpointError> {
        read_json(&self.episode_path(e))
    }

    pub fn save_episode(&self, e: u64, out: &EpisodeOut) -> Result<(), CheckpointError> {
        write_json(&self.episode_path(e), out)
    }

    /// Removes the checkpoint once the data set is written.
    pub fn remove(self) -> Result<(), CheckpointError> {
        std::fs::remove_dir_all(&self.dir).map_err(|source| CheckpointError::Write {
            path: self.dir.clone(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_episodes_come_back_and_other_inputs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("data.csv");
        let inputs = |seed: &str| {
            CollectManifest::new(BTreeMap::from([("seed".to_string(), seed.to_string())]))
        };
        let store = EpisodeStore::create(&out, &inputs("1")).unwrap();
        let ep = EpisodeOut {
            examples: Vec::new(),
            failed_approaches: 1,
            tasks: 3,
            failed_tasks: 0,
            seconds: 0.1 + 0.2,
        };
        store.save_episode(4, &ep).unwrap();
        let again = EpisodeStore::resume(&out, &inputs("1")).unwrap();
        assert_eq!(again.episode(4).unwrap(), Some(ep));
        assert_eq!(again.episode(5).unwrap(), None);
        let err = EpisodeStore::resume(&out, &inputs("2"))
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("its seed is 1, this run's is 2"), "{err}");
        again.remove().unwrap();
        assert!(EpisodeStore::resume(&out, &inputs("1")).is_err());
    }
}
