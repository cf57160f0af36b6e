//! `--record FILE`: the glue between a command and `appeal-record`.

use anyhow::Context;
use appeal_lab::Scenario;
use appeal_record::{RecordOptions, RecordedRun, Recorder, RunSpec};
use std::path::{Path, PathBuf};

/// The flags of a recording command.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// Record the run as MCAP (ROS 2 messages; opens in Foxglove and `ros2 bag`). Refuses an
    /// existing file unless --force.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Record every N-th laser scan (1: every control step).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub record_scan_every: u32,
}

/// What a recorded mission was started with.
pub struct MissionSpec<'a> {
    pub scenario: &'a Scenario,
    pub sequence: &'a [usize],
    pub policy: String,
    pub model: Option<&'a Path>,
    pub seed: u64,
    pub asynchronous: bool,
}

/// Opens a recorder for a mission at `path` (its directory is created).
pub fn start(
    path: &Path,
    args: &RecordArgs,
    force: bool,
    m: &MissionSpec<'_>,
) -> anyhow::Result<Recorder> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let model = m
        .model
        .map(|p| std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display())))
        .transpose()?;
    let run = RecordedRun {
        run: RunSpec {
            command: std::env::args().collect(),
            seed: m.seed,
            policy: m.policy.clone(),
            sequence: m.sequence.to_vec(),
            asynchronous: m.asynchronous,
        },
        grid: m.scenario.grid.clone(),
        goals: m.scenario.goals.clone(),
        sim: m.scenario.sim.clone(),
        agent: m.scenario.world.config().clone(),
        model,
    };
    let options = RecordOptions {
        scan_every: args.record_scan_every,
        force,
    };
    Ok(Recorder::create(path, &run, options)?)
}

/// Closes a recorder, if there is one, and says where the file is.
pub fn finish(recorder: Option<Recorder>) -> anyhow::Result<()> {
    if let Some(r) = recorder {
        let path = r.finish()?;
        println!("recorded {}", path.display());
    }
    Ok(())
}
