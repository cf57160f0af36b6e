//! Writing an experiment's results: the report (Markdown and HTML with the pictures embedded),
//! the tables as CSV for other tools, the training data, the model and its rules, and the
//! resolved configuration.
//!
//! The report is built once as a list of `Block`s and rendered twice, so the Markdown and the
//! HTML always say the same thing. Nothing in it depends on the wall clock or the thread count:
//! the same seed gives the same report byte for byte.
//!
//! When tasks failed, the report says so first (per method, by reason), and the comparison is made
//! only on the tasks every method completed, or withheld (see the
//! [pipeline](super::pipeline) docs); `pvalues.csv` is then not written.

use super::pipeline::{EvalRun, ExperimentResult, reasons_text};
use super::record::RunLearning;
use crate::calibration::{
    Series, TaskEta, eta_coverage, levels_of, reliability_png, table_header, table_rows,
};
use crate::collect::write_csv;
use crate::pictures::{draw_decision, draw_goals};
use appeal_viz::{
    Bar, Colour, LegendEntry, MapPicture, Stroke, VizError, bar_chart_with_errors, palette,
};
use base64::Engine;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why the results could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Picture(#[from] VizError),
    #[error("{path} exists; pass --force to overwrite, or choose another output directory")]
    Exists { path: PathBuf },
}

/// The files an experiment writes into its output directory.
pub const OUTPUT_FILES: [&str; 14] = [
    "report.md",
    "report.html",
    "times.csv",
    "pvalues.csv",
    "summary.json",
    "config.toml",
    "data.csv",
    "model.json",
    "rules.txt",
    "times.png",
    "trajectories.png",
    "segmentation.png",
    "projection.png",
    "reliability.png",
];

/// Refuses to overwrite an earlier experiment's files unless `force`.
pub fn check_output(dir: &Path, force: bool) -> Result<(), ReportError> {
    if force {
        return Ok(());
    }
    match OUTPUT_FILES
        .iter()
        .map(|f| dir.join(f))
        .find(|p| p.exists())
    {
        Some(path) => Err(ReportError::Exists { path }),
        None => Ok(()),
    }
}

fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), ReportError> {
    crate::atomic::write_atomic(path, bytes).map_err(|source| ReportError::Write {
        path: path.to_owned(),
        source,
    })
}

/// One piece of the report.
enum Block {
    Heading(u8, String),
    Para(String),
    Table(Vec<String>, Vec<Vec<String>>),
    Pre(String),
    Image { file: &'static str, caption: String },
}

/// Writes every output file into `dir` (created if needed), replacing the experiment's files there
/// (the command line calls [`check_output`] first). When the comparison is withheld there is no
/// `pvalues.csv`, and an old one in `dir` is removed so that it cannot pass for this run's.
pub fn write_report(result: &ExperimentResult, dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.to_owned(),
        source,
    })?;
    write(&dir.join("config.toml"), result.config.to_toml())?;
    let mut data = Vec::new();
    write_csv(&result.examples, &result.episodes_of, &mut data).map_err(|source| {
        ReportError::Write {
            path: dir.join("data.csv"),
            source,
        }
    })?;
    write(&dir.join("data.csv"), data)?;
    write(&dir.join("model.json"), result.model.tree.to_json())?;
    write(
        &dir.join("rules.txt"),
        result.model.tree.rules().to_text_rounded(4),
    )?;
    write(&dir.join("times.csv"), times_csv(&result.runs))?;
    let pvalues = dir.join("pvalues.csv");
    match &result.table {
        Some(table) => write(&pvalues, table.to_csv())?,
        None if pvalues.exists() => {
            std::fs::remove_file(&pvalues).map_err(|source| ReportError::Write {
                path: pvalues.clone(),
                source,
            })?
        }
        None => {}
    }
    write(&dir.join("summary.json"), summary_json(result))?;
    pictures(result, dir)?;
    let blocks = blocks(result);
    write(&dir.join("report.md"), markdown(&blocks))?;
    write(
        &dir.join("report.html"),
        html(&blocks, &result.config.name, dir)?,
    )?;
    Ok(())
}

fn times_csv(runs: &[EvalRun]) -> String {
    let mut out = String::from("method,run,task,seconds,outcome\n");
    for r in runs {
        for t in &r.result.reports {
            let _ = writeln!(
                out,
                "{},{},{},{},{}",
                r.method,
                r.run,
                t.name,
                t.seconds,
                t.outcome.label().replace(',', ";")
            );
        }
    }
    out
}

fn summary_json(result: &ExperimentResult) -> String {
    let methods: Vec<serde_json::Value> = result
        .summaries
        .iter()
        .map(|s| {
            serde_json::json!({
                "method": s.method.to_string(),
                "mean_tour_seconds": s.mean_total,
                "sd_tour_seconds": s.sd_total,
                "mean_task_seconds": s.mean_task,
                "tour_seconds": s.run_totals,
                "improvement_percent": s.improvement.as_ref().map(|i| i.estimate),
                "improvement_interval": s.improvement.as_ref().map(|i| [i.lower, i.upper]),
                "mean_task_seconds_compared": s.mean_task_compared,
                "tasks": s.tasks,
                "failures": s.failures,
                "failed": s.failures,
                "failures_by_reason": s.failures_by_reason,
                "recoveries": s.recoveries,
                "approach_points": s.approaches,
                "projection": s.projection,
                "task_etas": etas_of(result, s.method),
                "learning": learning_of(result, s.method),
            })
        })
        .collect();
    let value = serde_json::json!({
        "experiment": result.config.name,
        "seed": result.config.seed,
        "examples": result.examples.len(),
        "model": {
            "origin": result.model.origin,
            "rules": result.model.tree.n_leaves(),
            "test": result.model.test.as_ref().map(|m| serde_json::json!({"n": m.n, "rmse": m.rmse, "mae": m.mae, "r2": m.r2})),
            "test_rows": result.model.test_rows.as_ref().map(|m| serde_json::json!({"n": m.n, "rmse": m.rmse, "mae": m.mae, "r2": m.r2})),
        },
        "methods": methods,
        "calibration": calibration_json(result),
        "comparison": {
            "tasks_per_method": result.comparison.tasks,
            "compared_tasks": result.comparison.compared.len(),
            "excluded_tasks": result.comparison.excluded(),
            "max_failure_rate": result.config.stats.max_failure_rate,
            "withheld": result.comparison.withheld,
        },
        "pvalues": result.table.as_ref().map(|t| &t.p),
        "method_names": result.summaries.iter().map(|s| s.method.to_string()).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&value).unwrap_or_default()
}

/// What each run of a method that learns online learned, in run order (none for the others).
fn learning_of(result: &ExperimentResult, method: super::Method) -> Option<Vec<RunLearning>> {
    method.online.then(|| {
        result
            .runs
            .iter()
            .filter(|r| r.method == method)
            .filter_map(|r| r.result.learning)
            .collect()
    })
}

/// One sentence per learning method: what its runs learned, when their first model decided,
/// how much they explored.
fn learning_sentences(result: &ExperimentResult) -> Vec<String> {
    result
        .summaries
        .iter()
        .filter_map(|s| {
            let runs = learning_of(result, s.method)?;
            if runs.is_empty() {
                return None;
            }
            let n = runs.len() as f64;
            let mean = |f: &dyn Fn(&RunLearning) -> f64| runs.iter().map(f).sum::<f64>() / n;
            let firsts: Vec<usize> = runs.iter().filter_map(|r| r.first_model_task).collect();
            let decisions: u64 = runs.iter().map(|r| r.decisions).sum();
            let explored: u64 = runs.iter().map(|r| r.explored).sum();
            Some(format!(
                "{}: per run {:.0} examples learned and {:.1} models swapped in; the first model \
                 decided from task {} of the tour on ({} of {} runs had one); {} of {} decisions \
                 explored ({:.1} %).",
                s.method,
                mean(&|r| r.examples_learned as f64),
                mean(&|r| r.models as f64),
                match (firsts.iter().min(), firsts.iter().max()) {
                    (Some(a), Some(b)) if a == b => format!("{}", a + 1),
                    (Some(a), Some(b)) => format!("{}–{}", a + 1, b + 1),
                    _ => "–".into(),
                },
                firsts.len(),
                runs.len(),
                explored,
                decisions,
                100.0 * explored as f64 / decisions.max(1) as f64
            ))
        })
        .collect()
}

/// Every task's ETA of a projecting method, with its interval (empty for one that does not
/// project).
fn etas_of(result: &ExperimentResult, method: super::Method) -> Vec<TaskEta> {
    let tree = &result.model.tree;
    result
        .runs
        .iter()
        .filter(|r| r.method == method)
        .flat_map(|r| {
            r.result
                .reports
                .iter()
                .enumerate()
                .filter_map(move |(k, t)| {
                    let eta = (*r.result.etas.get(k)?)?;
                    Some(TaskEta {
                        run: r.run,
                        task: k,
                        name: t.name.clone(),
                        eta,
                        interval: tree.task_interval(eta, appeal_learn::NOMINAL),
                        seconds: t.seconds,
                        done: t.outcome.is_done(),
                    })
                })
        })
        .collect()
}

/// The calibration series of the report: held-out ApproachPoints and tasks, then the ETA of
/// each projecting method's evaluation tasks.
fn calibration_series(result: &ExperimentResult) -> Vec<(String, appeal_learn::CoverageReport)> {
    let mut out = Vec::new();
    if let Some(c) = &result.model.calibration {
        out.push(("held-out ApproachPoints".to_string(), c.step.clone()));
        if let Some(t) = &c.task {
            out.push(("held-out tasks (sum of steps)".to_string(), t.clone()));
        }
    }
    for s in &result.summaries {
        let etas = etas_of(result, s.method);
        if let Some(r) = eta_coverage(&result.model.tree, &etas).filter(|r| r.n > 0) {
            out.push((format!("{} task ETA (evaluation runs)", s.method), r));
        }
    }
    out
}

fn calibration_json(result: &ExperimentResult) -> serde_json::Value {
    let series: Vec<serde_json::Value> = calibration_series(result)
        .into_iter()
        .map(|(name, r)| serde_json::json!({"series": name, "n": r.n, "levels": r.levels}))
        .collect();
    serde_json::json!({
        "method": "split conformal, normalized (appeal-learn interval module)",
        "nominal": appeal_learn::NOMINAL,
        "calibrated_on": result.model.tree.intervals().map(|i| i.calibrated_on.clone()),
        "series": series,
    })
}

fn method_colour(i: usize) -> Colour {
    palette::SERIES[i % palette::SERIES.len()]
}

fn pictures(result: &ExperimentResult, dir: &Path) -> Result<(), ReportError> {
    let sc = &result.scenario;
    // Figure 5 (right): the average time per method with error bars.
    let bars: Vec<Bar> = result
        .summaries
        .iter()
        .enumerate()
        .map(|(i, s)| Bar {
            colour: Some(method_colour(i)),
            ..Bar::new(s.method.to_string(), s.mean_total, s.sd_total)
        })
        .collect();
    let title = format!(
        "{}: time for the tour of {} tasks (mean ± sd over {} runs)",
        result.config.name,
        result.tour.len(),
        result.config.evaluate.runs
    );
    let chart = bar_chart_with_errors(&title, "seconds", &bars, (900, 560))?;
    write(&dir.join("times.png"), appeal_viz::png_bytes(&chart)?)?;

    // Figures 4/5 (left): the map with the goal points and one trajectory per method.
    let mut pic = MapPicture::occupancy(&sc.grid)?;
    let mut legend = Vec::new();
    for (i, s) in result.summaries.iter().enumerate() {
        if let Some(run) = result
            .runs
            .iter()
            .find(|r| r.method == s.method && r.run == 0)
        {
            let pts = &run.result.trajectory;
            if pts.len() > 1 {
                pic.polyline(pts, Stroke::new(method_colour(i), 2))?;
            }
            legend.push(LegendEntry::line(
                format!("{} (run 0: {:.0} s)", s.method, run.result.total_seconds()),
                method_colour(i),
            ));
        }
    }
    let tour_goals: Vec<appeal_map::Goal> = result
        .tour
        .iter()
        .enumerate()
        .map(|(k, &g)| appeal_map::Goal {
            name: format!("{} {}", k + 1, sc.goals[g].name),
            ..sc.goals[g].clone()
        })
        .collect();
    draw_goals(&mut pic, &tour_goals)?;
    pic.title(&format!(
        "{}: the tour and one trajectory per method",
        result.config.name
    ))?;
    pic.legend_in_emptiest_corner(&legend, &[Colour::WHITE, palette::UNKNOWN])?;
    write(&dir.join("trajectories.png"), pic.png_bytes()?)?;

    // Figure 3: the segmentation the features count cells of.
    let mut seg = MapPicture::segmentation(&sc.grid, sc.world.segmentation())?;
    seg.title("Main-axis clearance segmentation: narrow passages, passages, free passages")?;
    write(&dir.join("segmentation.png"), seg.png_bytes()?)?;

    // Figure 2 (right): one projection decision, the first where PROJ chose differently from
    // the default.
    let decision = result
        .runs
        .iter()
        .filter(|r| r.method == super::Method::fixed(appeal_agent::PolicySpec::Proj(None)))
        .find_map(|r| r.result.changed_decision.as_ref())
        .or_else(|| {
            result
                .runs
                .iter()
                .find_map(|r| r.result.first_projection.as_ref())
        });
    let mut pp = MapPicture::occupancy(&sc.grid)?;
    if let Some(d) = decision {
        draw_decision(&mut pp, d)?;
        let p = d.choice.as_ref().and_then(|c| c.projection.as_ref());
        pp.title(&format!(
            "A projection at t = {:.1} s: chose {} m; predicted {:.1} s to the goal (default only: {:.1} s)",
            d.now.as_secs_f64(),
            d.chosen.distance,
            p.map_or(f64::NAN, |p| p.predicted_total),
            p.map_or(f64::NAN, |p| p.predicted_default),
        ))?;
        pp.legend_in_emptiest_corner(
            &[
                LegendEntry::line("optimal path", Colour::GREY),
                LegendEntry::line("candidate targets 1 / 2 / 4 m", Colour::BLUE),
                LegendEntry::line("projected ApproachPoint end points", Colour::PURPLE),
            ],
            &[Colour::WHITE, palette::UNKNOWN],
        )?;
    } else {
        pp.title("No projecting method in this experiment")?;
    }
    write(&dir.join("projection.png"), pp.png_bytes()?)?;

    // The reliability plot of the predicted times' intervals.
    let owned = calibration_series(result);
    let series: Vec<Series> = owned
        .iter()
        .map(|(name, report)| Series {
            name: name.clone(),
            report,
        })
        .collect();
    let reliability = dir.join("reliability.png");
    if series.iter().any(|s| s.report.n > 0) {
        write(
            &reliability,
            reliability_png(
                &format!(
                    "{}: coverage of the predicted-time intervals",
                    result.config.name
                ),
                &series,
            )?,
        )?;
    } else if reliability.exists() {
        // An old plot must not pass for this run's.
        std::fs::remove_file(&reliability).map_err(|source| ReportError::Write {
            path: reliability.clone(),
            source,
        })?;
    }
    Ok(())
}

fn fmt_interval(i: &crate::stats::Interval) -> String {
    format!("{:.1} % [{:.1}, {:.1}]", i.estimate, i.lower, i.upper)
}

fn blocks(result: &ExperimentResult) -> Vec<Block> {
    let c = &result.config;
    let sc = &result.scenario;
    let mut b = Vec::new();
    b.push(Block::Heading(
        1,
        format!("{} — {}", c.name, "plan projection under APPEAL"),
    ));
    failures(result, &mut b);
    if !c.description.is_empty() {
        b.push(Block::Para(c.description.clone()));
    }
    let place = match &sc.source {
        crate::scenario::Source::Generated { seed } => {
            format!("the generated office (seed {seed})")
        }
        crate::scenario::Source::Files { map, .. } => format!("the map {}", map.display()),
    };
    let tour: Vec<&str> = result
        .tour
        .iter()
        .map(|&g| sc.goals[g].name.as_str())
        .collect();
    b.push(Block::Para(format!(
        "The robot drives {place}: the tour {} → {} ({} tasks), {} times with each of {}. Seed {}.",
        tour.join(" → "),
        tour[0],
        result.tour.len(),
        c.evaluate.runs,
        c.evaluate
            .methods
            .iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        c.seed
    )));

    if c.evaluate.methods.iter().any(|m| m.online) {
        let o = &c.online;
        b.push(Block::Para(format!(
            "A method marked -ONLINE learns while it works: in every run the robot starts from {} \
             and learns from each ApproachPoint of its own tour, refitting its model tree every {} \
             examples (ready after {} robot s per example) and exploring by {} (ε = {}); until its \
             first model it expands by DEFAULT. Its times therefore include the learning. {}",
            match o.start {
                super::OnlineStart::Empty => "no examples".to_string(),
                super::OnlineStart::Collection => {
                    format!("the {} training examples", result.examples.len())
                }
            },
            o.refit_every,
            o.refit_cost,
            o.explore_by,
            o.explore,
            learning_sentences(result).join(" ")
        )));
    }

    b.push(Block::Heading(2, "Results".into()));
    let any_failed = result.summaries.iter().any(|s| s.failures > 0);
    let compared = result.comparison.withheld.is_none();
    let mut rows = Vec::new();
    for s in &result.summaries {
        let mut row = vec![
            s.method.to_string(),
            format!("{:.1} ± {:.1}", s.mean_total, s.sd_total),
            format!("{:.2}", s.mean_task),
        ];
        if any_failed && compared {
            row.push(
                s.mean_task_compared
                    .map_or("—".into(), |t| format!("{t:.2}")),
            );
        }
        if compared {
            row.push(s.improvement.as_ref().map_or("—".into(), fmt_interval));
        }
        row.extend([
            s.failures.to_string(),
            s.recoveries.to_string(),
            s.approaches.to_string(),
        ]);
        rows.push(row);
    }
    // Without failures the raw figures are the compared ones and need no qualification.
    let mut header = if any_failed {
        vec![
            "method".to_string(),
            "tour time, s (mean ± sd, all tasks)".into(),
            "mean task time, s (all tasks)".into(),
        ]
    } else {
        vec![
            "method".to_string(),
            "tour time, s (mean ± sd)".into(),
            "mean task time, s".into(),
        ]
    };
    if any_failed && compared {
        header.push("mean task time, s (compared tasks)".into());
    }
    if compared {
        header.push(format!(
            "faster than {}{} ({:.0} % interval)",
            result.summaries[0].method,
            if any_failed {
                " on the compared tasks"
            } else {
                ""
            },
            100.0 * c.stats.confidence
        ));
    }
    header.extend([
        "failed tasks".into(),
        "recoveries".into(),
        "ApproachPoints".into(),
    ]);
    b.push(Block::Table(header, rows));
    b.push(Block::Para(result.comparison.describe()));
    b.push(Block::Image {
        file: "times.png",
        caption: if any_failed {
            "Average time per method with error bars (the paper's Figure 5, right); failed tasks \
             count with the time they took, so this is not the comparison."
                .into()
        } else {
            "Average time per method with error bars (the paper's Figure 5, right).".into()
        },
    });

    b.push(Block::Heading(2, "Significance".into()));
    match &result.table {
        Some(table) => {
            b.push(Block::Para(format!(
                "Randomized paired t-test (Cohen 1995, pp. 168–170) over the {} paired task times \
                 (task by task, run by run{}). Entry (A, B) is the probability of A being faster \
                 than B by at least the observed mean difference if A and B in fact performed \
                 equally well; small entries mean A is significantly faster. Resampling: {}.",
                table.n,
                if result.comparison.excluded() > 0 {
                    "; only tasks every method completed"
                } else {
                    ""
                },
                match &table.resampling {
                    Some(crate::stats::Resampling::Exact { patterns }) => {
                        format!("exact, all {patterns} sign patterns")
                    }
                    Some(crate::stats::Resampling::MonteCarlo { resamples, seed }) => {
                        format!("Monte Carlo, {resamples} resamples (seed {seed})")
                    }
                    None => "none".into(),
                }
            )));
            let names = &table.names;
            let mut header = vec!["A vs. B".to_string()];
            header.extend(names.iter().cloned());
            let rows = names
                .iter()
                .zip(&table.p)
                .map(|(n, row)| {
                    let mut r = vec![n.clone()];
                    r.extend(row.iter().map(|p| format!("{p:.4}")));
                    r
                })
                .collect();
            b.push(Block::Table(header, rows));
            b.push(Block::Para(verdicts(table, c.stats.alpha)));
        }
        None => b.push(Block::Para(
            "Not computed: the comparison is withheld (see Failed tasks above). A failed task's \
             time is how long the robot took to give up, not how fast the method drives."
                .into(),
        )),
    }

    b.push(Block::Heading(2, "The learned cost model".into()));
    let m = &result.model;
    let mut acc = format!("{}: {} rules", m.origin, m.tree.n_leaves());
    if let Some(t) = &m.test {
        let _ = write!(
            acc,
            "; on {} examples of held-out episodes RMSE {:.3} s, MAE {:.3} s, R² {:.3}",
            t.n, t.rmse, t.mae, t.r2
        );
    }
    if let Some(t) = &m.test_rows {
        let _ = write!(
            acc,
            " (split by row instead, which tests on rows of training episodes: RMSE {:.3} s, R² {:.3})",
            t.rmse, t.r2
        );
    }
    if let Some(t) = &m.train {
        let _ = write!(acc, " (training: RMSE {:.3} s, R² {:.3})", t.rmse, t.r2);
    }
    acc.push('.');
    b.push(Block::Para(acc));
    b.push(Block::Pre(m.tree.rules().to_text_rounded(4)));
    uncertainty(result, &mut b);

    b.push(Block::Heading(2, "Pictures".into()));
    b.push(Block::Image {
        file: "trajectories.png",
        caption:
            "The goal points of the tour and one trajectory per method (Figures 4 and 5, left)."
                .into(),
    });
    b.push(Block::Image {
        file: "projection.png",
        caption:
            "One projection: candidate targets and the projected ApproachPoints (Figure 2, right)."
                .into(),
    });
    b.push(Block::Image {
        file: "segmentation.png",
        caption: "The segmentation behind NarrowPassageCounter, PassageCounter, FreePassageCounter (Figure 3).".into(),
    });

    b.push(Block::Heading(2, "Configuration".into()));
    b.push(Block::Pre(c.to_toml()));
    b.push(Block::Para(format!(
        "Files: times.csv (method, run, task, seconds, outcome), {}summary.json, data.csv \
         (training examples), model.json, rules.txt, config.toml.",
        if result.table.is_some() {
            "pvalues.csv, "
        } else {
            ""
        }
    )));
    b
}

/// The calibration table of the predicted times' intervals, and the reliability plot.
fn uncertainty(result: &ExperimentResult, b: &mut Vec<Block>) {
    b.push(Block::Heading(
        2,
        "Predicted times and their uncertainty".into(),
    ));
    let Some(iv) = result.model.tree.intervals() else {
        b.push(Block::Para(
            "The model has no calibrated intervals (a model file from before them): no interval \
             is claimed."
                .into(),
        ));
        return;
    };
    b.push(Block::Para(format!(
        "Every predicted duration comes with an interval: split conformal prediction, the \
         residuals of the model on held-out episodes it was not fitted on, divided by a spread \
         (per ApproachPoint the training RMSE of its leaf; per task the square root of the \
         predicted total) and their quantiles taken at each level. Calibrated on {}. The table \
         shows how often the intervals held the truth on data not used to calibrate them: \
         the other half of the held-out episodes, per ApproachPoint and per task (the sum of its \
         ApproachPoints), and the ETA a projecting method predicted when a task started against \
         the time the completed task took. A calibrated {:.0} % interval covers about {:.0} %.",
        iv.calibrated_on,
        100.0 * appeal_learn::NOMINAL,
        100.0 * appeal_learn::NOMINAL
    )));
    let owned = calibration_series(result);
    let series: Vec<Series> = owned
        .iter()
        .map(|(name, report)| Series {
            name: name.clone(),
            report,
        })
        .collect();
    if series.is_empty() {
        b.push(Block::Para(
            "Nothing to check them on: no held-out episodes and no projecting method.".into(),
        ));
        return;
    }
    let levels = levels_of(&series);
    b.push(Block::Table(
        table_header(&levels, "s"),
        table_rows(&series, &levels),
    ));
    b.push(Block::Image {
        file: "reliability.png",
        caption: "Reliability: empirical against nominal coverage of the intervals; a \
                  calibrated model lies on the diagonal."
            .into(),
    });
}

/// The failed tasks per method, by reason; nothing when every task was completed. It comes first
/// in the report because it qualifies every figure after it.
fn failures(result: &ExperimentResult, b: &mut Vec<Block>) {
    let failed: usize = result.summaries.iter().map(|s| s.failures).sum();
    if failed == 0 {
        return;
    }
    let tasks: usize = result.summaries.iter().map(|s| s.tasks).sum();
    b.push(Block::Heading(2, "Failed tasks".into()));
    b.push(Block::Para(format!(
        "{failed} of {tasks} tasks failed. A failed task's time is how long the robot took to give \
         up, not how fast the method drives: the methods are compared only on the tasks every \
         method completed, and not at all when a method failed more than {} of its tasks \
         (max_failure_rate). {}",
        super::pipeline::percent_text(result.config.stats.max_failure_rate),
        result.comparison.describe()
    )));
    let rows = result
        .summaries
        .iter()
        .map(|s| {
            vec![
                s.method.to_string(),
                s.tasks.to_string(),
                s.failures.to_string(),
                if s.failures == 0 {
                    "—".into()
                } else {
                    reasons_text(&s.failures_by_reason)
                },
            ]
        })
        .collect();
    b.push(Block::Table(
        vec![
            "method".into(),
            "tasks".into(),
            "failed".into(),
            "by reason".into(),
        ],
        rows,
    ));
}

/// Plain-language verdicts at α.
fn verdicts(t: &crate::stats::PairwiseTable, alpha: f64) -> String {
    let mut out = format!("At α = {alpha}: ");
    let mut said = Vec::new();
    for i in 0..t.names.len() {
        for j in 0..t.names.len() {
            if i != j && t.p[i][j] < alpha {
                said.push(format!(
                    "{} is significantly faster than {} (p = {:.4})",
                    t.names[i], t.names[j], t.p[i][j]
                ));
            }
        }
    }
    for i in 0..t.names.len() {
        for j in i + 1..t.names.len() {
            if t.p[i][j] >= alpha && t.p[j][i] >= alpha {
                said.push(format!(
                    "{} and {} do not differ significantly",
                    t.names[i], t.names[j]
                ));
            }
        }
    }
    out.push_str(&said.join("; "));
    out.push('.');
    out
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

fn markdown(blocks: &[Block]) -> String {
    let mut out = String::new();
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(out, "{} {}\n", "#".repeat(*level as usize), text);
            }
            Block::Para(text) => {
                let _ = writeln!(out, "{text}\n");
            }
            Block::Table(header, rows) => {
                let _ = writeln!(
                    out,
                    "| {} |",
                    header
                        .iter()
                        .map(|h| md_escape(h))
                        .collect::<Vec<_>>()
                        .join(" | ")
                );
                let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
                for r in rows {
                    let _ = writeln!(
                        out,
                        "| {} |",
                        r.iter()
                            .map(|c| md_escape(c))
                            .collect::<Vec<_>>()
                            .join(" | ")
                    );
                }
                out.push('\n');
            }
            Block::Pre(text) => {
                let _ = writeln!(out, "```text\n{}\n```\n", text.trim_end());
            }
            Block::Image { file, caption } => {
                let _ = writeln!(out, "![{caption}]({file})\n\n*{caption}*\n");
            }
        }
    }
    out
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn html(blocks: &[Block], title: &str, dir: &Path) -> Result<String, ReportError> {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
         body{{font-family:system-ui,sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:.3em .6em;text-align:right}}\
         th{{background:#eee}}td:first-child,th:first-child{{text-align:left}}pre{{background:#f6f6f6;padding:1em;overflow:auto;font-size:85%}}\
         img{{max-width:100%;border:1px solid #ddd}}figcaption{{color:#555;font-style:italic}}</style></head><body>\n",
        html_escape(title)
    );
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(out, "<h{level}>{}</h{level}>", html_escape(text));
            }
            Block::Para(text) => {
                let _ = writeln!(out, "<p>{}</p>", html_escape(text));
            }
            Block::Table(header, rows) => {
                out.push_str("<table><tr>");
                for h in header {
                    let _ = write!(out, "<th>{}</th>", html_escape(h));
                }
                out.push_str("</tr>\n");
                for r in rows {
                    out.push_str("<tr>");
                    for c in r {
                        let _ = write!(out, "<td>{}</td>", html_escape(c));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>\n");
            }
            Block::Pre(text) => {
                let _ = writeln!(out, "<pre>{}</pre>", html_escape(text));
            }
            Block::Image { file, caption } => {
                let path = dir.join(file);
                let bytes =
                    std::fs::read(&path).map_err(|source| ReportError::Write { path, source })?;
                let data = base64::engine::general_purpose::STANDARD.encode(bytes);
                let _ = writeln!(
                    out,
                    "<figure><img alt=\"{c}\" src=\"data:image/png;base64,{data}\"><figcaption>{c}</figcaption></figure>",
                    c = html_escape(caption)
                );
            }
        }
    }
    out.push_str("</body></html>\n");
    Ok(out)
}
