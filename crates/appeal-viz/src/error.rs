//! What can go wrong when drawing or saving a picture.

use std::path::PathBuf;

/// Errors of appeal-viz. Saving names the output path; drawing errors name what was drawn.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    #[error("cannot write picture {}: {source}", path.display())]
    Save {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    #[error("cannot draw {what}: {message}")]
    Draw { what: &'static str, message: String },
    #[error("the map has no cells ({width} × {height}): there is nothing to draw")]
    EmptyMap { width: usize, height: usize },
    #[error(
        "a layer of {got_width} × {got_height} pixels does not match the grid's {width} × {height} cells"
    )]
    LayerSize {
        got_width: u32,
        got_height: u32,
        width: usize,
        height: usize,
    },
    #[error(
        "the picture would be {width} × {height} pixels, more than the limit of {limit} pixels a side"
    )]
    TooLarge { width: u64, height: u64, limit: u32 },
    #[error("chart {chart:?}: {reason}")]
    BadChart { chart: String, reason: String },
}

impl VizError {
    /// Writing a picture's bytes to `path` failed.
    pub fn write(path: &std::path::Path, e: std::io::Error) -> VizError {
        VizError::Save {
            path: path.to_owned(),
            source: image::ImageError::IoError(e),
        }
    }

    pub(crate) fn draw(what: &'static str, e: impl std::fmt::Display) -> VizError {
        VizError::Draw {
            what,
            message: e.to_string(),
        }
    }
}
