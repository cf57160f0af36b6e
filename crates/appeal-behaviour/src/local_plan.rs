//! Local planning (Belker & Schulz 2002): a path on a small grid around the robot.
//!
//! The dynamic window is myopic: it scores arcs of two metres by the heading they leave the robot
//! in, so a target behind a box or around a corner pulls it into the obstacle. Local planning
//! fixes that at little cost: a grid of a few metres around the robot (6 m × 6 m at 0.1 m by
//! default) is built from the map's clearance and the new scan points (exact distances to each),
//! obstacles grown by the dynamic window's floor radius, with extra cost below the clear radius
//! and further out; A* finds a path to the target — or, when
//! the target is off the grid or cannot be reached, to the reachable cell closest to it — and the
//! dynamic window then heads for a point `lookahead` metres along that path.
//!
//! Planning runs only when the straight line to the target is not clear, and then once per
//! `replan_period`, so it costs a few microseconds per control cycle averaged.

use crate::context::BehaviourContext;
use appeal_core::{Pose2, Vec2};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A path found on the local grid, in the map frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalPlan {
    /// Cell centres from the robot's cell to the end cell.
    pub path: Vec<Vec2>,
    /// Length of the path (m).
    pub length: f64,
    /// Distance from the path's end to the target (m): 0 when the target's cell was reached.
    pub end_distance: f64,
}

impl LocalPlan {
    /// The point `lookahead` metres along the path from the path point nearest to `from`.
    pub fn lookahead_point(&self, from: Vec2, lookahead: f64) -> Vec2 {
        let start = self.nearest_index(from);
        let mut left = lookahead;
        for w in self.path[start..].windows(2) {
            let seg = w[0].distance(w[1]);
            if seg >= left {
                return w[0].lerp(w[1], left / seg);
            }
            left -= seg;
        }
        *self.path.last().expect("a plan has at least one point")
    }

    /// The farthest point at most `lookahead` metres along the path (from the path point nearest
    /// to `from`, in steps of `step`) such that it and every point before it passes `visible`;
    /// the first step's point when none does. Following a path that bends round a corner, a
    /// point a fixed distance ahead cuts the corner; the farthest one still in sight does not.
    pub fn visible_lookahead_point(
        &self,
        from: Vec2,
        lookahead: f64,
        step: f64,
        mut visible: impl FnMut(Vec2) -> bool,
    ) -> Vec2 {
        let steps = (lookahead / step).ceil().max(1.0) as usize;
        let mut best = None;
        for k in 1..=steps {
            let q = self.lookahead_point(from, (k as f64 * step).min(lookahead));
            if !visible(q) {
                break;
            }
            best = Some(q);
        }
        best.unwrap_or_else(|| self.lookahead_point(from, step.min(lookahead)))
    }

    /// Length of the path from the point nearest to `from` to its end (m).
    pub fn remaining_length(&self, from: Vec2) -> f64 {
        let start = self.nearest_index(from);
        from.distance(self.path[start])
            + self.path[start..]
                .windows(2)
                .map(|w| w[0].distance(w[1]))
                .sum::<f64>()
    }

    fn nearest_index(&self, from: Vec2) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (k, p) in self.path.iter().enumerate() {
            let d = p.distance(from);
            if d < best.0 {
                best = (d, k);
            }
        }
        best.1
    }
}

/// Cells whose centre is this many cells closer than the floor radius to an obstacle are still
/// passable (see `LocalPlanner::plan`).
const LETHAL_TOLERANCE: f64 = 0.25;

/// Extra step cost right at the clear radius (decreasing linearly to 0 at `inflation` beyond it).
const INFLATION_COST: f64 = 4.0;

/// The local grid with its search memory; one per running SetTarget.
#[derive(Clone, Debug, Default)]
pub struct LocalPlanner {
    n: usize,
    clear: Vec<f32>,
    g: Vec<f32>,
    parent: Vec<u32>,
    closed: Vec<bool>,
    /// Half-cell marks of the obstacle points already drawn in (thinning).
    seen: Vec<bool>,
    heap: BinaryHeap<(Reverse<u32>, Reverse<u32>)>,
    /// How the grid of the last plan was laid and judged (see [`LocalPlanner::route_cost`]).
    frame: Option<Frame>,
}

/// Where the last plan's grid lay and what it counted as lethal and costly.
#[derive(Clone, Copy, Debug)]
struct Frame {
    corner: Vec2,
    n: usize,
    res: f64,
    robot: Vec2,
    floor: f64,
    escape: f64,
    reach: f64,
    inflation: f64,
}

impl LocalPlanner {
    pub fn new() -> Self {
        Self::default()
    }

    /// Plans from the robot at `pose` (map frame) towards `target`, with obstacle points the map
    /// does not know (map frame: the current scan's and recently seen ones).
    pub fn plan(
        &mut self,
        ctx: &BehaviourContext,
        pose: Pose2,
        points: &[Vec2],
        target: Vec2,
    ) -> Option<LocalPlan> {
        let cfg = &ctx.config().local;
        let dwa = &ctx.config().dwa;
        let res = cfg.resolution;
        let n = (cfg.size / res).round() as usize;
        self.resize(n);
        let half = n as f64 * res / 2.0;
        let corner = pose.position() - Vec2::new(half, half);
        let centre =
            |i: usize| corner + Vec2::new((i % n) as f64 + 0.5, (i / n) as f64 + 0.5) * res;
        let to_index = |p: Vec2| -> Option<usize> {
            let (fx, fy) = (
                ((p.x - corner.x) / res).floor(),
                ((p.y - corner.y) / res).floor(),
            );
            (fx >= 0.0 && fy >= 0.0 && fx < n as f64 && fy < n as f64)
                .then(|| fy as usize * n + fx as usize)
        };

        // Clearance of every cell: the map's, lowered by the obstacle points. Each point lowers
        // the cells within `reach` of it to their exact distance from it (farther cells keep the
        // map's value: beyond `reach` a point changes neither lethality nor cost). Points are
        // thinned to one per half cell first, so a box seen for seconds costs what its outline
        // costs. Exact distances matter: rounding points to cells would narrow every gap beside
        // a box by up to a cell's half-diagonal on each side.
        let map = ctx.clearance();
        for (i, c) in self.clear.iter_mut().enumerate() {
            *c = map.at(centre(i)) as f32;
        }
        let floor = dwa.floor_radius();
        let r_eff = dwa.clear_radius();
        let reach = r_eff + cfg.inflation;
        let rc = (reach / res).ceil() as i64;
        let fine = 2 * n;
        self.seen.fill(false);
        for &w in points {
            let (fx, fy) = ((w.x - corner.x) / res, (w.y - corner.y) / res);
            let lo = -(rc as f64);
            let hi = (n as i64 + rc) as f64;
            if !(fx >= lo && fy >= lo && fx < hi && fy < hi) {
                continue; // too far off the grid to matter (or not finite)
            }
            let (hx, hy) = ((2.0 * fx).floor(), (2.0 * fy).floor());
            if hx >= 0.0 && hy >= 0.0 && hx < fine as f64 && hy < fine as f64 {
                let h = hy as usize * fine + hx as usize;
                if self.seen[h] {
                    continue;
                }
                self.seen[h] = true;
            }
            let (cx, cy) = (fx.floor() as i64, fy.floor() as i64);
            for y in (cy - rc).max(0)..=(cy + rc).min(n as i64 - 1) {
                let dy = (y as f64 + 0.5 - fy) * res;
                for x in (cx - rc).max(0)..=(cx + rc).min(n as i64 - 1) {
                    let dx = (x as f64 + 0.5 - fx) * res;
                    let d = (dx * dx + dy * dy).sqrt() as f32;
                    let k = y as usize * n + x as usize;
                    if d < self.clear[k] {
                        self.clear[k] = d;
                    }
                }
            }
        }

        let start = to_index(pose.position())?;
        let c0 = self.clear[start] as f64;
        // A cell is lethal closer to an obstacle than the dynamic window's floor (footprint plus
        // half the margin): narrower passages the robot cannot take. Between the floor and the
        // clear radius it is passable at a high cost, so a 0.8 m door (0.4 m from the centre line
        // to either jamb) is passable on a 0.1 m grid while wider ways are preferred. Near the
        // start the robot may already be inside the margin: it may leave, not go deeper.
        let escape = (floor.min(c0) - 0.05).max(0.0);
        // Cell centres are a cell apart, so a gap whose band of centre positions that keep the
        // floor is narrower than a cell may have no centre in it at all, depending on where the
        // grid falls (it moves with the robot): the gap beside a box opened and closed from one
        // plan to the next, and the robot turned back and forth in front of it. A quarter cell of
        // tolerance keeps every gap with a band of half a cell open; the dynamic window still
        // keeps the exact floor.
        let floor = floor - LETHAL_TOLERANCE * res;
        self.frame = Some(Frame {
            corner,
            n,
            res,
            robot: pose.position(),
            floor,
            escape,
            reach,
            inflation: cfg.inflation,
        });
        // (Squared distances: no square roots in the search loop.)
        let lethal = |k: usize, d2_start: f64| {
            let c = self.clear[k] as f64;
            if d2_start < 0.25 {
                c < escape
            } else {
                c < floor
            }
        };
        // The goal: the target's cell, or where the segment to it leaves the grid.
        let goal_point = clip_to_square(pose.position(), target, corner, n as f64 * res - 1e-6);
        let mut goal = to_index(goal_point)?;
        // A goal inside an obstacle would make A* search the whole grid: aim at the free cell
        // nearest to it instead (the search still records the cell closest to the target).
        if self.clear[goal] < floor as f32 {
            let (gx0, gy0) = ((goal % n) as i64, (goal / n) as i64);
            let mut found = None;
            'rings: for ring in 1..(n as i64 / 4) {
                for dy in -ring..=ring {
                    for dx in -ring..=ring {
                        if dx.abs() != ring && dy.abs() != ring {
                            continue;
                        }
                        let (x, y) = (gx0 + dx, gy0 + dy);
                        if x >= 0 && y >= 0 && x < n as i64 && y < n as i64 {
                            let k = y as usize * n + x as usize;
                            if self.clear[k] >= floor as f32 {
                                found = Some(k);
                                break 'rings;
                            }
                        }
                    }
                }
            }
            goal = found.unwrap_or(goal);
        }
        let (gx, gy) = ((goal % n) as f64, (goal / n) as f64);
        let h = |k: usize| -> f64 {
            let (dx, dy) = (((k % n) as f64 - gx).abs(), ((k / n) as f64 - gy).abs());
            (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)) * res
        };

        self.g.fill(f32::INFINITY);
        self.closed.fill(false);
        self.heap.clear();
        self.g[start] = 0.0;
        self.parent[start] = start as u32;
        self.heap
            .push((Reverse(key(h(start))), Reverse(start as u32)));
        let mut best = ((centre(start) - target).norm_squared(), start);
        const STEPS: [(i64, i64, f64); 8] = [
            (1, 0, 1.0),
            (-1, 0, 1.0),
            (0, 1, 1.0),
            (0, -1, 1.0),
            (1, 1, std::f64::consts::SQRT_2),
            (-1, 1, std::f64::consts::SQRT_2),
            (1, -1, std::f64::consts::SQRT_2),
            (-1, -1, std::f64::consts::SQRT_2),
        ];
        let robot = pose.position();
        while let Some((_, Reverse(k))) = self.heap.pop() {
            let k = k as usize;
            if self.closed[k] {
                continue;
            }
            self.closed[k] = true;
            let dk = (centre(k) - target).norm_squared();
            if dk < best.0 - 1e-9 {
                best = (dk, k);
            }
            if k == goal {
                break;
            }
            let (x, y) = ((k % n) as i64, (k / n) as i64);
            for &(dx, dy, len) in &STEPS {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= n as i64 || ny >= n as i64 {
                    continue;
                }
                let m = ny as usize * n + nx as usize;
                if self.closed[m] || lethal(m, (centre(m) - robot).norm_squared()) {
                    continue;
                }
                let c = self.clear[m] as f64;
                let penalty = if c < reach {
                    INFLATION_COST * (reach - c) / cfg.inflation.max(1e-9)
                } else {
                    0.0
                };
                let ng = self.g[k] as f64 + len * res * (1.0 + penalty);
                if ng < self.g[m] as f64 {
                    self.g[m] = ng as f32;
                    self.parent[m] = k as u32;
                    self.heap.push((Reverse(key(ng + h(m))), Reverse(m as u32)));
                }
            }
        }
        let end = if self.closed[goal] { goal } else { best.1 };
        let mut cells = vec![end];
        let mut k = end;
        while k != start {
            k = self.parent[k] as usize;
            cells.push(k);
        }
        cells.reverse();
        let mut path: Vec<Vec2> = cells.iter().map(|&k| centre(k)).collect();
        path[0] = robot;
        let length = path.windows(2).map(|w| w[0].distance(w[1])).sum();
        let end_distance = if to_index(target) == Some(end) {
            0.0
        } else {
            centre(end).distance(target)
        };
        Some(LocalPlan {
            path,
            length,
            end_distance,
        })
    }

    /// What following `path` (from its point nearest the robot) costs on the grid of the last
    /// [`plan`](Self::plan), as its search counts it — each step's length times one plus the
    /// inflation penalty — plus the straight distance to `target` from where the path ends or
    /// leaves the grid; `None` when it crosses a cell the last plan found lethal, or there was no
    /// plan. It lets a caller compare the route it follows with a new plan on the same grid.
    pub fn route_cost(&self, path: &[Vec2], target: Vec2) -> Option<f64> {
        let f = self.frame?;
        let start = path
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.distance(f.robot).total_cmp(&b.1.distance(f.robot)))?
            .0;
        let mut cost = 0.0;
        let mut last = f.robot;
        for &q in &path[start..] {
            let (fx, fy) = (
                ((q.x - f.corner.x) / f.res).floor(),
                ((q.y - f.corner.y) / f.res).floor(),
            );
            if !(fx >= 0.0 && fy >= 0.0 && fx < f.n as f64 && fy < f.n as f64) {
                break;
            }
            let c = self.clear[fy as usize * f.n + fx as usize] as f64;
            let lethal = if (q - f.robot).norm_squared() < 0.25 {
                c < f.escape
            } else {
                c < f.floor
            };
            if lethal {
                return None;
            }
            let penalty = if c < f.reach {
                INFLATION_COST * (f.reach - c) / f.inflation.max(1e-9)
            } else {
                0.0
            };
            cost += last.distance(q) * (1.0 + penalty);
            last = q;
        }
        Some(cost + last.distance(target))
    }

    fn resize(&mut self, n: usize) {
        if self.n != n {
            self.n = n;
            self.clear = vec![0.0; n * n];
            self.g = vec![0.0; n * n];
            self.parent = vec![0; n * n];
            self.closed = vec![false; n * n];
            self.seen = vec![false; 4 * n * n];
        }
    }
}

/// Non-negative f64 → u32 key with the same order (f32 bits of a positive float order as ints).
fn key(f: f64) -> u32 {
    (f.max(0.0) as f32).to_bits()
}

/// `to` if it lies in the square `[corner, corner + side]²`, else the point where the segment from
/// `from` (inside) to `to` leaves it.
fn clip_to_square(from: Vec2, to: Vec2, corner: Vec2, side: f64) -> Vec2 {
    let d = to - from;
    let mut t: f64 = 1.0;
    for (p, dp, lo) in [(from.x, d.x, corner.x), (from.y, d.y, corner.y)] {
        let hi = lo + side;
        if dp > 0.0 && p + dp > hi {
            t = t.min((hi - p) / dp);
        } else if dp < 0.0 && p + dp < lo {
            t = t.min((lo - p) / dp);
        }
    }
    if t >= 1.0 { to } else { from + d * t }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BehaviourConfig;
    use appeal_map::{Cell, Occupancy, OccupancyGrid};

    /// Two rooms side by side (each 4 m × 4 m at 0.05 m) joined by a 1 m door at y ∈ [0.5, 1.5]
    /// in the wall x = 4.
    fn two_rooms() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(160, 80, 0.05, Pose2::IDENTITY, Occupancy::Free);
        for x in 0..160 {
            g.set(Cell::new(x, 0), Occupancy::Occupied);
            g.set(Cell::new(x, 79), Occupancy::Occupied);
        }
        for y in 0..80 {
            g.set(Cell::new(0, y), Occupancy::Occupied);
            g.set(Cell::new(159, y), Occupancy::Occupied);
            if !(10..30).contains(&y) {
                g.set(Cell::new(80, y), Occupancy::Occupied);
            }
        }
        g
    }

    #[test]
    fn finds_the_door_round_the_wall() {
        let g = two_rooms();
        let ctx = BehaviourContext::new(&g, BehaviourConfig::default()).unwrap();
        let mut lp = LocalPlanner::new();
        let pose = Pose2::new(2.5, 3.0, 0.0);
        let target = Vec2::new(5.0, 3.0);
        let plan = lp.plan(&ctx, pose, &[], target).unwrap();
        assert_eq!(plan.end_distance, 0.0);
        // The path must pass through the door.
        assert!(
            plan.path
                .iter()
                .any(|p| (p.x - 4.0).abs() < 0.1 && p.y > 0.6 && p.y < 1.4)
        );
        assert!(plan.length > 4.0, "{}", plan.length);
        // Its first metre already bends down towards the door.
        let h = plan.lookahead_point(pose.position(), 1.0);
        assert!(h.y < 2.6, "{h:?}");
    }

    #[test]
    fn a_shut_door_gives_the_closest_reachable_cell() {
        let mut g = two_rooms();
        for y in 10..30 {
            g.set(Cell::new(80, y), Occupancy::Occupied);
        }
        let ctx = BehaviourContext::new(&g, BehaviourConfig::default()).unwrap();
        let mut lp = LocalPlanner::new();
        let plan = lp
            .plan(&ctx, Pose2::new(2.5, 3.0, 0.0), &[], Vec2::new(5.5, 3.0))
            .unwrap();
        assert!(plan.end_distance > 1.5, "{plan:?}");
        let end = *plan.path.last().unwrap();
        assert!(end.x < 4.0 - 0.3);
    }

    #[test]
    fn scan_points_block_cells() {
        let g = two_rooms();
        let ctx = BehaviourContext::new(&g, BehaviourConfig::default()).unwrap();
        let mut lp = LocalPlanner::new();
        // A wall of new points across the door, seen from (3, 1) facing +x.
        let pose = Pose2::new(3.0, 1.0, 0.0);
        let pts: Vec<Vec2> = (0..=20)
            .map(|k| pose.transform_point(Vec2::new(1.0, -0.5 + k as f64 * 0.05)))
            .collect();
        let open = lp.plan(&ctx, pose, &[], Vec2::new(5.5, 1.0)).unwrap();
        assert_eq!(open.end_distance, 0.0);
        let shut = lp.plan(&ctx, pose, &pts, Vec2::new(5.5, 1.0)).unwrap();
        assert!(shut.end_distance > 1.0, "{shut:?}");
    }

    #[test]
    fn route_cost_counts_a_route_on_the_new_grid_and_shuts_a_blocked_one() {
        let g = two_rooms();
        let ctx = BehaviourContext::new(&g, BehaviourConfig::default()).unwrap();
        let mut lp = LocalPlanner::new();
        let pose = Pose2::new(2.5, 3.0, 0.0);
        let target = Vec2::new(5.0, 3.0);
        let plan = lp.plan(&ctx, pose, &[], target).unwrap();
        // On its own grid a route costs at least its length.
        let cost = lp.route_cost(&plan.path, target).unwrap();
        assert!(cost >= plan.length - 1e-9, "{cost} < {}", plan.length);
        // Planned again from a little further on (the grid moved), the old route still counts.
        let on = Pose2::new(2.8, 2.6, 0.0);
        lp.plan(&ctx, on, &[], target).unwrap();
        assert!(lp.route_cost(&plan.path, target).is_some());
        // With the door shut by new points, the old route through it is shut.
        let pts: Vec<Vec2> = (0..=20)
            .map(|k| Vec2::new(4.0, 0.5 + k as f64 * 0.05))
            .collect();
        lp.plan(&ctx, on, &pts, target).unwrap();
        assert_eq!(lp.route_cost(&plan.path, target), None);
    }

    #[test]
    fn clip_keeps_inside_and_cuts_outside() {
        let c = Vec2::new(0.0, 0.0);
        assert_eq!(
            clip_to_square(Vec2::new(1.0, 1.0), Vec2::new(2.0, 2.0), c, 3.0),
            Vec2::new(2.0, 2.0)
        );
        let p = clip_to_square(Vec2::new(1.5, 1.5), Vec2::new(7.5, 1.5), c, 3.0);
        assert!((p.x - 3.0).abs() < 1e-12 && (p.y - 1.5).abs() < 1e-12);
    }
}
