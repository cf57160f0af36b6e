//! `appeal stress --faults FAULTS.toml`: the fault campaign — the same tasks fault-free, with each
//! fault kind alone and mixed — and its table.

use super::stress::{StressArgs, failures_text};
use appeal_agent::{AgentConfig, CostModel, PolicySpec, ProjectionMode};
use appeal_lab::Scenario;
use appeal_lab::fault_stats::{CampaignReport, CampaignRow, LOST_AT, REGAINED_AT, campaign};
use appeal_lab::faults::FaultsFile;
use appeal_lab::stress::StressOptions;
use appeal_sim::SimConfig;
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// What `appeal stress` set up before it knew it runs a campaign.
pub struct Setup<'a> {
    pub seeds: &'a [u64],
    pub map: Option<Scenario>,
    pub sim: &'a SimConfig,
    pub agent: &'a AgentConfig,
    pub model: Option<Arc<dyn CostModel>>,
    pub pool: &'a rayon::ThreadPool,
}

pub fn run(
    args: &StressArgs,
    path: &Path,
    setup: Setup<'_>,
    opts: &StressOptions,
) -> anyhow::Result<()> {
    let mut file = FaultsFile::load(path)?;
    if let Some(kind) = &args.fault {
        let mix = file.mix(kind)?;
        // Keep only that variant: its kind's section (all of them for mixed).
        if let appeal_lab::faults::FaultMix::Only(k) = mix {
            file = only(file, k);
        } else {
            file.campaign.mixed = true;
        }
    }
    let file = Arc::new(file);
    let variants = 1 + file.mixes().len();
    let bar = ProgressBar::new((args.tasks * variants) as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "faults [{bar:30}] {pos}/{len} tasks  {msg}  {elapsed} (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let started = Instant::now();
    let spec: PolicySpec = args.policy;
    let Setup {
        seeds,
        mut map,
        sim,
        agent,
        model,
        pool,
    } = setup;
    let user_map = match (&args.scenario.map, &args.scenario.goals) {
        (Some(m), Some(g)) => Some((m.clone(), g.clone())),
        _ => None,
    };
    let base = std::sync::atomic::AtomicUsize::new(0);
    let last = std::sync::Mutex::new(String::new());
    let report = pool.install(|| {
        campaign(
            &file,
            seeds,
            |seed| match (map.take(), &user_map) {
                (Some(scenario), _) => Ok(scenario),
                (None, Some((m, g))) => Scenario::from_files(m, g, sim.clone(), agent.clone()),
                (None, None) => Scenario::generated(seed, sim.clone(), agent.clone()),
            },
            opts,
            |scenario, seed| {
                spec.build(
                    &scenario.world,
                    seed,
                    model.clone(),
                    ProjectionMode::Synchronous,
                )
            },
            |name, n| {
                let mut l = last.lock().expect("progress lock");
                if *l != name {
                    if !l.is_empty() {
                        base.fetch_add(args.tasks, std::sync::atomic::Ordering::Relaxed);
                    }
                    *l = name.to_owned();
                    bar.set_message(name.to_owned());
                }
                bar.set_position((base.load(std::sync::atomic::Ordering::Relaxed) + n) as u64);
            },
        )
    })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let mut report = report;
    for r in &mut report.reports {
        let extra = r
            .fault
            .as_ref()
            .map(|f| format!(" --faults {} --fault {f}", path.display()));
        for f in &mut r.failures {
            let mut cmd = args.reproduce(f.office_seed, f.seed, &f.sequence);
            cmd.push_str(extra.as_deref().unwrap_or(""));
            f.reproduce = Some(cmd);
        }
    }
    super::common::write_file(
        &args.output.out.join("faults.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    let site = args.scenario.map.as_deref();
    let mut text = String::new();
    for r in &report.reports {
        let _ = writeln!(text, "# fault: {}\n", r.fault.as_deref().unwrap_or("none"));
        text.push_str(&failures_text(r, site));
    }
    super::common::write_file(&args.output.out.join("failures.txt"), text)?;
    let table = table(&report, args, path, wall);
    super::common::write_file(&args.output.out.join("faults.md"), &table)?;
    print!("{table}");
    for r in &report.reports {
        for f in r.failures.iter().take(10) {
            println!(
                "  {:>16} {:>9}  {:<10} {:>6.1} s  {}",
                r.fault.as_deref().unwrap_or("none"),
                f.reason,
                f.task,
                f.seconds,
                f.reproduce.as_deref().unwrap_or("")
            );
        }
        if r.failures.len() > 10 {
            println!("  … {} more in failures.txt", r.failures.len() - 10);
        }
    }
    // After the table: recording re-drives episodes, and the figures should not wait for it.
    if !args.no_record {
        // Each variant's recordings beside its pictures, each with the fault schedule its episode
        // had: the recording is the faulted run (and `appeal replay` replays it with the faults).
        for r in &report.reports {
            if r.failures.is_empty() {
                continue;
            }
            let name = r.fault.as_deref().unwrap_or("none");
            let mix = match &r.fault {
                Some(f) => Some(file.mix(f)?),
                None => None,
            };
            let dir = args.output.out.join("failures").join(name);
            let office = |seed| Ok(Scenario::generated(seed, sim.clone(), agent.clone())?);
            super::record::record_failures(
                r,
                args,
                &dir,
                office,
                &model,
                mix.map(|m| (&*file, m)),
            )?;
        }
    }
    println!("wrote {}", args.output.out.display());
    Ok(())
}

/// `file` with only the section of `kind` (and no mixed variant).
fn only(mut file: FaultsFile, kind: appeal_lab::faults::FaultKind) -> FaultsFile {
    use appeal_lab::faults::FaultKind as K;
    let keep = |k: K| k == kind;
    if !keep(K::LaserDropout) {
        file.laser_dropout = None;
    }
    if !keep(K::DeadBeams) {
        file.dead_beams = None;
    }
    if !keep(K::SpuriousReturns) {
        file.spurious_returns = None;
    }
    if !keep(K::WheelSlip) {
        file.wheel_slip = None;
    }
    if !keep(K::WheelStuck) {
        file.wheel_stuck = None;
    }
    if !keep(K::OdometryBias) {
        file.odometry_bias = None;
    }
    if !keep(K::Kidnap) {
        file.kidnap = None;
    }
    if !keep(K::Door) {
        file.door = None;
    }
    if !keep(K::Crowd) {
        file.crowd = None;
    }
    if !keep(K::CpuStarvation) {
        file.cpu_starvation = None;
    }
    file.campaign.mixed = false;
    file
}

fn secs(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1}")
    } else {
        "–".to_owned()
    }
}

fn line(r: &CampaignRow) -> String {
    let reasons: Vec<String> = r
        .by_reason
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    let l = &r.localization;
    let mut regain = l.regain_seconds.clone();
    regain.sort_by(f64::total_cmp);
    let median_regain = regain.get(regain.len() / 2).copied().unwrap_or(f64::NAN);
    format!(
        "| {} | {} | {} | {} | {} | {} ({:.4}) | {} | {} | {} | {} / {} ({} s) | {} → {} | {} | {} |",
        r.fault,
        r.faults_started,
        r.tasks_hit,
        r.tasks,
        r.done,
        r.failed,
        r.failure_rate,
        if reasons.is_empty() {
            "–".to_owned()
        } else {
            reasons.join(", ")
        },
        r.recoveries,
        r.collisions,
        l.lost,
        l.regained,
        secs(median_regain),
        secs(r.median_seconds_fault_free),
        secs(r.median_seconds),
        secs(r.median_lost_on_hit),
        r.hung,
    )
}

fn table(report: &CampaignReport, args: &StressArgs, path: &Path, wall: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "fault campaign {} — {} tasks per variant, policy {}, seed {}; {:.0} s wall\n",
        path.display(),
        args.tasks,
        String::from(args.policy),
        args.seed.seed,
        wall
    );
    let _ = writeln!(
        s,
        "| fault | faults started | tasks hit | tasks | done | unrecoverable (rate) | by reason | recoveries | bumps | loc. lost / regained (median s to regain) | median task s, fault-free → faulty | median s lost, hit tasks | hung |"
    );
    let _ = writeln!(s, "|{}", "---|".repeat(13));
    for r in &report.rows {
        let _ = writeln!(s, "{}", line(r));
    }
    let _ = writeln!(
        s,
        "\nlost: estimate > {LOST_AT} m from the truth; regained: back within {REGAINED_AT} m. Hung must be 0."
    );
    s
}
