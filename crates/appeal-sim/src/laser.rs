//! The simulated SICK LMS: one scan of the true world from the robot's true pose.
//!
//! Static obstacles come from the edge casting of [`crate::edges`] where the map near the robot
//! has few edge runs, else from the cell walk of [`crate::raycast`] (both exact, agreeing up to
//! rounding); a robot standing still reuses them, since the static world does not move. People
//! are discs, intersected analytically, and only with the beams inside the angle each person
//! subtends. Noise is added to beams that hit something: Gaussian range noise ([`crate::gauss`])
//! and, optionally, dropouts (no echo). A beam without an echo reads `range_max`.

use crate::LaserConfig;
use crate::edges::{Beams, ScanScratch};
use crate::gauss::Gauss;
use crate::people::Person;
use crate::raycast::ray_circle;
use crate::world::StaticWorld;
use appeal_core::{LaserScan, Pose2, Vec2};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::TAU;

/// Where the edge casting of [`crate::edges`] beats the cell walk: up to about this many edge runs
/// near the laser per beam (measured on the shared SLAM maps and generated offices; the walk wins
/// on ragged maps with thousands of short runs in range).
const EDGE_RUNS_PER_BEAM: usize = 4;

#[derive(Clone, Debug)]
pub(crate) struct Laser {
    config: LaserConfig,
    /// Beam directions in the robot frame, as (x, y).
    dirs: Vec<(f64, f64)>,
    /// Scratch: the beams in the grid frame of the current scan.
    beams: Beams,
    /// Scratch of the edge casting.
    scratch: ScanScratch,
    /// Ranges (m) to the static world from the pose of the last scan, and that pose (grid-frame
    /// cells and heading, as bits).
    static_ranges: Vec<f64>,
    cached: Option<[u64; 3]>,
    rng: Gauss,
}

impl Laser {
    pub(crate) fn new(config: &LaserConfig, rng: ChaCha8Rng) -> Self {
        let (a0, inc) = (config.angle_min(), config.angle_increment());
        let dirs = (0..config.beams)
            .map(|i| {
                let d = Vec2::from_angle(a0 + i as f64 * inc);
                (d.x, d.y)
            })
            .collect();
        Laser {
            config: config.clone(),
            beams: Beams::default(),
            scratch: ScanScratch::default(),
            static_ranges: Vec::new(),
            cached: None,
            dirs,
            rng: Gauss::new(rng),
        }
    }

    /// A scan from `pose` (the laser sits at the robot's centre) into `scan`, whose buffer is
    /// reused.
    pub(crate) fn scan_into(
        &mut self,
        world: &StaticWorld,
        pose: Pose2,
        people: &[Person],
        discs: &[(Vec2, f64)],
        scan: &mut LaserScan,
    ) {
        let o = world.to_cells(pose.position());
        let heading = pose.theta - world.geometry.origin.theta;
        // The static world does not change during a run: a robot standing still sees the same
        // walls, bit for bit, and only people and noise need redoing.
        let key = [o.x.to_bits(), o.y.to_bits(), heading.to_bits()];
        if self.cached != Some(key) {
            self.cast_static(world, o, heading);
            self.cached = Some(key);
        }
        scan.angle_min = self.config.angle_min();
        scan.angle_increment = self.config.angle_increment();
        scan.range_max = self.config.range_max;
        scan.ranges.clear();
        scan.ranges.extend_from_slice(&self.static_ranges);
        let people = people.iter().map(|p| (p.position(), p.radius()));
        self.add_people(&mut scan.ranges, pose, people.chain(discs.iter().copied()));
        self.add_noise(&mut scan.ranges);
    }

    /// `static_ranges` (m) from grid point `o` (cells) with the laser at grid-frame `heading`.
    fn cast_static(&mut self, world: &StaticWorld, o: Vec2, heading: f64) {
        let n = self.dirs.len();
        let t_max = self.config.range_max * world.inv_res;
        let (s, c) = heading.sin_cos();
        self.beams.set_rotated(&self.dirs, c, s);
        self.static_ranges.resize(n, 0.0);
        let few_runs = world.edges.runs_near((o.x, o.y), t_max) as usize <= EDGE_RUNS_PER_BEAM * n;
        if few_runs && world.in_free_cell(o) {
            world.edges.cast_scan(
                (o.x, o.y),
                &self.beams,
                heading + self.config.angle_min(),
                self.config.angle_increment(),
                t_max,
                &mut self.static_ranges,
                &mut self.scratch,
            );
        } else {
            // Ragged maps, or inside a blocked cell or off the map (never the robot's own pose).
            let t0 = world.free_radius(o);
            world.cast_all(o, &self.beams, t_max, t0, &mut self.static_ranges);
        }
        let res = world.geometry.resolution;
        for r in &mut self.static_ranges {
            *r *= res;
        }
    }

    fn add_people(
        &self,
        ranges: &mut [f64],
        pose: Pose2,
        people: impl Iterator<Item = (Vec2, f64)>,
    ) {
        let n = self.dirs.len() as i64;
        let (a0, inc) = (self.config.angle_min(), self.config.angle_increment());
        for (centre, r) in people {
            let q = pose.inverse_transform_point(centre);
            let dist = q.norm();
            if dist - r >= self.config.range_max {
                continue;
            }
            let half = if dist > r {
                (r / dist).asin()
            } else {
                std::f64::consts::PI
            };
            // Bearing relative to the first beam, in [0, 2π); the person may also straddle it.
            let rel = (q.angle() - a0).rem_euclid(TAU);
            for base in [rel, rel - TAU] {
                let (lo, hi) = if inc > 0.0 {
                    (
                        ((base - half) / inc).ceil() as i64,
                        ((base + half) / inc).floor() as i64,
                    )
                } else {
                    (
                        0,
                        if (base - half) <= 0.0 && base + half >= 0.0 {
                            0
                        } else {
                            -1
                        },
                    )
                };
                for i in lo.max(0)..=hi.min(n - 1) {
                    let (x, y) = self.dirs[i as usize];
                    if let Some(t) = ray_circle(Vec2::new(x, y), q, r) {
                        let slot = &mut ranges[i as usize];
                        *slot = slot.min(t);
                    }
                }
            }
        }
    }

    fn add_noise(&mut self, ranges: &mut [f64]) {
        let (sigma, dropout, max) = (
            self.config.range_sigma,
            self.config.dropout,
            self.config.range_max,
        );
        if sigma == 0.0 && dropout == 0.0 {
            return;
        }
        for r in ranges.iter_mut() {
            // Fixed draws per beam, hit or not, so the sequence does not depend on the scene.
            let drop = dropout > 0.0 && self.rng.uniform() < dropout;
            let n = if sigma > 0.0 { self.rng.normal() } else { 0.0 };
            if drop {
                *r = max;
            } else if *r < max {
                *r = (*r + sigma * n).clamp(0.0, max);
            }
        }
    }
}
