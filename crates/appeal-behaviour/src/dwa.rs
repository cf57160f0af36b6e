//! The dynamic window approach (Fox, Burgard, Thrun 1997).
//!
//! Each decision searches the velocity space directly:
//!
//! 1. **Dynamic window** — the velocities reachable within `window_interval` from the measured
//!    velocity under the acceleration limits, cut out of the tabulated lattice
//!    ([`ArcTable`](crate::arcs::ArcTable)) and capped by the speed limit the caller sets (the
//!    target-precision limit of SetTarget).
//! 2. **Admissible velocities** — those from which the robot can still stop before the nearest
//!    obstacle on its arc: `dist(v, ω) ≥ v·Δt + v² / 2a`, where Δt is the control period (the robot
//!    keeps going until the next decision). `dist` is the arc length to the first contact of the
//!    robot's disc (radius + margin) with an obstacle: against the map by sphere tracing the
//!    distance field along the tabulated arc points, against new scan points analytically.
//! 3. **Objective** — `σ(α·heading + β·dist + γ·velocity)`: heading is `1 − |θ|/π` for the angle θ
//!    between the robot's heading and the heading point, seen from the pose the robot reaches after
//!    one window interval and full braking; dist is the arc's obstacle distance capped at the
//!    horizon; velocity is v. Each term is normalised by its largest value among the admissible
//!    velocities of the window; σ is a 3 × 3 binomial smoothing over the window, with inadmissible
//!    velocities counting zero.
//!
//! Differences from the paper, and why: the robot is a circle with a differential drive, so
//! turning on the spot is always admissible and the ω-part of the braking condition is dropped;
//! a velocity with v = 0 gets the clearance of the best moving arc of the window (it goes
//! nowhere, and must not outscore every way on in a narrow gap); inside the margin of any
//! obstacle, map or scan, the floor radius holds for all of them.

use crate::context::BehaviourContext;
use crate::fastmath;
use crate::scan_points::{ScanObstacles, ScanPoint};
use appeal_core::{LaserScan, Pose2, Twist, Vec2};
use std::f64::consts::PI;

/// Where every arc of one decision starts: the grid-frame pose with its cosine and sine, the
/// contact thresholds (against the map, and the most any new point gets), and the first arc
/// point worth a lookup.
#[derive(Clone, Copy, Debug)]
struct ArcStart {
    pg: Pose2,
    pc: f64,
    ps: f64,
    thr_map: f64,
    thr_points: f64,
    first: usize,
}

/// Fraction of the free distance a sphere-tracing step may jump.
const JUMP: f64 = 0.9;

/// What one decision found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DwaDecision {
    /// The velocity to command; [`Twist::STOP`] when nothing is admissible.
    pub command: Twist,
    /// How many velocities the window held.
    pub window: usize,
    /// How many of them were admissible.
    pub admissible: usize,
    /// How many admissible ones move the robot (v > 0): none means it can only turn on the spot.
    pub advancing: usize,
    /// Obstacle distance along the chosen arc (m), capped at the horizon.
    pub clearance: f64,
    /// Largest obstacle distance of any moving (v > 0) velocity in the window (m): near zero means
    /// the robot cannot move anywhere from here.
    pub best_clearance: f64,
}

impl DwaDecision {
    /// True when no velocity that moves the robot forward was admissible.
    pub fn cannot_advance(&self) -> bool {
        self.command.v <= 0.0 && self.best_clearance < 1e-9
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Sample {
    v: f64,
    w: f64,
    dist: f64,
    heading: f64,
    admissible: bool,
    score: f64,
}

/// The dynamic window with its scratch memory; one per running task.
#[derive(Clone, Debug, Default)]
pub struct DynamicWindow {
    obstacles: ScanObstacles,
    samples: Vec<Sample>,
    smoothed: Vec<f64>,
    /// The way ahead leads through a passage narrower than twice the clear radius (see
    /// [`narrow_ahead`](Self::narrow_ahead)).
    narrow: bool,
}

impl DynamicWindow {
    pub fn new() -> Self {
        Self::default()
    }

    /// Tells the window whether the way ahead (the local plan) leads through a passage narrower
    /// than twice the clear radius. Then, while no new scan point is within reach (a passage of
    /// the map alone), the floor radius holds for the map even while the robot is still outside
    /// every margin: with the clear radius, each arc into such a
    /// passage meets its threshold within the first step, nothing that moves is admissible, and
    /// the robot stands in front of a passage it fits through (the regression test is in
    /// `tests/reliability.rs`, on the Intel lab map).
    pub fn narrow_ahead(&mut self, narrow: bool) {
        self.narrow = narrow;
    }

    /// The new (map-unexplained) scan points of the last [`sense`](Self::sense).
    pub fn obstacles(&self) -> &ScanObstacles {
        &self.obstacles
    }

    /// How far scan points matter to the window: the horizon plus the clear radius.
    pub fn reach(ctx: &BehaviourContext) -> f64 {
        let c = &ctx.config().dwa;
        c.horizon + c.clear_radius() + 0.1
    }

    /// Takes in the current scan at `pose` (map frame), keeping new points within `reach`
    /// (at least [`DynamicWindow::reach`]).
    pub fn sense(&mut self, ctx: &BehaviourContext, pose: Pose2, scan: &LaserScan, reach: f64) {
        self.obstacles
            .update(ctx, pose, scan, reach.max(Self::reach(ctx)));
    }

    /// Chooses a velocity that heads for `heading_point` (map frame) at no more than
    /// `speed_limit`, given the robot's `pose` and measured `velocity`. Uses the scan of the last
    /// [`sense`](Self::sense).
    pub fn decide(
        &mut self,
        ctx: &BehaviourContext,
        pose: Pose2,
        velocity: Twist,
        heading_point: Vec2,
        speed_limit: f64,
    ) -> DwaDecision {
        let c = &ctx.config().dwa;
        let arcs = ctx.arcs();
        let (dv, dw) = (arcs.dv(), arcs.dw());
        let (nv, nw) = (arcs.nv() as i64, arcs.nw() as i64);
        let t = c.window_interval;

        // 1. The window, in lattice indices.
        let v = velocity.v.max(0.0);
        let top = (speed_limit.max(0.0) / dv + 1e-9).floor() as i64;
        let mut i_lo = (((v - c.acc_speed * t) / dv) - 1e-9).ceil().max(0.0) as i64;
        let mut i_hi = ((((v + c.acc_speed * t) / dv) + 1e-9).floor() as i64)
            .min(nv)
            .min(top);
        i_lo = i_lo.min(nv);
        if i_hi < i_lo {
            i_hi = i_lo; // cannot slow down to the limit in one window: brake as hard as possible
        }
        let w = velocity.omega;
        let mut j_lo = ((((w - c.acc_turn * t) / dw) - 1e-9).ceil() as i64).max(-nw);
        let mut j_hi = ((((w + c.acc_turn * t) / dw) + 1e-9).floor() as i64).min(nw);
        if j_lo > j_hi {
            let j = ((w / dw).round() as i64).clamp(-nw, nw);
            (j_lo, j_hi) = (j, j);
        }
        let cols = (j_hi - j_lo + 1) as usize;

        // Per-decision geometry.
        let map = ctx.clearance();
        let pg = map.pose_to_grid(pose);
        let (ps, pc) = pg.theta.sin_cos();
        let c0 = map.at_grid(Vec2::new(pg.x, pg.y));
        // Already inside the margin (pushed there, or the map is off): arcs may not get closer.
        // Inside the margin of a box, the wall across the gap gets the floor as well
        // (`contact_threshold_among`): the gap the local planner found stays open to the arcs.
        let nearest_point = self
            .obstacles
            .points()
            .first()
            .map_or(f64::INFINITY, |p| p.range);
        let nearest = nearest_point.min(c0);
        // A narrow passage of the map alone: with something new (a box, a person) near, the rules
        // for being inside its margin already decide.
        let map_passage = self.narrow && nearest_point >= c.horizon + c.clear_radius();
        let shared = if map_passage {
            c.floor_radius()
        } else {
            nearest
        };
        let thr_map = c.contact_threshold_among(c0, shared.min(nearest));
        let first = (((c0 - thr_map) * JUMP / ctx.arcs().step()).min(1e6) as usize).max(1);
        let from = ArcStart {
            pg,
            pc,
            ps,
            thr_map,
            thr_points: c.contact_threshold_among(f64::INFINITY, nearest),
            first,
        };
        let target = pose.inverse_transform_point(heading_point);
        let horizon = c.horizon;
        let latency = c.control_period;

        // 2. Distances, admissibility, raw terms.
        self.samples.clear();
        let (mut max_h, mut max_d, mut max_v) = (0.0f64, 0.0f64, 0.0f64);
        let mut best_clearance = 0.0f64;
        for i in i_lo..=i_hi {
            for j in j_lo..=j_hi {
                let (sv, sw) = arcs.velocity(i as usize, j);
                let dist = if i == 0 {
                    horizon
                } else {
                    let d = self.arc_distance(ctx, &from, i as usize, j);
                    best_clearance = best_clearance.max(d);
                    d
                };
                let admissible =
                    dist >= horizon || sv * latency + sv * sv / (2.0 * c.acc_speed) <= dist;
                let p = arcs.predicted(i as usize, j);
                let (dx, dy) = (target.x - p.x, target.y - p.y);
                let hx = p.cos * dx + p.sin * dy;
                let hy = -p.sin * dx + p.cos * dy;
                let heading = 1.0 - fastmath::atan2(hy, hx).abs() / PI;
                if admissible {
                    max_h = max_h.max(heading);
                    if i > 0 {
                        max_d = max_d.max(dist);
                    }
                    max_v = max_v.max(sv);
                }
                self.samples.push(Sample {
                    v: sv,
                    w: sw,
                    dist,
                    heading,
                    admissible,
                    score: 0.0,
                });
            }
        }
        let window = self.samples.len();
        // Turning on the spot goes nowhere, so it has no contact of its own; it gets the clearance
        // of the best arc that moves, not the horizon. With the horizon, standing still outscored
        // every arc in a narrow gap (where all arcs meet an obstacle within a short way) and the
        // robot stood beside a box until the watchdog called it stuck.
        if i_lo == 0 {
            for s in self.samples.iter_mut().filter(|s| s.v <= 0.0) {
                s.dist = best_clearance;
            }
            max_d = max_d.max(best_clearance);
        }

        // 3. Objective, normalised over the admissible part of the window.
        let nh = if max_h > 0.0 {
            c.heading_weight / max_h
        } else {
            0.0
        };
        let nd = if max_d > 0.0 {
            c.clearance_weight / max_d
        } else {
            0.0
        };
        let nvel = if max_v > 0.0 {
            c.velocity_weight / max_v
        } else {
            0.0
        };
        let (mut admissible, mut advancing) = (0, 0);
        for s in &mut self.samples {
            if s.admissible {
                admissible += 1;
                advancing += usize::from(s.v > 0.0);
                s.score = nh * s.heading + nd * s.dist + nvel * s.v;
            }
        }
        if admissible == 0 {
            return DwaDecision {
                command: Twist::STOP,
                window,
                admissible,
                advancing,
                clearance: 0.0,
                best_clearance,
            };
        }
        let scores: &[f64] = if c.smoothing {
            self.smooth(cols);
            &self.smoothed
        } else {
            self.smoothed.clear();
            self.smoothed.extend(self.samples.iter().map(|s| s.score));
            &self.smoothed
        };
        let mut best = usize::MAX;
        for (k, s) in self.samples.iter().enumerate() {
            if s.admissible && (best == usize::MAX || scores[k] > scores[best]) {
                best = k;
            }
        }
        let s = self.samples[best];
        DwaDecision {
            command: Twist::new(s.v, s.w),
            window,
            admissible,
            advancing,
            clearance: s.dist.min(horizon),
            best_clearance,
        }
    }

    /// 3 × 3 binomial smoothing of the scores over the window grid (`cols` ω-columns per v-row);
    /// inadmissible cells count zero, cells outside the window are left out of the weights.
    fn smooth(&mut self, cols: usize) {
        const K: [f64; 3] = [1.0, 2.0, 1.0];
        let rows = self.samples.len() / cols;
        self.smoothed.clear();
        for r in 0..rows {
            for col in 0..cols {
                let (mut sum, mut wsum) = (0.0, 0.0);
                for (dr, kr) in K.iter().enumerate() {
                    let rr = r as i64 + dr as i64 - 1;
                    if rr < 0 || rr >= rows as i64 {
                        continue;
                    }
                    for (dc, kc) in K.iter().enumerate() {
                        let cc = col as i64 + dc as i64 - 1;
                        if cc < 0 || cc >= cols as i64 {
                            continue;
                        }
                        let s = &self.samples[rr as usize * cols + cc as usize];
                        let k = kr * kc;
                        wsum += k;
                        if s.admissible {
                            sum += k * s.score;
                        }
                    }
                }
                self.smoothed.push(sum / wsum);
            }
        }
    }

    /// Arc length (m) to the first contact on the arc of lattice point (i ≥ 1, j), from `from`,
    /// capped at the horizon.
    fn arc_distance(&self, ctx: &BehaviourContext, from: &ArcStart, i: usize, j: i64) -> f64 {
        let ArcStart {
            pg,
            pc,
            ps,
            thr_map,
            thr_points,
            first,
        } = *from;
        let arcs = ctx.arcs();
        let map = ctx.clearance();
        let horizon = ctx.config().dwa.horizon;
        let ds = arcs.step();
        let pts = arcs.arc(i, j.unsigned_abs() as usize);
        let sign = if j < 0 { -1.0 } else { 1.0 };
        // Map: sphere tracing. Away from obstacles the interpolated field changes by about one
        // metre per metre (up to √2 within a cell of an obstacle, where the threshold already
        // stops the trace), so a jump covers 0.9 of the free distance. Every arc starts with the
        // same free disc around the robot: skip it without a lookup.
        let mut best = horizon;
        let mut m = first;
        while m < pts.len() {
            let (x, y) = (pts[m][0] as f64, sign * pts[m][1] as f64);
            let g = Vec2::new(pg.x + pc * x - ps * y, pg.y + ps * x + pc * y);
            let cl = map.at_grid(g);
            if cl < thr_map {
                best = (m - 1) as f64 * ds;
                break;
            }
            let jump = ((cl - thr_map) * JUMP / ds).min(1e6) as usize;
            m += jump.max(1);
        }
        // New scan points, nearest first: one whose range is beyond best + the largest threshold
        // any point gets cannot be met earlier on the arc, nor can any after it.
        let (v, w) = arcs.velocity(i, j);
        let kappa = w / v;
        let dwa = &ctx.config().dwa;
        for p in self.obstacles.points() {
            if p.range - thr_points >= best {
                break;
            }
            // = contact_threshold_among(p.range, nearest)
            let thr = thr_points.min(dwa.contact_threshold(p.range));
            if let Some(s) = point_contact(kappa, p, thr) {
                best = best.min(s);
            }
        }
        best
    }
}

/// Arc length at which a disc of radius `thr` moving on the arc of curvature `kappa` from the
/// origin along +x first touches point `p` (robot frame); `None` when it never does (in the
/// first turn).
pub fn point_contact(kappa: f64, p: &ScanPoint, thr: f64) -> Option<f64> {
    // Right turns are mirrored into left turns.
    let (k, y) = if kappa < 0.0 {
        (-kappa, -p.y)
    } else {
        (kappa, p.y)
    };
    let x = p.x;
    if k < 1e-9 {
        if y.abs() >= thr || x < 0.0 {
            return None;
        }
        return Some((x - (thr * thr - y * y).sqrt()).max(0.0));
    }
    let r = 1.0 / k;
    let (qx, qy) = (x, y - r);
    let rho = (qx * qx + qy * qy).sqrt();
    if (rho - r).abs() >= thr {
        return None;
    }
    // The robot's centre is at angle t (from the start, counter-clockwise) at q(t) = r(sin t, −cos t).
    let tp = qx.atan2(-qy);
    let cos_d = ((r * r + rho * rho - thr * thr) / (2.0 * r * rho)).clamp(-1.0, 1.0);
    let d = cos_d.acos();
    let mut a = tp - d;
    if a < 0.0 {
        if tp + d > 0.0 {
            return Some(0.0); // touching already
        }
        a += 2.0 * PI;
    }
    Some(r * a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BehaviourConfig;
    use appeal_map::{Cell, Occupancy, OccupancyGrid};

    /// A corridor 2 m wide (y ∈ [1, 3]) and 10 m long at 0.05 m, closed at both ends.
    fn corridor() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(200, 80, 0.05, Pose2::IDENTITY, Occupancy::Occupied);
        for x in 1..199 {
            for y in 20..60 {
                g.set(Cell::new(x, y), Occupancy::Free);
            }
        }
        g
    }

    fn ctx(g: &OccupancyGrid) -> BehaviourContext {
        let mut c = BehaviourConfig::default();
        c.dwa = c.dwa.limited_to(0.75, 100f64.to_radians());
        BehaviourContext::new(g, c).unwrap()
    }

    fn empty_scan() -> LaserScan {
        LaserScan {
            angle_min: -PI / 2.0,
            angle_increment: PI / 180.0,
            range_max: 8.0,
            ranges: vec![8.0; 181],
        }
    }

    #[test]
    fn point_contact_straight_and_curved() {
        let p = ScanPoint {
            x: 2.0,
            y: 0.0,
            range: 2.0,
        };
        assert!((point_contact(0.0, &p, 0.35).unwrap() - 1.65).abs() < 1e-12);
        let side = ScanPoint {
            x: 2.0,
            y: 0.5,
            range: 2.0f64.hypot(0.5),
        };
        assert_eq!(point_contact(0.0, &side, 0.35), None);
        // A point on a left circle of radius 1 at a quarter turn: (1, 1).
        let q = ScanPoint {
            x: 1.0,
            y: 1.0,
            range: 2f64.sqrt(),
        };
        let s = point_contact(1.0, &q, 0.3).unwrap();
        // The centre is at angle π/2 − δ with cos δ = (1 + 1 − 0.09)/2.
        let expected = PI / 2.0 - (1.91f64 / 2.0).acos();
        assert!((s - expected).abs() < 1e-9, "{s} vs {expected}");
        // Mirror: a right turn meets (1, −1) at the same arc length.
        let m = ScanPoint {
            x: 1.0,
            y: -1.0,
            range: 2f64.sqrt(),
        };
        assert!((point_contact(-1.0, &m, 0.3).unwrap() - expected).abs() < 1e-9);
        assert_eq!(point_contact(-1.0, &q, 0.3), None);
    }

    #[test]
    fn drives_fast_down_a_free_corridor() {
        let g = corridor();
        let ctx = ctx(&g);
        let mut dwa = DynamicWindow::new();
        let pose = Pose2::new(2.0, 2.0, 0.0);
        dwa.sense(&ctx, pose, &empty_scan(), 0.0);
        let d = dwa.decide(&ctx, pose, Twist::new(0.5, 0.0), Vec2::new(9.0, 2.0), 10.0);
        assert!(d.command.v > 0.5, "{d:?}");
        assert!(d.command.omega.abs() < 0.06, "{d:?}");
        assert_eq!(d.admissible, d.window);
    }

    #[test]
    fn brakes_for_the_end_wall_and_for_a_new_obstacle() {
        let g = corridor();
        let ctx = ctx(&g);
        let mut dwa = DynamicWindow::new();
        // 0.75 m before the end wall (face at x = 9.95) at 0.6 m/s: straight-on arcs, which meet
        // it after 0.4 m, are inadmissible (stopping takes 0.06 + 0.36 m).
        let pose = Pose2::new(9.2, 2.0, 0.0);
        dwa.sense(&ctx, pose, &empty_scan(), 0.0);
        let d = dwa.decide(&ctx, pose, Twist::new(0.6, 0.0), Vec2::new(12.0, 2.0), 10.0);
        assert!(d.command.v < 0.6, "{d:?}");
        assert!(d.admissible < d.window);
        // A box 0.8 m ahead in mid-corridor, seen by the laser only.
        let pose = Pose2::new(4.0, 2.0, 0.0);
        let mut scan = empty_scan();
        for k in 85..=95 {
            let a = scan.angle(k);
            scan.ranges[k] = 0.8 / a.cos();
        }
        dwa.sense(&ctx, pose, &scan, 0.0);
        assert!(!dwa.obstacles().points().is_empty());
        let d = dwa.decide(&ctx, pose, Twist::new(0.6, 0.0), Vec2::new(9.0, 2.0), 10.0);
        assert!(d.command.v < 0.6 || d.command.omega.abs() > 0.1, "{d:?}");
        assert!(d.clearance > 0.0);
    }

    #[test]
    fn speed_limit_caps_the_window() {
        let g = corridor();
        let ctx = ctx(&g);
        let mut dwa = DynamicWindow::new();
        let pose = Pose2::new(2.0, 2.0, 0.0);
        dwa.sense(&ctx, pose, &empty_scan(), 0.0);
        let d = dwa.decide(&ctx, pose, Twist::new(0.3, 0.0), Vec2::new(9.0, 2.0), 0.2);
        assert!(d.command.v <= 0.2 + 1e-9, "{d:?}");
        // Faster than the limit and unable to reach it within one window: brake hardest.
        let d = dwa.decide(&ctx, pose, Twist::new(0.7, 0.0), Vec2::new(9.0, 2.0), 0.1);
        assert!(d.command.v <= 0.7 - 0.1 + 1e-9, "{d:?}");
    }

    /// Stress, office 4: stopped in the gap between a box (seen by the laser, 0.31 m above the
    /// robot's centre) and the corridor wall (0.42 m below), turned slightly towards the wall.
    /// Every arc meets an obstacle within a short way there, and when turning on the spot
    /// counted the whole horizon as its clearance, standing still outscored every way on and the
    /// robot stood beside the box until the watchdog called it stuck. (The wall also kept the
    /// clear radius, while the box was already inside the margin, closing the gap to most arcs.)
    #[test]
    fn moves_on_when_stopped_in_a_narrow_gap_beside_a_box() {
        let g = corridor();
        let ctx = ctx(&g);
        let mut dwa = DynamicWindow::new();
        let pose = Pose2::new(4.0, 1.42, -0.1);
        let mut scan = empty_scan();
        for k in 0..scan.ranges.len() {
            let phi = pose.theta + scan.angle(k);
            if phi.sin() > 0.05 {
                let r = (1.73 - pose.y) / phi.sin();
                let x = pose.x + r * phi.cos();
                if (3.5..=5.5).contains(&x) {
                    scan.ranges[k] = r;
                }
            }
        }
        dwa.sense(&ctx, pose, &scan, 0.0);
        assert!(dwa.obstacles().points()[0].range < 0.32);
        let d = dwa.decide(&ctx, pose, Twist::STOP, Vec2::new(9.0, 1.45), 10.0);
        assert!(d.advancing > 0, "{d:?}");
        assert!(d.command.v > 0.0, "{d:?}");
    }

    #[test]
    fn turns_towards_a_point_behind() {
        let g = corridor();
        let ctx = ctx(&g);
        let mut dwa = DynamicWindow::new();
        let pose = Pose2::new(5.0, 2.0, 0.0);
        dwa.sense(&ctx, pose, &empty_scan(), 0.0);
        let d = dwa.decide(&ctx, pose, Twist::STOP, Vec2::new(5.0, 2.8), 10.0);
        assert!(d.command.omega > 0.0, "{d:?}");
    }
}
