//! Pictures of maps and of what happens on them, as PNG.
//!
//! appeal shows its work in pictures: the passage segmentation of the paper's Figure 3, robot
//! trajectories coloured by ApproachPoint expansion, target points, projected alternatives, goal
//! points, and the bar charts of the experiment report (Figure 5, right). This crate keeps those
//! pictures consistent:
//!
//! - [`layers`]: a map layer as an image, one pixel per cell (occupancy, clearance, segmentation);
//! - [`MapPicture`]: a scaled layer plus the world→pixel transform, with polylines, discs,
//!   circles, arrows, poses, text labels and legends placed in world coordinates;
//! - [`charts`]: bar charts with error bars;
//! - [`font`]: the font shipped inside the crate, so text renders on machines without fonts.
//!
//! Drawing goes through plotters' bitmap backend straight into an `image` buffer; saving uses
//! `image`'s PNG encoder. Errors are [`VizError`]s that name the output path.

pub mod charts;
pub mod colour;
mod error;
pub mod font;
pub mod layers;
mod picture;

pub use charts::{Bar, CurvePoint, bar_chart_with_errors, learning_curve_chart, reliability_chart};
pub use colour::{Colour, palette, viridis};
pub use error::VizError;
pub use layers::{ClearanceStyle, clearance_layer, occupancy_layer, segmentation_layer};
pub use picture::{
    Corner, LegendEntry, LegendMark, MapPicture, Scale, Stroke, TextStyle, png_bytes, save_png,
    segmentation_legend,
};
