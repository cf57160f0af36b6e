//! Clearance of the static map: how far a point is from the nearest map obstacle.
//!
//! The dynamic window asks this question a few hundred times per decision, so it is answered from
//! the exact Euclidean distance transform of the map, computed once per map
//! ([`appeal_map::distance::DistanceField`]). The field holds distances between cell centres; we
//! interpolate it bilinearly and subtract a fraction of a cell so the answer errs on the safe side
//! of the true distance to an occupied cell's square (its half-diagonal, 0.71 cells, plus a little
//! for the interpolation of a cone). Unknown cells and everything off the map count as obstacles:
//! a robot must not drive where the map knows nothing.

use appeal_core::{Pose2, Vec2};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{GridGeometry, OccupancyGrid};

/// Cells subtracted from the interpolated centre distance (see the module docs). The execution
/// layer's planner adds the same to the clearance it requires, so that every cell of a planned
/// path is one the dynamic window finds wide enough.
pub const CELL_MARGIN: f64 = 0.75;

/// The map's distance field, ready for fast clearance queries in the grid frame.
#[derive(Clone, Debug)]
pub struct ClearanceMap {
    geometry: GridGeometry,
    /// Distances in cells, row-major, with "no obstacle anywhere" replaced by a large finite value.
    cells: Vec<f32>,
    inv_res: f64,
    res: f64,
    margin: f64,
}

impl ClearanceMap {
    /// Computes the distance field of `grid` (occupied and unknown cells are obstacles).
    pub fn new(grid: &OccupancyGrid) -> Self {
        Self::from_field(&DistanceField::from_grid(
            grid,
            Obstacles::OccupiedOrUnknown,
        ))
    }

    /// Wraps an existing distance field (e.g. one shared with the simulator).
    pub fn from_field(field: &DistanceField) -> Self {
        let geometry = *field.geometry();
        let big = (geometry.width + geometry.height + 10) as f32;
        let cells = field.as_slice().iter().map(|&d| d.min(big)).collect();
        ClearanceMap {
            geometry,
            cells,
            inv_res: 1.0 / geometry.resolution,
            res: geometry.resolution,
            margin: CELL_MARGIN * geometry.resolution,
        }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// A map-frame pose expressed in the grid frame (metres along the grid's axes from the origin
    /// corner). Queries take grid-frame points so the map's origin yaw costs nothing per query.
    pub fn pose_to_grid(&self, pose: Pose2) -> Pose2 {
        pose.relative_to(self.geometry.origin)
    }

    /// A map-frame point in the grid frame.
    pub fn to_grid(&self, w: Vec2) -> Vec2 {
        self.geometry.world_to_grid(w)
    }

    /// Clearance (m) at a grid-frame point: a lower bound of the distance to the nearest map
    /// obstacle; 0 off the map.
    #[inline]
    pub fn at_grid(&self, g: Vec2) -> f64 {
        let u = g.x * self.inv_res - 0.5;
        let v = g.y * self.inv_res - 0.5;
        // Also rejects NaN: the comparisons fail. For u, v ≥ 0 truncation is floor, and it
        // compiles to one instruction where `f64::floor` is a libm call on baseline x86-64.
        if !(u >= 0.0 && v >= 0.0) {
            return 0.0;
        }
        let (i, j) = (u as usize, v as usize);
        let w = self.geometry.width;
        if i >= w.saturating_sub(1) || j >= self.geometry.height.saturating_sub(1) {
            return 0.0;
        }
        let (fu, fv) = (i as f64, j as f64);
        let (tu, tv) = (u - fu, v - fv);
        let k = j * w + i;
        let c = &self.cells;
        let d0 = c[k] as f64 + (c[k + 1] as f64 - c[k] as f64) * tu;
        let d1 = c[k + w] as f64 + (c[k + w + 1] as f64 - c[k + w] as f64) * tu;
        (d0 + (d1 - d0) * tv) * self.res - self.margin
    }

    /// Approximate distance (m) from a grid-frame point to the nearest map obstacle's surface,
    /// from the point's own cell alone (one lookup): the centre distance less half a cell, so
    /// within about 0.7 cells of the truth either way; 0 off the map. For classifying points
    /// (is this scan point a map wall?), not for keeping clear.
    #[inline]
    pub fn near_grid(&self, g: Vec2) -> f64 {
        let u = g.x * self.inv_res;
        let v = g.y * self.inv_res;
        if !(u >= 0.0 && v >= 0.0) {
            return 0.0;
        }
        let (i, j) = (u as usize, v as usize);
        if i >= self.geometry.width || j >= self.geometry.height {
            return 0.0;
        }
        (self.cells[j * self.geometry.width + i] as f64 - 0.5).max(0.0) * self.res
    }

    /// Clearance (m) at a map-frame point.
    pub fn at(&self, w: Vec2) -> f64 {
        self.at_grid(self.to_grid(w))
    }

    /// The arc length (m) along the segment from `a` to `b` (grid frame) at which the clearance
    /// first drops below `threshold`, found by sphere tracing; `None` when the whole segment keeps
    /// clear.
    pub fn segment_contact(&self, a: Vec2, b: Vec2, threshold: f64, min_step: f64) -> Option<f64> {
        let len = a.distance(b);
        let dir = if len > 0.0 {
            (b - a) * (1.0 / len)
        } else {
            Vec2::ZERO
        };
        let mut s = 0.0;
        loop {
            let c = self.at_grid(a + dir * s);
            if c < threshold {
                return Some(s);
            }
            if s >= len {
                return None;
            }
            s = (s + (c - threshold).max(min_step)).min(len);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_map::{Cell, Occupancy};

    /// A 10 m × 6 m room at 0.05 m with walls one cell thick all round.
    fn room() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(200, 120, 0.05, Pose2::IDENTITY, Occupancy::Free);
        for x in 0..200 {
            g.set(Cell::new(x, 0), Occupancy::Occupied);
            g.set(Cell::new(x, 119), Occupancy::Occupied);
        }
        for y in 0..120 {
            g.set(Cell::new(0, y), Occupancy::Occupied);
            g.set(Cell::new(199, y), Occupancy::Occupied);
        }
        g
    }

    #[test]
    fn clearance_is_a_close_lower_bound_of_the_wall_distance() {
        let m = ClearanceMap::new(&room());
        // The bottom wall's cells span y ∈ [0, 0.05); true distance from (5, y) is y − 0.05.
        for y in [0.3, 0.5, 1.0, 2.0, 2.95] {
            let c = m.at(Vec2::new(5.0, y));
            let truth = y - 0.05;
            assert!(c <= truth + 1e-9, "y = {y}: {c} > {truth}");
            assert!(c > truth - 0.06, "y = {y}: {c} far below {truth}");
        }
    }

    #[test]
    fn off_map_and_nan_are_obstacles() {
        let m = ClearanceMap::new(&room());
        assert_eq!(m.at(Vec2::new(-1.0, 1.0)), 0.0);
        assert_eq!(m.at(Vec2::new(1.0, 100.0)), 0.0);
        assert_eq!(m.at(Vec2::new(f64::NAN, 1.0)), 0.0);
        assert_eq!(m.at(Vec2::new(1e300, 1.0)), 0.0);
        assert_eq!(m.at(Vec2::new(-0.01, 1.0)), 0.0);
    }

    #[test]
    fn rotated_origin_is_handled_by_the_grid_frame() {
        let mut g = room();
        let geo = *g.geometry();
        g = OccupancyGrid::from_ros(
            GridGeometry {
                origin: Pose2::new(3.0, -2.0, 0.5),
                ..geo
            },
            g.data().to_vec(),
        )
        .unwrap();
        let m = ClearanceMap::new(&g);
        let w = Pose2::new(3.0, -2.0, 0.5).transform_point(Vec2::new(5.0, 1.0));
        assert!((m.at(w) - 0.95).abs() < 0.06);
    }

    #[test]
    fn segment_contact_finds_the_wall() {
        let m = ClearanceMap::new(&room());
        let a = m.to_grid(Vec2::new(1.0, 3.0));
        let b = m.to_grid(Vec2::new(9.9, 3.0));
        // The right wall's inner face is at x = 9.95; with threshold 0.35 contact is near x = 9.6.
        let s = m.segment_contact(a, b, 0.35, 0.02).unwrap();
        assert!((1.0 + s - 9.6).abs() < 0.1, "contact at {}", 1.0 + s);
        let b = m.to_grid(Vec2::new(5.0, 3.0));
        assert_eq!(m.segment_contact(a, b, 0.35, 0.02), None);
    }
}
