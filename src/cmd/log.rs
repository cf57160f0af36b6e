//! `appeal log info`: what an MCAP recording holds.

use appeal_record::{Recording, RecordingInfo};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Look at recordings (`--record` files).
#[derive(Debug, clap::Args)]
pub struct LogArgs {
    #[command(subcommand)]
    pub command: LogCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum LogCommand {
    /// Channels, message counts, duration, tasks and outcomes of a recording.
    Info {
        /// The recording (.mcap).
        file: PathBuf,
    },
}

pub fn run(args: LogArgs) -> anyhow::Result<()> {
    match args.command {
        LogCommand::Info { file } => {
            let rec = Recording::open(&file)?;
            print!("{}", render(rec.info(), &rec));
            Ok(())
        }
    }
}

fn render(info: &RecordingInfo, rec: &Recording) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "file:        {} ({:.2} MB, profile {}, {} {} chunks)",
        info.path.display(),
        info.bytes as f64 / 1e6,
        if info.profile.is_empty() {
            "none"
        } else {
            &info.profile
        },
        info.chunks,
        if info.compression.is_empty() {
            "uncompressed"
        } else {
            &info.compression
        },
    );
    for key in ["recorded_by", "seed", "policy", "command"] {
        if let Some(v) = info.metadata.get(key) {
            let _ = writeln!(s, "{:<12} {v}", format!("{key}:"));
        }
    }
    let _ = writeln!(
        s,
        "duration:    {:.1} s robot time, {} messages",
        info.duration(),
        info.messages
    );
    let _ = writeln!(s, "channels:");
    for c in &info.channels {
        let _ = writeln!(
            s,
            "  {:<24} {:>7} msgs  {} ({}, {})",
            c.topic, c.messages, c.schema, c.schema_encoding, c.message_encoding
        );
    }
    let _ = writeln!(s, "attachments: {}", info.attachments.join(", "));
    // The injected faults (a fault campaign's recording): what replay injects again.
    if let Ok(run) = rec.run()
        && !run.run.faults.is_empty()
    {
        let _ = writeln!(s, "faults:      {}", run.run.faults.len());
        for f in &run.run.faults {
            let _ = writeln!(
                s,
                "  {:<16} {:<16} from {:.1} s for {:.1} s",
                f.label,
                f.effect.name(),
                f.start,
                f.duration
            );
        }
    }
    let _ = writeln!(s, "tasks:       {}", info.tasks.len());
    for t in &info.tasks {
        let _ = writeln!(
            s,
            "  {:<14} {:>7.1} s  {:<10} {} ApproachPoints, {} recoveries",
            t.name,
            t.seconds,
            t.outcome.label(),
            t.approaches,
            t.recoveries
        );
    }
    let mut by_expansion: BTreeMap<String, usize> = BTreeMap::new();
    for d in rec.decisions() {
        *by_expansion
            .entry(format!("{} m", d.expansion))
            .or_default() += 1;
    }
    let _ = writeln!(
        s,
        "decisions:   {} MDPgoto expansions ({})",
        rec.decisions().len(),
        by_expansion
            .iter()
            .map(|(k, n)| format!("{k}: {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}
