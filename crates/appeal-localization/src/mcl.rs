//! Monte Carlo localization (Fox, Burgard, Dellaert & Thrun 1999): the belief about the robot's
//! pose as a set of weighted particles, moved by the odometry motion model, weighted by the laser
//! measurement model, resampled when the weights degenerate.
//!
//! One filter update ([`MonteCarloLocalizer::update`] after the robot moved `update_min_d` or
//! turned `update_min_a_deg` since the last one):
//! 1. every particle samples the odometry motion since the last update ([`crate::motion`]);
//!    when the scan has fitted the predicted pose poorly on `local_reset.updates` updates in a
//!    row, fresh particles around it, wide in heading, join the cloud first (a local reset,
//!    [`crate::LocalResetConfig`]: a wheel slip the odometry did not report);
//! 2. every particle is weighted by the scan ([`crate::field`]; a subset of `sensor.beams` beams),
//!    in log space so hundreds of beams do not underflow; when that would leave almost no
//!    effective particles (a global start: a precise laser makes the likelihood far sharper than
//!    20 000 particles over a floor can resolve), the log likelihood is tempered by an exponent
//!    β < 1 chosen to keep `tempering_ess · n` of them (annealing, Deutscher, Blake & Reid 2000;
//!    adaptive tempering in SMC, Jasra et al. 2011). Only from a global start until the cloud
//!    has converged ([`CONVERGED_SHARE`], [`CONVERGED_STD`]); while tracking β is 1 (tempering
//!    then would let injected random particles outweigh the confirmed ones);
//! 3. the short- and long-term averages of the measurement likelihood are updated (Augmented MCL);
//! 4. the estimate is the heaviest cluster's weighted mean ([`crate::estimate`]);
//! 5. if the effective sample size fell below `resample_threshold · n`, or random particles are due
//!    because the likelihood dropped, the set is resampled: low-variance sampling of a fixed count,
//!    or KLD-sampling of an adaptive count; each new particle is a random free pose with
//!    probability `max(0, 1 − w_fast/(tolerance · w_slow))` once the fit has stayed that poor over
//!    `recovery.min_travel` metres (a poor fit in one place is an obstacle the map lacks).
//!
//! Between updates the estimate is the last one composed with the odometry travelled since, so a
//! caller may call `update` every control step. The filter draws from one ChaCha8 stream of the
//! seed in a fixed order: the same map, parameters, seed and observations give the same estimates
//! bit for bit.

use crate::error::LocalizationError;
use crate::estimate::{Estimate, Particle, cluster_estimate};
use crate::field::{LikelihoodField, NOT_FREE_LOG};
use crate::motion::OdometryMotion;
use crate::params::{MclConfig, MeasurementModel};
use crate::resample::{effective_sample_size, kld_bound, low_variance_indices};
use appeal_core::{LaserScan, Observation, Pose2, normalize_angle};
use appeal_map::OccupancyGrid;
use appeal_map::distance::DistanceField;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::collections::HashSet;

/// A global start has converged — tempering ends — when the heaviest cluster holds this share of
/// the weight …
pub const CONVERGED_SHARE: f64 = 0.9;
/// … and its σ in x and y is at most this, m.
pub const CONVERGED_STD: f64 = 0.5;
/// A relocalization after a reset ends when the cloud has stayed converged over this many
/// updates in a row (tempered meanwhile), not at the first.
pub const RELOCALIZED_UPDATES: usize = 5;

/// A particle filter localizing a robot on a known map.
#[derive(Clone, Debug)]
pub struct MonteCarloLocalizer {
    params: MclConfig,
    field: LikelihoodField,
    particles: Vec<Particle>,
    scratch: Vec<Particle>,
    log_lik: Vec<f64>,
    /// With beam skipping: per particle the log likelihood over every beam, skipped ones too, for
    /// Augmented MCL's averages (over the kept beams alone a kidnapped robot's fit looks good:
    /// the beams that disagree are the ones skipped).
    full_log_lik: Vec<f64>,
    /// Per particle and beam ln p, and per beam how many particles it agrees with (beam
    /// skipping).
    beam_log_p: Vec<f32>,
    beam_agree: Vec<u32>,
    indices: Vec<usize>,
    cumulative: Vec<f64>,
    /// The beams of the current scan in use: end point in robot-frame cells (likelihood field),
    /// or direction and range in cells (beam model, range = ∞ for no echo).
    beams: Vec<[f64; 3]>,
    bins: HashSet<(i64, i64, i64)>,
    rng: ChaCha8Rng,
    /// Odometry at the last filter update; `None` before the first observation.
    odom: Option<Pose2>,
    /// The estimate at the last filter update.
    estimate: Estimate,
    w_slow: f64,
    w_fast: f64,
    updates: u64,
    /// Likelihood exponent of the last update.
    beta: f64,
    /// Tempering is on: from a global start until the cloud has converged.
    annealing: bool,
    /// The uncorrected exponential averages and their update count.
    w_slow_raw: f64,
    w_fast_raw: f64,
    averaged: u64,
    /// Odometry travel (m) since the fit became poor enough for injection
    /// ([`crate::RecoveryConfig::min_travel`]).
    poor_fit_travel: f64,
    /// Lost detection ([`crate::LostConfig`]): the scan fit at the last update, the poorly
    /// fitting updates in a row, whether a reset's relocalization is going on, resets so far.
    fit: f64,
    poor_fit_updates: usize,
    relocalizing: bool,
    resets: u64,
    /// Local resets ([`crate::LocalResetConfig`]): poorly fitting predictions in a row, resets
    /// so far.
    poor_prediction_updates: usize,
    local_resets: u64,
    /// Converged updates in a row while relocalizing.
    converged_updates: usize,
}

impl MonteCarloLocalizer {
    /// Tracking: the robot is known to start near `start` (map frame); particles are spread around
    /// it by `params.start`.
    ///
    /// `field` is the distance transform of `map`; `DistanceField::from_grid(&map,
    /// Obstacles::OccupiedOrUnknown)` is the right one (see [`LikelihoodField::new`]).
    pub fn tracking(
        map: &OccupancyGrid,
        field: &DistanceField,
        params: MclConfig,
        start: Pose2,
        seed: u64,
    ) -> Result<Self, LocalizationError> {
        if !start.is_finite() {
            return Err(LocalizationError::StartNotFinite {
                x: start.x,
                y: start.y,
                theta: start.theta,
            });
        }
        let mut mcl = Self::empty(map, field, params, seed)?;
        mcl.reset_tracking(start);
        Ok(mcl)
    }

    /// Global localization: nothing is known; particles start uniformly over the map's free
    /// space (`kld.max_particles` of them, or `particles` with KLD off).
    pub fn global(
        map: &OccupancyGrid,
        field: &DistanceField,
        params: MclConfig,
        seed: u64,
    ) -> Result<Self, LocalizationError> {
        let mut mcl = Self::empty(map, field, params, seed)?;
        if mcl.field.free_cell_count() == 0 {
            return Err(LocalizationError::NoFreeSpace);
        }
        mcl.reset_global();
        Ok(mcl)
    }

    fn empty(
        map: &OccupancyGrid,
        field: &DistanceField,
        params: MclConfig,
        seed: u64,
    ) -> Result<Self, LocalizationError> {
        params.validate()?;
        let field = LikelihoodField::new(map, field, &params.sensor)?;
        Ok(MonteCarloLocalizer {
            field,
            particles: Vec::new(),
            scratch: Vec::new(),
            log_lik: Vec::new(),
            full_log_lik: Vec::new(),
            beam_log_p: Vec::new(),
            beam_agree: Vec::new(),
            indices: Vec::new(),
            cumulative: Vec::new(),
            beams: Vec::new(),
            bins: HashSet::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            odom: None,
            estimate: Estimate {
                pose: Pose2::IDENTITY,
                std_dev: [f64::INFINITY; 3],
                particles: 0,
                ess: 0.0,
                cluster_weight: 0.0,
                updated: false,
            },
            w_slow: 0.0,
            w_fast: 0.0,
            updates: 0,
            beta: 1.0,
            annealing: false,
            w_slow_raw: 0.0,
            w_fast_raw: 0.0,
            averaged: 0,
            poor_fit_travel: 0.0,
            fit: 1.0,
            poor_fit_updates: 0,
            relocalizing: false,
            resets: 0,
            poor_prediction_updates: 0,
            local_resets: 0,
            converged_updates: 0,
            params,
        })
    }

    /// Forgets the belief: particles around `start` again (the next observation is the first).
    pub fn reset_tracking(&mut self, start: Pose2) {
        let n = self.params.tracking_particles();
        let (sxy, st) = (
            self.params.start.sigma_xy,
            self.params.start.sigma_theta_deg.to_radians(),
        );
        self.particles.clear();
        for _ in 0..n {
            let nx: f64 = self.rng.sample(StandardNormal);
            let ny: f64 = self.rng.sample(StandardNormal);
            let nt: f64 = self.rng.sample(StandardNormal);
            let pose = Pose2::new(
                start.x + sxy * nx,
                start.y + sxy * ny,
                start.theta + st * nt,
            );
            self.particles.push(Particle {
                pose,
                weight: 1.0 / n as f64,
            });
        }
        self.restart();
        self.annealing = false;
    }

    /// Forgets the belief: particles uniformly over the free space again.
    pub fn reset_global(&mut self) {
        let n = self.params.global_particles();
        self.particles.clear();
        for _ in 0..n {
            let Some(pose) = self.field.random_free_pose(&mut self.rng) else {
                break;
            };
            self.particles.push(Particle {
                pose,
                weight: 1.0 / n as f64,
            });
        }
        self.restart();
        self.annealing = self.params.tempering_ess > 0.0;
    }

    fn restart(&mut self) {
        self.odom = None;
        self.w_slow = 0.0;
        self.w_fast = 0.0;
        self.w_slow_raw = 0.0;
        self.w_fast_raw = 0.0;
        self.averaged = 0;
        self.poor_fit_travel = 0.0;
        self.poor_fit_updates = 0;
        self.poor_prediction_updates = 0;
        self.relocalizing = false;
        self.refresh_estimate(self.particles.len() as f64, false);
    }

    pub fn params(&self) -> &MclConfig {
        &self.params
    }

    /// The particles (for pictures and diagnostics).
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// Filter updates run so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Whether the filter is relocalizing after it found itself lost ([`crate::LostConfig`]):
    /// from the reset until the cloud has converged again. The estimate meanwhile is a guess.
    pub fn relocalizing(&self) -> bool {
        self.relocalizing
    }

    /// How often the filter found itself lost and reset its belief.
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// How often the scan stopped fitting the predicted pose and fresh particles were drawn
    /// around it ([`crate::LocalResetConfig`]).
    pub fn local_resets(&self) -> u64 {
        self.local_resets
    }

    /// The share of the last scan's end points that lay on the map seen from the estimate.
    pub fn scan_fit(&self) -> f64 {
        self.fit
    }

    /// The short- and long-term likelihood averages of Augmented MCL, `(w_fast, w_slow)`.
    pub fn likelihood_averages(&self) -> (f64, f64) {
        (self.w_fast, self.w_slow)
    }

    /// Feeds one observation (odometry and scan, in order). Runs a filter update when the robot has
    /// moved `update_min_d` or turned `update_min_a_deg` since the last one (the first
    /// observation always runs a measurement update); otherwise moves the last estimate on by the
    /// odometry. Never fails: a non-finite odometry pose is ignored, a scan without usable beams
    /// only moves the particles.
    pub fn update(&mut self, obs: &Observation) -> Estimate {
        let odom = obs.odometry;
        if !odom.is_finite() {
            return self.current(self.odom.unwrap_or(odom), false);
        }
        match self.odom {
            None => {
                self.odom = Some(odom);
                self.filter_step(None, None, &obs.scan);
            }
            Some(prev) => {
                let rel = odom.relative_to(prev);
                let moved = rel.position().norm() >= self.params.update_min_d
                    || rel.theta.abs() >= self.params.update_min_a();
                if !moved {
                    return self.current(odom, false);
                }
                let motion = OdometryMotion::new(prev, odom, &self.params.motion);
                let predicted = self.current(odom, false).pose;
                self.odom = Some(odom);
                self.filter_step(Some(motion), Some(predicted), &obs.scan);
            }
        }
        self.current(odom, true)
    }

    /// The estimate at the last update moved on by the odometry since.
    fn current(&self, odom: Pose2, updated: bool) -> Estimate {
        let mut e = self.estimate;
        if let Some(prev) = self.odom {
            e.pose = e.pose.compose(odom.relative_to(prev));
        }
        e.updated = updated;
        e
    }

    /// `predicted`: the last estimate moved on by the odometry since (none at the first update).
    fn filter_step(
        &mut self,
        motion: Option<OdometryMotion>,
        predicted: Option<Pose2>,
        scan: &LaserScan,
    ) {
        self.updates += 1;
        if let Some(m) = motion {
            for p in &mut self.particles {
                p.pose = m.sample(p.pose, &mut self.rng);
            }
        }
        let used = self.select_beams(scan);
        let local_reset = used > 0 && predicted.is_some_and(|p| self.check_prediction(p));
        if local_reset && let Some(p) = predicted {
            self.local_reset(p);
        }
        let mut ess = effective_sample_size(self.particles.iter().map(|p| p.weight));
        if used > 0 {
            self.weigh(used, local_reset);
            ess = effective_sample_size(self.particles.iter().map(|p| p.weight));
        }
        // The estimate comes from the weighted set, before resampling: after it, freshly injected
        // random particles would weigh as much as the ones the scan confirmed.
        self.refresh_estimate(ess, true);
        let e = &self.estimate;
        let converged =
            e.cluster_weight >= CONVERGED_SHARE && e.std_dev[0].max(e.std_dev[1]) <= CONVERGED_STD;
        if self.relocalizing {
            self.converged_updates = if converged {
                self.converged_updates + 1
            } else {
                0
            };
            if self.converged_updates >= RELOCALIZED_UPDATES {
                self.annealing = false;
                self.relocalizing = false;
            }
        } else if self.annealing && converged {
            self.annealing = false;
        }
        if used > 0 && self.params.lost.updates > 0 {
            self.fit = self.fit_at(self.estimate.pose);
            if self.fit < self.params.lost.fit {
                self.poor_fit_updates += 1;
            } else {
                self.poor_fit_updates = 0;
            }
            // While relocalizing the cloud is still spread: its estimate fitting badly is no news.
            if !self.relocalizing && self.poor_fit_updates >= self.params.lost.updates {
                self.relocalize();
                return;
            }
        }
        if used > 0 {
            let n = self.particles.len() as f64;
            let mut p_inject = self.inject_probability();
            if p_inject > 0.0 {
                self.poor_fit_travel += motion.map_or(0.0, |m| m.trans);
                if self.poor_fit_travel < self.params.recovery.min_travel {
                    p_inject = 0.0;
                }
            } else {
                self.poor_fit_travel = 0.0;
            }
            if ess < self.params.resample_threshold * n || p_inject * n >= 1.0 {
                self.resample(p_inject);
                self.estimate.particles = self.particles.len();
            }
        }
    }

    /// The share of the used beams' end points that lie within `lost.distance` of a mapped
    /// obstacle, seen from `pose` (beams without an echo are not counted).
    fn fit_at(&self, pose: Pose2) -> f64 {
        let field = &self.field;
        let near = field.log_p_at_distance(self.params.lost.distance);
        let g = field.to_grid_cells(pose);
        let (s, c) = g.theta.sin_cos();
        let (mut on, mut all) = (0usize, 0usize);
        for (x, y) in self.end_points() {
            all += 1;
            on += usize::from(field.log_p_at(g.x + c * x - s * y, g.y + s * x + c * y) >= near);
        }
        share(on, all)
    }

    /// The used beams' end points in the robot frame, in grid cells (beams without an echo left
    /// out).
    fn end_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let beam_model = self.params.sensor.model == MeasurementModel::Beam;
        self.beams.iter().filter_map(move |b| {
            if !beam_model {
                Some((b[0], b[1]))
            } else if b[2].is_finite() {
                Some((b[0] * b[2], b[1] * b[2]))
            } else {
                None
            }
        })
    }

    /// Whether the scan has now fitted the predicted pose poorly on `local_reset.updates` updates
    /// in a row (counting this one); never while relocalizing globally.
    fn check_prediction(&mut self, predicted: Pose2) -> bool {
        let l = &self.params.local_reset;
        if l.updates == 0 || self.relocalizing {
            self.poor_prediction_updates = 0;
            return false;
        }
        if self.prediction_fit(predicted) < l.fit {
            self.poor_prediction_updates += 1;
        } else {
            self.poor_prediction_updates = 0;
        }
        if self.poor_prediction_updates >= l.updates {
            self.poor_prediction_updates = 0;
            true
        } else {
            false
        }
    }

    /// The share of the used beams' end points within `lost.distance` of a mapped obstacle seen
    /// from `pose`, leaving out the beams that end short of the wall the map shows along them by
    /// more than that: a person or a box the map lacks explains those (the beam model's "short"
    /// readings, *Probabilistic Robotics* §6.3), a wrong heading does not — it puts as many end
    /// points beyond the mapped walls as before them. 1 when no beam is left.
    fn prediction_fit(&self, pose: Pose2) -> f64 {
        let field = &self.field;
        let near = field.log_p_at_distance(self.params.lost.distance);
        let slack = self.params.lost.distance / field.geometry().resolution;
        let t_max = field_range(field) / field.geometry().resolution;
        let g = field.to_grid_cells(pose);
        let (s, c) = g.theta.sin_cos();
        let (mut on, mut all) = (0usize, 0usize);
        for (x, y) in self.end_points() {
            let r = x.hypot(y);
            if r <= 0.0 {
                continue;
            }
            let (dx, dy) = ((c * x - s * y) / r, (s * x + c * y) / r);
            if r + slack < field.cast(g.x, g.y, dx, dy, t_max) {
                continue;
            }
            all += 1;
            on += usize::from(field.log_p_at(g.x + r * dx, g.y + r * dy) >= near);
        }
        share(on, all)
    }

    /// A local reset ([`crate::LocalResetConfig`]): `local_reset.particles` fresh particles
    /// around `center` join the cloud, holding `local_reset.share` of the weight; the scan about
    /// to weigh them is tempered as after a global start.
    fn local_reset(&mut self, center: Pose2) {
        let l = &self.params.local_reset;
        let (m, share) = (l.particles, l.share);
        let (sxy, st) = (l.sigma_xy, l.sigma_theta_deg.to_radians());
        let total: f64 = self.particles.iter().map(|p| p.weight).sum();
        let k = self.particles.len().max(1) as f64;
        for p in &mut self.particles {
            p.weight = (1.0 - share)
                * if total > 0.0 && total.is_finite() {
                    p.weight / total
                } else {
                    1.0 / k
                };
        }
        let share = if self.particles.is_empty() {
            1.0
        } else {
            share
        };
        for _ in 0..m {
            let nx: f64 = self.rng.sample(StandardNormal);
            let ny: f64 = self.rng.sample(StandardNormal);
            let nt: f64 = self.rng.sample(StandardNormal);
            let pose = Pose2::new(
                center.x + sxy * nx,
                center.y + sxy * ny,
                normalize_angle(center.theta + st * nt),
            );
            self.particles.push(Particle {
                pose,
                weight: share / m as f64,
            });
        }
        self.annealing = self.params.tempering_ess > 0.0;
        self.local_resets += 1;
    }

    /// Lost: a uniform cloud over the free space (tempered as after a global start) with the old
    /// cloud mixed in at half the weight, in case the scan fitted badly for another reason
    /// (people all around) and the old belief was right after all.
    fn relocalize(&mut self) {
        let old = std::mem::take(&mut self.particles);
        let n = self.params.global_particles();
        for _ in 0..n {
            let Some(pose) = self.field.random_free_pose(&mut self.rng) else {
                break;
            };
            self.particles.push(Particle { pose, weight: 0.0 });
        }
        let fresh = self.particles.len();
        let share = if fresh == 0 { 1.0 } else { 0.5 };
        for p in &mut self.particles {
            p.weight = (1.0 - share) / fresh as f64;
        }
        let total: f64 = old.iter().map(|p| p.weight).sum();
        let k = old.len().max(1) as f64;
        self.particles.extend(old.into_iter().map(|p| Particle {
            pose: p.pose,
            weight: share
                * if total > 0.0 && total.is_finite() {
                    p.weight / total
                } else {
                    1.0 / k
                },
        }));
        self.annealing = self.params.tempering_ess > 0.0;
        self.relocalizing = true;
        self.resets += 1;
        self.converged_updates = 0;
        self.poor_fit_updates = 0;
        self.poor_prediction_updates = 0;
        self.poor_fit_travel = 0.0;
        let ess = effective_sample_size(self.particles.iter().map(|p| p.weight));
        // The estimate stays the last one until the reset cloud has seen a scan.
        let keep = self.estimate.pose;
        self.refresh_estimate(ess, true);
        self.estimate.pose = keep;
    }

    /// Fills `self.beams` with the used beams of `scan`; returns their count.
    fn select_beams(&mut self, scan: &LaserScan) -> usize {
        self.beams.clear();
        let n = scan.ranges.len();
        let cap = self.params.sensor.max_range.unwrap_or(f64::INFINITY);
        let range_max = scan.range_max.min(cap);
        if n == 0 || !(range_max.is_finite() && range_max > 0.0) {
            return 0;
        }
        self.field.ensure_range(range_max);
        let inv_res = 1.0 / self.field.geometry().resolution;
        let want = self.params.sensor.beams.min(n);
        let beam_model = self.params.sensor.model == MeasurementModel::Beam;
        for k in 0..want {
            let i = if want == 1 {
                n / 2
            } else {
                (k * (n - 1) + (want - 1) / 2) / (want - 1)
            };
            let r = scan.ranges[i];
            let a = scan.angle(i);
            // NaN and negative ranges are broken readings; +∞ is "no echo", like range_max.
            if r.is_nan() || r < 0.0 || !a.is_finite() {
                continue;
            }
            let (s, c) = a.sin_cos();
            if beam_model {
                let rc = if r >= range_max {
                    f64::INFINITY
                } else {
                    r * inv_res
                };
                self.beams.push([c, s, rc]);
            } else if r < range_max && r > 0.0 {
                self.beams.push([r * c * inv_res, r * s * inv_res, 0.0]);
            }
        }
        self.beams.len()
    }

    /// Weighs every particle by the used beams; updates w_slow and w_fast.
    /// The likelihood field's log likelihoods with beam skipping (see [`BeamSkipConfig`]) into
    /// `log_lik`; returns the number of beams used.
    ///
    /// [`BeamSkipConfig`]: crate::BeamSkipConfig
    fn weigh_skipping_beams(&mut self) -> usize {
        let field = &self.field;
        let beams = &self.beams;
        let skip = &self.params.sensor.beam_skip;
        let n = beams.len();
        let near = field.log_p_at_distance(skip.distance);
        self.beam_log_p.clear();
        self.beam_agree.clear();
        self.beam_agree.resize(n, 0);
        for p in &self.particles {
            let g = field.to_grid_cells(p.pose);
            let (s, c) = g.theta.sin_cos();
            for (k, b) in beams.iter().enumerate() {
                let l = field.log_p_at(g.x + c * b[0] - s * b[1], g.y + s * b[0] + c * b[1]);
                self.beam_agree[k] += u32::from(l >= near);
                self.beam_log_p.push(l);
            }
        }
        let need = skip.threshold * self.particles.len() as f64;
        let kept = self
            .beam_agree
            .iter()
            .filter(|&&a| f64::from(a) >= need)
            .count();
        // Nearly every beam disagreeing with the cloud says the cloud is wrong, not the scan.
        let all = kept == 0 || (n - kept) as f64 > skip.error_threshold * n as f64;
        let agree = &self.beam_agree;
        self.full_log_lik.clear();
        self.full_log_lik.extend(
            self.beam_log_p
                .chunks(n.max(1))
                .map(|row| row.iter().map(|&l| f64::from(l)).sum::<f64>()),
        );
        self.log_lik
            .extend(self.particles.iter().enumerate().map(|(i, p)| {
                let row = &self.beam_log_p[i * n..(i + 1) * n];
                let mut ll = 0.0f32;
                for (k, &l) in row.iter().enumerate() {
                    if all || f64::from(agree[k]) >= need {
                        ll += l;
                    }
                }
                let mut ll = ll as f64;
                let g = field.to_grid_cells(p.pose);
                if !field.is_free_at(g.x, g.y) {
                    ll += NOT_FREE_LOG;
                }
                ll
            }));
        if all { n } else { kept }
    }

    /// `every_beam`: no beam skipping for this scan (a cloud just mixed with fresh particles).
    fn weigh(&mut self, mut used: usize, every_beam: bool) {
        self.log_lik.clear();
        self.full_log_lik.clear();
        let all_beams = self.beams.len();
        let field = &self.field;
        let beams = &self.beams;
        match self.params.sensor.model {
            MeasurementModel::LikelihoodField
                if self.params.sensor.beam_skip.enabled && !every_beam =>
            {
                used = self.weigh_skipping_beams();
            }
            MeasurementModel::LikelihoodField => {
                self.log_lik.extend(self.particles.iter().map(|p| {
                    let g = field.to_grid_cells(p.pose);
                    let (s, c) = g.theta.sin_cos();
                    let mut ll = 0.0f32;
                    for b in beams {
                        ll += field.log_p_at(g.x + c * b[0] - s * b[1], g.y + s * b[0] + c * b[1]);
                    }
                    let mut ll = ll as f64;
                    if !field.is_free_at(g.x, g.y) {
                        ll += NOT_FREE_LOG;
                    }
                    ll
                }));
            }
            MeasurementModel::Beam => {
                let model = BeamModel::new(&self.params, field);
                self.log_lik.extend(
                    self.particles
                        .iter()
                        .map(|p| model.log_lik(field, p.pose, beams)),
                );
            }
        }
        let max = self
            .log_lik
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let beta = if self.annealing {
            self.tempering(max)
        } else {
            1.0
        };
        self.beta = beta;
        let inv_used = 1.0 / used as f64;
        let inv_all = 1.0 / all_beams.max(1) as f64;
        let (mut total, mut w_avg) = (0.0, 0.0);
        for (i, (p, &ll)) in self.particles.iter_mut().zip(&self.log_lik).enumerate() {
            // The mean over particles of the per-beam geometric-mean likelihood: what Augmented MCL
            // averages, normalized by beam count so it neither underflows nor depends on it; over
            // every beam, skipped ones too.
            w_avg += p.weight
                * match self.full_log_lik.get(i) {
                    Some(&full) => (full * inv_all).exp(),
                    None => (ll * inv_used).exp(),
                };
            p.weight *= (beta * (ll - max)).exp();
            total += p.weight;
        }
        if total > 0.0 && total.is_finite() {
            for p in &mut self.particles {
                p.weight /= total;
            }
        } else {
            let w = 1.0 / self.particles.len() as f64;
            for p in &mut self.particles {
                p.weight = w;
            }
        }
        let r = &self.params.recovery;
        if r.alpha_slow > 0.0 && w_avg.is_finite() {
            // Exponential averages from 0 as in Table 8.3, read with the bias correction of
            // Kingma & Ba (2015): divided by 1 − (1 − α)^k they are true running means from the
            // first update on. Uncorrected, w_slow needs ~1/α_slow updates (a thousand) to come
            // up from 0 and injection is off that long; started at the first value instead, a
            // tight start cloud's high first likelihood pins w_slow and injection fires later
            // for nothing.
            self.averaged += 1;
            self.w_slow_raw += r.alpha_slow * (w_avg - self.w_slow_raw);
            self.w_fast_raw += r.alpha_fast * (w_avg - self.w_fast_raw);
            let k = self.averaged.min(i32::MAX as u64) as i32;
            self.w_slow = self.w_slow_raw / (1.0 - (1.0 - r.alpha_slow).powi(k));
            self.w_fast = self.w_fast_raw / (1.0 - (1.0 - r.alpha_fast).powi(k));
        }
    }

    /// The exponent β ∈ (0, 1] for this scan's likelihood: 1 unless the full likelihood would
    /// leave fewer than `tempering_ess · n` effective particles; then the largest β that keeps
    /// that many (bisection; ESS falls as β grows).
    fn tempering(&self, max: f64) -> f64 {
        let share = self.params.tempering_ess;
        let n = self.particles.len() as f64;
        if share <= 0.0 || self.particles.is_empty() {
            return 1.0;
        }
        let ess = |beta: f64| {
            let (mut s1, mut s2) = (0.0, 0.0);
            for (p, &ll) in self.particles.iter().zip(&self.log_lik) {
                let w = p.weight * (beta * (ll - max)).exp();
                s1 += w;
                s2 += w * w;
            }
            if s2 > 0.0 { s1 * s1 / s2 } else { 0.0 }
        };
        let target = share * n;
        if ess(1.0) >= target {
            return 1.0;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..20 {
            let mid = 0.5 * (lo + hi);
            if ess(mid) >= target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo.max(1e-6)
    }

    /// The likelihood exponent of the last measurement update (1: the full sensor model).
    pub fn tempering_exponent(&self) -> f64 {
        self.beta
    }

    fn inject_probability(&self) -> f64 {
        let r = &self.params.recovery;
        if r.alpha_slow > 0.0 && self.w_slow > 0.0 {
            (1.0 - self.w_fast / (r.tolerance * self.w_slow)).max(0.0)
        } else {
            0.0
        }
    }

    fn resample(&mut self, p_inject: f64) {
        self.scratch.clear();
        if self.params.kld.enabled {
            self.kld_resample(p_inject);
        } else {
            let n = self.params.particles;
            self.cumulative.clear();
            self.cumulative
                .extend(self.particles.iter().map(|p| p.weight));
            low_variance_indices(&self.cumulative, n, &mut self.rng, &mut self.indices);
            for k in 0..self.indices.len() {
                let pose = self.draw_or_inject(p_inject, self.particles[self.indices[k]].pose);
                self.scratch.push(Particle { pose, weight: 0.0 });
            }
        }
        let w = 1.0 / self.scratch.len().max(1) as f64;
        for p in &mut self.scratch {
            p.weight = w;
        }
        std::mem::swap(&mut self.particles, &mut self.scratch);
    }

    /// With probability `p_inject` a random free pose instead of `pose`.
    fn draw_or_inject(&mut self, p_inject: f64, pose: Pose2) -> Pose2 {
        if p_inject > 0.0 && self.rng.random::<f64>() < p_inject {
            self.field.random_free_pose(&mut self.rng).unwrap_or(pose)
        } else {
            pose
        }
    }

    /// KLD-sampling (Fox 2003, Table 1): draw until the count bounds the KL error for the number
    /// of (x, y, θ) bins the drawn particles occupy. Draws are independent (multinomial, by binary
    /// search in the cumulative weights), as the bound assumes; AMCL does the same.
    fn kld_resample(&mut self, p_inject: f64) {
        let k = &self.params.kld;
        let (min, max, eps, z) = (k.min_particles, k.max_particles, k.epsilon, k.z);
        let (ixy, ith) = (1.0 / k.bin_xy, 1.0 / k.bin_theta_deg.to_radians());
        self.cumulative.clear();
        let mut c = 0.0;
        for p in &self.particles {
            c += p.weight;
            self.cumulative.push(c);
        }
        let total = c;
        self.bins.clear();
        let mut bound = min;
        while self.scratch.len() < max {
            let pose = if p_inject > 0.0 && self.rng.random::<f64>() < p_inject {
                self.field.random_free_pose(&mut self.rng)
            } else {
                None
            };
            let pose = pose.unwrap_or_else(|| {
                let u = self.rng.random::<f64>() * total;
                let i = self
                    .cumulative
                    .partition_point(|&c| c < u)
                    .min(self.particles.len() - 1);
                self.particles[i].pose
            });
            self.scratch.push(Particle { pose, weight: 0.0 });
            let bin = (
                (pose.x * ixy).floor() as i64,
                (pose.y * ixy).floor() as i64,
                (pose.theta * ith).floor() as i64,
            );
            if self.bins.insert(bin) {
                bound = kld_bound(self.bins.len(), eps, z).max(min);
            }
            if self.scratch.len() >= bound {
                break;
            }
        }
    }

    fn refresh_estimate(&mut self, ess: f64, updated: bool) {
        let (pose, std_dev, share) = cluster_estimate(&self.particles, self.params.cluster_size);
        self.estimate = Estimate {
            pose,
            std_dev,
            particles: self.particles.len(),
            ess,
            cluster_weight: share,
            updated,
        };
    }
}

/// The beam model's constants for one update.
struct BeamModel {
    z_hit_norm: f64,
    k_hit: f64,
    z_short: f64,
    lambda: f64,
    z_max: f64,
    rand: f64,
    res: f64,
    t_max: f64,
}

impl BeamModel {
    fn new(params: &MclConfig, field: &LikelihoodField) -> Self {
        let s = &params.sensor;
        let res = field.geometry().resolution;
        let range_max = field_range(field);
        BeamModel {
            z_hit_norm: s.z_hit / (s.sigma_hit * (2.0 * std::f64::consts::PI).sqrt()),
            k_hit: -0.5 / (s.sigma_hit * s.sigma_hit),
            z_short: s.z_short,
            lambda: s.lambda_short,
            z_max: s.z_max,
            rand: s.z_rand / range_max,
            res,
            t_max: range_max / res,
        }
    }

    /// *Probabilistic Robotics*, Table 6.1, in log space, beams from `beams` = [cos, sin, range in
    /// cells or ∞].
    fn log_lik(&self, field: &LikelihoodField, pose: Pose2, beams: &[[f64; 3]]) -> f64 {
        let g = field.to_grid_cells(pose);
        let (s, c) = g.theta.sin_cos();
        let mut ll = 0.0;
        for b in beams {
            let (dx, dy) = (c * b[0] - s * b[1], s * b[0] + c * b[1]);
            let expected = field.cast(g.x, g.y, dx, dy, self.t_max) * self.res;
            let p = if b[2].is_infinite() {
                self.z_max
            } else {
                let z = b[2] * self.res;
                let d = z - expected;
                let hit = self.z_hit_norm * (self.k_hit * d * d).exp();
                let short = if z < expected {
                    self.z_short * self.lambda * (-self.lambda * z).exp()
                        / (1.0 - (-self.lambda * expected).exp()).max(1e-9)
                } else {
                    0.0
                };
                hit + short + self.rand
            };
            ll += p.max(1e-300).ln();
        }
        if !field.is_free_at(g.x, g.y) {
            ll += NOT_FREE_LOG;
        }
        ll
    }
}

fn field_range(field: &LikelihoodField) -> f64 {
    field.table_range()
}

/// `on` of `all` as a share; 1 when nothing was counted (no evidence against the pose).
fn share(on: usize, all: usize) -> f64 {
    if all == 0 {
        1.0
    } else {
        on as f64 / all as f64
    }
}

/// Angle difference helper for tests and callers: |a − b| wrapped into [0, π].
pub fn heading_error(a: f64, b: f64) -> f64 {
    normalize_angle(a - b).abs()
}
