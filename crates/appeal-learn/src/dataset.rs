//! `Dataset`: named numeric features, one target, rows of `f64`; and its seeded splits.
//!
//! A model tree learns from a table: every row is an example (for APPEAL, one executed
//! ApproachPoint), every feature a number, the target the quantity to predict (its duration).
//! The type checks once, at construction, that the table is rectangular, finite and named, so
//! the learner never has to. Rows are stored row-major because prediction and evaluation read
//! whole rows; the learner makes its own column-major copy.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::error::{LearnError, name_list};

/// A regression data set: feature names, rows of finite `f64` features, and a finite target.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    feature_names: Vec<String>,
    target_name: String,
    /// Row-major, `len() * n_features()` values.
    values: Vec<f64>,
    target: Vec<f64>,
}

/// A train / pruning / test partition of one data set (see [`Dataset::split`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Split {
    pub train: Dataset,
    pub prune: Dataset,
    pub test: Dataset,
}

impl Dataset {
    /// Builds a data set from rows; every row needs one value per feature, all finite, and the
    /// names must be distinct (the target's too).
    pub fn new(
        feature_names: Vec<String>,
        target_name: impl Into<String>,
        rows: Vec<Vec<f64>>,
        target: Vec<f64>,
    ) -> Result<Self, LearnError> {
        let d = feature_names.len();
        let mut values = Vec::with_capacity(rows.len() * d);
        for (i, row) in rows.iter().enumerate() {
            if row.len() != d {
                return Err(LearnError::InvalidData(format!(
                    "row {i} has {} values but there are {d} features",
                    row.len()
                )));
            }
            values.extend_from_slice(row);
        }
        Self::from_flat(feature_names, target_name.into(), values, target)
    }

    /// Builds a data set from row-major values (`target.len() * feature_names.len()` of them).
    pub fn from_flat(
        feature_names: Vec<String>,
        target_name: String,
        values: Vec<f64>,
        target: Vec<f64>,
    ) -> Result<Self, LearnError> {
        let d = feature_names.len();
        if values.len() != target.len() * d {
            return Err(LearnError::InvalidData(format!(
                "{} feature values for {} rows of {d} features",
                values.len(),
                target.len()
            )));
        }
        let mut seen = std::collections::HashSet::new();
        for name in feature_names.iter().chain(std::iter::once(&target_name)) {
            if name.is_empty() {
                return Err(LearnError::InvalidData("a column has an empty name".into()));
            }
            if !seen.insert(name.as_str()) {
                return Err(LearnError::InvalidData(format!(
                    "the column name `{name}` appears twice"
                )));
            }
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(LearnError::InvalidData(format!(
                "row {}, feature `{}` is {}; model trees need finite numbers",
                k / d.max(1),
                feature_names[k % d.max(1)],
                values[k]
            )));
        }
        if let Some(i) = target.iter().position(|v| !v.is_finite()) {
            return Err(LearnError::InvalidData(format!(
                "row {i}, target `{target_name}` is {}; model trees need finite numbers",
                target[i]
            )));
        }
        Ok(Self {
            feature_names,
            target_name,
            values,
            target,
        })
    }

    /// The number of rows (examples).
    pub fn len(&self) -> usize {
        self.target.len()
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.target.is_empty()
    }

    /// The number of features (columns besides the target).
    pub fn n_features(&self) -> usize {
        self.feature_names.len()
    }

    /// The feature names, in column order.
    pub fn feature_names(&self) -> &[String] {
        &self.feature_names
    }

    /// The name of the target column.
    pub fn target_name(&self) -> &str {
        &self.target_name
    }

    /// Row `i`'s features.
    pub fn row(&self, i: usize) -> &[f64] {
        let d = self.n_features();
        &self.values[i * d..(i + 1) * d]
    }

    /// All rows, in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        (0..self.len()).map(|i| self.row(i))
    }

    /// The targets, one per row.
    pub fn target(&self) -> &[f64] {
        &self.target
    }

    /// The features, row-major.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The rows at `indices`, in that order (indices may repeat).
    pub fn subset(&self, indices: &[usize]) -> Dataset {
        let d = self.n_features();
        let mut values = Vec::with_capacity(indices.len() * d);
        let mut target = Vec::with_capacity(indices.len());
        for &i in indices {
            values.extend_from_slice(self.row(i));
            target.push(self.target[i]);
        }
        Dataset {
            feature_names: self.feature_names.clone(),
            target_name: self.target_name.clone(),
            values,
            target,
        }
    }

    /// The same rows with the columns named `names`, in that order — how a model's features are
    /// found by name in a file whose columns are ordered differently. `file` names the data in
    /// the error listing the missing columns.
    pub fn select_features(&self, names: &[String], file: &str) -> Result<Dataset, LearnError> {
        let mut index = Vec::with_capacity(names.len());
        let mut missing = Vec::new();
        for name in names {
            match self.feature_names.iter().position(|f| f == name) {
                Some(j) => index.push(j),
                None => missing.push(name.clone()),
            }
        }
        if !missing.is_empty() {
            return Err(LearnError::MissingFeatures {
                file: file.to_string(),
                missing: name_list(&missing),
                available: name_list(&self.feature_names),
            });
        }
        let mut values = Vec::with_capacity(self.len() * names.len());
        for row in self.rows() {
            values.extend(index.iter().map(|&j| row[j]));
        }
        Ok(Dataset {
            feature_names: names.to_vec(),
            target_name: self.target_name.clone(),
            values,
            target: self.target.clone(),
        })
    }

    /// A seeded random permutation of the row indices (ChaCha8, so the same seed gives the same
    /// order on every machine and thread count).
    pub fn permutation(&self, seed: u64) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.len()).collect();
        idx.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        idx
    }

    /// Splits the rows at random (seeded) into train, pruning and test sets: after the
    /// permutation, the first `round(test_frac·n)` rows are the test set, the next
    /// `round(prune_frac·n)` the pruning set, the rest the training set. Each fraction is in
    /// [0, 1) and together they leave at least one training row.
    pub fn split(&self, seed: u64, prune_frac: f64, test_frac: f64) -> Result<Split, LearnError> {
        for (name, f) in [("prune_frac", prune_frac), ("test_frac", test_frac)] {
            if !(0.0..1.0).contains(&f) {
                return Err(LearnError::InvalidParam {
                    name,
                    value: f.to_string(),
                    reason: "a fraction of the rows must be in [0, 1)",
                });
            }
        }
        let n = self.len();
        let n_test = (test_frac * n as f64).round() as usize;
        let n_prune = (prune_frac * n as f64).round() as usize;
        if n_test + n_prune >= n {
            return Err(LearnError::TooFewRows {
                message: format!(
                    "{n} rows leave no training rows after {n_test} test and {n_prune} pruning rows; use smaller fractions or more data"
                ),
            });
        }
        let idx = self.permutation(seed);
        Ok(Split {
            test: self.subset(&idx[..n_test]),
            prune: self.subset(&idx[n_test..n_test + n_prune]),
            train: self.subset(&idx[n_test + n_prune..]),
        })
    }

    /// The data without the feature `name`, and that column's values: how a column that is no
    /// model input (an episode id) is taken out. `file` names the data in the error.
    pub fn take_feature(&self, name: &str, file: &str) -> Result<(Dataset, Vec<f64>), LearnError> {
        let Some(j) = self.feature_names.iter().position(|f| f == name) else {
            return Err(LearnError::MissingFeatures {
                file: file.to_string(),
                missing: format!("`{name}`"),
                available: name_list(&self.feature_names),
            });
        };
        let column: Vec<f64> = self.rows().map(|r| r[j]).collect();
        let keep: Vec<String> = self
            .feature_names
            .iter()
            .filter(|f| *f != name)
            .cloned()
            .collect();
        Ok((self.select_features(&keep, file)?, column))
    }

    /// Splits the rows into (train, test) by group: every row whose `groups` value (an episode
    /// or task id, one per row) is drawn for the test set goes there, so no group is on both
    /// sides. The distinct groups, in increasing order, are permuted with `seed` (ChaCha8) and
    /// taken into the test set until it holds at least `round(test_frac·n)` rows; both sides
    /// keep the file order. Rows of one episode are alike (same building part, same robot), so
    /// a row split tests on near-copies of training rows and reports an optimistic error.
    pub fn split_groups(
        &self,
        groups: &[f64],
        seed: u64,
        test_frac: f64,
    ) -> Result<(Dataset, Dataset), LearnError> {
        let (train, test) = self.split_group_indices(groups, seed, test_frac)?;
        Ok((self.subset(&train), self.subset(&test)))
    }

    /// The row indices (train, test) of [`Dataset::split_groups`], for callers that keep other
    /// per-row data (task ids) beside the data set.
    pub fn split_group_indices(
        &self,
        groups: &[f64],
        seed: u64,
        test_frac: f64,
    ) -> Result<(Vec<usize>, Vec<usize>), LearnError> {
        if !(0.0..1.0).contains(&test_frac) {
            return Err(LearnError::InvalidParam {
                name: "test_frac",
                value: test_frac.to_string(),
                reason: "a fraction of the rows must be in [0, 1)",
            });
        }
        if groups.len() != self.len() {
            return Err(LearnError::InvalidData(format!(
                "{} group labels for {} rows",
                groups.len(),
                self.len()
            )));
        }
        let key = |g: f64| (g + 0.0).to_bits(); // -0 and 0 are one group
        let mut distinct: Vec<f64> = groups.to_vec();
        distinct.sort_by(f64::total_cmp);
        distinct.dedup_by(|a, b| key(*a) == key(*b));
        let mut order: Vec<usize> = (0..distinct.len()).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        let mut size = std::collections::HashMap::new();
        for &g in groups {
            *size.entry(key(g)).or_insert(0usize) += 1;
        }
        let want = (test_frac * self.len() as f64).round() as usize;
        let mut in_test = std::collections::HashSet::new();
        let mut n_test = 0;
        for &k in &order {
            if n_test >= want {
                break;
            }
            let g = key(distinct[k]);
            in_test.insert(g);
            n_test += size[&g];
        }
        if n_test >= self.len() && !self.is_empty() {
            return Err(LearnError::TooFewRows {
                message: format!(
                    "{} groups of {} rows leave no training rows after the test groups; use a smaller test fraction or more groups",
                    distinct.len(),
                    self.len()
                ),
            });
        }
        let (test, train): (Vec<usize>, Vec<usize>) =
            (0..self.len()).partition(|&i| in_test.contains(&key(groups[i])));
        Ok((train, test))
    }

    /// The column-major copy the learner sweeps: `columns[j][i]` is row `i`'s feature `j`.
    pub(crate) fn columns(&self) -> Vec<Vec<f64>> {
        let d = self.n_features();
        (0..d)
            .map(|j| self.values.iter().skip(j).step_by(d).copied().collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Dataset {
        Dataset::new(
            vec!["a".into(), "b".into()],
            "y",
            (0..10).map(|i| vec![i as f64, (i * i) as f64]).collect(),
            (0..10).map(|i| i as f64 * 2.0).collect(),
        )
        .unwrap()
    }

    #[test]
    fn rejects_ragged_rows_nan_and_duplicate_names() {
        let e = Dataset::new(vec!["a".into()], "y", vec![vec![1.0, 2.0]], vec![1.0]).unwrap_err();
        assert!(e.to_string().contains("row 0 has 2 values"), "{e}");
        let e = Dataset::new(vec!["a".into()], "y", vec![vec![f64::NAN]], vec![1.0]).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
        let e = Dataset::new(vec!["y".into()], "y", vec![vec![1.0]], vec![1.0]).unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
    }

    #[test]
    fn split_partitions_rows_and_is_seeded() {
        let d = small();
        let s = d.split(3, 0.2, 0.3).unwrap();
        assert_eq!((s.train.len(), s.prune.len(), s.test.len()), (5, 2, 3));
        let mut all: Vec<f64> = [&s.train, &s.prune, &s.test]
            .iter()
            .flat_map(|p| p.target().to_vec())
            .collect();
        all.sort_by(f64::total_cmp);
        assert_eq!(all, d.target());
        assert_eq!(s, d.split(3, 0.2, 0.3).unwrap());
        assert_ne!(s.test, d.split(4, 0.2, 0.3).unwrap().test);
        assert!(d.split(1, 0.5, 0.5).is_err());
        assert!(d.split(1, -0.1, 0.5).is_err());
    }

    #[test]
    fn select_features_reorders_by_name_and_names_missing_ones() {
        let d = small();
        let s = d
            .select_features(&["b".into(), "a".into()], "t.csv")
            .unwrap();
        assert_eq!(s.row(3), &[9.0, 3.0]);
        let e = d.select_features(&["c".into()], "t.csv").unwrap_err();
        assert!(
            e.to_string().contains("`c`") && e.to_string().contains("t.csv"),
            "{e}"
        );
    }

    #[test]
    fn a_group_split_never_puts_one_group_on_both_sides() {
        // 60 rows in 13 groups of uneven size; the row index is stored as feature `i`.
        let groups: Vec<f64> = (0..60).map(|i| ((i * i) % 13) as f64).collect();
        let d = Dataset::new(
            vec!["i".into()],
            "y",
            (0..60).map(|i| vec![i as f64]).collect(),
            (0..60).map(|i| i as f64).collect(),
        )
        .unwrap();
        for seed in 0..20 {
            let (train, test) = d.split_groups(&groups, seed, 0.25).unwrap();
            assert_eq!(train.len() + test.len(), 60);
            assert!(test.len() >= 15, "{}", test.len());
            let of = |s: &Dataset| -> std::collections::BTreeSet<u64> {
                s.rows().map(|r| groups[r[0] as usize] as u64).collect()
            };
            assert!(of(&train).is_disjoint(&of(&test)), "seed {seed}");
            assert!(train.target().windows(2).all(|w| w[0] < w[1]), "file order");
            assert_eq!(
                (train.clone(), test.clone()),
                d.split_groups(&groups, seed, 0.25).unwrap()
            );
        }
        assert_ne!(
            d.split_groups(&groups, 1, 0.25).unwrap().1,
            d.split_groups(&groups, 2, 0.25).unwrap().1
        );
        // One group only: nothing left to train on.
        assert!(d.split_groups(&[7.0; 60], 1, 0.2).is_err());
        assert!(d.split_groups(&groups[..5], 1, 0.2).is_err());
    }

    #[test]
    fn take_feature_removes_the_column() {
        let d = small();
        let (rest, b) = d.take_feature("b", "t.csv").unwrap();
        assert_eq!(rest.feature_names(), ["a".to_string()]);
        assert_eq!(b[3], 9.0);
        assert!(
            d.take_feature("c", "t.csv")
                .unwrap_err()
                .to_string()
                .contains("t.csv")
        );
    }

    #[test]
    fn columns_are_the_transpose() {
        let d = small();
        let c = d.columns();
        assert_eq!(c[1][4], 16.0);
        assert_eq!(c[0].len(), 10);
    }
}
