//! The cost map: which cells the robot may occupy and what a step through each costs.
//!
//! The MDP's states are the traversable cells; its actions the eight moves, of which a diagonal
//! one needs both orthogonal neighbours traversable (no corner cutting: the robot would clip the
//! corner). A move's cost is its length in metres times the mean of the two cells' step-cost
//! factors ([`CostMapConfig`]), so the value of a cell is a clearance-weighted path length.
//!
//! Internally every per-cell array has a one-cell frame of non-traversable cells, so the solvers'
//! inner loops add a fixed offset per move and never check bounds; the public API speaks
//! [`Cell`]s of the original grid.

use appeal_core::Vec2;
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::laser_view::{VIEW_RAYS, view_shares};
use appeal_map::{Cell, GridGeometry, Occupancy, OccupancyGrid};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

use crate::error::{Blocked, ConfigError, Endpoint, PlanError};
use crate::moves::{DELTA, LENGTH, Move};
use crate::params::CostMapConfig;

/// What the step costs are made of.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CostModel {
    /// Clearance from the robot radius on, with the preference for open space.
    Clearance(CostMapConfig),
    /// Free cells only, every step costing its length (the MovingAI benchmark's setting:
    /// radius 0, costs 1 and √2 per cell, no corner cutting).
    ShortestPath,
}

/// Traversability and step costs for the policy solvers.
#[derive(Clone, Debug)]
pub struct CostMap {
    grid: OccupancyGrid,
    model: CostModel,
    /// Padded width and height (grid + 2).
    pub(crate) pw: usize,
    ph: usize,
    /// Half the step cost per cell length, metres: `0.5 · factor · resolution`; 0 when the cell is
    /// not traversable. A move from a to b costs `(half[a] + half[b]) · length_in_cells`.
    pub(crate) half: Vec<f32>,
    /// Bit k set when move k is allowed from the cell (padded).
    pub(crate) moves: Vec<u8>,
    /// Index offset of move k in the padded arrays.
    pub(crate) offset: [isize; 8],
    /// Clearance in cells (unpadded), for the clearance model.
    clearance: Option<Vec<f32>>,
    /// The laser's view share per cell (unpadded, in 255ths) for the coastal term; `None` when
    /// it is off or every cell sees enough. Static: obstacles added later only raise costs.
    view: Option<Arc<Vec<u8>>>,
    traversable: usize,
}

/// The cells whose cost or traversability an update changed (see [`CostMap::add_obstacles`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CostChange {
    /// Padded indices of changed cells, sorted.
    pub(crate) cells: Vec<u32>,
    /// Padded indices of cells whose allowed moves changed (changed cells and their neighbours).
    pub(crate) move_cells: Vec<u32>,
}

impl CostChange {
    /// How many cells got a new cost (or became non-traversable).
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
}

impl CostMap {
    /// The clearance cost map of a grid; computes the distance transform (occupied and unknown
    /// cells are obstacles).
    pub fn new(grid: &OccupancyGrid, params: CostMapConfig) -> Result<Self, ConfigError> {
        params.validate()?;
        let dist = DistanceField::from_grid(grid, Obstacles::OccupiedOrUnknown);
        Self::from_distance(grid, &dist, params)
    }

    /// The clearance cost map from a distance field already computed (it must be of the same
    /// grid, with occupied and unknown cells as obstacles).
    pub fn from_distance(
        grid: &OccupancyGrid,
        dist: &DistanceField,
        params: CostMapConfig,
    ) -> Result<Self, ConfigError> {
        params.validate()?;
        let (g, d) = (grid.geometry(), dist.geometry());
        if g.width != d.width || g.height != d.height {
            return Err(ConfigError::GeometryMismatch {
                grid_width: g.width,
                grid_height: g.height,
                dist_width: d.width,
                dist_height: d.height,
            });
        }
        let mut cm = Self::empty(grid, CostModel::Clearance(params))?;
        // The map's edge is a wall: beyond it nobody mapped anything, and a disc leaving the grid
        // is in collision (as goals files are validated, `appeal_map::goals::clearance`).
        let clearance = dist
            .as_slice()
            .iter()
            .enumerate()
            .map(|(i, &d)| d.min(appeal_map::goals::edge_cells(g, g.cell(i)) as f32))
            .collect();
        cm.clearance = Some(clearance);
        if params.coastal() {
            let spacing = appeal_map::laser_view::view_spacing_cells(g.resolution);
            // Above s_min the coastal term is 0: casting can stop there.
            let shares = view_shares(
                dist,
                params.laser_range,
                VIEW_RAYS,
                spacing,
                params.min_view_share,
            );
            let need = params.min_view_share as f32;
            if shares.iter().any(|&s| s < need) {
                let q = shares.iter().map(|&s| (s * 255.0).round() as u8).collect();
                cm.view = Some(Arc::new(q));
            }
        }
        cm.fill_costs();
        Ok(cm)
    }

    /// The laser's view share of a cell as the coastal term priced it, capped at
    /// `min_view_share` (`None` when the term is off, the cell is off the grid, or every cell of
    /// the map sees enough).
    pub fn view_share(&self, c: Cell) -> Option<f64> {
        let v = self.view.as_ref()?;
        if !self.on_grid(c) {
            return None;
        }
        Some(v[self.grid.geometry().index(c)] as f64 / 255.0)
    }

    /// The pure shortest-path cost map: free cells are traversable, every factor is 1.
    pub fn shortest_path(grid: &OccupancyGrid) -> Result<Self, ConfigError> {
        let mut cm = Self::empty(grid, CostModel::ShortestPath)?;
        cm.fill_costs();
        Ok(cm)
    }

    fn empty(grid: &OccupancyGrid, model: CostModel) -> Result<Self, ConfigError> {
        let (w, h) = (grid.width(), grid.height());
        let (pw, ph) = (w + 2, h + 2);
        if pw.checked_mul(ph).is_none_or(|n| n >= u32::MAX as usize) {
            return Err(ConfigError::TooLarge {
                cells: w.saturating_mul(h),
            });
        }
        let offset = DELTA.map(|(dx, dy)| dy as isize * pw as isize + dx as isize);
        Ok(CostMap {
            grid: grid.clone(),
            model,
            pw,
            ph,
            half: vec![0.0; pw * ph],
            moves: vec![0; pw * ph],
            offset,
            clearance: None,
            view: None,
            traversable: 0,
        })
    }

    /// `0.5 · factor · resolution` of a cell, or `None` when it is not traversable.
    fn half_cost_of(&self, c: Cell) -> Option<f32> {
        if !self.grid.is_free(c) {
            return None;
        }
        let res = self.grid.resolution();
        let factor = match (&self.model, &self.clearance) {
            (CostModel::Clearance(p), Some(clr)) => {
                let i = self.grid.geometry().index(c);
                let coastal = self
                    .view
                    .as_ref()
                    .map_or(0.0, |v| p.coastal_cost(v[i] as f64 / 255.0));
                p.factor(clr[i] as f64 * res)? + coastal
            }
            _ => 1.0,
        };
        Some((0.5 * factor * res) as f32)
    }

    fn fill_costs(&mut self) {
        let (w, h) = (self.grid.width(), self.grid.height());
        let mut count = 0;
        for y in 0..h {
            for x in 0..w {
                let c = Cell::new(x, y);
                let v = self.half_cost_of(c).unwrap_or(0.0);
                count += usize::from(v > 0.0);
                let p = self.pad(c);
                self.half[p] = v;
            }
        }
        self.traversable = count;
        for p in 0..self.half.len() {
            self.moves[p] = self.moves_of(p);
        }
    }

    /// The allowed-move mask of a padded cell.
    #[inline]
    fn moves_of(&self, p: usize) -> u8 {
        if self.half[p] <= 0.0 {
            return 0;
        }
        let t = |k: usize| self.half[(p as isize + self.offset[k % 8]) as usize] > 0.0;
        let mut m = 0u8;
        for k in 0..8 {
            if t(k) && (k % 2 == 0 || (t(k + 7) && t(k + 1))) {
                m |= 1 << k;
            }
        }
        m
    }

    /// Padded index of a cell.
    #[inline]
    pub(crate) fn pad(&self, c: Cell) -> usize {
        (c.y + 1) * self.pw + c.x + 1
    }

    /// The cell of a padded index (which must be inside the frame).
    #[inline]
    pub(crate) fn unpad(&self, p: usize) -> Cell {
        Cell::new(p % self.pw - 1, p / self.pw - 1)
    }

    /// Number of padded cells (the length of the solvers' per-cell arrays).
    pub(crate) fn padded_len(&self) -> usize {
        self.pw * self.ph
    }

    /// The cost of move k from padded cell p (the move must be allowed).
    #[inline]
    pub(crate) fn step_cost(&self, p: usize, k: usize) -> f64 {
        let n = (p as isize + self.offset[k]) as usize;
        (self.half[p] as f64 + self.half[n] as f64) * LENGTH[k]
    }

    pub fn geometry(&self) -> &GridGeometry {
        self.grid.geometry()
    }

    /// The grid as the cost map knows it (including obstacles added since).
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    pub fn model(&self) -> CostModel {
        self.model
    }

    /// The robot radius the map was inflated by (0 in shortest-path mode).
    pub fn robot_radius(&self) -> f64 {
        match self.model {
            CostModel::Clearance(p) => p.robot_radius,
            CostModel::ShortestPath => 0.0,
        }
    }

    /// How many cells the robot may occupy.
    pub fn traversable_cells(&self) -> usize {
        self.traversable
    }

    fn on_grid(&self, c: Cell) -> bool {
        c.x < self.grid.width() && c.y < self.grid.height()
    }

    pub fn is_traversable(&self, c: Cell) -> bool {
        self.on_grid(c) && self.half[self.pad(c)] > 0.0
    }

    /// The step-cost factor of a traversable cell (≥ 1).
    pub fn factor(&self, c: Cell) -> Option<f64> {
        self.is_traversable(c)
            .then(|| 2.0 * self.half[self.pad(c)] as f64 / self.grid.resolution())
    }

    /// Distance from the cell's centre to the nearest obstacle cell's centre, metres (clearance
    /// model only). After [`CostMap::add_obstacles`] it is exact up to the preferred clearance
    /// and may overestimate beyond it, where it no longer matters for the cost.
    pub fn clearance(&self, c: Cell) -> Option<f64> {
        let clr = self.clearance.as_ref()?;
        self.on_grid(c)
            .then(|| clr[self.grid.geometry().index(c)] as f64 * self.grid.resolution())
    }

    /// Whether move `m` from cell `c` is allowed (both cells traversable, no corner cutting).
    pub fn move_allowed(&self, c: Cell, m: Move) -> bool {
        self.on_grid(c) && self.moves[self.pad(c)] & (1 << m.index()) != 0
    }

    /// The cost of move `m` from `c`, metres, when it is allowed.
    pub fn move_cost(&self, c: Cell, m: Move) -> Option<f64> {
        self.move_allowed(c, m)
            .then(|| self.step_cost(self.pad(c), m.index()))
    }

    /// The traversable cell nearest to `c` (by distance between centres) for which `accept`
    /// holds, searching up to `max_cells` cells away.
    pub(crate) fn nearest_cell(
        &self,
        c: Cell,
        max_cells: usize,
        accept: impl Fn(usize) -> bool,
    ) -> Option<Cell> {
        let ok = |x: i64, y: i64| {
            self.geometry().contains(x, y) && {
                let p = self.pad(Cell::new(x as usize, y as usize));
                self.half[p] > 0.0 && accept(p)
            }
        };
        let (cx, cy) = (c.x as i64, c.y as i64);
        let mut best: Option<(i64, Cell)> = None;
        let limit = max_cells.min(self.grid.width().max(self.grid.height())) as i64;
        for r in 0..=limit {
            // Every cell on ring r is at least r away; stop once that beats the best found.
            if best.is_some_and(|(d2, _)| d2 < r * r) {
                break;
            }
            let mut consider = |x: i64, y: i64| {
                if ok(x, y) {
                    let d2 = (x - cx).pow(2) + (y - cy).pow(2);
                    if best.is_none_or(|(b, _)| d2 < b) {
                        best = Some((d2, Cell::new(x as usize, y as usize)));
                    }
                }
            };
            if r == 0 {
                consider(cx, cy);
                continue;
            }
            for i in -r..=r {
                consider(cx + i, cy - r);
                consider(cx + i, cy + r);
            }
            for i in -r + 1..r {
                consider(cx - r, cy + i);
                consider(cx + r, cy + i);
            }
        }
        best.map(|(_, c)| c)
    }

    /// The nearest traversable cell to a world point (searching the whole map).
    pub fn nearest_traversable(&self, p: Vec2) -> Option<Cell> {
        let g = self.geometry().world_to_grid(p);
        let res = self.grid.resolution();
        let clamp = |v: f64, n: usize| ((v / res).floor().max(0.0) as usize).min(n - 1);
        if self.grid.width() == 0 || self.grid.height() == 0 || !g.is_finite() {
            return None;
        }
        let c = Cell::new(
            clamp(g.x, self.grid.width()),
            clamp(g.y, self.grid.height()),
        );
        self.nearest_cell(c, usize::MAX, |_| true)
    }

    /// Why the robot cannot stand at cell `c` (`None` when it can).
    pub(crate) fn blocked_reason(&self, c: Cell) -> Option<Blocked> {
        if self.is_traversable(c) {
            return None;
        }
        Some(match self.grid.get(c) {
            Occupancy::Occupied => Blocked::Occupied,
            Occupancy::Unknown => Blocked::Unknown,
            Occupancy::Free => Blocked::TooClose {
                clearance: self.clearance(c).unwrap_or(0.0),
                required: self.robot_radius(),
            },
        })
    }

    /// The cell of a task's start or goal, or the error that says why the robot cannot be there.
    pub fn check_point(&self, p: Vec2, which: Endpoint) -> Result<Cell, PlanError> {
        let c = self.grid.to_cell(p).ok_or(PlanError::OffMap {
            which,
            point: p,
            bounds: self.geometry().world_bounds(),
        })?;
        match self.blocked_reason(c) {
            None => Ok(c),
            Some(reason) => Err(PlanError::Blocked {
                which,
                point: p,
                reason,
                nearest: self.nearest_traversable(p).map(|n| self.grid.to_world(n)),
            }),
        }
    }

    /// Marks cells as occupied (an unexpected obstacle the laser saw) and updates clearance,
    /// costs and allowed moves around them — exactly, in time proportional to the number of
    /// cells times the preferred clearance squared. Adding obstacles only ever raises costs,
    /// which is what lets a policy repair itself locally ([`crate::Policy::add_obstacles`]).
    pub fn add_obstacles(&mut self, cells: &[Cell]) -> CostChange {
        let res = self.grid.resolution();
        let mut touched: Vec<Cell> = Vec::new();
        let reach = match self.model {
            CostModel::Clearance(p) => (p.preferred_clearance / res).ceil() as i64 + 1,
            CostModel::ShortestPath => 0,
        };
        for &o in cells {
            if !self.on_grid(o) || self.grid.get(o) == Occupancy::Occupied {
                continue;
            }
            self.grid.set(o, Occupancy::Occupied);
            touched.push(o);
            let Some(clr) = self.clearance.as_mut() else {
                continue;
            };
            let geo = *self.grid.geometry();
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let (x, y) = (o.x as i64 + dx, o.y as i64 + dy);
                    if !geo.contains(x, y) {
                        continue;
                    }
                    let c = Cell::new(x as usize, y as usize);
                    let d = ((dx * dx + dy * dy) as f32).sqrt();
                    let i = geo.index(c);
                    if d < clr[i] {
                        clr[i] = d;
                        touched.push(c);
                    }
                }
            }
        }
        touched.sort_unstable();
        touched.dedup();
        let mut change = CostChange::default();
        for c in touched {
            let v = self.half_cost_of(c).unwrap_or(0.0);
            let p = self.pad(c);
            if v != self.half[p] {
                if self.half[p] > 0.0 && v == 0.0 {
                    self.traversable -= 1;
                }
                self.half[p] = v;
                change.cells.push(p as u32);
            }
        }
        let mut mv: Vec<u32> = Vec::with_capacity(change.cells.len() * 9);
        for &p in &change.cells {
            mv.push(p);
            for k in 0..8 {
                mv.push((p as isize + self.offset[k]) as u32);
            }
        }
        mv.sort_unstable();
        mv.dedup();
        mv.retain(|&p| {
            let m = self.moves_of(p as usize);
            let changed = m != self.moves[p as usize];
            self.moves[p as usize] = m;
            changed
        });
        change.move_cells = mv;
        change
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_core::Pose2;

    fn room(w: usize, h: usize, res: f64) -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(w, h, res, Pose2::IDENTITY, Occupancy::Free);
        for x in 0..w {
            g.set(Cell::new(x, 0), Occupancy::Occupied);
            g.set(Cell::new(x, h - 1), Occupancy::Occupied);
        }
        for y in 0..h {
            g.set(Cell::new(0, y), Occupancy::Occupied);
            g.set(Cell::new(w - 1, y), Occupancy::Occupied);
        }
        g
    }

    #[test]
    fn radius_inflates_and_factor_prefers_the_middle() {
        // 1.5 m wide corridor at 0.05 m: walls at rows 0 and 30.
        let g = room(60, 31, 0.05);
        let cm = CostMap::new(&g, CostMapConfig::default()).unwrap();
        assert!(!cm.is_traversable(Cell::new(30, 4))); // 0.2 m from the wall
        assert!(cm.is_traversable(Cell::new(30, 5))); // 0.25 m: exactly the radius
        assert!((cm.factor(Cell::new(30, 5)).unwrap() - 4.0).abs() < 1e-5);
        let mid = cm.factor(Cell::new(30, 15)).unwrap(); // 0.75 m: just inside the preference
        assert!(mid > 1.0 && mid < 1.05, "{mid}");
        assert!(cm.factor(Cell::new(30, 10)).unwrap() > mid);
        match cm.blocked_reason(Cell::new(30, 2)) {
            Some(Blocked::TooClose {
                clearance,
                required,
            }) => {
                assert!((clearance - 0.1).abs() < 1e-6 && required == 0.25)
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(cm.blocked_reason(Cell::new(30, 0)), Some(Blocked::Occupied));
    }

    #[test]
    fn diagonals_need_both_orthogonal_neighbours() {
        let mut g = OccupancyGrid::filled(3, 3, 1.0, Pose2::IDENTITY, Occupancy::Free);
        g.set(Cell::new(1, 0), Occupancy::Occupied);
        let cm = CostMap::shortest_path(&g).unwrap();
        let c = Cell::new(0, 0);
        assert!(!cm.move_allowed(c, Move::East));
        assert!(cm.move_allowed(c, Move::North));
        assert!(!cm.move_allowed(c, Move::NorthEast)); // would cut the corner of (1, 0)
        assert!(cm.move_allowed(Cell::new(0, 1), Move::East));
        assert!(!cm.move_allowed(Cell::new(0, 1), Move::SouthEast));
        assert!(!cm.move_allowed(c, Move::West)); // off the map
        assert_eq!(
            cm.move_cost(Cell::new(0, 1), Move::NorthEast),
            Some(2f64.sqrt())
        );
    }

    #[test]
    fn add_obstacles_matches_a_rebuild() {
        let mut g = room(40, 30, 0.05);
        let mut cm = CostMap::new(&g, CostMapConfig::default()).unwrap();
        let new = [Cell::new(20, 15), Cell::new(21, 15), Cell::new(5, 3)];
        let change = cm.add_obstacles(&new);
        assert!(!change.is_empty());
        for &c in &new {
            g.set(c, Occupancy::Occupied);
        }
        let rebuilt = CostMap::new(&g, CostMapConfig::default()).unwrap();
        assert_eq!(cm.half, rebuilt.half);
        assert_eq!(cm.moves, rebuilt.moves);
        assert_eq!(cm.traversable_cells(), rebuilt.traversable_cells());
        assert!(cm.add_obstacles(&new).is_empty());
    }

    #[test]
    fn nearest_traversable_is_the_closest_centre() {
        let g = room(20, 20, 0.1);
        let cm = CostMap::new(
            &g,
            CostMapConfig {
                robot_radius: 0.3,
                ..Default::default()
            },
        )
        .unwrap();
        // The wall corner (0, 0); traversable cells start at (3, 3).
        assert_eq!(
            cm.nearest_traversable(Vec2::new(0.05, 0.05)),
            Some(Cell::new(3, 3))
        );
        assert_eq!(
            cm.nearest_traversable(Vec2::new(-5.0, 1.05)),
            Some(Cell::new(3, 10))
        );
        let e = cm
            .check_point(Vec2::new(0.15, 1.05), Endpoint::Goal)
            .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("goal (0.150, 1.050) is only 0.100 m"), "{msg}");
        assert!(
            msg.contains("nearest usable point is (0.350, 1.050)"),
            "{msg}"
        );
        let off = cm
            .check_point(Vec2::new(9.0, 1.0), Endpoint::Start)
            .unwrap_err();
        assert!(
            off.to_string()
                .contains("start (9.000, 1.000) is off the map"),
            "{off}"
        );
    }
}
