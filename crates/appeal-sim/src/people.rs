//! People walking through the true world: discs that walk between random free points along
//! wall-free paths, pause, and walk on.
//!
//! A person's walkable cells are those whose every point keeps the person's disc off the walls and
//! boxes (safe distance ≥ radius), restricted to the piece of free space the robot starts in. A
//! trip goes to a random walkable cell within `trip_range`, along an A* path ([`crate::astar`]) over 8-neighbour cell
//! steps (no corner cutting) shortened by line-of-sight string pulling; every segment is checked
//! cell by cell, so a person's disc never touches a wall. People pass through each other. They never
//! walk through the robot: a step that would overlap it is not taken, and counts as bumping it.

use crate::PeopleConfig;
use crate::astar::{GridAstar, Moves};
use crate::world::StaticWorld;
use appeal_core::Vec2;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// A person held up by the robot tries at most this many ways before pausing a second.
const MAX_AWAY_PLANS: usize = 8;

/// How far (m) a person keeping out of the robot's way looks for somewhere to go.
const AWAY_RANGE: f64 = 4.0;

/// The least distance from `point` to the way `from → path[0] → path[1] → …`.
fn closest_approach(from: Vec2, path: &[Vec2], point: Vec2) -> f64 {
    let mut a = from;
    let mut best = from.distance(point);
    for &b in path {
        let ab = b - a;
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 {
            ((point - a).dot(ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((a + ab * t).distance(point));
        a = b;
    }
    best
}

/// A person in the true world (ground truth; the robot only sees them in its laser).
#[derive(Clone, Debug, PartialEq)]
pub struct Person {
    position: Vec2,
    velocity: Vec2,
    radius: f64,
    activity: Activity,
    /// Physics steps spent held up by the robot on the current trip.
    held: u64,
    /// Where the robot stood when it last held this person up, and the step until which they
    /// keep away from there (`keep_away`).
    keep_away: Option<(Vec2, u64)>,
}

#[derive(Clone, Debug, PartialEq)]
enum Activity {
    Pausing {
        until: u64,
    },
    Walking {
        path: Vec<Vec2>,
        next: usize,
        speed: f64,
    },
}

impl Person {
    /// Where the person stands, world frame, m.
    pub fn position(&self) -> Vec2 {
        self.position
    }

    /// The person's velocity during the last physics step, m/s.
    pub fn velocity(&self) -> Vec2 {
        self.velocity
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The end of the current trip, if walking.
    pub fn destination(&self) -> Option<Vec2> {
        match &self.activity {
            Activity::Walking { path, .. } => path.last().copied(),
            Activity::Pausing { .. } => None,
        }
    }
}

/// All people of a run and what they walk on.
#[derive(Clone, Debug)]
pub(crate) struct Crowd {
    pub(crate) people: Vec<Person>,
    config: PeopleConfig,
    rng: ChaCha8Rng,
    /// Walkable cells in the robot's piece of free space.
    member: Vec<bool>,
    members: Vec<u32>,
    width: usize,
    height: usize,
    dt: f64,
    patience_steps: u64,
    keep_away_steps: u64,
    robot_radius: f64,
    astar: GridAstar,
    /// A*'s moves over the walkable cells.
    moves: Moves,
}

impl Crowd {
    /// Places `config.count` people at least `robot_radius + radius + 0.5 m` from the robot's
    /// start. `None` (with the number placed) when they do not fit.
    pub(crate) fn new(
        world: &StaticWorld,
        config: &PeopleConfig,
        robot_start: Vec2,
        robot_radius: f64,
        dt: f64,
        mut rng: ChaCha8Rng,
    ) -> Result<Self, usize> {
        let (width, height) = (world.geometry.width, world.geometry.height);
        let mut crowd = Crowd {
            people: Vec::with_capacity(config.count),
            config: config.clone(),
            rng: rng.clone(),
            member: Vec::new(),
            members: Vec::new(),
            width,
            height,
            dt,
            patience_steps: (config.patience / dt).ceil() as u64,
            keep_away_steps: (config.keep_away / dt).ceil() as u64,
            robot_radius,
            astar: GridAstar::default(),
            moves: Moves::default(),
        };
        if config.count == 0 {
            return Ok(crowd);
        }
        let rc = (config.radius * world.inv_res) as f32;
        let walkable: Vec<bool> = world.safe.iter().map(|&s| s >= rc).collect();
        let mut member = vec![false; width * height];
        if let Some(s) = nearest(world, &walkable, robot_start, 2.0) {
            member[s] = true;
            let mut queue = VecDeque::from([s]);
            while let Some(i) = queue.pop_front() {
                for (j, _) in neighbours8(i, width, height, &walkable) {
                    if !member[j] {
                        member[j] = true;
                        queue.push_back(j);
                    }
                }
            }
        }
        // In index order (a scan, not a sort of the flood's order).
        let members: Vec<u32> = (0..member.len() as u32)
            .filter(|&i| member[i as usize])
            .collect();
        let min_gap = robot_radius + config.radius + 0.5;
        for _ in 0..config.count {
            if members.is_empty() {
                break;
            }
            let mut placed = None;
            for _ in 0..1000 {
                let i = members[rng.random_range(0..members.len())] as usize;
                let p = world.geometry.to_world(world.geometry.cell(i));
                if p.distance(robot_start) >= min_gap {
                    placed = Some(p);
                    break;
                }
            }
            let Some(p) = placed else { break };
            let pause = rng.random_range(0.0..=config.pause_max);
            crowd.people.push(Person {
                position: p,
                velocity: Vec2::ZERO,
                radius: config.radius,
                activity: Activity::Pausing {
                    until: (pause / dt).ceil() as u64,
                },
                held: 0,
                keep_away: None,
            });
        }
        if crowd.people.len() < config.count {
            return Err(crowd.people.len());
        }
        crowd.moves = Moves::new(width, height, |i| member[i]);
        crowd.member = member;
        crowd.members = members;
        crowd.rng = rng;
        Ok(crowd)
    }

    /// Whether a disc of radius `r` at `p` overlaps a person.
    #[inline]
    pub(crate) fn disc_collides(&self, p: Vec2, r: f64) -> bool {
        self.people.iter().any(|q| {
            let rr = r + q.radius;
            (q.position - p).norm_squared() < rr * rr
        })
    }

    /// One physics step (number `now`, counted from 0) of every person, with the robot at `robot`.
    /// Returns whether someone bumped into the robot.
    pub(crate) fn step(
        &mut self,
        world: &StaticWorld,
        now: u64,
        robot: Vec2,
        robot_r: f64,
    ) -> bool {
        let mut bumped = false;
        for k in 0..self.people.len() {
            bumped |= self.step_person(world, k, now, robot, robot_r);
        }
        bumped
    }

    fn step_person(
        &mut self,
        world: &StaticWorld,
        k: usize,
        now: u64,
        robot: Vec2,
        robot_r: f64,
    ) -> bool {
        let dt = self.dt;
        self.people[k].velocity = Vec2::ZERO;
        let p = &self.people[k];
        let (path, next, speed) = match &p.activity {
            Activity::Pausing { until } => {
                if now >= *until {
                    self.start_trip(world, k, now, None);
                }
                return false;
            }
            Activity::Walking { path, next, speed } => (path, *next, *speed),
        };
        // Walk speed·dt along the path.
        let mut pos = p.position;
        let mut left = speed * dt;
        let mut n = next;
        while left > 0.0 && n < path.len() {
            let to = path[n] - pos;
            let d = to.norm();
            if d <= left {
                pos = path[n];
                left -= d;
                n += 1;
            } else {
                pos += to * (left / d);
                left = 0.0;
            }
        }
        let arrived = n >= path.len();
        let contact = p.radius + robot_r;
        let gap2 = (pos - robot).norm_squared();
        let towards = (pos - p.position).dot(robot - p.position) > 0.0;
        let yields = self.config.avoid_robot && towards && {
            let y = contact + self.config.yield_gap;
            gap2 < y * y
        };
        let bump = !yields && gap2 < contact * contact;
        if yields || bump {
            let p = &mut self.people[k];
            p.held += 1;
            if p.held >= self.patience_steps {
                let p = &mut self.people[k];
                p.keep_away = Some((robot, now + self.keep_away_steps));
                self.start_trip(world, k, now, Some(robot));
            }
            return bump;
        }
        let pause = if arrived {
            self.rng.random_range(0.0..=self.config.pause_max)
        } else {
            0.0
        };
        let p = &mut self.people[k];
        p.velocity = (pos - p.position) * (1.0 / dt);
        p.position = pos;
        if arrived {
            p.activity = Activity::Pausing {
                until: now + 1 + (pause / dt).ceil() as u64,
            };
        } else if let Activity::Walking { next, .. } = &mut p.activity {
            *next = n;
        }
        false
    }

    /// Sends person `k` on a trip to a random walkable cell within `trip_range`; on failure they
    /// pause a second and try again.
    fn start_trip(&mut self, world: &StaticWorld, k: usize, now: u64, away_from: Option<Vec2>) {
        let geo = world.geometry;
        let from = self.people[k].position;
        let fc = world.to_cells(from);
        let start = fc.y.floor() as usize * self.width + fc.x.floor() as usize;
        let keep_away = self.people[k].keep_away.filter(|&(_, until)| now < until);
        // Keeping out of the robot's way, a person looks for somewhere near to step to: drawn
        // from the whole trip range, most destinations of a person in a small room lie beyond
        // the door the robot stands in, every way there is refused, and the person stood still
        // in the doorway (stress, office 32).
        let avoiding = away_from.is_some() || keep_away.is_some();
        let trip_range = if avoiding {
            self.config.trip_range.min(AWAY_RANGE)
        } else {
            self.config.trip_range
        };
        let range = (trip_range * world.inv_res).ceil() as i64;
        let mut path = None;
        let mut plans = 0;
        let reach = self.people[k].radius + self.robot_radius + self.config.yield_gap;
        for _ in 0..64 {
            let x = fc.x.floor() as i64 + self.rng.random_range(-range..=range);
            let y = fc.y.floor() as i64 + self.rng.random_range(-range..=range);
            if !geo.contains(x, y) {
                continue;
            }
            let i = y as usize * self.width + x as usize;
            // Held up by the robot, a person turns round: the next destination does not lie
            // beyond it.
            let behind =
                away_from.is_some_and(|r| (geo.to_world(geo.cell(i)) - from).dot(r - from) > 0.0);
            if !self.member[i] || i == start || behind {
                continue;
            }
            if !self.member[start] {
                break;
            }
            let Some(candidate) = self.plan(world, start, i, from) else {
                break;
            };
            plans += 1;
            // Nor does the way there start past the robot: in a doorway with the robot outside,
            // every destination beyond the door would lead the person straight back into it, and
            // the two stood facing each other until the task ran out of time. Such a person steps
            // back into the room instead, and leaves once the robot is through.
            let towards_robot = away_from.is_some_and(|r| {
                candidate
                    .iter()
                    .find(|q| q.distance(from) > 0.05)
                    .is_some_and(|q| (*q - from).dot(r - from) > 0.0)
            });
            // Nor, for a while after that, any way passing nearer to where the robot stood than
            // the person is now.
            let past_robot = keep_away.is_some_and(|(r, _)| {
                let closest = closest_approach(from, &candidate, r);
                closest < reach.min(from.distance(r) - 0.05)
            });
            if !towards_robot && !past_robot {
                path = Some(candidate);
                break;
            }
            if plans >= MAX_AWAY_PLANS {
                break;
            }
        }
        let speed = self
            .rng
            .random_range(self.config.speed_min..=self.config.speed_max);
        let p = &mut self.people[k];
        p.held = 0;
        p.activity = match path {
            Some(path) => Activity::Walking {
                path,
                next: 0,
                speed,
            },
            None => Activity::Pausing {
                until: now + 1 + (1.0 / self.dt).ceil() as u64,
            },
        };
    }

    /// A* over walkable cells, then string pulling from the person's exact position.
    fn plan(
        &mut self,
        world: &StaticWorld,
        start: usize,
        goal: usize,
        from: Vec2,
    ) -> Option<Vec<Vec2>> {
        // The window reaches trip_range beyond start and goal: detours longer than that are
        // not worth a walk.
        let margin = (self.config.trip_range * world.inv_res).ceil() as usize;
        let cells = self.astar.path(&self.moves, start, goal, margin)?;
        let geo = world.geometry;
        let centre = |i: usize| geo.to_world(geo.cell(i));
        // String pulling: from each anchor, the farthest path cell still in line of sight.
        let mut out = Vec::new();
        let mut anchor = from;
        let mut last_ok = 0;
        let mut j = 1;
        while j < cells.len() {
            if self.line_walkable(world, anchor, centre(cells[j])) {
                last_ok = j;
                j += 1;
            } else {
                let a = centre(cells[last_ok]);
                if a == anchor {
                    // Cannot happen for neighbouring cells; guard against a loop anyway.
                    return None;
                }
                out.push(a);
                anchor = a;
            }
        }
        out.push(centre(cells[cells.len() - 1]));
        Some(out)
    }

    /// Whether every cell the segment `a → b` (world) touches is walkable, corners included.
    fn line_walkable(&self, world: &StaticWorld, a: Vec2, b: Vec2) -> bool {
        let ok = |x: i64, y: i64| {
            x >= 0
                && y >= 0
                && (x as usize) < self.width
                && (y as usize) < self.height
                && self.member[y as usize * self.width + x as usize]
        };
        supercover(world.to_cells(a), world.to_cells(b), ok)
    }
}

/// Whether `ok` holds for every cell the segment `a → b` (cell units) passes through, including
/// both cells beside a corner it passes exactly through.
pub(crate) fn supercover(a: Vec2, b: Vec2, ok: impl Fn(i64, i64) -> bool) -> bool {
    let (mut x, mut y) = (a.x.floor() as i64, a.y.floor() as i64);
    let (ex, ey) = (b.x.floor() as i64, b.y.floor() as i64);
    if !ok(x, y) {
        return false;
    }
    let d = b - a;
    let sx: i64 = if d.x > 0.0 { 1 } else { -1 };
    let sy: i64 = if d.y > 0.0 { 1 } else { -1 };
    let next_x = if sx > 0 { (x + 1) as f64 } else { x as f64 };
    let next_y = if sy > 0 { (y + 1) as f64 } else { y as f64 };
    let mut tx = if d.x != 0.0 {
        (next_x - a.x) / d.x
    } else {
        f64::INFINITY
    };
    let mut ty = if d.y != 0.0 {
        (next_y - a.y) / d.y
    } else {
        f64::INFINITY
    };
    let dtx = if d.x != 0.0 {
        1.0 / d.x.abs()
    } else {
        f64::INFINITY
    };
    let dty = if d.y != 0.0 {
        1.0 / d.y.abs()
    } else {
        f64::INFINITY
    };
    let mut guard = (ex - x).abs() + (ey - y).abs() + 2;
    while (x, y) != (ex, ey) && tx.min(ty) <= 1.0 && guard > 0 {
        guard -= 1;
        if (tx - ty).abs() < 1e-12 {
            if !ok(x + sx, y) || !ok(x, y + sy) {
                return false;
            }
            x += sx;
            y += sy;
            tx += dtx;
            ty += dty;
        } else if tx < ty {
            x += sx;
            tx += dtx;
        } else {
            y += sy;
            ty += dty;
        }
        if !ok(x, y) {
            return false;
        }
    }
    true
}

/// The 8 neighbours of cell `i` in `mask`, without cutting corners, with step costs 10 / 14.
pub(crate) fn neighbours8<'a>(
    i: usize,
    w: usize,
    h: usize,
    mask: &'a [bool],
) -> impl Iterator<Item = (usize, u32)> + 'a {
    let (x, y) = ((i % w) as i64, (i / w) as i64);
    let at = move |dx: i64, dy: i64| -> Option<usize> {
        let (nx, ny) = (x + dx, y + dy);
        (nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h)
            .then(|| ny as usize * w + nx as usize)
            .filter(|&j| mask[j])
    };
    const STEPS: [(i64, i64); 8] = [
        (1, 0),
        (-1, 0),
        (0, 1),
        (0, -1),
        (1, 1),
        (-1, 1),
        (1, -1),
        (-1, -1),
    ];
    STEPS.iter().filter_map(move |&(dx, dy)| {
        let j = at(dx, dy)?;
        if dx != 0 && dy != 0 {
            at(dx, 0)?;
            at(0, dy)?;
            Some((j, 14))
        } else {
            Some((j, 10))
        }
    })
}

/// The cell of `mask` nearest to world point `p` within `within` metres.
fn nearest(world: &StaticWorld, mask: &[bool], p: Vec2, within: f64) -> Option<usize> {
    let g = world.to_cells(p);
    let reach = (within * world.inv_res).ceil() as i64;
    let (cx, cy) = (g.x.floor() as i64, g.y.floor() as i64);
    let mut best: Option<(f64, usize)> = None;
    for y in cy - reach..=cy + reach {
        for x in cx - reach..=cx + reach {
            if world.geometry.contains(x, y) {
                let i = y as usize * world.geometry.width + x as usize;
                let d = (x as f64 + 0.5 - g.x).powi(2) + (y as f64 + 0.5 - g.y).powi(2);
                if mask[i] && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, i));
                }
            }
        }
    }
    best.map(|(_, i)| i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_core::Pose2;
    use appeal_map::{Cell, Occupancy, OccupancyGrid};

    /// 10 m × 4 m at 0.05 m: a corridor below (y < 1.5), a room above (y > 1.6) whose only door is
    /// x ∈ [1.0, 1.9] in the wall between them.
    fn corridor_and_room() -> StaticWorld {
        let mut g = OccupancyGrid::filled(200, 80, 0.05, Pose2::IDENTITY, Occupancy::Free);
        for x in 0..200 {
            g.set(Cell::new(x, 0), Occupancy::Occupied);
            g.set(Cell::new(x, 79), Occupancy::Occupied);
            if !(20..38).contains(&x) {
                for y in 30..32 {
                    g.set(Cell::new(x, y), Occupancy::Occupied);
                }
            }
        }
        for y in 0..80 {
            g.set(Cell::new(0, y), Occupancy::Occupied);
            g.set(Cell::new(199, y), Occupancy::Occupied);
        }
        StaticWorld::new(&g, Vec::new())
    }

    /// Stress, office 5: the robot waiting in a room's doorway, a person inside who wants out.
    /// Held up, the person turned back into the room — and at their next trip walked straight
    /// back to the door, again and again, until the robot's task timed out. For `keep_away`
    /// seconds after turning round a person takes no way that passes nearer to the robot's place.
    #[test]
    fn a_person_held_up_by_the_robot_in_a_doorway_does_not_come_back_at_once() {
        let world = corridor_and_room();
        let returns = |keep_away: f64, seed: u64| {
            let config = PeopleConfig {
                count: 1,
                avoid_robot: true,
                pause_max: 1.0,
                keep_away,
                ..PeopleConfig::default()
            };
            let dt = 0.01;
            // The robot in the door, the person in the room on the way out to the corridor.
            let robot = Vec2::new(1.45, 1.5);
            let rng = crate::rng::stream(seed, crate::rng::Stream::People);
            let mut crowd = Crowd::new(&world, &config, Vec2::new(8.0, 3.0), 0.25, dt, rng)
                .expect("one person fits");
            crowd.people[0].position = Vec2::new(3.0, 3.0);
            crowd.people[0].activity = Activity::Walking {
                path: vec![
                    Vec2::new(1.45, 2.0),
                    Vec2::new(1.45, 1.0),
                    Vec2::new(9.0, 0.75),
                ],
                next: 0,
                speed: 1.0,
            };
            // How often the robot holds the person up again within 20 s of their first turning
            // round.
            let (mut turned, mut held, mut returns) = (None, false, 0);
            for now in 0..((config.patience + 40.0) / dt) as u64 {
                crowd.step(&world, now, robot, 0.25);
                if turned.is_none() && crowd.people[0].keep_away.is_some() {
                    turned = Some(now);
                    continue;
                }
                let Some(t) = turned else { continue };
                if (now - t) as f64 * dt > 20.0 {
                    break;
                }
                let now_held = crowd.people[0].held > 0;
                if now_held && !held {
                    returns += 1;
                }
                held = now_held;
            }
            assert!(turned.is_some(), "seed {seed}: never held up");
            returns
        };
        let mut before = 0;
        for seed in 0..8 {
            assert_eq!(
                returns(20.0, seed),
                0,
                "seed {seed}: came back to the robot"
            );
            before += returns(0.0, seed);
        }
        // Without keeping away, they do come back (what the stress test saw).
        assert!(before > 0);
    }

    /// Stress, office 9: a person in a room's doorway, the robot in the corridor just outside it,
    /// a little to one side. Held up, the person chose a new destination away from the robot —
    /// but along the corridor, so the way there led out of the door past the robot again, and
    /// the two stood facing each other until the robot's task timed out. Held up, a person now
    /// takes a way that starts away from the robot: back into the room.
    #[test]
    fn a_person_held_up_in_a_doorway_steps_back_out_of_the_way() {
        let world = corridor_and_room();
        let config = PeopleConfig {
            count: 1,
            avoid_robot: true,
            ..PeopleConfig::default()
        };
        let dt = 0.01;
        let robot = Vec2::new(1.2, 0.75);
        let door = Vec2::new(1.45, 1.55);
        for seed in 0..8 {
            let rng = crate::rng::stream(seed, crate::rng::Stream::People);
            let mut crowd = Crowd::new(&world, &config, Vec2::new(8.0, 3.0), 0.25, dt, rng)
                .expect("one person fits");
            // On the way out of the door to the far end of the corridor.
            crowd.people[0].position = door;
            crowd.people[0].activity = Activity::Walking {
                path: vec![Vec2::new(1.45, 1.0), Vec2::new(9.0, 0.75)],
                next: 0,
                speed: 1.0,
            };
            // Within a few seconds of running out of patience the doorway is clear: the person
            // is wholly in the room (they may come back out later, when the robot has gone).
            let steps = ((config.patience + 3.0) / dt) as u64;
            let mut cleared = false;
            for now in 0..steps {
                assert!(!crowd.step(&world, now, robot, 0.25), "seed {seed}: bumped");
                cleared |= crowd.people[0].position.y > 1.6 + config.radius;
            }
            assert!(
                cleared,
                "seed {seed}: stayed in the doorway (at {:?}, going to {:?})",
                crowd.people[0].position,
                crowd.people[0].destination()
            );
        }
    }

    #[test]
    fn supercover_checks_both_cells_at_a_corner() {
        let blocked = |x: i64, y: i64| (x, y) == (1, 0);
        // Diagonal through the corner (1, 1): touches (1, 0) and (0, 1).
        assert!(!supercover(
            Vec2::new(0.5, 0.5),
            Vec2::new(1.5, 1.5),
            |x, y| !blocked(x, y)
        ));
        assert!(supercover(
            Vec2::new(0.5, 0.5),
            Vec2::new(0.5, 3.5),
            |x, y| !blocked(x, y)
        ));
        assert!(!supercover(
            Vec2::new(0.5, 0.2),
            Vec2::new(3.5, 0.9),
            |x, y| !blocked(x, y)
        ));
    }
}
