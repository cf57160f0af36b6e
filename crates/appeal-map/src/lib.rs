//! Occupancy grids: the world model the execution layer plans on.
//!
//! The paper's robot plans on a grid map of the building (Section 3) and predicts action durations
//! from a segmentation of that map into narrow passages, passages and free passages (Section 4,
//! Figure 3). This crate owns the grid and everything computed from it alone:
//!
//! - [`OccupancyGrid`]: cells with ROS occupancy values, resolution and origin, world↔cell.
//! - [`distance`]: the exact Euclidean distance transform (Felzenszwalb–Huttenlocher).
//! - [`axes`], [`clearance`], [`segmentation`]: main axes, main-axis clearance and the narrow passage /
//!   passage / free passage segmentation of Figure 3.
//! - [`mapserver`]: ROS map_server files (YAML + PGM/PNG), read exactly as map_server reads them.
//! - [`ascii`]: a text format for map fixtures; [`goals`]: goals files, their validation, and goals
//!   spread over a map ([`spread_goals`]).
//! - [`generate`]: a procedural office floor with goals, the bundled default map.
//! - [`variant`]: rotated, resampled, grey-walled and spiky variants of a map, for robustness tests.

pub mod ascii;
pub mod axes;
pub mod clearance;
pub mod distance;
mod error;
pub mod generate;
pub mod goals;
mod grid;
mod image_io;
pub mod laser_view;
pub mod mapserver;
mod pgm;
pub mod segmentation;
pub mod variant;
pub mod warnings;

pub use ascii::{AsciiMap, parse_ascii_map, write_ascii_map};
pub use axes::{AxesConfig, MainAxes, main_axes};
pub use clearance::MainAxisClearance;
pub use error::MapError;
pub use generate::{Office, OfficeParams, OfficeParamsError, generate_office};
pub use goals::{
    Goal, GoalSpread, SpreadGoals, load_goals, parse_goals, save_goals, spread_goals,
    validate_goal_views, validate_goals, validate_goals_for_radius,
};
pub use grid::{Cell, CellCounts, FREE, GridGeometry, OCCUPIED, Occupancy, OccupancyGrid, UNKNOWN};
pub use mapserver::{
    LoadOptions, MapFile, MapMeta, MapMode, SaveOptions, decode_map_image, load_map, load_map_with,
    parse_map_yaml, save_map,
};
pub use segmentation::{
    ClassCounts, PassageClass, Segmentation, SegmentationConfig, SegmentationConfigError,
    SegmentationLayers,
};
pub use warnings::map_warnings;
