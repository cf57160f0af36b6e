//! Variants of a map, for testing that navigation holds on maps nobody tuned for.
//!
//! A navigation stack tuned on one clean, axis-aligned map at 5 cm can fail on the maps real
//! buildings come with: recorded with the robot starting askew (the building at an odd angle),
//! built at 0.1 m, walls drawn grey (unknown) rather than black, laser rays leaking through glass
//! and open doors. Each of these is a plain function from a grid to a grid, so that a test can
//! make them from any map it has:
//!
//! - [`rotate`]: the content turned about the map's centre;
//! - [`resample`]: another resolution, thin walls kept closed;
//! - [`grey_walls`]: every occupied cell unknown;
//! - [`spikes`]: one-cell rays of free space through walls, as SLAM leaves them.
//!
//! `appeal map variant` applies them in that order. All are deterministic; [`spikes`] takes a
//! seed.

use appeal_core::{Pose2, Vec2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::distance::{DistanceField, Obstacles};
use crate::goals::clearance;
use crate::mapserver::DEFAULT_MAX_CELLS;
use crate::{Cell, GridGeometry, MapError, Occupancy, OccupancyGrid, UNKNOWN};

/// The longest spike, metres. Laser scanners of SLAM robots see 8–30 m; rays through a glass wall
/// leave free space several metres into what the map otherwise calls unknown.
pub const SPIKE_MAX_LENGTH_M: f64 = 8.0;

/// A spike starts where a robot could have stood: at least this far (metres) from occupied and
/// unknown cells and the map's edge.
pub const SPIKE_START_CLEARANCE_M: f64 = 0.3;

/// The grid's content rotated by `angle` radians (counter-clockwise in the map frame) about the
/// map's centre, into a grid just large enough to hold it.
///
/// Each new cell takes the value of the old cell under its centre turned back by `angle`
/// (nearest neighbour, so values are copied, never blended); new cells outside the old grid are
/// unknown. The world meaning is kept: the new grid has the old origin's yaw and is placed so that
/// the old map's centre stays where it was, the building itself now turned by `angle` — as a map
/// recorded with the robot starting askew.
pub fn rotate(grid: &OccupancyGrid, angle: f64) -> Result<OccupancyGrid, MapError> {
    if !angle.is_finite() {
        return Err(bad("rotate", "angle", angle, "a finite angle"));
    }
    let g = *grid.geometry();
    let (sin, cos) = angle.sin_cos();
    let (w, h) = (g.width as f64, g.height as f64);
    // The rotated bounding box; the tolerance keeps 90° (cos ≈ 6e-17) from growing a cell.
    let size = |a: f64| (a - 1e-9).ceil().max(1.0);
    let (nw, nh) = new_size(
        "rotate",
        size(w * cos.abs() + h * sin.abs()),
        size(w * sin.abs() + h * cos.abs()),
    )?;
    let (cx, cy) = (w / 2.0, h / 2.0);
    let (ncx, ncy) = (nw as f64 / 2.0, nh as f64 / 2.0);
    let mut data = vec![UNKNOWN; nw * nh];
    for j in 0..nh {
        let dy = j as f64 + 0.5 - ncy;
        for i in 0..nw {
            let dx = i as f64 + 0.5 - ncx;
            // The inverse rotation of the new cell's centre, in old cells.
            let sx = (cx + cos * dx + sin * dy).floor();
            let sy = (cy - sin * dx + cos * dy).floor();
            if sx >= 0.0 && sy >= 0.0 && sx < w && sy < h {
                data[j * nw + i] = grid.value(Cell::new(sx as usize, sy as usize));
            }
        }
    }
    // The old centre in the world, minus the new grid's centre along the (unchanged) grid axes.
    let r = g.resolution;
    let centre = g.grid_to_world(Vec2::new(cx * r, cy * r));
    let offset = Pose2::new(0.0, 0.0, g.origin.theta).transform_point(Vec2::new(ncx * r, ncy * r));
    let geometry = GridGeometry {
        width: nw,
        height: nh,
        resolution: r,
        origin: Pose2::new(centre.x - offset.x, centre.y - offset.y, g.origin.theta),
    };
    Ok(OccupancyGrid::from_ros(geometry, data).expect("values copied from a valid grid"))
}

/// The grid at another `resolution` (metres per cell), same origin, covering at least the old
/// extent.
///
/// Each new cell gathers the old cells whose centres lie in it (for a finer resolution, when none
/// does, the old cell under its centre). It is **occupied if any of them is occupied**, else
/// **free if most of them are free**, else unknown. Why not the plain majority: a wall one cell
/// thick at 5 cm would vanish at 0.1 m and the robot would plan through it; any occupied cell
/// keeps it closed, as in maps built at 0.1 m (the Intel lab's walls are 1–3 cells). Why not
/// "unknown if any is unknown": SLAM maps have unknown specks along every wall and in every
/// doorway, and letting them win would close the doors.
pub fn resample(grid: &OccupancyGrid, resolution: f64) -> Result<OccupancyGrid, MapError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(bad(
            "resample",
            "resolution",
            resolution,
            "a positive number of metres per cell",
        ));
    }
    let g = *grid.geometry();
    let ratio = resolution / g.resolution;
    let size = |old: usize| (old as f64 / ratio - 1e-9).ceil().max(1.0);
    let (nw, nh) = new_size("resample", size(g.width), size(g.height))?;
    let cols = spans(nw, g.width, ratio);
    let rows = spans(nh, g.height, ratio);
    let mut data = vec![UNKNOWN; nw * nh];
    for (j, &(y0, y1)) in rows.iter().enumerate() {
        for (i, &(x0, x1)) in cols.iter().enumerate() {
            let (mut free, mut occupied, mut total) = (0usize, false, 0usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    match grid.get(Cell::new(x, y)) {
                        Occupancy::Occupied => occupied = true,
                        Occupancy::Free => free += 1,
                        Occupancy::Unknown => {}
                    }
                    total += 1;
                }
            }
            data[j * nw + i] = if occupied {
                crate::OCCUPIED
            } else if total > 0 && 2 * free > total {
                crate::FREE
            } else {
                UNKNOWN
            };
        }
    }
    let geometry = GridGeometry {
        width: nw,
        height: nh,
        resolution,
        ..g
    };
    Ok(OccupancyGrid::from_ros(geometry, data).expect("a valid resolution and values"))
}

/// For each of `new` cells along an axis, the range of the `old` cells whose centres lie in it;
/// `ratio` is new cell size over old. A new cell with no old centre (finer resolution) takes the
/// old cell under its own centre; past the old extent the range is empty (unknown).
fn spans(new: usize, old: usize, ratio: f64) -> Vec<(usize, usize)> {
    // Old cell k's centre k + 0.5 lies in new cell i when i·ratio ≤ k + 0.5 < (i + 1)·ratio.
    let first = |i: usize| ((i as f64 * ratio - 0.5).ceil().max(0.0) as usize).min(old);
    (0..new)
        .map(|i| {
            let (a, b) = (first(i), first(i + 1));
            if a < b {
                (a, b)
            } else {
                let k = ((i as f64 + 0.5) * ratio).floor() as usize;
                if k < old { (k, k + 1) } else { (old, old) }
            }
        })
        .collect()
}

/// Every occupied cell unknown: walls drawn grey, as in ipa_office and gdc_3ne, where a third of
/// the wall pixels lie between the thresholds. A planner that only avoids occupied cells, or a
/// localizer that only matches them, fails here.
pub fn grey_walls(grid: &OccupancyGrid) -> OccupancyGrid {
    let data = grid
        .data()
        .iter()
        .map(|&v| if v == crate::OCCUPIED { UNKNOWN } else { v })
        .collect();
    OccupancyGrid::from_ros(*grid.geometry(), data).expect("same geometry, valid values")
}

/// `n` laser-ray spikes as SLAM leaves them: each from a random free cell with
/// [`SPIKE_START_CLEARANCE_M`] of room, in a random direction, a ray one cell wide, 4 to 8 m long
/// ([`SPIKE_MAX_LENGTH_M`]), made free all along — through walls (a one-cell hole) and on into
/// unknown space — and cut at the map's edge. The same grid, `n` and `seed` give the same map.
///
/// Errors when `n > 0` and no free cell has the room to start a spike.
pub fn spikes(grid: &OccupancyGrid, n: usize, seed: u64) -> Result<OccupancyGrid, MapError> {
    let mut out = grid.clone();
    if n == 0 {
        return Ok(out);
    }
    let geo = *grid.geometry();
    let field = DistanceField::from_grid(grid, Obstacles::OccupiedOrUnknown);
    let starts: Vec<usize> = (0..geo.len())
        .filter(|&i| {
            let c = geo.cell(i);
            grid.is_free(c) && clearance(&field, c) >= SPIKE_START_CLEARANCE_M
        })
        .collect();
    if starts.is_empty() {
        return Err(MapError::SpikeNoStart {
            clearance: SPIKE_START_CLEARANCE_M,
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Capped: a (pathologically) tiny resolution must not make the length range infinite; the
    // map's edge ends every ray long before.
    let max_cells = (SPIKE_MAX_LENGTH_M / geo.resolution).min(1e9);
    for _ in 0..n {
        let start = geo.cell(starts[rng.random_range(0..starts.len() as u64) as usize]);
        let heading = rng.random_range(0.0..std::f64::consts::TAU);
        let length = rng.random_range(0.5 * max_cells..=max_cells);
        // One cell per step along the major axis (a DDA line): one cell wide, 8-connected.
        let (dx, dy) = (heading.cos(), heading.sin());
        let steps = length * dx.abs().max(dy.abs());
        let (sx, sy) = (dx / dx.abs().max(dy.abs()), dy / dx.abs().max(dy.abs()));
        let (x0, y0) = (start.x as f64 + 0.5, start.y as f64 + 0.5);
        for k in 0..=(steps as usize) {
            let (x, y) = ((x0 + sx * k as f64).floor(), (y0 + sy * k as f64).floor());
            if !geo.contains(x as i64, y as i64) {
                break;
            }
            out.set(Cell::new(x as usize, y as usize), Occupancy::Free);
        }
    }
    Ok(out)
}

fn bad(
    operation: &'static str,
    field: &'static str,
    value: f64,
    expected: &'static str,
) -> MapError {
    MapError::VariantParam {
        operation,
        field,
        value,
        expected,
    }
}

/// The new grid's size in cells, refusing more cells than a map may have (the loader's limit):
/// a typo like `--resolution 0.0005` would otherwise ask for gigabytes.
fn new_size(operation: &'static str, width: f64, height: f64) -> Result<(usize, usize), MapError> {
    if width * height <= DEFAULT_MAX_CELLS as f64 {
        Ok((width as usize, height as usize))
    } else {
        Err(MapError::VariantTooLarge {
            operation,
            width,
            height,
            limit: DEFAULT_MAX_CELLS,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ascii::parse_ascii_map;
    use std::f64::consts::FRAC_PI_2;

    /// A 4 m × 3 m room (one-cell walls at 0.05 m) in a 6 m × 5 m map of unknown.
    fn room() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(
            120,
            100,
            0.05,
            Pose2::new(1.0, -2.0, 0.0),
            Occupancy::Unknown,
        );
        for y in 20..80 {
            for x in 20..100 {
                let wall = y == 20 || y == 79 || x == 20 || x == 99;
                let o = if wall {
                    Occupancy::Occupied
                } else {
                    Occupancy::Free
                };
                g.set(Cell::new(x, y), o);
            }
        }
        g
    }

    /// Free cells 8-connected to the one at `from`.
    fn region(grid: &OccupancyGrid, from: Vec2) -> usize {
        let c = grid.to_cell(from).unwrap();
        let seen = crate::goals::flood_fill(grid, c, |c| grid.is_free(c));
        seen.iter().filter(|&&s| s).count()
    }

    #[test]
    fn rotating_by_90_degrees_transposes_and_mirrors() {
        let m = parse_ascii_map("resolution 0.5\n#..?\n.#..\n..##\n", "small").unwrap();
        let g = &m.grid;
        let r = rotate(g, FRAC_PI_2).unwrap();
        assert_eq!((r.width(), r.height()), (g.height(), g.width()));
        for j in 0..r.height() {
            for i in 0..r.width() {
                // Counter-clockwise: new (i, j) is old (j, h − 1 − i).
                let old = g.value(Cell::new(j, g.height() - 1 - i));
                assert_eq!(r.value(Cell::new(i, j)), old, "({i}, {j})");
            }
        }
        // Four quarter turns are the identity, and the centre stays where it was.
        let mut back = g.clone();
        for _ in 0..4 {
            back = rotate(&back, FRAC_PI_2).unwrap();
        }
        assert_eq!(back.data(), g.data());
        assert!((back.origin().x - g.origin().x).abs() < 1e-9);
        assert!((back.origin().y - g.origin().y).abs() < 1e-9);
    }

    #[test]
    fn rotation_keeps_the_centre_and_the_cell_counts_roughly() {
        let g = room();
        let r = rotate(&g, 30f64.to_radians()).unwrap();
        let (lo, hi) = g.geometry().world_bounds();
        let (rlo, rhi) = r.geometry().world_bounds();
        let mid = |a: Vec2, b: Vec2| Vec2::new((a.x + b.x) / 2.0, (a.y + b.y) / 2.0);
        assert!((mid(lo, hi) - mid(rlo, rhi)).norm() < 1e-9);
        assert_eq!(r.origin().theta, 0.0);
        // 6 × 5 m turned by 30°: 6·cos + 5·sin = 7.70 m wide, 6·sin + 5·cos = 7.33 m high.
        assert_eq!((r.width(), r.height()), (154, 147));
        let (a, b) = (g.counts(), r.counts());
        let near = |x: usize, y: usize| (x as f64 - y as f64).abs() < 0.02 * x as f64;
        assert!(near(a.free, b.free), "{a:?} {b:?}");
        assert!(b.unknown > a.unknown);
        // A point of the room turned about the centre is still in the room.
        let centre = mid(lo, hi);
        let p = Vec2::new(3.0, 0.0);
        let d = p - centre;
        let (s, c) = 30f64.to_radians().sin_cos();
        let q = centre + Vec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
        assert_eq!(g.at_world(p), Occupancy::Free);
        assert_eq!(r.at_world(q), Occupancy::Free);
        assert!(rotate(&g, f64::NAN).is_err());
    }

    #[test]
    fn resampling_keeps_a_one_cell_wall_closed() {
        let g = room();
        for res in [0.1, 0.15, 0.2] {
            let r = resample(&g, res).unwrap();
            assert!((r.width() as f64 * res) >= 6.0 - 1e-9, "{res}");
            assert_eq!(r.origin(), g.origin());
            // Inside the room, one region; outside it, none: the walls held.
            let inside = region(&r, Vec2::new(3.0, 0.5));
            let n = r.counts().free;
            assert_eq!(inside, n, "{res}: every free cell is in the room");
            assert!(r.counts().occupied > 0);
        }
        // Twice as coarse: a quarter of the cells, the free interior about a quarter as many.
        let r = resample(&g, 0.1).unwrap();
        assert_eq!((r.width(), r.height()), (60, 50));
        assert_eq!(r.counts().free, 38 * 28);
        // Finer: every cell is split in four, the counts follow.
        let f = resample(&g, 0.025).unwrap();
        let (a, b) = (g.counts(), f.counts());
        assert_eq!(
            (b.free, b.occupied, b.unknown),
            (4 * a.free, 4 * a.occupied, 4 * a.unknown)
        );
        for bad in [-1.0, 0.0, f64::NAN] {
            let e = resample(&g, bad).unwrap_err();
            assert!(e.to_string().contains("resolution"), "{e}");
        }
        assert!(matches!(
            resample(&g, 1e-9),
            Err(MapError::VariantTooLarge { .. })
        ));
    }

    #[test]
    fn majority_free_and_unknown_specks_do_not_close_doors() {
        // A 2×2 block with one unknown speck stays free; half unknown is unknown.
        let m = parse_ascii_map("resolution 0.05\n.?..\n..??\n", "specks").unwrap();
        let r = resample(&m.grid, 0.1).unwrap();
        assert_eq!(r.get(Cell::new(0, 0)), Occupancy::Free);
        assert_eq!(r.get(Cell::new(1, 0)), Occupancy::Unknown);
    }

    #[test]
    fn grey_walls_leave_no_occupied_cell() {
        let g = room();
        let grey = grey_walls(&g);
        let (a, b) = (g.counts(), grey.counts());
        assert_eq!(b.occupied, 0);
        assert_eq!(b.free, a.free);
        assert_eq!(b.unknown, a.unknown + a.occupied);
    }

    #[test]
    fn spikes_are_deterministic_and_reach_outside() {
        let g = room();
        let a = spikes(&g, 5, 11).unwrap();
        assert_eq!(a, spikes(&g, 5, 11).unwrap());
        assert_ne!(a, spikes(&g, 5, 12).unwrap());
        assert_eq!(spikes(&g, 0, 11).unwrap(), g);
        // Free cells appear outside the room (x 1.0 + 20·0.05 = 2 m … 6 m, y −1 … 2 m).
        let outside = (0..a.geometry().len())
            .map(|i| a.geometry().cell(i))
            .filter(|&c| {
                let p = a.to_world(c);
                let in_room = (2.0..6.0).contains(&p.x) && (-1.0..2.0).contains(&p.y);
                a.is_free(c) && !in_room
            })
            .count();
        assert!(outside > 0);
        assert!(a.counts().occupied < g.counts().occupied, "holes punched");
        let closed = parse_ascii_map("resolution 0.1\n###\n#.#\n###\n", "closet").unwrap();
        let e = spikes(&closed.grid, 1, 1).unwrap_err();
        assert!(matches!(e, MapError::SpikeNoStart { .. }), "{e:?}");
    }
}
