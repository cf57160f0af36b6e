//! Replanning a running task's navigation policy: around what the world model sees, and around
//! gaps the robot failed to get through.
//!
//! The executive owns when to replan (each tick, after a failed SetTarget); this module owns how,
//! so the rules can be read and tested without a plan or a robot. The navigation policy and the
//! gaps shut for one task live together in a [`Route`]: every rule here reads or changes both.
//!
//! Two rules keep the robot from replanning itself into a corner:
//! - a new policy is adopted only while the robot still has a way to the goal with it (seen
//!   obstacles that cut it off are more likely a mapping error than a building that closed);
//!   when none is left, only what lies near the robot is kept ([`SEEN_NEAR`]);
//! - a gap the robot could not get through is shut only while what narrowed it is still seen.

use crate::world::World;
use crate::world_model::WorldModel;
use appeal_core::Vec2;
use appeal_localization::Changes;
use appeal_map::{Cell, OccupancyGrid};
use appeal_mdp::{Path, PlanError, Policy, Replan};
use serde::{Serialize, Serializer};
use std::collections::HashSet;
use std::fmt;
use std::sync::Arc;

/// What a replanning did to the running task's navigation policy.
#[derive(Clone, Debug, PartialEq)]
pub enum ReplanKind {
    /// New obstacles; the policy was repaired locally.
    Repaired,
    /// The policy was computed again from the static map's.
    Recomputed,
    /// New obstacles that do not change the policy.
    Unchanged,
    /// The new policy leaves no way to the goal; the old one is kept.
    Rejected,
    /// Recomputed with only the obstacles near the robot, after everything seen left no way.
    RecomputedNearOnly,
    /// A gap ahead the robot failed in was shut.
    GapShut,
    /// A gap ahead was left open: it is the only way to the goal.
    GapNotShut,
    /// Planning failed (the goal itself became blocked); the old policy is kept.
    Failed(PlanError),
}

impl fmt::Display for ReplanKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReplanKind::Repaired => f.write_str("repaired"),
            ReplanKind::Recomputed => f.write_str("recomputed"),
            ReplanKind::Unchanged => f.write_str("unchanged"),
            ReplanKind::Rejected => f.write_str("rejected: no way to the goal with them"),
            ReplanKind::RecomputedNearOnly => {
                f.write_str("recomputed: obstacles out of sight left out")
            }
            ReplanKind::GapShut => f.write_str("gap shut"),
            ReplanKind::GapNotShut => f.write_str("gap not shut: no other way to the goal"),
            ReplanKind::Failed(e) => write!(f, "failed: {e}"),
        }
    }
}

/// Serialized as its text, e.g. `"repaired"`, `"failed: …"`.
impl Serialize for ReplanKind {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl From<Replan> for ReplanKind {
    fn from(r: Replan) -> Self {
        match r {
            Replan::Unchanged => ReplanKind::Unchanged,
            Replan::Recomputed => ReplanKind::Recomputed,
            Replan::Repaired(_) => ReplanKind::Repaired,
        }
    }
}

/// A replanning after the world model changed or a gap was shut.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Replanned {
    /// Cells that became obstacles (unexpected ones, or a gap's plug), and cells that cleared.
    pub added: usize,
    pub cleared: usize,
    pub kind: ReplanKind,
    /// CPU time of the replanning, µs (for reports; never used in a decision).
    pub micros: u64,
}

/// A gap the execution layer shut: the cells that close it, and the seen obstacle cells that
/// narrowed it. Once none of those is seen any more (a person walked on), the gap opens again at
/// the next recomputation.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ShutGap {
    pub cells: Vec<Cell>,
    pub by: Vec<Cell>,
}

/// The running task's way to its goal: its navigation policy and the gaps shut in it.
pub(crate) struct Route {
    pub goal: Vec2,
    pub nav_policy: Arc<Policy>,
    /// They stay in `nav_policy` through every replan while what narrowed them is seen.
    pub shut: Vec<ShutGap>,
}

/// Seen obstacles within this distance of the robot (m) count when everything seen leaves no
/// way to the goal.
pub(crate) const SEEN_NEAR: f64 = 5.0;

impl Route {
    /// Every cell of the gaps shut.
    pub fn shut_cells(&self) -> impl Iterator<Item = Cell> + '_ {
        self.shut.iter().flat_map(|g| g.cells.iter().copied())
    }

    /// Adopts `p` if the robot at `here` still has a way to the goal with it.
    fn adopt(&mut self, p: Policy, kind: ReplanKind, here: Vec2) -> ReplanKind {
        if p.path_from(here).is_ok() {
            self.nav_policy = Arc::new(p);
            kind
        } else {
            ReplanKind::Rejected
        }
    }
}

/// Brings the route up to date with the world model: recomputed from the static map when
/// obstacles cleared (`clear`), repaired around new ones in `changes`. `None` when there was
/// nothing to do. `micros` is left 0 for the caller to fill in.
pub(crate) fn after_changes(
    world: &World,
    route: &mut Route,
    wm: &WorldModel,
    changes: Option<&Changes>,
    clear: bool,
    here: Vec2,
) -> Option<Replanned> {
    let added = changes.map_or(0, |c| c.newly_occupied.len());
    let mut cleared = 0;
    let kind = if clear {
        // Something moved away: start again from the static map's policy and add what is
        // still there.
        cleared = changes.map_or(0, |c| c.cleared.len());
        let mut cells = wm.obstacles();
        // Gaps stay shut while something that narrowed them is still there.
        let seen: HashSet<Cell> = cells.iter().copied().collect();
        route.shut.retain(|g| g.by.iter().any(|c| seen.contains(c)));
        cells.extend(route.shut_cells());
        match fresh_policy(world, route.goal, &cells) {
            Ok(p) => route.adopt(p, ReplanKind::Recomputed, here),
            Err(e) => ReplanKind::Failed(e),
        }
    } else if let Some(c) = changes.filter(|_| added > 0) {
        let mut p = (*route.nav_policy).clone();
        match p.add_obstacles(&c.newly_occupied) {
            Ok(r) => route.adopt(p, r.into(), here),
            Err(e) => ReplanKind::Failed(e),
        }
    } else {
        return None;
    };
    // What the robot saw far away it has not seen since: a person who stood in a passage has
    // likely walked on. When what the world model holds leaves no way to the goal, plan with
    // only what lies near the robot (and no shut gaps) and go and look (regression
    // `what_lies_out_of_sight_is_left_out_when_nothing_else_leaves_a_way`).
    let kind = if kind == ReplanKind::Rejected {
        let grid = world.grid();
        let near: Vec<Cell> = wm
            .obstacles()
            .into_iter()
            .filter(|&c| grid.to_world(c).distance(here) <= SEEN_NEAR)
            .collect();
        match fresh_policy(world, route.goal, &near) {
            Ok(p) if p.path_from(here).is_ok() => {
                route.shut.clear();
                route.nav_policy = Arc::new(p);
                ReplanKind::RecomputedNearOnly
            }
            Ok(_) => kind,
            Err(e) => ReplanKind::Failed(e),
        }
    } else {
        kind
    };
    Some(Replanned {
        added,
        cleared,
        kind,
        micros: 0,
    })
}

/// The static map's policy for `goal` with `cells` added as obstacles.
fn fresh_policy(world: &World, goal: Vec2, cells: &[Cell]) -> Result<Policy, PlanError> {
    let mut p = (*world.policy(goal)?).clone();
    p.add_obstacles(cells)?;
    Ok(p)
}

/// What [`shut_gap_ahead`] did.
pub(crate) struct GapReplan {
    pub replanned: Replanned,
    /// The length of the new way to the goal when the gap was shut, m.
    pub way: Option<f64>,
}

/// After SetTarget failed Blocked, Stuck or Timeout: shuts the gaps on the path ahead that a
/// seen obstacle (`seen_cells`) narrows below what the behaviour layer can pass, so the next
/// attempt of MDPgoto plans another way — if another way remains. `None` when there is no such
/// gap. `micros` is left 0 for the caller to fill in.
///
/// The cost map lets the robot through any gap wider than twice its radius (0.25 m); the
/// dynamic window needs its floor radius and margin on either side (≈ 0.33 m). A gap the map
/// shows (a door) was built for the robot; a gap beside a box is as wide as the scan says.
pub(crate) fn shut_gap_ahead(
    world: &World,
    route: &mut Route,
    seen_cells: &[Cell],
    here: Vec2,
) -> Option<GapReplan> {
    if seen_cells.is_empty() {
        return None;
    }
    let path = route.nav_policy.path_from(here).ok()?;
    let behaviour = world.behaviour();
    let need = behaviour.config().dwa.floor_radius() + 0.03;
    let clearance = |q| behaviour.clearance().at(q);
    let gap = gap_plug(world.grid(), clearance, need, seen_cells, &path, here)?;
    let added = gap.cells.len();
    let mut p = (*route.nav_policy).clone();
    let (kind, way) = match p.add_obstacles(&gap.cells) {
        Ok(_) => match p.path_from(here) {
            Ok(way) => {
                route.nav_policy = Arc::new(p);
                route.shut.push(gap);
                (ReplanKind::GapShut, Some(way.length()))
            }
            Err(_) => (ReplanKind::GapNotShut, None),
        },
        Err(e) => (ReplanKind::Failed(e), None),
    };
    Some(GapReplan {
        replanned: Replanned {
            added,
            cleared: 0,
            kind,
            micros: 0,
        },
        way,
    })
}

/// How far along the path ahead gaps are looked for, m.
const AHEAD: f64 = 2.5;
/// Radius of the disc of cells that closes a gap, m: the cost map grows it by the robot's radius,
/// so it closes any gap narrower than 2 × (0.1 + 0.25) m — all the robot cannot pass.
const PLUG: f64 = 0.1;
/// Points of the path nearer than this to the robot are not plugged (m): PLUG plus the cost
/// map's radius plus a margin, so the robot's own cell stays traversable.
const NEAR: f64 = 0.45;

/// The gap geometry: the cells that plug every point of `path` within [`AHEAD`] of `here` that
/// lies in a gap narrower than `2 × need` between a seen obstacle cell and what lies across it
/// (the map's clearance, or another seen cell), sorted; `None` when there is none.
pub(crate) fn gap_plug(
    grid: &OccupancyGrid,
    clearance: impl Fn(Vec2) -> f64,
    need: f64,
    seen_cells: &[Cell],
    path: &Path,
    here: Vec2,
) -> Option<ShutGap> {
    let res = grid.resolution();
    let seen: Vec<Vec2> = seen_cells.iter().map(|&c| grid.to_world(c)).collect();
    if seen.is_empty() {
        return None;
    }
    let mut plug = Vec::new();
    let mut by = Vec::new();
    let mut s = 0.0;
    while s <= AHEAD.min(path.length()) {
        let Some(q) = path.point_at(s) else { break };
        s += res;
        // A plug grown by the cost map's radius must not cover the robot: MDPgoto plans from
        // where it stands.
        if q.distance(here) < NEAR {
            continue;
        }
        // To the seen cell's near edge, not its centre: the wall's clearance is to its surface
        // too, and a gap measured a cell too wide is one the robot fails in.
        let (nearest, to_seen) = seen
            .iter()
            .enumerate()
            .map(|(i, &o)| (i, o.distance(q)))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let to_seen = to_seen - 0.5 * res;
        // Across the gap: the wall, or another seen obstacle on the far side of q.
        let toward = seen[nearest] - q;
        let across = seen
            .iter()
            .filter(|&&o| (o - q).dot(toward) < 0.0)
            .map(|&o| o.distance(q) - 0.5 * res)
            .fold(clearance(q), f64::min);
        if to_seen < need + 0.2 && to_seen + across < 2.0 * need {
            by.push(seen_cells[nearest]);
            if let Some(c) = grid.to_cell(q) {
                plug.extend(disc(grid, c, PLUG));
            }
        }
    }
    if plug.is_empty() {
        return None;
    }
    plug.sort_unstable();
    plug.dedup();
    by.sort_unstable();
    by.dedup();
    Some(ShutGap { cells: plug, by })
}

/// The cells of `grid` whose centres lie within `radius` (m) of cell `c`'s, row by row.
fn disc(grid: &OccupancyGrid, c: Cell, radius: f64) -> impl Iterator<Item = Cell> + '_ {
    let res = grid.resolution();
    let r = (radius / res).ceil() as i64;
    (-r..=r)
        .flat_map(move |dy| (-r..=r).map(move |dx| (dx, dy)))
        .filter_map(move |(dx, dy)| {
            let (x, y) = (c.x as i64 + dx, c.y as i64 + dy);
            ((dx * dx + dy * dy) as f64 * res * res <= radius * radius
                && x >= 0
                && y >= 0
                && (x as usize) < grid.width()
                && (y as usize) < grid.height())
            .then(|| Cell::new(x as usize, y as usize))
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_map::parse_ascii_map;

    /// Open floor, 6 m × 2 m at 0.1 m.
    fn grid() -> OccupancyGrid {
        let mut text = String::from("resolution 0.1\n");
        for _ in 0..20 {
            text.push_str(&".".repeat(60));
            text.push('\n');
        }
        parse_ascii_map(&text, "floor").unwrap().grid
    }

    /// What the behaviour layer needs on either side of the robot, m.
    const NEED: f64 = 0.36;

    fn path() -> Path {
        Path::from_points(vec![Vec2::new(0.55, 1.05), Vec2::new(5.55, 1.05)])
    }

    fn cells(g: &OccupancyGrid, points: &[(f64, f64)]) -> Vec<Cell> {
        points
            .iter()
            .map(|&(x, y)| g.to_cell(Vec2::new(x, y)).unwrap())
            .collect()
    }

    fn plug(wall: f64, seen: &[(f64, f64)]) -> Option<ShutGap> {
        let g = grid();
        let seen = cells(&g, seen);
        gap_plug(&g, |_| wall, NEED, &seen, &path(), Vec2::new(0.55, 1.05))
    }

    #[test]
    fn a_box_near_the_wall_shuts_the_gap_beside_it() {
        let g = grid();
        // The wall 0.3 m across the path, the box's near edge 0.15 m from it: 0.45 m < 2 × 0.36.
        let gap = plug(0.3, &[(2.05, 0.85)]).expect("a gap");
        assert_eq!(gap.by, cells(&g, &[(2.05, 0.85)]));
        assert!(
            gap.cells
                .contains(&g.to_cell(Vec2::new(2.05, 1.05)).unwrap())
        );
        assert!(
            gap.cells.windows(2).all(|w| w[0] < w[1]),
            "sorted, no repeats"
        );
        // Every plug cell lies within PLUG of the path (one cell of rounding) and not beside the
        // robot.
        for &c in &gap.cells {
            let w = g.to_world(c);
            assert!((w.y - 1.05).abs() <= PLUG + 1e-9, "{w:?}");
            assert!(w.x > 0.55 + NEAR - PLUG - 0.1, "{w:?}");
        }
    }

    #[test]
    fn a_gap_wide_enough_stays_open() {
        assert_eq!(plug(1.0, &[(2.05, 0.85)]), None);
        assert_eq!(plug(0.3, &[]), None);
    }

    #[test]
    fn gaps_beyond_the_look_ahead_stay_open() {
        assert!(plug(0.3, &[(2.95, 0.85)]).is_some());
        assert_eq!(plug(0.3, &[(4.05, 0.85)]), None);
    }

    #[test]
    fn the_robot_s_own_place_is_never_plugged() {
        // A box right beside the robot: the gap is plugged only from NEAR on.
        let g = grid();
        let here = Vec2::new(0.55, 1.05);
        let gap = plug(0.3, &[(0.65, 0.85)]).expect("a gap ahead");
        assert!(!gap.cells.contains(&g.to_cell(here).unwrap()));
        for &c in &gap.cells {
            assert!(g.to_world(c).distance(here) >= NEAR - PLUG - 1e-9, "{c:?}");
        }
    }

    /// Two boxes staggered in a corridor leave a gap between them narrower than either leaves to
    /// the wall: the far side of the gap is the other box (the whole story, on the office
    /// `appeal stress` found it in: `a_gap_between_two_boxes_is_shut` in appeal-lab).
    #[test]
    fn two_staggered_boxes_shut_the_gap_between_them() {
        assert_eq!(plug(1.0, &[(2.05, 0.85)]), None);
        assert_eq!(plug(1.0, &[(2.35, 1.35)]), None);
        let gap = plug(1.0, &[(2.05, 0.85), (2.35, 1.35)]).expect("a gap");
        assert!(!gap.by.is_empty());
    }

    #[test]
    fn the_plug_disc_is_clipped_to_the_grid() {
        let g = grid();
        assert_eq!(disc(&g, Cell::new(5, 5), 0.1).count(), 5);
        let corner: Vec<Cell> = disc(&g, Cell::new(0, 0), 0.1).collect();
        assert_eq!(
            corner,
            vec![Cell::new(0, 0), Cell::new(1, 0), Cell::new(0, 1)]
        );
    }

    #[test]
    fn replan_kinds_read_as_before() {
        assert_eq!(ReplanKind::Repaired.to_string(), "repaired");
        assert_eq!(
            ReplanKind::Rejected.to_string(),
            "rejected: no way to the goal with them"
        );
        assert_eq!(
            serde_json::to_string(&ReplanKind::GapShut).unwrap(),
            "\"gap shut\""
        );
    }
}
