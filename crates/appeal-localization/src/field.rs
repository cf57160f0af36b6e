//! The map as the measurement model needs it, made once per map: per-cell log likelihoods of a
//! beam ending there, the free cells, and distances for ray casting.
//!
//! The likelihood field model (*Probabilistic Robotics*, Table 6.3) scores a beam end point by
//! `z_hit · N(dist; 0, σ_hit) + z_rand / z_max`, where `dist` is the distance to the nearest
//! obstacle. That depends on the cell alone, so we evaluate it for every cell once and keep its
//! logarithm as `f32`: a filter update then costs one table lookup per beam and particle (no `exp`,
//! no square root), which is what brings 1000 particles × 37 beams well under a millisecond.

use crate::error::LocalizationError;
use crate::params::SensorConfig;
use appeal_core::{Pose2, Vec2};
use appeal_map::distance::DistanceField;
use appeal_map::{Cell, GridGeometry, Occupancy, OccupancyGrid};
use rand::Rng;
use rand::RngExt;

/// Particles on cells that are not free in the map (inside a wall, in unknown space, off the map)
/// get this added to their log weight: p(x | m) is (nearly) zero there. Not −∞, so that a cloud
/// pushed into a wall by odometry error can still come back.
pub const NOT_FREE_LOG: f64 = -10.0;

/// The per-map tables of the measurement model.
#[derive(Clone, Debug)]
pub struct LikelihoodField {
    geometry: GridGeometry,
    inv_res: f64,
    /// Distance to the nearest obstacle, cells (from the caller's field).
    dist: Vec<f32>,
    /// Distance to the nearest obstacle surface, cells: outside obstacles the distance to the
    /// nearest occupied cell, inside them the distance to the nearest free cell, both less half
    /// a cell.
    surface: Vec<f32>,
    /// Free (1) or not (0), per cell.
    free: Vec<u8>,
    /// Indices of the free cells, for uniform sampling.
    free_cells: Vec<u32>,
    /// ln p of a beam ending in each cell, for `table_range`.
    log_p: Vec<f32>,
    /// ln p of a beam ending off the map: the random component alone.
    log_p_off: f32,
    /// The range_max the table was made for, and the sensor parameters.
    table_range: f64,
    sensor: SensorConfig,
}

impl LikelihoodField {
    /// The tables for `map` and its distance field, which should measure the distance to the
    /// nearest *non-free* cell (`Obstacles::OccupiedOrUnknown`): the surfaces a beam ends on are
    /// the free space's boundary, occupied or not. Many real maps draw walls partly or wholly in
    /// the unknown grey (the Willow Garage map's free space is bounded by 87 % unknown cells, ipa
    /// office's by 82 %); a field of occupied cells alone would tell the filter that a beam
    /// ending on such a wall hit nothing, and it drifts off along the corridor.
    pub fn new(
        map: &OccupancyGrid,
        field: &DistanceField,
        sensor: &SensorConfig,
    ) -> Result<Self, LocalizationError> {
        let (g, f) = (map.geometry(), field.geometry());
        if g.width != f.width
            || g.height != f.height
            || g.resolution != f.resolution
            || g.origin != f.origin
        {
            return Err(LocalizationError::FieldMismatch {
                field_width: f.width,
                field_height: f.height,
                field_resolution: f.resolution,
                map_width: g.width,
                map_height: g.height,
                map_resolution: g.resolution,
            });
        }
        let free: Vec<u8> = map
            .occupancy()
            .map(|o| u8::from(o == Occupancy::Free))
            .collect();
        // Inside obstacles: the distance to the nearest free cell, so that an end point deep in a
        // thick wall or in unknown space scores by its depth (see `make_table`).
        let inside = DistanceField::new(*g, |i| free[i] == 1);
        let surface: Vec<f32> = field
            .as_slice()
            .iter()
            .zip(inside.as_slice())
            .zip(&free)
            .map(|((&out, &ins), &f)| {
                // Distances are between cell centres; a surface lies half a cell from the centre
                // of the cells on both its sides.
                let d = if f == 1 { out } else { ins };
                (d - 0.5).max(0.0)
            })
            .collect();
        let free_cells: Vec<u32> = free
            .iter()
            .enumerate()
            .filter(|&(_, &f)| f == 1)
            .map(|(i, _)| i as u32)
            .collect();
        let mut lf = LikelihoodField {
            geometry: *g,
            inv_res: 1.0 / g.resolution,
            dist: field.as_slice().to_vec(),
            surface,
            free,
            free_cells,
            log_p: Vec::new(),
            log_p_off: 0.0,
            table_range: f64::NAN,
            sensor: sensor.clone(),
        };
        lf.make_table(8.0);
        Ok(lf)
    }

    /// (Re)makes the log-likelihood table for sensors reaching `range_max` (the random
    /// component's density is 1/range_max). Cheap to call: does nothing when it is unchanged.
    pub fn ensure_range(&mut self, range_max: f64) {
        if range_max != self.table_range && range_max.is_finite() && range_max > 0.0 {
            self.make_table(range_max);
        }
    }

    /// ln p of a beam ending `d` metres from the nearest obstacle surface (for the current
    /// table's range): what [`log_p_at`](Self::log_p_at) returns there, up to the cell size.
    pub fn log_p_at_distance(&self, d: f64) -> f32 {
        let (norm, rand, k) = self.components(self.table_range);
        (norm * (k * d * d).exp() + rand).ln() as f32
    }

    /// The hit component's normalizer, the random component's density and the Gaussian's
    /// exponent factor, for sensors reaching `range_max`.
    fn components(&self, range_max: f64) -> (f64, f64, f64) {
        let s = &self.sensor;
        let norm = s.z_hit / (s.sigma_hit * (2.0 * std::f64::consts::PI).sqrt());
        (
            norm,
            s.z_rand / range_max,
            -0.5 / (s.sigma_hit * s.sigma_hit),
        )
    }

    fn make_table(&mut self, range_max: f64) {
        let res = self.geometry.resolution;
        let (norm, rand, k) = self.components(range_max);
        // Scored by the distance to the nearest obstacle *surface*, not to the nearest occupied
        // cell as in Table 6.3: there every end point inside a wall scores best, however deep, so
        // with walls several cells thick the posterior leans into the walls the robot sees (with a
        // forward-facing laser: the estimate runs ahead of the robot by centimetres).
        self.log_p = self
            .surface
            .iter()
            .map(|&d| {
                let m = if d.is_finite() {
                    d as f64 * res
                } else {
                    f64::INFINITY
                };
                (norm * (k * m * m).exp() + rand).ln() as f32
            })
            .collect();
        self.log_p_off = rand.ln() as f32;
        self.table_range = range_max;
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// The sensor range the log-likelihood table is made for, m.
    pub fn table_range(&self) -> f64 {
        self.table_range
    }

    pub fn sensor(&self) -> &SensorConfig {
        &self.sensor
    }

    /// A pose in grid-cell coordinates: position in cells from the origin corner, heading
    /// relative to the grid's x axis. Lookups then need no rotation by the origin's yaw.
    #[inline]
    pub fn to_grid_cells(&self, pose: Pose2) -> Pose2 {
        let g = self.geometry.world_to_grid(pose.position()) * self.inv_res;
        Pose2 {
            x: g.x,
            y: g.y,
            theta: pose.theta - self.geometry.origin.theta,
        }
    }

    /// The row-major index of the cell at grid-cell coordinates, or `None` off the map.
    #[inline]
    pub fn index_at(&self, gx: f64, gy: f64) -> Option<usize> {
        // `as i64` saturates and maps NaN to 0, so the bounds test catches every bad value but NaN;
        // a NaN pose never gets here (poses are checked finite).
        let (x, y) = (gx.floor() as i64, gy.floor() as i64);
        if x >= 0
            && y >= 0
            && (x as usize) < self.geometry.width
            && (y as usize) < self.geometry.height
        {
            Some(y as usize * self.geometry.width + x as usize)
        } else {
            None
        }
    }

    /// ln p of a beam ending at grid-cell coordinates.
    #[inline]
    pub fn log_p_at(&self, gx: f64, gy: f64) -> f32 {
        match self.index_at(gx, gy) {
            Some(i) => self.log_p[i],
            None => self.log_p_off,
        }
    }

    /// Whether the grid-cell coordinates lie in a free cell.
    #[inline]
    pub fn is_free_at(&self, gx: f64, gy: f64) -> bool {
        self.index_at(gx, gy).is_some_and(|i| self.free[i] == 1)
    }

    /// Whether the world point lies in a free cell.
    pub fn is_free(&self, p: Vec2) -> bool {
        let g = self.geometry.world_to_grid(p) * self.inv_res;
        self.is_free_at(g.x, g.y)
    }

    /// Distance (cells) to the nearest obstacle at a row-major index.
    #[inline]
    pub fn dist_cells(&self, index: usize) -> f32 {
        self.dist[index]
    }

    pub fn free_cell_count(&self) -> usize {
        self.free_cells.len()
    }

    /// A pose drawn uniformly from the free space: a free cell, a point in it, any heading.
    /// `None` when the map has no free cell.
    pub fn random_free_pose<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Pose2> {
        if self.free_cells.is_empty() {
            return None;
        }
        let i = self.free_cells[rng.random_range(0..self.free_cells.len())] as usize;
        let c = self.geometry.cell(i);
        let res = self.geometry.resolution;
        let g = Vec2::new(
            (c.x as f64 + rng.random::<f64>()) * res,
            (c.y as f64 + rng.random::<f64>()) * res,
        );
        let w = self.geometry.grid_to_world(g);
        let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        Some(Pose2::new(w.x, w.y, theta))
    }

    /// The range (cells) along a ray in grid-cell coordinates to the first cell whose distance to
    /// an obstacle is zero, or `t_max`. Sphere tracing: each step is as long as the distance field
    /// allows (less the diagonal of a cell at each end), at least half a cell; accurate to about
    /// half a cell, which is below the beam model's σ_hit.
    pub fn cast(&self, ox: f64, oy: f64, dx: f64, dy: f64, t_max: f64) -> f64 {
        const SLACK: f32 = std::f32::consts::SQRT_2;
        let mut t = 0.0;
        while t < t_max {
            let Some(i) = self.index_at(ox + dx * t, oy + dy * t) else {
                return t_max;
            };
            let d = self.dist[i];
            if d <= 0.0 {
                return t;
            }
            t += ((d - SLACK).max(0.5)) as f64;
        }
        t_max
    }

    /// The cell of a world point (for callers that think in cells).
    pub fn cell_at(&self, p: Vec2) -> Option<Cell> {
        self.geometry.to_cell(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_map::distance::Obstacles;

    fn room() -> OccupancyGrid {
        // 4 m × 2 m at 0.1 m, walls all round.
        let mut g = OccupancyGrid::filled(40, 20, 0.1, Pose2::new(1.0, -1.0, 0.0), Occupancy::Free);
        for x in 0..40 {
            g.set(Cell::new(x, 0), Occupancy::Occupied);
            g.set(Cell::new(x, 19), Occupancy::Occupied);
        }
        for y in 0..20 {
            g.set(Cell::new(0, y), Occupancy::Occupied);
            g.set(Cell::new(39, y), Occupancy::Occupied);
        }
        g
    }

    #[test]
    fn likelihood_is_highest_on_walls_and_falls_with_distance() {
        let g = room();
        let f = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        let lf = LikelihoodField::new(&g, &f, &SensorConfig::default()).unwrap();
        let at = |x: f64, y: f64| {
            let p = lf.to_grid_cells(Pose2::new(x, y, 0.0));
            lf.log_p_at(p.x, p.y)
        };
        let wall = at(1.05, 0.0);
        let near = at(1.25, 0.0);
        let far = at(2.5, 0.0);
        assert!(wall > near && near > far, "{wall} {near} {far}");
        assert_eq!(at(-5.0, 0.0), lf.log_p_off);
        assert!(far >= lf.log_p_off);
    }

    #[test]
    fn cast_finds_the_wall() {
        let g = room();
        let f = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        let lf = LikelihoodField::new(&g, &f, &SensorConfig::default()).unwrap();
        // From the middle (x = 2 m into the room) towards +x: the wall cell starts at 3.9 m.
        let t = lf.cast(20.0, 10.0, 1.0, 0.0, 100.0) * 0.1;
        assert!((t - 1.9).abs() < 0.06, "{t}");
    }

    #[test]
    fn a_field_of_another_map_is_refused() {
        let g = room();
        let other = OccupancyGrid::filled(10, 10, 0.1, Pose2::IDENTITY, Occupancy::Free);
        let f = DistanceField::from_grid(&other, Obstacles::OccupiedOrUnknown);
        assert!(matches!(
            LikelihoodField::new(&g, &f, &SensorConfig::default()),
            Err(LocalizationError::FieldMismatch { .. })
        ));
    }
}
