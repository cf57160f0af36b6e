//! Fault campaigns: the `FAULTS.toml` format and the per-episode fault schedule drawn from it.
//!
//! The paper's reliability claim (fewer than 1 in 1000 unrecoverable failures) was measured on a
//! robot whose sensors and wheels work. A fault campaign asks what is left of it when they do not:
//! each fault kind alone, then mixed, on the same tasks and seeds as a fault-free run, so the time
//! a fault costs is measured against the same tasks without it. The simulator applies the faults
//! ([`appeal_sim::faults`]) to what the robot senses and does; this module only decides which,
//! when, how long and how strong — from the episode seed, so a campaign is reproducible bit for
//! bit, and so is every failure (`appeal run --faults FILE --fault KIND --seed S --sequence …`).
//!
//! Doors and crowds need the building: a door closes across the narrowest point of one of the
//! episode's planned paths, a crowd stands in a corridor on one; both appear as the robot comes
//! near, so the robot meets them mid-task.

use crate::collect::derive_seed;
use crate::scenario::Scenario;
use appeal_core::Vec2;
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_sim::{Fault, FaultEffect};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a FAULTS.toml cannot be used.
#[derive(Debug, Error)]
pub enum FaultsError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
    #[error("{path}: no fault kind {kind:?} in the file (it has: {have})")]
    NoSuchKind {
        path: PathBuf,
        kind: String,
        have: String,
    },
}

/// The fault kinds of a campaign, in report order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    LaserDropout,
    DeadBeams,
    SpuriousReturns,
    WheelSlip,
    WheelStuck,
    OdometryBias,
    Kidnap,
    Door,
    Crowd,
    CpuStarvation,
}

impl FaultKind {
    pub const ALL: [FaultKind; 10] = [
        FaultKind::LaserDropout,
        FaultKind::DeadBeams,
        FaultKind::SpuriousReturns,
        FaultKind::WheelSlip,
        FaultKind::WheelStuck,
        FaultKind::OdometryBias,
        FaultKind::Kidnap,
        FaultKind::Door,
        FaultKind::Crowd,
        FaultKind::CpuStarvation,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FaultKind::LaserDropout => "laser_dropout",
            FaultKind::DeadBeams => "dead_beams",
            FaultKind::SpuriousReturns => "spurious_returns",
            FaultKind::WheelSlip => "wheel_slip",
            FaultKind::WheelStuck => "wheel_stuck",
            FaultKind::OdometryBias => "odometry_bias",
            FaultKind::Kidnap => "kidnap",
            FaultKind::Door => "door",
            FaultKind::Crowd => "crowd",
            FaultKind::CpuStarvation => "cpu_starvation",
        }
    }

    pub fn parse(s: &str) -> Option<FaultKind> {
        FaultKind::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// Which faults an episode gets: one kind alone, or every kind of the file mixed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultMix {
    Only(FaultKind),
    Mixed,
}

impl FaultMix {
    pub fn name(self) -> &'static str {
        match self {
            FaultMix::Only(k) => k.name(),
            FaultMix::Mixed => "mixed",
        }
    }
}

/// A closed interval `[lo, hi]` drawn from uniformly.
pub type Range = [f64; 2];

/// `[campaign]`: how many faults, and when.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSection {
    /// Faults per episode (of the one kind; mixed: of kinds drawn at random).
    pub faults_per_episode: usize,
    /// Robot time (s) in which each fault may start.
    pub start: Range,
    /// Also run every kind of the file mixed.
    #[serde(default = "yes")]
    pub mixed: bool,
}

fn yes() -> bool {
    true
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserDropoutSection {
    pub duration: Range,
    /// Share of dropouts in which every beam reads maximum range (the rest deliver no scan).
    pub max_range_share: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadBeamsSection {
    pub duration: Range,
    /// Share of the beams that are dead (a contiguous block).
    pub fraction: Range,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpuriousSection {
    pub duration: Range,
    /// Probability per beam and scan of a spurious return.
    pub fraction: Range,
    /// The spurious range (m).
    pub range: Range,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipSection {
    pub duration: Range,
    /// Share of the wheel's turn that moves the robot.
    pub traction: Range,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DurationSection {
    pub duration: Range,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BiasSection {
    pub duration: Range,
    /// |scale error| of the encoders (sign drawn at random).
    pub scale: Range,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KidnapSection {
    /// How far the robot is carried (m).
    pub distance: Range,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorSection {
    pub duration: Range,
    /// The door closes when the robot comes within this distance (m).
    pub approach: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrowdSection {
    pub duration: Range,
    /// People standing (drawn as an integer in the range).
    pub people: Range,
    /// The crowd gathers when the robot comes within this distance (m).
    pub approach: f64,
}

/// A `FAULTS.toml`. Every kind section is optional; the kinds present are the campaign's.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultsFile {
    pub campaign: CampaignSection,
    pub laser_dropout: Option<LaserDropoutSection>,
    pub dead_beams: Option<DeadBeamsSection>,
    pub spurious_returns: Option<SpuriousSection>,
    pub wheel_slip: Option<SlipSection>,
    pub wheel_stuck: Option<DurationSection>,
    pub odometry_bias: Option<BiasSection>,
    pub kidnap: Option<KidnapSection>,
    pub door: Option<DoorSection>,
    pub crowd: Option<CrowdSection>,
    pub cpu_starvation: Option<DurationSection>,
    /// Where it was read from (for messages and reproducing commands).
    #[serde(skip)]
    pub path: PathBuf,
}

/// Disc radius of a closed door's leaf segments and of a standing person (m).
const DOOR_DISC: f64 = 0.15;
const PERSON: f64 = 0.25;
/// Doors and crowds stay this far (m) from a path's ends: not on the start or the goal.
const END_MARGIN: f64 = 1.5;

impl FaultsFile {
    /// Reads and validates a FAULTS.toml.
    pub fn load(path: &Path) -> Result<FaultsFile, FaultsError> {
        let text = std::fs::read_to_string(path).map_err(|source| FaultsError::Read {
            path: path.to_owned(),
            source,
        })?;
        FaultsFile::from_toml_str(&text, path)
    }

    /// Parses and validates FAULTS.toml text; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<FaultsFile, FaultsError> {
        let mut f: FaultsFile = toml::from_str(text).map_err(|e| FaultsError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        f.path = path.to_owned();
        f.validate()?;
        Ok(f)
    }

    fn validate(&self) -> Result<(), FaultsError> {
        let bad = |field: &str, message: String| FaultsError::Invalid {
            path: self.path.clone(),
            field: field.to_owned(),
            message,
        };
        let range = |field: &str, r: Range, max: f64| {
            if !(r[0].is_finite() && r[1].is_finite()) {
                return Err(bad(field, format!("{r:?} is not finite")));
            }
            if r[0] < 0.0 || r[0] > r[1] || r[1] > max {
                return Err(bad(
                    field,
                    format!("{r:?} must be [lo, hi] with 0 ≤ lo ≤ hi ≤ {max}"),
                ));
            }
            Ok(())
        };
        let positive = |field: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(bad(field, format!("{x} must be a positive number")))
            }
        };
        let c = &self.campaign;
        if c.faults_per_episode == 0 {
            return Err(bad(
                "campaign.faults_per_episode",
                "must be at least 1".into(),
            ));
        }
        range("campaign.start", c.start, f64::MAX)?;
        const LONG: f64 = 3600.0;
        if let Some(s) = &self.laser_dropout {
            range("laser_dropout.duration", s.duration, LONG)?;
            range("laser_dropout.max_range_share", [s.max_range_share; 2], 1.0)?;
        }
        if let Some(s) = &self.dead_beams {
            range("dead_beams.duration", s.duration, LONG)?;
            range("dead_beams.fraction", s.fraction, 1.0)?;
        }
        if let Some(s) = &self.spurious_returns {
            range("spurious_returns.duration", s.duration, LONG)?;
            range("spurious_returns.fraction", s.fraction, 1.0)?;
            range("spurious_returns.range", s.range, 100.0)?;
        }
        if let Some(s) = &self.wheel_slip {
            range("wheel_slip.duration", s.duration, LONG)?;
            range("wheel_slip.traction", s.traction, 1.0)?;
        }
        if let Some(s) = &self.wheel_stuck {
            range("wheel_stuck.duration", s.duration, LONG)?;
        }
        if let Some(s) = &self.odometry_bias {
            range("odometry_bias.duration", s.duration, f64::MAX)?;
            range("odometry_bias.scale", s.scale, 0.5)?;
        }
        if let Some(s) = &self.kidnap {
            range("kidnap.distance", s.distance, 100.0)?;
        }
        if let Some(s) = &self.door {
            range("door.duration", s.duration, LONG)?;
            positive("door.approach", s.approach)?;
        }
        if let Some(s) = &self.crowd {
            range("crowd.duration", s.duration, LONG)?;
            range("crowd.people", s.people, 50.0)?;
            if s.people[0] < 1.0 {
                return Err(bad("crowd.people", "needs at least one person".into()));
            }
            positive("crowd.approach", s.approach)?;
        }
        if let Some(s) = &self.cpu_starvation {
            range("cpu_starvation.duration", s.duration, LONG)?;
        }
        if self.kinds().is_empty() {
            return Err(bad("", "no fault kind section ([laser_dropout], …)".into()));
        }
        Ok(())
    }

    /// The kinds this file has a section for, in report order.
    pub fn kinds(&self) -> Vec<FaultKind> {
        FaultKind::ALL
            .into_iter()
            .filter(|k| match k {
                FaultKind::LaserDropout => self.laser_dropout.is_some(),
                FaultKind::DeadBeams => self.dead_beams.is_some(),
                FaultKind::SpuriousReturns => self.spurious_returns.is_some(),
                FaultKind::WheelSlip => self.wheel_slip.is_some(),
                FaultKind::WheelStuck => self.wheel_stuck.is_some(),
                FaultKind::OdometryBias => self.odometry_bias.is_some(),
                FaultKind::Kidnap => self.kidnap.is_some(),
                FaultKind::Door => self.door.is_some(),
                FaultKind::Crowd => self.crowd.is_some(),
                FaultKind::CpuStarvation => self.cpu_starvation.is_some(),
            })
            .collect()
    }

    /// The campaign's variants: each kind alone, then mixed (if asked for).
    pub fn mixes(&self) -> Vec<FaultMix> {
        let mut v: Vec<FaultMix> = self.kinds().into_iter().map(FaultMix::Only).collect();
        if self.campaign.mixed {
            v.push(FaultMix::Mixed);
        }
        v
    }

    /// `--fault NAME`: a kind of this file, or `mixed`.
    pub fn mix(&self, name: &str) -> Result<FaultMix, FaultsError> {
        let found = self.mixes().into_iter().find(|m| m.name() == name);
        found.ok_or_else(|| FaultsError::NoSuchKind {
            path: self.path.clone(),
            kind: name.to_owned(),
            have: self
                .mixes()
                .iter()
                .map(|m| m.name())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

fn draw(rng: &mut ChaCha8Rng, r: Range) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..=r[1])
    } else {
        r[0]
    }
}

/// The fault schedule of one episode: `sequence` (goal indices) driven on `scenario` with the
/// episode seed `seed`. The same arguments give the same schedule.
pub fn schedule(
    file: &FaultsFile,
    mix: FaultMix,
    scenario: &Scenario,
    sequence: &[usize],
    seed: u64,
) -> Vec<Fault> {
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, 0xfa17));
    let kinds = file.kinds();
    let mut field = None;
    let mut out = Vec::new();
    for _ in 0..file.campaign.faults_per_episode {
        let kind = match mix {
            FaultMix::Only(k) => k,
            FaultMix::Mixed => kinds[rng.random_range(0..kinds.len())],
        };
        let start = draw(&mut rng, file.campaign.start);
        let fault = |effect, duration| Fault {
            label: kind.name().to_owned(),
            effect,
            start,
            duration,
            near: None,
        };
        let f = match kind {
            FaultKind::LaserDropout => {
                let s = file.laser_dropout.as_ref().expect("kind has a section");
                let max_range = rng.random::<f64>() < s.max_range_share;
                fault(
                    FaultEffect::LaserDropout { max_range },
                    draw(&mut rng, s.duration),
                )
            }
            FaultKind::DeadBeams => {
                let s = file.dead_beams.as_ref().expect("kind has a section");
                let fraction = draw(&mut rng, s.fraction);
                fault(
                    FaultEffect::DeadBeams { fraction },
                    draw(&mut rng, s.duration),
                )
            }
            FaultKind::SpuriousReturns => {
                let s = file.spurious_returns.as_ref().expect("kind has a section");
                let effect = FaultEffect::SpuriousReturns {
                    fraction: draw(&mut rng, s.fraction),
                    min: s.range[0],
                    max: s.range[1],
                };
                fault(effect, draw(&mut rng, s.duration))
            }
            FaultKind::WheelSlip => {
                let s = file.wheel_slip.as_ref().expect("kind has a section");
                let effect = FaultEffect::WheelSlip {
                    left: rng.random(),
                    traction: draw(&mut rng, s.traction),
                };
                fault(effect, draw(&mut rng, s.duration))
            }
            FaultKind::WheelStuck => {
                let s = file.wheel_stuck.as_ref().expect("kind has a section");
                let effect = FaultEffect::WheelStuck { left: rng.random() };
                fault(effect, draw(&mut rng, s.duration))
            }
            FaultKind::OdometryBias => {
                let s = file.odometry_bias.as_ref().expect("kind has a section");
                let sign = if rng.random() { 1.0 } else { -1.0 };
                let effect = FaultEffect::OdometryBias {
                    scale: sign * draw(&mut rng, s.scale),
                };
                fault(effect, draw(&mut rng, s.duration))
            }
            FaultKind::Kidnap => {
                let s = file.kidnap.as_ref().expect("kind has a section");
                let effect = FaultEffect::Kidnap {
                    distance: draw(&mut rng, s.distance),
                };
                fault(effect, 0.0)
            }
            FaultKind::CpuStarvation => {
                let s = file.cpu_starvation.as_ref().expect("kind has a section");
                fault(FaultEffect::CommandsLost, draw(&mut rng, s.duration))
            }
            FaultKind::Door | FaultKind::Crowd => {
                let field = field.get_or_insert_with(|| {
                    DistanceField::from_grid(&scenario.grid, Obstacles::OccupiedOrUnknown)
                });
                let task = rng.random_range(0..sequence.len() - 1);
                let Some(path) = task_path(scenario, sequence[task], sequence[task + 1]) else {
                    continue;
                };
                let placed = if kind == FaultKind::Door {
                    let s = file.door.as_ref().expect("kind has a section");
                    door(scenario, field, &path)
                        .map(|(at, discs)| (at, discs, s.approach, draw(&mut rng, s.duration)))
                } else {
                    let s = file.crowd.as_ref().expect("kind has a section");
                    let n = draw(&mut rng, s.people).round() as usize;
                    crowd(scenario, field, &path, n, &mut rng)
                        .map(|(at, discs)| (at, discs, s.approach, draw(&mut rng, s.duration)))
                };
                let Some((at, discs, approach, duration)) = placed else {
                    continue;
                };
                let mut f = fault(FaultEffect::Obstacle { discs }, duration);
                f.near = Some((at, approach));
                f
            }
        };
        out.push(f);
    }
    out
}

/// The planned path of the task from goal `a` to goal `b`, as points every 0.1 m.
fn task_path(scenario: &Scenario, a: usize, b: usize) -> Option<Vec<(Vec2, Vec2)>> {
    let from = scenario.goals[a].position();
    let policy = scenario.world.policy(scenario.goals[b].position()).ok()?;
    let path = policy.path_from(from).ok()?;
    let length = path.length();
    if length < 2.0 * END_MARGIN + 0.2 {
        return None;
    }
    let mut s = END_MARGIN;
    let mut out = Vec::new();
    while s <= length - END_MARGIN {
        let p = path.point_at(s)?;
        out.push((p, Vec2::from_angle(path.heading_at(s))));
        s += 0.1;
    }
    Some(out)
}

/// Clearance (m) of the map at `p`.
fn clearance(scenario: &Scenario, field: &DistanceField, p: Vec2) -> f64 {
    scenario.grid.to_cell(p).map_or(0.0, |c| field.metres(c))
}

/// A closed door across the narrowest point of `path`: discs from wall to wall.
fn door(
    scenario: &Scenario,
    field: &DistanceField,
    path: &[(Vec2, Vec2)],
) -> Option<(Vec2, Vec<(Vec2, f64)>)> {
    let (p, dir) = *path.iter().min_by(|a, b| {
        clearance(scenario, field, a.0).total_cmp(&clearance(scenario, field, b.0))
    })?;
    let across = Vec2::new(-dir.y, dir.x);
    // 1.5 × the clearance: the path need not run through the middle of the doorway.
    let half = 1.5 * clearance(scenario, field, p) + DOOR_DISC;
    let n = (2.0 * half / DOOR_DISC).ceil() as usize + 1;
    let discs = (0..n)
        .map(|i| {
            (
                p + across * (-half + 2.0 * half * i as f64 / (n - 1) as f64),
                DOOR_DISC,
            )
        })
        .collect();
    Some((p, discs))
}

/// `n` people standing around a random point of `path`, within the corridor.
fn crowd(
    scenario: &Scenario,
    field: &DistanceField,
    path: &[(Vec2, Vec2)],
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Option<(Vec2, Vec<(Vec2, f64)>)> {
    let (p, dir) = path[rng.random_range(0..path.len())];
    let across = Vec2::new(-dir.y, dir.x);
    let half = (clearance(scenario, field, p) - PERSON).max(0.0);
    let discs = (0..n)
        .map(|_| {
            let a = rng.random_range(-half..=half);
            let l = rng.random_range(-1.0..=1.0);
            (p + across * a + dir * l, PERSON)
        })
        .collect();
    Some((p, discs))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[campaign]
faults_per_episode = 2
start = [5.0, 100.0]

[laser_dropout]
duration = [0.5, 2.0]
max_range_share = 0.5

[kidnap]
distance = [2.0, 5.0]
"#;

    fn parse(text: &str) -> Result<FaultsFile, FaultsError> {
        FaultsFile::from_toml_str(text, Path::new("FAULTS.toml"))
    }

    #[test]
    fn a_good_file_parses_with_its_kinds() {
        let f = parse(GOOD).unwrap();
        assert_eq!(f.kinds(), [FaultKind::LaserDropout, FaultKind::Kidnap]);
        assert_eq!(f.mixes().len(), 3);
        assert_eq!(f.mix("kidnap").unwrap(), FaultMix::Only(FaultKind::Kidnap));
        assert!(
            f.mix("door")
                .unwrap_err()
                .to_string()
                .contains("laser_dropout")
        );
    }

    #[test]
    fn bad_files_name_the_file_and_the_field() {
        let cases = [
            (GOOD.replace("[kidnap]", "[kidnapping]"), "kidnapping"),
            (
                GOOD.replace("[0.5, 2.0]", "[-0.5, 2.0]"),
                "laser_dropout.duration",
            ),
            (
                GOOD.replace("[0.5, 2.0]", "[2.0, 0.5]"),
                "laser_dropout.duration",
            ),
            (
                GOOD.replace("[0.5, 2.0]", "[0.5, nan]"),
                "laser_dropout.duration",
            ),
            (
                GOOD.replace("0.5\n\n[kidnap]", "1.5\n\n[kidnap]"),
                "max_range_share",
            ),
            (
                GOOD.replace("= 2\n", "= 0\n"),
                "campaign.faults_per_episode",
            ),
            (GOOD.replace("distance", "distanse"), "distanse"),
        ];
        for (text, field) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(
                e.contains("FAULTS.toml") && e.contains(field),
                "{field}: {e}"
            );
        }
    }

    #[test]
    fn schedules_come_from_the_seed_and_doors_close_narrow_passages() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/worlds/faults.toml");
        let file = FaultsFile::load(&path).unwrap();
        let scenario = Scenario::generated(
            1,
            appeal_sim::SimConfig::default(),
            appeal_agent::AgentConfig::default(),
        )
        .unwrap();
        let seq = [0, 5, 9, 3];
        let a = schedule(&file, FaultMix::Mixed, &scenario, &seq, 7);
        assert_eq!(a, schedule(&file, FaultMix::Mixed, &scenario, &seq, 7));
        assert_ne!(a, schedule(&file, FaultMix::Mixed, &scenario, &seq, 8));
        assert_eq!(a.len(), file.campaign.faults_per_episode);
        let doors = schedule(&file, FaultMix::Only(FaultKind::Door), &scenario, &seq, 7);
        assert!(!doors.is_empty());
        let field = DistanceField::from_grid(&scenario.grid, Obstacles::OccupiedOrUnknown);
        for d in &doors {
            let (at, approach) = d.near.unwrap();
            assert_eq!(approach, 3.0);
            // A door: the passage there is at most 2 m wide.
            assert!(clearance(&scenario, &field, at) < 1.0);
            let FaultEffect::Obstacle { discs } = &d.effect else {
                panic!("{d:?}")
            };
            assert!(discs.len() >= 3 && d.duration == 30.0);
        }
        for (kind, f) in FaultKind::ALL
            .iter()
            .zip(FaultKind::ALL.map(|k| schedule(&file, FaultMix::Only(k), &scenario, &seq, 7)))
        {
            assert!(f.iter().all(|x| x.label == kind.name()), "{kind:?}");
        }
    }

    #[test]
    fn the_bundled_file_is_valid() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/worlds/faults.toml");
        let f = FaultsFile::load(&path).unwrap();
        assert_eq!(f.kinds().len(), FaultKind::ALL.len());
    }
}
