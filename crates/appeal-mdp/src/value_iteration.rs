//! Value iteration for the navigation MDP with slipping moves.
//!
//! A move ends in the intended neighbour with probability `1 − slip` and in each of the two
//! neighbouring directions (±45°) with `slip / 2`. A slip into a cell the robot may not enter
//! (or a diagonal that would cut a corner) leaves it where it was, having paid for the intended
//! step. The Bellman equation of a cell is then
//!
//! ```text
//! V(c) = min_a  Σ_o p_o · (cost_o + V(next_o)),
//! ```
//!
//! where the "stay" outcomes put `V(c)` on both sides; solving each action's equation for
//! `V(c)` gives the exact local update `V(c) = min_a A_a / (1 − p_stay,a)`. Gauss–Seidel sweeps
//! (updated values used at once) run until a sweep changes no value by more than ε.
//!
//! Every realised trajectory of the stochastic robot is a sequence of allowed moves plus
//! wasted steps, so the stochastic values are never below the deterministic ones; the
//! deterministic solution is therefore a lower bound to start from (`warm_start`), from which
//! the iteration rises monotonically to the fixed point. A warm start also sweeps the cells in
//! the order of their deterministic values, outward from the goal, which is close to the order
//! the stochastic values depend on each other in. A cold start begins at zero and alternates
//! four raster scans (so information travels in every direction within four sweeps) — slower,
//! but independent of the shortest-path solver, which is what the agreement tests rely on.

use crate::costmap::CostMap;
use crate::error::PlanError;
use crate::moves::NO_MOVE;
use crate::params::ValueIterationConfig;

/// What value iteration did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SweepStats {
    pub sweeps: usize,
    /// The largest value change in the last sweep, metres.
    pub residual: f64,
}

/// The Q value of the allowed move `k` from padded cell `p`, given the current values.
#[inline]
fn q_value(cm: &CostMap, p: usize, k: usize, slip: f64, values: &[f64]) -> f64 {
    let m = cm.moves[p];
    let n = (p as isize + cm.offset[k]) as usize;
    let c_k = cm.step_cost(p, k);
    if slip == 0.0 {
        return c_k + values[n];
    }
    let half_slip = 0.5 * slip;
    let mut acc = (1.0 - slip) * (c_k + values[n]);
    let mut stay = 0.0;
    for s in [(k + 7) & 7, (k + 1) & 7] {
        if m & (1 << s) != 0 {
            let ns = (p as isize + cm.offset[s]) as usize;
            acc += half_slip * (cm.step_cost(p, s) + values[ns]);
        } else {
            acc += half_slip * c_k;
            stay += half_slip;
        }
    }
    acc / (1.0 - stay)
}

/// The best action and its Q value at padded cell `p`.
#[inline]
fn best_action(cm: &CostMap, p: usize, slip: f64, values: &[f64]) -> (f64, u8) {
    let mut m = cm.moves[p];
    let mut best = (f64::INFINITY, NO_MOVE);
    while m != 0 {
        let k = m.trailing_zeros() as usize;
        m &= m - 1;
        let q = q_value(cm, p, k, slip, values);
        if q < best.0 {
            best = (q, k as u8);
        }
    }
    best
}

/// Iterates `values` (padded; finite exactly on the cells reachable from `goal`, which must be
/// 0 there) to the Bellman fixed point, then writes the greedy action of every reachable cell.
/// With `warm_start` false the reachable values are first reset to 0.
pub(crate) fn solve(
    cm: &CostMap,
    goal: usize,
    params: &ValueIterationConfig,
    values: &mut [f64],
    actions: &mut [u8],
) -> Result<SweepStats, PlanError> {
    // Reachable cells in row-major order, and the same rows scanned right to left.
    let forward: Vec<u32> = (0..values.len())
        .filter(|&p| values[p].is_finite() && p != goal)
        .map(|p| p as u32)
        .collect();
    let pw = cm.pw;
    let (mut first, mut second) = (forward.clone(), Vec::new());
    if params.warm_start {
        // Outward from the goal in order of the deterministic values: each cell is updated
        // after the cells its value mostly depends on, so one sweep carries a change across the
        // whole map, and the sweeps only have to settle the sideways coupling of the slips.
        first.sort_unstable_by(|&a, &b| values[a as usize].total_cmp(&values[b as usize]));
    } else {
        for &p in &forward {
            values[p as usize] = 0.0;
        }
        second = forward;
        second.sort_unstable_by_key(|&p| (p as usize / pw, std::cmp::Reverse(p)));
    }
    let slip = params.slip;
    let mut stats = SweepStats::default();
    loop {
        if stats.sweeps >= params.max_sweeps {
            return Err(PlanError::NotConverged {
                sweeps: stats.sweeps,
                residual: stats.residual,
                epsilon: params.epsilon,
            });
        }
        let mut residual = 0.0f64;
        let mut sweep = |p: u32| {
            let p = p as usize;
            let (v, _) = best_action(cm, p, slip, values);
            residual = residual.max((v - values[p]).abs());
            values[p] = v;
        };
        if params.warm_start {
            first.iter().copied().for_each(&mut sweep);
        } else {
            match stats.sweeps % 4 {
                0 => first.iter().copied().for_each(&mut sweep),
                1 => first.iter().rev().copied().for_each(&mut sweep),
                2 => second.iter().copied().for_each(&mut sweep),
                _ => second.iter().rev().copied().for_each(&mut sweep),
            }
        }
        stats.sweeps += 1;
        stats.residual = residual;
        if residual < params.epsilon {
            break;
        }
    }
    for &p in &first {
        actions[p as usize] = best_action(cm, p as usize, slip, values).1;
    }
    actions[goal] = NO_MOVE;
    Ok(stats)
}

/// The steepest-descent move of every reachable cell: the neighbour minimising
/// `cost + V(neighbour)`. Following it strictly decreases `V`, so it always reaches the goal.
pub(crate) fn descent(cm: &CostMap, goal: usize, values: &[f64], out: &mut [u8]) {
    for p in 0..values.len() {
        if p == goal || !values[p].is_finite() {
            out[p] = NO_MOVE;
            continue;
        }
        out[p] = best_action(cm, p, 0.0, values).1;
    }
}
