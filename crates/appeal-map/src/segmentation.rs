//! The passage segmentation of the paper's Figure 3: narrow passages, passages, free passages.
//!
//! The execution layer predicts how long an ApproachPoint takes from features of the path, among
//! them NarrowPassageCounter, PassageCounter and FreePassageCounter: how many cells of the path lie
//! in each class (Section 4). A robot slows down in doors and narrow corridors, drives at moderate
//! speed in ordinary corridors and at full speed in rooms and halls, so the classes are about how
//! much room the robot has *across its direction of travel*.
//!
//! # Method
//!
//! 1. **Main axes** of the map ([`crate::axes`]).
//! 2. **What bounds free space.** Occupied and unknown cells, except blobs smaller than
//!    [`SegmentationConfig::min_obstacle_m2`]: a speck of SLAM noise or a chair leg must not cut a
//!    room in two (step 3 measures along whole lines, so one speck would shadow a row and a column
//!    of the room).
//! 3. **Main-axis spans** of every free cell ([`crate::clearance`]): the wall-to-wall free extent
//!    along each axis. The smaller span, `w = min(along, across)`, is the width of the narrowest
//!    main-axis cross-section through the cell. A door cell has the door's width; a corridor cell
//!    the corridor's width; a room cell, even one next to a wall, the room's smaller dimension —
//!    this is what the Euclidean distance to the nearest obstacle gets wrong and the spans right.
//!    Each span is then smoothed along the direction it is not measured in (a corridor's width
//!    along the corridor) by a sigma filter that averages only similar spans
//!    ([`MainAxisClearance::smooth`]): ragged SLAM walls make a corridor's width jitter by a cell
//!    or two, which would paint stripes across a corridor near a threshold, while a door's width
//!    is far from its neighbours' spans and stays as it is.
//! 4. **Thresholds**: `w ≤ narrow_max_m` is a narrow passage, `w ≤ passage_max_m` a passage,
//!    anything wider a free passage.
//! 5. **Region check** (the distance transform lowers). Spans over-rate a few places: the patch of
//!    corridor in front of a door sees through the door (its across span runs into the room), and
//!    a corridor crossing sees along both corridors. The spans are long there, yet the place is
//!    only as open as the corridor. So each 4-connected region of free-passage cells, and then
//!    each region of passage cells, is checked against the largest disc centred in it that
//!    touches neither a blocking cell nor a narrow passage (a second distance transform, to those
//!    cells): the region's class is at most the class of that disc's diameter. A hall holds a big
//!    disc and stays free; the patch in front of a door holds only a corridor-wide disc — the
//!    door's narrow cells keep it from bulging through the door — and takes the corridor's class,
//!    narrow passage included when the corridor itself is narrow.
//! 6. **Cover by discs** (optional, off by default: [`SegmentationConfig::cover_by_discs`]; the
//!    distance transform raises). Furniture and clutter that survive step 2 still cut spans, and
//!    can break an open area or a corridor into stripes of narrow cells.
//!    A cell that lies inside a free disc wider than `narrow_max_m` is not in a narrow passage,
//!    whatever its spans say, so it becomes a passage. With the exact Euclidean distance
//!    transform `d` (step-2 obstacles and the map border), the cells covered by such discs are a
//!    morphological opening of free space: the cells within `T/2` of the centres whose free disc
//!    is wider than `T` — one more distance transform, to that centre set, so still linear. Cells
//!    count as covered only [`SegmentationConfig::cover_margin_m`] inside that union, so that the
//!    discs of a room or corridor cannot reach into a door opening — which holds for doors up to
//!    about 1.1 m in walls one or two cells thick; wider doors in thin walls get covered, which
//!    is why the step is off by default (on the shared maps, steps 2, 3 and 5 leave few stripes).
//! 7. **Pockets.** Free cells that no free disc [`SegmentationConfig::pocket_width_m`] wide covers
//!    are not places a robot can be: on SLAM maps they are the ragged edges of walls and the
//!    laser rays fanning into unknown space. Classified by their spans they would outline every
//!    room in narrow passage; instead they take the class of the nearest wider free space.
//!
//! So a cell's class is a monotone step function of its effective width: the smaller (smoothed)
//! span, capped for passage and free-passage regions by their widest disc, raised to "not narrow"
//! inside wide discs — except in pockets, which inherit their neighbours' class. Occupied and
//! unknown cells have no class. Every step is linear in the number of cells.
//!
//! # Limits
//!
//! Spans are measured along the two main axes only, so a corridor running diagonally to them
//! (at 45°) reads √2 times its width. Most buildings have one pair of main axes; where a wing is
//! rotated against the rest, segment it with [`SegmentationConfig::axis_angle_deg`] set to its
//! own axes.

mod params;
mod steps;

pub use params::{
    ClassCounts, PassageClass, SegmentationConfig, SegmentationConfigError, WIDTH_EPSILON_M,
};
pub use steps::disc_cover;

use crate::axes::main_axes_with;
use crate::distance::DistanceField;
use crate::{Cell, GridGeometry, MainAxes, MainAxisClearance, OccupancyGrid};
use appeal_core::Vec2;

/// The layers a segmentation is computed from, for callers who want to keep or draw them.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentationLayers {
    /// Cells that bound free space (step 2), row-major.
    pub blocking: Vec<bool>,
    /// Main-axis spans of the non-blocking cells (step 3).
    pub clearance: MainAxisClearance,
    /// Distance to the nearest blocking cell (steps 6 and 7).
    pub distance: DistanceField,
}

/// The class of every cell of a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Segmentation {
    geometry: GridGeometry,
    axes: MainAxes,
    params: SegmentationConfig,
    /// [`PassageClass::code`] per cell, 0 for cells without a class; row-major.
    codes: Vec<u8>,
    counts: ClassCounts,
}

const NO_CLASS: u8 = 0;

impl Segmentation {
    /// Segments a grid. The intermediate layers are dropped as soon as they are used (the spans
    /// before the distance transforms), which keeps the peak memory near 15 bytes per cell; use
    /// [`Segmentation::layers`] and [`Segmentation::from_layers`] to keep them.
    pub fn compute(
        grid: &OccupancyGrid,
        params: &SegmentationConfig,
    ) -> Result<Segmentation, SegmentationConfigError> {
        params.validate()?;
        let geometry = *grid.geometry();
        let blocking = steps::blocking_mask(grid, Self::min_obstacle_cells(&geometry, params));
        let axes = Self::axes_for(grid, params);
        let mut codes = {
            let clearance = Self::spans(geometry, axes, &blocking, params);
            Self::span_codes(grid, &clearance, params)
        };
        let distance = DistanceField::new(geometry, |i| blocking[i]);
        Self::refine(&geometry, &blocking, &distance, params, &mut codes);
        Ok(Self::finish(geometry, axes, *params, codes))
    }

    /// The layers of steps 1–3 and the distance transform.
    pub fn layers(
        grid: &OccupancyGrid,
        params: &SegmentationConfig,
    ) -> Result<SegmentationLayers, SegmentationConfigError> {
        params.validate()?;
        let geometry = *grid.geometry();
        let blocking = steps::blocking_mask(grid, Self::min_obstacle_cells(&geometry, params));
        let axes = Self::axes_for(grid, params);
        let clearance = Self::spans(geometry, axes, &blocking, params);
        let distance = DistanceField::new(geometry, |i| blocking[i]);
        Ok(SegmentationLayers {
            blocking,
            clearance,
            distance,
        })
    }

    /// Segments a grid from its layers ([`Segmentation::layers`]; the same `params`).
    ///
    /// # Panics
    /// When the layers belong to a grid of another geometry (a programming error).
    pub fn from_layers(
        grid: &OccupancyGrid,
        layers: &SegmentationLayers,
        params: &SegmentationConfig,
    ) -> Result<Segmentation, SegmentationConfigError> {
        params.validate()?;
        let geometry = *grid.geometry();
        assert!(
            layers.distance.geometry() == &geometry
                && layers.clearance.geometry() == &geometry
                && layers.blocking.len() == geometry.len(),
            "layers of another grid"
        );
        let mut codes = Self::span_codes(grid, &layers.clearance, params);
        Self::refine(
            &geometry,
            &layers.blocking,
            &layers.distance,
            params,
            &mut codes,
        );
        Ok(Self::finish(
            geometry,
            layers.clearance.axes(),
            *params,
            codes,
        ))
    }

    /// The main axes `params` asks for: the fixed angle, or the estimate.
    pub fn axes_for(grid: &OccupancyGrid, params: &SegmentationConfig) -> MainAxes {
        match params.axis_angle_deg {
            Some(deg) => MainAxes::at(deg.to_radians()),
            None => main_axes_with(grid, &params.axes),
        }
    }

    /// Step 3: the spans of the non-blocking cells, smoothed.
    fn spans(
        geometry: GridGeometry,
        axes: MainAxes,
        blocking: &[bool],
        params: &SegmentationConfig,
    ) -> MainAxisClearance {
        let mut clearance = MainAxisClearance::new(geometry, axes, |i| !blocking[i]);
        if params.span_smoothing_m > 0.0 {
            clearance.smooth(params.span_smoothing_m, params.span_smoothing_tolerance);
        }
        clearance
    }

    fn min_obstacle_cells(geo: &GridGeometry, params: &SegmentationConfig) -> usize {
        let cells = params.min_obstacle_m2 / (geo.resolution * geo.resolution);
        cells.ceil().min(usize::MAX as f64) as usize
    }

    /// Step 4: the class of every free cell from its smaller span.
    fn span_codes(
        grid: &OccupancyGrid,
        clearance: &MainAxisClearance,
        params: &SegmentationConfig,
    ) -> Vec<u8> {
        grid.data()
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                if v == crate::FREE {
                    params.class_of_width(clearance.min_span_at(i)).code()
                } else {
                    NO_CLASS
                }
            })
            .collect()
    }

    /// Steps 5, 6 and 7.
    fn refine(
        geo: &GridGeometry,
        blocking: &[bool],
        distance: &DistanceField,
        params: &SegmentationConfig,
        codes: &mut [u8],
    ) {
        if params.region_check {
            steps::cap_regions_by_disc(geo, blocking, params, codes);
        }
        if params.cover_by_discs {
            steps::raise_by_disc_cover(geo, distance.as_slice(), params, codes);
        }
        if params.pocket_width_m > 0.0 {
            steps::fill_pockets(geo, distance.as_slice(), params, codes);
        }
    }

    fn finish(
        geometry: GridGeometry,
        axes: MainAxes,
        params: SegmentationConfig,
        codes: Vec<u8>,
    ) -> Segmentation {
        let mut counts = ClassCounts::default();
        for &c in &codes {
            if let Some(class) = PassageClass::from_code(c) {
                counts.add(class);
            }
        }
        Segmentation {
            geometry,
            axes,
            params,
            codes,
            counts,
        }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    pub fn axes(&self) -> MainAxes {
        self.axes
    }

    pub fn params(&self) -> &SegmentationConfig {
        &self.params
    }

    /// The class of a cell; `None` for occupied and unknown cells.
    ///
    /// # Panics
    /// When `c` is off the grid.
    #[inline]
    pub fn class_at(&self, c: Cell) -> Option<PassageClass> {
        PassageClass::from_code(self.codes[self.geometry.index(c)])
    }

    /// The class at a world point; `None` off the map and on occupied or unknown cells.
    pub fn class_at_world(&self, p: Vec2) -> Option<PassageClass> {
        self.geometry.to_cell(p).and_then(|c| self.class_at(c))
    }

    /// Cells per class over the whole map.
    pub fn counts(&self) -> ClassCounts {
        self.counts
    }

    /// Area of a class, square metres.
    pub fn area_m2(&self, class: PassageClass) -> f64 {
        self.counts.get(class) as f64 * self.geometry.resolution * self.geometry.resolution
    }

    /// Cells per class among `cells` (cells off the grid and without class are skipped): the
    /// NarrowPassageCounter, PassageCounter and FreePassageCounter of a path.
    pub fn count_cells(&self, cells: impl IntoIterator<Item = Cell>) -> ClassCounts {
        let mut counts = ClassCounts::default();
        for c in cells {
            if c.x < self.geometry.width
                && c.y < self.geometry.height
                && let Some(class) = self.class_at(c)
            {
                counts.add(class);
            }
        }
        counts
    }

    /// [`PassageClass::code`] per cell (0: no class), row-major, row 0 at the bottom.
    pub fn codes(&self) -> &[u8] {
        &self.codes
    }
}
