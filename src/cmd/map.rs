//! `appeal map …`: look at a map_server map — its numbers (`info`) and its pictures (`render`).
//!
//! A subcommand group: each variant of [`MapCommand`] is one verb with its own arguments, so new
//! verbs (`generate`, `build`, `goals`, `variant`) are one variant and one match arm each.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{MapFile, PassageClass, Segmentation, SegmentationConfig, load_map};
use appeal_viz::{
    ClearanceStyle, LegendEntry, MapPicture, Scale, clearance_layer, occupancy_layer,
    segmentation_layer, segmentation_legend, viridis,
};
use clap::{Subcommand, ValueEnum};
use serde::Serialize;

/// Look at a ROS map_server map (YAML + PGM/PNG): sizes, main axes and the passage segmentation.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    #[command(subcommand)]
    pub command: MapCommand,
}

#[derive(Debug, Subcommand)]
pub enum MapCommand {
    /// Print a map's size, resolution, origin, cell counts, main axes and the cells and area of
    /// each passage class (narrow passage, passage, free passage; the paper's Figure 3).
    Info(InfoArgs),
    /// Draw a map layer as PNG: occupancy, clearance (distance to the nearest obstacle) or the
    /// passage segmentation with its legend.
    Render(RenderArgs),
    /// Generate an office floor from a seed: a map_server map (OUT.yaml + OUT.pgm) and its goals
    /// file (OUT.goals.yaml). The bundled default map of the demo and the experiments.
    Generate(super::map_generate::GenerateArgs),
    /// Build an occupancy map from a CARMEN robot log with known (corrected) poses and write it
    /// as a map_server map (OUT.yaml + OUT.pgm).
    Build(super::map_build::BuildArgs),
    /// Spread goals over a map (largest region the robot can roam, farthest apart) and write a
    /// goals file.
    Goals(super::map_goals::GoalsArgs),
    /// Write a variant of a map: rotated, resampled, grey walls, laser-ray spikes (OUT.yaml +
    /// OUT.pgm).
    Variant(super::map_variant::VariantArgs),
}

/// Segmentation thresholds, shared by `info` and `render`.
#[derive(Debug, Clone, clap::Args)]
pub struct SegmentationOpts {
    /// A YAML file of segmentation parameters (keys of `SegmentationConfig`: narrow_max_m,
    /// passage_max_m, region_check, axis_angle_deg, axes); missing keys keep their defaults.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Widest narrow passage, metres (default 1.3).
    #[arg(long, value_name = "M")]
    pub narrow_max_m: Option<f64>,
    /// Widest passage, metres (default 2.8).
    #[arg(long, value_name = "M")]
    pub passage_max_m: Option<f64>,
}

impl SegmentationOpts {
    fn resolve(&self) -> anyhow::Result<SegmentationConfig> {
        let mut p = match &self.params {
            Some(path) => {
                let text = std::fs::read_to_string(path).with_context(|| {
                    format!("cannot read segmentation parameters {}", path.display())
                })?;
                serde_norway::from_str::<SegmentationConfig>(&text)
                    .with_context(|| format!("bad segmentation parameters in {}", path.display()))?
            }
            None => SegmentationConfig::default(),
        };
        if let Some(v) = self.narrow_max_m {
            p.narrow_max_m = v;
        }
        if let Some(v) = self.passage_max_m {
            p.passage_max_m = v;
        }
        p.validate()?;
        Ok(p)
    }
}

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// The map's YAML file.
    pub map: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub segmentation: SegmentationOpts,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Layer {
    /// Free white, occupied black, unknown grey.
    Occupancy,
    /// Distance to the nearest obstacle (viridis: dark is close).
    Clearance,
    /// Narrow passage / passage / free passage, like the paper's Figure 3.
    Segmentation,
}

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The map's YAML file.
    pub map: PathBuf,
    /// The PNG file to write.
    #[arg(short, long, value_name = "PNG")]
    pub output: PathBuf,
    /// What to draw.
    #[arg(long, value_enum, default_value_t = Layer::Segmentation)]
    pub layer: Layer,
    /// Overwrite the output file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Enlarge small maps (by an integer factor) until the long side has this many pixels.
    #[arg(long, default_value_t = 800, value_name = "PX")]
    pub min_size: u32,
    /// Shrink large maps until the long side has at most this many pixels.
    #[arg(long, default_value_t = 4000, value_name = "PX")]
    pub max_size: u32,
    /// Clearance layer: distances at or above this many metres get the top colour.
    #[arg(long, default_value_t = 2.0, value_name = "M")]
    pub clearance_max_m: f64,
    /// A title drawn at the top left (default: the map file's name and the layer).
    #[arg(long)]
    pub title: Option<String>,
    #[command(flatten)]
    pub segmentation: SegmentationOpts,
}

pub fn run(args: MapArgs) -> anyhow::Result<()> {
    match args.command {
        MapCommand::Info(a) => info(a),
        MapCommand::Render(a) => render(a),
        MapCommand::Generate(a) => super::map_generate::run(a),
        MapCommand::Build(a) => super::map_build::run(a),
        MapCommand::Goals(a) => super::map_goals::run(a),
        MapCommand::Variant(a) => super::map_variant::run(a),
    }
}

fn load(path: &Path) -> anyhow::Result<MapFile> {
    // MapError names the file and the field already.
    let file = load_map(path)?;
    super::common::warn_about_map(path, &file.grid);
    Ok(file)
}

/// Writes `text` to stdout; a closed pipe (`appeal map info … | head`) is not an error.
fn print_out(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

#[derive(Debug, Serialize)]
struct ClassInfo {
    class: PassageClass,
    cells: usize,
    area_m2: f64,
    /// Share of the free cells, percent.
    percent_of_free: f64,
}

#[derive(Debug, Serialize)]
struct Info {
    map: PathBuf,
    width: usize,
    height: usize,
    resolution: f64,
    size_m: [f64; 2],
    origin: [f64; 3],
    free: usize,
    occupied: usize,
    unknown: usize,
    /// Both main axes in the world frame, degrees.
    main_axes_deg: [f64; 2],
    /// The first main axis in the grid (image) frame, degrees in (−45, 45].
    main_axis_grid_deg: f64,
    /// Share of the boundary vote near the main axes (0: no walls, 1: perfectly rectilinear).
    main_axes_strength: f64,
    segmentation: SegmentationConfig,
    classes: Vec<ClassInfo>,
    load_ms: f64,
    segmentation_ms: f64,
}

fn info(args: InfoArgs) -> anyhow::Result<()> {
    let params = args.segmentation.resolve()?;
    let t0 = Instant::now();
    let file = load(&args.map)?;
    let load_ms = ms(t0);
    let t1 = Instant::now();
    let seg = Segmentation::compute(&file.grid, &params)?;
    let segmentation_ms = ms(t1);
    let grid = &file.grid;
    let counts = grid.counts();
    let geo = grid.geometry();
    let axes = seg.axes();
    let world = axes.world_angles(geo).map(|a| round_to(a.to_degrees(), 3));
    let free = counts.free.max(1) as f64;
    let info = Info {
        map: args.map.clone(),
        width: geo.width,
        height: geo.height,
        resolution: geo.resolution,
        size_m: [
            geo.width as f64 * geo.resolution,
            geo.height as f64 * geo.resolution,
        ],
        origin: [geo.origin.x, geo.origin.y, geo.origin.theta],
        free: counts.free,
        occupied: counts.occupied,
        unknown: counts.unknown,
        main_axes_deg: world,
        main_axis_grid_deg: round_to(axes.angle.to_degrees(), 3),
        main_axes_strength: round_to(axes.strength, 3),
        segmentation: params,
        classes: PassageClass::ALL
            .iter()
            .map(|&c| ClassInfo {
                class: c,
                cells: seg.counts().get(c),
                area_m2: round_to(seg.area_m2(c), 3),
                percent_of_free: round_to(100.0 * seg.counts().get(c) as f64 / free, 2),
            })
            .collect(),
        load_ms: round_to(load_ms, 1),
        segmentation_ms: round_to(segmentation_ms, 1),
    };
    if args.json {
        return print_out(&(serde_json::to_string_pretty(&info)? + "\n"));
    }
    use std::fmt::Write;
    let mut t = String::new();
    let total = geo.len().max(1) as f64;
    let pct = |n: usize| 100.0 * n as f64 / total;
    writeln!(t, "map         {}", info.map.display())?;
    writeln!(
        t,
        "size        {} × {} cells, {:.2} m × {:.2} m at {} m/cell",
        info.width, info.height, info.size_m[0], info.size_m[1], info.resolution
    )?;
    writeln!(
        t,
        "origin      x {} m, y {} m, yaw {} rad ({:.2}°)",
        info.origin[0],
        info.origin[1],
        info.origin[2],
        info.origin[2].to_degrees()
    )?;
    writeln!(
        t,
        "cells       free {} ({:.1}%), occupied {} ({:.1}%), unknown {} ({:.1}%)",
        info.free,
        pct(info.free),
        info.occupied,
        pct(info.occupied),
        info.unknown,
        pct(info.unknown)
    )?;
    writeln!(
        t,
        "main axes   {:.2}° and {:.2}° (world frame; {:.2}° in the image), strength {:.2}",
        world[0], world[1], info.main_axis_grid_deg, info.main_axes_strength
    )?;
    writeln!(
        t,
        "segments    narrow ≤ {} m < passage ≤ {} m < free",
        params.narrow_max_m, params.passage_max_m
    )?;
    for c in &info.classes {
        writeln!(
            t,
            "  {:<15} {:>10} cells {:>10.2} m²  {:>5.1}% of free",
            c.class.name(),
            c.cells,
            c.area_m2,
            c.percent_of_free
        )?;
    }
    writeln!(
        t,
        "time        load {:.1} ms, segmentation {:.1} ms",
        info.load_ms, info.segmentation_ms
    )?;
    print_out(&t)
}

fn render(args: RenderArgs) -> anyhow::Result<()> {
    if args.output.exists() && !args.force {
        bail!(
            "{} exists; pass --force to overwrite it",
            args.output.display()
        );
    }
    if !(args.clearance_max_m.is_finite() && args.clearance_max_m > 0.0) {
        bail!(
            "--clearance-max-m is {}: it must be a positive number of metres",
            args.clearance_max_m
        );
    }
    let params = args.segmentation.resolve()?;
    let file = load(&args.map)?;
    let grid = &file.grid;
    let scale = Scale {
        min_long_side_px: args.min_size,
        max_long_side_px: args.max_size.max(1),
    };
    let name = args
        .map
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (mut picture, legend, title) = match args.layer {
        Layer::Occupancy => (
            MapPicture::new(&occupancy_layer(grid), grid.geometry(), &scale)?,
            vec![
                LegendEntry::patch("free", appeal_viz::palette::FREE),
                LegendEntry::patch("occupied", appeal_viz::palette::OCCUPIED),
                LegendEntry::patch("unknown", appeal_viz::palette::UNKNOWN),
            ],
            format!("{name}: occupancy"),
        ),
        Layer::Clearance => {
            let d = DistanceField::from_grid(grid, Obstacles::OccupiedOrUnknown);
            let style = ClearanceStyle {
                max_m: args.clearance_max_m,
            };
            let layer = clearance_layer(grid, &d, &style);
            (
                MapPicture::new(&layer, grid.geometry(), &scale)?,
                clearance_legend(args.clearance_max_m),
                format!("{name}: distance to the nearest obstacle"),
            )
        }
        Layer::Segmentation => {
            let seg = Segmentation::compute(grid, &params)?;
            let layer = segmentation_layer(grid, &seg);
            let axes = seg.axes().world_angles(grid.geometry());
            (
                MapPicture::new(&layer, grid.geometry(), &scale)?,
                segmentation_legend(&seg),
                format!(
                    "{name}: passages (narrow ≤ {} m, passage ≤ {} m; axes {:.1}°/{:.1}°)",
                    params.narrow_max_m,
                    params.passage_max_m,
                    axes[0].to_degrees(),
                    axes[1].to_degrees()
                ),
            )
        }
    };
    // Keep the legend off the map where possible: the corner with the most unknown space.
    picture.legend_in_emptiest_corner(
        &legend,
        &[
            appeal_viz::palette::UNKNOWN,
            appeal_viz::palette::SEG_UNKNOWN,
            appeal_viz::palette::WALL,
            appeal_viz::palette::OCCUPIED,
        ],
    )?;
    picture.title(args.title.as_deref().unwrap_or(&title))?;
    super::common::write_file(&args.output, picture.png_bytes()?)?;
    println!(
        "wrote {} ({} × {} px, {:?} layer)",
        args.output.display(),
        picture.width(),
        picture.height(),
        args.layer
    );
    Ok(())
}

fn clearance_legend(max_m: f64) -> Vec<LegendEntry> {
    let mut v: Vec<LegendEntry> = (0..=4)
        .map(|k| {
            let t = k as f64 / 4.0;
            let label = if k == 4 {
                format!("≥ {:.2} m", max_m)
            } else {
                format!("{:.2} m", t * max_m)
            };
            LegendEntry::patch(label, viridis(t))
        })
        .collect();
    v.push(LegendEntry::patch("wall", appeal_viz::palette::WALL));
    v.push(LegendEntry::patch(
        "unknown",
        appeal_viz::palette::SEG_UNKNOWN,
    ));
    v
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1000.0
}

fn round_to(v: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    (v * f).round() / f
}
