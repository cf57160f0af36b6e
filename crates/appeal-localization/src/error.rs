//! Errors of the localization crate: bad parameters and unusable maps. Filter updates themselves
//! never fail (a scan without usable beams only moves the particles).

use thiserror::Error;

/// A parameter that failed validation; names the field as it is spelled in a config file.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("invalid parameter `{field}` = {value}: {reason}")]
pub struct ParamsError {
    pub field: &'static str,
    pub value: String,
    pub reason: &'static str,
}

impl ParamsError {
    pub(crate) fn new(
        field: &'static str,
        value: impl std::fmt::Display,
        reason: &'static str,
    ) -> Self {
        ParamsError {
            field,
            value: value.to_string(),
            reason,
        }
    }
}

/// Why a localizer or a map updater could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum LocalizationError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The distance field was computed for another grid.
    #[error(
        "the distance field is {field_width}x{field_height} cells at {field_resolution} m but the map is \
         {map_width}x{map_height} at {map_resolution} m; compute the field from this map \
         (DistanceField::from_grid(&map, Obstacles::OccupiedOrUnknown))"
    )]
    FieldMismatch {
        field_width: usize,
        field_height: usize,
        field_resolution: f64,
        map_width: usize,
        map_height: usize,
        map_resolution: f64,
    },
    /// Global localization and particle injection sample free cells; the map has none.
    #[error("the map has no free cell to place particles in")]
    NoFreeSpace,
    /// The known start pose is not a finite pose.
    #[error("the start pose ({x}, {y}, {theta}) is not finite")]
    StartNotFinite { x: f64, y: f64, theta: f64 },
}
