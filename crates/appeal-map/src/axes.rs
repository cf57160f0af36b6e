//! The main axes of an environment: its dominant wall orientations.
//!
//! Buildings are mostly rectilinear: walls run along two perpendicular directions. A SLAM map,
//! though, is drawn in whatever frame the robot started in, so those directions are rarely the grid
//! axes. The main-axis clearance ([`crate::clearance`]) measures free space along them, so they
//! must be found first, and robustly: real maps have noisy wall pixels, clutter, furniture and the
//! ragged free/unknown fringe of the laser's reach.
//!
//! # Method
//!
//! 1. **Samples on wall boundaries.** Every non-occupied cell with an occupied 4-neighbour is a
//!    boundary sample. (Samples sit beside the wall, not on it: a wall one cell thick has the same
//!    cells on both sides, so the gradient on the wall itself vanishes.) The same is done with the
//!    free cells' boundary, walls drawn as unknown included, and the more rectilinear of the two
//!    results is kept (see [`main_axes_with`]): usually the free/unknown fringe follows the
//!    laser's reach, not the building, but some maps draw their walls grey.
//! 2. **Gradient of the smoothed obstacle indicator.** At each sample we evaluate the derivative of
//!    a Gaussian (σ = [`AxesConfig::blur_sigma_cells`]) of the 0/1 obstacle indicator. The blur turns
//!    the staircase of a rasterised oblique wall into a smooth edge whose gradient points along the
//!    wall normal; a bare 3×3 Sobel would see only 0°, 45° and 26.6° steps.
//! 3. **Histogram folded modulo 90°.** A wall along α has its normal at α + 90°, and the
//!    perpendicular walls give α and α + 90° again, so all four wall directions of a rectilinear
//!    building fall into one bin of the normal angle modulo 90°. Samples vote with the gradient
//!    magnitude (strong, clean edges count more than corners and specks).
//! 4. **Coarse peak.** The histogram is smoothed circularly with a Gaussian
//!    (σ = [`AxesConfig::smoothing_deg`]) and its highest bin refined by the weighted circular
//!    mean (of 4θ, so that it wraps at the 90° period) of the samples within
//!    [`AxesConfig::refine_window_deg`]. Gradients of a rasterised wall are still biased towards
//!    the grid axes (a wall at 5° is a staircase of long flat steps), so this is good to a few
//!    degrees only.
//! 5. **Projection-profile refinement** (as in document deskewing): for candidate angles within
//!    the window around the coarse peak, the boundary samples are projected onto both axis normals
//!    and binned at one cell (linear splatting). Straight walls pile up in few bins when the
//!    candidate is parallel to them, so the sum of squared bin counts peaks at the true angle; the
//!    best candidate (a scan at 5 × [`AxesConfig::refine_step_deg`], then one at the step around
//!    its best) is refined by a parabola through its neighbours. This uses whole walls, metres long, instead of local gradients, and lands
//!    within a few hundredths of a degree on clean plans.
//!
//! The result, [`MainAxes`], is the first axis angle in the grid frame folded into (−45°, 45°];
//! the second axis is perpendicular to it. Its `strength` (the fraction of the vote inside the
//! refinement window) says how rectilinear the map is: about `2·window/90°` for a map without any
//! preferred direction, close to 1 for a clean floor plan.

use crate::{GridGeometry, Occupancy, OccupancyGrid};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// How [`main_axes_with`] finds the axes. The defaults suit maps of 2–10 cm per cell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AxesConfig {
    /// σ of the Gaussian that smooths the obstacle indicator before differentiation, in cells.
    /// Default 2.0.
    pub blur_sigma_cells: f64,
    /// Histogram bins over 90°. Default 360 (0.25° each).
    pub bins: usize,
    /// σ of the circular smoothing of the histogram, in degrees. Default 1.0.
    pub smoothing_deg: f64,
    /// Half-width of the window around the coarse peak (for its circular mean and for the
    /// projection refinement), in degrees. Default 4.
    pub refine_window_deg: f64,
    /// Step of the projection refinement's fine candidate angles, degrees (the rough scan uses
    /// 12.5× this); 0 skips the refinement. Default 0.02.
    pub refine_step_deg: f64,
    /// At most this many boundary samples vote (an evenly strided subset of them beyond).
    /// Default 150 000 — a few hundred metres of wall at 5 cm.
    pub max_samples: usize,
}

impl Default for AxesConfig {
    fn default() -> Self {
        AxesConfig {
            blur_sigma_cells: 2.0,
            bins: 360,
            smoothing_deg: 1.0,
            refine_window_deg: 4.0,
            refine_step_deg: 0.02,
            max_samples: 150_000,
        }
    }
}

/// The two perpendicular main axes of a map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MainAxes {
    /// Angle of the first axis in the grid frame, radians, in (−π/4, π/4]. The second axis is at
    /// `angle + π/2`.
    pub angle: f64,
    /// Fraction of the boundary vote within the refinement window of the peak, in [0, 1]; 0 when
    /// the map has no boundary at all (then `angle` is 0: the grid axes).
    pub strength: f64,
    /// How many boundary samples voted.
    pub samples: usize,
}

impl MainAxes {
    /// The grid axes themselves, for maps without walls.
    pub const GRID: MainAxes = MainAxes {
        angle: 0.0,
        strength: 0.0,
        samples: 0,
    };

    /// Main axes at a given grid-frame angle (any value; folded into (−π/4, π/4]).
    pub fn at(angle: f64) -> MainAxes {
        MainAxes {
            angle: fold_quarter(angle),
            strength: 1.0,
            samples: 0,
        }
    }

    /// Both axis angles in the grid frame: `[angle, angle + π/2]`.
    pub fn grid_angles(&self) -> [f64; 2] {
        [self.angle, self.angle + FRAC_PI_2]
    }

    /// Both axis angles in the world frame (the origin's yaw added), each in (−π, π].
    pub fn world_angles(&self, geometry: &GridGeometry) -> [f64; 2] {
        self.grid_angles()
            .map(|a| appeal_core::normalize_angle(a + geometry.origin.theta))
    }

    /// True when the axes are (within 1e-6 rad, 0.00006°) the grid axes, so clearance runs are
    /// plain rows and columns on any grid up to a million cells wide.
    pub fn is_grid_aligned(&self) -> bool {
        self.angle.abs() < 1e-6
    }
}

/// Folds an angle into (−π/4, π/4] modulo π/2.
pub fn fold_quarter(angle: f64) -> f64 {
    let mut a = angle.rem_euclid(FRAC_PI_2); // [0, π/2)
    if a > FRAC_PI_4 {
        a -= FRAC_PI_2;
    }
    a
}

/// The main axes of a grid with the default [`AxesConfig`].
pub fn main_axes(grid: &OccupancyGrid) -> MainAxes {
    main_axes_with(grid, &AxesConfig::default())
}

/// The main axes of a grid.
///
/// Walls are looked for twice: as the boundary of the occupied cells, and as the boundary of the
/// free space (occupied or unknown beyond it). The one whose votes agree clearly better on a
/// direction (a quarter more `strength`) wins; on a tie, the occupied cells. Occupied cells usually are the walls; but where a map draws its
/// walls in the unknown grey (ipa office, a third of the GDC floor), a few hundred occupied
/// specks of clutter would outvote the building, while the free space's edge still runs along it.
pub fn main_axes_with(grid: &OccupancyGrid, params: &AxesConfig) -> MainAxes {
    let geo = grid.geometry();
    let data = grid.data();
    let occupied = without_specks(geo, |i| {
        OccupancyGrid::classify(data[i]) == Occupancy::Occupied
    });
    let non_free = without_specks(geo, |i| OccupancyGrid::classify(data[i]) != Occupancy::Free);
    let by_walls = peak_of(&boundary_orientations(geo, |i| occupied[i], params), params);
    let by_free_space = peak_of(&boundary_orientations(geo, |i| non_free[i], params), params);
    // The occupied cells are the walls' own pixels and usually the sharper evidence (the Stata
    // basement's walls run 0.4° off its grid-aligned unknown fringe, at the same strength): the
    // free space's edge must be clearly more rectilinear to win.
    if by_free_space.strength > FREE_SPACE_MARGIN * by_walls.strength {
        by_free_space
    } else {
        by_walls
    }
}

/// How much more rectilinear (by `strength`) the free space's edge must be than the occupied
/// cells for its axes to be taken.
const FREE_SPACE_MARGIN: f64 = 1.25;

/// Obstacle pieces shorter than this (m) are clutter, not walls.
const SPECK_METRES: f64 = 0.3;

/// The obstacle cells that belong to 8-connected pieces of at least [`SPECK_METRES`]' worth of
/// cells. A speck of one cell has its four boundary samples' normals exactly on the grid axes, so
/// a few hundred of them (SLAM noise, clutter) outvote an oblique building.
fn without_specks(geo: &GridGeometry, is_obstacle: impl Fn(usize) -> bool) -> Vec<bool> {
    let (w, h) = (geo.width, geo.height);
    let min_cells = (SPECK_METRES / geo.resolution).ceil().max(1.0) as usize;
    let mut keep: Vec<bool> = (0..w * h).map(&is_obstacle).collect();
    let mut seen = vec![false; w * h];
    let mut piece = Vec::new();
    for start in 0..w * h {
        if !keep[start] || seen[start] {
            continue;
        }
        piece.clear();
        piece.push(start);
        seen[start] = true;
        let mut k = 0;
        while k < piece.len() {
            let i = piece[k];
            k += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let n = ny as usize * w + nx as usize;
                if keep[n] && !seen[n] {
                    seen[n] = true;
                    piece.push(n);
                }
            }
        }
        if piece.len() < min_cells {
            for &i in &piece {
                keep[i] = false;
            }
        }
    }
    keep
}

/// A boundary sample: the cell centre (in cells), the normal angle modulo π/2 and its vote.
#[derive(Clone, Copy, Debug)]
struct Sample {
    x: f64,
    y: f64,
    theta: f64,
    weight: f64,
}

/// One sample for every non-obstacle cell beside an obstacle cell (an evenly strided subset of at
/// most `params.max_samples` of them).
fn boundary_orientations(
    geo: &GridGeometry,
    is_obstacle: impl Fn(usize) -> bool,
    params: &AxesConfig,
) -> Vec<Sample> {
    let (w, h) = (geo.width, geo.height);
    let mut cells: Vec<u32> = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !is_obstacle(i)
                && ((x > 0 && is_obstacle(i - 1))
                    || (x + 1 < w && is_obstacle(i + 1))
                    || (y > 0 && is_obstacle(i - w))
                    || (y + 1 < h && is_obstacle(i + w)))
            {
                cells.push(i as u32);
            }
        }
    }
    let stride = cells.len().div_ceil(params.max_samples.max(1)).max(1);
    let sigma = params.blur_sigma_cells.max(0.5);
    let r = (3.0 * sigma).ceil() as i64;
    // Derivative-of-Gaussian taps, separable: g(i) and g'(i) = −i/σ² g(i).
    let g: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let dg: Vec<f64> = (-r..=r)
        .zip(&g)
        .map(|(i, gi)| -(i as f64) / (sigma * sigma) * gi)
        .collect();
    let mut out = Vec::with_capacity(cells.len() / stride + 1);
    for &i in cells.iter().step_by(stride) {
        let i = i as usize;
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        let (mut gx, mut gy) = (0.0, 0.0);
        for (k, dy) in (-r..=r).enumerate() {
            let yy = y + dy;
            if yy < 0 || yy >= h as i64 {
                continue;
            }
            let row = yy as usize * w;
            // Row sums of the indicator weighted by g and g′ along x.
            let (mut s0, mut s1) = (0.0, 0.0);
            for (j, dx) in (-r..=r).enumerate() {
                let xx = x + dx;
                if xx >= 0 && xx < w as i64 && is_obstacle(row + xx as usize) {
                    s0 += g[j];
                    s1 += dg[j];
                }
            }
            gx += g[k] * s1;
            gy += dg[k] * s0;
        }
        let mag = gx.hypot(gy);
        if mag > 1e-9 {
            out.push(Sample {
                x: x as f64 + 0.5,
                y: y as f64 + 0.5,
                theta: gy.atan2(gx).rem_euclid(FRAC_PI_2),
                weight: mag,
            });
        }
    }
    out
}

/// The refined peak of the folded orientation histogram.
fn peak_of(samples: &[Sample], params: &AxesConfig) -> MainAxes {
    let total: f64 = samples.iter().map(|s| s.weight).sum();
    if samples.is_empty() || total <= 0.0 {
        return MainAxes::GRID;
    }
    let bins = params.bins.max(8);
    let bin_width = FRAC_PI_2 / bins as f64;
    let mut hist = vec![0.0f64; bins];
    for s in samples {
        let b = ((s.theta / bin_width) as usize).min(bins - 1);
        hist[b] += s.weight;
    }
    let sigma_bins = (params.smoothing_deg.to_radians() / bin_width).max(0.5);
    let reach = (3.0 * sigma_bins).ceil() as i64;
    let kernel: Vec<f64> = (-reach..=reach)
        .map(|k| (-((k * k) as f64) / (2.0 * sigma_bins * sigma_bins)).exp())
        .collect();
    let smoothed: Vec<f64> = (0..bins as i64)
        .map(|b| {
            kernel
                .iter()
                .enumerate()
                .map(|(j, kv)| kv * hist[(b + j as i64 - reach).rem_euclid(bins as i64) as usize])
                .sum()
        })
        .collect();
    // First maximum wins on ties: deterministic.
    let best = smoothed.iter().enumerate().fold(
        0usize,
        |best, (b, &v)| if v > smoothed[best] { b } else { best },
    );
    let peak = (best as f64 + 0.5) * bin_width;

    // Refine: circular mean of 4θ over the samples near the peak.
    let window = params.refine_window_deg.to_radians().max(bin_width);
    let (mut c, mut s, mut inside) = (0.0, 0.0, 0.0);
    for smp in samples {
        let d = fold_quarter(smp.theta - peak);
        if d.abs() <= window {
            c += smp.weight * (4.0 * smp.theta).cos();
            s += smp.weight * (4.0 * smp.theta).sin();
            inside += smp.weight;
        }
    }
    let coarse = if inside > 0.0 {
        s.atan2(c).rem_euclid(2.0 * PI) / 4.0
    } else {
        peak
    };
    let refined = if params.refine_step_deg > 0.0 {
        refine_by_projection(samples, coarse, params)
    } else {
        coarse
    };
    MainAxes {
        angle: fold_quarter(refined),
        strength: (inside / total).clamp(0.0, 1.0),
        samples: samples.len(),
    }
}

/// Step 5 of the module docs: the angle near `coarse` whose projection profiles of the samples
/// (onto both axis normals) are sharpest. A rough scan over the window at 12.5 × the step (on a
/// subset of the samples), then a fine scan at the step around its best, then a parabola through
/// the best fine score.
fn refine_by_projection(samples: &[Sample], coarse: f64, params: &AxesConfig) -> f64 {
    let all: Vec<(f64, f64, f64)> = samples.iter().map(|s| (s.x, s.y, s.weight)).collect();
    // The rough scan over the whole window needs fewer points than the fine one.
    let stride = all.len().div_ceil(ROUGH_SCAN_SAMPLES).max(1);
    let some: Vec<(f64, f64, f64)> = all.iter().step_by(stride).copied().collect();
    let step = params.refine_step_deg.to_radians();
    let window = params.refine_window_deg.to_radians();
    let (rough, _) = scan(&mut Profile::new(&some), coarse, window, 12.5 * step);
    let (fine, offset) = scan(&mut Profile::new(&all), rough, 15.0 * step, step);
    fine + offset * step
}

/// Points of the rough projection scan.
const ROUGH_SCAN_SAMPLES: usize = 30_000;

/// Scores the candidates `k · step` within `half` of `centre` (multiples of the step, so exact
/// grid alignment is a candidate); returns the best and the parabolic sub-step offset.
fn scan(profile: &mut Profile, centre: f64, half: f64, step: f64) -> (f64, f64) {
    let k0 = (centre / step).round() as i64;
    let k_max = (half / step).ceil() as i64;
    let scores: Vec<f64> = (-k_max..=k_max)
        .map(|k| profile.score((k0 + k) as f64 * step))
        .collect();
    let best = scores
        .iter()
        .enumerate()
        .fold(0usize, |b, (i, &v)| if v > scores[b] { i } else { b });
    let mut offset = 0.0;
    if best > 0 && best + 1 < scores.len() {
        let (l, m, r) = (scores[best - 1], scores[best], scores[best + 1]);
        let denom = l - 2.0 * m + r;
        if denom < 0.0 {
            offset = (0.5 * (l - r) / denom).clamp(-0.5, 0.5);
        }
    }
    ((k0 + best as i64 - k_max) as f64 * step, offset)
}

/// Sharpness of the projection profiles of a point set: Σᵢⱼ wᵢ wⱼ K(pᵢ − pⱼ) over the projections
/// onto both normals, with K a Gaussian of σ = half a cell. Computed on a histogram of quarter
/// cells (linear splatting) convolved with K, so the score does not depend on where the walls fall
/// within a bin.
struct Profile<'a> {
    pts: &'a [(f64, f64, f64)],
    reach: f64,
    hist: Vec<f64>,
    kernel: Vec<f64>,
}

const PROFILE_BINS_PER_CELL: f64 = 4.0;

impl<'a> Profile<'a> {
    fn new(pts: &'a [(f64, f64, f64)]) -> Self {
        let reach = pts.iter().fold(0.0f64, |m, p| m.max(p.0.abs() + p.1.abs())) + 2.0;
        let n = (2.0 * reach * PROFILE_BINS_PER_CELL) as usize + 2;
        let sigma = 0.5 * PROFILE_BINS_PER_CELL;
        let kernel = (-6..=6)
            .map(|k| (-(k * k) as f64 / (2.0 * sigma * sigma)).exp())
            .collect();
        Profile {
            pts,
            reach,
            hist: vec![0.0; n],
            kernel,
        }
    }

    fn score(&mut self, angle: f64) -> f64 {
        let mut score = 0.0;
        let r = (self.kernel.len() / 2) as i64;
        for normal in [angle, angle + FRAC_PI_2] {
            let (c, s) = (normal.cos(), normal.sin());
            self.hist.iter_mut().for_each(|h| *h = 0.0);
            for &(x, y, w) in self.pts {
                let p = (x * c + y * s + self.reach) * PROFILE_BINS_PER_CELL;
                let b = p.floor();
                let f = p - b;
                let b = b as usize;
                self.hist[b] += w * (1.0 - f);
                self.hist[b + 1] += w * f;
            }
            let n = self.hist.len() as i64;
            for (i, &h) in self.hist.iter().enumerate() {
                if h == 0.0 {
                    continue;
                }
                let mut conv = 0.0;
                for (j, kv) in self.kernel.iter().enumerate() {
                    let t = i as i64 + j as i64 - r;
                    if (0..n).contains(&t) {
                        conv += kv * self.hist[t as usize];
                    }
                }
                score += h * conv;
            }
        }
        score
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Cell;
    use appeal_core::Pose2;

    fn rectangle_outline(w: usize, h: usize) -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(w, h, 0.05, Pose2::IDENTITY, Occupancy::Free);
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
    fn fold_quarter_wraps_into_half_open_range() {
        assert!((fold_quarter(0.3) - 0.3).abs() < 1e-12);
        assert!((fold_quarter(0.3 + FRAC_PI_2) - 0.3).abs() < 1e-12);
        assert!((fold_quarter(-0.3 - 3.0 * FRAC_PI_2) + 0.3).abs() < 1e-12);
        assert!((fold_quarter(FRAC_PI_4) - FRAC_PI_4).abs() < 1e-12);
        assert!((fold_quarter(-FRAC_PI_4) - FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn axis_aligned_box_has_grid_axes() {
        let axes = main_axes(&rectangle_outline(60, 40));
        assert!(axes.is_grid_aligned(), "{axes:?}");
        assert!(axes.strength > 0.7, "{axes:?}");
    }

    #[test]
    fn empty_and_all_free_maps_fall_back_to_grid_axes() {
        let g = OccupancyGrid::filled(20, 20, 0.05, Pose2::IDENTITY, Occupancy::Free);
        assert_eq!(main_axes(&g), MainAxes::GRID);
        let g = OccupancyGrid::filled(0, 0, 0.05, Pose2::IDENTITY, Occupancy::Free);
        assert_eq!(main_axes(&g), MainAxes::GRID);
        let g = OccupancyGrid::filled(5, 5, 0.05, Pose2::IDENTITY, Occupancy::Occupied);
        assert_eq!(main_axes(&g), MainAxes::GRID);
    }

    #[test]
    fn world_angles_add_the_origin_yaw() {
        let geo = GridGeometry {
            width: 1,
            height: 1,
            resolution: 1.0,
            origin: Pose2::new(0.0, 0.0, 3.0),
        };
        let [a, b] = MainAxes::at(0.1).world_angles(&geo);
        assert!((a - appeal_core::normalize_angle(3.1)).abs() < 1e-12);
        assert!((b - appeal_core::normalize_angle(3.1 + FRAC_PI_2)).abs() < 1e-12);
    }
}
