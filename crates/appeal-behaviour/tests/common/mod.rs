//! Shared helpers of the behaviour layer's closed-loop tests: small maps drawn as text, and a
//! drive of one task through the simulator.
#![allow(dead_code)]

use appeal_behaviour::trace::{TraceRecord, TraceWriter, status_label};
use appeal_behaviour::{
    BehaviourConfig, BehaviourContext, ElementaryTask, TaskOutcome, TaskStatus, run_task,
};
use appeal_core::{Pose2, Robot, Twist, Vec2};
use appeal_map::{Cell, Occupancy, OccupancyGrid};
use appeal_sim::{SimConfig, SimRobot};
use std::time::Duration;

/// A grid from text rows (top row first): `#` occupied, anything else free. Each character is a
/// `block` × `block` metre square drawn at `res` metres per cell.
pub fn draw(rows: &[&str], block: f64, res: f64) -> OccupancyGrid {
    let k = (block / res).round() as usize;
    let h = rows.len();
    let w = rows.iter().map(|r| r.chars().count()).max().unwrap();
    let mut g = OccupancyGrid::filled(w * k, h * k, res, Pose2::IDENTITY, Occupancy::Free);
    for (row, line) in rows.iter().enumerate() {
        for (col, ch) in line.chars().enumerate() {
            if ch == '#' {
                let y0 = (h - 1 - row) * k;
                for y in y0..y0 + k {
                    for x in col * k..(col + 1) * k {
                        g.set(Cell::new(x, y), Occupancy::Occupied);
                    }
                }
            }
        }
    }
    g
}

/// Occupies the cells whose centres lie in the axis-aligned box [x0, x1] × [y0, y1].
pub fn fill(g: &mut OccupancyGrid, x0: f64, y0: f64, x1: f64, y1: f64) {
    for y in 0..g.height() {
        for x in 0..g.width() {
            let c = g.to_world(Cell::new(x, y));
            if c.x >= x0 && c.x <= x1 && c.y >= y0 && c.y <= y1 {
                g.set(Cell::new(x, y), Occupancy::Occupied);
            }
        }
    }
}

/// The behaviour context of a map, limited to the simulated robot's speeds.
pub fn context(map: &OccupancyGrid, sim: &SimConfig) -> BehaviourContext {
    let mut c = BehaviourConfig::default();
    c.dwa = c.dwa.limited_to(sim.robot.v_max, sim.robot.omega_max());
    BehaviourContext::new(map, c).unwrap()
}

/// What a test drive produced.
pub struct Drive {
    pub outcome: TaskOutcome,
    /// True poses, one per control step.
    pub path: Vec<Pose2>,
    /// Measured velocities (the encoders'), one per control step.
    pub velocities: Vec<Twist>,
    /// True velocities at the same instants (ground truth, for checks of the physics).
    pub true_velocities: Vec<Twist>,
    pub collided: bool,
    pub trace_hash: String,
    pub robot: SimRobot,
}

/// Which pose the task sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PoseSource {
    /// Ground truth: ideal localisation.
    Truth,
    /// Odometry (started at the true start pose, so in the map frame until it drifts).
    Odometry,
}

/// Drives `task` through a simulated robot living in `world` while the behaviour layer knows
/// `ctx`'s map (the two differ when the world has obstacles the map lacks).
pub fn drive_in<T: ElementaryTask + ?Sized>(
    world: &OccupancyGrid,
    ctx: &BehaviourContext,
    sim: &SimConfig,
    start: Pose2,
    seed: u64,
    source: PoseSource,
    task: &mut T,
) -> Drive {
    let robot = SimRobot::builder(world, sim)
        .start(start)
        .seed(seed)
        .build()
        .unwrap();
    drive_robot(robot, ctx, source, task)
}

/// Drives `task` with an already built robot.
pub fn drive_robot<T: ElementaryTask + ?Sized>(
    mut robot: SimRobot,
    ctx: &BehaviourContext,
    source: PoseSource,
    task: &mut T,
) -> Drive {
    let mut path = Vec::new();
    let mut velocities = Vec::new();
    let mut true_velocities = Vec::new();
    let mut collided = false;
    let mut trace = TraceWriter::new(std::io::sink());
    let name = task.name().to_owned();
    let outcome = run_task(
        &mut robot,
        ctx,
        task,
        Duration::from_secs(300),
        |r: &SimRobot, obs| match source {
            PoseSource::Truth => r.true_pose(),
            PoseSource::Odometry => obs.odometry,
        },
        |r: &SimRobot, obs, pose, status| {
            path.push(r.true_pose());
            velocities.push(obs.velocity);
            true_velocities.push(r.true_velocity());
            collided |= !obs.events.is_empty();
            let command = match status {
                TaskStatus::Running(c) => *c,
                _ => Twist::STOP,
            };
            trace
                .write(&TraceRecord {
                    t: obs.stamp.as_secs_f64(),
                    true_pose: Some(r.true_pose()),
                    odometry: obs.odometry,
                    pose,
                    velocity: obs.velocity,
                    command,
                    task: Some(name.clone()),
                    status: status_label(status),
                    events: obs.events.clone(),
                })
                .unwrap();
        },
    )
    .unwrap();
    let _ = robot.observe();
    Drive {
        outcome,
        path,
        velocities,
        true_velocities,
        collided,
        trace_hash: trace.hash(),
        robot,
    }
}

/// The smallest distance between the robot's centre and any occupied cell's square over a path.
pub fn min_wall_distance(world: &OccupancyGrid, path: &[Pose2]) -> f64 {
    let r = world.resolution();
    let mut best = f64::INFINITY;
    for p in path {
        let q = p.position();
        let Some(c) = world.to_cell(q) else {
            return 0.0;
        };
        let span = 12i64;
        for dy in -span..=span {
            for dx in -span..=span {
                let (x, y) = (c.x as i64 + dx, c.y as i64 + dy);
                if x < 0 || y < 0 || x >= world.width() as i64 || y >= world.height() as i64 {
                    continue;
                }
                let cell = Cell::new(x as usize, y as usize);
                if world.is_free(cell) {
                    continue;
                }
                let m = world.to_world(cell);
                let ddx = ((q.x - m.x).abs() - r / 2.0).max(0.0);
                let ddy = ((q.y - m.y).abs() - r / 2.0).max(0.0);
                best = best.min(ddx.hypot(ddy));
            }
        }
    }
    best
}

pub fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}
