//! Points and poses from the text a person types: `X,Y` and `X,Y,THETA` (metres, radians).
//!
//! Every command-line flag and config value that takes a point or a pose parses it here, so they
//! all accept the same spelling and explain a mistake the same way.

use crate::geometry::{Pose2, Vec2};
use std::str::FromStr;
use thiserror::Error;

/// A point or pose that is not a list of the right number of finite numbers.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("expected {expected}: {count} comma-separated finite numbers, got `{got}`")]
pub struct ParseGeometryError {
    /// What was expected, e.g. `X,Y (metres)`.
    pub expected: &'static str,
    pub count: usize,
    /// The text given.
    pub got: String,
}

fn numbers<const N: usize>(
    s: &str,
    expected: &'static str,
) -> Result<[f64; N], ParseGeometryError> {
    let err = || ParseGeometryError {
        expected,
        count: N,
        got: s.to_owned(),
    };
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| err())?;
    let a: [f64; N] = v.try_into().map_err(|_| err())?;
    if a.iter().all(|x| x.is_finite()) {
        Ok(a)
    } else {
        Err(err())
    }
}

impl FromStr for Vec2 {
    type Err = ParseGeometryError;

    /// `X,Y` in metres, e.g. `1.5,-2`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let [x, y] = numbers(s, "X,Y (metres)")?;
        Ok(Vec2::new(x, y))
    }
}

impl FromStr for Pose2 {
    type Err = ParseGeometryError;

    /// `X,Y,THETA` in metres and radians, e.g. `1.5,-2,0.785`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let [x, y, theta] = numbers(s, "X,Y,THETA (metres, radians)")?;
        Ok(Pose2::new(x, y, theta))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_poses_parse_with_spaces() {
        assert_eq!("1.5, -2".parse::<Vec2>().unwrap(), Vec2::new(1.5, -2.0));
        assert_eq!(
            " 1,2 ,0.5".parse::<Pose2>().unwrap(),
            Pose2::new(1.0, 2.0, 0.5)
        );
    }

    #[test]
    fn wrong_counts_and_non_numbers_are_refused_with_the_text() {
        for bad in ["1", "1,2,3", "a,b", "", "1,inf", "1,NaN"] {
            let e = bad.parse::<Vec2>().unwrap_err();
            assert_eq!(e.got, bad);
            assert!(e.to_string().contains("X,Y (metres)"), "{e}");
        }
        for bad in ["1,2", "1,2,3,4", "1,2,x"] {
            let e = bad.parse::<Pose2>().unwrap_err();
            assert!(e.to_string().contains("3 comma-separated"), "{e}");
        }
    }
}
