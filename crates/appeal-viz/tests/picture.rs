//! MapPicture: scaling, the world→pixel transform, marks, text and saving.

use appeal_core::{Pose2, Vec2};
use appeal_map::{Cell, Occupancy, OccupancyGrid, Segmentation, SegmentationConfig};
use appeal_viz::{
    Bar, Colour, Corner, LegendEntry, MapPicture, Scale, Stroke, VizError, bar_chart_with_errors,
    occupancy_layer, reliability_chart,
};

fn room(w: usize, h: usize, origin: Pose2) -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(w, h, 0.05, origin, Occupancy::Free);
    for x in 0..w {
        g.set(Cell::new(x, 0), Occupancy::Occupied);
        g.set(Cell::new(x, h - 1), Occupancy::Occupied);
    }
    for y in 0..h {
        g.set(Cell::new(0, y), Occupancy::Occupied);
        g.set(Cell::new(w - 1, y), Occupancy::Occupied);
    }
    g
}

fn changed(a: &MapPicture, b: &MapPicture, x0: u32, y0: u32, x1: u32, y1: u32) -> usize {
    let mut n = 0;
    for y in y0..y1.min(a.height()) {
        for x in x0..x1.min(a.width()) {
            if a.image().get_pixel(x, y) != b.image().get_pixel(x, y) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn small_maps_are_enlarged_by_an_integer_factor_and_large_ones_shrunk() {
    let g = room(100, 50, Pose2::IDENTITY);
    let p = MapPicture::occupancy(&g).unwrap();
    assert_eq!((p.width(), p.height()), (800, 400));
    let big = OccupancyGrid::filled(5000, 100, 0.05, Pose2::IDENTITY, Occupancy::Free);
    let p = MapPicture::new(&occupancy_layer(&big), big.geometry(), &Scale::default()).unwrap();
    assert_eq!((p.width(), p.height()), (4000, 80));
    let mid = OccupancyGrid::filled(1200, 900, 0.05, Pose2::IDENTITY, Occupancy::Free);
    let p = MapPicture::new(&occupancy_layer(&mid), mid.geometry(), &Scale::default()).unwrap();
    assert_eq!((p.width(), p.height()), (1200, 900));
}

#[test]
fn world_points_land_on_their_cells_with_a_rotated_origin() {
    let origin = Pose2::new(25.9, 48.5, 3.0);
    let g = room(40, 30, origin);
    let p = MapPicture::occupancy(&g).unwrap();
    let f = p.width() as f64 / 40.0;
    for c in [Cell::new(3, 4), Cell::new(39, 0), Cell::new(0, 29)] {
        let (px, py) = p.to_pixel(g.to_world(c));
        // Cell (x, y) covers pixels x·f..(x+1)·f and rows (H−1−y)·f..(H−y)·f.
        assert!((px - (c.x as f64 + 0.5) * f).abs() < 1e-6);
        assert!((py - ((29 - c.y) as f64 + 0.5) * f).abs() < 1e-6);
        let back = p.to_world(px, py);
        assert!(back.distance(g.to_world(c)) < 1e-9);
    }
}

#[test]
fn labels_really_render() {
    let g = room(100, 60, Pose2::IDENTITY);
    let blank = MapPicture::occupancy(&g).unwrap();
    let mut p = blank.clone();
    let style = p.text_style(Colour::BLACK);
    p.label(Vec2::new(1.0, 2.0), "ApproachPoint", &style, (0, 0))
        .unwrap();
    let (x, y) = p.to_pixel(Vec2::new(1.0, 2.0));
    let (x, y) = (x as u32, y as u32);
    let n = changed(&blank, &p, x, y, x + 200, y + 40);
    assert!(n > 100, "only {n} pixels changed where the text is");
    // Nothing changes far away from the label.
    assert_eq!(
        changed(&blank, &p, 0, 0, p.width(), y.saturating_sub(10)),
        0
    );
    // A different text gives a different picture: glyphs, not boxes.
    let mut q = blank.clone();
    q.label(Vec2::new(1.0, 2.0), "MDPgoto", &style, (0, 0))
        .unwrap();
    assert!(changed(&p, &q, x, y, x + 200, y + 40) > 50);
}

#[test]
fn marks_draw_where_they_are_placed() {
    let g = room(100, 60, Pose2::new(-2.0, 1.0, 0.0));
    let blank = MapPicture::occupancy(&g).unwrap();
    let mut p = blank.clone();
    let centre = Vec2::new(0.5, 2.5);
    p.disc(centre, 0.2, Colour::RED).unwrap();
    let (cx, cy) = p.to_pixel(centre);
    assert_eq!(
        *p.image().get_pixel(cx as u32, cy as u32),
        Colour::RED.rgb()
    );
    let a = Vec2::new(-1.5, 1.5);
    let b = Vec2::new(1.5, 3.5);
    p.polyline(&[a, b], Stroke::new(Colour::BLUE, 3)).unwrap();
    let mid = p.to_pixel(a.lerp(b, 0.25));
    assert_eq!(
        *p.image().get_pixel(mid.0 as u32, mid.1 as u32),
        Colour::BLUE.rgb()
    );
    let before = p.clone();
    p.pose(Pose2::new(-1.0, 2.0, 0.5), 0.6, Colour::GREEN)
        .unwrap();
    p.arrow(
        Vec2::new(-1.5, 3.0),
        Vec2::new(-0.5, 3.0),
        Stroke::new(Colour::PURPLE, 2),
    )
    .unwrap();
    p.circle(Vec2::new(1.0, 1.8), 0.3, Stroke::new(Colour::ORANGE, 2))
        .unwrap();
    assert!(changed(&before, &p, 0, 0, p.width(), p.height()) > 200);
    let before = p.clone();
    p.legend(
        &[
            LegendEntry::line("trajectory", Colour::BLUE),
            LegendEntry::dot("goal", Colour::RED),
            LegendEntry::patch("narrow passage", Colour::RED),
        ],
        Corner::BottomLeft,
    )
    .unwrap();
    // The legend sits in the lower-left quarter.
    let (w, h) = (p.width(), p.height());
    assert!(changed(&before, &p, 0, h / 2, w / 2, h) > 500);
    assert_eq!(changed(&before, &p, w / 2, 0, w, h / 2), 0);
}

#[test]
fn segmentation_picture_has_the_three_classes_and_saves() {
    // Two rooms joined by a door: free, narrow and (with a corridor) passage colours appear.
    let mut g = room(160, 100, Pose2::IDENTITY);
    for y in 0..100 {
        if !(45..63).contains(&y) {
            g.set(Cell::new(80, y), Occupancy::Occupied);
        }
    }
    let seg = Segmentation::compute(&g, &SegmentationConfig::default()).unwrap();
    let p = MapPicture::segmentation(&g, &seg).unwrap();
    let has = |c: Colour| p.image().pixels().any(|px| *px == c.rgb());
    assert!(has(appeal_viz::palette::FREE_PASSAGE));
    assert!(has(appeal_viz::palette::NARROW_PASSAGE));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seg.png");
    p.save_png(&out).unwrap();
    let back = image::open(&out).unwrap().to_rgb8();
    assert_eq!(back.dimensions(), (p.width(), p.height()));
}

#[test]
fn save_errors_name_the_path() {
    let g = room(10, 10, Pose2::IDENTITY);
    let p = MapPicture::occupancy(&g).unwrap();
    let bad = std::path::Path::new("/nonexistent-dir/x/seg.png");
    let e = p.save_png(bad).unwrap_err();
    assert!(matches!(e, VizError::Save { .. }));
    assert!(e.to_string().contains("/nonexistent-dir/x/seg.png"), "{e}");
}

#[test]
fn empty_map_and_mismatched_layer_are_errors() {
    let g = OccupancyGrid::filled(0, 5, 0.05, Pose2::IDENTITY, Occupancy::Free);
    assert!(matches!(
        MapPicture::occupancy(&g),
        Err(VizError::EmptyMap { .. })
    ));
    let g = room(10, 10, Pose2::IDENTITY);
    let layer = image::RgbImage::new(5, 5);
    assert!(matches!(
        MapPicture::new(&layer, g.geometry(), &Scale::default()),
        Err(VizError::LayerSize { .. })
    ));
}

#[test]
fn reliability_chart_draws_series_and_refuses_bad_coverage() {
    let s = vec![
        (
            "per ApproachPoint".to_string(),
            vec![(0.5, 0.52), (0.8, 0.79), (0.95, 0.94)],
        ),
        ("per task".to_string(), vec![(0.5, 0.4), (0.8, 0.7)]),
    ];
    let img = reliability_chart("calibration", &s, (700, 600)).unwrap();
    assert_eq!(img.dimensions(), (700, 600));
    for c in &appeal_viz::palette::SERIES[..2] {
        let c = c.rgb();
        assert!(img.pixels().filter(|p| **p == c).count() > 100);
    }
    assert!(reliability_chart("x", &[("a".into(), vec![])], (700, 600)).is_err());
    let e = reliability_chart("x", &[("a".into(), vec![(0.8, 1.2)])], (700, 600)).unwrap_err();
    assert!(e.to_string().contains("outside [0, 1]"), "{e}");
}

#[test]
fn bar_chart_draws_bars_labels_and_error_bars() {
    let bars = [
        Bar::new("DEFAULT", 320.0, 14.0),
        Bar::new("CODED", 271.0, 9.0),
        Bar::new("PROJ(1)", 313.0, 12.0),
        Bar::new("PROJ", 279.0, 10.0),
    ];
    let img = bar_chart_with_errors("time per sequence", "seconds", &bars, (800, 500)).unwrap();
    assert_eq!(img.dimensions(), (800, 500));
    let series0 = appeal_viz::palette::SERIES[0].rgb();
    assert!(img.pixels().filter(|p| **p == series0).count() > 1000);
    let dark = img.pixels().filter(|p| p.0.iter().all(|&v| v < 60)).count();
    assert!(dark > 500, "axes, text and error bars: {dark} dark pixels");
    assert!(bar_chart_with_errors("x", "y", &[], (800, 500)).is_err());
    assert!(bar_chart_with_errors("x", "y", &[Bar::new("a", f64::NAN, 1.0)], (800, 500)).is_err());
}

#[test]
fn a_title_adds_a_band_and_moves_the_map_down() {
    let g = room(100, 60, Pose2::IDENTITY);
    let mut p = MapPicture::occupancy(&g).unwrap();
    let (w, h) = (p.width(), p.height());
    let corner = p.to_pixel(g.to_world(Cell::new(0, 0)));
    p.title("a long title that has to shrink to fit into a picture of this width, surely")
        .unwrap();
    let band = p.header_px();
    assert!(band > 10);
    assert_eq!((p.width(), p.height()), (w, h + band));
    let moved = p.to_pixel(g.to_world(Cell::new(0, 0)));
    assert!((moved.1 - corner.1 - band as f64).abs() < 1e-9);
    // The band has text in it, and the map's wall row is now just below it.
    let dark = (0..band)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| p.image().get_pixel(x, y).0[0] < 100)
        .count();
    assert!(dark > 50, "{dark}");
    assert_eq!(
        *p.image().get_pixel(w / 2, band),
        appeal_viz::palette::OCCUPIED.rgb()
    );
    // Titling again keeps one band.
    p.title("short").unwrap();
    assert_eq!(p.height(), h + p.header_px());
    let back = p.to_world(moved.0, moved.1);
    assert!(back.distance(g.to_world(Cell::new(0, 0))) < 1e-9);
}

#[test]
fn the_legend_goes_where_it_hides_least_of_the_map() {
    // Free space only in the top half: the legend belongs in a bottom corner (unknown there).
    let mut g = OccupancyGrid::filled(100, 60, 0.05, Pose2::IDENTITY, Occupancy::Unknown);
    for y in 30..60 {
        for x in 0..100 {
            g.set(Cell::new(x, y), Occupancy::Free);
        }
    }
    let mut p = MapPicture::occupancy(&g).unwrap();
    let corner = p
        .legend_in_emptiest_corner(
            &[LegendEntry::patch("free", Colour::WHITE)],
            &[appeal_viz::palette::UNKNOWN],
        )
        .unwrap();
    assert_eq!(corner, Corner::BottomRight);
}
