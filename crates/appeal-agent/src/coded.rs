//! CODED: hand-written transformation rules for choosing MDPgoto's expansion.
//!
//! The paper compares plan projection with "a set of carefully hand-coded transformation rules"
//! (Section 5). Ours read the optimal path ahead of the robot and pick a far target where the
//! robot can keep its speed and a near one where it must be careful. First matching rule wins:
//!
//! 1. **Goal in reach** — the goal is nearer than the longest expansion and the way there is
//!    straight (straightness ≥ `straight_far`) with no narrow-passage cell: the longest expansion
//!    (aim at the goal itself).
//! 2. **Door or sharp turn close ahead** — a narrow-passage cell within `near` metres of path, or
//!    more than `sharp_turn` of turning within them: the shortest expansion.
//! 3. **Long straight** — the next `far` metres are straight (straightness ≥ `straight_far`,
//!    turning ≤ `gentle_turn`) with no narrow-passage cell: the longest expansion.
//! 4. **Short straight** — the next `mid` metres are straight (straightness ≥ `straight_mid`):
//!    the middle expansion.
//! 5. Otherwise the shortest expansion.
//!
//! The thresholds were set by hand by looking at runs on shared real maps (Willow Garage, the
//! Yujin office) and the generated office with other seeds than any evaluation uses — never on the
//! evaluation runs of the experiments.

use crate::expansion::{Choice, ExpansionPolicy, Situation};
use appeal_map::PassageClass;
use appeal_mdp::Path;
use serde::{Deserialize, Serialize};

/// The thresholds of the CODED rules.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CodedRules {
    /// Look-ahead of rule 2, m. Default 1.5.
    pub near: f64,
    /// Look-ahead of rule 4, m. Default 2.
    pub mid: f64,
    /// Look-ahead of rule 3, m. Default 4.
    pub far: f64,
    /// Turning that counts as sharp within `near`, rad. Default 45°.
    pub sharp_turn: f64,
    /// Turning still counted as straight within `far`, rad. Default 20°.
    pub gentle_turn: f64,
    /// Straightness (straight-line distance over path length) for rules 1 and 3. Default 0.97.
    pub straight_far: f64,
    /// Straightness for rule 4. Default 0.95.
    pub straight_mid: f64,
}

impl Default for CodedRules {
    fn default() -> Self {
        CodedRules {
            near: 1.5,
            mid: 2.0,
            far: 4.0,
            sharp_turn: 45f64.to_radians(),
            gentle_turn: 20f64.to_radians(),
            straight_far: 0.97,
            straight_mid: 0.95,
        }
    }
}

/// The CODED expansion policy.
#[derive(Clone, Debug, Default)]
pub struct CodedPolicy {
    rules: CodedRules,
}

impl CodedPolicy {
    pub fn new(rules: CodedRules) -> Self {
        CodedPolicy { rules }
    }

    /// Which rule fires (1–5) and the expansion distance it asks for: `Short`, `Mid`, `Long`.
    pub fn rule(&self, s: &Situation<'_>) -> (u8, Reach) {
        let r = &self.rules;
        let path = s.path;
        let len = path.length();
        let narrow_within = |d: f64| {
            path.cells_between(0.0, d.min(len))
                .iter()
                .any(|&c| s.world.segmentation().class_at(c) == Some(PassageClass::NarrowPassage))
        };
        let longest = s.candidates.last().map_or(0.0, |c| c.distance);
        if len <= longest && straight(path, 0.0, len) >= r.straight_far && !narrow_within(len) {
            return (1, Reach::Long);
        }
        if narrow_within(r.near) || path.turning(0.0, r.near.min(len)) > r.sharp_turn {
            return (2, Reach::Short);
        }
        let far = r.far.min(len);
        if straight(path, 0.0, far) >= r.straight_far
            && path.turning(0.0, far) <= r.gentle_turn
            && !narrow_within(far)
        {
            return (3, Reach::Long);
        }
        if straight(path, 0.0, r.mid.min(len)) >= r.straight_mid {
            return (4, Reach::Mid);
        }
        (5, Reach::Short)
    }
}

/// How far ahead a rule wants the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reach {
    Short,
    Mid,
    Long,
}

fn straight(path: &Path, s0: f64, s1: f64) -> f64 {
    if s1 - s0 < 1e-6 {
        1.0
    } else {
        path.straightness(s0, s1)
    }
}

impl ExpansionPolicy for CodedPolicy {
    fn name(&self) -> String {
        "CODED".into()
    }

    fn choose(&mut self, s: &Situation<'_>) -> Choice {
        let n = s.candidates.len();
        let index = match self.rule(s).1 {
            Reach::Short => 0,
            Reach::Mid => n / 2,
            Reach::Long => n - 1,
        };
        Choice::plain(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::AgentConfig;
    use crate::expansion::candidates;
    use crate::world::World;
    use appeal_core::{Pose2, Vec2};
    use appeal_map::parse_ascii_map;
    use std::time::Duration;

    /// A walled room `w` × `h` cells at 0.1 m; `door_x` puts a wall across it at that column
    /// with a 0.9 m door in its middle.
    fn world(w: usize, h: usize, door_x: Option<usize>) -> World {
        let mut text = String::from("resolution 0.1\n");
        for y in 0..h {
            for x in 0..w {
                let border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
                let wall = door_x.is_some_and(|d| (d..d + 2).contains(&x))
                    && !(h / 2 - 4..h / 2 + 5).contains(&y);
                text.push(if border || wall { '#' } else { '.' });
            }
            text.push('\n');
        }
        let map = parse_ascii_map(&text, "room").unwrap();
        World::new(map.grid, AgentConfig::default()).unwrap()
    }

    /// The rule CODED applies on `path` from its first point.
    fn rule(world: &World, path: &Path) -> (u8, Reach, usize) {
        let goal = *path.points().last().unwrap();
        let start = path.points()[0];
        let nav_policy = world.policy(goal).unwrap();
        let cands = candidates(world.config(), path, goal);
        let s = Situation {
            world,
            nav_policy: &nav_policy,
            goal,
            pose: Pose2::new(start.x, start.y, 0.0),
            speed: 0.0,
            path,
            candidates: &cands,
            now: Duration::ZERO,
        };
        let mut coded = CodedPolicy::default();
        let (n, reach) = coded.rule(&s);
        (n, reach, coded.choose(&s).index)
    }

    /// The rule CODED applies in an open room on the polyline through `points`.
    fn rule_in_a_room(points: &[(f64, f64)]) -> (u8, Reach, usize) {
        let path = Path::from_points(points.iter().map(|&(x, y)| Vec2::new(x, y)).collect());
        rule(&world(120, 80, None), &path)
    }

    #[test]
    fn rule_1_goal_in_reach_on_a_straight_way() {
        assert_eq!(
            rule_in_a_room(&[(2.0, 4.0), (5.0, 4.0)]),
            (1, Reach::Long, 2)
        );
    }

    #[test]
    fn rule_2_sharp_turn_close_ahead() {
        assert_eq!(
            rule_in_a_room(&[(2.0, 2.0), (3.0, 2.0), (3.0, 7.0)]),
            (2, Reach::Short, 0)
        );
    }

    #[test]
    fn rule_2_door_close_ahead() {
        let w = world(120, 60, Some(60));
        let start = Vec2::new(5.2, 3.0);
        let path = w
            .policy(Vec2::new(9.0, 3.0))
            .unwrap()
            .path_from(start)
            .unwrap();
        let narrow = path
            .cells_between(0.0, 1.5)
            .iter()
            .any(|&c| w.segmentation().class_at(c) == Some(PassageClass::NarrowPassage));
        assert!(narrow, "the door is a narrow passage within 1.5 m");
        assert!(path.turning(0.0, 1.5) <= 45f64.to_radians());
        assert_eq!(rule(&w, &path), (2, Reach::Short, 0));
    }

    #[test]
    fn rule_3_long_straight() {
        assert_eq!(
            rule_in_a_room(&[(1.0, 4.0), (11.0, 4.0)]),
            (3, Reach::Long, 2)
        );
    }

    #[test]
    fn rule_4_short_straight_then_a_bend() {
        // Straight for 2.5 m, then 40° of turning: too much for rule 3, not within rule 2's 1.5 m.
        let (c, s) = (40f64.to_radians().cos(), 40f64.to_radians().sin());
        assert_eq!(
            rule_in_a_room(&[(1.0, 2.0), (3.5, 2.0), (3.5 + 5.0 * c, 2.0 + 5.0 * s)]),
            (4, Reach::Mid, 1)
        );
    }

    #[test]
    fn rule_5_otherwise_the_shortest() {
        // A right angle at 1.6 m: beyond rule 2's look-ahead, but the next 2 m are not straight.
        assert_eq!(
            rule_in_a_room(&[(1.0, 2.0), (2.6, 2.0), (2.6, 7.0)]),
            (5, Reach::Short, 0)
        );
    }
}
