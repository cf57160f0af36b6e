//! `appeal drive`: one drive with SetTarget through the simulator — for tuning the behaviour layer.
//!
//! The robot drives the elementary task SetTarget(x, y, d) to `--to`, after passing any `--via`
//! points (each a SetTarget of precision 0.5 m, so the robot keeps its speed through them). A
//! single far target needs the local planner to find its way round corners, and the local grid
//! is only 6 m across: for targets rooms away, give `--via` points along the way (the execution
//! layer's MDP planner does this with ApproachPoints in `appeal run`).
//!
//! Which pose the behaviour layer sees: `--pose truth` (default) stands in for the execution
//! layer's localisation; `--pose odometry` drives on dead reckoning, which drifts.
//!
//! Writes `OUT/trace.jsonl` (one record per control step, [`appeal_behaviour::trace`]),
//! `OUT/trajectory.png` (map, driven path, obstacles met) and the resolved configs
//! `OUT/sim.toml` and `OUT/behaviour.json`.

use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::common::{OutputArgs, SeedArg};
use anyhow::{Context, bail};
use appeal_agent::AgentConfig;
use appeal_agent::run::StepView;
use appeal_behaviour::scan_points::ScanObstacles;
use appeal_behaviour::trace::{TraceRecord, TraceWriter, status_label};
use appeal_behaviour::{BehaviourContext, SetTarget, TaskStatus, run_task};
use appeal_core::{Pose2, RobotEvent, Twist, Vec2};
use appeal_map::{Goal, OccupancyGrid, load_map};
use appeal_record::{RecordedRun, RunSource, RunSpec};
use appeal_sim::SimRobot;
use appeal_viz::{Colour, Corner, LegendEntry, MapPicture, Stroke};
use clap::ValueEnum;

/// Drive the simulated robot with SetTarget from a start pose to a target point.
#[derive(Debug, clap::Args)]
#[command(mut_arg("seed", |a| a
    .help("Seed of the simulator's noise, boxes and people")
    .default_value("0")))]
pub struct DriveArgs {
    /// The map (ROS map_server YAML).
    pub map: PathBuf,
    /// Start pose X,Y,THETA in the map frame (metres, radians).
    #[arg(long, value_name = "X,Y,THETA")]
    pub from: Pose2,
    /// Target point X,Y in the map frame (metres).
    #[arg(long, value_name = "X,Y")]
    pub to: Vec2,
    /// Points to pass on the way, in order (repeat the option).
    #[arg(long, value_name = "X,Y")]
    pub via: Vec<Vec2>,
    /// Precision d of the final SetTarget, metres.
    #[arg(long, default_value_t = 0.2, value_name = "D")]
    pub precision: f64,
    #[command(flatten)]
    pub seed: SeedArg,
    /// How the world differs from the map (WORLD.toml: boxes, people, noise).
    #[arg(long, value_name = "WORLD.toml")]
    pub world: Option<PathBuf>,
    /// A full simulator config (SIM.toml); defaults to the Pioneer II defaults.
    #[arg(long, value_name = "SIM.toml")]
    pub sim: Option<PathBuf>,
    /// The pose the behaviour layer sees.
    #[arg(long, value_enum, default_value_t = PoseSource::Truth)]
    pub pose: PoseSource,
    /// Give up after this much robot time, seconds.
    #[arg(long, default_value_t = 600.0, value_name = "S")]
    pub limit: f64,
    #[command(flatten)]
    pub record: super::record::RecordArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PoseSource {
    /// The simulator's true pose, standing in for the execution layer's localisation.
    Truth,
    /// Dead-reckoned odometry, started at the true start pose.
    Odometry,
}

/// Precision of the `--via` SetTargets, metres.
const VIA_PRECISION: f64 = 0.5;

pub fn run(args: DriveArgs) -> anyhow::Result<()> {
    if !(args.precision.is_finite() && args.precision > 0.0) {
        bail!(
            "--precision must be a positive number of metres, got {}",
            args.precision
        );
    }
    if !(args.limit.is_finite() && args.limit > 0.0) {
        bail!(
            "--limit must be a positive number of seconds, got {}",
            args.limit
        );
    }
    let outputs = [
        "trace.jsonl",
        "trajectory.png",
        "sim.toml",
        "behaviour.json",
    ]
    .map(|f| args.output.out.join(f));
    if !args.output.force
        && let Some(p) = outputs.iter().find(|p| p.exists())
    {
        bail!("{} exists; pass --force to overwrite", p.display());
    }
    let map =
        load_map(&args.map).with_context(|| format!("cannot load map {}", args.map.display()))?;
    let grid = map.grid;
    let sim = super::common::load_sim(args.sim.as_deref(), args.world.as_deref())?;
    let behaviour = AgentConfig::default()
        .for_robot(sim.robot.limits())
        .behaviour;
    let ctx = BehaviourContext::new(&grid, behaviour.clone())?;

    let mut targets: Vec<(Vec2, f64)> = args.via.iter().map(|&p| (p, VIA_PRECISION)).collect();
    targets.push((args.to, args.precision));
    for (k, (p, _)) in targets.iter().enumerate() {
        if grid.to_cell(*p).is_none() {
            bail!("target {} ({}, {}) is off the map", k + 1, p.x, p.y);
        }
    }
    let keep: Vec<Vec2> = targets.iter().map(|t| t.0).collect();
    let mut robot = SimRobot::builder(&grid, &sim)
        .start(args.from)
        .seed(args.seed.seed)
        .keep_clear(&keep)
        .build()
        .with_context(|| format!("cannot place the robot at {:?}", args.from))?;

    fs::create_dir_all(&args.output.out)
        .with_context(|| format!("cannot create {}", args.output.out.display()))?;
    let mut recorder = match &args.record.record {
        Some(path) => {
            let goals = targets
                .iter()
                .enumerate()
                .map(|(k, &(p, _))| Goal {
                    name: format!("target{}", k + 1),
                    x: p.x,
                    y: p.y,
                })
                .collect();
            let run = RecordedRun {
                run: RunSpec {
                    source: RunSource::Drive,
                    command: std::env::args().collect(),
                    seed: args.seed.seed,
                    policy_seed: args.seed.seed,
                    policy: "none (SetTarget only)".to_owned(),
                    sequence: Vec::new(),
                    asynchronous: false,
                    faults: Vec::new(),
                },
                grid: grid.clone(),
                goals,
                sim: sim.clone(),
                agent: AgentConfig::default().for_robot(sim.robot.limits()),
                model: None,
            };
            Some(super::record::create(
                path,
                &args.record,
                args.output.force,
                &run,
            )?)
        }
        None => None,
    };
    let file = fs::File::create(&outputs[0])
        .with_context(|| format!("cannot write {}", outputs[0].display()))?;
    let mut trace = TraceWriter::new(BufWriter::new(file));
    let mut seen = ScanObstacles::new();
    let mut met: Vec<Vec2> = Vec::new();
    let mut path: Vec<Vec2> = Vec::new();
    let mut odometry: Vec<Vec2> = Vec::new();
    let mut bumps: Vec<Vec2> = Vec::new();
    let mut write_err = None;
    let mut last = TaskStatus::Done;
    let mut total = 0.0;
    let limit = Duration::from_secs_f64(args.limit);
    for (k, &(target, precision)) in targets.iter().enumerate() {
        let mut task = SetTarget::new(target, precision);
        let outcome = run_task(
            &mut robot,
            &ctx,
            &mut task,
            limit,
            |r: &SimRobot, obs| match args.pose {
                PoseSource::Truth => r.true_pose(),
                PoseSource::Odometry => obs.odometry,
            },
            |r: &SimRobot, obs, pose, status| {
                let truth = r.true_pose();
                path.push(truth.position());
                odometry.push(obs.odometry.position());
                if obs.events.contains(&RobotEvent::Collision) {
                    bumps.push(truth.position());
                }
                // Obstacles met: scan points the map does not explain, seen from the true pose.
                seen.update(&ctx, truth, &obs.scan, 4.0);
                for q in seen.points() {
                    let w = truth.transform_point(Vec2::new(q.x, q.y));
                    if met.last().is_none_or(|m| m.distance(w) > 0.05) && met.len() < 200_000 {
                        met.push(w);
                    }
                }
                let command = match status {
                    TaskStatus::Running(c) => *c,
                    _ => Twist::STOP,
                };
                if let Some(recorder) = recorder.as_mut() {
                    let view = StepView {
                        observation: obs,
                        command,
                        estimate: pose,
                        events: &[],
                    };
                    recorder.step(Some(truth), &view);
                }
                let rec = TraceRecord {
                    t: obs.stamp.as_secs_f64(),
                    true_pose: Some(truth),
                    odometry: obs.odometry,
                    pose,
                    velocity: obs.velocity,
                    command,
                    task: Some(format!(
                        "SetTarget({:.2}, {:.2}, {:.2})",
                        target.x, target.y, precision
                    )),
                    status: status_label(status),
                    events: obs.events.clone(),
                };
                if let Err(e) = trace.write(&rec) {
                    write_err.get_or_insert(e);
                }
            },
        )?;
        total += outcome.seconds();
        last = outcome.status;
        let end = robot.true_pose();
        println!(
            "SetTarget {}/{} ({:.2}, {:.2}, d = {:.2}): {} after {:.1} s at ({:.2}, {:.2})",
            k + 1,
            targets.len(),
            target.x,
            target.y,
            precision,
            status_label(&outcome.status),
            outcome.seconds(),
            end.x,
            end.y
        );
        if outcome.status != TaskStatus::Done {
            break;
        }
    }
    // Stop the robot: nothing follows.
    appeal_core::Robot::command(&mut robot, Twist::STOP)?;
    if let Some(e) = write_err {
        return Err(e).with_context(|| format!("cannot write {}", outputs[0].display()));
    }
    super::record::finish(recorder)?;
    let hash = trace.hash();
    let lines = trace.lines();
    trace
        .finish()
        .with_context(|| format!("cannot write {}", outputs[0].display()))?;

    let end = robot.true_pose();
    let odo_err = end.position().distance(robot.odometry().position());
    let verdict = match last {
        TaskStatus::Done => "reached".to_owned(),
        other => status_label(&other),
    };
    println!(
        "{verdict}: {total:.1} s of robot time, {:.1} m driven, {} collisions; odometry off by {odo_err:.2} m; \
         {lines} steps, trace hash {hash}",
        path_length(&path),
        bumps.len(),
    );

    super::common::write_file(&outputs[2], sim.to_toml_string())?;
    super::common::write_file(&outputs[3], serde_json::to_string_pretty(&behaviour)?)?;
    let title = format!(
        "appeal drive: {verdict} after {total:.1} s (seed {})",
        args.seed.seed
    );
    let picture = Trajectory {
        path: &path,
        odometry: &odometry,
        met: &met,
        bumps: &bumps,
        targets: &keep,
        start: args.from,
        boxes: robot
            .boxes()
            .iter()
            .map(|b| (b.centre, b.width, b.depth))
            .collect(),
        title: &title,
    };
    picture
        .save(&grid, &outputs[1])
        .with_context(|| format!("cannot draw {}", outputs[1].display()))?;
    println!("wrote {}", args.output.out.display());
    Ok(())
}

fn path_length(p: &[Vec2]) -> f64 {
    p.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The picture of a drive: the map, the true path, the odometry path, the obstacles the laser met
/// that the map does not have, the boxes, collisions, targets and the start. Reused by the commands
/// that drive the robot.
pub(crate) struct Trajectory<'a> {
    pub path: &'a [Vec2],
    pub odometry: &'a [Vec2],
    pub met: &'a [Vec2],
    pub bumps: &'a [Vec2],
    pub targets: &'a [Vec2],
    pub start: Pose2,
    /// Boxes of the true world: centre, width, depth.
    pub boxes: Vec<(Vec2, f64, f64)>,
    pub title: &'a str,
}

impl Trajectory<'_> {
    pub(crate) fn save(&self, grid: &OccupancyGrid, path: &Path) -> anyhow::Result<()> {
        let mut pic = MapPicture::occupancy(grid)?;
        for &(c, w, d) in &self.boxes {
            let (hw, hd) = (w / 2.0, d / 2.0);
            let corners = [(-hw, -hd), (hw, -hd), (hw, hd), (-hw, hd), (-hw, -hd)]
                .map(|(x, y)| c + Vec2::new(x, y));
            pic.polyline(&corners, Stroke::new(Colour::ORANGE, 2))?;
        }
        for &m in self.met {
            pic.disc(m, 0.03, Colour::PURPLE)?;
        }
        if self.odometry.len() > 1 {
            pic.polyline(self.odometry, Stroke::new(Colour::GREY, 1))?;
        }
        if self.path.len() > 1 {
            pic.polyline(self.path, Stroke::new(Colour::BLUE, 2))?;
        }
        for &t in self.targets {
            pic.circle(t, 0.15, Stroke::new(Colour::GREEN, 2))?;
        }
        for &b in self.bumps {
            pic.circle(b, 0.25, Stroke::new(Colour::RED, 2))?;
        }
        pic.pose(self.start, 0.5, Colour::GREEN)?;
        pic.title(self.title)?;
        pic.legend(
            &[
                LegendEntry::line("driven (true pose)", Colour::BLUE),
                LegendEntry::line("odometry", Colour::GREY),
                LegendEntry::dot("obstacles met, not on the map", Colour::PURPLE),
                LegendEntry::line("boxes", Colour::ORANGE),
                LegendEntry::line("targets", Colour::GREEN),
                LegendEntry::line("collisions", Colour::RED),
            ],
            Corner::TopRight,
        )?;
        super::common::write_file(path, pic.png_bytes()?)
    }
}
