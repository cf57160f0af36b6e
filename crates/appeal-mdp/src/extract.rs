//! Following the policy: the optimal path from a start, as a cell chain and a smoothed polyline.
//!
//! The cell chain follows the policy's steepest descent from the start cell to the goal — for
//! the shortest-path policy, the optimal path itself. An 8-connected chain is a staircase, which
//! a robot should not drive, so it is smoothed by cost-aware string pulling: from each vertex the
//! polyline jumps to the farthest later cell of the chain whose straight segment (a) touches only
//! traversable cells, without squeezing diagonally between two blocked ones, and (b) costs no
//! more under the cost map (exact integral of the step-cost factor along the segment) than the
//! stretch of chain it replaces. (b) keeps the policy's preference for clearance: a shortcut that
//! would hug a wall is costlier and is not taken. The farthest cell is found by doubling and
//! bisection, so smoothing costs O(n log n) cell visits for a chain of n cells.

use appeal_core::Vec2;

use crate::costmap::CostMap;
use crate::error::{Endpoint, PlanError};
use crate::moves::NO_MOVE;
use crate::path::Path;
use crate::policy::Policy;

/// The cost of the straight segment from `a` to `b` (grid frame, in cells), metres, or `None` if
/// it touches a non-traversable cell (Amanatides & Woo's grid traversal).
fn segment_cost(cm: &CostMap, a: (f64, f64), b: (f64, f64)) -> Option<f64> {
    const EPS: f64 = 1e-9;
    let pw = cm.pw as i64;
    let half = |x: i64, y: i64| -> f64 {
        let i = (y + 1) * pw + x + 1;
        if i < 0 || i as usize >= cm.half.len() {
            return 0.0;
        }
        cm.half[i as usize] as f64
    };
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = dx.hypot(dy);
    let (mut cx, mut cy) = (a.0.floor() as i64, a.1.floor() as i64);
    let (ex, ey) = (b.0.floor() as i64, b.1.floor() as i64);
    let axis = |d: f64, p: f64, c: i64| -> (i64, f64, f64) {
        if d > 0.0 {
            (1, (c as f64 + 1.0 - p) / d, 1.0 / d)
        } else if d < 0.0 {
            (-1, (c as f64 - p) / d, -1.0 / d)
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    };
    let (sx, mut tx, tdx) = axis(dx, a.0, cx);
    let (sy, mut ty, tdy) = axis(dy, a.1, cy);
    let mut t = 0.0f64;
    let mut cost = 0.0;
    let steps = (ex - cx).abs() + (ey - cy).abs() + 2;
    for _ in 0..steps {
        let h = half(cx, cy);
        if h <= 0.0 {
            return None;
        }
        if cx == ex && cy == ey {
            return Some(cost + (1.0 - t).max(0.0) * len * 2.0 * h);
        }
        if tx < ty - EPS {
            cost += (tx - t) * len * 2.0 * h;
            t = tx;
            tx += tdx;
            cx += sx;
        } else if ty < tx - EPS {
            cost += (ty - t) * len * 2.0 * h;
            t = ty;
            ty += tdy;
            cy += sy;
        } else {
            // Through a cell corner: both cells beside the corner must be free too.
            cost += (tx - t) * len * 2.0 * h;
            t = tx;
            if half(cx + sx, cy) <= 0.0 || half(cx, cy + sy) <= 0.0 {
                return None;
            }
            tx += tdx;
            ty += tdy;
            cx += sx;
            cy += sy;
        }
    }
    None
}

impl Policy {
    /// The optimal path from `start` to the goal: the policy's cell chain and its smoothed
    /// world-frame polyline, which begins exactly at `start` and ends exactly at the goal.
    ///
    /// A start inside the non-traversable margin along a wall (the robot was pushed there) is
    /// fine: the path first steps to the nearest cell from which the goal is reachable. A start
    /// off the map, in an obstacle or cut off from the goal is an error.
    pub fn path_from(&self, start: Vec2) -> Result<Path, PlanError> {
        let mut path = Path::default();
        self.path_from_into(start, &mut path)?;
        Ok(path)
    }

    /// [`Policy::path_from`] into an existing path, reusing its memory (for callers that
    /// extract many paths, such as plan projection).
    pub fn path_from_into(&self, start: Vec2, out: &mut Path) -> Result<(), PlanError> {
        let first = self.start_cell(start)?;
        self.fill_path(start, first, out)
    }

    /// [`Policy::path_from`] for a robot that stands at `start`: a start in an obstacle cell
    /// within `snap` metres of a cell from which the goal is reachable first steps there, as a
    /// start in the margin along a wall does. Where the robot stands there is no obstacle, so an
    /// obstacle cell under it is an error of the map it was planned on — an unexpected obstacle
    /// seen there before, a person who has walked on — and not a reason to give up.
    pub fn path_from_standing(&self, start: Vec2, snap: f64) -> Result<Path, PlanError> {
        let first = match self.start_cell(start) {
            Ok(first) => first,
            Err(PlanError::Blocked {
                which: Endpoint::Start,
                nearest: Some(n),
                ..
            }) if n.distance(start) <= snap => {
                let cm = &*self.costmap;
                let c = cm
                    .grid()
                    .to_cell(n)
                    .expect("the nearest cell lies on the map");
                cm.pad(c)
            }
            Err(e) => return Err(e),
        };
        let mut path = Path::default();
        self.fill_path(start, first, &mut path)?;
        Ok(path)
    }

    /// The path from `start`, whose policy cell is `first` (padded index).
    fn fill_path(&self, start: Vec2, first: usize, out: &mut Path) -> Result<(), PlanError> {
        let cm = &*self.costmap;
        let snapped = cm.grid().to_cell(start) != Some(cm.unpad(first));

        // 1. The cell chain and its cumulative cost.
        out.cells.clear();
        out.cell_cost.clear();
        let mut p = first;
        let mut cost = 0.0;
        loop {
            out.cells.push(cm.unpad(p));
            out.cell_cost.push(cost);
            if p == self.goal_p {
                break;
            }
            let k = self.descent[p];
            if k == NO_MOVE || out.cells.len() > self.reachable_cells() {
                // Cannot happen for a converged policy (descent strictly lowers the value);
                // report it rather than loop.
                return Err(PlanError::Unreachable {
                    start,
                    goal: self.goal,
                });
            }
            cost += cm.step_cost(p, k as usize);
            p = (p as isize + cm.offset[k as usize]) as usize;
        }

        // 2. Cost-aware string pulling over the chain.
        let centre = |i: usize| {
            let c = out.cells[i];
            (c.x as f64 + 0.5, c.y as f64 + 0.5)
        };
        let costs = &out.cell_cost;
        let valid = |i: usize, j: usize| -> bool {
            let budget = costs[j] - costs[i];
            segment_cost(cm, centre(i), centre(j))
                .is_some_and(|c| c <= budget * (1.0 + 1e-9) + 1e-12)
        };
        let last = out.cells.len() - 1;
        out.vertex_cells.clear();
        out.vertex_cells.push(0);
        let mut i = 0;
        while i < last {
            let mut good = i + 1;
            let mut bad = None;
            let mut step = 2;
            loop {
                let j = i + step;
                if j >= last {
                    if good < last && valid(i, last) {
                        good = last;
                    } else if good < last {
                        bad = Some(last);
                    }
                    break;
                }
                if valid(i, j) {
                    good = j;
                    step *= 2;
                } else {
                    bad = Some(j);
                    break;
                }
            }
            if let Some(mut b) = bad {
                while b - good > 1 {
                    let mid = good + (b - good) / 2;
                    if valid(i, mid) {
                        good = mid;
                    } else {
                        b = mid;
                    }
                }
            }
            out.vertex_cells.push(good);
            i = good;
        }

        // 3. World points: start, vertex centres, goal.
        let geo = *cm.geometry();
        let res = geo.resolution;
        let world = |(x, y): (f64, f64)| geo.grid_to_world(Vec2::new(x * res, y * res));
        out.points.clear();
        if snapped {
            out.points.push(start);
        }
        for &v in &out.vertex_cells {
            out.points.push(world(centre(v)));
        }
        if out.vertex_cells.len() == 1 {
            out.points.push(self.goal);
        } else if let Some(end) = out.points.last_mut() {
            *end = self.goal;
        }
        if !snapped {
            out.points[0] = start;
        }
        crate::path::fill_arc_lengths(&out.points, &mut out.s);

        // 4. Arc length of every chain cell: its centre projected onto its polyline segment.
        out.cell_s.clear();
        let offset = usize::from(snapped);
        let mut v = 0;
        for q in 0..out.cells.len() {
            while v + 1 < out.vertex_cells.len() - 1 && out.vertex_cells[v + 1] <= q {
                v += 1;
            }
            let a = (v + offset).min(out.points.len() - 2);
            let (pa, pb) = (out.points[a], out.points[a + 1]);
            let ab = pb - pa;
            let len2 = ab.norm_squared();
            let t = if len2 > 0.0 {
                ((world(centre(q)) - pa).dot(ab) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            out.cell_s.push(out.s[a] + t * (out.s[a + 1] - out.s[a]));
        }
        // Projection onto consecutive segments can step back by a hair at a vertex; keep the
        // arc lengths monotone so that range queries work.
        for q in 1..out.cell_s.len() {
            if out.cell_s[q] < out.cell_s[q - 1] {
                out.cell_s[q] = out.cell_s[q - 1];
            }
        }
        Ok(())
    }

    /// The point `distance` metres ahead of `from` on the optimal path (the goal if the path
    /// is shorter) — the target of an ApproachPoint expansion (1, 2 or 4 m).
    pub fn point_ahead(&self, from: Vec2, distance: f64) -> Result<Vec2, PlanError> {
        let path = self.path_from(from)?;
        Ok(path.point_at(distance).unwrap_or(self.goal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_core::Pose2;
    use appeal_map::{Cell, Occupancy, OccupancyGrid};

    #[test]
    fn a_robot_standing_in_a_seen_obstacle_cell_plans_from_the_nearest_usable_one() {
        use crate::PolicySolver;
        use std::sync::Arc;
        let g = OccupancyGrid::filled(20, 10, 0.1, Pose2::IDENTITY, Occupancy::Free);
        let cm = Arc::new(CostMap::shortest_path(&g).unwrap());
        let mut policy = PolicySolver::ShortestPath
            .solve(&cm, Vec2::new(1.85, 0.55))
            .unwrap();
        // A 3 × 3 block of obstacle cells seen around where the robot now stands.
        let cells: Vec<Cell> = (4..7)
            .flat_map(|x| (4..7).map(move |y| Cell::new(x, y)))
            .collect();
        policy.add_obstacles(&cells).unwrap();
        let here = Vec2::new(0.55, 0.55);
        assert!(matches!(
            policy.path_from(here),
            Err(PlanError::Blocked {
                which: Endpoint::Start,
                ..
            })
        ));
        let path = policy.path_from_standing(here, 0.3).unwrap();
        assert_eq!(path.points()[0], here);
        assert_eq!(*path.points().last().unwrap(), Vec2::new(1.85, 0.55));
        assert!(path.length() < 1.6, "{}", path.length());
        // Not when the nearest usable cell is farther than the snap.
        assert!(policy.path_from_standing(here, 0.05).is_err());
    }

    #[test]
    fn segment_cost_is_the_length_in_free_space_and_none_through_walls() {
        let mut g = OccupancyGrid::filled(10, 10, 1.0, Pose2::IDENTITY, Occupancy::Free);
        g.set(Cell::new(5, 5), Occupancy::Occupied);
        let cm = CostMap::shortest_path(&g).unwrap();
        let c = segment_cost(&cm, (0.5, 0.5), (3.5, 2.5)).unwrap();
        assert!((c - 13f64.sqrt()).abs() < 1e-12);
        assert_eq!(segment_cost(&cm, (4.5, 5.5), (6.5, 5.5)), None);
        // exactly through the corner between (4,4)-(5,5): (5,4) and (4,5) are free but (5,5) is not
        assert_eq!(segment_cost(&cm, (3.5, 3.5), (6.5, 6.5)), None);
        // a diagonal squeezing between two blocked cells is rejected
        let mut g2 = OccupancyGrid::filled(4, 4, 1.0, Pose2::IDENTITY, Occupancy::Free);
        g2.set(Cell::new(2, 1), Occupancy::Occupied);
        g2.set(Cell::new(1, 2), Occupancy::Occupied);
        let cm2 = CostMap::shortest_path(&g2).unwrap();
        assert_eq!(segment_cost(&cm2, (1.5, 1.5), (2.5, 2.5)), None);
        assert!(segment_cost(&cm2, (0.5, 0.5), (1.5, 1.5)).is_some());
    }
}
