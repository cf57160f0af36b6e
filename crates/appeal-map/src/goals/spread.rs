//! Goals spread evenly over a map, for maps that come without a goals file.
//!
//! A map from a SLAM run has no goals, and hand-placing them biases a test towards the places
//! someone thought of. [`spread_goals`] places them the way a sampling pattern covers a shape:
//!
//! 1. **Where the robot can be.** The cells a disc of the robot's radius fits on ([`clearance`]:
//!    to occupied and unknown cells and the map's edge), and of those the largest 8-connected
//!    region: SLAM maps have free specks outside the building and in closed rooms, and a goal there
//!    could never be reached from the others.
//! 2. **Candidates**: the region's cells with at least `clearance` metres of room (0.6 m by
//!    default: a goal in the open, not squeezed against a wall or in a door), from which the
//!    robot's laser would see mapped structure in at least `min_view_share` of directions
//!    ([`crate::laser_view`]): on a map whose outside reads free, a goal out there is where Monte
//!    Carlo localization has nothing to match and the robot drifts until it meets the map's edge.
//! 3. **Farthest-point spread**: the first goal is a candidate drawn with the seed; every next one
//!    is the candidate farthest (Euclidean) from all goals chosen so far, ties broken by the lower
//!    cell index. An array of each candidate's distance to its nearest chosen goal is updated once
//!    per goal, so the spread costs O(count × candidates).
//!
//! On big maps the candidates are thinned first, to the best one (most clearance) of each
//! `stride × stride` block of cells, so that the spread stays well under a second on a
//! 2000 × 2000 map; a block keeps a candidate whenever it had one, so no narrow corridor loses all
//! of its candidates to the thinning.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Goal, clearance, flood_fill, flood_fill_into, validate_goals};
use crate::distance::{DistanceField, Obstacles};
use crate::laser_view::{VIEW_RAYS, view_shares};
use crate::{Cell, MapError, Occupancy, OccupancyGrid};

/// The default clearance of a generated goal, metres.
pub const DEFAULT_SPREAD_CLEARANCE: f64 = 0.6;

/// At most this many candidates enter the farthest-point spread; more are thinned by blocks.
const MAX_CANDIDATES: usize = 40_000;

/// What [`spread_goals`] is asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalSpread {
    /// How many goals, ≥ 1.
    pub count: usize,
    /// The least distance of a goal to occupied and unknown cells and the map's edge, metres
    /// (between cell centres, as [`clearance`] measures it). [`DEFAULT_SPREAD_CLEARANCE`] is a
    /// good start.
    pub clearance: f64,
    /// The robot's radius, metres: the region the goals share is where a disc of this radius can
    /// roam, and the goals are validated for it.
    pub robot_radius: f64,
    /// Seed of the first goal's draw; the rest follow deterministically.
    pub seed: u64,
    /// The laser's range, metres (> 0): what a scan from a goal can see.
    pub laser_range: f64,
    /// The least share of directions from a goal in which the laser meets mapped structure, in
    /// [0, 1]; [`crate::laser_view::MIN_VIEW_SHARE`] is what localization needs, 0 keeps every
    /// candidate.
    pub min_view_share: f64,
}

/// The goals [`spread_goals`] placed, and numbers worth printing about them.
#[derive(Clone, Debug, PartialEq)]
pub struct SpreadGoals {
    /// `g0`, `g1`, … at cell centres (rounded to the millimetre when that stays in the cell).
    pub goals: Vec<Goal>,
    /// Cells of the region the robot can roam that the goals lie in.
    pub region_cells: usize,
    /// Its area, m².
    pub region_area_m2: f64,
    /// Cells of the region with the asked-for clearance and view.
    pub candidates: usize,
    /// Cells with the clearance left out because the laser would see too little from them.
    pub unseen: usize,
    /// Thinning block size in cells (1: every candidate took part).
    pub stride: usize,
    /// The smallest distance between two goals, metres between cell centres; `None` for one goal.
    pub min_distance: Option<f64>,
}

/// Places `spread.count` goals spread over the largest region of `grid` a robot of radius
/// `spread.robot_radius` can roam, each with `spread.clearance` metres of room (see the module
/// documentation). The same grid and parameters give the same goals.
///
/// Errors: a count of 0 or a negative or non-finite clearance or radius; no room for the robot
/// anywhere; no cell with the clearance (the error says the widest place); fewer candidate cells
/// than goals (the error says how many there are).
pub fn spread_goals(grid: &OccupancyGrid, spread: &GoalSpread) -> Result<SpreadGoals, MapError> {
    if spread.count == 0 {
        return Err(MapError::SpreadCount);
    }
    for (field, value) in [
        ("clearance", spread.clearance),
        ("robot_radius", spread.robot_radius),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(MapError::SpreadParam { field, value });
        }
    }
    if !(spread.laser_range.is_finite() && spread.laser_range > 0.0) {
        return Err(MapError::SpreadView {
            field: "laser_range",
            value: spread.laser_range,
            expected: "a finite range > 0 m",
        });
    }
    if !(0.0..=1.0).contains(&spread.min_view_share) {
        return Err(MapError::SpreadView {
            field: "min_view_share",
            value: spread.min_view_share,
            expected: "a share in [0, 1]",
        });
    }
    let geo = *grid.geometry();
    let field = DistanceField::from_grid(grid, Obstacles::OccupiedOrUnknown);
    let room: Vec<f64> = (0..geo.len())
        .map(|i| {
            let c = geo.cell(i);
            if grid.get(c) == Occupancy::Free {
                clearance(&field, c)
            } else {
                0.0
            }
        })
        .collect();
    // The same predicate as validate_goals' reachability, so the region found here is one the
    // validation agrees is connected.
    let radius = spread.robot_radius;
    let passable = |c: Cell| grid.get(c) == Occupancy::Free && room[geo.index(c)] >= radius;

    // The largest region: label every region once with one buffer; ties go to the lower index.
    let mut seen = vec![false; geo.len()];
    let mut best: Option<(usize, Cell)> = None;
    for i in 0..geo.len() {
        let c = geo.cell(i);
        if seen[i] || !passable(c) {
            continue;
        }
        let size = flood_fill_into(grid, c, &passable, &mut seen);
        if best.is_none_or(|(s, _)| size > s) {
            best = Some((size, c));
        }
    }
    drop(seen);
    let widest = |cells: &[bool]| {
        (0..geo.len())
            .filter(|&i| cells[i])
            .map(|i| room[i])
            .fold(0.0, f64::max)
    };
    let Some((region_cells, start)) = best else {
        return Err(MapError::SpreadNoRoom {
            radius,
            widest: widest(&vec![true; geo.len()]),
        });
    };
    let region = flood_fill(grid, start, passable);
    let region_area_m2 = region_cells as f64 * geo.resolution * geo.resolution;
    let need = spread.clearance.max(radius);
    let roomy: Vec<usize> = (0..geo.len())
        .filter(|&i| region[i] && room[i] >= need)
        .collect();
    if roomy.is_empty() {
        return Err(MapError::SpreadNoCandidate {
            clearance: need,
            widest: widest(&region),
            region_m2: region_area_m2,
        });
    }
    let (all, best_view) = seen_cells(&field, &roomy, spread);
    if all.is_empty() {
        return Err(MapError::SpreadNoView {
            candidates: roomy.len(),
            clearance: need,
            range: spread.laser_range,
            need_pct: 100.0 * spread.min_view_share,
            best_pct: 100.0 * best_view,
        });
    }
    if all.len() < spread.count {
        return Err(MapError::SpreadTooFew {
            count: spread.count,
            available: all.len(),
            clearance: need,
        });
    }
    let mut stride = 1;
    while all.len().div_ceil(stride * stride) > MAX_CANDIDATES {
        stride += 1;
    }
    let mut candidates = thin(&all, &room, &geo, stride);
    if candidates.len() < spread.count {
        // Thinned below the count asked for: the spread has to look at every candidate.
        (candidates, stride) = (all.clone(), 1);
    }

    let mut rng = ChaCha8Rng::seed_from_u64(spread.seed);
    let first = rng.random_range(0..candidates.len() as u64) as usize;
    let (chosen, min_cells) = farthest_points(&candidates, &geo, first, spread.count);
    let goals: Vec<Goal> = chosen
        .iter()
        .enumerate()
        .map(|(k, &i)| goal_at(grid, format!("g{k}"), geo.cell(i)))
        .collect();
    validate_goals(grid, &field, radius, &goals)?;
    Ok(SpreadGoals {
        goals,
        region_cells,
        region_area_m2,
        candidates: all.len(),
        unseen: roomy.len() - all.len(),
        stride,
        min_distance: min_cells.map(|d| d * geo.resolution),
    })
}

/// The cells of `cells` from which the laser sees enough (all of them for a share of 0), and the
/// best share seen. The shares come from [`view_shares`]' half-metre lattice, as the planner's
/// coastal cost takes them: casting from each of a million candidates would take seconds.
fn seen_cells(field: &DistanceField, cells: &[usize], spread: &GoalSpread) -> (Vec<usize>, f64) {
    if spread.min_view_share <= 0.0 {
        return (cells.to_vec(), 1.0);
    }
    let spacing = crate::laser_view::view_spacing_cells(field.geometry().resolution);
    let shares = view_shares(
        field,
        spread.laser_range,
        VIEW_RAYS,
        spacing,
        spread.min_view_share,
    );
    let need = spread.min_view_share as f32;
    let best = cells.iter().map(|&i| shares[i]).fold(0.0f32, f32::max);
    let kept = cells
        .iter()
        .copied()
        .filter(|&i| shares[i] >= need)
        .collect();
    (kept, best as f64)
}

/// The best candidate (most room, then lowest index) of each `stride × stride` block, in cell
/// index order.
fn thin(all: &[usize], room: &[f64], geo: &crate::GridGeometry, stride: usize) -> Vec<usize> {
    if stride == 1 {
        return all.to_vec();
    }
    let bw = geo.width.div_ceil(stride);
    let mut block: Vec<Option<usize>> = vec![None; bw * geo.height.div_ceil(stride)];
    for &i in all {
        let c = geo.cell(i);
        let b = &mut block[(c.y / stride) * bw + c.x / stride];
        // `all` is in index order, so a strict `>` keeps the lowest index among equals.
        if b.is_none_or(|j| room[i] > room[j]) {
            *b = Some(i);
        }
    }
    let mut out: Vec<usize> = block.into_iter().flatten().collect();
    out.sort_unstable();
    out
}

/// Farthest-point traversal of `candidates` (cell indices in increasing order) from
/// `candidates[first]`: `count` cell indices, and the smallest distance between two of them in
/// cells (`None` for one). Ties go to the lower cell index.
fn farthest_points(
    candidates: &[usize],
    geo: &crate::GridGeometry,
    first: usize,
    count: usize,
) -> (Vec<usize>, Option<f64>) {
    let xy: Vec<(i64, i64)> = candidates
        .iter()
        .map(|&i| {
            let c = geo.cell(i);
            (c.x as i64, c.y as i64)
        })
        .collect();
    // Squared distances in cells are integers: exact, so ties are real ties on every machine.
    let mut nearest = vec![i64::MAX; xy.len()];
    let mut chosen = vec![first];
    let mut min_d2 = None;
    let mut last = first;
    while chosen.len() < count {
        let (lx, ly) = xy[last];
        let mut far = (0usize, -1i64);
        for (k, (&(x, y), d)) in xy.iter().zip(nearest.iter_mut()).enumerate() {
            let d2 = (x - lx) * (x - lx) + (y - ly) * (y - ly);
            if d2 < *d {
                *d = d2;
            }
            if *d > far.1 {
                far = (k, *d);
            }
        }
        // Every candidate is a distinct cell, so the farthest one is never a chosen one while
        // candidates remain (count ≤ candidates is checked by the caller).
        chosen.push(far.0);
        // In a farthest-point traversal each new point's distance is the smallest so far.
        min_d2 = Some(far.1);
        last = far.0;
    }
    let cells = chosen.iter().map(|&k| candidates[k]).collect();
    (cells, min_d2.map(|d| (d as f64).sqrt()))
}

/// A goal at cell `c`'s centre, rounded to the millimetre unless that would leave the cell (maps
/// finer than a few millimetres, or origins with odd fractions).
fn goal_at(grid: &OccupancyGrid, name: String, c: Cell) -> Goal {
    let p = grid.to_world(c);
    let mm = |v: f64| (v * 1000.0).round() / 1000.0;
    let (x, y) = if grid.to_cell(appeal_core::Vec2::new(mm(p.x), mm(p.y))) == Some(c) {
        (mm(p.x), mm(p.y))
    } else {
        (p.x, p.y)
    };
    Goal { name, x, y }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ascii::parse_ascii_map;
    use crate::laser_view::{MIN_VIEW_SHARE, view_share};
    use appeal_core::Pose2;

    fn spread(count: usize, clearance: f64) -> GoalSpread {
        GoalSpread {
            count,
            clearance,
            robot_radius: 0.2,
            seed: 7,
            laser_range: 8.0,
            min_view_share: MIN_VIEW_SHARE,
        }
    }

    /// A 6 m × 3 m hall and, apart from it, a smaller closed room: goals go in the hall only.
    fn hall_and_closet() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(90, 40, 0.1, Pose2::IDENTITY, Occupancy::Unknown);
        for y in 2..38 {
            for x in 2..88 {
                let wall = y == 2 || y == 37 || x == 2 || x == 87 || x == 65;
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

    #[test]
    fn goals_are_spread_over_the_largest_region_and_validate() {
        let g = hall_and_closet();
        let out = spread_goals(&g, &spread(6, 0.6)).unwrap();
        assert_eq!(out.goals.len(), 6);
        let names: Vec<&str> = out.goals.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(names, ["g0", "g1", "g2", "g3", "g4", "g5"]);
        for goal in &out.goals {
            assert!(goal.x < 6.5, "{goal:?} is in the hall, x 0.3..6.5 m");
        }
        validate_goals(
            &g,
            &DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown),
            0.2,
            &out.goals,
        )
        .unwrap();
        // Hall interior 62 × 34 cells with the radius 0.2 m (2 cells) kept from its walls.
        assert_eq!(out.region_cells, (62 - 2) * (34 - 2));
        assert_eq!(out.stride, 1);
        // Farthest-point spread: six goals on the 5.1 m × 2.3 m of candidates are well apart.
        let d = out.min_distance.unwrap();
        assert!(d >= 1.2, "{d}");
        let mut pairs = f64::INFINITY;
        for (i, a) in out.goals.iter().enumerate() {
            for b in &out.goals[i + 1..] {
                pairs = pairs.min((a.position() - b.position()).norm());
            }
        }
        assert!((pairs - d).abs() < 0.002, "{pairs} vs {d}");
    }

    #[test]
    fn same_seed_same_goals_other_seed_other_start() {
        let g = hall_and_closet();
        let a = spread_goals(&g, &spread(5, 0.6)).unwrap();
        assert_eq!(spread_goals(&g, &spread(5, 0.6)).unwrap(), a);
        let other = (0..20).any(|seed| {
            let s = GoalSpread {
                seed,
                ..spread(5, 0.6)
            };
            spread_goals(&g, &s).unwrap().goals[0] != a.goals[0]
        });
        assert!(other, "the seed picks the first goal");
    }

    #[test]
    fn positions_are_rounded_cell_centres() {
        let mut g = hall_and_closet();
        g = OccupancyGrid::from_ros(
            crate::GridGeometry {
                origin: Pose2::new(-3.21234, 1.00007, 0.0),
                ..*g.geometry()
            },
            g.data().to_vec(),
        )
        .unwrap();
        for goal in spread_goals(&g, &spread(4, 0.6)).unwrap().goals {
            assert_eq!((goal.x * 1000.0).round() / 1000.0, goal.x, "{goal:?}");
            let c = g.to_cell(goal.position()).unwrap();
            assert!((g.to_world(c) - goal.position()).norm() < 0.001);
        }
    }

    #[test]
    fn big_maps_are_thinned() {
        let g = OccupancyGrid::filled(600, 500, 0.05, Pose2::IDENTITY, Occupancy::Free);
        let s = GoalSpread {
            min_view_share: 0.0,
            ..spread(8, 0.6)
        };
        let out = spread_goals(&g, &s).unwrap();
        assert!(out.stride > 1, "{out:?}");
        assert_eq!(out.goals.len(), 8);
    }

    /// A 12 m × 8 m building of four rooms (walls 0.1 m, doors 1 m) in the middle of a 60 m ×
    /// 50 m field that reads free out to the map's edge, 0.1 m cells.
    fn building_in_a_free_field() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(600, 500, 0.1, Pose2::IDENTITY, Occupancy::Free);
        let (x0, x1, y0, y1) = (240, 360, 210, 290);
        for x in x0..=x1 {
            for y in y0..=y1 {
                let outer = x == x0 || x == x1 || y == y0 || y == y1;
                let inner = x == 300 || y == 250;
                // Doors: one out of the building, one between each pair of rooms.
                let door = (x == x0 && (245..255).contains(&y))
                    || (y == 250 && ((265..275).contains(&x) || (325..335).contains(&x)))
                    || (x == 300 && ((225..235).contains(&y) || (265..275).contains(&y)));
                if (outer || inner) && !door {
                    g.set(Cell::new(x, y), Occupancy::Occupied);
                }
            }
        }
        g
    }

    #[test]
    fn goals_stay_where_the_laser_sees_the_building() {
        let g = building_in_a_free_field();
        let out = spread_goals(&g, &spread(12, 0.6)).unwrap();
        let field = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        assert!(out.unseen > 100_000, "{out:?}");
        for goal in &out.goals {
            let c = g.to_cell(goal.position()).unwrap();
            // Sampled half a metre apart and interpolated: within a few per cent of exact.
            let share = view_share(&field, c, 8.0, VIEW_RAYS);
            assert!(share >= MIN_VIEW_SHARE - 0.05, "{goal:?}: {share}");
        }
        // Outside a convex building its walls fill less than half of any view: every goal is
        // inside (x 24–36 m, y 21–29 m).
        for g in &out.goals {
            assert!(
                (24.0..=36.0).contains(&g.x) && (21.0..=29.0).contains(&g.y),
                "{g:?}"
            );
        }
        // Without the view requirement the same spread puts goals at the far edges of the field.
        let blind = GoalSpread {
            min_view_share: 0.0,
            ..spread(12, 0.6)
        };
        let out = spread_goals(&g, &blind).unwrap();
        assert!(
            out.goals.iter().any(|g| g.x < 5.0 || g.x > 55.0),
            "{:?}",
            out.goals
        );
    }

    #[test]
    fn a_map_that_is_all_open_space_has_no_goal_to_localize_at() {
        let g = OccupancyGrid::filled(300, 300, 0.1, Pose2::IDENTITY, Occupancy::Free);
        let e = spread_goals(&g, &spread(3, 0.6)).unwrap_err();
        assert!(matches!(e, MapError::SpreadNoView { .. }), "{e:?}");
        assert!(e.to_string().contains("free_thresh"), "{e}");
        for (range, share) in [(0.0, 0.5), (f64::NAN, 0.5), (8.0, 1.5), (8.0, -0.1)] {
            let s = GoalSpread {
                laser_range: range,
                min_view_share: share,
                ..spread(3, 0.6)
            };
            let e = spread_goals(&g, &s).unwrap_err();
            assert!(matches!(e, MapError::SpreadView { .. }), "{e:?}");
        }
    }

    #[test]
    fn errors_say_what_to_change() {
        let g = hall_and_closet();
        assert!(matches!(
            spread_goals(&g, &spread(0, 0.6)),
            Err(MapError::SpreadCount)
        ));
        for bad in [f64::NAN, -1.0, f64::INFINITY] {
            let e = spread_goals(&g, &spread(3, bad)).unwrap_err();
            assert!(e.to_string().contains("clearance"), "{e}");
            let s = GoalSpread {
                robot_radius: bad,
                ..spread(3, 0.6)
            };
            let e = spread_goals(&g, &s).unwrap_err();
            assert!(e.to_string().contains("robot_radius"), "{e}");
        }
        // The hall is 3.4 m wide inside, so the widest place is 1.7 m from its walls.
        let e = spread_goals(&g, &spread(3, 2.0)).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, MapError::SpreadNoCandidate { .. }), "{e:?}");
        assert!(
            text.contains("2 m clearance") && text.contains("1.7"),
            "{text}"
        );
        // 1.7 m of room: the two middle rows, 30 cells each between x 1.9 and 4.8 m.
        let e = spread_goals(&g, &spread(100, 1.7)).unwrap_err();
        assert!(e.to_string().contains("only 60"), "{e}");
        match e {
            MapError::SpreadTooFew {
                count, available, ..
            } => assert_eq!((count, available), (100, 60)),
            other => panic!("{other:?}"),
        }
        let closed = parse_ascii_map("resolution 0.1\n###\n#.#\n###\n", "closet").unwrap();
        let e = spread_goals(&closed.grid, &spread(1, 0.6)).unwrap_err();
        assert!(matches!(e, MapError::SpreadNoRoom { .. }), "{e:?}");
    }
}
