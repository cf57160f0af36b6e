//! `appeal learn`: fit a model tree to a data set, print its rules and errors, save it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::bail;
use appeal_learn::{
    Dataset, LeafModel, Metrics, Missing, ModelTree, NodeFeatures, Pruning, ReadOptions,
};
use clap::ValueEnum;

/// Learn a model tree (M5-style, linear models in the leaves) and print it as rules.
///
/// The data is CSV with a header row (numeric columns) or ARFF (nominal attributes become 0/1
/// indicator columns). The target is the last column unless --target names one. With one data
/// file, a seeded --test-frac is held out for testing: whole groups (episodes) when the data has
/// the --group column (`appeal collect` writes `Episode`), which is then no model input (nor is its
/// `Task` column), and a
/// tree fitted on a split by row is reported beside it (optimistic: rows of one episode are
/// alike); rows otherwise. --train/--test give the two sets as files instead. Prints the rules, then RMSE, MAE and R² on the training, pruning and
/// test sets, and saves the model as JSON (never replacing a file without --force). The model
/// keeps split-conformal prediction intervals calibrated on half of the held-out episodes (per
/// example, and per task when the data has a `Task` column); their coverage on the other half is
/// printed last.
#[derive(Debug, clap::Args)]
pub struct LearnArgs {
    /// Data set (CSV or .arff); omit it when giving --train (and --test).
    #[arg(required_unless_present = "train", conflicts_with = "train")]
    data: Option<PathBuf>,
    /// Where to save the model (JSON).
    #[arg(short = 'o', long)]
    output: PathBuf,
    /// The column to predict (default: the last column).
    #[arg(long)]
    target: Option<String>,
    /// Leaf models: single = the one best feature (the paper's Experiment 1), multi = least
    /// squares on all features with M5 term elimination (Experiment 2).
    #[arg(long, value_enum, default_value_t = Leaves::Multi)]
    leaves: Leaves,
    /// Depth limit (the paper uses 7).
    #[arg(long, default_value_t = 7)]
    max_depth: usize,
    /// Fewest training examples in a leaf.
    #[arg(long, default_value_t = 4)]
    min_leaf: usize,
    /// Pruning: m5 = estimated error with M5's (n+2v)/(n−v) compensation on the training data
    /// (Weka M5P's); reduced-error = on a held-out pruning set (the paper's); none.
    #[arg(long, value_enum, default_value_t = PruningArg::M5)]
    pruning: PruningArg,
    /// Fraction of the training rows held out for reduced-error pruning (implies
    /// --pruning reduced-error; default 0.25 there).
    #[arg(long)]
    prune_frac: Option<f64>,
    /// The column whose values group the rows (held out together, not a model input); default
    /// `Episode` when the data has it, otherwise the split is by row.
    #[arg(long, value_name = "COLUMN", conflicts_with = "split_by_row")]
    group: Option<String>,
    /// Hold out rows, not groups, even when the data has an `Episode` column (which is then
    /// still no model input).
    #[arg(long)]
    split_by_row: bool,
    /// Fraction of the rows held out as the test set (one data file only).
    #[arg(long, default_value_t = 0.2, conflicts_with = "train")]
    test_frac: f64,
    /// M5 smoothing of the leaf models with their ancestors' (k = 15); on by default, as in
    /// Weka M5P.
    #[arg(long, overrides_with = "no_smoothing")]
    smoothing: bool,
    /// Leave the leaf models unsmoothed.
    #[arg(long, overrides_with = "smoothing")]
    no_smoothing: bool,
    /// Features a node's linear model may use: tested-below = those tested in its subtree (M5,
    /// Weka M5P: grown leaves are constants), all = every feature at every node.
    #[arg(long, value_enum, default_value_t = NodeFeaturesArg::All)]
    node_features: NodeFeaturesArg,
    /// The smallest share of a node's examples each side of a split keeps (0: only
    /// --min-leaf; Weka M5P's split search keeps 0.2).
    #[arg(long, default_value_t = appeal_learn::DEFAULT_MIN_SPLIT_SHARE, value_name = "SHARE")]
    min_split_share: f64,
    /// How far a leaf's predictions may go beyond its training targets, as a share of their
    /// range; `inf` leaves them unbounded (as M5 and Weka M5P).
    #[arg(long, default_value_t = appeal_learn::DEFAULT_EXTRAPOLATION, value_name = "SHARE")]
    extrapolation: f64,
    /// Seed of the test split and the pruning-set draw.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Replace the output file if it exists.
    #[arg(long)]
    force: bool,
    /// Training set as a file (instead of splitting one data file).
    #[arg(long)]
    train: Option<PathBuf>,
    /// Test set as a file (with --train); its columns are matched to the training set's by name.
    #[arg(long, requires = "train")]
    test: Option<PathBuf>,
    /// Unit of the target, printed after the rule errors (e.g. s).
    #[arg(long)]
    unit: Option<String>,
    /// Significant digits of the printed rules (the model file is always exact).
    #[arg(long, default_value_t = 4)]
    digits: usize,
    /// Print the rules exactly (parseable back into the same model).
    #[arg(long)]
    exact: bool,
    /// Leave out rows with missing values instead of stopping.
    #[arg(long)]
    drop_missing: bool,
    /// Do not print the rules (errors only).
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Leaves {
    Single,
    Multi,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum NodeFeaturesArg {
    TestedBelow,
    All,
}

#[derive(Debug, Clone, Copy, PartialEq, ValueEnum)]
enum PruningArg {
    M5,
    ReducedError,
    None,
}

/// The group column `appeal collect` writes.
const DEFAULT_GROUP: &str = "Episode";

pub fn run(args: LearnArgs) -> anyhow::Result<()> {
    if args.output.exists() && !args.force {
        bail!(
            "{}: the file already exists; choose another name or pass --force to replace it",
            args.output.display()
        );
    }
    let opts = ReadOptions {
        target: args.target.clone(),
        missing: if args.drop_missing {
            Missing::DropRow
        } else {
            Missing::Error
        },
    };
    let group_col = args
        .group
        .clone()
        .unwrap_or_else(|| DEFAULT_GROUP.to_string());
    // The group column is an id, never a model input: taken out of every file that has it; so is
    // the `Task` column of `appeal collect` (the task within the episode).
    let strip = |data: Dataset, path: &Path| -> anyhow::Result<Stripped> {
        let file = path.display().to_string();
        let (data, groups) = if data.feature_names().contains(&group_col) {
            let (rest, g) = data.take_feature(&group_col, &file)?;
            (rest, Some(g))
        } else if args.group.is_some() {
            bail!(
                "{}: --group names no column `{group_col}` (columns: {})",
                path.display(),
                data.feature_names().join(", ")
            );
        } else {
            (data, None)
        };
        let (data, tasks) = take_tasks(data, groups.as_deref(), &file)?;
        Ok((data, groups, tasks))
    };
    // (training set, test set, its name, the row-split sets to compare with, and the test
    // rows' groups and tasks for the interval calibration)
    let (train, test, test_name, by_row, held) = match (&args.data, &args.train) {
        (Some(path), _) => {
            let (data, groups, tasks) = strip(load(path, &opts)?, path)?;
            let name = path.display().to_string();
            match groups.filter(|_| !args.split_by_row) {
                Some(g) => {
                    let (train_idx, test_idx) =
                        data.split_group_indices(&g, args.seed, args.test_frac)?;
                    let (train, test) = (data.subset(&train_idx), data.subset(&test_idx));
                    let frac = test.len() as f64 / data.len().max(1) as f64;
                    let rows = data.split(args.seed, 0.0, frac)?;
                    let pick = |v: &[f64]| test_idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
                    let held = (pick(&g), tasks.as_deref().map(pick));
                    (
                        train,
                        Some(test),
                        name,
                        Some((rows.train, rows.test)),
                        Some(held),
                    )
                }
                None => {
                    let split = data.split(args.seed, 0.0, args.test_frac)?;
                    (split.train, Some(split.test), name, None, None)
                }
            }
        }
        (None, Some(train_path)) => {
            let train = strip(load(train_path, &opts)?, train_path)?.0;
            let (test, held) = match &args.test {
                Some(p) => {
                    let opts = ReadOptions {
                        target: Some(train.target_name().to_string()),
                        ..opts.clone()
                    };
                    let (t, g, k) = strip(load(p, &opts)?, p)?;
                    (Some(t), g.map(|g| (g, k)))
                }
                None => (None, None),
            };
            let name = args.test.as_ref().map(|p| p.display().to_string());
            (train, test, name.unwrap_or_default(), None, held)
        }
        (None, None) => bail!("give a data file, or --train (and --test)"),
    };
    let pruning = match (args.pruning, args.prune_frac) {
        (PruningArg::M5 | PruningArg::ReducedError, Some(f)) => {
            Pruning::ReducedError { fraction: f }
        }
        (PruningArg::ReducedError, None) => Pruning::ReducedError { fraction: 0.25 },
        (PruningArg::M5, None) => Pruning::M5,
        (PruningArg::None, None) => Pruning::None,
        (PruningArg::None, Some(_)) => {
            bail!("--prune-frac needs reduced-error pruning, not --pruning none")
        }
    };
    let params = ModelTree::params()
        .leaves(match args.leaves {
            Leaves::Single => LeafModel::SingleVariate,
            Leaves::Multi => LeafModel::MultiVariate,
        })
        .max_depth(args.max_depth)
        .min_leaf(args.min_leaf)
        .min_split_share(args.min_split_share)
        .pruning(pruning)
        .smoothing(args.smoothing || !args.no_smoothing)
        .node_features(match args.node_features {
            NodeFeaturesArg::TestedBelow => NodeFeatures::TestedBelow,
            NodeFeaturesArg::All => NodeFeatures::All,
        })
        .extrapolation(args.extrapolation)
        .seed(args.seed)
        .check()?;
    let started = Instant::now();
    let mut tree = params.fit(&train)?.with_target_unit(args.unit.clone());
    let fit_time = started.elapsed();
    // Prediction intervals: calibrated on half of the held-out groups, checked on the other half
    // (rows stand for themselves when there are no groups).
    let calibration = match &test {
        Some(t) if !t.is_empty() => {
            let (groups, tasks) = held
                .clone()
                .unwrap_or_else(|| ((0..t.len()).map(|i| i as f64).collect(), None));
            match appeal_learn::calibrate_held_out(
                &tree,
                t,
                &groups,
                tasks.as_deref(),
                args.seed.wrapping_add(4),
                &test_name,
            ) {
                Ok((intervals, check)) => {
                    tree = tree.with_intervals(Some(intervals));
                    Ok(check)
                }
                Err(e) => Err(format!("no prediction intervals: {e}")),
            }
        }
        _ => Err("no prediction intervals: there is no test set to calibrate them on".into()),
    };

    // Evaluate and save first, print last: a closed pipe (`| head`) must not lose the model.
    let test_metrics = match &test {
        Some(t) if !t.is_empty() => Some(tree.evaluate(t, &test_name)?),
        _ => None,
    };
    let row_metrics = match &by_row {
        Some((tr, te)) if !te.is_empty() => Some(params.fit(tr)?.evaluate(te, &test_name)?),
        _ => None,
    };
    // Written whole or not at all (temporary file + rename), like every output of appeal.
    if args.output.exists() && !args.force {
        return Err(appeal_learn::LearnError::AlreadyExists {
            file: args.output.display().to_string(),
        }
        .into());
    }
    super::common::write_file(&args.output, tree.to_json())?;

    let rules = tree.rules();
    let pre: Vec<usize> = rules.rules.iter().map(|r| r.n_preconditions()).collect();
    let grow = tree.summary().grow;
    let prune = tree.summary().prune;
    let mut out = String::new();
    writeln!(
        out,
        "{} rules ({} leaves grown, depth {}), {}–{} preconditions; grown from {} examples{}, fitted in {:.1} ms",
        rules.rules.len(),
        tree.summary().leaves_grown,
        tree.depth(),
        pre.iter().min().unwrap_or(&0),
        pre.iter().max().unwrap_or(&0),
        grow.n,
        prune
            .map(|p| format!(", pruned on {}", p.n))
            .unwrap_or_default(),
        fit_time.as_secs_f64() * 1e3
    )?;
    if !args.quiet {
        let text = if args.exact {
            rules.to_text()
        } else {
            rules.to_text_rounded(args.digits)
        };
        writeln!(out, "\n{text}")?;
    }
    out.push_str(&metrics_header());
    out.push_str(&metrics_row("train", &grow));
    if let Some(p) = prune {
        out.push_str(&metrics_row("pruning", &p));
    }
    match (&test, test_metrics) {
        (_, Some(m)) => out.push_str(&metrics_row("test", &m)),
        (Some(_), None) => writeln!(out, "{:<8} {:>7}", "test", 0)?,
        (None, None) => {}
    }
    if let Some(m) = row_metrics {
        out.push_str(&metrics_row("by-row", &m));
        writeln!(
            out,
            "test: whole `{group_col}` groups held out; by-row: a tree fitted on a split by row, tested on as many rows (optimistic: rows of one group are alike)"
        )?;
    }
    match &calibration {
        Ok(check) => {
            let iv = tree.intervals().expect("calibrated");
            writeln!(
                out,
                "\nprediction intervals (split conformal) calibrated on {}; their coverage on the other half of the held-out {}:",
                iv.calibrated_on,
                if held.is_some() { "groups" } else { "rows" }
            )?;
            out.push_str(&super::model::calibration_text(check, args.unit.as_deref()));
        }
        Err(why) => writeln!(out, "{why}")?,
    }
    writeln!(out, "saved {}", args.output.display())?;
    write_stdout(&out)
}

/// A data set, its group labels and its task labels (when it has those columns).
type Stripped = (Dataset, Option<Vec<f64>>, Option<Vec<f64>>);

/// The column of `appeal collect` naming a row's task within its episode.
pub(crate) const TASK_COLUMN: &str = "Task";

/// Takes the `Task` column out of `data` when it has one; the labels it returns name each task
/// once across the file (the pair of group and task).
pub(crate) fn take_tasks(
    data: Dataset,
    groups: Option<&[f64]>,
    file: &str,
) -> anyhow::Result<(Dataset, Option<Vec<f64>>)> {
    if !data.feature_names().iter().any(|f| f == TASK_COLUMN) {
        return Ok((data, None));
    }
    let (rest, tasks) = data.take_feature(TASK_COLUMN, file)?;
    let mut index = std::collections::HashMap::new();
    let labels = tasks
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let g = groups.map_or(0.0, |g| g[i]);
            let next = index.len();
            *index
                .entry(((g + 0.0).to_bits(), (t + 0.0).to_bits()))
                .or_insert(next) as f64
        })
        .collect();
    Ok((rest, Some(labels)))
}

/// Writes to standard output; a reader that went away (a closed pipe) is not an error.
pub(crate) fn write_stdout(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}

fn load(path: &Path, opts: &ReadOptions) -> anyhow::Result<Dataset> {
    Ok(Dataset::load(path, opts)?)
}

pub(crate) fn metrics_header() -> String {
    format!(
        "{:<8} {:>7} {:>14} {:>14} {:>8}\n",
        "set", "n", "RMSE", "MAE", "R²"
    )
}

pub(crate) fn metrics_row(name: &str, m: &Metrics) -> String {
    format!(
        "{:<8} {:>7} {:>14.6} {:>14.6} {:>8.4}\n",
        name, m.n, m.rmse, m.mae, m.r2
    )
}
