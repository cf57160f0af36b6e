//! Main axes of synthetic maps at known rotations, clean and with SLAM-like noise.

mod common;

use appeal_core::Pose2;
use appeal_map::axes::{AxesConfig, fold_quarter, main_axes_with};
use appeal_map::{Cell, Occupancy, OccupancyGrid, main_axes};

fn error_deg(grid: &OccupancyGrid, truth_deg: f64) -> f64 {
    let a = main_axes(grid);
    fold_quarter(a.angle - truth_deg.to_radians()).to_degrees()
}

#[test]
fn office_axes_at_many_rotations() {
    for deg in [0.0f64, 3.0, 12.0, 20.0, 27.0, 38.0, 45.0, -20.0, 110.0] {
        let (g, _) = common::office(deg.to_radians(), 0.05);
        let e = error_deg(&g, deg);
        assert!(e.abs() < 0.1, "{deg}°: off by {e}°");
    }
}

/// Speckle in free space, holes in walls, and a fringe of unknown cells — a SLAM map's dirt.
fn dirty(mut g: OccupancyGrid, seed: u64) -> OccupancyGrid {
    let mut s = seed | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s % 1000
    };
    for y in 0..g.height() {
        for x in 0..g.width() {
            let c = Cell::new(x, y);
            let r = next();
            match g.get(c) {
                Occupancy::Free if r < 8 => g.set(c, Occupancy::Occupied),
                Occupancy::Free if r < 20 => g.set(c, Occupancy::Unknown),
                Occupancy::Occupied if r < 150 => g.set(c, Occupancy::Free),
                _ => {}
            }
        }
    }
    g
}

#[test]
fn noisy_rotated_office_still_has_its_axes() {
    for (deg, seed) in [(20.0f64, 1u64), (-7.5, 2), (33.0, 3)] {
        let (g, _) = common::office(deg.to_radians(), 0.05);
        let g = dirty(g, seed);
        let e = error_deg(&g, deg);
        assert!(e.abs() < 0.3, "{deg}°: off by {e}°");
        assert!(main_axes(&g).strength > 0.3);
    }
}

#[test]
fn origin_yaw_turns_world_angles_not_grid_angles() {
    let (g, _) = common::office(20f64.to_radians(), 0.05);
    let mut geo = *g.geometry();
    geo.origin = Pose2::new(25.9, 48.5, 3.0);
    let g2 = OccupancyGrid::from_ros(geo, g.data().to_vec()).unwrap();
    let a = main_axes(&g2);
    assert!((a.angle - main_axes(&g).angle).abs() < 1e-12);
    let [w0, _] = a.world_angles(&geo);
    let expect = appeal_core::normalize_angle(20f64.to_radians() + 3.0);
    assert!(
        (w0 - expect).abs() < 0.1f64.to_radians(),
        "{w0} vs {expect}"
    );
}

#[test]
fn coarse_estimate_alone_is_within_a_few_degrees() {
    let p = AxesConfig {
        refine_step_deg: 0.0,
        ..Default::default()
    };
    let (g, _) = common::office(20f64.to_radians(), 0.05);
    let e = fold_quarter(main_axes_with(&g, &p).angle - 20f64.to_radians()).to_degrees();
    assert!(e.abs() < 1.0, "{e}");
}

/// Walls drawn in the unknown grey and a few hundred occupied specks of clutter in the rooms: the
/// specks alone would put the axes anywhere (a grey-walled office read −4.3° for a building at
/// 60°/−30°); the free space's edge still runs along the building.
#[test]
fn grey_walls_with_occupied_specks_keep_the_buildings_axes() {
    for deg in [27.0f64, -31.0, 8.0] {
        let (office, _) = common::office(deg.to_radians(), 0.05);
        let mut g = appeal_map::variant::grey_walls(&office);
        let free: Vec<Cell> = (0..g.height())
            .flat_map(|y| (0..g.width()).map(move |x| Cell::new(x, y)))
            .filter(|&c| g.get(c) == Occupancy::Free)
            .collect();
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..400 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            g.set(free[(s % free.len() as u64) as usize], Occupancy::Occupied);
        }
        let e = error_deg(&g, deg);
        assert!(e.abs() < 0.5, "{deg}°: off by {e}°");
    }
}
