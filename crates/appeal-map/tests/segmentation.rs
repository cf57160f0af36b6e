//! The segmentation of a synthetic office whose doors, corridors and rooms are known, at several
//! rotations, plus edge cases and invariants.

mod common;

use appeal_core::{Pose2, Vec2};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{
    Cell, MainAxes, Occupancy, OccupancyGrid, PassageClass, Segmentation, SegmentationConfig,
    main_axes,
};
use proptest::prelude::*;

fn check_landmarks(angle_deg: f64) {
    let (grid, building) = common::office(angle_deg.to_radians(), 0.05);
    let seg = Segmentation::compute(&grid, &SegmentationConfig::default()).unwrap();
    let mut wrong = Vec::new();
    for (name, b, want) in common::landmarks() {
        let p = building.transform_point(b);
        let got = seg.class_at_world(p);
        if got != Some(want) {
            wrong.push(format!("{name}: want {want}, got {got:?}"));
        }
    }
    assert!(wrong.is_empty(), "at {angle_deg}°: {wrong:#?}");
}

#[test]
fn office_classes_match_a_person_s_labels() {
    check_landmarks(0.0);
}

#[test]
fn rotated_office_has_rotated_axes_and_the_same_classes() {
    for deg in [20.0, -33.0] {
        let (grid, _) = common::office(f64::to_radians(deg), 0.05);
        let axes = main_axes(&grid);
        let err = appeal_map::axes::fold_quarter(axes.angle - f64::to_radians(deg)).to_degrees();
        assert!(err.abs() < 0.5, "{deg}°: axes {axes:?} off by {err}°");
        check_landmarks(deg);
    }
}

#[test]
fn area_shares_are_plausible() {
    let (grid, _) = common::office(0.0, 0.05);
    let seg = Segmentation::compute(&grid, &SegmentationConfig::default()).unwrap();
    let c = seg.counts();
    assert_eq!(c.total(), grid.counts().free);
    // Rooms and the hall dominate, the corridor is a strip, doors and the narrow end are small.
    assert!(c.free_passage > 4 * c.passage, "{c:?}");
    assert!(c.passage > 2 * c.narrow_passage, "{c:?}");
    let narrow_m2 = seg.area_m2(PassageClass::NarrowPassage);
    // The narrow corridor end (3 m × 1 m) plus 8 doors (0.9 m × 0.15 m): a few m².
    assert!((2.0..8.0).contains(&narrow_m2), "{narrow_m2}");
}

#[test]
fn without_region_check_the_patch_before_a_door_sees_through_it() {
    let (grid, building) = common::office(0.0, 0.05);
    let params = SegmentationConfig {
        region_check: false,
        ..Default::default()
    };
    let seg = Segmentation::compute(&grid, &params).unwrap();
    let p = building.transform_point(Vec2::new(14.0, 6.0));
    // (With the check, the landmark test sees a passage here.)
    assert_eq!(seg.class_at_world(p), Some(PassageClass::FreePassage));
}

#[test]
fn pockets_take_the_class_of_the_wider_space_next_to_them() {
    // A 5 m × 4 m room whose top wall (two cells thick) is ragged: 1-cell notches every 4 cells.
    let mut grid = OccupancyGrid::filled(102, 83, 0.05, Pose2::IDENTITY, Occupancy::Occupied);
    for y in 1..81 {
        for x in 1..101 {
            grid.set(Cell::new(x, y), Occupancy::Free);
        }
    }
    for x in (2..100).step_by(4) {
        grid.set(Cell::new(x, 81), Occupancy::Free); // notch into the top wall
    }
    let seg = Segmentation::compute(&grid, &SegmentationConfig::default()).unwrap();
    assert_eq!(seg.class_at(Cell::new(51, 81)), None);
    assert_eq!(
        seg.class_at(Cell::new(50, 40)),
        Some(PassageClass::FreePassage)
    );
    for x in (2..100).step_by(4) {
        assert_eq!(
            seg.class_at(Cell::new(x, 81)),
            Some(PassageClass::FreePassage),
            "{x}"
        );
    }
    let off = SegmentationConfig {
        pocket_width_m: 0.0,
        ..Default::default()
    };
    let seg = Segmentation::compute(&grid, &off).unwrap();
    // By its spans a notch is a 5 cm wide passage through the wall.
    assert_eq!(
        seg.class_at(Cell::new(50, 81)),
        Some(PassageClass::NarrowPassage)
    );
    assert_eq!(seg.class_at(Cell::new(51, 81)), None);
}

#[test]
fn a_corridor_near_the_threshold_is_not_striped() {
    // A corridor 25 cells (1.25 m) wide whose top wall has notches two cells deep every 7 cells:
    // there its spans are 1.35 m (a passage), everywhere else 1.25 m (narrow).
    let mut grid = OccupancyGrid::filled(300, 40, 0.05, Pose2::IDENTITY, Occupancy::Occupied);
    for y in 7..32 {
        for x in 0..300 {
            grid.set(Cell::new(x, y), Occupancy::Free);
        }
    }
    for x in (5..295).step_by(7) {
        grid.set(Cell::new(x, 32), Occupancy::Free);
        grid.set(Cell::new(x, 33), Occupancy::Free);
    }
    let classes_with = |p: SegmentationConfig| -> std::collections::BTreeSet<PassageClass> {
        let seg = Segmentation::compute(&grid, &p).unwrap();
        (20..280)
            .filter_map(|x| seg.class_at(Cell::new(x, 20)))
            .collect()
    };
    let no_region = SegmentationConfig {
        region_check: false,
        ..Default::default()
    };
    assert_eq!(
        classes_with(no_region).len(),
        1,
        "the sigma filter alone smooths it"
    );
    let raw = SegmentationConfig {
        span_smoothing_m: 0.0,
        ..no_region
    };
    assert_eq!(
        classes_with(raw).len(),
        2,
        "without smoothing the bumps show"
    );
}

#[test]
fn fixed_axes_override_the_estimate() {
    let (grid, _) = common::office(0.0, 0.05);
    let params = SegmentationConfig {
        axis_angle_deg: Some(30.0),
        ..Default::default()
    };
    let seg = Segmentation::compute(&grid, &params).unwrap();
    assert!((seg.axes().angle - 30f64.to_radians()).abs() < 1e-12);
}

#[test]
fn map_without_obstacles_is_all_free_passage() {
    let grid = OccupancyGrid::filled(200, 150, 0.05, Pose2::IDENTITY, Occupancy::Free);
    let seg = Segmentation::compute(&grid, &SegmentationConfig::default()).unwrap();
    assert_eq!(seg.axes(), MainAxes::GRID);
    assert_eq!(seg.counts().free_passage, 200 * 150);
}

#[test]
fn tiny_maps() {
    let p = SegmentationConfig::default();
    let empty = OccupancyGrid::filled(0, 0, 0.05, Pose2::IDENTITY, Occupancy::Free);
    assert_eq!(
        Segmentation::compute(&empty, &p).unwrap().counts().total(),
        0
    );
    let one = OccupancyGrid::filled(1, 1, 0.05, Pose2::IDENTITY, Occupancy::Free);
    let s = Segmentation::compute(&one, &p).unwrap();
    // The map border bounds the only cell: 5 cm of free space is a narrow passage.
    assert_eq!(
        s.class_at(Cell::new(0, 0)),
        Some(PassageClass::NarrowPassage)
    );
    let wall = OccupancyGrid::filled(1, 3, 0.05, Pose2::IDENTITY, Occupancy::Occupied);
    let s = Segmentation::compute(&wall, &p).unwrap();
    assert_eq!(s.counts().total(), 0);
    assert_eq!(s.class_at(Cell::new(0, 1)), None);
    let unknown = OccupancyGrid::filled(4, 1, 0.05, Pose2::IDENTITY, Occupancy::Unknown);
    assert_eq!(
        Segmentation::compute(&unknown, &p)
            .unwrap()
            .counts()
            .total(),
        0
    );
}

#[test]
fn path_counters_count_classes_along_cells() {
    let (grid, building) = common::office(0.0, 0.05);
    let seg = Segmentation::compute(&grid, &SegmentationConfig::default()).unwrap();
    // From room 1's centre down through its door into the corridor: 2.9 m in 5 cm steps.
    let cells: Vec<Cell> = (0..=58)
        .filter_map(|k| {
            let b = Vec2::new(6.0, 9.0 - 0.05 * k as f64);
            grid.to_cell(building.transform_point(b))
        })
        .collect();
    let c = seg.count_cells(cells.iter().copied());
    assert_eq!(c.total(), cells.len(), "{c:?}");
    assert!(c.narrow_passage >= 2 && c.narrow_passage <= 5, "{c:?}");
    assert!(c.passage >= 15, "{c:?}");
    assert!(c.free_passage >= 30, "{c:?}");
    // Off-grid cells are skipped.
    assert_eq!(seg.count_cells([Cell::new(usize::MAX / 2, 0)]).total(), 0);
}

#[test]
fn from_layers_equals_compute() {
    let (grid, _) = common::office(0.3, 0.05);
    let p = SegmentationConfig::default();
    let a = Segmentation::compute(&grid, &p).unwrap();
    let layers = Segmentation::layers(&grid, &p).unwrap();
    let b = Segmentation::from_layers(&grid, &layers, &p).unwrap();
    assert_eq!(a, b);
}

#[test]
fn a_speck_does_not_cut_a_room_but_a_pillar_does() {
    // A 6 m × 4 m room at 5 cm with one noise cell in the middle.
    let mut grid = OccupancyGrid::filled(122, 82, 0.05, Pose2::IDENTITY, Occupancy::Occupied);
    for y in 1..81 {
        for x in 1..121 {
            grid.set(Cell::new(x, y), Occupancy::Free);
        }
    }
    grid.set(Cell::new(60, 70), Occupancy::Occupied); // 0.5 m below the top wall
    let seg = Segmentation::compute(&grid, &SegmentationConfig::default()).unwrap();
    assert_eq!(
        seg.class_at(Cell::new(60, 75)),
        Some(PassageClass::FreePassage)
    );
    assert_eq!(seg.class_at(Cell::new(60, 70)), None); // the speck itself has no class
    let strict = SegmentationConfig {
        min_obstacle_m2: 0.0,
        cover_by_discs: false,
        ..Default::default()
    };
    let seg = Segmentation::compute(&grid, &strict).unwrap();
    // Kept, the speck makes the 0.5 m between itself and the wall a narrow passage.
    assert_eq!(
        seg.class_at(Cell::new(60, 75)),
        Some(PassageClass::NarrowPassage)
    );
}

#[test]
fn invalid_params_are_refused() {
    let grid = OccupancyGrid::filled(3, 3, 0.05, Pose2::IDENTITY, Occupancy::Free);
    let p = SegmentationConfig {
        narrow_max_m: 0.0,
        ..Default::default()
    };
    assert!(Segmentation::compute(&grid, &p).is_err());
}

/// A random map of a few wall rectangles and unknown blobs.
fn random_grid(w: usize, h: usize, seed: u64) -> OccupancyGrid {
    let mut s = seed | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let mut g = OccupancyGrid::filled(w, h, 0.1, Pose2::IDENTITY, Occupancy::Free);
    for k in 0..(next() % 8) {
        let (x0, y0) = ((next() % w as u64) as usize, (next() % h as u64) as usize);
        let (dx, dy) = ((next() % 12) as usize + 1, (next() % 12) as usize + 1);
        let o = if k % 3 == 2 {
            Occupancy::Unknown
        } else {
            Occupancy::Occupied
        };
        for y in y0..(y0 + dy).min(h) {
            for x in x0..(x0 + dx).min(w) {
                g.set(Cell::new(x, y), o);
            }
        }
    }
    g
}

/// Brute force of the disc cover: is `c` within `T/2 − margin` of a centre whose free disc
/// (bounded by obstacles and the map border) is wider than `T`?
fn covered_brute(
    grid: &OccupancyGrid,
    d: &DistanceField,
    c: Cell,
    threshold_m: f64,
    margin_m: f64,
) -> bool {
    let (w, h) = (grid.width(), grid.height());
    let t = threshold_m / grid.resolution();
    let r = 0.5 * t - margin_m / grid.resolution();
    (0..h).any(|y| {
        (0..w).any(|x| {
            let p = Cell::new(x, y);
            let border = (x + 1).min(w - x).min(y + 1).min(h - y) as f64;
            let dp = (d.cells(p) as f64).min(border);
            let dx = x as f64 - c.x as f64;
            let dy = y as f64 - c.y as f64;
            2.0 * dp - 1.0 > t && (dx * dx + dy * dy).sqrt() <= r
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn every_free_cell_is_classified_and_classes_are_monotone_in_clearance(
        w in 1usize..40, h in 1usize..40, seed in any::<u64>(), angle in -0.8f64..0.8,
        region_check in any::<bool>(), cover in any::<bool>(),
    ) {
        let grid = random_grid(w, h, seed);
        let params = SegmentationConfig {
            axis_angle_deg: Some(angle.to_degrees()),
            region_check,
            cover_by_discs: cover,
            min_obstacle_m2: 0.0,
            // Thresholds in reach of these small maps (0.1 m cells, at most 4 m wide).
            narrow_max_m: 0.6,
            passage_max_m: 1.5,
            cover_margin_m: 0.1,
            pocket_width_m: 0.0,
            ..Default::default()
        };
        let seg = Segmentation::compute(&grid, &params).unwrap();
        // The spans the classes come from: smoothed, of the same grid (no specks dropped here).
        let cl = Segmentation::layers(&grid, &params).unwrap().clearance;
        let d = DistanceField::from_grid(&grid, Obstacles::OccupiedOrUnknown);
        let mut pairs = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let c = Cell::new(x, y);
                let class = seg.class_at(c);
                prop_assert_eq!(class.is_some(), grid.is_free(c));
                let Some(class) = class else { continue };
                let by_span = params.class_of_width(cl.min_span(c));
                let covered = cover
                    && covered_brute(&grid, &d, c, params.narrow_max_m, params.cover_margin_m);
                // Without the region check the class is exactly the span class, raised out of
                // "narrow" where a wide disc covers the cell.
                let raised = if covered { by_span.max(PassageClass::Passage) } else { by_span };
                if region_check {
                    // The region check only ever lowers; the cover raise comes after it.
                    prop_assert!(class <= raised);
                    if covered {
                        prop_assert!(class >= PassageClass::Passage);
                    }
                } else {
                    prop_assert_eq!(class, raised);
                    if !cover {
                        pairs.push((cl.min_span(c), class));
                    }
                }
            }
        }
        // Monotone: a wider cross-section never gets a tighter class.
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        prop_assert!(pairs.windows(2).all(|p| p[0].1 <= p[1].1));
        prop_assert_eq!(seg.counts().total(), grid.counts().free);
    }
}
