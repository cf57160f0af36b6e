//! Ordering errands: in which order to visit a set of goals, by projected task times.
//!
//! The paper leaves scheduling navigation tasks to the execution layer and notes that plans "can
//! be projected on any level". One level up from choosing ApproachPoints, the projected time of a
//! task from goal a to goal b is what plan projection predicts for MDPgoto(b) from a
//! ([`projected_seconds`]); ordering a delivery round is then a shortest Hamiltonian path (or
//! tour, with a return to the start) over those pairwise times. Projected times are asymmetric
//! (a turn or a door is not the same in both directions), so nothing here assumes symmetry.
//!
//! The orderings are generic over a cost closure `cost(i, j)` on stops `0..n`, stop 0 being where
//! the robot is: [`held_karp`] is exact (O(2^m · m²) for m stops to visit), [`nearest_neighbour`]
//! is greedy, [`improve`] applies 2-opt and or-opt moves until none helps, and [`best_route`]
//! picks exact up to [`EXACT_MAX`] stops and the heuristic beyond. Ties go to the lower index.

use crate::cost_model::CostModel;
use crate::projection::{ProjectionConfig, ProjectionProblem, project};
use crate::world::World;
use appeal_core::Vec2;
use appeal_mdp::{Path, PlanError};
use thiserror::Error;

/// The most stops to visit (besides the start) [`best_route`] orders exactly.
pub const EXACT_MAX: usize = 10;

/// The most stops to visit [`held_karp`] accepts (2^20 · 20 table entries).
pub const HELD_KARP_LIMIT: usize = 20;

/// Why a route or a cost could not be computed.
#[derive(Debug, Error)]
pub enum ErrandError {
    #[error("exact ordering of {0} stops would take too long; at most {HELD_KARP_LIMIT}")]
    TooManyStops(usize),
    #[error("the cost from stop {from} to stop {to} is {cost}, not a finite number")]
    BadCost { from: usize, to: usize, cost: f64 },
    #[error("no path from ({}, {}) to ({}, {}): {source}", from.x, from.y, to.x, to.y)]
    NoPath {
        from: Vec2,
        to: Vec2,
        source: Box<PlanError>,
    },
    #[error(
        "plan projection found no ApproachPoint sequence from ({}, {}) to ({}, {})",
        from.x, from.y, to.x, to.y
    )]
    NoProjection { from: Vec2, to: Vec2 },
}

/// A visiting order of stops `0..n`, starting at stop 0, and its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Every stop once, stop 0 first (without the return to it).
    pub order: Vec<usize>,
    /// Sum of the costs along the order, plus the way back to stop 0 when closed.
    pub cost: f64,
}

/// A dense cost matrix from a closure, checked finite: `m[i][j] = cost(i, j)` for i ≠ j.
pub fn cost_matrix<E>(
    n: usize,
    mut cost: impl FnMut(usize, usize) -> Result<f64, E>,
) -> Result<Vec<Vec<f64>>, E>
where
    E: From<ErrandError>,
{
    let mut m = vec![vec![0.0; n]; n];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            if i != j {
                let v = cost(i, j)?;
                if !v.is_finite() {
                    return Err(ErrandError::BadCost {
                        from: i,
                        to: j,
                        cost: v,
                    }
                    .into());
                }
                *c = v;
            }
        }
    }
    Ok(m)
}

/// The cost of visiting `order` (stop 0 first), back to its first stop when `closed`.
pub fn route_cost(order: &[usize], cost: impl Fn(usize, usize) -> f64, closed: bool) -> f64 {
    let mut total: f64 = order.windows(2).map(|w| cost(w[0], w[1])).sum();
    if closed && order.len() > 1 {
        total += cost(order[order.len() - 1], order[0]);
    }
    total
}

/// The cheapest order of stops `0..n` from stop 0 (Held–Karp dynamic programming).
pub fn held_karp(
    n: usize,
    cost: impl Fn(usize, usize) -> f64,
    closed: bool,
) -> Result<Route, ErrandError> {
    if n <= 1 {
        return Ok(Route {
            order: (0..n).collect(),
            cost: 0.0,
        });
    }
    let m = n - 1;
    if m > HELD_KARP_LIMIT {
        return Err(ErrandError::TooManyStops(m));
    }
    // dp[mask * m + j]: cheapest way from stop 0 through the stops in `mask` (bit k = stop k+1),
    // ending at stop j+1 (in mask).
    let full = (1usize << m) - 1;
    let mut dp = vec![f64::INFINITY; (full + 1) * m];
    let mut parent = vec![usize::MAX; (full + 1) * m];
    for j in 0..m {
        dp[(1 << j) * m + j] = cost(0, j + 1);
    }
    for mask in 1..=full {
        for j in 0..m {
            let here = dp[mask * m + j];
            if mask & (1 << j) == 0 || !here.is_finite() {
                continue;
            }
            for k in 0..m {
                if mask & (1 << k) != 0 {
                    continue;
                }
                let next = mask | (1 << k);
                let c = here + cost(j + 1, k + 1);
                // Strictly better only: the first (lowest) predecessor wins ties.
                if c < dp[next * m + k] {
                    dp[next * m + k] = c;
                    parent[next * m + k] = j;
                }
            }
        }
    }
    let (mut best, mut last) = (f64::INFINITY, 0);
    for j in 0..m {
        let back = if closed { cost(j + 1, 0) } else { 0.0 };
        let c = dp[full * m + j] + back;
        if c < best {
            best = c;
            last = j;
        }
    }
    let mut order = Vec::with_capacity(n);
    let (mut mask, mut j) = (full, last);
    while j != usize::MAX {
        order.push(j + 1);
        let p = parent[mask * m + j];
        mask &= !(1 << j);
        j = p;
    }
    order.push(0);
    order.reverse();
    Ok(Route { order, cost: best })
}

/// Greedy: from stop 0, always the cheapest unvisited stop next.
pub fn nearest_neighbour(n: usize, cost: impl Fn(usize, usize) -> f64, closed: bool) -> Route {
    let mut order = Vec::with_capacity(n);
    let mut left: Vec<usize> = (1..n).collect();
    if n > 0 {
        order.push(0);
    }
    while !left.is_empty() {
        let here = order[order.len() - 1];
        let mut at = 0;
        for (i, &s) in left.iter().enumerate() {
            if cost(here, s) < cost(here, left[at]) {
                at = i;
            }
        }
        order.push(left.remove(at));
    }
    let cost_total = route_cost(&order, &cost, closed);
    Route {
        order,
        cost: cost_total,
    }
}

/// Local search from `route`: 2-opt (reverse a stretch) and or-opt (move a stretch of 1–3
/// stops elsewhere) with the best move of each pass, until none improves. Stop 0 stays first.
/// Never worse than `route`; every candidate is costed whole, so asymmetric costs are right.
pub fn improve(route: &Route, cost: impl Fn(usize, usize) -> f64, closed: bool) -> Route {
    let mut best = route.clone();
    best.cost = route_cost(&best.order, &cost, closed);
    let n = best.order.len();
    let mut candidate = Vec::with_capacity(n);
    loop {
        let mut found: Option<Route> = None;
        let mut bound = best.cost - 1e-9 * best.cost.abs().max(1.0);
        let consider = |order: &[usize], found: &mut Option<Route>, bound: &mut f64| {
            let c = route_cost(order, &cost, closed);
            if c < *bound {
                *bound = c;
                *found = Some(Route {
                    order: order.to_vec(),
                    cost: c,
                });
            }
        };
        // 2-opt: reverse order[i..=j].
        for i in 1..n {
            for j in i + 1..n {
                candidate.clear();
                candidate.extend_from_slice(&best.order);
                candidate[i..=j].reverse();
                consider(&candidate, &mut found, &mut bound);
            }
        }
        // Or-opt: move order[i..i+len] to before position p of what is left.
        for len in 1..=3usize {
            for i in 1..n.saturating_sub(len - 1) {
                let seg = &best.order[i..i + len];
                let rest: Vec<usize> = best.order[..i]
                    .iter()
                    .chain(&best.order[i + len..])
                    .copied()
                    .collect();
                for p in 1..=rest.len() {
                    if p == i {
                        continue;
                    }
                    candidate.clear();
                    candidate.extend_from_slice(&rest[..p]);
                    candidate.extend_from_slice(seg);
                    candidate.extend_from_slice(&rest[p..]);
                    consider(&candidate, &mut found, &mut bound);
                }
            }
        }
        match found {
            Some(r) => best = r,
            None => return best,
        }
    }
}

/// Exact for up to [`EXACT_MAX`] stops to visit, nearest neighbour improved by [`improve`] beyond.
pub fn best_route(n: usize, cost: impl Fn(usize, usize) -> f64, closed: bool) -> Route {
    if n.saturating_sub(1) <= EXACT_MAX {
        held_karp(n, &cost, closed).expect("within the exact limit")
    } else {
        improve(&nearest_neighbour(n, &cost, closed), &cost, closed)
    }
}

/// The MDP path of MDPgoto(`to`) from `from`.
pub fn mdp_path(world: &World, from: Vec2, to: Vec2) -> Result<Path, ErrandError> {
    world
        .policy(to)
        .and_then(|p| p.path_from(from))
        .map_err(|e| ErrandError::NoPath {
            from,
            to,
            source: Box::new(e),
        })
}

/// Length (m) of the MDP path from `from` to `to`: the cost of the nearest-neighbour order.
pub fn path_length(world: &World, from: Vec2, to: Vec2) -> Result<f64, ErrandError> {
    Ok(mdp_path(world, from, to)?.length())
}

/// The projected time (s) of MDPgoto(`to`) from `from`: the cost model's predictions summed over
/// the cheapest ApproachPoint sequence the projection search finds along the MDP path. The robot
/// is assumed to face along the path at `from` (as a mission's start pose does), so the turn after
/// arriving from elsewhere is not counted.
pub fn projected_seconds(
    world: &World,
    model: &dyn CostModel,
    config: ProjectionConfig,
    from: Vec2,
    to: Vec2,
) -> Result<f64, ErrandError> {
    let path = mdp_path(world, from, to)?;
    let theta0 = path
        .point_at(0.5)
        .filter(|q| q.distance(from) > 1e-6)
        .map_or(0.0, |q| (q - from).angle());
    let problem = ProjectionProblem {
        world,
        model,
        path: &path,
        goal: to,
        s0: 0.0,
        theta0,
        config,
    };
    project(&problem)
        .map(|r| r.total)
        .ok_or(ErrandError::NoProjection { from, to })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_matrix(n: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| (0..n).map(|_| rng.random_range(1.0..100.0)).collect())
            .collect()
    }

    /// Every order of stops 1..n after stop 0, by Heap's algorithm; the cheapest cost.
    fn brute_force(m: &[Vec<f64>], closed: bool) -> f64 {
        let n = m.len();
        let mut rest: Vec<usize> = (1..n).collect();
        let mut best = f64::INFINITY;
        fn permute(k: usize, a: &mut Vec<usize>, f: &mut dyn FnMut(&[usize])) {
            if k <= 1 {
                f(a);
                return;
            }
            for i in 0..k {
                permute(k - 1, a, f);
                let j = if k.is_multiple_of(2) { i } else { 0 };
                a.swap(j, k - 1);
            }
        }
        let k = rest.len();
        permute(k, &mut rest, &mut |p| {
            let order: Vec<usize> = std::iter::once(0).chain(p.iter().copied()).collect();
            best = best.min(route_cost(&order, |i, j| m[i][j], closed));
        });
        best
    }

    fn is_permutation(order: &[usize], n: usize) -> bool {
        let mut seen = order.to_vec();
        seen.sort_unstable();
        order.first() == Some(&0) && seen == (0..n).collect::<Vec<_>>()
    }

    #[test]
    fn held_karp_equals_brute_force_on_random_asymmetric_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for trial in 0..40 {
            let n = 2 + trial % 7;
            let m = random_matrix(n, &mut rng);
            for closed in [false, true] {
                let r = held_karp(n, |i, j| m[i][j], closed).unwrap();
                assert!(is_permutation(&r.order, n), "{:?}", r.order);
                let want = brute_force(&m, closed);
                assert!((r.cost - want).abs() < 1e-9, "n {n}: {} vs {want}", r.cost);
                let again = route_cost(&r.order, |i, j| m[i][j], closed);
                assert!((r.cost - again).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn asymmetric_costs_pick_the_cheap_direction() {
        // 0→1→2 costs 1 + 1; 0→2→1 costs 1 + 50: a symmetric solver would see no difference.
        let m = [[0.0, 1.0, 1.0], [9.0, 0.0, 1.0], [9.0, 50.0, 0.0]];
        let r = held_karp(3, |i, j| m[i][j], false).unwrap();
        assert_eq!(r.order, vec![0, 1, 2]);
        assert_eq!(r.cost, 2.0);
        let t = m.map(|row| row.to_vec()).to_vec();
        let mut tr = t.clone();
        for i in 0..3 {
            for j in 0..3 {
                tr[i][j] = t[j][i];
            }
        }
        let r = held_karp(3, |i, j| tr[i][j], false).unwrap();
        assert_eq!(r.order, vec![0, 2, 1]);
    }

    #[test]
    fn improved_route_is_never_worse_than_nearest_neighbour_and_valid() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut strictly_better = 0;
        for trial in 0..30 {
            let n = 3 + trial % 12;
            let m = random_matrix(n, &mut rng);
            for closed in [false, true] {
                let c = |i: usize, j: usize| m[i][j];
                let nn = nearest_neighbour(n, c, closed);
                let im = improve(&nn, c, closed);
                assert!(is_permutation(&nn.order, n) && is_permutation(&im.order, n));
                assert!(im.cost <= nn.cost + 1e-12, "{} > {}", im.cost, nn.cost);
                assert!((im.cost - route_cost(&im.order, c, closed)).abs() < 1e-9);
                if n <= 9 {
                    assert!(im.cost >= brute_force(&m, closed) - 1e-9);
                }
                strictly_better += usize::from(im.cost < nn.cost - 1e-9);
            }
        }
        // On random asymmetric matrices the local search must actually help somewhere.
        assert!(strictly_better > 10, "{strictly_better}");
    }

    #[test]
    fn nearest_neighbour_is_greedy_with_ties_to_the_lower_index() {
        let m = [
            [0.0, 5.0, 2.0, 2.0],
            [1.0, 0.0, 1.0, 1.0],
            [1.0, 3.0, 0.0, 1.0],
            [1.0, 1.0, 7.0, 0.0],
        ];
        let r = nearest_neighbour(4, |i, j| m[i][j], false);
        assert_eq!(r.order, vec![0, 2, 3, 1]);
        assert_eq!(r.cost, 4.0);
    }

    #[test]
    fn best_route_switches_to_the_heuristic_beyond_the_exact_limit() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = EXACT_MAX + 3;
        let m = random_matrix(n, &mut rng);
        let c = |i: usize, j: usize| m[i][j];
        let r = best_route(n, c, false);
        assert!(is_permutation(&r.order, n));
        assert!(r.cost <= nearest_neighbour(n, c, false).cost);
        assert_eq!(r, best_route(n, c, false), "deterministic");
        let exact = held_karp(n, c, false).unwrap();
        assert!(r.cost >= exact.cost - 1e-9);
        let small = best_route(6, c, true);
        assert_eq!(small, held_karp(6, c, true).unwrap());
    }

    #[test]
    fn bad_costs_and_too_many_stops_are_errors() {
        let e =
            cost_matrix::<ErrandError>(3, |i, j| Ok(if (i, j) == (2, 1) { f64::NAN } else { 1.0 }))
                .unwrap_err();
        assert!(
            matches!(e, ErrandError::BadCost { from: 2, to: 1, .. }),
            "{e}"
        );
        assert!(matches!(
            held_karp(HELD_KARP_LIMIT + 2, |_, _| 1.0, false),
            Err(ErrandError::TooManyStops(_))
        ));
        assert_eq!(held_karp(1, |_, _| 1.0, true).unwrap().order, vec![0]);
    }
}
