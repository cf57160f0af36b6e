//! Named goal points in the map frame (the paper's Figures 4 and 5), and their files.
//!
//! A goals file is YAML, metres in the map frame:
//!
//! ```yaml
//! goals:
//!   - {name: g0, x: 1.5, y: 2.0}
//!   - {name: office_12, x: 14.25, y: 3.5}
//! ```
//!
//! Unknown keys are errors (a typo like `nmae` would otherwise lose the goal's name). A goal file
//! that parses can still be wrong for its map, and a robot that drives off to an unreachable goal
//! fails late and confusingly, so [`validate_goals`] checks each goal against the map once, up front:
//! on the map, in free space, at least the robot's radius from every obstacle and from the map's
//! edge, unique names, and all goals in one connected region of the cells the robot's centre may
//! occupy. [`spread_goals`] writes goals that pass these checks, spread evenly over a map.

use std::collections::VecDeque;
use std::path::Path;

use appeal_core::Vec2;
use serde::{Deserialize, Serialize};

use crate::distance::{DistanceField, Obstacles};
use crate::{Cell, GridGeometry, MapError, Occupancy, OccupancyGrid};

mod spread;

pub use spread::{DEFAULT_SPREAD_CLEARANCE, GoalSpread, SpreadGoals, spread_goals};

/// A named navigation goal, in metres in the map frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    pub name: String,
    pub x: f64,
    pub y: f64,
}

impl Goal {
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}

/// The document of a goals file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalsFile {
    pub goals: Vec<Goal>,
}

const WHAT: &str = "goals file (`goals: [{name: g0, x: 1.5, y: 2.0}, ...]`)";

/// Reads a goals YAML text. `path` names the file in errors.
pub fn parse_goals(text: &str, path: &Path) -> Result<Vec<Goal>, MapError> {
    let file: GoalsFile =
        serde_norway::from_str(text).map_err(|e| crate::mapserver::yaml_error(e, path, WHAT))?;
    Ok(file.goals)
}

/// Reads a goals file.
pub fn load_goals(path: &Path) -> Result<Vec<Goal>, MapError> {
    let bytes = std::fs::read(path).map_err(|source| MapError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_goals(crate::mapserver::utf8(&bytes, path, WHAT)?, path)
}

/// The YAML text of a goals file, one flow mapping per goal; numbers read back exactly.
pub fn goals_to_yaml(goals: &[Goal]) -> String {
    let mut out = String::from("goals:\n");
    if goals.is_empty() {
        return "goals: []\n".to_owned();
    }
    for g in goals {
        let name = serde_norway::to_string(&g.name).unwrap_or_default();
        out.push_str(&format!(
            "  - {{name: {}, x: {}, y: {}}}\n",
            name.trim_end(),
            yaml_f64(g.x),
            yaml_f64(g.y)
        ));
    }
    out
}

/// A float as YAML reads it back bit for bit (YAML spells the non-finite ones `.nan`, `.inf`).
fn yaml_f64(v: f64) -> String {
    if v.is_nan() {
        ".nan".to_owned()
    } else if v.is_infinite() {
        if v > 0.0 { ".inf" } else { "-.inf" }.to_owned()
    } else {
        format!("{v:?}")
    }
}

/// Writes a goals file; fails with [`MapError::AlreadyExists`] when it exists and `overwrite` is
/// false.
pub fn save_goals(path: &Path, goals: &[Goal], overwrite: bool) -> Result<(), MapError> {
    crate::mapserver::write_file(path, goals_to_yaml(goals).as_bytes(), overwrite)
}

/// Checks goals against a map for a robot of radius `robot_radius` metres; `field` is the map's
/// distance transform (usually `DistanceField::from_grid(grid, Obstacles::OccupiedOrUnknown)`).
///
/// Each goal must have a non-empty unique name and a finite position on the map, on a free cell
/// whose [`clearance`] (distance between cell centres to the nearest obstacle cell, the map's edge
/// counting as obstacles) is at least the radius. Then every goal must be reachable from the first one through 8-connected cells with that
/// clearance. The first failure is returned, naming the goal.
pub fn validate_goals(
    grid: &OccupancyGrid,
    field: &DistanceField,
    robot_radius: f64,
    goals: &[Goal],
) -> Result<(), MapError> {
    if !(robot_radius.is_finite() && robot_radius >= 0.0) {
        return Err(MapError::GoalRadius {
            radius: robot_radius,
        });
    }
    let (fg, g) = (field.geometry(), grid.geometry());
    if (fg.width, fg.height) != (g.width, g.height) {
        return Err(MapError::FieldMismatch {
            field_width: fg.width,
            field_height: fg.height,
            map_width: g.width,
            map_height: g.height,
        });
    }
    let passable = |c: Cell| grid.get(c) == Occupancy::Free && clearance(field, c) >= robot_radius;
    let cells = (0..goals.len())
        .map(|i| check_goal(grid, field, robot_radius, goals, i))
        .collect::<Result<Vec<Cell>, MapError>>()?;
    let Some(&start) = cells.first() else {
        return Ok(());
    };
    let reached = flood_fill(grid, start, passable);
    for (goal, &c) in goals.iter().zip(&cells).skip(1) {
        if !reached[grid.geometry().index(c)] {
            return Err(MapError::GoalUnreachable {
                name: goal.name.clone(),
                x: goal.x,
                y: goal.y,
                from: goals[0].name.clone(),
                radius: robot_radius,
            });
        }
    }
    Ok(())
}

/// [`validate_goals`] with the distance transform computed here, treating unknown cells as
/// obstacles (the robot must keep clear of what the map does not know).
pub fn validate_goals_for_radius(
    grid: &OccupancyGrid,
    robot_radius: f64,
    goals: &[Goal],
) -> Result<(), MapError> {
    let field = DistanceField::from_grid(grid, Obstacles::OccupiedOrUnknown);
    validate_goals(grid, &field, robot_radius, goals)
}

/// Checks that from every goal the laser (range `range` metres) would meet mapped structure in at
/// least `min_share` of directions ([`crate::laser_view`], on the half-metre lattice the goal
/// spread and the planner's coastal cost use): a robot sent where its scan sees nothing cannot
/// localize, drifts and fails late. `field` as for [`validate_goals`]; goals off
/// the map are left to it. The first goal that sees too little is returned as
/// [`MapError::GoalUnseen`].
pub fn validate_goal_views(
    field: &DistanceField,
    range: f64,
    min_share: f64,
    goals: &[Goal],
) -> Result<(), MapError> {
    let geo = field.geometry();
    for goal in goals {
        let Some(c) = geo.to_cell(goal.position()) else {
            continue;
        };
        let spacing = crate::laser_view::view_spacing_cells(geo.resolution);
        let share = crate::laser_view::view_share_sampled(
            field,
            c,
            range,
            crate::laser_view::VIEW_RAYS,
            spacing,
            min_share,
        );
        if share < min_share {
            return Err(MapError::GoalUnseen {
                name: goal.name.clone(),
                x: goal.x,
                y: goal.y,
                range,
                share_pct: 100.0 * share,
                need_pct: 100.0 * min_share,
            });
        }
    }
    Ok(())
}

/// The checks on goal `i` alone; its cell when they pass.
fn check_goal(
    grid: &OccupancyGrid,
    field: &DistanceField,
    radius: f64,
    goals: &[Goal],
    i: usize,
) -> Result<Cell, MapError> {
    let goal = &goals[i];
    let name = || goal.name.clone();
    if goal.name.is_empty() {
        return Err(MapError::GoalUnnamed { index: i });
    }
    if let Some(first) = goals[..i].iter().position(|g| g.name == goal.name) {
        return Err(MapError::GoalDuplicate {
            name: name(),
            first,
            second: i,
        });
    }
    if !(goal.x.is_finite() && goal.y.is_finite()) {
        return Err(MapError::GoalNotFinite {
            name: name(),
            x: goal.x,
            y: goal.y,
        });
    }
    let Some(cell) = grid.to_cell(goal.position()) else {
        let (lo, hi) = grid.geometry().world_bounds();
        return Err(MapError::GoalOffMap {
            name: name(),
            x: goal.x,
            y: goal.y,
            min_x: lo.x,
            max_x: hi.x,
            min_y: lo.y,
            max_y: hi.y,
        });
    };
    let found = grid.get(cell);
    if found != Occupancy::Free {
        return Err(MapError::GoalNotFree {
            name: name(),
            x: goal.x,
            y: goal.y,
            cx: cell.x,
            cy: cell.y,
            found,
        });
    }
    let edge = edge_distance(field.geometry(), cell);
    if edge < radius && edge <= field.metres(cell) {
        return Err(MapError::GoalNearEdge {
            name: name(),
            x: goal.x,
            y: goal.y,
            edge,
            radius,
        });
    }
    let clearance = field.metres(cell);
    if clearance < radius {
        return Err(MapError::GoalTooClose {
            name: name(),
            x: goal.x,
            y: goal.y,
            clearance,
            radius,
        });
    }
    Ok(cell)
}

/// Metres from cell `c`'s centre to the nearest obstacle, where the map's edge counts as a row of
/// obstacle cells just outside the grid: the smaller of the distance field's value and
/// [`edge_distance`].
///
/// The map says nothing about what lies beyond its edge, and the simulator refuses a robot that
/// reaches past it ("leaves the map"); a distance field alone (which only sees the grid's own cells) would call a free cell
/// on the edge of a map without walls wide open.
pub fn clearance(field: &DistanceField, c: Cell) -> f64 {
    field.metres(c).min(edge_distance(field.geometry(), c))
}

/// Metres from cell `c`'s centre to the centre of the nearest cell just outside the grid
/// (one cell for the cells on the border).
pub fn edge_distance(geo: &GridGeometry, c: Cell) -> f64 {
    edge_cells(geo, c) as f64 * geo.resolution
}

/// [`edge_distance`] in cells.
pub fn edge_cells(geo: &GridGeometry, c: Cell) -> usize {
    (c.x + 1)
        .min(c.y + 1)
        .min(geo.width.saturating_sub(c.x))
        .min(geo.height.saturating_sub(c.y))
}

/// The cells reachable from `start` through 8-connected `passable` cells (row-major flags).
pub(crate) fn flood_fill(
    grid: &OccupancyGrid,
    start: Cell,
    passable: impl Fn(Cell) -> bool,
) -> Vec<bool> {
    let mut seen = vec![false; grid.geometry().len()];
    flood_fill_into(grid, start, &passable, &mut seen);
    seen
}

/// [`flood_fill`] into flags the caller owns, so that labelling every region of a map costs one
/// buffer, not one per region. Cells already flagged are walls to this fill. Returns how many
/// cells it flagged, `start` included (0 when `start` was flagged already).
fn flood_fill_into(
    grid: &OccupancyGrid,
    start: Cell,
    passable: &impl Fn(Cell) -> bool,
    seen: &mut [bool],
) -> usize {
    let geo = grid.geometry();
    if seen[geo.index(start)] {
        return 0;
    }
    let mut queue = VecDeque::from([start]);
    seen[geo.index(start)] = true;
    let mut count = 1;
    while let Some(c) = queue.pop_front() {
        for (n, _) in geo.neighbours8(c) {
            let i = geo.index(n);
            // A diagonal step needs both cells beside it passable, as the MDP planner's moves do
            // (no corner cutting): a region joined only corner to corner is two regions to the
            // robot, and goals validated across it were rejected when their task started.
            let diagonal = n.x != c.x && n.y != c.y;
            if diagonal && !(passable(Cell::new(n.x, c.y)) && passable(Cell::new(c.x, n.y))) {
                continue;
            }
            if !seen[i] && passable(n) {
                seen[i] = true;
                count += 1;
                queue.push_back(n);
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ascii::parse_ascii_map;

    #[test]
    fn goals_where_the_laser_sees_nothing_are_named() {
        // A 3 m × 3 m walled room at the west end of 30 m × 3 m that reads free.
        let mut g =
            OccupancyGrid::filled(300, 30, 0.1, appeal_core::Pose2::IDENTITY, Occupancy::Free);
        for k in 0..30 {
            for c in [
                Cell::new(0, k),
                Cell::new(29, k),
                Cell::new(k, 0),
                Cell::new(k, 29),
            ] {
                g.set(c, Occupancy::Occupied);
            }
        }
        let field = DistanceField::from_grid(&g, Obstacles::OccupiedOrUnknown);
        let goal = |name: &str, x: f64| Goal {
            name: name.into(),
            x,
            y: 1.5,
        };
        let inside = [goal("in", 1.5)];
        validate_goal_views(&field, 8.0, 0.6, &inside).unwrap();
        let e = validate_goal_views(&field, 8.0, 0.6, &[goal("in", 1.5), goal("out", 25.0)])
            .unwrap_err();
        match &e {
            MapError::GoalUnseen {
                name, share_pct, ..
            } => {
                assert_eq!((name.as_str(), *share_pct), ("out", 0.0))
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("\"out\"") && e.to_string().contains("free_thresh"));
        // Off the map is validate_goals' to report.
        validate_goal_views(&field, 8.0, 0.6, &[goal("off", -5.0)]).unwrap();
    }

    const TWO_ROOMS: &str = "
        resolution 0.1
        ###########
        #A...#...B#
        #....#....#
        #....#....#
        #...C#....#
        ###########
    ";

    fn check(goals: &[&str], radius: f64) -> Result<(), MapError> {
        let m = parse_ascii_map(TWO_ROOMS, "two rooms").unwrap();
        let gs: Vec<Goal> = goals.iter().map(|n| m.point(n).unwrap().clone()).collect();
        validate_goals_for_radius(&m.grid, radius, &gs)
    }

    /// g4s office, spread goals: two rooms joined only where two cells touch at a corner passed
    /// validation, and the planner (no corner cutting) rejected every task between them.
    #[test]
    fn rooms_touching_only_at_a_corner_are_not_connected() {
        let m = parse_ascii_map(
            "
            resolution 0.1
            #######
            #A.####
            #..####
            ###..B#
            ###...#
            #######
            ",
            "corner",
        )
        .unwrap();
        let gs: Vec<Goal> = ["A", "B"]
            .iter()
            .map(|n| m.point(n).unwrap().clone())
            .collect();
        assert!(matches!(
            validate_goals_for_radius(&m.grid, 0.0, &gs),
            Err(MapError::GoalUnreachable { .. })
        ));
    }

    #[test]
    fn same_room_is_reachable_other_room_is_not() {
        check(&["A", "C"], 0.1).unwrap();
        match check(&["A", "B"], 0.1) {
            Err(MapError::GoalUnreachable { name, from, .. }) => {
                assert_eq!((name.as_str(), from.as_str()), ("B", "A"));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn too_close_duplicate_off_map_and_not_free() {
        assert!(matches!(
            check(&["A"], 0.15),
            Err(MapError::GoalTooClose { ref name, .. }) if name == "A"
        ));
        assert!(matches!(
            check(&["A", "A"], 0.1),
            Err(MapError::GoalDuplicate {
                first: 0,
                second: 1,
                ..
            })
        ));
        let m = parse_ascii_map(TWO_ROOMS, "two rooms").unwrap();
        let off = [Goal {
            name: "far".into(),
            x: 5.0,
            y: 0.2,
        }];
        assert!(matches!(
            validate_goals_for_radius(&m.grid, 0.1, &off),
            Err(MapError::GoalOffMap { .. })
        ));
        let wall = [Goal {
            name: "wall".into(),
            x: 0.55,
            y: 0.25,
        }];
        let e = validate_goals_for_radius(&m.grid, 0.1, &wall).unwrap_err();
        assert!(
            matches!(
                e,
                MapError::GoalNotFree {
                    found: Occupancy::Occupied,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().starts_with("goal \"wall\""), "{e}");
    }

    #[test]
    fn the_map_edge_is_a_wall() {
        // No walls at all: the distance field is infinite everywhere, yet a goal 0.02 m from the
        // edge leaves no room for the robot (the simulator refuses such a start pose).
        let m = parse_ascii_map(
            "resolution 0.1\n..........\n..........\n..........\n",
            "open",
        )
        .unwrap();
        let goal = |name: &str, x, y| Goal {
            name: name.into(),
            x,
            y,
        };
        let e = validate_goals_for_radius(&m.grid, 0.15, &[goal("edge", 0.02, 0.15)]).unwrap_err();
        assert!(matches!(e, MapError::GoalNearEdge { .. }), "{e:?}");
        assert!(e.to_string().contains("too close to the map's edge"), "{e}");
        // The middle row is two cells from both long edges.
        validate_goals_for_radius(&m.grid, 0.15, &[goal("mid", 0.25, 0.15)]).unwrap();

        // Two rooms joined by a three-row gap under a wall, along the map's bottom edge. The
        // distance field alone gives the gap 0.3 m (three cells at its bottom row); with the edge
        // as a wall the gap is 0.2 m wide at its best (its middle row).
        let gap = "
            resolution 0.1
            .......#.......
            .......#.......
            .......#.......
            ..A....#....B..
            .......#.......
            .......#.......
            ...............
            ...............
            ...............
        ";
        let m = parse_ascii_map(gap, "gap at the edge").unwrap();
        let gs: Vec<Goal> = ["A", "B"].map(|n| m.point(n).unwrap().clone()).into();
        validate_goals_for_radius(&m.grid, 0.2, &gs).unwrap();
        assert!(matches!(
            validate_goals_for_radius(&m.grid, 0.25, &gs),
            Err(MapError::GoalUnreachable { .. })
        ));
    }

    #[test]
    fn radius_and_field_are_checked() {
        let m = parse_ascii_map(TWO_ROOMS, "two rooms").unwrap();
        let a = [m.point("A").unwrap().clone()];
        assert!(matches!(
            validate_goals_for_radius(&m.grid, f64::NAN, &a),
            Err(MapError::GoalRadius { .. })
        ));
        let other = parse_ascii_map("resolution 0.1\n.A.\n", "small").unwrap();
        let field = DistanceField::from_grid(&other.grid, Obstacles::OccupiedOrUnknown);
        assert!(matches!(
            validate_goals(&m.grid, &field, 0.1, &a),
            Err(MapError::FieldMismatch { .. })
        ));
        // No goals is trivially valid.
        validate_goals_for_radius(&m.grid, 0.1, &[]).unwrap();
    }

    #[test]
    fn yaml_round_trip_and_unknown_fields() {
        let goals = vec![
            Goal {
                name: "g0".into(),
                x: 1.5,
                y: 2.0,
            },
            Goal {
                name: "room: 12".into(),
                x: 0.1 + 0.2,
                y: -3.0,
            },
            Goal {
                name: "yes".into(),
                x: f64::INFINITY,
                y: -1e300,
            },
        ];
        let text = goals_to_yaml(&goals);
        assert_eq!(parse_goals(&text, Path::new("g.yaml")).unwrap(), goals);
        let e = parse_goals("goals: [{name: g0, x: 1, y: 2, z: 3}]", Path::new("g.yaml"));
        match e {
            Err(MapError::Yaml { message, line, .. }) => {
                assert!(message.contains("unknown field `z`"), "{message}");
                assert_eq!(line, Some(1));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            parse_goals(&goals_to_yaml(&[]), Path::new("g.yaml")).unwrap(),
            vec![]
        );
    }
}
