//! Reading a recording back: what `appeal log info` prints and what `appeal replay` re-runs.
//!
//! Opening reads every message once (decompressing each chunk and checking its CRC), so a
//! truncated or corrupt file is an error naming the file here, never a surprise later.

use crate::meta::{CELLS_ATTACHMENT, MODEL_ATTACHMENT, RUN_FORMAT, RunDoc, grid_from};
use crate::{Decision, RUN_ATTACHMENT, RecordError, RecordedRun, topics};
use appeal_agent::TaskReport;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One channel of a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelInfo {
    pub topic: String,
    /// The schema's name and encoding (`sensor_msgs/msg/LaserScan`, `ros2msg`).
    pub schema: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub messages: u64,
}

/// What a recording holds.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingInfo {
    pub path: PathBuf,
    pub bytes: u64,
    pub profile: String,
    pub channels: Vec<ChannelInfo>,
    pub messages: u64,
    pub chunks: u32,
    /// Compression of the chunks (`zstd`, …; empty: none).
    pub compression: String,
    /// Log times of the first and last message, ns.
    pub start_ns: u64,
    pub end_ns: u64,
    /// The `appeal` metadata record (seed, policy, command).
    pub metadata: BTreeMap<String, String>,
    pub attachments: Vec<String>,
    /// The tasks that finished, with their outcomes.
    pub tasks: Vec<TaskReport>,
}

impl RecordingInfo {
    /// Seconds between the first and the last message.
    pub fn duration(&self) -> f64 {
        self.end_ns.saturating_sub(self.start_ns) as f64 * 1e-9
    }
}

/// A recording, read and checked.
pub struct Recording {
    bytes: Vec<u8>,
    summary: mcap::Summary,
    info: RecordingInfo,
    decisions: Vec<Decision>,
}

#[derive(Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
enum TaskEvent {
    Started {},
    Finished(TaskReport),
}

impl Recording {
    /// Reads and checks `path`.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        let bytes = std::fs::read(path).map_err(|e| RecordError::Io {
            path: path.to_owned(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_bytes(path, bytes)
    }

    /// Reads and checks an MCAP file held in memory; `path` names it in errors.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Self, RecordError> {
        let mc = |e: mcap::McapError| RecordError::Mcap {
            path: path.to_owned(),
            message: e.to_string(),
        };
        let content = |message: String| RecordError::Content {
            path: path.to_owned(),
            message,
        };
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(content(
                "not an MCAP file (no MCAP magic at the start)".into(),
            ));
        }
        let summary = mcap::Summary::read(&bytes)
            .map_err(mc)?
            .ok_or_else(|| content("no summary section (was the recording cut short?)".into()))?;
        let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
        let mut tasks = Vec::new();
        let mut decisions = Vec::new();
        let (mut start, mut end, mut messages) = (u64::MAX, 0, 0);
        let checked = mcap::read::Options::ValidateChunkCrcs.into();
        for m in mcap::MessageStream::new_with_options(&bytes, checked).map_err(mc)? {
            let m = m.map_err(mc)?;
            messages += 1;
            *counts.entry(m.channel.id).or_default() += 1;
            start = start.min(m.log_time);
            end = end.max(m.log_time);
            let bad = |e: serde_json::Error| {
                content(format!(
                    "message {} on {}: {e}",
                    m.sequence, m.channel.topic
                ))
            };
            match m.channel.topic.as_str() {
                topics::TASKS => {
                    if let TaskEvent::Finished(r) = serde_json::from_slice(&m.data).map_err(bad)? {
                        tasks.push(r);
                    }
                }
                topics::DECISIONS => decisions.push(serde_json::from_slice(&m.data).map_err(bad)?),
                _ => {}
            }
        }
        let mut channels: Vec<_> = summary.channels.values().collect();
        channels.sort_by_key(|c| c.id);
        let channels = channels
            .into_iter()
            .map(|c| ChannelInfo {
                topic: c.topic.clone(),
                schema: c.schema.as_ref().map_or_else(
                    || c.metadata.get("appeal_type").cloned().unwrap_or_default(),
                    |s| s.name.clone(),
                ),
                schema_encoding: c
                    .schema
                    .as_ref()
                    .map_or("none".to_owned(), |s| s.encoding.clone()),
                message_encoding: c.message_encoding.clone(),
                messages: counts.get(&c.id).copied().unwrap_or(0),
            })
            .collect();
        let mut metadata = BTreeMap::new();
        for index in &summary.metadata_indexes {
            let m = mcap::read::metadata(&bytes, index).map_err(mc)?;
            if m.name == "appeal" {
                metadata = m.metadata;
            }
        }
        let profile = header_profile(&bytes).unwrap_or_default();
        let info = RecordingInfo {
            path: path.to_owned(),
            bytes: bytes.len() as u64,
            profile,
            channels,
            messages,
            chunks: summary.chunk_indexes.len() as u32,
            compression: summary
                .chunk_indexes
                .first()
                .map_or(String::new(), |c| c.compression.clone()),
            start_ns: if messages == 0 { 0 } else { start },
            end_ns: end,
            metadata,
            attachments: summary
                .attachment_indexes
                .iter()
                .map(|a| a.name.clone())
                .collect(),
            tasks,
        };
        Ok(Recording {
            bytes,
            summary,
            info,
            decisions,
        })
    }

    pub fn info(&self) -> &RecordingInfo {
        &self.info
    }

    /// The MDPgoto expansions, in order.
    pub fn decisions(&self) -> &[Decision] {
        &self.decisions
    }

    fn attachment(&self, name: &str) -> Result<Option<Vec<u8>>, RecordError> {
        let Some(index) = self
            .summary
            .attachment_indexes
            .iter()
            .find(|a| a.name == name)
        else {
            return Ok(None);
        };
        let a = mcap::read::attachment(&self.bytes, index).map_err(|e| RecordError::Mcap {
            path: self.info.path.clone(),
            message: format!("attachment {name}: {e}"),
        })?;
        Ok(Some(a.data.into_owned()))
    }

    /// What the recorded run started from, to run it again.
    pub fn run(&self) -> Result<RecordedRun, RecordError> {
        let content = |message: String| RecordError::Content {
            path: self.info.path.clone(),
            message,
        };
        let doc = self
            .attachment(RUN_ATTACHMENT)?
            .ok_or_else(|| content(format!("no {RUN_ATTACHMENT}: not recorded by appeal run")))?;
        let doc: RunDoc =
            serde_json::from_slice(&doc).map_err(|e| content(format!("{RUN_ATTACHMENT}: {e}")))?;
        if doc.format != RUN_FORMAT {
            return Err(content(format!(
                "{RUN_ATTACHMENT} has format `{}`, expected `{RUN_FORMAT}`",
                doc.format
            )));
        }
        let cells = self
            .attachment(CELLS_ATTACHMENT)?
            .ok_or_else(|| content(format!("no {CELLS_ATTACHMENT}")))?;
        let grid = grid_from(doc.geometry, &cells).map_err(content)?;
        let model = self
            .attachment(MODEL_ATTACHMENT)?
            .map(String::from_utf8)
            .transpose()
            .map_err(|_| content(format!("{MODEL_ATTACHMENT} is not UTF-8")))?;
        Ok(RecordedRun {
            run: doc.run,
            grid,
            goals: doc.goals,
            sim: doc.sim,
            agent: doc.agent,
            model,
        })
    }
}

/// The profile of the header record (the first record after the magic).
fn header_profile(bytes: &[u8]) -> Option<String> {
    let mut reader = mcap::read::LinearReader::new(bytes).ok()?;
    match reader.next()?.ok()? {
        mcap::records::Record::Header(h) => Some(h.profile),
        _ => None,
    }
}
