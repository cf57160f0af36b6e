//! `appeal map variant`: a map turned, resampled, grey-walled or spiked, to test navigation on
//! maps nobody tuned for.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use appeal_map::{SaveOptions, load_map, save_map, variant};

/// Write a variant of a map (OUT.yaml + OUT.pgm). The operations apply in this order: --rotate,
/// --resolution, --grey-walls, --spikes.
#[derive(Debug, clap::Args)]
pub struct VariantArgs {
    /// The map's YAML file.
    pub map: PathBuf,
    /// Turn the building by this many degrees (counter-clockwise) about the map's centre, into a
    /// grid large enough to hold it; the new corners are unknown.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub rotate: Option<f64>,
    /// Resample to this many metres per cell (occupied if any fine cell is, free by majority).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub resolution: Option<f64>,
    /// Draw walls grey: every occupied cell becomes unknown.
    #[arg(long)]
    pub grey_walls: bool,
    /// Add this many laser-ray spikes: one-cell rays of free space through walls into unknown.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub spikes: usize,
    /// Seed of the spikes.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// The map's YAML file to write; the image goes next to it as .pgm.
    #[arg(short, long, value_name = "OUT.yaml")]
    pub output: PathBuf,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: VariantArgs) -> anyhow::Result<()> {
    let yaml = &args.output;
    if yaml.extension().is_none_or(|e| e != "yaml" && e != "yml") {
        bail!(
            "{}: the output must be a map_server YAML file ending in .yaml",
            yaml.display()
        );
    }
    if let Some(deg) = args.rotate
        && !deg.is_finite()
    {
        bail!("--rotate is {deg}: it must be a finite number of degrees");
    }
    if let Some(r) = args.resolution
        && !(r.is_finite() && r > 0.0)
    {
        bail!("--resolution is {r}: it must be a positive number of metres per cell, e.g. 0.1");
    }
    let pgm = yaml.with_extension("pgm");
    if !args.force {
        // Check both before reading the map, so that a refusal is quick and writes nothing.
        for p in [yaml, &pgm] {
            if p.exists() {
                bail!(
                    "{} exists; choose another -o or pass --force to overwrite",
                    p.display()
                );
            }
        }
    }
    let map = load_map(&args.map)?;
    let started = Instant::now();
    let mut grid = map.grid;
    let mut done = Vec::new();
    if let Some(deg) = args.rotate {
        grid = variant::rotate(&grid, deg.to_radians())?;
        done.push(format!("rotated {deg}°"));
    }
    if let Some(r) = args.resolution {
        grid = variant::resample(&grid, r)?;
        done.push(format!("resampled to {r} m"));
    }
    if args.grey_walls {
        grid = variant::grey_walls(&grid);
        done.push("grey walls".to_owned());
    }
    if args.spikes > 0 {
        grid = variant::spikes(&grid, args.spikes, args.seed)?;
        done.push(format!("{} spikes (seed {})", args.spikes, args.seed));
    }
    let elapsed = started.elapsed();
    let options = SaveOptions {
        overwrite: args.force,
        ..SaveOptions::default()
    };
    save_map(&grid, yaml, &options)?;
    let c = grid.counts();
    println!(
        "wrote {} + {}: {}\n  {} × {} cells at {} m/cell, origin ({:.3}, {:.3}, {}); free {}, occupied {}, unknown {}; made in {:.1} ms",
        yaml.display(),
        pgm.display(),
        if done.is_empty() {
            "a copy (no operation asked for)".to_owned()
        } else {
            done.join(", ")
        },
        grid.width(),
        grid.height(),
        grid.resolution(),
        grid.origin().x,
        grid.origin().y,
        grid.origin().theta,
        c.free,
        c.occupied,
        c.unknown,
        elapsed.as_secs_f64() * 1e3,
    );
    Ok(())
}
