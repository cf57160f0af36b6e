//! `SimRobot`: the simulated Pioneer behind the [`Robot`] seam.
//!
//! One physics step (`robot.physics_step`, 10 ms by default):
//! 1. the achieved velocity ramps towards the set point (the last command, clamped to the limits
//!    and perturbed by actuation noise) at the accelerations;
//! 2. the robot drives the exact arc of the step's mean velocity; if its disc would overlap a wall,
//!    a box or a person, it stops at the last free pose along that arc (found by bisection), its
//!    velocity and set point drop to zero and a [`RobotEvent::Collision`] waits for the next
//!    observation;
//! 3. the odometry integrates the same increment, measured with drift (the observed velocity is
//!    that measurement averaged over the steps since the previous observation);
//! 4. the people walk; one who bumps into the robot stops it the same way.
//!
//! Time is a count of physics steps: `advance(dt)` runs every step that fits into the total time
//! asked for so far, so the clock never drifts from adding floats and a `dt` that is not a
//! multiple of the step carries its remainder over. The laser scans at `observe`, from the true
//! pose at that instant.

use crate::boxes::place_boxes;
use crate::faults::{Fault, FaultRecord, Faults, scale_wheels};
use crate::gauss::Gauss;
use crate::kinematics::{Limits, drive_arc};
use crate::laser::Laser;
use crate::odometry::Odometry;
use crate::people::{Crowd, Person};
use crate::rng::{Stream, stream};
use crate::world::{BoxObstacle, StaticWorld};
use crate::{SimConfig, SimError};
use appeal_core::{LaserScan, Observation, Pose2, Robot, RobotEvent, Twist, Vec2};
use appeal_map::OccupancyGrid;
use std::time::Duration;

/// Bisection steps to find the last free pose of a colliding physics step: 2⁻¹² of a 7.5 mm step.
const BISECTIONS: u32 = 12;

/// The simulated robot. Build it with [`SimRobot::builder`].
#[derive(Clone, Debug)]
pub struct SimRobot {
    config: SimConfig,
    limits: Limits,
    world: StaticWorld,
    crowd: Crowd,
    laser: Laser,
    odometry: Odometry,
    actuation: Gauss,
    radius: f64,
    pose: Pose2,
    velocity: Twist,
    /// The encoder velocity of the last observation that followed a physics step.
    measured: Twist,
    set_point: Twist,
    step: Duration,
    step_nanos: u128,
    dt: f64,
    steps: u64,
    requested: Duration,
    events: Vec<RobotEvent>,
    /// The last scan and the physics step it was taken at.
    scan: LaserScan,
    scan_at: Option<u64>,
    /// Injected faults (none unless [`SimRobot::set_faults`] scheduled some).
    faults: Faults,
    seed: u64,
}

/// Builds a [`SimRobot`]; see [`SimRobot::builder`].
#[derive(Clone, Debug)]
pub struct SimRobotBuilder<'a> {
    grid: &'a OccupancyGrid,
    config: &'a SimConfig,
    start: Pose2,
    seed: u64,
    keep_clear: Vec<Vec2>,
    odometry_start: Option<Pose2>,
}

impl<'a> SimRobotBuilder<'a> {
    /// The robot's true start pose in the map frame (default: the origin, rarely free).
    pub fn start(mut self, pose: Pose2) -> Self {
        self.start = pose;
        self
    }

    /// The seed of every random stream of the run (default 0).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Points no box may cover (the goals of a run), in the map frame.
    pub fn keep_clear(mut self, points: &[Vec2]) -> Self {
        self.keep_clear = points.to_vec();
        self
    }

    /// Where odometry starts. Default: the true start pose, i.e. the robot was told where it
    /// starts, so odometry is in the map frame until it drifts. `Pose2::IDENTITY` gives a real
    /// robot's odometry frame instead.
    pub fn odometry_start(mut self, pose: Pose2) -> Self {
        self.odometry_start = Some(pose);
        self
    }

    /// The robot, with boxes and people placed from the seed.
    pub fn build(self) -> Result<SimRobot, SimError> {
        let config = self.config.clone();
        config.validate()?;
        let start = self.start;
        if !start.is_finite() {
            return Err(SimError::StartNotFinite {
                x: start.x,
                y: start.y,
                theta: start.theta,
            });
        }
        let start = Pose2::new(start.x, start.y, start.theta);
        for (index, p) in self.keep_clear.iter().enumerate() {
            if !p.is_finite() {
                return Err(SimError::KeepClearNotFinite {
                    index,
                    x: p.x,
                    y: p.y,
                });
            }
        }
        let radius = config.robot.radius;
        let in_collision = || SimError::StartInCollision {
            x: start.x,
            y: start.y,
            radius,
        };
        if StaticWorld::new_unboxed_check(self.grid, start.position(), radius) {
            return Err(in_collision());
        }
        let boxes = place_boxes(
            self.grid,
            radius,
            &config.world.boxes,
            start.position(),
            &self.keep_clear,
            self.seed,
        )?;
        let world = StaticWorld::new(self.grid, boxes);
        if world.disc_collides(start.position(), radius) {
            return Err(in_collision());
        }
        let step = config.robot.physics_step();
        let dt = step.as_secs_f64();
        let crowd = Crowd::new(
            &world,
            &config.world.people,
            start.position(),
            radius,
            dt,
            stream(self.seed, Stream::People),
        )
        .map_err(|placed| SimError::PeopleDoNotFit {
            placed,
            wanted: config.world.people.count,
        })?;
        Ok(SimRobot {
            limits: Limits::from_config(&config.robot),
            laser: Laser::new(&config.laser, stream(self.seed, Stream::Laser)),
            odometry: Odometry::new(
                self.odometry_start.unwrap_or(start),
                &config.noise,
                stream(self.seed, Stream::Odometry),
            ),
            actuation: Gauss::new(stream(self.seed, Stream::Actuation)),
            radius,
            pose: start,
            velocity: Twist::STOP,
            measured: Twist::STOP,
            set_point: Twist::STOP,
            step,
            step_nanos: step.as_nanos(),
            dt,
            steps: 0,
            requested: Duration::ZERO,
            events: Vec::new(),
            scan: LaserScan {
                angle_min: 0.0,
                angle_increment: 0.0,
                range_max: 0.0,
                ranges: Vec::new(),
            },
            scan_at: None,
            faults: Faults::new(
                Vec::new(),
                dt,
                Gauss::new(stream(self.seed, Stream::Faults)),
            ),
            seed: self.seed,
            world,
            crowd,
            config,
        })
    }
}

impl StaticWorld {
    /// Whether the start collides with the map alone (checked before boxes are placed around it).
    fn new_unboxed_check(grid: &OccupancyGrid, p: Vec2, r: f64) -> bool {
        // A cheap local test: only the cells under the disc matter.
        let geo = grid.geometry();
        let g = geo.world_to_grid(p) * (1.0 / geo.resolution);
        let rc = r / geo.resolution;
        let (w, h) = (geo.width as f64, geo.height as f64);
        if !(g.x - rc >= 0.0 && g.y - rc >= 0.0 && g.x + rc <= w && g.y + rc <= h) {
            return true;
        }
        let (x0, x1) = (
            (g.x - rc).floor() as usize,
            ((g.x + rc).floor() as usize).min(geo.width - 1),
        );
        let (y0, y1) = (
            (g.y - rc).floor() as usize,
            ((g.y + rc).floor() as usize).min(geo.height - 1),
        );
        (y0..=y1).any(|y| {
            (x0..=x1).any(|x| {
                let blocked = crate::world::map_blocks(grid.data()[y * geo.width + x]);
                let dx = (x as f64 - g.x).max(g.x - (x as f64 + 1.0)).max(0.0);
                let dy = (y as f64 - g.y).max(g.y - (y as f64 + 1.0)).max(0.0);
                blocked && dx * dx + dy * dy < rc * rc
            })
        })
    }
}

impl SimRobot {
    /// A builder for a robot on `grid` (the map the robot was given; the true world is this map
    /// plus the config's boxes and people).
    pub fn builder<'a>(grid: &'a OccupancyGrid, config: &'a SimConfig) -> SimRobotBuilder<'a> {
        SimRobotBuilder {
            grid,
            config,
            start: Pose2::IDENTITY,
            seed: 0,
            keep_clear: Vec::new(),
            odometry_start: None,
        }
    }

    /// The validated configuration this robot runs with.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// Ground truth: the robot's true pose in the map frame.
    pub fn true_pose(&self) -> Pose2 {
        self.pose
    }

    /// Ground truth: the velocity the robot achieved in the last physics step, for observers only
    /// ([`Observation::velocity`] is the encoders' noisy, period-averaged measurement).
    pub fn true_velocity(&self) -> Twist {
        self.velocity
    }

    /// The odometry pose (what [`Observation::odometry`] reports).
    pub fn odometry(&self) -> Pose2 {
        self.odometry.pose
    }

    /// Robot time: physics steps taken × physics step.
    pub fn time(&self) -> Duration {
        Duration::from_nanos((self.step_nanos * self.steps as u128) as u64)
    }

    /// Physics steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The physics step.
    pub fn physics_step(&self) -> Duration {
        self.step
    }

    /// Ground truth: the people, where they are now.
    pub fn people(&self) -> &[Person] {
        &self.crowd.people
    }

    /// Ground truth: the unexpected boxes.
    pub fn boxes(&self) -> &[BoxObstacle] {
        &self.world.boxes
    }

    /// Ground truth: the static true world, the map with the boxes as occupied cells.
    pub fn world_grid(&self) -> &OccupancyGrid {
        &self.world.grid
    }

    /// Whether a disc of radius `r` at `p` would touch the static true world or a person now.
    pub fn disc_collides(&self, p: Vec2, r: f64) -> bool {
        self.world.disc_collides(p, r) || self.crowd.disc_collides(p, r)
    }

    /// Ground truth: the range (m) from `origin` along world angle `angle` to the first wall or
    /// box, or `max_range` (people are not included). What a noiseless laser beam would read.
    pub fn true_range(&self, origin: Vec2, angle: f64, max_range: f64) -> f64 {
        self.world.cast(origin, angle, max_range)
    }

    /// The velocity the motor controller is ramping towards (the last command, clamped and with
    /// actuation noise).
    pub fn set_point(&self) -> Twist {
        self.set_point
    }

    /// Schedules injected faults (replacing any scheduled before); see [`crate::faults`]. Their
    /// random choices come from the seed's own fault stream.
    pub fn set_faults(&mut self, schedule: Vec<Fault>) {
        let rng = Gauss::new(stream(self.seed, Stream::Faults));
        self.faults = Faults::new(schedule, self.dt, rng);
        self.scan_at = None;
    }

    /// Ground truth: the faults that have started so far, in order.
    pub fn fault_log(&self) -> &[FaultRecord] {
        &self.faults.log
    }

    /// Ground truth: the obstacle discs of the faults acting now (closed doors, crowds).
    pub fn fault_discs(&self) -> &[(Vec2, f64)] {
        &self.faults.discs
    }

    fn collides(&self, p: Pose2) -> bool {
        let c = p.position();
        self.world.disc_collides(c, self.radius)
            || self.crowd.disc_collides(c, self.radius)
            || discs_collide(&self.faults.discs, c, self.radius)
    }

    fn bump(&mut self) {
        self.velocity = Twist::STOP;
        self.set_point = Twist::STOP;
        if self.events.last() != Some(&RobotEvent::Collision) {
            self.events.push(RobotEvent::Collision);
        }
    }

    /// One physics step.
    fn step_physics(&mut self) {
        let dt = self.dt;
        let mut wheels = None;
        if !self.faults.is_empty() {
            let (world, crowd) = (&self.world, &self.crowd);
            let free = |p: Vec2, r: f64| !world.disc_collides(p, r) && !crowd.disc_collides(p, r);
            let beams = self.config.laser.beams;
            self.faults
                .update(self.steps, dt, beams, &mut self.pose, self.radius, free);
            let a = self.faults.actuation();
            wheels = Some((a.truth, a.encoder));
        }
        let before = self.velocity;
        let after = self.limits.ramp(before, self.set_point, dt);
        let mut ds = 0.5 * (before.v + after.v) * dt;
        let mut dth = 0.5 * (before.omega + after.omega) * dt;
        self.velocity = after;
        // Wheel faults: the robot moves as its wheels truly turn, the encoders count their own.
        let commanded = (ds, dth);
        let mut encoder = (1.0, 1.0);
        if let Some((truth, enc)) = wheels {
            (ds, dth) = scale_wheels(ds, dth, truth);
            encoder = enc;
        }
        let mut moved = 1.0;
        // A disc turning on the spot sweeps nothing; only translation can collide.
        let mut next = drive_arc(self.pose, ds, dth);
        if ds != 0.0 && self.collides(next) {
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if self.collides(drive_arc(self.pose, ds * mid, dth * mid)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            ds *= lo;
            dth *= lo;
            moved = lo;
            next = drive_arc(self.pose, ds, dth);
            self.bump();
        }
        self.pose = next;
        if wheels.is_some() {
            let (ods, odth) = scale_wheels(commanded.0 * moved, commanded.1 * moved, encoder);
            self.odometry.integrate(ods, odth);
        } else {
            self.odometry.integrate(ds, dth);
        }
        if !self.crowd.people.is_empty()
            && self
                .crowd
                .step(&self.world, self.steps, self.pose.position(), self.radius)
        {
            self.bump();
        }
        self.steps += 1;
    }
}

/// Whether a disc at `p` of radius `r` overlaps one of `discs`.
fn discs_collide(discs: &[(Vec2, f64)], p: Vec2, r: f64) -> bool {
    discs.iter().any(|&(c, cr)| c.distance(p) < cr + r)
}

impl Robot for SimRobot {
    type Error = SimError;

    fn observe(&mut self) -> Result<Observation, SimError> {
        // One scan per physics step: observing twice in a row returns the same scan.
        if self.scan_at != Some(self.steps) {
            self.laser.scan_into(
                &self.world,
                self.pose,
                &self.crowd.people,
                &self.faults.discs,
                &mut self.scan,
            );
            if !self.faults.is_empty() {
                self.faults.corrupt_scan(&mut self.scan);
            }
            self.scan_at = Some(self.steps);
        }
        if let Some(v) = self.odometry.take_velocity(self.dt) {
            self.measured = v;
        }
        Ok(Observation {
            stamp: self.time(),
            odometry: self.odometry.pose,
            velocity: self.measured,
            scan: self.scan.clone(),
            events: std::mem::take(&mut self.events),
        })
    }

    fn command(&mut self, cmd: Twist) -> Result<(), SimError> {
        if !cmd.is_finite() {
            return Err(SimError::CommandNotFinite {
                v: cmd.v,
                omega: cmd.omega,
            });
        }
        if !self.faults.is_empty() && self.faults.actuation().commands_lost {
            return Ok(());
        }
        let mut target = self.limits.clamp(cmd);
        let n = &self.config.noise;
        if n.actuation_v > 0.0 || n.actuation_omega > 0.0 {
            let ev = self.actuation.normal();
            let ew = self.actuation.normal();
            target.v *= 1.0 + n.actuation_v * ev;
            target.omega *= 1.0 + n.actuation_omega * ew;
            target = self.limits.clamp(target);
        }
        self.set_point = target;
        Ok(())
    }

    fn advance(&mut self, dt: Duration) -> Result<(), SimError> {
        self.requested = self.requested.saturating_add(dt);
        let target = self.requested.as_nanos() / self.step_nanos;
        while (self.steps as u128) < target {
            self.step_physics();
        }
        Ok(())
    }
}
