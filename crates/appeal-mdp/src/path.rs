//! The optimal path as the execution layer uses it: a world-frame polyline with arc lengths.
//!
//! MDPgoto expands into ApproachPoints whose targets lie 1, 2 or 4 m ahead on the optimal path,
//! plan projection follows the path to the first point within d of a target, and the learned
//! cost models read features off the path (length, straightness, the cells it runs through), so
//! the queries here are by arc length and cheap: a binary search over the vertices.

use appeal_core::Vec2;
use appeal_map::Cell;

/// A polyline in world coordinates, parametrised by arc length `s` ∈ [0, length].
///
/// Paths from [`crate::Policy::path_from`] also carry the grid cells the policy visits from the
/// start to the goal (8-connected, every one traversable), each with the arc length of its
/// centre projected onto the polyline, and the policy's cost of that cell chain.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Path {
    pub(crate) points: Vec<Vec2>,
    /// Cumulative arc length at each point.
    pub(crate) s: Vec<f64>,
    pub(crate) cells: Vec<Cell>,
    pub(crate) cell_s: Vec<f64>,
    /// Cumulative policy cost along `cells`, metres.
    pub(crate) cell_cost: Vec<f64>,
    /// Scratch: indices into `cells` of the polyline's vertices.
    pub(crate) vertex_cells: Vec<usize>,
}

impl Path {
    /// A path through the given points (at least one). It has no cells.
    pub fn from_points(points: Vec<Vec2>) -> Path {
        let mut p = Path {
            points,
            ..Path::default()
        };
        p.recompute_arc_lengths();
        p
    }

    /// A path rebuilt from what [`Path::points`], [`Path::cells`] and
    /// [`Path::cell_arc_lengths`] returned (e.g. sent to another process for a remote
    /// projection). The arc lengths of the points are recomputed, by the same arithmetic as
    /// the original's, so the rebuilt path answers every query as the original does (its
    /// [`Path::cost`] is 0: the policy's costs are not carried).
    pub fn from_parts(
        points: Vec<Vec2>,
        cells: Vec<Cell>,
        cell_arc_lengths: Vec<f64>,
    ) -> Result<Path, PathPartsError> {
        if points.is_empty() {
            return Err(PathPartsError::NoPoints);
        }
        if let Some(i) = points
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(PathPartsError::NonFinitePoint(i));
        }
        if cells.len() != cell_arc_lengths.len() {
            return Err(PathPartsError::CellCount {
                cells: cells.len(),
                arc_lengths: cell_arc_lengths.len(),
            });
        }
        if let Some(i) = (0..cell_arc_lengths.len()).find(|&i| {
            !cell_arc_lengths[i].is_finite()
                || (i > 0 && cell_arc_lengths[i] < cell_arc_lengths[i - 1])
        }) {
            return Err(PathPartsError::CellArcLength(i));
        }
        let mut p = Path::from_points(points);
        p.cells = cells;
        p.cell_s = cell_arc_lengths;
        Ok(p)
    }

    fn recompute_arc_lengths(&mut self) {
        fill_arc_lengths(&self.points, &mut self.s);
    }

    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Arc length at each point (starts at 0, non-decreasing).
    pub fn arc_lengths(&self) -> &[f64] {
        &self.s
    }

    pub fn length(&self) -> f64 {
        self.s.last().copied().unwrap_or(0.0)
    }

    pub fn start(&self) -> Option<Vec2> {
        self.points.first().copied()
    }

    pub fn end(&self) -> Option<Vec2> {
        self.points.last().copied()
    }

    /// The index of the segment `[i, i+1]` containing arc length `s` (clamped to the path).
    fn segment(&self, s: f64) -> usize {
        let n = self.points.len();
        if n < 2 {
            return 0;
        }
        // First vertex with arc length > s, minus one; the last segment for s ≥ length.
        let i = self.s.partition_point(|&v| v <= s);
        i.saturating_sub(1).min(n - 2)
    }

    /// The point at arc length `s`, clamped to [0, length]. `None` for an empty path.
    pub fn point_at(&self, s: f64) -> Option<Vec2> {
        let n = self.points.len();
        match n {
            0 => None,
            1 => Some(self.points[0]),
            _ => {
                let s = s.clamp(0.0, self.length());
                let i = self.segment(s);
                let len = self.s[i + 1] - self.s[i];
                let t = if len > 0.0 {
                    (s - self.s[i]) / len
                } else {
                    0.0
                };
                Some(self.points[i].lerp(self.points[i + 1], t.clamp(0.0, 1.0)))
            }
        }
    }

    /// Heading of the path at arc length `s` (the direction of the segment there; at a vertex,
    /// the segment after it), radians in (−π, π]. 0 for a path of zero length.
    pub fn heading_at(&self, s: f64) -> f64 {
        if self.length() <= 0.0 {
            return 0.0;
        }
        let mut i = self.segment(s.clamp(0.0, self.length()));
        // skip zero-length segments forward, then backward
        while i + 2 < self.points.len() && self.s[i + 1] - self.s[i] <= 0.0 {
            i += 1;
        }
        while i > 0 && self.s[i + 1] - self.s[i] <= 0.0 {
            i -= 1;
        }
        (self.points[i + 1] - self.points[i]).angle()
    }

    /// The arc length of the point on the path closest to `p` ("where on the path the robot
    /// is"). Ties go to the smaller arc length. 0 for an empty path.
    pub fn project(&self, p: Vec2) -> f64 {
        self.project_after(p, 0.0)
    }

    /// Like [`Path::project`], but only considering arc lengths ≥ `s_min` — for a robot that
    /// only moves forward along the path, so a path that doubles back cannot make it jump.
    pub fn project_after(&self, p: Vec2, s_min: f64) -> f64 {
        let n = self.points.len();
        if n < 2 {
            return 0.0;
        }
        let s_min = s_min.clamp(0.0, self.length());
        let first = self.segment(s_min);
        let mut best = (f64::INFINITY, s_min);
        for i in first..n - 1 {
            let (a, b) = (self.points[i], self.points[i + 1]);
            let ab = b - a;
            let len2 = ab.norm_squared();
            let lo = if i == first && len2 > 0.0 {
                ((s_min - self.s[i]) / len2.sqrt()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t = if len2 > 0.0 {
                ((p - a).dot(ab) / len2).clamp(lo, 1.0)
            } else {
                0.0
            };
            let d2 = (a + ab * t - p).norm_squared();
            if d2 < best.0 {
                best = (d2, self.s[i] + t * (self.s[i + 1] - self.s[i]));
            }
        }
        best.1
    }

    /// The smallest arc length at which the path is within `d` of `target`, if it ever is —
    /// the projected end of ApproachPoint(x, y, d) (the paper's Figure 2, right).
    pub fn first_within(&self, target: Vec2, d: f64) -> Option<f64> {
        let n = self.points.len();
        if n == 0 || d.is_nan() || d < 0.0 {
            return None;
        }
        if self.points[0].distance(target) <= d {
            return Some(0.0);
        }
        for i in 0..n.saturating_sub(1) {
            let (a, b) = (self.points[i], self.points[i + 1]);
            let ab = b - a;
            let len = ab.norm();
            if len <= 0.0 {
                continue;
            }
            // |a + u·t̂ − target|² = d², smallest root u in [0, len].
            let dir = ab * (1.0 / len);
            let w = a - target;
            let bq = w.dot(dir);
            let cq = w.norm_squared() - d * d;
            let disc = bq * bq - cq;
            if disc < 0.0 {
                continue;
            }
            let u = -bq - disc.sqrt();
            let u = if cq <= 0.0 { 0.0 } else { u };
            if (0.0..=len).contains(&u) {
                return Some(self.s[i] + u);
            }
        }
        None
    }

    /// Straight-line distance between the points at `s0` and `s1` over the arc length between
    /// them: 1 on a straight path, smaller the more it winds (the paper's "path curvature"
    /// feature). 1 for an empty interval.
    pub fn straightness(&self, s0: f64, s1: f64) -> f64 {
        let (s0, s1) = (s0.clamp(0.0, self.length()), s1.clamp(0.0, self.length()));
        let arc = (s1 - s0).abs();
        match (self.point_at(s0), self.point_at(s1)) {
            (Some(a), Some(b)) if arc > 1e-12 => (a.distance(b) / arc).min(1.0),
            _ => 1.0,
        }
    }

    /// Total absolute heading change at the vertices strictly between arc lengths `s0 < s1`,
    /// radians.
    pub fn turning(&self, s0: f64, s1: f64) -> f64 {
        let mut total = 0.0;
        let mut prev: Option<f64> = None;
        for i in 0..self.points.len().saturating_sub(1) {
            if self.s[i + 1] - self.s[i] <= 0.0 || self.s[i + 1] <= s0 || self.s[i] >= s1 {
                continue;
            }
            let h = (self.points[i + 1] - self.points[i]).angle();
            if let Some(p) = prev {
                total += appeal_core::normalize_angle(h - p).abs();
            }
            prev = Some(h);
        }
        total
    }

    /// The grid cells the policy's path visits, start to goal (8-connected).
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The arc length of each cell of [`Path::cells`] (its centre projected onto the polyline).
    pub fn cell_arc_lengths(&self) -> &[f64] {
        &self.cell_s
    }

    /// The cells whose arc length lies in `[s0, s1]` — e.g. the cells up to an ApproachPoint's
    /// target, for the passage counters.
    pub fn cells_between(&self, s0: f64, s1: f64) -> &[Cell] {
        let a = self.cell_s.partition_point(|&v| v < s0);
        let b = self.cell_s.partition_point(|&v| v <= s1);
        &self.cells[a..b.max(a)]
    }

    /// The policy's cost of the cell chain from the first cell to the goal, metres (equal to
    /// the value of the first cell for the shortest-path policy). 0 for paths without cells.
    pub fn cost(&self) -> f64 {
        self.cell_cost.last().copied().unwrap_or(0.0)
    }
}

/// Why [`Path::from_parts`] refused its parts.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PathPartsError {
    #[error("a path needs at least one point")]
    NoPoints,
    #[error("point {0} of the path is not finite")]
    NonFinitePoint(usize),
    #[error("{cells} cells but {arc_lengths} cell arc lengths: one each")]
    CellCount { cells: usize, arc_lengths: usize },
    #[error("cell arc length {0} is not finite or smaller than the one before")]
    CellArcLength(usize),
}

/// Cumulative arc lengths of a polyline into `s`.
pub(crate) fn fill_arc_lengths(points: &[Vec2], s: &mut Vec<f64>) {
    s.clear();
    let mut acc = 0.0;
    for (i, &p) in points.iter().enumerate() {
        if i > 0 {
            acc += p.distance(points[i - 1]);
        }
        s.push(acc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn from_parts_rebuilds_the_same_path_and_checks_its_parts() {
        let p = l_path();
        let cells = vec![Cell::new(0, 0), Cell::new(1, 0)];
        let q = Path::from_parts(p.points().to_vec(), cells.clone(), vec![0.0, 0.5]).unwrap();
        assert_eq!(q.points(), p.points());
        assert_eq!(q.arc_lengths(), p.arc_lengths());
        assert_eq!(q.cells(), &cells[..]);
        assert_eq!(q.cells_between(0.1, 1.0), &cells[1..]);
        assert_eq!(
            Path::from_parts(Vec::new(), Vec::new(), Vec::new()),
            Err(PathPartsError::NoPoints)
        );
        let nan = vec![Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 1.0)];
        assert_eq!(
            Path::from_parts(nan, Vec::new(), Vec::new()),
            Err(PathPartsError::NonFinitePoint(1))
        );
        assert!(matches!(
            Path::from_parts(p.points().to_vec(), cells.clone(), vec![0.0]),
            Err(PathPartsError::CellCount { .. })
        ));
        assert_eq!(
            Path::from_parts(p.points().to_vec(), cells, vec![0.5, 0.1]),
            Err(PathPartsError::CellArcLength(1))
        );
    }

    fn l_path() -> Path {
        Path::from_points(vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 3.0),
        ])
    }

    #[test]
    fn arc_length_queries() {
        let p = l_path();
        assert_eq!(p.length(), 5.0);
        assert_eq!(p.point_at(1.0), Some(Vec2::new(1.0, 0.0)));
        assert_eq!(p.point_at(3.0), Some(Vec2::new(2.0, 1.0)));
        assert_eq!(p.point_at(99.0), Some(Vec2::new(2.0, 3.0)));
        assert_eq!(p.point_at(-1.0), Some(Vec2::new(0.0, 0.0)));
        assert_eq!(p.heading_at(0.5), 0.0);
        assert_eq!(p.heading_at(2.0), FRAC_PI_2);
        assert_eq!(p.heading_at(10.0), FRAC_PI_2);
        assert!((p.project(Vec2::new(1.3, -0.4)) - 1.3).abs() < 1e-12);
        assert!((p.project(Vec2::new(2.5, 2.0)) - 4.0).abs() < 1e-12);
        assert!((p.straightness(0.0, 5.0) - 13f64.sqrt() / 5.0).abs() < 1e-12);
        assert_eq!(p.straightness(0.0, 1.5), 1.0);
        assert!((p.turning(0.0, 5.0) - FRAC_PI_2).abs() < 1e-12);
        assert_eq!(p.turning(0.0, 1.9), 0.0);
    }

    #[test]
    fn project_after_does_not_jump_back() {
        // A hairpin: out along y = 0 and back along y = 0.2.
        let p = Path::from_points(vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(4.0, 0.0),
            Vec2::new(4.0, 0.2),
            Vec2::new(0.0, 0.2),
        ]);
        let q = Vec2::new(1.0, 0.05);
        assert!((p.project(q) - 1.0).abs() < 1e-12);
        let s = p.project_after(q, 4.1);
        assert!((s - 7.2).abs() < 1e-12, "{s}");
    }

    #[test]
    fn first_within_solves_the_circle_crossing() {
        let p = l_path();
        // target (2, 2), d = 1: first reached at (2, 1), s = 3; (1.0, 0) is √5 away.
        assert!((p.first_within(Vec2::new(2.0, 2.0), 1.0).unwrap() - 3.0).abs() < 1e-12);
        // target near the first leg: (1, 0.6), d = 1 → x = 1 − 0.8 = 0.2.
        assert!((p.first_within(Vec2::new(1.0, 0.6), 1.0).unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(p.first_within(Vec2::new(0.0, 0.5), 1.0), Some(0.0));
        assert_eq!(p.first_within(Vec2::new(10.0, 10.0), 1.0), None);
    }

    #[test]
    fn degenerate_paths() {
        let p = Path::from_points(vec![Vec2::new(1.0, 1.0)]);
        assert_eq!(p.length(), 0.0);
        assert_eq!(p.point_at(3.0), Some(Vec2::new(1.0, 1.0)));
        assert_eq!(p.heading_at(0.0), 0.0);
        assert_eq!(p.project(Vec2::ZERO), 0.0);
        assert_eq!(Path::default().point_at(0.0), None);
        let z = Path::from_points(vec![Vec2::new(1.0, 1.0), Vec2::new(1.0, 1.0)]);
        assert_eq!(z.heading_at(0.0), 0.0);
        assert_eq!(z.point_at(0.0), Some(Vec2::new(1.0, 1.0)));
    }
}
