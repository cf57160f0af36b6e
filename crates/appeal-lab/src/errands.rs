//! Delivery rounds: visit a set of goals in the given order, by nearest neighbour on MDP path
//! length, or in the order of least projected time — and compare the three on the simulator.
//!
//! A round starts at its first goal (the robot stands there) and visits every other goal once
//! (an open path; closed when it returns to the start). The projected order is exact
//! (Held–Karp) for up to [`appeal_agent::errands::EXACT_MAX`] goals to visit and nearest
//! neighbour improved by 2-opt/or-opt beyond; its costs are the n·(n−1) pairwise projections of
//! MDPgoto with the learned model ([`appeal_agent::errands`]). [`compare`] drives each order of
//! many random rounds with the same simulator seed, so the differences are the orders'.

use crate::mission::{MissionError, MissionOptions, run_mission};
use crate::scenario::Scenario;
use crate::stats::{RandomizedConfig, RandomizedResult, StatsError, mean, randomized_paired_test};
use appeal_agent::errands::{
    ErrandError, best_route, cost_matrix, nearest_neighbour, path_length, projected_seconds,
    route_cost,
};
use appeal_agent::{CostModel, PolicySpec, ProjectionConfig, ProjectionMode};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Instant;
use thiserror::Error;

/// How a round's goals are ordered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// As listed.
    Given,
    /// Always the goal with the shortest MDP path next.
    Nearest,
    /// Least total projected time (needs a cost model).
    Projected,
}

impl Order {
    pub const ALL: [Order; 3] = [Order::Given, Order::Nearest, Order::Projected];
}

impl fmt::Display for Order {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Order::Given => "given",
            Order::Nearest => "nearest",
            Order::Projected => "projected",
        })
    }
}

/// An order name that is none of `given`, `nearest`, `projected`.
#[derive(Debug, Error)]
#[error("unknown order `{0}`; the orders are given, nearest, projected")]
pub struct UnknownOrder(pub String);

impl FromStr for Order {
    type Err = UnknownOrder;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "given" => Ok(Order::Given),
            "nearest" => Ok(Order::Nearest),
            "projected" => Ok(Order::Projected),
            _ => Err(UnknownOrder(s.to_owned())),
        }
    }
}

/// Why a round could not be ordered or compared.
#[derive(Debug, Error)]
pub enum ErrandsError {
    #[error(
        "--order projected needs a learned cost model (--model MODEL.json from `appeal learn`)"
    )]
    NoModel,
    #[error("a round needs at least two goals (the start and one to visit), got {0}")]
    TooFewGoals(usize),
    #[error("goal `{0}` is listed twice")]
    Duplicate(String),
    #[error("{rounds} rounds of {per_round} goals need at least {need} goals; the map has {have}")]
    NotEnoughGoals {
        rounds: usize,
        per_round: usize,
        need: usize,
        have: usize,
    },
    #[error("task `{from}` → `{to}`: {source}")]
    Task {
        from: String,
        to: String,
        source: ErrandError,
    },
    #[error(transparent)]
    Errand(#[from] ErrandError),
    #[error("round {round}: {source}")]
    Mission { round: usize, source: MissionError },
    #[error(transparent)]
    Stats(#[from] StatsError),
    #[error(transparent)]
    Policy(#[from] appeal_agent::PolicyError),
}

/// The pairwise costs of one round's goals (indices into `stops`).
pub struct RoundCosts {
    /// Goal indices of the scenario; `stops[0]` is the start.
    pub stops: Vec<usize>,
    /// MDP path lengths, m.
    pub lengths: Vec<Vec<f64>>,
    /// Projected times, s (with a model).
    pub times: Option<Vec<Vec<f64>>>,
    /// Wall time of the projected matrix, µs (n·(n−1) projections).
    pub projection_micros: u64,
}

/// Checks a round: at least two goals, none twice.
pub fn check_round(scenario: &Scenario, stops: &[usize]) -> Result<(), ErrandsError> {
    if stops.len() < 2 {
        return Err(ErrandsError::TooFewGoals(stops.len()));
    }
    for (i, s) in stops.iter().enumerate() {
        if stops[..i].contains(s) {
            return Err(ErrandsError::Duplicate(scenario.goals[*s].name.clone()));
        }
    }
    Ok(())
}

/// The pairwise path lengths, and projected times when `model` is given (with the scenario's
/// projection settings, no horizon).
pub fn round_costs(
    scenario: &Scenario,
    stops: &[usize],
    model: Option<&dyn CostModel>,
) -> Result<RoundCosts, ErrandsError> {
    check_round(scenario, stops)?;
    let world = &scenario.world;
    let at = |i: usize| scenario.goals[stops[i]].position();
    let named = |i: usize, j: usize| {
        let (a, b) = (&scenario.goals[stops[i]], &scenario.goals[stops[j]]);
        move |source| ErrandsError::Task {
            from: a.name.clone(),
            to: b.name.clone(),
            source,
        }
    };
    let lengths = cost_matrix(stops.len(), |i, j| {
        path_length(world, at(i), at(j)).map_err(named(i, j))
    })?;
    let config = ProjectionConfig {
        horizon: None,
        ..world.config().projection
    };
    let started = Instant::now();
    let times = model
        .map(|m| {
            cost_matrix(stops.len(), |i, j| {
                projected_seconds(world, m, config, at(i), at(j)).map_err(named(i, j))
            })
        })
        .transpose()?;
    Ok(RoundCosts {
        stops: stops.to_vec(),
        lengths,
        times,
        projection_micros: started.elapsed().as_micros() as u64,
    })
}

/// The goal sequence of `order` (scenario goal indices, start first, the start again at the end
/// when `closed`).
pub fn order_round(
    costs: &RoundCosts,
    order: Order,
    closed: bool,
) -> Result<Vec<usize>, ErrandsError> {
    let n = costs.stops.len();
    let positions = match order {
        Order::Given => (0..n).collect(),
        Order::Nearest => nearest_neighbour(n, |i, j| costs.lengths[i][j], closed).order,
        Order::Projected => {
            let t = costs.times.as_ref().ok_or(ErrandsError::NoModel)?;
            best_route(n, |i, j| t[i][j], closed).order
        }
    };
    let mut seq: Vec<usize> = positions.iter().map(|&p| costs.stops[p]).collect();
    if closed {
        seq.push(costs.stops[0]);
    }
    Ok(seq)
}

/// The projected time (s) of a sequence made by [`order_round`], when there are projected times.
pub fn predicted_seconds(costs: &RoundCosts, sequence: &[usize]) -> Option<f64> {
    let t = costs.times.as_ref()?;
    let pos = |g: usize| costs.stops.iter().position(|&s| s == g).expect("a stop");
    let order: Vec<usize> = sequence.iter().map(|&g| pos(g)).collect();
    Some(route_cost(&order, |i, j| t[i][j], false))
}

/// What [`compare`] does.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    pub rounds: usize,
    /// Goals to visit per round, besides the start.
    pub goals_per_round: usize,
    /// Back to the start at the end.
    pub closed: bool,
    /// The expansion policy that drives every task (synchronous when projecting).
    pub policy: PolicySpec,
    /// Seeds the rounds' goals and each round's simulator.
    pub seed: u64,
}

/// One order of one round as driven.
#[derive(Clone, Debug, Serialize)]
pub struct RoundRun {
    pub round: usize,
    pub order: Order,
    pub seed: u64,
    /// Goal names in visiting order.
    pub sequence: Vec<String>,
    /// Projected time of the order, s.
    pub predicted: f64,
    /// MDP path length of the order, m.
    pub length: f64,
    /// Sum of the task times, s.
    pub seconds: f64,
    pub failures: usize,
}

/// One comparison against `projected` on the rounds every order completed.
#[derive(Clone, Debug, Serialize)]
pub struct Versus {
    pub order: Order,
    /// Mean of (order − projected), s.
    pub mean_diff: f64,
    pub test: RandomizedResult,
}

/// The comparison's result.
#[derive(Clone, Debug, Serialize)]
pub struct CompareReport {
    pub rounds: usize,
    pub goals_per_round: usize,
    pub closed: bool,
    pub policy: String,
    pub model: String,
    pub seed: u64,
    pub runs: Vec<RoundRun>,
    /// Rounds where every order completed every task (the tests use these).
    pub complete_rounds: usize,
    /// Mean round time per order (given, nearest, projected) on the complete rounds, s.
    pub mean_seconds: Vec<(Order, f64)>,
    /// Mean projected round time per order on the complete rounds, s.
    pub mean_predicted: Vec<(Order, f64)>,
    /// Given vs projected, nearest vs projected: randomized paired t-tests.
    pub versus_projected: Vec<Versus>,
    /// Mean wall time of one round's projected matrix (n·(n−1) projections), ms.
    pub matrix_millis: f64,
    /// Projections per matrix.
    pub projections_per_matrix: usize,
}

/// The seed of round `r`.
pub fn round_seed(seed: u64, r: usize) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(r as u64)
        .rotate_left(17)
}

/// The goals of round `r` (start first, the rest in the given order), drawn without repetition.
pub fn random_round(scenario: &Scenario, seed: u64, r: usize, goals: usize) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(round_seed(seed, r));
    let mut all: Vec<usize> = (0..scenario.goals.len()).collect();
    all.shuffle(&mut rng);
    all.truncate(goals + 1);
    all
}

/// Drives `rounds` random rounds in every order with the same simulator seed per round (in
/// parallel on the current rayon pool; the result does not depend on the thread count) and
/// tests given and nearest against projected.
pub fn compare(
    scenario: &Scenario,
    model: Arc<dyn CostModel>,
    options: &CompareOptions,
    on_round: impl Fn(&[RoundRun]) + Sync,
) -> Result<CompareReport, ErrandsError> {
    let need = options.goals_per_round + 1;
    if options.goals_per_round < 1 || need > scenario.goals.len() {
        return Err(ErrandsError::NotEnoughGoals {
            rounds: options.rounds,
            per_round: options.goals_per_round,
            need: need.max(2),
            have: scenario.goals.len(),
        });
    }
    let name = |g: usize| scenario.goals[g].name.clone();
    let rounds: Vec<(Vec<RoundRun>, u64)> = (0..options.rounds)
        .into_par_iter()
        .map(|r| {
            let stops = random_round(scenario, options.seed, r, options.goals_per_round);
            let costs = round_costs(scenario, &stops, Some(&*model))?;
            let seed = round_seed(options.seed, r) ^ 0x5eed;
            let mut runs = Vec::with_capacity(3);
            for order in Order::ALL {
                let seq = order_round(&costs, order, options.closed)?;
                let policy = options.policy.build(
                    &scenario.world,
                    seed,
                    Some(Arc::clone(&model)),
                    ProjectionMode::Synchronous,
                )?;
                let result = run_mission(
                    scenario,
                    &seq,
                    policy,
                    seed,
                    &MissionOptions::reports_only(),
                    |_| {},
                )
                .map_err(|source| ErrandsError::Mission { round: r, source })?;
                let pos: Vec<usize> = seq
                    .iter()
                    .map(|g| stops.iter().position(|s| s == g).expect("a stop"))
                    .collect();
                runs.push(RoundRun {
                    round: r,
                    order,
                    seed,
                    sequence: seq.iter().map(|&g| name(g)).collect(),
                    predicted: predicted_seconds(&costs, &seq).unwrap_or(f64::NAN),
                    length: route_cost(&pos, |i, j| costs.lengths[i][j], false),
                    seconds: result.total_seconds(),
                    failures: result.failures(),
                });
            }
            on_round(&runs);
            Ok((runs, costs.projection_micros))
        })
        .collect::<Result<_, ErrandsError>>()?;
    let matrix_millis =
        rounds.iter().map(|(_, m)| *m as f64).sum::<f64>() / rounds.len().max(1) as f64 / 1e3;
    let runs: Vec<RoundRun> = rounds.into_iter().flat_map(|(r, _)| r).collect();
    let complete: Vec<&[RoundRun]> = runs
        .chunks(3)
        .filter(|c| c.iter().all(|r| r.failures == 0))
        .collect();
    let column = |order: Order, f: fn(&RoundRun) -> f64| -> Vec<f64> {
        complete
            .iter()
            .map(|c| f(c.iter().find(|r| r.order == order).expect("every order")))
            .collect()
    };
    let projected = column(Order::Projected, |r| r.seconds);
    let mut versus = Vec::new();
    for order in [Order::Given, Order::Nearest] {
        let other = column(order, |r| r.seconds);
        let test = randomized_paired_test(&other, &projected, &RandomizedConfig::default())?;
        versus.push(Versus {
            order,
            mean_diff: test.mean_diff,
            test,
        });
    }
    let n = options.goals_per_round + 1;
    Ok(CompareReport {
        rounds: options.rounds,
        goals_per_round: options.goals_per_round,
        closed: options.closed,
        policy: options.policy.to_string(),
        model: model.describe(),
        seed: options.seed,
        complete_rounds: complete.len(),
        mean_seconds: Order::ALL
            .iter()
            .map(|&o| (o, mean(&column(o, |r| r.seconds))))
            .collect(),
        mean_predicted: Order::ALL
            .iter()
            .map(|&o| (o, mean(&column(o, |r| r.predicted))))
            .collect(),
        versus_projected: versus,
        matrix_millis,
        projections_per_matrix: n * (n - 1),
        runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use appeal_agent::{AgentConfig, AnalyticModel};
    use appeal_sim::SimConfig;

    fn office() -> Scenario {
        Scenario::generated(1, SimConfig::default(), AgentConfig::default()).unwrap()
    }

    #[test]
    fn orders_parse_and_print() {
        for o in Order::ALL {
            assert_eq!(o.to_string().parse::<Order>().unwrap(), o);
        }
        let e = "shortest".parse::<Order>().unwrap_err();
        assert!(e.to_string().contains("`shortest`"), "{e}");
    }

    #[test]
    fn rounds_are_checked_and_projected_needs_a_model() {
        let s = office();
        assert!(matches!(
            check_round(&s, &[0]),
            Err(ErrandsError::TooFewGoals(1))
        ));
        let e = check_round(&s, &[0, 1, 0]).unwrap_err();
        assert!(e.to_string().contains(&s.goals[0].name), "{e}");
        let costs = round_costs(&s, &[0, 1, 2], None).unwrap();
        assert!(matches!(
            order_round(&costs, Order::Projected, false),
            Err(ErrandsError::NoModel)
        ));
        assert_eq!(
            order_round(&costs, Order::Given, true).unwrap(),
            vec![0, 1, 2, 0]
        );
    }

    #[test]
    fn the_projected_order_is_the_cheapest_projected_and_nearest_the_greedy_one() {
        let s = office();
        let model = AnalyticModel::default();
        let stops = random_round(&s, 4, 0, 5);
        assert_eq!(stops, random_round(&s, 4, 0, 5), "seeded");
        let costs = round_costs(&s, &stops, Some(&model)).unwrap();
        let given = order_round(&costs, Order::Given, false).unwrap();
        let projected = order_round(&costs, Order::Projected, false).unwrap();
        let nearest = order_round(&costs, Order::Nearest, false).unwrap();
        assert_eq!(given, stops);
        assert_eq!(projected[0], stops[0]);
        let p = predicted_seconds(&costs, &projected).unwrap();
        for other in [&given, &nearest] {
            assert!(p <= predicted_seconds(&costs, other).unwrap() + 1e-9);
        }
        // Nearest: each next stop has the shortest path among those left.
        for k in 1..nearest.len() - 1 {
            let at = |g: usize| stops.iter().position(|&s| s == g).unwrap();
            let here = at(nearest[k - 1]);
            let chosen = costs.lengths[here][at(nearest[k])];
            for g in &nearest[k + 1..] {
                assert!(chosen <= costs.lengths[here][at(*g)]);
            }
        }
    }

    #[test]
    fn compare_drives_every_order_and_is_deterministic() {
        let s = office();
        let model: Arc<dyn CostModel> = Arc::new(AnalyticModel::default());
        let options = CompareOptions {
            rounds: 2,
            goals_per_round: 2,
            closed: false,
            policy: PolicySpec::Default,
            seed: 3,
        };
        let a = compare(&s, Arc::clone(&model), &options, |_| {}).unwrap();
        assert_eq!(a.runs.len(), 6);
        assert!(
            a.runs
                .iter()
                .all(|r| r.seconds > 0.0 && r.sequence.len() == 3)
        );
        let b = compare(&s, model, &options, |_| {}).unwrap();
        let secs = |r: &CompareReport| r.runs.iter().map(|x| x.seconds).collect::<Vec<_>>();
        assert_eq!(secs(&a), secs(&b));
        // The same order with the same seed drives identically.
        for c in a.runs.chunks(3) {
            for x in c {
                for y in c {
                    if x.sequence == y.sequence {
                        assert_eq!(x.seconds, y.seconds);
                    }
                }
            }
        }
        let too_many = CompareOptions {
            goals_per_round: s.goals.len(),
            ..options
        };
        assert!(matches!(
            compare(&s, Arc::new(AnalyticModel::default()), &too_many, |_| {}),
            Err(ErrandsError::NotEnoughGoals { .. })
        ));
    }
}
