//! Calibration reports of predicted times: how often the intervals hold the truth.
//!
//! The intervals themselves are appeal-learn's (split conformal on held-out episodes, see
//! [`appeal_learn::Intervals`]); this module turns a check of them into what `appeal model eval`
//! and `appeal experiment` show: a table of coverage and mean width per level, per ApproachPoint
//! and per task, and the reliability plot (nominal against empirical coverage). The ETA check
//! ([`eta_coverage`]) is the strictest: the interval around what the projection predicted when a
//! task started, against how long the robot then actually took, on evaluation runs no model ever
//! saw.

use appeal_learn::{CoverageReport, LevelCoverage, ModelTree, NOMINAL};
use appeal_viz::VizError;

/// One named series of a calibration table (e.g. `held-out ApproachPoints`).
pub struct Series<'a> {
    pub name: String,
    pub report: &'a CoverageReport,
}

/// The table header: series, n, then coverage at each level, then the nominal level's width.
pub fn table_header(levels: &[f64], unit: &str) -> Vec<String> {
    let mut h = vec!["predicted".to_string(), "n".to_string()];
    h.extend(levels.iter().map(|l| format!("{:.0} % covers", 100.0 * l)));
    h.push(format!("{:.0} % width, {unit} (mean)", 100.0 * NOMINAL));
    h
}

/// The levels any of the series has, increasing.
pub fn levels_of(series: &[Series]) -> Vec<f64> {
    let mut l: Vec<f64> = series
        .iter()
        .flat_map(|s| s.report.levels.iter().map(|c| c.level))
        .collect();
    l.sort_by(f64::total_cmp);
    l.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    l
}

/// One row per series: coverage in % at each level (`—` where not calibrated), and the mean
/// width at [`NOMINAL`].
pub fn table_rows(series: &[Series], levels: &[f64]) -> Vec<Vec<String>> {
    series
        .iter()
        .map(|s| {
            let mut r = vec![s.name.clone(), s.report.n.to_string()];
            r.extend(levels.iter().map(|&l| {
                s.report
                    .at(l)
                    .map_or("—".into(), |c| format!("{:.1} %", 100.0 * c.covered))
            }));
            r.push(
                s.report
                    .at(NOMINAL)
                    .map_or("—".into(), |c| format!("{:.2}", c.mean_width)),
            );
            r
        })
        .collect()
}

/// The table as aligned plain text (for the terminal).
pub fn table_text(header: &[String], rows: &[Vec<String>]) -> String {
    let cols = header.len();
    let width: Vec<usize> = (0..cols)
        .map(|j| {
            std::iter::once(&header[j])
                .chain(rows.iter().map(|r| &r[j]))
                .map(|c| c.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (j, c) in cells.iter().enumerate() {
            let pad = width[j] - c.chars().count();
            if j == 0 {
                s.push_str(c);
                s.push_str(&" ".repeat(pad));
            } else {
                s.push_str("  ");
                s.push_str(&" ".repeat(pad));
                s.push_str(c);
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(header);
    for r in rows {
        out.push_str(&line(r));
    }
    out
}

/// The reliability plot of the series as PNG bytes.
pub fn reliability_png(title: &str, series: &[Series]) -> Result<Vec<u8>, VizError> {
    let points: Vec<(String, Vec<(f64, f64)>)> = series
        .iter()
        .filter(|s| s.report.n > 0)
        .map(|s| {
            (
                format!("{} (n = {})", s.name, s.report.n),
                s.report
                    .levels
                    .iter()
                    .map(|c| (c.level, c.covered))
                    .collect(),
            )
        })
        .collect();
    let img = appeal_viz::reliability_chart(title, &points, (900, 700))?;
    appeal_viz::png_bytes(&img)
}

/// One task's predicted time when it started, its interval and what it took.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TaskEta {
    pub run: usize,
    pub task: usize,
    pub name: String,
    /// The projection's predicted time to the goal at the task's first decision, s.
    pub eta: f64,
    /// Its [`NOMINAL`] interval, s (none when the model has no task intervals).
    pub interval: Option<[f64; 2]>,
    /// What it took, s, and whether it was completed.
    pub seconds: f64,
    pub done: bool,
}

/// Coverage of the task intervals around the ETAs of completed tasks (a failed task's time is
/// how long the robot took to give up, not a duration the ETA predicted).
pub fn eta_coverage(tree: &ModelTree, etas: &[TaskEta]) -> Option<CoverageReport> {
    let t = tree.intervals()?.task.as_ref()?;
    let done: Vec<&TaskEta> = etas.iter().filter(|e| e.done).collect();
    let levels = t
        .levels
        .iter()
        .map(|&level| {
            let (mut inside, mut width) = (0usize, 0.0);
            for e in &done {
                let [lo, hi] = tree
                    .task_interval(e.eta, level)
                    .expect("a calibrated level");
                inside += usize::from(lo <= e.seconds && e.seconds <= hi);
                width += hi - lo;
            }
            let n = done.len().max(1) as f64;
            LevelCoverage {
                level,
                covered: inside as f64 / n,
                mean_width: width / n,
            }
        })
        .collect();
    Some(CoverageReport {
        n: done.len(),
        levels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(n: usize, cov: &[(f64, f64)]) -> CoverageReport {
        CoverageReport {
            n,
            levels: cov
                .iter()
                .map(|&(level, covered)| LevelCoverage {
                    level,
                    covered,
                    mean_width: 10.0 * level,
                })
                .collect(),
        }
    }

    #[test]
    fn the_table_has_a_column_per_level_and_dashes_where_uncalibrated() {
        let a = report(100, &[(0.5, 0.49), (0.8, 0.812), (0.95, 0.95)]);
        let b = report(12, &[(0.5, 0.5), (0.8, 0.75)]);
        let s = [
            Series {
                name: "steps".into(),
                report: &a,
            },
            Series {
                name: "tasks".into(),
                report: &b,
            },
        ];
        let levels = levels_of(&s);
        assert_eq!(levels, [0.5, 0.8, 0.95]);
        let h = table_header(&levels, "s");
        assert_eq!(h[2..5], ["50 % covers", "80 % covers", "95 % covers"]);
        let rows = table_rows(&s, &levels);
        assert_eq!(
            rows[0],
            ["steps", "100", "49.0 %", "81.2 %", "95.0 %", "8.00"]
        );
        assert_eq!(rows[1][4], "—");
        let text = table_text(&h, &rows);
        assert_eq!(text.lines().count(), 3);
        assert!(reliability_png("t", &s).unwrap().starts_with(b"\x89PNG"));
    }
}
