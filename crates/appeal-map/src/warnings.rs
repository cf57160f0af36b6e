//! Traits of a map that change how appeal reads it, found when it is loaded and told to the user:
//! a map that draws its walls in the unknown grey, or whose free space runs out to its edge.
//! Neither is an error (map_server loads both), but both surprise: appeal treats unknown cells as
//! walls everywhere (planning, localization, the simulated laser), and free space reaching the
//! edge often means the outside reads as free under the file's thresholds.

use crate::{Cell, Occupancy, OccupancyGrid};

/// Below this share of occupied cells among those bounding the free space, the walls are said to
/// be drawn as unknown.
pub const GREY_WALL_SHARE: f64 = 0.5;

/// Above this share of free cells on the map's border, the outside is said to read as free.
pub const FREE_BORDER_SHARE: f64 = 0.1;

/// The share of occupied cells among the non-free cells 4-adjacent to a free cell (1 for a map
/// without any).
pub fn occupied_boundary_share(grid: &OccupancyGrid) -> f64 {
    let (w, h) = (grid.width(), grid.height());
    let (mut occupied, mut all) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let c = Cell::new(x, y);
            let o = grid.get(c);
            if o == Occupancy::Free {
                continue;
            }
            let free = |dx: i64, dy: i64| {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                nx >= 0
                    && ny >= 0
                    && (nx as usize) < w
                    && (ny as usize) < h
                    && grid.get(Cell::new(nx as usize, ny as usize)) == Occupancy::Free
            };
            if free(-1, 0) || free(1, 0) || free(0, -1) || free(0, 1) {
                all += 1;
                occupied += usize::from(o == Occupancy::Occupied);
            }
        }
    }
    if all == 0 {
        1.0
    } else {
        occupied as f64 / all as f64
    }
}

/// The share of the border cells that are free.
pub fn free_border_share(grid: &OccupancyGrid) -> f64 {
    let (w, h) = (grid.width(), grid.height());
    let border: Vec<Cell> = (0..w)
        .flat_map(|x| [Cell::new(x, 0), Cell::new(x, h - 1)])
        .chain((0..h).flat_map(|y| [Cell::new(0, y), Cell::new(w - 1, y)]))
        .collect();
    if border.is_empty() {
        return 0.0;
    }
    let free = border.iter().filter(|&&c| grid.is_free(c)).count();
    free as f64 / border.len() as f64
}

/// What a user should know about how appeal reads `grid`, one sentence each (empty for a map
/// without surprises).
pub fn map_warnings(grid: &OccupancyGrid) -> Vec<String> {
    let mut out = Vec::new();
    if grid.width() == 0 || grid.height() == 0 {
        return out;
    }
    let share = occupied_boundary_share(grid);
    if share < GREY_WALL_SHARE {
        out.push(format!(
            "walls appear to be drawn as unknown: only {:.0} % of the cells bounding the free \
             space are occupied. appeal treats unknown cells as walls (planning, localization, \
             the simulated laser); if some of that grey is open space, map it as free",
            100.0 * share
        ));
    }
    let border = free_border_share(grid);
    if border > FREE_BORDER_SHARE {
        out.push(format!(
            "the free space reaches the map's edge on {:.0} % of its border: the outside of the \
             building may read as free under the file's thresholds (free_thresh), and the robot \
             would plan through it, where its laser sees nothing to localize by",
            100.0 * border
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ascii::parse_ascii_map;

    fn map(text: &str) -> OccupancyGrid {
        parse_ascii_map(text, "test").unwrap().grid
    }

    #[test]
    fn a_walled_room_has_no_warnings() {
        let g = map("resolution 0.1\n??????\n?####?\n?#..#?\n?####?\n??????");
        assert_eq!(occupied_boundary_share(&g), 1.0);
        assert!(map_warnings(&g).is_empty());
    }

    #[test]
    fn grey_walls_are_told() {
        let g = map("resolution 0.1\n??????\n??????\n??..??\n??????\n??????");
        assert_eq!(occupied_boundary_share(&g), 0.0);
        let w = map_warnings(&g);
        assert_eq!(w.len(), 1);
        assert!(
            w[0].contains("walls appear to be drawn as unknown"),
            "{w:?}"
        );
    }

    #[test]
    fn free_space_out_to_the_edge_is_told() {
        let g = map("resolution 0.1\n......\n.##...\n.#....\n......");
        let w = map_warnings(&g);
        assert!(
            w.iter().any(|s| s.contains("reaches the map's edge")),
            "{w:?}"
        );
        assert!(free_border_share(&g) > 0.9);
    }
}
