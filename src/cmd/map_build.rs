//! `appeal map build`: an occupancy map from a robot log with known poses, written as a ROS
//! map_server map (OUT.yaml + OUT.pgm) that every map tool reads.
//!
//! Occupancy grid mapping with known poses (Thrun et al. 2005, ch. 9): log odds, an inverse
//! sensor model along each beam, clamped. The poses are the log's — in a corrected CARMEN log
//! (`.clf`, a SLAM result) the corrected ones. `ROBOTLASER1` messages use their laser pose;
//! `FLASER` messages (180° scans) are used when the log has no `ROBOTLASER1`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use appeal_core::{LaserScan, Pose2};
use appeal_localization::{MappingConfig, build_map, load_log};
use appeal_map::{SaveOptions, save_map};

/// Build an occupancy map from a CARMEN log with known (corrected) poses and write it as a
/// map_server map: OUT.yaml and OUT.pgm.
#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    /// The CARMEN log (`.log` or `.clf`) with ROBOTLASER1 (or FLASER) messages.
    pub log: PathBuf,
    /// The map's YAML file; the image goes next to it as .pgm.
    #[arg(short, long, value_name = "OUT.yaml")]
    pub output: PathBuf,
    /// Metres per cell.
    #[arg(long, default_value_t = 0.05, value_name = "M")]
    pub resolution: f64,
    /// Use beams up to this range, metres; longer ones only clear cells up to it.
    #[arg(long, default_value_t = 20.0, value_name = "M")]
    pub max_range: f64,
    /// Maximum range of FLASER scans, metres (the format does not say; SICK LMS logs use 80).
    #[arg(long, default_value_t = 80.0, value_name = "M")]
    pub flaser_range: f64,
    /// Let beams without an echo clear cells up to --max-range (off: glass gives no echo).
    #[arg(long)]
    pub clear_no_echo: bool,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: BuildArgs) -> anyhow::Result<()> {
    let yaml = &args.output;
    if yaml.extension().is_none_or(|e| e != "yaml" && e != "yml") {
        bail!(
            "{}: the output must be a map_server YAML file ending in .yaml",
            yaml.display()
        );
    }
    let params = MappingConfig {
        resolution: args.resolution,
        max_range: args.max_range,
        clear_no_echo: args.clear_no_echo,
        ..MappingConfig::default()
    };
    params.validate().context("invalid mapping parameters")?;
    let t0 = Instant::now();
    let log = load_log(&args.log)
        .with_context(|| format!("cannot read the log {}", args.log.display()))?;
    let mut scans: Vec<(Pose2, LaserScan)> = log
        .robot_lasers()
        .map(|l| (l.laser_pose, l.scan()))
        .collect();
    let source = if scans.is_empty() {
        scans = log
            .flasers()
            .map(|l| (l.laser_pose, l.scan(args.flaser_range)))
            .collect();
        "FLASER"
    } else {
        "ROBOTLASER1"
    };
    if scans.is_empty() {
        bail!(
            "{}: no ROBOTLASER1 or FLASER message; a map needs laser scans with poses (skipped: {:?})",
            args.log.display(),
            log.skipped
        );
    }
    let read_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let grid = build_map(scans.iter().map(|(p, s)| (*p, s)), &params)
        .with_context(|| format!("cannot build a map from {}", args.log.display()))?;
    let build_s = t1.elapsed().as_secs_f64();
    let options = SaveOptions {
        overwrite: args.force,
        ..SaveOptions::default()
    };
    save_map(&grid, yaml, &options).with_context(|| format!("cannot write {}", yaml.display()))?;
    let c = grid.counts();
    println!(
        "{}: {} {source} scans → {}x{} cells at {} m ({:.1} m × {:.1} m), origin ({:.2}, {:.2}); \
         free {}, occupied {}, unknown {}; read {:.2} s, built {:.2} s",
        yaml.display(),
        scans.len(),
        grid.width(),
        grid.height(),
        grid.resolution(),
        grid.width() as f64 * grid.resolution(),
        grid.height() as f64 * grid.resolution(),
        grid.origin().x,
        grid.origin().y,
        c.free,
        c.occupied,
        c.unknown,
        read_s,
        build_s
    );
    Ok(())
}
