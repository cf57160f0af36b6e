//! The live layer of the world model: what the laser shows that the static map does not.
//!
//! APPEAL's execution layer keeps "the continuously updated environment map" (Section 3). The
//! static map stays as it is — walls do not vanish because the robot is a few centimetres off —
//! and beside it [`MapUpdate`] keeps log odds for the cells the map has *free*, updated from each
//! scan at the estimated pose with the inverse sensor model of [`crate::mapping`]. A free cell
//! whose occupancy probability rises above `occupied_thresh` is reported once as newly occupied
//! (a box left in the corridor: the MDP planner should replan around it); a reported cell whose
//! probability falls below `free_thresh` — beams now pass through it — is reported once as
//! cleared (the box was taken away, the person walked on). The gap between the two thresholds is
//! hysteresis, so a cell at the edge of a beam does not flicker.
//!
//! Cost: only cells within `max_range` of the robot are touched (one traversal per beam), the
//! buffers are reused, and cells the map has occupied or unknown, or that lie within
//! `static_margin` of a mapped obstacle or unknown space (where localization error alone puts beam end points), are
//! skipped. A 181-beam scan at 4 m on a 5 cm grid touches at most ~15 000 cells: tens of
//! microseconds, far below the control period.

use crate::error::{LocalizationError, ParamsError};
use crate::mapping::logit;
use crate::raytrace::traverse;
use appeal_core::{LaserScan, Pose2, Vec2};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{Cell, GridGeometry, Occupancy, OccupancyGrid};
use serde::{Deserialize, Serialize};

/// How the live layer weighs the laser.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapUpdateConfig {
    /// Use beams up to this range, m; longer ones clear cells up to it. Default 4: near the robot,
    /// where the obstacles that matter for the next ApproachPoint are, and where a 1° heading
    /// error is still under a cell.
    pub max_range: f64,
    /// Log odds added where a beam ends. Default 0.85 (p = 0.7).
    pub l_occ: f32,
    /// Log odds added where a beam passes. Default −0.4 (p = 0.4).
    pub l_free: f32,
    /// Clamping bounds. Defaults −2.0 and 2.0: a cell forgets a long-standing obstacle after about
    /// ten beams through it.
    pub l_min: f32,
    pub l_max: f32,
    /// Report a cell as occupied when p rises above this. Default 0.8 (two hits).
    pub occupied_thresh: f64,
    /// Report a reported cell as cleared when p falls below this. Default 0.3.
    pub free_thresh: f64,
    /// Ignore cells this close to an obstacle of the static map, m. Default 0.15.
    pub static_margin: f64,
    /// A beam that ends within `static_margin + range · tan(angular_margin)` of an obstacle of the
    /// static map hit that obstacle, seen from a slightly wrong heading, deg. Default 0. On a big
    /// real map, where the estimate's heading error is larger, walls seen at range from the
    /// estimate show up as new obstacle cells beside them, each one an MDP replan; a margin saves
    /// those replans, but a box standing near a wall or in a doorway then goes unseen and more
    /// tasks fail. Reliability first; raise it for large real maps.
    pub angular_margin_deg: f64,
}

impl Default for MapUpdateConfig {
    fn default() -> Self {
        MapUpdateConfig {
            max_range: 4.0,
            l_occ: 0.85,
            l_free: -0.4,
            l_min: -2.0,
            l_max: 2.0,
            occupied_thresh: 0.8,
            free_thresh: 0.3,
            static_margin: 0.15,
            angular_margin_deg: 0.0,
        }
    }
}

impl MapUpdateConfig {
    pub fn validate(&self) -> Result<(), ParamsError> {
        if !(self.max_range.is_finite() && self.max_range > 0.0) {
            return Err(ParamsError::new(
                "max_range",
                self.max_range,
                "must be a positive, finite number",
            ));
        }
        if !(self.l_occ.is_finite() && self.l_occ > 0.0) {
            return Err(ParamsError::new("l_occ", self.l_occ, "must be positive"));
        }
        if !(self.l_free.is_finite() && self.l_free < 0.0) {
            return Err(ParamsError::new("l_free", self.l_free, "must be negative"));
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
        if !(self.occupied_thresh > 0.5 && self.occupied_thresh < 1.0) {
            return Err(ParamsError::new(
                "occupied_thresh",
                self.occupied_thresh,
                "must lie in (0.5, 1)",
            ));
        }
        if !(self.free_thresh > 0.0 && self.free_thresh < 0.5) {
            return Err(ParamsError::new(
                "free_thresh",
                self.free_thresh,
                "must lie in (0, 0.5)",
            ));
        }
        if logit(self.occupied_thresh) as f32 >= self.l_max {
            return Err(ParamsError::new(
                "occupied_thresh",
                self.occupied_thresh,
                "is at or above the clamp l_max: no cell could ever be reported",
            ));
        }
        if logit(self.free_thresh) as f32 <= self.l_min {
            return Err(ParamsError::new(
                "free_thresh",
                self.free_thresh,
                "is at or below the clamp l_min: no cell could ever be cleared",
            ));
        }
        if !(self.static_margin.is_finite() && self.static_margin >= 0.0) {
            return Err(ParamsError::new(
                "static_margin",
                self.static_margin,
                "must be zero or positive",
            ));
        }
        if !(self.angular_margin_deg.is_finite() && (0.0..45.0).contains(&self.angular_margin_deg))
        {
            return Err(ParamsError::new(
                "angular_margin_deg",
                self.angular_margin_deg,
                "must lie in [0, 45)",
            ));
        }
        Ok(())
    }
}

/// What one scan changed.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Changes {
    /// Cells free in the static map that are now seen occupied (reported once each).
    pub newly_occupied: Vec<Cell>,
    /// Previously reported cells that are free again.
    pub cleared: Vec<Cell>,
}

impl Changes {
    pub fn is_empty(&self) -> bool {
        self.newly_occupied.is_empty() && self.cleared.is_empty()
    }
}

/// Log odds beside a static map, and the map with the unexpected obstacles drawn in.
#[derive(Clone, Debug)]
pub struct MapUpdate {
    params: MapUpdateConfig,
    geometry: GridGeometry,
    /// Whether a cell may change at all: free in the static map and clear of its obstacles.
    live: Vec<bool>,
    /// Distance of every cell to the static map's obstacles (occupied or unknown), cells.
    wall: Vec<f32>,
    l: Vec<f32>,
    reported: Vec<bool>,
    /// The static map with the reported cells occupied.
    grid: OccupancyGrid,
    /// Scratch: cells touched by the current scan, and the scan number that last touched each.
    touched: Vec<u32>,
    stamp: Vec<u32>,
    scans: u32,
    occ_l: f32,
    free_l: f32,
}

impl MapUpdate {
    /// A live layer over `static_grid` with nothing unexpected in it yet.
    pub fn new(
        static_grid: &OccupancyGrid,
        params: MapUpdateConfig,
    ) -> Result<Self, LocalizationError> {
        params.validate()?;
        // Unknown cells count as mapped obstacles: on a real map a wall is often the edge of the
        // unknown (Willow Garage has 1 % occupied and 49 % unknown cells), and a beam that ends at
        // it is no news. Measured from occupied cells only, every such wall was reported as a new
        // obstacle and the MDP policy replanned at nearly every scan.
        let field = DistanceField::from_grid(static_grid, Obstacles::OccupiedOrUnknown);
        let margin_cells = (params.static_margin / static_grid.resolution()) as f32;
        let live = static_grid
            .occupancy()
            .zip(field.as_slice())
            .map(|(o, &d)| o == Occupancy::Free && d > margin_cells)
            .collect();
        let n = static_grid.geometry().len();
        Ok(MapUpdate {
            occ_l: logit(params.occupied_thresh) as f32,
            free_l: logit(params.free_thresh) as f32,
            params,
            geometry: *static_grid.geometry(),
            live,
            wall: field.as_slice().to_vec(),
            l: vec![0.0; n],
            reported: vec![false; n],
            grid: static_grid.clone(),
            touched: Vec::new(),
            stamp: vec![0; n],
            scans: 0,
        })
    }

    pub fn params(&self) -> &MapUpdateConfig {
        &self.params
    }

    /// The static map with every currently reported obstacle cell occupied: what to plan on.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// The cells currently reported occupied, in row-major order.
    pub fn unexpected(&self) -> impl Iterator<Item = Cell> + '_ {
        self.reported
            .iter()
            .enumerate()
            .filter(|&(_, &r)| r)
            .map(|(i, _)| self.geometry.cell(i))
    }

    /// The log odds of a cell (0 where nothing was seen or the cell is not live).
    pub fn log_odds(&self, c: Cell) -> f32 {
        self.l[self.geometry.index(c)]
    }

    /// Integrates a scan taken at `pose` (the estimated robot pose; the laser at its centre) and
    /// reports the cells that changed state.
    pub fn integrate(&mut self, pose: Pose2, scan: &LaserScan) -> Changes {
        let mut changes = Changes::default();
        if !pose.is_finite() {
            return changes;
        }
        self.scans = self.scans.wrapping_add(1).max(1);
        let scan_id = self.scans;
        self.touched.clear();
        let p = &self.params;
        let inv = 1.0 / self.geometry.resolution;
        let o = self.geometry.world_to_grid(pose.position()) * inv;
        let heading = pose.theta - self.geometry.origin.theta;
        let (w, h) = (self.geometry.width as i64, self.geometry.height as i64);
        let (l_occ, l_free, l_min, l_max) = (p.l_occ, p.l_free, p.l_min, p.l_max);
        let max_range = p.max_range;
        let margin = (p.static_margin * inv) as f32;
        let slope = p.angular_margin_deg.to_radians().tan() as f32;
        let (l, live, wall, stamp, touched) = (
            &mut self.l,
            &self.live,
            &self.wall,
            &mut self.stamp,
            &mut self.touched,
        );
        for (i, &r) in scan.ranges.iter().enumerate() {
            if r.is_nan() || r <= 0.0 {
                continue;
            }
            let hit = r < scan.range_max && r <= max_range;
            let len = if hit {
                r
            } else {
                max_range.min(scan.range_max.max(0.0))
            };
            let a = heading + scan.angle(i);
            if !a.is_finite() {
                continue;
            }
            let (ex, ey) = (o.x + a.cos() * len * inv, o.y + a.sin() * len * inv);
            // An end point this close to a mapped obstacle is that obstacle (cells).
            let explained = margin + slope * (len * inv) as f32;
            traverse(o.x, o.y, ex, ey, |x, y, last| {
                if x < 0 || y < 0 || x >= w || y >= h {
                    return false;
                }
                let k = (y * w + x) as usize;
                if live[k] {
                    if last && hit && wall[k] <= explained {
                        return true;
                    }
                    let add = if last && hit { l_occ } else { l_free };
                    l[k] = (l[k] + add).clamp(l_min, l_max);
                    if stamp[k] != scan_id {
                        stamp[k] = scan_id;
                        touched.push(k as u32);
                    }
                }
                true
            });
        }
        for &k in &self.touched {
            let k = k as usize;
            if !self.reported[k] && self.l[k] > self.occ_l {
                self.reported[k] = true;
                let c = self.geometry.cell(k);
                self.grid.set(c, Occupancy::Occupied);
                changes.newly_occupied.push(c);
            } else if self.reported[k] && self.l[k] < self.free_l {
                self.reported[k] = false;
                let c = self.geometry.cell(k);
                self.grid.set(c, Occupancy::Free);
                changes.cleared.push(c);
            }
        }
        changes.newly_occupied.sort_unstable();
        changes.cleared.sort_unstable();
        changes
    }

    /// Clears every cell whose centre lies within `radius` of `centre` (map frame): where the
    /// robot stands nothing is, whatever the laser said before — as ROS costmaps clear the
    /// robot's footprint. (A person who stood there, a beam that ended there from a slightly
    /// wrong pose: left in, the robot's own cell is an obstacle and the planner has no path from
    /// it.) Appends the reported cells that cleared to `changes`.
    pub fn clear_footprint(&mut self, centre: Vec2, radius: f64, changes: &mut Changes) {
        if !(centre.is_finite() && radius.is_finite() && radius >= 0.0) {
            return;
        }
        let g = &self.geometry;
        let res = g.resolution;
        let r = (radius / res).ceil() as i64 + 1;
        let Some(c) = g.to_cell(centre) else {
            return;
        };
        let before = changes.cleared.len();
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (c.x as i64 + dx, c.y as i64 + dy);
                if !g.contains(x, y) {
                    continue;
                }
                let cell = Cell::new(x as usize, y as usize);
                if g.to_world(cell).distance(centre) > radius {
                    continue;
                }
                let k = g.index(cell);
                if !self.live[k] {
                    continue;
                }
                self.l[k] = self.l[k].min(0.0);
                if self.reported[k] {
                    self.reported[k] = false;
                    self.grid.set(cell, Occupancy::Free);
                    changes.cleared.push(cell);
                }
            }
        }
        if changes.cleared.len() > before {
            changes.cleared.sort_unstable();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridor() -> OccupancyGrid {
        // 10 m × 2 m at 0.05 m, walls along both long sides.
        let mut g = OccupancyGrid::filled(200, 40, 0.05, Pose2::IDENTITY, Occupancy::Free);
        for x in 0..200 {
            g.set(Cell::new(x, 0), Occupancy::Occupied);
            g.set(Cell::new(x, 39), Occupancy::Occupied);
        }
        g
    }

    fn scan_ahead(range: f64) -> LaserScan {
        LaserScan {
            angle_min: -0.05,
            angle_increment: 0.01,
            range_max: 8.0,
            ranges: vec![range; 11],
        }
    }

    #[test]
    fn what_was_seen_where_the_robot_stands_is_cleared() {
        let g = corridor();
        let mut mu = MapUpdate::new(&g, MapUpdateConfig::default()).unwrap();
        let pose = Pose2::new(1.0, 1.0, 0.0);
        let mut seen = mu.integrate(pose, &scan_ahead(2.0)).newly_occupied;
        seen.extend(mu.integrate(pose, &scan_ahead(2.0)).newly_occupied);
        assert!(!seen.is_empty());
        // The robot now stands where the box was seen (it was a person, and walked on).
        let mut ch = Changes::default();
        mu.clear_footprint(Vec2::new(3.0, 1.0), 0.25, &mut ch);
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(ch.cleared, seen);
        assert_eq!(mu.unexpected().count(), 0);
        assert!(seen.iter().all(|c| mu.grid().get(*c) == Occupancy::Free));
        // Nothing to clear elsewhere, and the static walls stay.
        let mut ch = Changes::default();
        mu.clear_footprint(Vec2::new(5.0, 0.1), 0.25, &mut ch);
        assert!(ch.cleared.is_empty());
        assert_eq!(mu.grid().get(Cell::new(100, 0)), Occupancy::Occupied);
        // One scan does not bring it straight back: its evidence went with it.
        assert!(mu.integrate(pose, &scan_ahead(2.0)).newly_occupied.len() < seen.len());
    }

    #[test]
    fn a_box_appears_then_goes_away() {
        let g = corridor();
        let mut mu = MapUpdate::new(&g, MapUpdateConfig::default()).unwrap();
        let pose = Pose2::new(1.0, 1.0, 0.0);
        // A box 2 m ahead. Beams 2 cm apart end two or three to a 5 cm cell, so one scan already
        // gives those cells two hits (p > 0.8); the cell hit by one beam needs the second scan.
        let mut ch = mu.integrate(pose, &scan_ahead(2.0));
        let after_one = ch.newly_occupied.len();
        ch.newly_occupied
            .extend(mu.integrate(pose, &scan_ahead(2.0)).newly_occupied);
        assert!(
            after_one > 0 && ch.newly_occupied.len() > after_one && ch.cleared.is_empty(),
            "{ch:?}"
        );
        for c in &ch.newly_occupied {
            let p = g.to_world(*c);
            assert!(
                (p.x - 3.0).abs() < 0.06 && (p.y - 1.0).abs() < 0.13,
                "{p:?}"
            ); // beams span ±0.1 m at 2 m
            assert_eq!(mu.grid().get(*c), Occupancy::Occupied);
        }
        // Reported once only.
        assert!(
            mu.integrate(pose, &scan_ahead(2.0))
                .newly_occupied
                .is_empty()
        );
        // The box is taken away: beams reach 3.5 m now and pass through its cells.
        let mut cleared = Vec::new();
        for _ in 0..20 {
            cleared.extend(mu.integrate(pose, &scan_ahead(3.5)).cleared);
        }
        let mut first = ch.newly_occupied.clone();
        first.sort_unstable();
        cleared.sort_unstable();
        cleared.dedup();
        assert!(
            first.iter().all(|c| cleared.contains(c)),
            "{first:?} vs {cleared:?}"
        );
        assert_eq!(
            mu.unexpected().count(),
            mu.unexpected().filter(|c| g.to_world(*c).x > 4.4).count()
        );
        for c in &first {
            assert_eq!(mu.grid().get(*c), Occupancy::Free);
        }
    }

    #[test]
    fn mapped_walls_never_change() {
        let g = corridor();
        let mut mu = MapUpdate::new(&g, MapUpdateConfig::default()).unwrap();
        // Look at the wall at y = 0 from y = 1 (range 0.975 to the wall's top edge) repeatedly.
        let scan = LaserScan {
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: 0.0,
            range_max: 8.0,
            ranges: vec![0.96; 5],
        };
        for _ in 0..5 {
            let ch = mu.integrate(Pose2::new(5.0, 1.0, 0.0), &scan);
            assert!(ch.newly_occupied.is_empty(), "{ch:?}");
        }
        assert_eq!(mu.grid(), &g);
    }

    #[test]
    fn thresholds_beyond_the_clamp_are_refused() {
        let p = MapUpdateConfig {
            occupied_thresh: 0.95,
            ..MapUpdateConfig::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "occupied_thresh");
    }
}
