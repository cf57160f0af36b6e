//! `appeal map goals`: goals spread evenly over a map that came without a goals file.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use appeal_agent::AgentConfig;
use appeal_map::goals::DEFAULT_SPREAD_CLEARANCE;
use appeal_map::{GoalSpread, load_map, save_goals, spread_goals, validate_goals_for_radius};

/// Spread N goals over a map: in the largest region the robot can roam, each with room around it,
/// as far from each other as they can be (farthest-point spread from a seeded first goal). Writes
/// a goals file (g0, g1, …) that `run`, `serve` and the experiments read.
#[derive(Debug, clap::Args)]
pub struct GoalsArgs {
    /// The map's YAML file.
    pub map: PathBuf,
    /// How many goals.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub count: usize,
    /// Least distance of a goal to walls, unknown space and the map's edge, metres.
    #[arg(long, default_value_t = DEFAULT_SPREAD_CLEARANCE, value_name = "M", allow_negative_numbers = true)]
    pub clearance: f64,
    /// The robot's radius, metres (default: the clearance the execution layer plans with on this
    /// map, so that every goal is one `appeal run` can reach).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub robot_radius: Option<f64>,
    /// The laser's range, metres: goals are kept where a scan would see the map.
    #[arg(long, default_value_t = appeal_sim::LaserConfig::default().range_max, value_name = "M", allow_negative_numbers = true)]
    pub laser_range: f64,
    /// The least share of directions (0–1) in which a scan from a goal meets mapped structure
    /// within the laser's range; 0 places goals anywhere, even where the robot cannot localize.
    #[arg(long, default_value_t = appeal_map::laser_view::MIN_VIEW_SHARE, value_name = "SHARE", allow_negative_numbers = true)]
    pub min_view: f64,
    /// Seed of the first goal's draw; the same map, flags and seed give the same file.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// The goals file to write.
    #[arg(short, long, value_name = "GOALS.yaml")]
    pub output: PathBuf,
    /// Overwrite the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: GoalsArgs) -> anyhow::Result<()> {
    if args.count == 0 {
        bail!("--count 0: ask for at least one goal");
    }
    if !(args.clearance.is_finite() && args.clearance >= 0.0) {
        bail!(
            "--clearance is {}: it must be a number of metres ≥ 0 (default {DEFAULT_SPREAD_CLEARANCE})",
            args.clearance
        );
    }
    if !(args.laser_range.is_finite() && args.laser_range > 0.0) {
        bail!(
            "--laser-range is {}: it must be a number of metres > 0",
            args.laser_range
        );
    }
    if !(0.0..=1.0).contains(&args.min_view) {
        bail!(
            "--min-view is {}: it must be a share in [0, 1]",
            args.min_view
        );
    }
    if let Some(r) = args.robot_radius.filter(|r| !(r.is_finite() && *r >= 0.0)) {
        bail!("--robot-radius is {r}: it must be a number of metres ≥ 0");
    }
    if args.output.exists() && !args.force {
        bail!(
            "{} exists; pass --force to overwrite it",
            args.output.display()
        );
    }
    let map = load_map(&args.map)?;
    let robot_radius = args
        .robot_radius
        .unwrap_or_else(|| AgentConfig::default().planning_radius(map.grid.resolution()));
    let started = Instant::now();
    let spread = GoalSpread {
        count: args.count,
        clearance: args.clearance,
        robot_radius,
        seed: args.seed,
        laser_range: args.laser_range,
        min_view_share: args.min_view,
    };
    let out = spread_goals(&map.grid, &spread)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.map.display()))?;
    let elapsed = started.elapsed();
    // The check every goals file goes through, on what is about to be written.
    validate_goals_for_radius(&map.grid, robot_radius, &out.goals)?;
    save_goals(&args.output, &out.goals, args.force)?;
    let spacing = match out.min_distance {
        Some(d) => format!("{d:.2} m apart at least"),
        None => "one goal".to_owned(),
    };
    println!(
        "wrote {}: {} goals (g0–g{}), {spacing}; clearance ≥ {} m, robot radius {} m, seed {}\n  \
         region {:.1} m² ({} cells), {} candidate cells{}{}; spread in {:.1} ms",
        args.output.display(),
        out.goals.len(),
        out.goals.len() - 1,
        args.clearance.max(robot_radius),
        robot_radius,
        args.seed,
        out.region_area_m2,
        out.region_cells,
        out.candidates,
        if out.stride > 1 {
            format!(" (best of each {0}×{0} block)", out.stride)
        } else {
            String::new()
        },
        if out.unseen > 0 {
            format!(
                ", {} more left out where the laser ({} m) sees the map in under {:.0} % of \
                 directions",
                out.unseen,
                args.laser_range,
                100.0 * args.min_view
            )
        } else {
            String::new()
        },
        elapsed.as_secs_f64() * 1e3,
    );
    Ok(())
}
