//! The parameters of Monte Carlo localization: a typed serde config with documented defaults,
//! validated once when a localizer is built.
//!
//! Names follow Thrun, Burgard & Fox, *Probabilistic Robotics* (2005) — α1–α4 of the odometry
//! motion model (Table 5.6), σ_hit, z_hit, z_short, z_max, z_rand, λ_short of the measurement
//! models (Tables 6.1, 6.3), α_slow/α_fast of Augmented MCL (Table 8.3) — and Fox (2003) for
//! KLD-sampling. Where ROS AMCL has the same knob its default is quoted; our defaults differ where
//! the simulated Pioneer (a precise LMS, an update costing well under a millisecond) allows better.
//! Angles are in degrees in the file (`_deg`); the accessors return radians.
//!
//! ```yaml
//! particles: 1000
//! motion: {alpha1: 0.05, alpha3: 0.05}
//! sensor: {model: likelihood_field, beams: 37, sigma_hit: 0.15}
//! kld: {enabled: true, max_particles: 20000}
//! ```

use crate::error::ParamsError;
use serde::{Deserialize, Serialize};

/// Everything that shapes a Monte Carlo localizer. Missing fields take their defaults; unknown
/// fields are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MclConfig {
    /// Particles of a fixed-size filter (KLD off) and the start count when tracking. Default 1000.
    pub particles: usize,
    /// The odometry motion model.
    pub motion: MotionConfig,
    /// The laser measurement model.
    pub sensor: SensorConfig,
    /// Run a filter update only after the odometry moved this far since the last one, m.
    /// Default 0.1 (AMCL's `update_min_d` is 0.2). Between updates [`update`] returns the last
    /// estimate moved on by odometry. Together with `update_min_a_deg` this keeps a standing
    /// robot's particles from collapsing on one scan seen over and over (the scans of a standing
    /// robot are not independent evidence).
    ///
    /// [`update`]: crate::MonteCarloLocalizer::update
    pub update_min_d: f64,
    /// … or turned this far, degrees. Default 10 (AMCL: 30).
    pub update_min_a_deg: f64,
    /// Resample only when the effective sample size 1/Σw² falls below this share of the
    /// particle count. Default 0.5 (Doucet et al.; Grisetti et al. 2007).
    pub resample_threshold: f64,
    /// Likelihood tempering after a global start (until the cloud has converged): when a scan
    /// would leave fewer than this share of the particles effective, its log likelihood is scaled
    /// by the largest β ≤ 1 that keeps this share.
    /// Default 0.1. 0 switches it off. A precise laser's likelihood is far sharper than a
    /// uniform cloud can resolve: untempered, the first scan of a global start puts all weight on
    /// a handful of particles that happen to fit, usually in the wrong room.
    pub tempering_ess: f64,
    /// Random particle injection for recovery (Augmented MCL).
    pub recovery: RecoveryConfig,
    /// Noticing that the estimate is lost, and relocalizing globally (sensor resetting).
    pub lost: LostConfig,
    /// A local reset before that: particles around the estimate with a wide spread when the scan
    /// stops fitting the predicted pose (a wheel slip the odometry did not see).
    pub local_reset: LocalResetConfig,
    /// KLD-adaptive particle counts.
    pub kld: KldConfig,
    /// Spread of the particles around a known start pose (tracking).
    pub start: StartSpread,
    /// Particles within neighbouring square bins of this size (m) form one cluster; the estimate
    /// is the weighted mean of the heaviest cluster. Default 0.5 (AMCL clusters on its 0.5 m
    /// KLD bins too).
    pub cluster_size: f64,
}

impl Default for MclConfig {
    fn default() -> Self {
        MclConfig {
            particles: 1000,
            motion: MotionConfig::default(),
            sensor: SensorConfig::default(),
            update_min_d: 0.1,
            update_min_a_deg: 10.0,
            resample_threshold: 0.5,
            tempering_ess: 0.1,
            recovery: RecoveryConfig::default(),
            lost: LostConfig::default(),
            local_reset: LocalResetConfig::default(),
            kld: KldConfig::default(),
            start: StartSpread::default(),
            cluster_size: 0.5,
        }
    }
}

/// The odometry motion model (*Probabilistic Robotics*, Table 5.6): a move is a rotation δrot1, a
/// translation δtrans and a rotation δrot2, each perturbed by zero-mean Gaussian noise with
/// variance σ²rot1 = α1·δrot1² + α2·δtrans², σ²trans = α3·δtrans² + α4·(δrot1² + δrot2²),
/// σ²rot2 = α1·δrot2² + α2·δtrans².
///
/// The defaults cover a Pioneer's odometry with a margin (AMCL's defaults are 0.2 each, for
/// unknown robots): σ 22 % of a turn, σ 8° of heading per metre driven, σ 22 % of a distance.
/// The filter must assume more noise than the robot has, or the particles run out of diversity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// Rotation noise from rotation, rad²/rad². Default 0.05.
    pub alpha1: f64,
    /// Rotation noise from translation, rad²/m². Default 0.02.
    pub alpha2: f64,
    /// Translation noise from translation, m²/m². Default 0.05.
    pub alpha3: f64,
    /// Translation noise from rotation, m²/rad². Default 0.01.
    pub alpha4: f64,
}

impl Default for MotionConfig {
    fn default() -> Self {
        MotionConfig {
            alpha1: 0.05,
            alpha2: 0.02,
            alpha3: 0.05,
            alpha4: 0.01,
        }
    }
}

/// Which laser model weighs the particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasurementModel {
    /// The likelihood field (*Probabilistic Robotics*, Table 6.3): each beam end point is scored
    /// by its distance to the nearest obstacle, looked up in a table made once per map. Smooth,
    /// cheap, no ray casting.
    LikelihoodField,
    /// The beam model (Table 6.1): the expected range is ray cast in the map for each beam and
    /// particle; hit, short (unexpected obstacles), max-range and random components. Slower,
    /// explains people in front of walls better.
    Beam,
}

/// The laser measurement model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Default `likelihood_field`.
    pub model: MeasurementModel,
    /// Beams used per update, spread evenly over the scan (AMCL's `laser_max_beams`, default 30).
    /// Neighbouring beams are far from independent, so using them all would make the filter
    /// overconfident as well as slow. Default 37: every 5th beam of a 181-beam LMS.
    pub beams: usize,
    /// σ of the Gaussian hit component, m. Default 0.15 (AMCL 0.2): the LMS's range noise is
    /// 1 cm; the rest covers map error, the map's 5 cm cells and the dependence between beams
    /// (0.1 tracks as well in simulation but makes global localization collapse sooner).
    pub sigma_hit: f64,
    /// Weight of the hit component. Default 0.9.
    pub z_hit: f64,
    /// Weight of the short-reading component (beam model only). Default 0.05.
    pub z_short: f64,
    /// Weight of the max-range component (beam model only; the likelihood field skips max-range
    /// readings, as Table 6.3 does). Default 0.05.
    pub z_max: f64,
    /// Weight of the uniform random component, density 1/range_max. Default 0.1.
    pub z_rand: f64,
    /// Rate of the exponential short-reading component, 1/m (beam model only). Default 0.1.
    pub lambda_short: f64,
    /// Use readings up to this range, m; `None` (the default) uses the scan's `range_max`.
    /// Long readings of a real log (80 m) hit the map at grazing angles; capping them helps.
    pub max_range: Option<f64>,
    /// Beam skipping (likelihood field only), as ROS AMCL's `do_beamskip`.
    pub beam_skip: BeamSkipConfig,
}

/// Beam skipping (ROS AMCL's `do_beamskip`, `beam_skip_distance`, `beam_skip_threshold`,
/// `beam_skip_error_threshold`): a beam that ends far from every mapped obstacle for most
/// particles has hit something the map lacks — a box across a doorway, a person — and is left out
/// of the update. Without it such beams pull the estimate: the likelihood field scores a box in
/// a doorway best from a pose where the box's face lies on a door jamb, and a robot turning in
/// front of the box drifts sideways and then in heading until it is lost (`tests/sim_unmapped.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeamSkipConfig {
    /// Default false, as in AMCL; the execution layer turns it on.
    pub enabled: bool,
    /// A beam "agrees" with a particle when it ends within this distance of a mapped obstacle, m.
    /// Default 0.3, twice σ_hit (AMCL: 0.5 with its σ_hit of 0.2). A box across a doorway stands
    /// within 0.5 m of the jambs, so at 0.5 its beams agreed and pulled as before: turning in
    /// front of one (`tests/sim_unmapped.rs`) the estimate was 22–26 cm off at worst with 0.5 or
    /// no skipping, 4–5 cm with 0.3, as without the box.
    pub distance: f64,
    /// A beam is used when at least this share of the particles agrees with it. Default 0.3
    /// (AMCL 0.3).
    pub threshold: f64,
    /// When more than this share of the beams would be skipped, none is: the scan then disagrees
    /// with the whole cloud (the robot is lost, or the cloud is spread out) and every beam
    /// counts. Default 0.9 (AMCL 0.9).
    pub error_threshold: f64,
}

impl Default for BeamSkipConfig {
    fn default() -> Self {
        BeamSkipConfig {
            enabled: false,
            distance: 0.3,
            threshold: 0.3,
            error_threshold: 0.9,
        }
    }
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            model: MeasurementModel::LikelihoodField,
            beams: 37,
            sigma_hit: 0.15,
            z_hit: 0.9,
            z_short: 0.05,
            z_max: 0.05,
            z_rand: 0.1,
            lambda_short: 0.1,
            max_range: None,
            beam_skip: BeamSkipConfig::default(),
        }
    }
}

/// Augmented MCL (*Probabilistic Robotics*, Table 8.3): short- and long-term averages of the
/// measurement likelihood; when the short-term one falls below the long-term one, a share
/// `max(0, 1 − w_fast/w_slow)` of the particles is replaced by random poses in free space. This is
/// what recovers a kidnapped robot. `tolerance` is our addition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecoveryConfig {
    /// Decay of the long-term average, 0 ≤ α_slow ≪ α_fast. 0 switches injection off.
    /// Default 0.001 (AMCL's suggested `recovery_alpha_slow`).
    pub alpha_slow: f64,
    /// Decay of the short-term average. Default 0.1 (AMCL's suggested `recovery_alpha_fast`).
    pub alpha_fast: f64,
    /// Inject only when w_fast falls below this share of w_slow: the probability is
    /// `max(0, 1 − w_fast/(tolerance · w_slow))`. Default 0.4. Thrun's rule is tolerance 1; on a
    /// real log the scan fit varies by tens of percent from place to place (clutter, people, map
    /// error), and a box the map lacks halves it: with tolerance 1 (or 0.5) random particles are
    /// injected there, and one of them that happens to fit better than the true pose, the box
    /// unexplained, takes the estimate away. A kidnapping drops the fit by far more. (Both
    /// averages are bias-corrected running means, so recovery works from the first updates on;
    /// see `MonteCarloLocalizer`.)
    pub tolerance: f64,
    /// Inject only once the fit has stayed poor over this much travel, m. Default 2.0. A robot
    /// that stands or turns on the spot beside a box the map lacks sees the same poorly fitting
    /// scan again and again; counted as fresh evidence each time, it lets a random particle in a
    /// look-alike room of the building (where a wall happens to stand where the box is) outweigh
    /// the true pose. A kidnapped robot that drives on keeps fitting poorly wherever it goes, and
    /// is recovered after this much travel. 0 injects as soon as the fit drops (Table 8.3).
    pub min_travel: f64,
}

impl Default for RecoveryConfig {
    fn default() -> Self {
        RecoveryConfig {
            alpha_slow: 0.001,
            alpha_fast: 0.1,
            tolerance: 0.4,
            min_travel: 2.0,
        }
    }
}

/// Lost detection and global relocalization — sensor resetting (Lenser & Veloso 2000) in the
/// form ROS AMCL's global relocalization takes: when the scan has fitted the estimate badly on
/// `updates` filter updates in a row, the belief is reset to a uniform cloud over the free space
/// (`kld.max_particles` of them, tempered as after a global start) mixed with the old cloud, and
/// the filter relocalizes while it is [`relocalizing`](crate::MonteCarloLocalizer::relocalizing).
///
/// The fit is the share of the scan's end points that lie within `distance` of a mapped
/// obstacle, seen from the estimate: a linear measure, unlike Augmented MCL's likelihood averages
/// (whose geometric mean over beams falls below any tolerance when a box the map lacks hides a
/// fifth of the beams) and unlike the likelihood with beam skipping (which leaves out exactly the
/// beams that disagree: after a kidnapping, the fit it reports stays good). Tracking in a known
/// building most end points lie on walls; 2 m away from the truth few do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LostConfig {
    /// Consecutive poorly fitting filter updates (each after `update_min_d` of travel or
    /// `update_min_a_deg` of turn) that mean "lost". 0 (the default here; the execution layer
    /// turns it on) never resets.
    pub updates: usize,
    /// A scan fits poorly when less than this share of its end points lies on the map. Default
    /// 0.5.
    pub fit: f64,
    /// An end point lies on the map within this distance of a mapped obstacle, m. Default 0.3.
    pub distance: f64,
}

impl Default for LostConfig {
    fn default() -> Self {
        LostConfig {
            updates: 0,
            fit: 0.5,
            distance: 0.3,
        }
    }
}

/// Local resetting: sensor-resetting localization (Lenser & Veloso 2000) confined to the
/// neighbourhood of the estimate, the first answer to a poor fit before global relocalization
/// ([`LostConfig`]). A wheel that slips while its encoder counts the full turn rotates the robot
/// by tens of degrees the odometry never reports; the odometry motion model's noise (a few
/// degrees per metre) cannot follow, and the cloud tracks on with the wrong heading. When the
/// scan has fitted the predicted pose — the estimate moved on by odometry, before the scan
/// weighs the cloud — poorly (`fit`, `lost.distance`) on `updates` filter updates in a row,
/// `particles` fresh particles drawn around that pose (σ `sigma_xy` in x and y,
/// `sigma_theta_deg` in heading) join the cloud, together holding `share` of the weight, and
/// this update's scan weighs the mixture with every beam (beam skipping would judge beams by
/// how many of the mixed particles they agree with) and tempering as after a global start.
/// Where the cloud was right, its particles keep outweighing the fresh ones and the estimate
/// does not move; after a slip the fresh particles near the true pose win. It repeats while the
/// fit stays poor; `lost.updates` poor updates still mean a global relocalization.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalResetConfig {
    /// Consecutive poorly fitting updates that trigger a local reset. 0 (the default here; the
    /// execution layer turns it on) never does.
    pub updates: usize,
    /// A scan fits the predicted pose poorly when less than this share of its end points lies
    /// within `lost.distance` of a mapped obstacle. Default 0.7.
    pub fit: f64,
    /// Fresh particles per reset. Default 1000.
    pub particles: usize,
    /// The weight they hold together, (0, 1). Default 0.5.
    pub share: f64,
    /// σ of their position around the predicted pose, m. Default 0.3.
    pub sigma_xy: f64,
    /// σ of their heading, degrees. Default 30.
    pub sigma_theta_deg: f64,
}

impl Default for LocalResetConfig {
    fn default() -> Self {
        LocalResetConfig {
            updates: 0,
            fit: 0.7,
            particles: 1000,
            share: 0.5,
            sigma_xy: 0.3,
            sigma_theta_deg: 30.0,
        }
    }
}

/// KLD-sampling (Fox 2003): at each resampling draw particles until their number bounds, with
/// probability 1 − δ, the Kullback–Leibler distance between the sample-based and the true
/// posterior by ε; the number follows from the count k of (x, y, θ) bins the drawn particles
/// occupy. A global cloud needs many particles, a tracked robot few.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KldConfig {
    /// Default true. Off: every resampling draws `particles` particles.
    pub enabled: bool,
    /// Never fewer particles. Default 500 (AMCL 100).
    pub min_particles: usize,
    /// Never more; also the particle count of a global start. Default 20000 (AMCL 5000): a
    /// uniform start over an office floor of ~600 m² free space needs that many.
    pub max_particles: usize,
    /// ε, the bound on the KL distance. Default 0.05 (AMCL `kld_err` 0.01).
    pub epsilon: f64,
    /// z_{1−δ}, the upper standard-normal quantile. Default 2.326 (δ = 0.01).
    pub z: f64,
    /// Bin size in x and y, m. Default 0.5 (AMCL).
    pub bin_xy: f64,
    /// Bin size in θ, degrees. Default 10 (AMCL).
    pub bin_theta_deg: f64,
}

impl Default for KldConfig {
    fn default() -> Self {
        KldConfig {
            enabled: true,
            min_particles: 500,
            max_particles: 20_000,
            epsilon: 0.05,
            z: 2.326,
            bin_xy: 0.5,
            bin_theta_deg: 10.0,
        }
    }
}

/// Gaussian spread of the particles around a known start pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartSpread {
    /// σ in x and in y, m. Default 0.1.
    pub sigma_xy: f64,
    /// σ in θ, degrees. Default 5.
    pub sigma_theta_deg: f64,
}

impl Default for StartSpread {
    fn default() -> Self {
        StartSpread {
            sigma_xy: 0.1,
            sigma_theta_deg: 5.0,
        }
    }
}

/// The most particles a filter may have: 1000 × the default maximum, about 32 MB of particles.
pub const MAX_PARTICLES: usize = 20_000_000;

impl MclConfig {
    pub fn update_min_a(&self) -> f64 {
        self.update_min_a_deg.to_radians()
    }

    /// Particle count of a uniform (global) start.
    pub fn global_particles(&self) -> usize {
        if self.kld.enabled {
            self.kld.max_particles
        } else {
            self.particles
        }
    }

    /// Particle count of a tracking start.
    pub fn tracking_particles(&self) -> usize {
        if self.kld.enabled {
            self.particles
                .clamp(self.kld.min_particles, self.kld.max_particles)
        } else {
            self.particles
        }
    }

    /// Checks every value once; the error names the field.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let count = |field, v: usize| {
            if (1..=MAX_PARTICLES).contains(&v) {
                Ok(())
            } else {
                Err(ParamsError::new(field, v, "must be between 1 and 20000000"))
            }
        };
        count("particles", self.particles)?;
        let m = &self.motion;
        non_negative("motion.alpha1", m.alpha1)?;
        non_negative("motion.alpha2", m.alpha2)?;
        non_negative("motion.alpha3", m.alpha3)?;
        non_negative("motion.alpha4", m.alpha4)?;
        let s = &self.sensor;
        if s.beams == 0 || s.beams > 100_000 {
            return Err(ParamsError::new(
                "sensor.beams",
                s.beams,
                "must be between 1 and 100000",
            ));
        }
        positive("sensor.sigma_hit", s.sigma_hit)?;
        non_negative("sensor.z_hit", s.z_hit)?;
        non_negative("sensor.z_short", s.z_short)?;
        non_negative("sensor.z_max", s.z_max)?;
        non_negative("sensor.z_rand", s.z_rand)?;
        positive("sensor.lambda_short", s.lambda_short)?;
        if s.z_hit + s.z_rand <= 0.0 {
            return Err(ParamsError::new(
                "sensor.z_hit",
                s.z_hit,
                "z_hit and z_rand are both zero: no reading would have any likelihood",
            ));
        }
        if s.z_rand <= 0.0 {
            return Err(ParamsError::new(
                "sensor.z_rand",
                s.z_rand,
                "must be positive: without it one unexpected reading (a person) zeroes a particle's weight",
            ));
        }
        if let Some(r) = s.max_range {
            positive("sensor.max_range", r)?;
        }
        let b = &s.beam_skip;
        positive("sensor.beam_skip.distance", b.distance)?;
        within(
            "sensor.beam_skip.threshold",
            b.threshold,
            0.0,
            1.0,
            "a share in [0, 1]",
        )?;
        within(
            "sensor.beam_skip.error_threshold",
            b.error_threshold,
            0.0,
            1.0,
            "a share in [0, 1]",
        )?;
        non_negative("update_min_d", self.update_min_d)?;
        non_negative("update_min_a_deg", self.update_min_a_deg)?;
        within(
            "resample_threshold",
            self.resample_threshold,
            0.0,
            1.0,
            "a share in [0, 1]",
        )?;
        within(
            "tempering_ess",
            self.tempering_ess,
            0.0,
            1.0,
            "a share in [0, 1]",
        )?;
        let r = &self.recovery;
        within(
            "recovery.alpha_slow",
            r.alpha_slow,
            0.0,
            1.0,
            "a decay rate in [0, 1]",
        )?;
        within(
            "recovery.alpha_fast",
            r.alpha_fast,
            0.0,
            1.0,
            "a decay rate in [0, 1]",
        )?;
        within(
            "recovery.tolerance",
            r.tolerance,
            1e-6,
            1.0,
            "a share in (0, 1]",
        )?;
        non_negative("recovery.min_travel", r.min_travel)?;
        if r.alpha_slow > 0.0 && r.alpha_fast <= r.alpha_slow {
            return Err(ParamsError::new(
                "recovery.alpha_fast",
                r.alpha_fast,
                "must be larger than alpha_slow (the short-term average must react faster)",
            ));
        }
        within("lost.fit", self.lost.fit, 0.0, 1.0, "a share in [0, 1]")?;
        positive("lost.distance", self.lost.distance)?;
        let l = &self.local_reset;
        if l.updates > 0 {
            count("local_reset.particles", l.particles)?;
        }
        within("local_reset.fit", l.fit, 0.0, 1.0, "a share in [0, 1]")?;
        within(
            "local_reset.share",
            l.share,
            1e-6,
            1.0 - 1e-6,
            "a share in (0, 1)",
        )?;
        non_negative("local_reset.sigma_xy", l.sigma_xy)?;
        non_negative("local_reset.sigma_theta_deg", l.sigma_theta_deg)?;
        let k = &self.kld;
        if k.enabled {
            count("kld.min_particles", k.min_particles)?;
            count("kld.max_particles", k.max_particles)?;
            if k.min_particles > k.max_particles {
                return Err(ParamsError::new(
                    "kld.max_particles",
                    k.max_particles,
                    "must be at least kld.min_particles",
                ));
            }
            within(
                "kld.epsilon",
                k.epsilon,
                1e-6,
                1.0,
                "must lie in [0.000001, 1]",
            )?;
            positive("kld.z", k.z)?;
            positive("kld.bin_xy", k.bin_xy)?;
            positive("kld.bin_theta_deg", k.bin_theta_deg)?;
        }
        non_negative("start.sigma_xy", self.start.sigma_xy)?;
        non_negative("start.sigma_theta_deg", self.start.sigma_theta_deg)?;
        positive("cluster_size", self.cluster_size)?;
        Ok(())
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ParamsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ParamsError::new(
            field,
            v,
            "must be a positive, finite number",
        ))
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ParamsError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ParamsError::new(
            field,
            v,
            "must be zero or a positive, finite number",
        ))
    }
}

fn within(
    field: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    reason: &'static str,
) -> Result<(), ParamsError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ParamsError::new(field, v, reason))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip_through_yaml() {
        let p = MclConfig::default();
        p.validate().unwrap();
        let text = serde_norway::to_string(&p).unwrap();
        let back: MclConfig = serde_norway::from_str(&text).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn partial_yaml_keeps_other_defaults_and_unknown_keys_fail() {
        let p: MclConfig = serde_norway::from_str("sensor: {beams: 20}\n").unwrap();
        assert_eq!(p.sensor.beams, 20);
        assert_eq!(p.sensor.sigma_hit, 0.15);
        assert!(serde_norway::from_str::<MclConfig>("sensor: {beam: 20}\n").is_err());
    }

    #[test]
    fn bad_values_name_their_field() {
        type Change = fn(&mut MclConfig);
        let cases: [(Change, &str); 9] = [
            (|p| p.particles = 0, "particles"),
            (|p| p.motion.alpha2 = -1.0, "motion.alpha2"),
            (|p| p.sensor.sigma_hit = f64::NAN, "sensor.sigma_hit"),
            (|p| p.sensor.z_rand = 0.0, "sensor.z_rand"),
            (|p| p.resample_threshold = 1.5, "resample_threshold"),
            (|p| p.kld.min_particles = 30_000, "kld.max_particles"),
            (|p| p.recovery.alpha_fast = 0.0005, "recovery.alpha_fast"),
            (
                |p| p.sensor.beam_skip.distance = 0.0,
                "sensor.beam_skip.distance",
            ),
            (
                |p| p.sensor.beam_skip.threshold = f64::NAN,
                "sensor.beam_skip.threshold",
            ),
        ];
        for (change, field) in cases {
            let mut p = MclConfig::default();
            change(&mut p);
            assert_eq!(p.validate().unwrap_err().field, field);
        }
    }
}
