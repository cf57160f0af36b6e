//! Collecting training data: the robot executes MDPgoto tasks between random goals with RANDOM
//! expansions, and every executed ApproachPoint becomes one example (Section 5: "It selects its
//! next goal point randomly […] and executes the resulting MDPgoto task by randomly selecting
//! possible expansions").
//!
//! Work is split into independent episodes, each a seeded robot doing a few tasks from a random
//! goal. Episodes run in parallel (rayon) in fixed batches and are concatenated in episode order,
//! so the data set depends on the seed alone, never on the number of threads.

use crate::mission::{MissionError, MissionOptions, run_mission};
use crate::scenario::Scenario;
use appeal_agent::{ApproachRecord, FEATURE_NAMES, Features, RandomPolicy};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::io::Write;

/// How much data to collect, and how.
#[derive(Clone, Debug)]
pub struct CollectOptions {
    /// Examples wanted (successful ApproachPoints).
    pub examples: usize,
    pub seed: u64,
    /// Navigation tasks per episode.
    pub tasks_per_episode: usize,
    /// Episodes run in parallel per batch (fixed, so the result does not depend on threads).
    pub batch: usize,
    /// The goals to pick from (indices into the scenario's goals); empty = all of them.
    pub goals: Vec<usize>,
}

impl Default for CollectOptions {
    fn default() -> Self {
        CollectOptions {
            examples: 7000,
            seed: 1,
            tasks_per_episode: 10,
            batch: 16,
            goals: Vec::new(),
        }
    }
}

/// What a collection produced.
pub struct Collection {
    /// The examples: successful ApproachPoints, in episode order.
    pub examples: Vec<ApproachRecord>,
    /// The episode each example came from (same length as `examples`): one seeded robot's
    /// run, whose examples are alike, so tests hold out whole episodes.
    pub episodes_of: Vec<u64>,
    /// ApproachPoints that failed even after every alternative (not used for learning).
    pub failed_approaches: usize,
    /// Navigation tasks run and how many of them failed.
    pub tasks: usize,
    pub failed_tasks: usize,
    pub episodes: usize,
    /// Simulated seconds in all.
    pub simulated_seconds: f64,
}

/// A seed for stream `k` of `seed`, decorrelated (SplitMix64 finaliser).
pub fn derive_seed(seed: u64, k: u64) -> u64 {
    let mut z = seed
        .wrapping_add(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(k.wrapping_mul(0xBF58_476D_1CE4_E5B9));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A random walk over the goals: `len` goals, never the same twice in a row.
pub fn random_sequence(goals: usize, len: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut seq = vec![rng.random_range(0..goals)];
    while seq.len() < len {
        let last = *seq.last().expect("non-empty");
        let next = (last + 1 + rng.random_range(0..goals - 1)) % goals;
        seq.push(next);
    }
    seq
}

/// One episode's examples.
fn episode(scenario: &Scenario, opts: &CollectOptions, e: u64) -> Result<EpisodeOut, MissionError> {
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(opts.seed, 3 * e));
    let pool: Vec<usize> = if opts.goals.is_empty() {
        (0..scenario.goals.len()).collect()
    } else {
        opts.goals.clone()
    };
    let seq: Vec<usize> = random_sequence(pool.len(), opts.tasks_per_episode + 1, &mut rng)
        .into_iter()
        .map(|i| pool[i])
        .collect();
    let options = MissionOptions::reports_only();
    let policy = Box::new(RandomPolicy::new(derive_seed(opts.seed, 3 * e + 1)));
    let result = run_mission(
        scenario,
        &seq,
        policy,
        derive_seed(opts.seed, 3 * e + 2),
        &options,
        |_| {},
    )?;
    let (ok, failed): (Vec<_>, Vec<_>) = result.approaches.into_iter().partition(is_example);
    Ok(EpisodeOut {
        examples: ok,
        failed_approaches: failed.len(),
        tasks: result.reports.len(),
        failed_tasks: result
            .reports
            .iter()
            .filter(|r| !r.outcome.is_done())
            .count(),
        seconds: result.seconds,
    })
}

/// What one episode produced: the unit a collection checkpoints.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeOut {
    pub examples: Vec<ApproachRecord>,
    pub failed_approaches: usize,
    pub tasks: usize,
    pub failed_tasks: usize,
    pub seconds: f64,
}

/// Collects `opts.examples` examples; `progress` gets the number collected so far.
pub fn collect(
    scenario: &Scenario,
    opts: &CollectOptions,
    progress: impl Fn(usize) + Sync,
) -> Result<Collection, MissionError> {
    collect_with(scenario, opts, progress, |_| Ok(None), |_, _| Ok(()))
}

/// [`collect`] with a store of finished episodes: `load(e)` gives episode `e` if it was kept (it is
/// then not driven again), `save(e, out)` keeps a freshly driven one. Episodes are deterministic,
/// so the collection is the same whichever were loaded.
pub fn collect_with<E: From<MissionError> + Send>(
    scenario: &Scenario,
    opts: &CollectOptions,
    progress: impl Fn(usize) + Sync,
    load: impl Fn(u64) -> Result<Option<EpisodeOut>, E> + Sync,
    save: impl Fn(u64, &EpisodeOut) -> Result<(), E> + Sync,
) -> Result<Collection, E> {
    let mut out = Collection {
        examples: Vec::with_capacity(opts.examples),
        episodes_of: Vec::with_capacity(opts.examples),
        failed_approaches: 0,
        tasks: 0,
        failed_tasks: 0,
        episodes: 0,
        simulated_seconds: 0.0,
    };
    let mut next = 0u64;
    while out.examples.len() < opts.examples {
        let batch: Vec<u64> = (next..next + opts.batch as u64).collect();
        next += opts.batch as u64;
        let results: Vec<Result<EpisodeOut, E>> = batch
            .par_iter()
            .map(|&e| match load(e)? {
                Some(kept) => Ok(kept),
                None => {
                    let out = episode(scenario, opts, e)?;
                    save(e, &out)?;
                    Ok(out)
                }
            })
            .collect();
        for (&e, r) in batch.iter().zip(results) {
            let r = r?;
            out.episodes += 1;
            out.failed_approaches += r.failed_approaches;
            out.tasks += r.tasks;
            out.failed_tasks += r.failed_tasks;
            out.simulated_seconds += r.seconds;
            out.episodes_of
                .extend(std::iter::repeat_n(e, r.examples.len()));
            out.examples.extend(r.examples);
            if out.examples.len() >= opts.examples {
                break;
            }
        }
        progress(out.examples.len().min(opts.examples));
    }
    out.examples.truncate(opts.examples);
    out.episodes_of.truncate(opts.examples);
    Ok(out)
}

/// The CSV column of the episode id (not a model input: `appeal learn` splits by it).
pub const EPISODE_COLUMN: &str = "Episode";

/// The CSV column of the navigation task within its episode (not a model input either: the
/// task-level intervals are calibrated and checked on the sums over a task's ApproachPoints).
pub const TASK_COLUMN: &str = "Task";

/// One label per example naming its task, distinct across episodes: the index of the
/// (episode, task) pair in order of first appearance (what [`appeal_learn::task_totals`] sums
/// by). A task's examples are its successful ApproachPoints only (failed ones are not data).
pub fn task_labels(examples: &[ApproachRecord], episodes_of: &[u64]) -> Vec<f64> {
    let mut index = std::collections::HashMap::new();
    examples
        .iter()
        .zip(episodes_of)
        .map(|(a, &e)| {
            let next = index.len();
            *index.entry((e, a.task)).or_insert(next) as f64
        })
        .collect()
}

/// Whether an executed ApproachPoint is a training example: it succeeded and ran to its end (a
/// failed one is not data; one swapped for a better plan while driving was cut short, so its
/// duration is not its expansion's). Collection and online learning both take this rule.
pub fn is_example(a: &ApproachRecord) -> bool {
    a.failure.is_none() && a.swapped.is_none()
}

/// One row of a data set, as `appeal collect` writes it and online learning appends and reads
/// it back: the episode (a seeded robot run), the task in it, the path features, the expansion
/// and the measured duration. Written with Rust's shortest round-trip float format, so a row
/// read back is the row written, bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct Example {
    pub episode: u64,
    pub task: u64,
    pub features: Features,
    pub expansion: f64,
    pub duration: f64,
}

impl Example {
    /// The example an executed ApproachPoint of episode `episode` gives.
    pub fn of(a: &ApproachRecord, episode: u64) -> Self {
        Example {
            episode,
            task: a.task,
            features: a.features,
            expansion: a.expansion,
            duration: a.duration,
        }
    }

    fn csv_row(&self) -> Vec<String> {
        let mut row: Vec<String> = vec![self.episode.to_string(), self.task.to_string()];
        row.extend(self.features.as_slice().iter().map(|v| format!("{v}")));
        row.push(format!("{}", self.expansion));
        row.push(format!("{}", self.duration));
        row
    }
}

/// The examples as a learning data set: the path features and the expansion, predicting the
/// measured duration (the episode and task ids are not features; see [`EPISODE_COLUMN`]).
pub fn dataset(
    examples: &[ApproachRecord],
) -> Result<appeal_learn::Dataset, appeal_learn::LearnError> {
    let rows: Vec<Example> = examples.iter().map(|a| Example::of(a, 0)).collect();
    examples_dataset(&rows)
}

/// [`dataset`] of data-set rows.
pub fn examples_dataset(
    examples: &[Example],
) -> Result<appeal_learn::Dataset, appeal_learn::LearnError> {
    let header = csv_header();
    let (target, names) = header[2..].split_last().expect("non-empty header");
    let rows: Vec<Vec<f64>> = examples
        .iter()
        .map(|a| {
            let mut r = a.features.as_slice().to_vec();
            r.push(a.expansion);
            r
        })
        .collect();
    let y: Vec<f64> = examples.iter().map(|a| a.duration).collect();
    appeal_learn::Dataset::new(
        names.iter().map(|s| s.to_string()).collect(),
        *target,
        rows,
        y,
    )
}

/// The CSV columns of a data set: the episode, the task in it, the features, the expansion, the
/// measured duration (last, where `appeal learn` looks for the target).
pub fn csv_header() -> Vec<&'static str> {
    let mut h: Vec<&str> = vec![EPISODE_COLUMN, TASK_COLUMN];
    h.extend(FEATURE_NAMES);
    h.push("Expansion");
    h.push("Duration");
    h
}

/// Writes the examples as CSV (the header of [`csv_header`]); `episodes_of` holds each
/// example's episode (as [`Collection::episodes_of`]).
pub fn write_csv(
    examples: &[ApproachRecord],
    episodes_of: &[u64],
    out: impl Write,
) -> std::io::Result<()> {
    if episodes_of.len() != examples.len() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} episode ids for {} examples",
                episodes_of.len(),
                examples.len()
            ),
        ));
    }
    let rows: Vec<Example> = examples
        .iter()
        .zip(episodes_of)
        .map(|(a, &e)| Example::of(a, e))
        .collect();
    write_examples(&rows, true, out)
}

/// Writes data-set rows as CSV, with the header of [`csv_header`] first when `header`.
pub fn write_examples(rows: &[Example], header: bool, out: impl Write) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    if header {
        w.write_record(csv_header())?;
    }
    for r in rows {
        w.write_record(r.csv_row())?;
    }
    w.flush()
}

/// Reads a data set written by [`write_csv`] or [`append_examples`] (the one parser of the
/// format): the header must be exactly [`csv_header`], every cell a finite number (errors name
/// the file, line and column), `Episode` and `Task` whole numbers. A file of the header alone
/// holds no examples.
pub fn read_examples(path: &std::path::Path) -> Result<Vec<Example>, appeal_learn::LearnError> {
    use appeal_learn::LearnError;
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| LearnError::Io {
        file: file.clone(),
        action: "cannot read the data set",
        source,
    })?;
    let expected = csv_header();
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let first = lines.next().unwrap_or("");
    let found: Vec<&str> = first.split(',').map(str::trim).collect();
    if let Some(j) = (0..expected.len().max(found.len()))
        .find(|&j| found.get(j).copied() != expected.get(j).copied())
    {
        return Err(LearnError::Header {
            file,
            line: Some(1),
            message: format!(
                "column {} is `{}` where a data set of `appeal collect` has `{}` (the header is \
                 {})",
                j + 1,
                found.get(j).copied().unwrap_or("nothing"),
                expected.get(j).copied().unwrap_or("nothing"),
                expected.join(",")
            ),
        });
    }
    if lines.next().is_none() {
        return Ok(Vec::new());
    }
    let data = appeal_learn::Dataset::from_csv_reader(
        text.as_bytes(),
        &file,
        &appeal_learn::ReadOptions::target("Duration"),
    )?;
    let whole = |v: f64, i: usize, column: &str| {
        if v >= 0.0 && v.fract() == 0.0 && v < 2f64.powi(53) {
            Ok(v as u64)
        } else {
            Err(LearnError::InvalidData(format!(
                "{file}: row {} (line {}): column {column} is {v}, not a whole number",
                i + 1,
                i + 2
            )))
        }
    };
    (0..data.len())
        .map(|i| {
            let r = data.row(i);
            let mut features = [0.0; appeal_agent::FEATURE_COUNT];
            features.copy_from_slice(&r[2..2 + appeal_agent::FEATURE_COUNT]);
            Ok(Example {
                episode: whole(r[0], i, EPISODE_COLUMN)?,
                task: whole(r[1], i, TASK_COLUMN)?,
                features: Features(features),
                expansion: r[2 + appeal_agent::FEATURE_COUNT],
                duration: data.target()[i],
            })
        })
        .collect()
}

/// Appends rows to the data set at `path` (created with its header when missing), atomically:
/// the file's bytes as they are, then the new rows, go to a temporary file that is synced and
/// renamed over it (see [`crate::atomic`]). What was there is kept byte for byte; a kill leaves
/// the old file or the longer one, never a torn row.
pub fn append_examples(path: &std::path::Path, rows: &[Example]) -> std::io::Result<()> {
    let mut bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(e),
    };
    let header = bytes.iter().all(u8::is_ascii_whitespace);
    if header {
        bytes.clear();
    } else if bytes.last() != Some(&b'\n') {
        bytes.push(b'\n');
    }
    write_examples(rows, header, &mut bytes)?;
    crate::atomic::write_atomic(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_sequences_never_repeat_a_goal_in_a_row() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let s = random_sequence(4, 30, &mut rng);
            assert!(s.windows(2).all(|w| w[0] != w[1]) && s.iter().all(|&g| g < 4));
        }
    }

    #[test]
    fn derived_seeds_differ() {
        let s: std::collections::HashSet<u64> = (0..1000).map(|k| derive_seed(7, k)).collect();
        assert_eq!(s.len(), 1000);
    }
}
