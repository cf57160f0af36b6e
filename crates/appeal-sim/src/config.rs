//! The simulator's configuration: robot, laser, noise and world, as one typed TOML file.
//!
//! Every number that shapes a run lives here with its default and the source of that default, so
//! a run is fully described by its `SimConfig` and its seed (the resolved config is written beside
//! every run's output). Missing fields take their defaults; unknown fields are errors, so a typo
//! never silently falls back to a default. Values are checked once, by [`SimConfig::validate`]
//! (called by [`SimConfig::from_toml_str`], [`SimConfig::load`] and the robot builder).
//!
//! Angles in the file are in degrees (field names end in `_deg`), because that is how the Pioneer
//! and SICK data sheets state them; the accessor methods return radians.
//!
//! ```toml
//! [robot]
//! radius = 0.25
//! v_max = 0.75
//! omega_max_deg = 100.0
//!
//! [laser]
//! range_sigma = 0.01
//!
//! [noise]
//! alpha3 = 1e-4
//!
//! [world.boxes]
//! count = 2
//!
//! [world.people]
//! count = 1
//! ```

use crate::error::ConfigError;
use crate::world_config::WorldConfig;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The whole simulator configuration (`SIM.toml`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Footprint, limits and physics step of the robot.
    pub robot: RobotConfig,
    /// The planar laser range finder.
    pub laser: LaserConfig,
    /// Odometry drift and actuation noise.
    pub noise: NoiseConfig,
    /// How the true world differs from the map: unexpected boxes and walking people.
    pub world: WorldConfig,
}

/// A differential-drive robot with a circular footprint (a Pioneer II-class base).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// Radius of the circular footprint, m. Default 0.25: the issue's Pioneer II figure (the P2-DX
    /// body is 44 × 38 cm; 0.25 m is the radius the navigation literature uses for it).
    pub radius: f64,
    /// Largest forward speed, m/s. Default 0.75: the P2-DX firmware's default top speed
    /// (the issue: ≈ 0.75–1.0 m/s).
    pub v_max: f64,
    /// Largest backward speed (a positive number), m/s. Default 0.75: the Pioneer drives backwards
    /// as fast as forwards.
    pub v_reverse_max: f64,
    /// Largest turn rate, °/s. Default 100: the P2-DX firmware default (the issue: ≈ 100°/s).
    pub omega_max_deg: f64,
    /// Forward acceleration, m/s². Default 0.5: Fox, Burgard & Thrun (1997) and the issue's
    /// reference values (0.5–0.8).
    pub linear_accel: f64,
    /// Braking deceleration, m/s². Default 0.5, as `linear_accel`: a controller that assumes one
    /// acceleration for both (the dynamic window does) then predicts braking right.
    pub linear_decel: f64,
    /// Angular acceleration, °/s². Default 100: the issue's Pioneer figure.
    pub angular_accel_deg: f64,
    /// Physics step, s (rounded to whole nanoseconds). Default 0.01: ten steps per 10 Hz control
    /// period, fine enough that collisions are found within 7.5 mm of travel at full speed. Each
    /// step drives an exact arc.
    pub physics_step: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            radius: 0.25,
            v_max: 0.75,
            v_reverse_max: 0.75,
            omega_max_deg: 100.0,
            linear_accel: 0.5,
            linear_decel: 0.5,
            angular_accel_deg: 100.0,
            physics_step: 0.01,
        }
    }
}

impl RobotConfig {
    /// What the controller may command of this robot.
    pub fn limits(&self) -> appeal_core::RobotLimits {
        appeal_core::RobotLimits {
            max_speed: self.v_max,
            max_turn_rate: self.omega_max(),
        }
    }

    /// Largest turn rate, rad/s.
    pub fn omega_max(&self) -> f64 {
        self.omega_max_deg.to_radians()
    }

    /// Angular acceleration, rad/s².
    pub fn angular_accel(&self) -> f64 {
        self.angular_accel_deg.to_radians()
    }

    /// The physics step as an exact duration.
    pub fn physics_step(&self) -> Duration {
        Duration::from_nanos((self.physics_step * 1e9).round() as u64)
    }
}

/// A planar laser range finder at the robot's centre, facing forward (a SICK LMS 200).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LaserConfig {
    /// Number of beams. Default 181: the LMS 200 at 1° resolution over 180°.
    pub beams: usize,
    /// Field of view, °, centred on the robot's heading; beams are spread evenly over it, the first
    /// at −fov/2 (right). Default 180.
    pub fov_deg: f64,
    /// Largest range, m; beams without an echo report this. Default 8: the LMS 200 in its
    /// 8 m / mm-resolution mode.
    pub range_max: f64,
    /// Standard deviation of the Gaussian range noise, m. Default 0.01: the LMS 200's statistical
    /// error (data sheet: ±15 mm systematic, σ ≈ 5–10 mm).
    pub range_sigma: f64,
    /// Probability that a beam returns no echo (reads `range_max`), per beam and scan.
    /// Default 0: the LMS is reliable indoors; raise it to model glass and black surfaces.
    pub dropout: f64,
}

impl Default for LaserConfig {
    fn default() -> Self {
        LaserConfig {
            beams: 181,
            fov_deg: 180.0,
            range_max: 8.0,
            range_sigma: 0.01,
            dropout: 0.0,
        }
    }
}

impl LaserConfig {
    /// The angle of the first beam in the robot frame, rad.
    pub fn angle_min(&self) -> f64 {
        -0.5 * self.fov_deg.to_radians()
    }

    /// The angle between neighbouring beams, rad.
    pub fn angle_increment(&self) -> f64 {
        if self.beams > 1 {
            self.fov_deg.to_radians() / (self.beams - 1) as f64
        } else {
            0.0
        }
    }
}

/// Odometry drift and actuation noise. Each source draws from its own seeded stream, so switching
/// one off does not change the others' sequences.
///
/// Odometry follows the α1–α4 model of Thrun, Burgard & Fox (*Probabilistic Robotics*, §5.4) with
/// one change: the noise *variance* grows linearly with the motion (a random walk), not with its
/// square, so the drift over a path does not depend on how finely the physics step cuts it. After
/// driving `d` metres straight the distance error has σ = √(α3·d); after turning `a` radians on the
/// spot the heading error has σ = √(α1·a). All zero means odometry equals the true motion exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Heading variance per radian turned, rad²/rad. Default 4e-4: σ = 2 % of a one-radian turn
    /// (a Pioneer's wheel odometry; Thrun, Burgard & Fox, *Probabilistic Robotics*, §5.4). The
    /// execution layer localizes with Monte Carlo localization; [`NoiseConfig::small`] is the
    /// nearly drift-free odometry for runs that dead-reckon.
    pub alpha1: f64,
    /// Heading variance per metre driven, rad²/m. Default 1e-4: σ ≈ 0.6° after 1 m.
    pub alpha2: f64,
    /// Distance variance per metre driven, m²/m. Default 1e-4: σ = 1 cm (1 %) after 1 m.
    pub alpha3: f64,
    /// Distance variance per radian turned, m²/rad. Default 1e-6: σ = 1 mm per radian, small
    /// because a differential drive turning on the spot barely translates.
    pub alpha4: f64,
    /// Relative σ of the achieved forward speed against the commanded one, drawn per command.
    /// Default 0.02: motor controllers track to a few percent.
    pub actuation_v: f64,
    /// Relative σ of the achieved turn rate against the commanded one, drawn per command.
    /// Default 0.02.
    pub actuation_omega: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        NoiseConfig::realistic()
    }
}

impl NoiseConfig {
    /// A real Pioneer's wheel odometry: σ = 2 % of a one-radian turn, ≈ 0.6° of heading and 1 cm
    /// of distance per metre driven (Thrun, Burgard & Fox, §5.4, typical values).
    pub fn realistic() -> Self {
        NoiseConfig {
            alpha1: 4e-4,
            alpha2: 1e-4,
            alpha3: 1e-4,
            alpha4: 1e-6,
            actuation_v: 0.02,
            actuation_omega: 0.02,
        }
    }

    /// Nearly drift-free odometry (σ ≈ 0.006° of heading per metre), for runs that dead-reckon.
    pub fn small() -> Self {
        NoiseConfig {
            alpha1: 1e-7,
            alpha2: 1e-8,
            alpha3: 1e-6,
            alpha4: 1e-8,
            ..NoiseConfig::realistic()
        }
    }

    /// No odometry drift and no actuation noise.
    pub fn none() -> Self {
        NoiseConfig {
            alpha1: 0.0,
            alpha2: 0.0,
            alpha3: 0.0,
            alpha4: 0.0,
            actuation_v: 0.0,
            actuation_omega: 0.0,
        }
    }

    /// Whether odometry drifts at all.
    pub fn odometry_is_noisy(&self) -> bool {
        self.alpha1 > 0.0 || self.alpha2 > 0.0 || self.alpha3 > 0.0 || self.alpha4 > 0.0
    }
}

impl SimConfig {
    /// The defaults with every noise source off (odometry exact, laser exact, commands exact):
    /// for tests that check geometry.
    pub fn noiseless() -> Self {
        let mut c = SimConfig {
            noise: NoiseConfig::none(),
            ..SimConfig::default()
        };
        c.laser.range_sigma = 0.0;
        c.laser.dropout = 0.0;
        c
    }

    /// Parses and validates a config; `path` only names the source in errors.
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let config: SimConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        config.validate_for(path)?;
        Ok(config)
    }

    /// Reads, parses and validates a config file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// The config as TOML text (what [`from_toml_str`](Self::from_toml_str) reads back).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a SimConfig always serializes")
    }

    /// Checks every value once; errors name the field. Configs built in code are checked by the
    /// robot builder.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_for(Path::new("<SimConfig>"))
    }

    pub(crate) fn validate_for(&self, path: &Path) -> Result<(), ConfigError> {
        let c = Check(path);
        let r = &self.robot;
        c.positive("robot.radius", r.radius)?;
        c.positive("robot.v_max", r.v_max)?;
        c.non_negative("robot.v_reverse_max", r.v_reverse_max)?;
        c.positive("robot.omega_max_deg", r.omega_max_deg)?;
        c.positive("robot.linear_accel", r.linear_accel)?;
        c.positive("robot.linear_decel", r.linear_decel)?;
        c.positive("robot.angular_accel_deg", r.angular_accel_deg)?;
        c.within(
            "robot.physics_step",
            r.physics_step,
            1e-4,
            0.1,
            "the physics step must lie in [0.0001, 0.1] s",
        )?;
        let l = &self.laser;
        if l.beams == 0 || l.beams > 100_000 {
            return Err(c.invalid("laser.beams", l.beams, "must be between 1 and 100000"));
        }
        c.within(
            "laser.fov_deg",
            l.fov_deg,
            0.0,
            360.0,
            "must lie in [0, 360] degrees",
        )?;
        c.positive("laser.range_max", l.range_max)?;
        c.non_negative("laser.range_sigma", l.range_sigma)?;
        c.within(
            "laser.dropout",
            l.dropout,
            0.0,
            1.0,
            "a probability lies in [0, 1]",
        )?;
        let n = &self.noise;
        c.non_negative("noise.alpha1", n.alpha1)?;
        c.non_negative("noise.alpha2", n.alpha2)?;
        c.non_negative("noise.alpha3", n.alpha3)?;
        c.non_negative("noise.alpha4", n.alpha4)?;
        c.within(
            "noise.actuation_v",
            n.actuation_v,
            0.0,
            0.5,
            "a relative σ in [0, 0.5]",
        )?;
        c.within(
            "noise.actuation_omega",
            n.actuation_omega,
            0.0,
            0.5,
            "a relative σ in [0, 0.5]",
        )?;
        self.world.validate_with(&c)
    }
}

/// Field checks that name the file and field.
pub(crate) struct Check<'a>(pub(crate) &'a Path);

impl Check<'_> {
    pub(crate) fn invalid(
        &self,
        field: &'static str,
        value: impl std::fmt::Display,
        reason: &'static str,
    ) -> ConfigError {
        ConfigError::Invalid {
            path: PathBuf::from(self.0),
            field,
            value: value.to_string(),
            reason,
        }
    }

    pub(crate) fn positive(&self, field: &'static str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.invalid(field, v, "must be a positive, finite number"))
        }
    }

    pub(crate) fn non_negative(&self, field: &'static str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.invalid(field, v, "must be zero or a positive, finite number"))
        }
    }

    pub(crate) fn within(
        &self,
        field: &'static str,
        v: f64,
        lo: f64,
        hi: f64,
        reason: &'static str,
    ) -> Result<(), ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(self.invalid(field, v, reason))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip_through_toml() {
        let mut c = SimConfig::default();
        c.world.boxes.count = 3;
        c.world.people.count = 2;
        c.laser.dropout = 0.125;
        let text = c.to_toml_string();
        let back = SimConfig::from_toml_str(&text, "round.toml").unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn empty_file_is_the_defaults() {
        assert_eq!(
            SimConfig::from_toml_str("", "e.toml").unwrap(),
            SimConfig::default()
        );
    }

    #[test]
    fn partial_sections_keep_other_defaults() {
        let c = SimConfig::from_toml_str("[robot]\nv_max = 0.9\n", "p.toml").unwrap();
        assert_eq!(c.robot.v_max, 0.9);
        assert_eq!(c.robot.radius, 0.25);
        assert_eq!(c.laser, LaserConfig::default());
    }

    #[test]
    fn unknown_field_is_an_error_naming_file_and_field() {
        let e = SimConfig::from_toml_str("[robot]\nvmax = 0.9\n", "sim.toml").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ConfigError::Parse { .. }));
        assert!(msg.contains("sim.toml") && msg.contains("vmax"), "{msg}");
        assert!(msg.contains("line 2"), "{msg}");
    }

    #[test]
    fn wrong_type_is_a_parse_error() {
        let e = SimConfig::from_toml_str("[laser]\nbeams = \"many\"\n", "s.toml").unwrap_err();
        assert!(e.to_string().contains("beams"), "{e}");
    }

    #[test]
    fn bad_values_name_the_field() {
        for (text, field) in [
            ("[robot]\nv_max = -1.0\n", "robot.v_max"),
            ("[robot]\nradius = 0.0\n", "robot.radius"),
            ("[robot]\nphysics_step = 1.0\n", "robot.physics_step"),
            ("[laser]\nbeams = 0\n", "laser.beams"),
            ("[laser]\ndropout = 1.5\n", "laser.dropout"),
            ("[robot]\nlinear_accel = nan\n", "robot.linear_accel"),
            ("[noise]\nalpha2 = -1e-3\n", "noise.alpha2"),
            (
                "[world.people]\nspeed_min = 2.0\nspeed_max = 1.0\n",
                "world.people.speed_max",
            ),
            ("[world.boxes]\nwidth = inf\n", "world.boxes.width"),
        ] {
            match SimConfig::from_toml_str(text, "bad.toml") {
                Err(ConfigError::Invalid { field: f, path, .. }) => {
                    assert_eq!(f, field, "{text}");
                    assert_eq!(path, Path::new("bad.toml"));
                }
                other => panic!("{text}: expected Invalid({field}), got {other:?}"),
            }
        }
    }

    #[test]
    fn load_reports_a_missing_file() {
        let e = SimConfig::load("/nonexistent/sim.toml").unwrap_err();
        assert!(matches!(e, ConfigError::Io { .. }));
        assert!(e.to_string().contains("/nonexistent/sim.toml"));
    }

    #[test]
    fn laser_angles_span_the_field_of_view() {
        let l = LaserConfig::default();
        assert!((l.angle_min() + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((l.angle_increment() - 1f64.to_radians()).abs() < 1e-15);
        assert_eq!(
            RobotConfig::default().physics_step(),
            Duration::from_millis(10)
        );
    }
}
