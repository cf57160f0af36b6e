//! The segmentation of real maps from `../shared/data/maps` (skipped, with a note, when absent):
//! main axes of a rotated SLAM map, doors and corridors where a person sees them.

use appeal_map::{Cell, PassageClass, Segmentation, SegmentationConfig, load_map};

/// Loads a shared map and segments it with the defaults; `None` when the data is absent.
fn segment(rel: &str) -> Option<(appeal_map::OccupancyGrid, Segmentation)> {
    let yaml = appeal_testkit::shared_data(rel)?;
    let grid = load_map(&yaml).expect("the shared map loads").grid;
    let seg = Segmentation::compute(&grid, &SegmentationConfig::default()).unwrap();
    assert_eq!(
        seg.counts().total(),
        grid.counts().free,
        "{rel}: every free cell has a class"
    );
    Some((grid, seg))
}

/// The class at an image pixel (column, row from the top) of a map drawn at one pixel per cell.
fn at_pixel(
    grid: &appeal_map::OccupancyGrid,
    seg: &Segmentation,
    px: usize,
    py: usize,
) -> Option<PassageClass> {
    seg.class_at(Cell::new(px, grid.height() - 1 - py))
}

#[test]
fn levine_lobby_is_rotated_by_22_degrees() {
    let Some((_, seg)) = segment("maps/upenn_levine_lobby/levinelobby.yaml") else {
        return;
    };
    let deg = seg.axes().angle.to_degrees();
    assert!((deg - 22.4).abs() < 1.0, "main axis at {deg}°");
    assert!(seg.axes().strength > 0.2);
    // Mostly an open lobby.
    let c = seg.counts();
    assert!(c.free_passage > 5 * c.narrow_passage, "{c:?}");
}

#[test]
fn stata_basement_axes_follow_its_slightly_tilted_walls_and_origin_yaw() {
    let Some((grid, seg)) = segment("maps/mit_stata_basement/stata_basement.yaml") else {
        return;
    };
    let grid_deg = seg.axes().angle.to_degrees();
    assert!(
        grid_deg.abs() < 1.0 && grid_deg.abs() > 0.1,
        "tilt {grid_deg}°"
    );
    let [w0, _] = seg.axes().world_angles(grid.geometry());
    // The origin's yaw is 3.14 rad: the first axis points (almost) along −x in the world.
    assert!(
        (w0.abs().to_degrees() - 180.0).abs() < 1.5,
        "{}",
        w0.to_degrees()
    );
}

#[test]
fn yujin_office_corridor_is_narrow_and_the_big_room_is_free() {
    let Some((grid, seg)) = segment("maps/yujin_rnd_office/yujin_rnd_hokuyo.yaml") else {
        return;
    };
    // The long corridor is about 1.2 m wide (its across span, on the image at 1 px per cell).
    for px in [450, 600, 650] {
        assert_eq!(
            at_pixel(&grid, &seg, px, 248),
            Some(PassageClass::NarrowPassage),
            "x {px}"
        );
    }
    // The upper corridor, about 1.8 m wide, is a passage; the lab on the left is a room.
    assert_eq!(at_pixel(&grid, &seg, 460, 80), Some(PassageClass::Passage));
    assert_eq!(
        at_pixel(&grid, &seg, 120, 300),
        Some(PassageClass::FreePassage)
    );
}

#[test]
fn autolab_doors_are_narrow_and_rooms_free() {
    let Some((grid, seg)) = segment("maps/stage_autolab/autolab.yaml") else {
        return;
    };
    // Door gaps about 1.2 m wide in the line drawing's walls.
    for (px, py) in [(170, 124), (235, 124), (404, 170), (440, 524)] {
        assert_eq!(
            at_pixel(&grid, &seg, px, py),
            Some(PassageClass::NarrowPassage),
            "door at ({px}, {py})"
        );
    }
    for (px, py) in [(300, 300), (700, 600)] {
        assert_eq!(
            at_pixel(&grid, &seg, px, py),
            Some(PassageClass::FreePassage)
        );
    }
    let c = seg.counts();
    assert!(c.narrow_passage * 20 < c.total(), "{c:?}");
}

#[test]
fn hospital_rooms_dominate_and_the_corridor_is_a_passage() {
    let Some((grid, seg)) = segment("maps/hospital_section_stdr/hospital_section.yaml") else {
        return;
    };
    let c = seg.counts();
    assert!(
        c.free_passage > 2 * c.passage && c.passage > 2 * c.narrow_passage,
        "{c:?}"
    );
    // The central corridor, 2.5 m wide: a passage, also where doors open onto it (x 900,
    // 1000: the spans there run 7 m into the rooms, the region check brings them back).
    for px in [540, 900, 1000] {
        assert_eq!(
            at_pixel(&grid, &seg, px, 145),
            Some(PassageClass::Passage),
            "x {px}"
        );
    }
}
