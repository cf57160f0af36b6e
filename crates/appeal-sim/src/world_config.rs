//! How the true world differs from the map the robot was given, and the `WORLD.toml` file format.
//!
//! APPEAL's robot plans on a map of the building, but the building it drives through has boxes
//! someone left in a corridor and people walking about. Both are off by default; a `WORLD.toml`
//! (the `--world` option of `appeal drive` and the experiments) switches them on:
//!
//! ```toml
//! # WORLD.toml: every section and field is optional; missing ones take their defaults.
//! [boxes]
//! count = 2          # boxes left in corridors and doorways
//! width = 0.5
//! depth = 0.4
//!
//! [people]
//! count = 3          # people walking between random points
//! avoid_robot = true   # they see the robot and let it pass (the default)
//!
//! [noise]            # optional: replaces the [noise] section of the simulator config
//! alpha3 = 4e-4
//! ```
//!
//! Inside a full simulator config (`SIM.toml`) the same sections are `[world.boxes]` and
//! `[world.people]`.

use crate::config::{Check, NoiseConfig, SimConfig};
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The true world's differences from the map.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// Unexpected static obstacles.
    pub boxes: BoxesConfig,
    /// Moving obstacles.
    pub people: PeopleConfig,
}

/// Where boxes may be placed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxPlacement {
    /// In corridors and doorways, "where a person would leave a box": on the medial axis of free
    /// space that is at most `max_passage_clearance` from the walls.
    #[default]
    Passages,
    /// Anywhere in free space.
    Anywhere,
}

/// Unexpected static obstacles: axis-aligned boxes rasterised into the true world.
///
/// A box never covers the start pose or a keep-clear point (the goals), and never cuts the free
/// space reachable from the start apart for the robot (checked with a flood fill over the cells
/// where the robot's disc fits).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoxesConfig {
    /// How many boxes. Default 0.
    pub count: usize,
    /// Size along the map's x axis, m. Default 0.5: a moving box.
    pub width: f64,
    /// Size along the map's y axis, m. Default 0.5.
    pub depth: f64,
    /// Where boxes go. Default `passages`.
    pub placement: BoxPlacement,
    /// With `passages`: the largest wall clearance of a medial-axis cell that counts as a passage,
    /// m. Default 1.0: corridors up to about 2 m wide and doorways.
    pub max_passage_clearance: f64,
    /// Smallest gap between a box and the start position or a keep-clear point, beyond the robot's
    /// radius, m. Default 0.5: the robot can still turn where it starts and where it must arrive.
    pub keep_clear_gap: f64,
    /// Random placements tried per box before giving up with an error. Default 200.
    pub attempts_per_box: usize,
    /// Room a robot needs to get past a box, m: a box may narrow the only way somewhere to no less
    /// than 2 × (robot radius + `passage_margin`). Default 0.15: with the Pioneer's 0.25 m that is
    /// 0.8 m, the narrowest door the office generator cuts for it. A robot does not get through a
    /// gap it just fits into — no controller drives a 0.5 m robot through a 0.52 m gap — and a box
    /// that leaves less than a doorway has shut the way.
    pub passage_margin: f64,
}

impl Default for BoxesConfig {
    fn default() -> Self {
        BoxesConfig {
            count: 0,
            width: 0.5,
            depth: 0.5,
            placement: BoxPlacement::Passages,
            max_passage_clearance: 1.0,
            keep_clear_gap: 0.5,
            attempts_per_box: 200,
            passage_margin: 0.15,
        }
    }
}

/// Moving obstacles: people as discs walking between random free points along wall-free paths,
/// pausing at each. People pass through each other (only the robot's view of them matters).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PeopleConfig {
    /// How many people. Default 0.
    pub count: usize,
    /// Radius of a person's disc, m. Default 0.25: shoulder width about 0.5 m.
    pub radius: f64,
    /// Slowest walking speed, m/s. Default 0.5: an ambling walk.
    pub speed_min: f64,
    /// Fastest walking speed, m/s. Default 1.2: a brisk walk (average walking speed ≈ 1.3 m/s
    /// outdoors; indoors slower). Each trip draws its speed uniformly in [speed_min, speed_max].
    pub speed_max: f64,
    /// Longest pause at the end of a trip, s; each pause is uniform in [0, pause_max]. Default 5.
    pub pause_max: f64,
    /// How far away the next destination may be, m (a square window around the person).
    /// Default 15: a walk to a nearby office, and it keeps the path search cheap on big maps.
    pub trip_range: f64,
    /// Whether people yield to the robot: they stop while the robot is within `yield_gap` ahead of
    /// them. Default true: people in an office see a robot and let it pass. With false they walk
    /// on and the robot must avoid them — even walking into a robot that stands still, which no
    /// controller can avoid; they still never walk *through* the robot (they stop on contact, and
    /// the robot's bumper reports it). A stress test, not an office.
    pub avoid_robot: bool,
    /// With `avoid_robot`: the gap between a person and the robot at which the person stops, m.
    /// Default 0.5.
    pub yield_gap: f64,
    /// A person held up (by the robot) this long turns round and picks a new destination that
    /// does not lie beyond the robot, s. Default 5.
    pub patience: f64,
    /// After turning round, the person keeps away from where the robot stood for this long, s:
    /// no way they pick passes nearer to it than they are, so they wait for the robot to get
    /// through a door rather than walk back into it. Default 20. (With 0, a person in a room whose
    /// door the robot waits in keeps coming back to the door: the regression test is in
    /// `people.rs`.)
    pub keep_away: f64,
}

impl Default for PeopleConfig {
    fn default() -> Self {
        PeopleConfig {
            count: 0,
            radius: 0.25,
            speed_min: 0.5,
            speed_max: 1.2,
            pause_max: 5.0,
            trip_range: 15.0,
            avoid_robot: true,
            yield_gap: 0.5,
            patience: 5.0,
            keep_away: 20.0,
        }
    }
}

impl WorldConfig {
    pub(crate) fn validate_with(&self, c: &Check<'_>) -> Result<(), ConfigError> {
        let b = &self.boxes;
        c.positive("world.boxes.width", b.width)?;
        c.positive("world.boxes.depth", b.depth)?;
        c.positive("world.boxes.max_passage_clearance", b.max_passage_clearance)?;
        c.non_negative("world.boxes.keep_clear_gap", b.keep_clear_gap)?;
        c.non_negative("world.boxes.passage_margin", b.passage_margin)?;
        if b.count > 10_000 {
            return Err(c.invalid("world.boxes.count", b.count, "at most 10000 boxes"));
        }
        if b.count > 0 && b.attempts_per_box == 0 {
            return Err(c.invalid(
                "world.boxes.attempts_per_box",
                0,
                "must be at least 1 when boxes are asked for",
            ));
        }
        let p = &self.people;
        if p.count > 10_000 {
            return Err(c.invalid("world.people.count", p.count, "at most 10000 people"));
        }
        c.positive("world.people.radius", p.radius)?;
        c.positive("world.people.speed_min", p.speed_min)?;
        c.positive("world.people.speed_max", p.speed_max)?;
        if p.speed_max < p.speed_min {
            return Err(c.invalid(
                "world.people.speed_max",
                p.speed_max,
                "must be at least world.people.speed_min",
            ));
        }
        c.non_negative("world.people.pause_max", p.pause_max)?;
        c.positive("world.people.trip_range", p.trip_range)?;
        c.non_negative("world.people.yield_gap", p.yield_gap)?;
        c.positive("world.people.patience", p.patience)?;
        c.non_negative("world.people.keep_away", p.keep_away)?;
        Ok(())
    }
}

/// A `WORLD.toml` file: the world sections plus an optional noise override.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldFile {
    /// Unexpected static obstacles.
    pub boxes: BoxesConfig,
    /// Moving obstacles.
    pub people: PeopleConfig,
    /// When present, replaces the simulator config's noise section (missing fields take the
    /// defaults of [`NoiseConfig`], not the values being replaced).
    pub noise: Option<NoiseConfig>,
}

impl WorldFile {
    /// Parses and validates a `WORLD.toml`; `path` only names the source in errors.
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let file: WorldFile = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        // Validate the way it will be used: inside a simulator config.
        let mut probe = SimConfig::default();
        file.apply_to(&mut probe);
        probe.validate_for(path)?;
        Ok(file)
    }

    /// Reads, parses and validates a `WORLD.toml`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Puts this world (and the noise override, if any) into a simulator config.
    pub fn apply_to(&self, config: &mut SimConfig) {
        config.world.boxes = self.boxes.clone();
        config.world.people = self.people.clone();
        if let Some(noise) = &self.noise {
            config.noise = noise.clone();
        }
    }

    /// The file as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a WorldFile always serializes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_file_round_trips_and_applies() {
        let text = "[boxes]\ncount = 2\nplacement = \"anywhere\"\n[people]\ncount = 3\navoid_robot = true\n[noise]\nalpha3 = 4e-4\n";
        let w = WorldFile::from_toml_str(text, "WORLD.toml").unwrap();
        assert_eq!(w.boxes.count, 2);
        assert_eq!(w.boxes.placement, BoxPlacement::Anywhere);
        assert!(w.people.avoid_robot);
        let back = WorldFile::from_toml_str(&w.to_toml_string(), "again.toml").unwrap();
        assert_eq!(back, w);
        let mut c = SimConfig::default();
        w.apply_to(&mut c);
        assert_eq!(c.world.people.count, 3);
        assert_eq!(c.noise.alpha3, 4e-4);
        assert_eq!(c.noise.alpha1, NoiseConfig::default().alpha1);
    }

    #[test]
    fn world_file_without_noise_keeps_the_config_noise() {
        let w = WorldFile::from_toml_str("[people]\ncount = 1\n", "w.toml").unwrap();
        let mut c = SimConfig::noiseless();
        w.apply_to(&mut c);
        assert_eq!(c.noise, NoiseConfig::none());
    }

    #[test]
    fn world_file_errors_name_file_and_field() {
        let e = WorldFile::from_toml_str("[boxes]\ncont = 2\n", "WORLD.toml").unwrap_err();
        assert!(
            e.to_string().contains("WORLD.toml") && e.to_string().contains("cont"),
            "{e}"
        );
        let e = WorldFile::from_toml_str("[people]\nradius = -0.2\n", "WORLD.toml").unwrap_err();
        assert!(
            matches!(
                e,
                ConfigError::Invalid {
                    field: "world.people.radius",
                    ..
                }
            ),
            "{e:?}"
        );
        let e =
            WorldFile::from_toml_str("[boxes]\nplacement = \"ceiling\"\n", "W.toml").unwrap_err();
        assert!(
            e.to_string().contains("placement") || e.to_string().contains("ceiling"),
            "{e}"
        );
        // A robot section does not belong in a world file.
        assert!(WorldFile::from_toml_str("[robot]\nradius = 0.3\n", "W.toml").is_err());
    }
}
