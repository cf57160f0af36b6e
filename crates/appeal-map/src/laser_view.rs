//! Where a laser would see the map: the share of directions from a cell in which a beam meets
//! mapped structure within the laser's range.
//!
//! Monte Carlo localization corrects odometry by matching the scan against the map; a scan with
//! few echoes corrects little, and one with none corrects nothing (Roy, Burgard, Fox & Thrun,
//! "Coastal navigation", 1999: the robot's uncertainty grows where its sensors see nothing, so it
//! should keep to where they do). A map whose outside reads free (a SLAM map saved with a
//! `free_thresh` that turns the unknown grey into free) has whole fields of such cells: a goal
//! there, or a path through them, sends the robot where it drifts without noticing, until it
//! meets the map's edge. [`view_share`] says how much a robot at a cell would see, so that goals
//! can be kept to, and paths drawn towards, where it sees enough.
//!
//! The measure: `rays` evenly spaced directions over the full circle (the robot's heading there is
//! not known in advance) from the cell's centre, each cast on the distance field of the occupied
//! and unknown cells (sphere tracing, as the localizer's likelihood field casts); a ray counts
//! when it meets a non-free cell within `range` metres. A ray that leaves the grid first sees
//! nothing, as the simulated laser returns no echo there. A cell farther than `range` from every
//! non-free cell is answered with one lookup.

use crate::distance::DistanceField;
use crate::{Cell, GridGeometry};

/// Directions cast per cell (10° apart).
pub const VIEW_RAYS: usize = 36;

/// Spacing of the lattice [`view_shares`] casts from, metres.
pub const VIEW_SPACING: f64 = 0.5;

/// [`VIEW_SPACING`] in cells of `resolution` metres (at least 1).
pub fn view_spacing_cells(resolution: f64) -> usize {
    (VIEW_SPACING / resolution).round().max(1.0) as usize
}

/// The least share of directions that must see mapped structure for a robot to localize at a
/// cell: from a goal with less, a 180° laser facing the open side sees less than a third of its
/// beams echo — or none — and Monte Carlo localization drifts there.
pub const MIN_VIEW_SHARE: f64 = 0.6;

/// The share (0..=1) of `rays` directions from cell `c`'s centre in which a beam meets an
/// obstacle of `field` (occupied or unknown cells) within `range` metres. 0 for `rays == 0`.
pub fn view_share(field: &DistanceField, c: Cell, range: f64, rays: usize) -> f64 {
    view_share_capped(field, c, range, rays, 1.0)
}

/// [`view_share`], but `min(share, cap)`: casting stops once `cap` of the rays have met
/// something. Where only "enough or how much less" matters (the goal spread, the coastal cost),
/// this saves most of the rays inside a building.
pub fn view_share_capped(field: &DistanceField, c: Cell, range: f64, rays: usize, cap: f64) -> f64 {
    share_with(field, c, range, &directions(rays), cap)
}

/// The unit directions of `rays` rays evenly spaced over the circle, the first along +x.
fn directions(rays: usize) -> Vec<(f64, f64)> {
    (0..rays)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / rays as f64;
            (a.cos(), a.sin())
        })
        .collect()
}

/// [`view_share_capped`] with the directions given.
fn share_with(field: &DistanceField, c: Cell, range: f64, dirs: &[(f64, f64)], cap: f64) -> f64 {
    let geo = field.geometry();
    let rays = dirs.len();
    if rays == 0 || c.x >= geo.width || c.y >= geo.height {
        return 0.0;
    }
    let t_max = range / geo.resolution;
    let d0 = field.cells(c) as f64;
    if d0 <= 0.0 {
        return cap.min(1.0);
    }
    // The nearest obstacle is out of range: no ray can see one.
    if d0 > t_max + 1.0 {
        return 0.0;
    }
    let (ox, oy) = (c.x as f64, c.y as f64);
    let enough = (cap.clamp(0.0, 1.0) * rays as f64).ceil() as usize;
    let mut hits = 0;
    for &(dx, dy) in dirs {
        if hits >= enough {
            break;
        }
        hits += usize::from(cast(field, geo, ox, oy, dx, dy, t_max));
    }
    (hits as f64 / rays as f64).min(cap)
}

/// [`view_share`] for every cell, sampled every `spacing` cells (≥ 1) along both axes and
/// interpolated bilinearly in between: the share changes over metres (the laser's range), so a
/// lattice of half a metre describes it while costing a hundredth of casting from every cell of
/// a 0.05 m map. Each sample is [`view_share_capped`] at `cap` (1: exact). Row-major, one value
/// per cell.
pub fn view_shares(
    field: &DistanceField,
    range: f64,
    rays: usize,
    spacing: usize,
    cap: f64,
) -> Vec<f32> {
    let geo = field.geometry();
    let (w, h) = (geo.width, geo.height);
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let l = Lattice::new(w, h, spacing);
    let dirs = directions(rays);
    let mut samples = vec![0f32; l.nx * l.ny];
    for j in 0..l.ny {
        for i in 0..l.nx {
            let c = Cell::new(l.at(i, w), l.at(j, h));
            samples[j * l.nx + i] = share_with(field, c, range, &dirs, cap) as f32;
        }
    }
    // The same arithmetic as `Lattice::interpolate`, with the spans of each column computed once.
    let columns: Vec<(usize, usize, f32)> = (0..w).map(|x| l.span(x, w, l.nx)).collect();
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        let (j, j1, ty) = l.span(y, h, l.ny);
        let (r0, r1) = (&samples[j * l.nx..][..l.nx], &samples[j1 * l.nx..][..l.nx]);
        for (o, &(i, i1, tx)) in out[y * w..][..w].iter_mut().zip(&columns) {
            let top = r0[i] + (r0[i1] - r0[i]) * tx;
            let bottom = r1[i] + (r1[i1] - r1[i]) * tx;
            *o = top + (bottom - top) * ty;
        }
    }
    out
}

/// What [`view_shares`] gives for cell `c`, casting from only the four lattice points around it
/// (to check a few goals as the goal spread and the planner see them).
pub fn view_share_sampled(
    field: &DistanceField,
    c: Cell,
    range: f64,
    rays: usize,
    spacing: usize,
    cap: f64,
) -> f64 {
    let geo = field.geometry();
    let (w, h) = (geo.width, geo.height);
    if c.x >= w || c.y >= h {
        return 0.0;
    }
    let l = Lattice::new(w, h, spacing);
    let share = |i: usize, j: usize| {
        view_share_capped(field, Cell::new(l.at(i, w), l.at(j, h)), range, rays, cap) as f32
    };
    l.interpolate(c.x, c.y, share) as f64
}

/// The sampling lattice of a `w × h` grid (both ≥ 1): points every `b` cells and on the last row
/// and column.
struct Lattice {
    w: usize,
    h: usize,
    b: usize,
    nx: usize,
    ny: usize,
}

impl Lattice {
    fn new(w: usize, h: usize, spacing: usize) -> Self {
        let b = spacing.max(1);
        let (nx, ny) = ((w - 1).div_ceil(b) + 1, (h - 1).div_ceil(b) + 1);
        Lattice { w, h, b, nx, ny }
    }

    /// The cell coordinate of lattice index `i` along an axis of `n` cells.
    fn at(&self, i: usize, n: usize) -> usize {
        (i * self.b).min(n - 1)
    }

    /// The lattice indices below and above coordinate `v` and the weight of the upper one.
    fn span(&self, v: usize, n: usize, count: usize) -> (usize, usize, f32) {
        let i = v / self.b;
        let i1 = (i + 1).min(count - 1);
        let t = if i1 > i {
            (v - self.at(i, n)) as f32 / (self.at(i1, n) - self.at(i, n)) as f32
        } else {
            0.0
        };
        (i, i1, t)
    }

    /// Bilinear interpolation at cell `(x, y)` of the lattice values `v(i, j)`.
    fn interpolate(&self, x: usize, y: usize, v: impl Fn(usize, usize) -> f32) -> f32 {
        let (i, i1, tx) = self.span(x, self.w, self.nx);
        let (j, j1, ty) = self.span(y, self.h, self.ny);
        let top = v(i, j) + (v(i1, j) - v(i, j)) * tx;
        let bottom = v(i, j1) + (v(i1, j1) - v(i, j1)) * tx;
        top + (bottom - top) * ty
    }
}

/// Whether a ray from `(ox, oy)` (cell units, cell centres at integers) along unit `(dx, dy)`
/// meets an obstacle cell within `t_max` cells before leaving the grid.
fn cast(
    field: &DistanceField,
    geo: &GridGeometry,
    ox: f64,
    oy: f64,
    dx: f64,
    dy: f64,
    t_max: f64,
) -> bool {
    // A point of a cell is within √2/2 of its centre and an obstacle cell reaches √2/2 towards
    // it, so a step of the centre distance less √2 never passes an obstacle.
    const SLACK: f32 = std::f32::consts::SQRT_2;
    let mut t = 0.0;
    while t <= t_max {
        // The nearest cell centre: truncating a non-negative value floors it, without the libm
        // call `round` costs.
        let (x, y) = (ox + dx * t + 0.5, oy + dy * t + 0.5);
        if x < 0.0 || y < 0.0 || x >= geo.width as f64 || y >= geo.height as f64 {
            return false;
        }
        let d = field.cells(Cell::new(x as usize, y as usize));
        if d <= 0.0 {
            return true;
        }
        t += (d - SLACK).max(0.5) as f64;
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distance::Obstacles;
    use crate::{Occupancy, OccupancyGrid};
    use appeal_core::Pose2;

    /// A 4 m × 4 m walled room in the middle of 30 m × 30 m of free space, 0.1 m cells.
    fn room_in_a_field() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(300, 300, 0.1, Pose2::IDENTITY, Occupancy::Free);
        for k in 130..=170 {
            for (x, y) in [(k, 130), (k, 170), (130, k), (170, k)] {
                g.set(Cell::new(x, y), Occupancy::Occupied);
            }
        }
        g
    }

    #[test]
    fn inside_a_room_everything_is_seen_far_outside_nothing() {
        let g = room_in_a_field();
        let f = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        assert_eq!(view_share(&f, Cell::new(150, 150), 8.0, VIEW_RAYS), 1.0);
        assert_eq!(view_share(&f, Cell::new(140, 160), 8.0, VIEW_RAYS), 1.0);
        // 10 m from the room's nearest wall: out of an 8 m laser's range.
        assert_eq!(view_share(&f, Cell::new(270, 150), 8.0, VIEW_RAYS), 0.0);
        assert_eq!(view_share(&f, Cell::new(10, 10), 8.0, VIEW_RAYS), 0.0);
        // On a wall cell.
        assert_eq!(view_share(&f, Cell::new(130, 150), 8.0, VIEW_RAYS), 1.0);
    }

    #[test]
    fn beside_the_outer_wall_the_room_fills_the_angle_it_subtends() {
        let g = room_in_a_field();
        let f = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        // 1 m outside the room's east wall, level with its middle: the 4 m wall subtends
        // 2·atan(2 / 1) ≈ 127° of the 360°.
        let s = view_share(&f, Cell::new(180, 150), 8.0, VIEW_RAYS);
        let expected = 2.0 * (2.0f64).atan() / std::f64::consts::TAU;
        assert!((s - expected).abs() < 0.04, "{s} vs {expected}");
        assert!(s < MIN_VIEW_SHARE);
        // 5 m out: about 44°; a laser of 4 m range sees nothing of it.
        let far = view_share(&f, Cell::new(220, 150), 8.0, VIEW_RAYS);
        assert!((far - 2.0 * (0.4f64).atan() / std::f64::consts::TAU).abs() < 0.04);
        assert_eq!(view_share(&f, Cell::new(220, 150), 4.0, VIEW_RAYS), 0.0);
    }

    #[test]
    fn the_lattice_agrees_with_casting_from_every_cell() {
        let g = room_in_a_field();
        let f = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        let all = view_shares(&f, 8.0, VIEW_RAYS, 5, 1.0);
        assert_eq!(all.len(), 300 * 300);
        let geo = *g.geometry();
        let mut worst = 0f64;
        for i in (0..geo.len()).step_by(7) {
            // Within a lattice diagonal of a wall the samples may lie on its other side, where
            // the share jumps: the lattice blurs walls by that much.
            if f.metres(geo.cell(i)) < 1.0 {
                continue;
            }
            let exact = view_share(&f, geo.cell(i), 8.0, VIEW_RAYS);
            worst = worst.max((exact - all[i] as f64).abs());
        }
        // Half a metre between samples; the share changes little over that away from walls.
        assert!(worst < 0.1, "{worst}");
        // Lattice points are exact, the last row and column included.
        for c in [
            Cell::new(0, 0),
            Cell::new(150, 150),
            Cell::new(299, 299),
            Cell::new(185, 299),
        ] {
            let exact = view_share(&f, c, 8.0, VIEW_RAYS) as f32;
            assert_eq!(all[geo.index(c)], exact, "{c:?}");
        }
        // A few cells checked alone give what the whole grid gives.
        for c in [
            Cell::new(181, 150),
            Cell::new(3, 297),
            Cell::new(299, 1),
            Cell::new(222, 133),
        ] {
            let one = view_share_sampled(&f, c, 8.0, VIEW_RAYS, 5, 1.0);
            assert_eq!(one, all[geo.index(c)] as f64, "{c:?}");
        }
        assert_eq!(
            view_shares(&f, 8.0, VIEW_RAYS, 1, 1.0)[geo.index(Cell::new(181, 150))],
            { view_share(&f, Cell::new(181, 150), 8.0, VIEW_RAYS) as f32 }
        );
    }

    #[test]
    fn a_capped_share_stops_at_the_cap() {
        let g = room_in_a_field();
        let f = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        for c in [
            Cell::new(150, 150),
            Cell::new(180, 150),
            Cell::new(220, 150),
        ] {
            let exact = view_share(&f, c, 8.0, VIEW_RAYS);
            let capped = view_share_capped(&f, c, 8.0, VIEW_RAYS, 0.6);
            assert_eq!(capped, exact.min(0.6), "{c:?}");
        }
        assert_eq!(
            view_share_capped(&f, Cell::new(130, 150), 8.0, VIEW_RAYS, 0.6),
            0.6
        );
    }

    #[test]
    fn rays_leaving_the_grid_see_nothing() {
        // A wall along the west edge only; the other edges are open.
        let mut g = OccupancyGrid::filled(40, 40, 0.1, Pose2::IDENTITY, Occupancy::Free);
        for y in 0..40 {
            g.set(Cell::new(0, y), Occupancy::Occupied);
        }
        let f = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        // In the middle of the 4 m square, 2 m from the wall: the rays within 45° of west meet
        // it, the others leave the grid first.
        let s = view_share(&f, Cell::new(20, 20), 8.0, VIEW_RAYS);
        assert!((s - 0.25).abs() < 0.04, "{s}");
        assert_eq!(view_share(&f, Cell::new(20, 20), 8.0, 0), 0.0);
        assert_eq!(view_share(&f, Cell::new(99, 20), 8.0, VIEW_RAYS), 0.0);
    }
}
