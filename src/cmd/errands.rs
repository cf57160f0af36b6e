//! `appeal errands`: given, nearest-neighbour and projected orders of random delivery rounds,
//! driven on the simulator and tested; and `appeal run --visit`'s ordering.

use super::common::{JobsArg, OutputArgs, ScenarioArgs, SeedArg, prepare_out_dir, write_file};
use anyhow::{Context, bail};
use appeal_agent::PolicySpec;
use appeal_lab::Scenario;
use appeal_lab::errands::{
    CompareOptions, CompareReport, Order, order_round, predicted_seconds, round_costs,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Compare the orders of delivery rounds: as given, nearest neighbour by MDP path length, and
/// least projected time (Held–Karp over the pairwise projections of MDPgoto with the model).
///
/// Each round is a random start goal and --goals-per-round goals to visit (seeded). Every order
/// of a round is driven with the same simulator seed; prints the mean round time per order and
/// the randomized paired t-tests of given and nearest against projected, on the rounds where
/// every order completed every task. Writes OUT/rounds.csv and OUT/summary.json.
#[derive(Debug, clap::Args)]
#[command(mut_arg("out", |a| a.default_value("out/errands")))]
#[command(mut_arg("seed", |a| a.help("Seed of the rounds (their goals and simulator seeds)")))]
pub struct ErrandsArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Random rounds.
    #[arg(long, default_value_t = 30)]
    pub rounds: usize,
    /// Goals to visit per round, besides the start.
    #[arg(long, default_value_t = 6)]
    pub goals_per_round: usize,
    /// Return to the start at the end of each round.
    #[arg(long = "return")]
    pub return_to_start: bool,
    /// Learned cost model (made by `appeal learn`): the projected times, and proj's.
    #[arg(long, value_name = "MODEL.json")]
    pub model: PathBuf,
    /// Expansion policy that drives the tasks: default, random, coded, proj or proj:K.
    #[arg(long, default_value = "proj")]
    pub policy: PolicySpec,
    #[command(flatten)]
    pub seed: SeedArg,
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub output: OutputArgs,
}

const FILES: [&str; 2] = ["rounds.csv", "summary.json"];

pub fn run(args: ErrandsArgs) -> anyhow::Result<()> {
    prepare_out_dir(&args.output.out, &FILES, args.output.force)?;
    if args.rounds < 2 {
        bail!("--rounds must be at least 2 to test, got {}", args.rounds);
    }
    let scenario = args.scenario.load()?;
    let model = super::policy::load_model(&args.model)?;
    let options = CompareOptions {
        rounds: args.rounds,
        goals_per_round: args.goals_per_round,
        closed: args.return_to_start,
        policy: args.policy,
        seed: args.seed.seed,
    };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let report = args.jobs.pool()?.install(|| {
        appeal_lab::errands::compare(&scenario, model, &options, |runs| {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            let times: Vec<String> = runs
                .iter()
                .map(|r| format!("{} {:.1} s", r.order, r.seconds))
                .collect();
            eprintln!(
                "round {:>3} ({n}/{}): {}",
                runs[0].round,
                args.rounds,
                times.join(", ")
            );
        })
    })?;
    write_file(&args.output.out.join("rounds.csv"), rounds_csv(&report))?;
    write_file(
        &args.output.out.join("summary.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    print!("{}", table(&report));
    println!("wrote {}", args.output.out.display());
    Ok(())
}

fn rounds_csv(r: &CompareReport) -> String {
    let mut s = String::from("round,order,seed,sequence,predicted_s,length_m,seconds,failures\n");
    for x in &r.runs {
        let _ = writeln!(
            s,
            "{},{},{},{},{:.3},{:.3},{:.3},{}",
            x.round,
            x.order,
            x.seed,
            x.sequence.join(" "),
            x.predicted,
            x.length,
            x.seconds,
            x.failures
        );
    }
    s
}

fn table(r: &CompareReport) -> String {
    let mut s = format!(
        "{} rounds of {} goals ({} complete), driven with {}; {}\n",
        r.rounds, r.goals_per_round, r.complete_rounds, r.policy, r.model
    );
    let _ = writeln!(s, "{:<10} {:>12} {:>12}", "order", "mean s", "projected s");
    for ((o, t), (_, p)) in r.mean_seconds.iter().zip(&r.mean_predicted) {
        let _ = writeln!(s, "{:<10} {:>12.2} {:>12.2}", o.to_string(), t, p);
    }
    for v in &r.versus_projected {
        let _ = writeln!(
            s,
            "{} − projected: {:+.2} s per round, randomized paired t-test p = {} (one-sided, {} slower: {})",
            v.order,
            v.mean_diff,
            p_value(v.test.p_two),
            v.order,
            p_value(v.test.p_greater)
        );
    }
    let _ = writeln!(
        s,
        "projected matrix: {} projections, {:.1} ms per round",
        r.projections_per_matrix, r.matrix_millis
    );
    s
}

/// Four decimals, or scientific when smaller (exact tests reach 2^-n).
fn p_value(p: f64) -> String {
    if p >= 1e-4 {
        format!("{p:.4}")
    } else {
        format!("{p:.2e}")
    }
}

/// `appeal run --visit A,B,C --order O`: the goal sequence to drive (start first).
pub fn visit_sequence(
    scenario: &Scenario,
    list: &str,
    order: Order,
    model: Option<&Path>,
    closed: bool,
) -> anyhow::Result<Vec<usize>> {
    let stops = list
        .split(',')
        .map(|name| scenario.goal_index(name.trim()))
        .collect::<Result<Vec<_>, _>>()
        .context("--visit")?;
    if stops.len() < 2 {
        bail!("--visit needs at least two goals (the start and one to visit)");
    }
    if let Some((i, _)) = stops
        .iter()
        .enumerate()
        .find(|(i, s)| stops[..*i].contains(s))
    {
        bail!(
            "--visit lists goal `{}` twice",
            scenario.goals[stops[i]].name
        );
    }
    let model = match (order, model) {
        (Order::Projected, None) => bail!(
            "--order projected needs a learned cost model: pass --model MODEL.json (from `appeal learn`)"
        ),
        (Order::Projected, Some(p)) => Some(super::policy::load_model(p)?),
        _ => None,
    };
    let costs = round_costs(scenario, &stops, model.as_deref())?;
    let sequence = order_round(&costs, order, closed)?;
    let names: Vec<&str> = sequence
        .iter()
        .map(|&g| scenario.goals[g].name.as_str())
        .collect();
    match predicted_seconds(&costs, &sequence) {
        Some(t) => println!(
            "order {order}: {} (projected {t:.1} s; {} projections in {:.1} ms)",
            names.join(" → "),
            stops.len() * (stops.len() - 1),
            costs.projection_micros as f64 / 1e3
        ),
        None => println!("order {order}: {}", names.join(" → ")),
    }
    Ok(sequence)
}
