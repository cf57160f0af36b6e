//! The vocabulary of the segmentation: classes, thresholds, counts.

use crate::axes::AxesConfig;
use serde::{Deserialize, Serialize};

/// The three classes of Figure 3, ordered from the tightest to the most open.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PassageClass {
    /// Doors and narrow corridors (Figure 3a).
    NarrowPassage,
    /// Ordinary corridors (Figure 3b).
    Passage,
    /// Rooms and halls (Figure 3c).
    FreePassage,
}

impl PassageClass {
    pub const ALL: [PassageClass; 3] = [
        PassageClass::NarrowPassage,
        PassageClass::Passage,
        PassageClass::FreePassage,
    ];

    /// The name used in the paper.
    pub fn name(self) -> &'static str {
        match self {
            PassageClass::NarrowPassage => "narrow passage",
            PassageClass::Passage => "passage",
            PassageClass::FreePassage => "free passage",
        }
    }

    /// The code stored per cell in [`Segmentation::codes`](super::Segmentation::codes): 1, 2, 3 (0 is "no class").
    pub fn code(self) -> u8 {
        self as u8 + 1
    }

    pub fn from_code(code: u8) -> Option<PassageClass> {
        match code {
            1 => Some(PassageClass::NarrowPassage),
            2 => Some(PassageClass::Passage),
            3 => Some(PassageClass::FreePassage),
            _ => None,
        }
    }
}

impl std::fmt::Display for PassageClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Thresholds and options of the segmentation. Validate with [`SegmentationConfig::validate`]
/// (every constructor of [`Segmentation`](super::Segmentation) does).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SegmentationConfig {
    /// Cells whose effective width is at most this are narrow passages, metres. Default 1.3:
    /// doors (0.8–1.2 m) and corridors a robot cannot comfortably pass a person in.
    pub narrow_max_m: f64,
    /// Cells whose effective width is at most this (and above `narrow_max_m`) are passages,
    /// metres. Default 2.8: ordinary office and hospital corridors.
    pub passage_max_m: f64,
    /// Blobs of occupied and unknown cells (8-connected) smaller than this many square metres
    /// do not bound free space (step 2 of the module docs): SLAM speckle, chair legs. They still
    /// have no class. Default 0.05 (20 cells at 5 cm); 0 keeps every blob.
    pub min_obstacle_m2: f64,
    /// Half-length of the sigma filter that smooths each span along the direction it is not
    /// measured in (step 3 of the module docs), metres. Default 0.4; 0 turns smoothing off.
    pub span_smoothing_m: f64,
    /// The sigma filter averages only spans within this fraction of the cell's own. Default 0.15.
    pub span_smoothing_tolerance: f64,
    /// Raise narrow cells covered by free discs wider than `narrow_max_m` to passages (step 6 of
    /// the module docs). Default false: on maps with thin walls the discs reach through doors
    /// wider than about 1.1 m (see `cover_margin_m`), and steps 2, 3 and 5 already remove most
    /// of the clutter stripes it is for. Turn it on for cluttered maps with thick walls.
    pub cover_by_discs: bool,
    /// Step 6 counts a cell as covered only when it lies this far inside the union of the discs,
    /// metres, so that a disc cannot reach into a door from the room or the corridor. Default 0.25
    /// (a disc 1.3 m wide reaches 0.18 m deep into a 0.9 m door, 0.3 m into a 1.1 m one).
    pub cover_margin_m: f64,
    /// Check every free-passage and passage region against the largest disc it holds (step 5 of
    /// the module docs). Default true.
    pub region_check: bool,
    /// Free space narrower than this many metres (no free disc this wide covers it) takes the
    /// class of the nearest wider free space (step 7 of the module docs): a robot cannot be there,
    /// and on a SLAM map it is the ragged edge of walls and laser rays into unknown space, not a
    /// narrow passage. Default 0.3; 0 turns the step off.
    pub pocket_width_m: f64,
    /// Use these main axes (first axis angle in the grid frame, degrees) instead of estimating
    /// them. Default none.
    pub axis_angle_deg: Option<f64>,
    /// How the main axes are estimated.
    pub axes: AxesConfig,
}

impl Default for SegmentationConfig {
    fn default() -> Self {
        SegmentationConfig {
            narrow_max_m: 1.3,
            passage_max_m: 2.8,
            min_obstacle_m2: 0.05,
            span_smoothing_m: 0.4,
            span_smoothing_tolerance: 0.15,
            cover_by_discs: false,
            cover_margin_m: 0.25,
            region_check: true,
            pocket_width_m: 0.3,
            axis_angle_deg: None,
            axes: AxesConfig::default(),
        }
    }
}

/// A segmentation parameter that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SegmentationConfigError {
    #[error(
        "segmentation parameter `{field}` is {value}: it must be a finite number above 0 (metres)"
    )]
    NotPositive { field: &'static str, value: f64 },
    #[error(
        "segmentation parameter `narrow_max_m` ({narrow}) must be below `passage_max_m` ({passage}): \
         a narrow passage is narrower than a passage"
    )]
    Unordered { narrow: f64, passage: f64 },
    #[error("segmentation parameter `{field}` is {value}: {reason}")]
    Invalid {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
}

impl SegmentationConfig {
    pub fn validate(&self) -> Result<(), SegmentationConfigError> {
        for (field, value) in [
            ("narrow_max_m", self.narrow_max_m),
            ("passage_max_m", self.passage_max_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SegmentationConfigError::NotPositive { field, value });
            }
        }
        for (field, value) in [
            ("cover_margin_m", self.cover_margin_m),
            ("min_obstacle_m2", self.min_obstacle_m2),
            ("pocket_width_m", self.pocket_width_m),
            ("span_smoothing_m", self.span_smoothing_m),
            ("span_smoothing_tolerance", self.span_smoothing_tolerance),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SegmentationConfigError::Invalid {
                    field,
                    value,
                    reason: "it must be a finite number, 0 or more",
                });
            }
        }
        if self.narrow_max_m >= self.passage_max_m {
            return Err(SegmentationConfigError::Unordered {
                narrow: self.narrow_max_m,
                passage: self.passage_max_m,
            });
        }
        if let Some(a) = self.axis_angle_deg
            && !a.is_finite()
        {
            return Err(SegmentationConfigError::Invalid {
                field: "axis_angle_deg",
                value: a,
                reason: "it must be a finite angle in degrees",
            });
        }
        let ax = &self.axes;
        for (field, value, ok) in [
            (
                "axes.blur_sigma_cells",
                ax.blur_sigma_cells,
                (0.3..=20.0).contains(&ax.blur_sigma_cells),
            ),
            ("axes.bins", ax.bins as f64, (8..=36_000).contains(&ax.bins)),
            (
                "axes.smoothing_deg",
                ax.smoothing_deg,
                (0.0..=20.0).contains(&ax.smoothing_deg),
            ),
            (
                "axes.refine_window_deg",
                ax.refine_window_deg,
                ax.refine_window_deg > 0.0 && ax.refine_window_deg <= 45.0,
            ),
            (
                "axes.refine_step_deg",
                ax.refine_step_deg,
                (0.0..=1.0).contains(&ax.refine_step_deg),
            ),
            (
                "axes.max_samples",
                ax.max_samples as f64,
                ax.max_samples >= 100,
            ),
        ] {
            if !ok {
                return Err(SegmentationConfigError::Invalid {
                    field,
                    value,
                    reason: "out of range (blur 0.3–20 cells, bins 8–36000, smoothing 0–20°, \
                             window 0–45°, step 0–1°, at least 100 samples)",
                });
            }
        }
        Ok(())
    }

    /// The class of an effective width in metres (a monotone step function). Widths within
    /// [`WIDTH_EPSILON_M`] above a threshold count as at it: spans are stored as `f32`, and a
    /// corridor of exactly 26 cells at 5 cm must not come out 1.3000001 m wide.
    pub fn class_of_width(&self, width_m: f64) -> PassageClass {
        if width_m <= self.narrow_max_m + WIDTH_EPSILON_M {
            PassageClass::NarrowPassage
        } else if width_m <= self.passage_max_m + WIDTH_EPSILON_M {
            PassageClass::Passage
        } else {
            PassageClass::FreePassage
        }
    }
}

/// See [`SegmentationConfig::class_of_width`]: 0.1 mm.
pub const WIDTH_EPSILON_M: f64 = 1e-4;

/// Cell counts per passage class.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassCounts {
    pub narrow_passage: usize,
    pub passage: usize,
    pub free_passage: usize,
}

impl ClassCounts {
    pub fn get(&self, class: PassageClass) -> usize {
        match class {
            PassageClass::NarrowPassage => self.narrow_passage,
            PassageClass::Passage => self.passage,
            PassageClass::FreePassage => self.free_passage,
        }
    }

    pub fn add(&mut self, class: PassageClass) {
        match class {
            PassageClass::NarrowPassage => self.narrow_passage += 1,
            PassageClass::Passage => self.passage += 1,
            PassageClass::FreePassage => self.free_passage += 1,
        }
    }

    pub fn total(&self) -> usize {
        self.narrow_passage + self.passage + self.free_passage
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_ordered() {
        let p = SegmentationConfig::default();
        p.validate().unwrap();
        assert_eq!(p.class_of_width(0.9), PassageClass::NarrowPassage);
        assert_eq!(p.class_of_width(1.3), PassageClass::NarrowPassage);
        assert_eq!(p.class_of_width(2.0), PassageClass::Passage);
        assert_eq!(p.class_of_width(6.0), PassageClass::FreePassage);
        assert_eq!(p.class_of_width(f64::INFINITY), PassageClass::FreePassage);
    }

    #[test]
    fn bad_params_name_the_field() {
        let p = SegmentationConfig {
            narrow_max_m: f64::NAN,
            ..Default::default()
        };
        let e = p.validate().unwrap_err();
        assert!(e.to_string().contains("narrow_max_m"), "{e}");
        let p = SegmentationConfig {
            narrow_max_m: 3.0,
            passage_max_m: 2.0,
            ..Default::default()
        };
        assert!(matches!(
            p.validate(),
            Err(SegmentationConfigError::Unordered { .. })
        ));
        let p = SegmentationConfig {
            passage_max_m: -1.0,
            ..Default::default()
        };
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("passage_max_m")
        );
        let mut p = SegmentationConfig::default();
        p.axes.bins = 0;
        assert!(p.validate().unwrap_err().to_string().contains("axes.bins"));
        let p = SegmentationConfig {
            axis_angle_deg: Some(f64::INFINITY),
            ..Default::default()
        };
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("axis_angle_deg")
        );
    }

    #[test]
    fn params_parse_from_yaml_with_defaults_and_reject_unknown_fields() {
        let p: SegmentationConfig = serde_norway::from_str("narrow_max_m: 1.0\n").unwrap();
        assert_eq!(p.narrow_max_m, 1.0);
        assert_eq!(p.passage_max_m, 2.8);
        assert!(serde_norway::from_str::<SegmentationConfig>("narow_max_m: 1.0\n").is_err());
    }

    #[test]
    fn codes_round_trip() {
        for c in PassageClass::ALL {
            assert_eq!(PassageClass::from_code(c.code()), Some(c));
        }
        assert_eq!(PassageClass::from_code(0), None);
    }
}
