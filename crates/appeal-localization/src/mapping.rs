//! Occupancy grid mapping with known poses (*Probabilistic Robotics*, ch. 9; Thrun 1998, the
//! paper's \[26\]).
//!
//! Each cell keeps the log odds `l = ln(p / (1 − p))` of being occupied; a scan adds the inverse
//! sensor model's log odds to the cells it observes (Table 9.1, with the prior `l0 = 0`): every cell
//! a beam passes through gets `l_free`, the cell where it ends gets `l_occ`, and nothing beyond the
//! end is touched. A beam longer than `max_range` clears cells up to `max_range` and marks
//! nothing; a beam without an echo (at or past the sensor's range) is skipped unless
//! `clear_no_echo` is set — glass and black surfaces return no echo, and clearing through them
//! invents free space outside the building. Log odds are clamped to
//! `[l_min, l_max]` so that a cell can change its mind after a door opens (Yguel et al. 2007,
//! OctoMap). The result is thresholded like map_saver: occupied above `occupied_thresh`, free
//! below `free_thresh`, unknown in between and where no beam ever came.

use crate::error::ParamsError;
use crate::raytrace::traverse;
use appeal_core::{LaserScan, Pose2, Vec2};
use appeal_map::{FREE, GridGeometry, OCCUPIED, OccupancyGrid, UNKNOWN};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The inverse sensor model and map layout of [`build_map`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MappingConfig {
    /// Metres per cell. Default 0.05.
    pub resolution: f64,
    /// Use beams up to this range, m; longer ones only clear cells up to it. Default 20: at 20 m a
    /// 0.25° heading error of the poses already smears a wall over two cells.
    pub max_range: f64,
    /// Log odds added where a beam ends. Default 0.85 (p = 0.7).
    pub l_occ: f32,
    /// Log odds added where a beam passes (negative). Default −0.4 (p = 0.4).
    pub l_free: f32,
    /// Clamping bounds of the log odds. Defaults −2.0 and 3.5 (p = 0.12 and 0.97, OctoMap's).
    pub l_min: f32,
    pub l_max: f32,
    /// A cell is occupied when p > this. Default 0.65 (map_saver's).
    pub occupied_thresh: f64,
    /// A cell is free when p < this. Default 0.196 (map_saver's).
    pub free_thresh: f64,
    /// Unknown border around everything observed, m. Default 1.0.
    pub margin: f64,
    /// Let beams without an echo clear cells up to `max_range`. Default false.
    pub clear_no_echo: bool,
}

impl Default for MappingConfig {
    fn default() -> Self {
        MappingConfig {
            resolution: 0.05,
            max_range: 20.0,
            l_occ: 0.85,
            l_free: -0.4,
            l_min: -2.0,
            l_max: 3.5,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            margin: 1.0,
            clear_no_echo: false,
        }
    }
}

impl MappingConfig {
    pub fn validate(&self) -> Result<(), ParamsError> {
        let pos = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ParamsError::new(
                    field,
                    v,
                    "must be a positive, finite number",
                ))
            }
        };
        pos("resolution", self.resolution)?;
        pos("max_range", self.max_range)?;
        if !(self.l_occ.is_finite() && self.l_occ > 0.0) {
            return Err(ParamsError::new(
                "l_occ",
                self.l_occ,
                "must be positive (a hit is evidence of occupancy)",
            ));
        }
        if !(self.l_free.is_finite() && self.l_free < 0.0) {
            return Err(ParamsError::new(
                "l_free",
                self.l_free,
                "must be negative (a pass-through is evidence of free space)",
            ));
        }
        if !(self.l_min.is_finite() && self.l_min < 0.0) {
            return Err(ParamsError::new(
                "l_min",
                self.l_min,
                "must be negative and finite",
            ));
        }
        if !(self.l_max.is_finite() && self.l_max > 0.0) {
            return Err(ParamsError::new(
                "l_max",
                self.l_max,
                "must be positive and finite",
            ));
        }
        if !(self.free_thresh > 0.0 && self.free_thresh <= 0.5) {
            return Err(ParamsError::new(
                "free_thresh",
                self.free_thresh,
                "must lie in (0, 0.5]",
            ));
        }
        if !(self.occupied_thresh >= 0.5 && self.occupied_thresh < 1.0) {
            return Err(ParamsError::new(
                "occupied_thresh",
                self.occupied_thresh,
                "must lie in [0.5, 1)",
            ));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(ParamsError::new(
                "margin",
                self.margin,
                "must be zero or positive",
            ));
        }
        Ok(())
    }
}

/// Why a map could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum MappingError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error("no scan with a finite pose to build a map from")]
    NoScans,
    #[error(
        "the map would be {width}x{height} cells, more than {limit}; raise the resolution (metres per \
         cell) or lower max_range"
    )]
    TooLarge {
        width: usize,
        height: usize,
        limit: usize,
    },
}

/// The most cells [`build_map`] makes: 200 M (a 700 m × 700 m building at 5 cm).
pub const MAX_MAP_CELLS: usize = 200_000_000;

/// A log-odds occupancy grid.
#[derive(Clone, Debug, PartialEq)]
pub struct LogOddsGrid {
    geometry: GridGeometry,
    l: Vec<f32>,
    params: MappingConfig,
}

impl LogOddsGrid {
    /// A grid of unknown cells (l = 0). `params` must be valid.
    pub fn new(geometry: GridGeometry, params: MappingConfig) -> Self {
        LogOddsGrid {
            l: vec![0.0; geometry.len()],
            geometry,
            params,
        }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// The log odds, row-major, row 0 at the bottom.
    pub fn log_odds(&self) -> &[f32] {
        &self.l
    }

    /// Adds one scan taken from `laser` (the laser's pose in the map frame).
    pub fn integrate(&mut self, laser: Pose2, scan: &LaserScan) {
        if !laser.is_finite() {
            return;
        }
        let p = &self.params;
        let inv = 1.0 / self.geometry.resolution;
        let o = self.geometry.world_to_grid(laser.position()) * inv;
        let heading = laser.theta - self.geometry.origin.theta;
        let (w, h) = (self.geometry.width as i64, self.geometry.height as i64);
        let (l_occ, l_free, l_min, l_max) = (p.l_occ, p.l_free, p.l_min, p.l_max);
        for (i, &r) in scan.ranges.iter().enumerate() {
            if r.is_nan() || r <= 0.0 {
                continue;
            }
            if r >= scan.range_max && !p.clear_no_echo {
                continue;
            }
            let hit = r < scan.range_max && r <= p.max_range;
            let len = if hit {
                r
            } else {
                p.max_range.min(scan.range_max.max(0.0))
            };
            let a = heading + scan.angle(i);
            if !a.is_finite() {
                continue;
            }
            let end = Vec2::new(o.x + a.cos() * len * inv, o.y + a.sin() * len * inv);
            let l = &mut self.l;
            traverse(o.x, o.y, end.x, end.y, |x, y, last| {
                if x < 0 || y < 0 || x >= w || y >= h {
                    // Off the grid: nothing to record (build_map sizes the grid to cover every
                    // beam; a caller's own grid may be smaller).
                    return true;
                }
                let c = &mut l[(y * w + x) as usize];
                let add = if last && hit { l_occ } else { l_free };
                *c = (*c + add).clamp(l_min, l_max);
                true
            });
        }
    }

    /// Thresholds the log odds into a trinary map_server-style grid.
    pub fn to_grid(&self) -> OccupancyGrid {
        let p = &self.params;
        let occ = logit(p.occupied_thresh) as f32;
        let free = logit(p.free_thresh) as f32;
        let data = self
            .l
            .iter()
            .map(|&l| {
                if l > occ {
                    OCCUPIED
                } else if l < free {
                    FREE
                } else {
                    UNKNOWN
                }
            })
            .collect();
        OccupancyGrid::from_ros(self.geometry, data).expect("the data matches the geometry")
    }
}

/// ln(p / (1 − p)).
pub fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// Builds an occupancy grid from scans with known laser poses (for a CARMEN log:
/// [`crate::RobotLaser::laser_pose`] and [`crate::RobotLaser::scan`]). The grid is axis-aligned
/// and covers every pose and every beam end point within `max_range`, plus `margin`. The iterator
/// is walked twice (bounds, then integration).
pub fn build_map<'a, I>(scans: I, params: &MappingConfig) -> Result<OccupancyGrid, MappingError>
where
    I: IntoIterator<Item = (Pose2, &'a LaserScan)> + Clone,
{
    params.validate()?;
    let (mut lo, mut hi) = (
        Vec2::new(f64::INFINITY, f64::INFINITY),
        Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    let mut grow = |p: Vec2| {
        lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
    };
    let mut any = false;
    for (pose, scan) in scans.clone() {
        if !pose.is_finite() {
            continue;
        }
        any = true;
        grow(pose.position());
        for (i, &r) in scan.ranges.iter().enumerate() {
            let a = scan.angle(i);
            if r.is_nan() || r <= 0.0 || !a.is_finite() {
                continue;
            }
            let len = r.min(params.max_range).min(scan.range_max.max(0.0));
            grow(pose.transform_point(Vec2::from_angle(a) * len));
        }
    }
    if !any {
        return Err(MappingError::NoScans);
    }
    let res = params.resolution;
    let m = params.margin + res;
    let (lo, hi) = (Vec2::new(lo.x - m, lo.y - m), Vec2::new(hi.x + m, hi.y + m));
    let (wf, hf) = (((hi.x - lo.x) / res).ceil(), ((hi.y - lo.y) / res).ceil());
    let limit = MAX_MAP_CELLS;
    // NaN sizes (cannot happen with finite poses) count as too large too.
    if wf * hf > limit as f64 || (wf * hf).is_nan() {
        return Err(MappingError::TooLarge {
            width: wf.min(1e12) as usize,
            height: hf.min(1e12) as usize,
            limit,
        });
    }
    // Snap the origin to whole cells so maps of the same log at the same resolution line up.
    let origin = Pose2::new((lo.x / res).floor() * res, (lo.y / res).floor() * res, 0.0);
    let geometry = GridGeometry {
        width: wf as usize + 1,
        height: hf as usize + 1,
        resolution: res,
        origin,
    };
    let mut grid = LogOddsGrid::new(geometry, params.clone());
    for (pose, scan) in scans {
        grid.integrate(pose, scan);
    }
    Ok(grid.to_grid())
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_map::{Cell, Occupancy};

    /// A scan of a wall `d` metres ahead, seen over ±30°.
    fn wall_scan(d: f64) -> LaserScan {
        let n = 61;
        let inc = 1f64.to_radians();
        let angle_min = -30f64.to_radians();
        let ranges = (0..n)
            .map(|i| d / (angle_min + i as f64 * inc).cos())
            .collect();
        LaserScan {
            angle_min,
            angle_increment: inc,
            range_max: 8.0,
            ranges,
        }
    }

    #[test]
    fn a_wall_ahead_is_occupied_the_way_to_it_free_and_behind_it_unknown() {
        let poses = [
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(0.3, 0.05, 0.0),
            Pose2::new(0.6, -0.05, 0.0),
        ];
        // Each pose sees the wall at x = 2 + its own x (a wall moving with the robot would be
        // inconsistent): use scans of the wall at x = 2.0 from each pose.
        let scans: Vec<(Pose2, LaserScan)> =
            poses.iter().map(|&p| (p, wall_scan(2.0 - p.x))).collect();
        let g = build_map(
            scans.iter().map(|(p, s)| (*p, s)),
            &MappingConfig::default(),
        )
        .unwrap();
        let at = |x: f64, y: f64| g.at_world(Vec2::new(x, y));
        assert_eq!(at(2.01, 0.0), Occupancy::Occupied);
        assert_eq!(at(1.0, 0.0), Occupancy::Free);
        assert_eq!(at(2.6, 0.0), Occupancy::Unknown);
        assert_eq!(at(-0.5, 0.0), Occupancy::Unknown);
        let c = g.to_cell(Vec2::new(2.01, 0.0)).unwrap();
        assert_eq!(g.get(Cell::new(c.x, c.y)), Occupancy::Occupied);
    }

    #[test]
    fn no_echo_clears_up_to_max_range_only_when_asked() {
        let mut scan = wall_scan(2.0);
        for r in &mut scan.ranges {
            *r = 8.0; // no echo
        }
        let params = MappingConfig {
            max_range: 3.0,
            clear_no_echo: true,
            ..MappingConfig::default()
        };
        let reps: Vec<(Pose2, LaserScan)> =
            (0..5).map(|_| (Pose2::IDENTITY, scan.clone())).collect();
        let g = build_map(reps.iter().map(|(p, s)| (*p, s)), &params).unwrap();
        assert_eq!(g.at_world(Vec2::new(2.5, 0.0)), Occupancy::Free);
        assert_eq!(g.at_world(Vec2::new(3.5, 0.0)), Occupancy::Unknown);
        assert_eq!(g.counts().occupied, 0);
        // By default no-echo beams say nothing.
        let params = MappingConfig {
            max_range: 3.0,
            ..MappingConfig::default()
        };
        let g = build_map(reps.iter().map(|(p, s)| (*p, s)), &params).unwrap();
        assert_eq!(g.counts().free, 0);
    }

    #[test]
    fn bad_params_and_empty_input_are_errors() {
        let p = MappingConfig {
            l_free: 0.4,
            ..MappingConfig::default()
        };
        assert!(matches!(
            build_map(std::iter::empty(), &p),
            Err(MappingError::Params(_))
        ));
        assert_eq!(
            build_map(std::iter::empty(), &MappingConfig::default()),
            Err(MappingError::NoScans)
        );
    }
}
