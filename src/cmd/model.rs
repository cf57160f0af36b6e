//! `appeal model show|eval`: print a saved model tree's rules, or measure it on a data set —
//! its errors and, when it has prediction intervals, their calibration (coverage and width per
//! level, per example and per task, and a reliability plot).

use std::path::PathBuf;

use anyhow::bail;
use appeal_lab::calibration::{
    Series, levels_of, reliability_png, table_header, table_rows, table_text,
};
use appeal_learn::{Calibration, Dataset, Missing, ModelTree, ReadOptions};
use clap::Subcommand;

use super::learn::{metrics_header, metrics_row, write_stdout};

/// Inspect or evaluate a saved model tree (a JSON file written by `appeal learn`).
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    #[command(subcommand)]
    command: ModelCommand,
}

#[derive(Debug, Subcommand)]
enum ModelCommand {
    /// Print the model's rules, one per leaf.
    Show {
        /// The model file.
        model: PathBuf,
        /// Significant digits of the printed numbers.
        #[arg(long, default_value_t = 4)]
        digits: usize,
        /// Print every number exactly: the text parses back into rules that predict exactly
        /// what the model does.
        #[arg(long, conflicts_with = "json")]
        exact: bool,
        /// Print the rules as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Print RMSE, MAE and R² of the model on a data set (columns matched by name), and the
    /// calibration of its prediction intervals: the share of the truths inside the interval at
    /// each level and the mean width, per row and — when the data has `appeal collect`'s
    /// `Episode` and `Task` columns — per task (the sum of its rows). Use data the model was not
    /// learned or calibrated on (e.g. `appeal collect --seed` another seed).
    Eval {
        /// The model file.
        model: PathBuf,
        /// The data set (CSV or .arff); it needs every feature of the model, by name.
        data: PathBuf,
        /// The column holding the truth (default: the model's target name).
        #[arg(long)]
        target: Option<String>,
        /// Leave out rows with missing values instead of stopping.
        #[arg(long)]
        drop_missing: bool,
        /// Also draw the reliability plot (nominal against empirical coverage) as PNG here.
        #[arg(long, value_name = "PNG")]
        reliability: Option<PathBuf>,
        /// Replace the --reliability file if it exists.
        #[arg(long)]
        force: bool,
    },
}

pub fn run(args: ModelArgs) -> anyhow::Result<()> {
    match args.command {
        ModelCommand::Show {
            model,
            digits,
            exact,
            json,
        } => {
            let tree = ModelTree::load(&model)?;
            let rules = tree.rules();
            let text = if json {
                serde_json::to_string_pretty(&rules)? + "\n"
            } else if exact {
                rules.to_text()
            } else {
                rules.to_text_rounded(digits)
            };
            write_stdout(&text)
        }
        ModelCommand::Eval {
            model,
            data,
            target,
            drop_missing,
            reliability,
            force,
        } => {
            if let Some(p) = reliability.as_ref().filter(|p| p.exists() && !force) {
                bail!(
                    "{}: the file already exists; choose another name or pass --force to replace it",
                    p.display()
                );
            }
            let tree = ModelTree::load(&model)?;
            let opts = ReadOptions {
                target: Some(target.unwrap_or_else(|| tree.target_name().to_string())),
                missing: if drop_missing {
                    Missing::DropRow
                } else {
                    Missing::Error
                },
            };
            let set = Dataset::load(&data, &opts)?;
            let name = data.display().to_string();
            let m = tree.evaluate(&set, &name)?;
            let mut out = metrics_header() + &metrics_row("data", &m);
            let groups = set
                .feature_names()
                .iter()
                .position(|f| f == "Episode")
                .map(|j| set.rows().map(|r| r[j]).collect::<Vec<f64>>());
            let (set, tasks) = super::learn::take_tasks(set, groups.as_deref(), &name)?;
            match tree.check_intervals(&set, tasks.as_deref(), &name)? {
                None => out.push_str(&format!(
                    "{}: the model has no prediction intervals (learned before them); none claimed\n",
                    model.display()
                )),
                Some(check) => {
                    out.push_str(&format!(
                        "\nprediction intervals calibrated on {}; coverage on {name}:\n",
                        tree.intervals().expect("checked").calibrated_on
                    ));
                    out.push_str(&calibration_text(&check, tree.target_unit()));
                    if let Some(p) = &reliability {
                        let png = reliability_png(
                            &format!("{}: coverage of the prediction intervals", model.display()),
                            &series(&check),
                        )?;
                        super::common::write_file(p, png)?;
                        out.push_str(&format!("wrote {}\n", p.display()));
                    }
                }
            }
            write_stdout(&out)
        }
    }
}

fn series(check: &Calibration) -> Vec<Series<'_>> {
    let mut s = vec![Series {
        name: "per row".into(),
        report: &check.step,
    }];
    if let Some(t) = &check.task {
        s.push(Series {
            name: "per task".into(),
            report: t,
        });
    }
    s
}

/// The calibration table as text: coverage at each level and the nominal level's mean width.
pub(crate) fn calibration_text(check: &Calibration, unit: Option<&str>) -> String {
    let s = series(check);
    let levels = levels_of(&s);
    table_text(
        &table_header(&levels, unit.unwrap_or("target units")),
        &table_rows(&s, &levels),
    )
}
