//! The grid operations behind the segmentation's steps (see the parent module's docs).

use super::{NO_CLASS, PassageClass, SegmentationConfig};
use crate::distance::edt;
use crate::{GridGeometry, OccupancyGrid};

/// Step 2: which cells bound free space. Occupied and unknown cells do, except 8-connected blobs
/// of them with fewer than `min_cells` cells (speckle).
pub(super) fn blocking_mask(grid: &OccupancyGrid, min_cells: usize) -> Vec<bool> {
    let data = grid.data();
    let mut blocking: Vec<bool> = data.iter().map(|&v| v != crate::FREE).collect();
    if min_cells <= 1 {
        return blocking;
    }
    let (w, h) = (grid.width(), grid.height());
    let mut seen = vec![false; blocking.len()];
    let mut stack: Vec<u32> = Vec::new();
    let mut small: Vec<u32> = Vec::with_capacity(min_cells);
    for seed in 0..blocking.len() {
        if !blocking[seed] || seen[seed] {
            continue;
        }
        seen[seed] = true;
        stack.push(seed as u32);
        small.clear();
        let mut size = 0usize;
        while let Some(i) = stack.pop() {
            let i = i as usize;
            size += 1;
            if size < min_cells {
                small.push(i as u32);
            }
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let (nx, ny) = (x + dx, y + dy);
                    if (dx, dy) == (0, 0) || nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if blocking[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j as u32);
                    }
                }
            }
        }
        if size < min_cells {
            for &i in &small {
                blocking[i as usize] = false;
            }
        }
    }
    blocking
}

/// The distance of cell `i` to the nearest obstacle *or the map border* (a frame of obstacle
/// cells just outside the grid, which is what ends the main-axis spans too), in cells.
#[inline]
pub(super) fn bounded(geo: &GridGeometry, distance_cells: &[f32], i: usize) -> f32 {
    let (x, y) = (i % geo.width, i / geo.width);
    let border = (x + 1).min(geo.width - x).min(y + 1).min(geo.height - y) as f32;
    distance_cells[i].min(border)
}

/// The cells at least `margin_m` inside the union of the free discs wider than `threshold_m`:
/// within `T/2 − margin` of a centre `p` with `2·d(p) − 1 > T` (in cells; `d`, the distance to
/// the nearest obstacle or the map border, runs between cell centres, and the free disc ends half
/// a cell before the obstacle cell, so its free diameter is `2d − 1`).
pub fn disc_cover(
    geo: &GridGeometry,
    distance_cells: &[f32],
    threshold_m: f64,
    margin_m: f64,
) -> Vec<bool> {
    let t = threshold_m / geo.resolution;
    let centre = |i: usize| 2.0 * bounded(geo, distance_cells, i) as f64 - 1.0 > t;
    let r = 0.5 * t - margin_m / geo.resolution;
    if r < 0.0 {
        return vec![false; geo.len()];
    }
    if r <= SMALL_COVER_RADIUS {
        return small_disc_cover(geo, distance_cells, &centre, r);
    }
    let to_centre = edt(geo.width, geo.height, centre);
    to_centre.iter().map(|&d| (d as f64) <= r).collect()
}

/// Up to this radius (cells) [`disc_cover`] looks for a centre in a window around each cell
/// instead of running a distance transform to the centres.
const SMALL_COVER_RADIUS: f64 = 4.0;

/// [`disc_cover`] for a small radius: a cell is covered when a centre lies within `r` of it. A
/// cell at distance `d` from the nearest obstacle is itself a centre or, failing that, can only
/// be covered by a centre within `r`; so only cells near obstacles search their window.
fn small_disc_cover(
    geo: &GridGeometry,
    distance_cells: &[f32],
    centre: &impl Fn(usize) -> bool,
    r: f64,
) -> Vec<bool> {
    let (w, h) = (geo.width as i64, geo.height as i64);
    let ri = r.floor() as i64;
    let offsets: Vec<(i64, i64)> = (-ri..=ri)
        .flat_map(|dy| (-ri..=ri).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| ((dx * dx + dy * dy) as f64) <= r * r)
        .collect();
    (0..geo.len())
        .map(|i| {
            if distance_cells[i] == 0.0 {
                return false;
            }
            if centre(i) {
                return true;
            }
            let (x, y) = ((i % geo.width) as i64, (i / geo.width) as i64);
            offsets.iter().any(|&(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                nx >= 0 && ny >= 0 && nx < w && ny < h && centre((ny * w + nx) as usize)
            })
        })
        .collect()
}

/// Step 6: narrow cells covered by free discs wider than `narrow_max_m` become passages.
pub(super) fn raise_by_disc_cover(
    geo: &GridGeometry,
    distance_cells: &[f32],
    params: &SegmentationConfig,
    codes: &mut [u8],
) {
    let narrow = PassageClass::NarrowPassage.code();
    let passage = PassageClass::Passage.code();
    let covered = disc_cover(
        geo,
        distance_cells,
        params.narrow_max_m,
        params.cover_margin_m,
    );
    for (code, &cov) in codes.iter_mut().zip(&covered) {
        if *code == narrow && cov {
            *code = passage;
        }
    }
}

const VISITING: u8 = 0x7f;
const DONE: u8 = 0x80;

/// Step 5: every 4-connected region of free-passage cells, then every region of passage cells,
/// gets at most the class of the largest disc centred in it that avoids blocking cells and narrow
/// passages.
pub(super) fn cap_regions_by_disc(
    geo: &GridGeometry,
    blocking: &[bool],
    params: &SegmentationConfig,
    codes: &mut [u8],
) {
    let narrow = PassageClass::NarrowPassage.code();
    let hemming = |codes: &[u8]| edt(geo.width, geo.height, |i| blocking[i] || codes[i] == narrow);
    let mut inside = hemming(codes);
    let new_narrow = cap_regions_of(
        geo,
        &inside,
        params,
        PassageClass::FreePassage.code(),
        codes,
    );
    if new_narrow {
        // Free regions that became narrow hem the passage regions in too.
        inside = hemming(codes);
    }
    cap_regions_of(geo, &inside, params, PassageClass::Passage.code(), codes);
}

/// Caps the regions of class `target`; returns whether any became narrow passages.
fn cap_regions_of(
    geo: &GridGeometry,
    inside: &[f32],
    params: &SegmentationConfig,
    target: u8,
    codes: &mut [u8],
) -> bool {
    let mut new_narrow = false;
    if !codes.contains(&target) {
        return new_narrow;
    }
    let (w, h) = (geo.width, geo.height);
    let mut stack: Vec<u32> = Vec::new();
    let mut members: Vec<u32> = Vec::new();
    for seed in 0..codes.len() {
        if codes[seed] != target {
            continue;
        }
        codes[seed] = VISITING;
        stack.push(seed as u32);
        members.clear();
        let mut max_d = 0f32;
        while let Some(i) = stack.pop() {
            let i = i as usize;
            members.push(i as u32);
            max_d = max_d.max(bounded(geo, inside, i));
            let (x, y) = (i % w, i / w);
            let mut visit = |j: usize| {
                if codes[j] == target {
                    codes[j] = VISITING;
                    stack.push(j as u32);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        // Diameter of the free disc in cells: 2d − 1 (see `disc_cover`).
        let disc_m = (2.0 * max_d as f64 - 1.0) * geo.resolution;
        // Marked done (high bit) so that a region that keeps its class is not flooded again.
        let class = params.class_of_width(disc_m).code().min(target);
        new_narrow |= class == PassageClass::NarrowPassage.code();
        for &m in &members {
            codes[m as usize] = class | DONE;
        }
    }
    for c in codes.iter_mut() {
        *c &= !DONE;
    }
    debug_assert!(
        codes
            .iter()
            .all(|&c| c != VISITING && c <= PassageClass::FreePassage.code())
    );
    new_narrow
}

/// Step 7: free cells that no free disc `pocket_width_m` wide covers — the ragged edge of a SLAM
/// wall, a laser ray into unknown space — take the class of the nearest wider free space
/// (breadth-first over free cells, 4-connected, seeded in scan order, so deterministic). Pockets
/// not connected to wider space keep their class.
pub(super) fn fill_pockets(
    geo: &GridGeometry,
    distance_cells: &[f32],
    params: &SegmentationConfig,
    codes: &mut [u8],
) {
    let covered = disc_cover(geo, distance_cells, params.pocket_width_m, 0.0);
    let (w, h) = (geo.width, geo.height);
    let is_pocket = |i: usize, codes: &[u8]| codes[i] != NO_CLASS && !covered[i];
    let neighbours = |i: usize| {
        let (x, y) = (i % w, i / w);
        [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ]
    };
    let mut pending: Vec<bool> = (0..codes.len()).map(|i| is_pocket(i, codes)).collect();
    let mut queue = std::collections::VecDeque::new();
    for i in 0..codes.len() {
        if codes[i] != NO_CLASS
            && !pending[i]
            && neighbours(i).into_iter().flatten().any(|j| pending[j])
        {
            queue.push_back(i as u32);
        }
    }
    while let Some(i) = queue.pop_front() {
        let i = i as usize;
        for j in neighbours(i).into_iter().flatten() {
            if pending[j] {
                pending[j] = false;
                codes[j] = codes[i];
                queue.push_back(j as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cell, Occupancy};
    use appeal_core::Pose2;

    #[test]
    fn specks_are_dropped_and_walls_kept() {
        let mut g = OccupancyGrid::filled(20, 10, 0.05, Pose2::IDENTITY, Occupancy::Free);
        for x in 0..20 {
            g.set(Cell::new(x, 0), Occupancy::Occupied); // a wall of 20 cells
        }
        g.set(Cell::new(5, 5), Occupancy::Occupied); // a speck of 3, diagonal neighbours
        g.set(Cell::new(6, 6), Occupancy::Unknown);
        g.set(Cell::new(7, 5), Occupancy::Occupied);
        g.set(Cell::new(15, 7), Occupancy::Occupied); // a single cell
        let m = blocking_mask(&g, 4);
        assert!((0..20).all(|x| m[x]));
        assert!(!m[5 * 20 + 5] && !m[6 * 20 + 6] && !m[5 * 20 + 7] && !m[7 * 20 + 15]);
        let m = blocking_mask(&g, 3);
        assert!(m[5 * 20 + 5] && m[6 * 20 + 6] && m[5 * 20 + 7]);
        assert!(!m[7 * 20 + 15]);
        let m = blocking_mask(&g, 0);
        assert!(m[7 * 20 + 15]);
    }

    #[test]
    fn small_and_large_disc_cover_agree() {
        // Random obstacles; the window search (r ≤ 4 cells) and the distance transform to the
        // centres (any r) must cover the same free cells.
        let mut s = 12345u64;
        let mut g = OccupancyGrid::filled(60, 45, 0.05, Pose2::IDENTITY, Occupancy::Free);
        for y in 0..45 {
            for x in 0..60 {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                if s.is_multiple_of(23) {
                    g.set(Cell::new(x, y), Occupancy::Occupied);
                }
            }
        }
        let geo = *g.geometry();
        let d = edt(60, 45, |i| g.data()[i] != crate::FREE);
        for (threshold, margin) in [(0.3, 0.0), (0.35, 0.05), (0.4, 0.0), (0.2, 0.0)] {
            let t = threshold / geo.resolution;
            let centre = |i: usize| 2.0 * bounded(&geo, &d, i) as f64 - 1.0 > t;
            let r = 0.5 * t - margin / geo.resolution;
            assert!(r <= SMALL_COVER_RADIUS);
            let small = small_disc_cover(&geo, &d, &centre, r);
            let to_centre = edt(60, 45, centre);
            for i in 0..geo.len() {
                if g.data()[i] == crate::FREE {
                    assert_eq!(
                        small[i],
                        (to_centre[i] as f64) <= r,
                        "cell {i} at {threshold}"
                    );
                }
            }
        }
    }

    #[test]
    fn bounded_distance_sees_the_border() {
        let geo = GridGeometry {
            width: 5,
            height: 3,
            resolution: 1.0,
            origin: Pose2::IDENTITY,
        };
        let d = vec![f32::INFINITY; 15];
        assert_eq!(bounded(&geo, &d, 0), 1.0);
        assert_eq!(bounded(&geo, &d, 7), 2.0); // (2, 1): centre of a 5 × 3 grid
    }
}
