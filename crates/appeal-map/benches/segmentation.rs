//! Distance transform, main axes, main-axis clearance and the passage segmentation on a
//! 2000 × 2000 office drawn in code (4 Mcells, 100 m × 100 m at 5 cm), and on the largest shared
//! map when `../shared/data` is present.
//!
//! `cargo bench -p appeal-map --bench segmentation`

use appeal_core::Pose2;
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{
    Cell, MainAxisClearance, Occupancy, OccupancyGrid, Segmentation, SegmentationConfig, load_map,
    main_axes,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// A grid of blocks 10 m apart separated by 2 m corridors; each block holds two rows of 4 m wide
/// rooms with 0.9 m doors onto the corridors; every fifth block is an open hall.
fn office(n: usize) -> OccupancyGrid {
    let res = 0.05;
    let mut g = OccupancyGrid::filled(n, n, res, Pose2::IDENTITY, Occupancy::Free);
    let cell = |m: f64| (m / res).round() as usize;
    let (pitch, corridor, wall, room_w, door) = (cell(10.0), cell(2.0), 3, cell(4.0), cell(0.9));
    let mut set = |x: usize, y: usize| {
        if x < n && y < n {
            g.set(Cell::new(x, y), Occupancy::Occupied);
        }
    };
    for by in (0..n).step_by(pitch) {
        for bx in (0..n).step_by(pitch) {
            let (x0, y0) = (bx + corridor, by + corridor);
            let (x1, y1) = (bx + pitch, by + pitch);
            let hall = (bx / pitch + by / pitch).is_multiple_of(5);
            for x in x0..x1 {
                for t in 0..wall {
                    let door_here = (x - x0) % room_w > room_w / 2 - door / 2
                        && (x - x0) % room_w < room_w / 2 + door / 2;
                    if !door_here || hall && x > x0 + cell(3.0) {
                        set(x, y0 + t);
                        set(x, y1 - 1 - t);
                    }
                }
            }
            for y in y0..y1 {
                for t in 0..wall {
                    set(x0 + t, y);
                    set(x1 - 1 - t, y);
                }
            }
            if !hall {
                // Rooms: a wall along the block's middle and partitions every 4 m.
                let ym = (y0 + y1) / 2;
                for x in x0..x1 {
                    for t in 0..wall {
                        set(x, ym + t);
                    }
                }
                for x in (x0..x1).step_by(room_w) {
                    for y in y0..y1 {
                        for t in 0..wall {
                            set(x + t, y);
                        }
                    }
                }
            }
        }
    }
    g
}

fn synthetic(c: &mut Criterion) {
    let grid = office(2000);
    let params = SegmentationConfig::default();
    let mut group = c.benchmark_group("office_2000x2000");
    group.sample_size(10);
    group.bench_function("edt", |b| {
        b.iter(|| DistanceField::from_grid(black_box(&grid), Obstacles::OccupiedOrUnknown))
    });
    group.bench_function("main_axes", |b| b.iter(|| main_axes(black_box(&grid))));
    let axes = main_axes(&grid);
    group.bench_function("clearance_spans", |b| {
        b.iter(|| MainAxisClearance::compute(black_box(&grid), axes))
    });
    group.bench_function("clearance_spans_smoothed", |b| {
        b.iter(|| {
            let mut c = MainAxisClearance::compute(black_box(&grid), axes);
            c.smooth(params.span_smoothing_m, params.span_smoothing_tolerance);
            c
        })
    });
    group.bench_function("segmentation_total", |b| {
        b.iter(|| Segmentation::compute(black_box(&grid), &params).expect("valid params"))
    });
    group.finish();
}

fn largest_shared_map(c: &mut Criterion) {
    // mit_stata_basement: 1730 × 1300 cells, the most of the shared maps.
    let Some(yaml) = appeal_testkit::shared_data("maps/mit_stata_basement/stata_basement.yaml")
    else {
        return;
    };
    let params = SegmentationConfig::default();
    let mut group = c.benchmark_group("mit_stata_basement");
    group.sample_size(10);
    group.bench_function("load", |b| {
        b.iter(|| load_map(black_box(&yaml)).expect("loads"))
    });
    let grid = load_map(&yaml).expect("loads").grid;
    group.bench_function("edt", |b| {
        b.iter(|| DistanceField::from_grid(black_box(&grid), Obstacles::OccupiedOrUnknown))
    });
    group.bench_function("segmentation_total", |b| {
        b.iter(|| Segmentation::compute(black_box(&grid), &params).expect("valid params"))
    });
    group.bench_function("load_and_segment", |b| {
        b.iter(|| {
            let grid = load_map(black_box(&yaml)).expect("loads").grid;
            Segmentation::compute(&grid, &params).expect("valid params")
        })
    });
    group.finish();
}

criterion_group!(benches, synthetic, largest_shared_map);
criterion_main!(benches);
