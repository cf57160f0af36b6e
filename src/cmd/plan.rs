//! `appeal plan`: the MDPgoto planner on its own — a navigation policy for a goal and the optimal
//! path from a start, or a check against the MovingAI grid benchmarks.
//!
//! Map mode prints the path length and the planning time, split into the cost map (distance
//! transform and step costs, done once per map), the policy (done once per goal) and the path
//! extraction (done at every ApproachPoint expansion), and can draw the path on the map.
//!
//! MovingAI mode checks the planner's pure shortest-path mode (8-connected, costs 1 and √2, no
//! corner cutting) against every scenario of a `.scen` file and prints the scenarios checked,
//! the mismatches and the time per query.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use appeal_core::Vec2;
use appeal_map::load_map;
use appeal_mdp::movingai::{Method, check_scenarios, parse_map, parse_scenarios};
use appeal_mdp::{CostMap, CostMapConfig, PolicySolver, ValueIterationConfig};
use appeal_viz::{Colour, Corner, LegendEntry, MapPicture, Stroke};
use clap::ValueEnum;

/// Plan an optimal path with the MDP planner, or check it against MovingAI benchmarks.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The map (ROS map_server YAML).
    #[arg(required_unless_present = "movingai", conflicts_with = "movingai")]
    pub map: Option<PathBuf>,
    /// Start point X,Y in the map frame (metres).
    #[arg(long, value_name = "X,Y", required_unless_present = "movingai")]
    pub from: Option<Vec2>,
    /// Goal point X,Y in the map frame (metres).
    #[arg(long, value_name = "X,Y", required_unless_present = "movingai")]
    pub to: Option<Vec2>,
    /// Robot radius, metres: cells closer to an obstacle are not traversable.
    #[arg(long, default_value_t = CostMapConfig::default().robot_radius, value_name = "M")]
    pub radius: f64,
    /// Clearance from which on a cell costs only its length, metres.
    #[arg(long, default_value_t = CostMapConfig::default().preferred_clearance, value_name = "M")]
    pub clearance: f64,
    /// Weight of the clearance cost (0: shortest path among traversable cells).
    #[arg(long, default_value_t = CostMapConfig::default().clearance_weight, value_name = "W")]
    pub weight: f64,
    /// Solve the MDP with slipping moves by value iteration: the probability that a move ends
    /// 45° off. Without it, the exact deterministic policy (Dijkstra).
    #[arg(long, value_name = "P")]
    pub slip: Option<f64>,
    /// Draw the map and the path into this PNG.
    #[arg(short = 'o', long = "out", value_name = "PATH.png")]
    pub out: Option<PathBuf>,
    /// Overwrite the picture if it exists.
    #[arg(long)]
    pub force: bool,
    /// A MovingAI `.map` file: check the benchmark's scenarios instead.
    #[arg(long, value_name = "FILE.map")]
    pub movingai: Option<PathBuf>,
    /// The scenarios (default: the map's path with `.scen` appended).
    #[arg(long, value_name = "FILE.map.scen", requires = "movingai")]
    pub scen: Option<PathBuf>,
    /// How to compute the benchmark lengths.
    #[arg(long, value_enum, default_value_t = MethodArg::Policy, requires = "movingai")]
    pub method: MethodArg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The planner's Dijkstra (one search per distinct start); slow on large maps.
    Policy,
    /// Jump point search on the same cost map; fast single queries.
    Jps,
}

pub fn run(args: PlanArgs) -> anyhow::Result<()> {
    if let Some(map) = &args.movingai {
        return run_movingai(map, args.scen.as_deref(), args.method);
    }
    let (Some(map), Some(from), Some(to)) = (&args.map, args.from, args.to) else {
        bail!("give a map with --from X,Y and --to X,Y, or --movingai FILE.map");
    };
    if let Some(out) = args.out.as_ref().filter(|o| o.exists() && !args.force) {
        bail!(
            "{} exists; choose another name or pass --force",
            out.display()
        );
    }
    let t = Instant::now();
    let file = load_map(map).with_context(|| format!("loading {}", map.display()))?;
    let grid = file.grid;
    println!(
        "map: {} ({}×{} cells at {} m, loaded in {:.1} ms)",
        map.display(),
        grid.width(),
        grid.height(),
        grid.resolution(),
        ms(t)
    );
    let params = CostMapConfig {
        robot_radius: args.radius,
        preferred_clearance: args.clearance,
        clearance_weight: args.weight,
        ..Default::default()
    };
    let t = Instant::now();
    let cm = Arc::new(CostMap::new(&grid, params)?);
    println!(
        "cost map: {} traversable cells (radius {} m, preferred clearance {} m, weight {}), {:.1} ms",
        cm.traversable_cells(),
        params.robot_radius,
        params.preferred_clearance,
        params.clearance_weight,
        ms(t)
    );
    let solver = match args.slip {
        None => PolicySolver::ShortestPath,
        Some(slip) => PolicySolver::ValueIteration(ValueIterationConfig {
            slip,
            ..Default::default()
        }),
    };
    let t = Instant::now();
    let policy = solver.solve(&cm, to)?;
    let policy_ms = ms(t);
    let sweeps = match solver {
        PolicySolver::ShortestPath => "exact shortest-path policy (Dijkstra)".to_owned(),
        PolicySolver::ValueIteration(p) => format!(
            "value iteration, slip {}, {} sweeps, residual {:.1e} m",
            p.slip,
            policy.sweep_stats().sweeps,
            policy.sweep_stats().residual
        ),
    };
    println!(
        "policy: {sweeps}; {} cells reach the goal; {policy_ms:.2} ms",
        policy.reachable_cells()
    );
    let t = Instant::now();
    let path = policy.path_from(from)?;
    let path_us = t.elapsed().as_secs_f64() * 1e6;
    println!(
        "path: {:.3} m, {} vertices, {} grid cells, cost {:.3} m; extracted in {:.1} µs",
        path.length(),
        path.points().len(),
        path.cells().len(),
        path.cost(),
        path_us
    );
    println!(
        "planning time: {:.2} ms (policy {policy_ms:.2} ms + path {:.3} ms)",
        policy_ms + path_us / 1e3,
        path_us / 1e3
    );
    if let Some(out) = &args.out {
        let mut pic = MapPicture::occupancy(&grid)?;
        pic.polyline(path.points(), Stroke::new(Colour::BLUE, 2))?;
        pic.disc(from, 0.15, Colour::GREEN)?;
        pic.disc(to, 0.15, Colour::RED)?;
        pic.legend(
            &[
                LegendEntry::line(format!("path {:.2} m", path.length()), Colour::BLUE),
                LegendEntry::dot("start", Colour::GREEN),
                LegendEntry::dot("goal", Colour::RED),
            ],
            Corner::TopRight,
        )?;
        super::common::write_file(out, pic.png_bytes()?)?;
        println!("picture: {}", out.display());
    }
    Ok(())
}

fn run_movingai(map_path: &Path, scen: Option<&Path>, method: MethodArg) -> anyhow::Result<()> {
    let scen_path = scen.map(Path::to_path_buf).unwrap_or_else(|| {
        let mut p = map_path.as_os_str().to_owned();
        p.push(".scen");
        PathBuf::from(p)
    });
    let open = |p: &Path| {
        File::open(p)
            .map(BufReader::new)
            .with_context(|| format!("cannot open {}", p.display()))
    };
    let map = parse_map(open(map_path)?, &map_path.display().to_string())?;
    let scenarios = parse_scenarios(open(&scen_path)?, &scen_path.display().to_string())?;
    let method = match method {
        MethodArg::Policy => Method::Policy,
        MethodArg::Jps => Method::JumpPoint,
    };
    let t = Instant::now();
    let report = check_scenarios(&map, &scenarios, method).map_err(anyhow::Error::msg)?;
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{}: {}×{} map, {} scenarios checked, {} mismatches",
        scen_path.display(),
        map.width,
        map.height,
        report.checked,
        report.mismatches.len()
    );
    println!(
        "method {method:?}: {} searches, {:.1} µs per query ({:.2} s in all); largest |error| {:.3e}",
        report.searches,
        secs * 1e6 / report.checked.max(1) as f64,
        secs,
        report.max_abs_error
    );
    for m in report.mismatches.iter().take(5) {
        let s = &m.scenario;
        println!(
            "  mismatch, line {}: ({}, {}) → ({}, {}): file {} , computed {}",
            s.line,
            s.start.0,
            s.start.1,
            s.goal.0,
            s.goal.1,
            s.optimal_length,
            m.computed
                .map_or("no path".to_owned(), |v| format!("{v:.8}"))
        );
    }
    if !report.mismatches.is_empty() {
        bail!(
            "{} of {} scenarios do not match",
            report.mismatches.len(),
            report.checked
        );
    }
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
