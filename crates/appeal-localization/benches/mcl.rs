//! One Monte Carlo localization filter update — motion sampling, weighting, resampling when due,
//! the clustered estimate — with 1000 particles (KLD off) on a generated office (40 m × 25 m at
//! 5 cm) and a 181-beam scan of the simulated LMS. The target: ≤ 1 ms on one core.
//!
//! Variants: the default likelihood field (37 of 181 beams), all 181 beams, resampling forced on
//! every update (the worst case), and the beam model. The peer, timed in the same run, is the
//! textbook likelihood field of *Probabilistic Robotics* Table 6.3 evaluated per beam from the
//! distance field (a square root-free Gaussian with `exp` in f64, world→cell per end point), which
//! is what the precomputed f32 table replaces.

use appeal_core::{LaserScan, Observation, Pose2, Robot};
use appeal_localization::{MclConfig, MeasurementModel, MonteCarloLocalizer};
use appeal_map::distance::{DistanceField, Obstacles};
use appeal_map::{OccupancyGrid, OfficeParams, generate_office};
use appeal_sim::{SimConfig, SimRobot};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::hint::black_box;

struct Setup {
    map: OccupancyGrid,
    field: DistanceField,
    start: Pose2,
    obs: Observation,
}

fn setup() -> Setup {
    let office = generate_office(&OfficeParams::default()).unwrap();
    let map = office.grid;
    let field = DistanceField::from_grid(&map, Obstacles::OccupiedOrUnknown);
    let g = office.goals[0].position();
    let start = Pose2::new(g.x, g.y, 0.3);
    let sim = SimConfig::default();
    let mut robot = SimRobot::builder(&map, &sim)
        .start(start)
        .seed(1)
        .build()
        .unwrap();
    let obs = robot.observe().unwrap();
    assert_eq!(obs.scan.ranges.len(), 181);
    Setup {
        map,
        field,
        start,
        obs,
    }
}

fn params(beams: usize, model: MeasurementModel, resample_always: bool) -> MclConfig {
    let mut p = MclConfig::default();
    p.kld.enabled = false;
    p.particles = 1000;
    p.sensor.beams = beams;
    p.sensor.model = model;
    // Every call is a filter update.
    p.update_min_d = 0.0;
    p.update_min_a_deg = 0.0;
    if resample_always {
        p.resample_threshold = 1.0;
    }
    p
}

fn bench_update(c: &mut Criterion, s: &Setup, name: &str, p: MclConfig) {
    let mut mcl = MonteCarloLocalizer::tracking(&s.map, &s.field, p, s.start, 1).unwrap();
    let mut obs = s.obs.clone();
    // A few updates first, so the cloud has the shape it has while tracking.
    for _ in 0..5 {
        mcl.update(&obs);
    }
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            // Wiggle the odometry by a centimetre so the motion model has work to do.
            k += 1;
            let dx = if k.is_multiple_of(2) { 0.01 } else { -0.01 };
            obs.odometry = Pose2::new(obs.odometry.x + dx, obs.odometry.y, obs.odometry.theta);
            black_box(mcl.update(&obs))
        })
    });
}

/// The peer: Table 6.3 straight from the distance field, per particle and beam.
fn naive_weights(
    map: &OccupancyGrid,
    field: &DistanceField,
    particles: &[Pose2],
    scan: &LaserScan,
    beams: usize,
    out: &mut Vec<f64>,
) {
    let (sigma, z_hit, z_rand) = (0.15, 0.9, 0.1);
    let n = scan.ranges.len();
    out.clear();
    for p in particles {
        let mut q = 1.0f64;
        for k in 0..beams {
            let i = k * (n - 1) / (beams - 1);
            let r = scan.ranges[i];
            if r >= scan.range_max {
                continue;
            }
            let end = p.transform_point(appeal_core::Vec2::from_angle(scan.angle(i)) * r);
            let dist = map.to_cell(end).map_or(f64::INFINITY, |c| field.metres(c));
            let prob = z_hit * (-(dist * dist) / (2.0 * sigma * sigma)).exp()
                / (sigma * (2.0 * std::f64::consts::PI).sqrt())
                + z_rand / scan.range_max;
            q *= prob;
        }
        out.push(q);
    }
}

fn benches(c: &mut Criterion) {
    let s = setup();
    bench_update(
        c,
        &s,
        "mcl_update/likelihood_field/1000_particles/37_of_181_beams",
        params(37, MeasurementModel::LikelihoodField, false),
    );
    let mut skipping = params(37, MeasurementModel::LikelihoodField, false);
    skipping.sensor.beam_skip.enabled = true;
    bench_update(
        c,
        &s,
        "mcl_update/likelihood_field/1000_particles/37_of_181_beams_beam_skipping",
        skipping,
    );
    bench_update(
        c,
        &s,
        "mcl_update/likelihood_field/1000_particles/181_of_181_beams",
        params(181, MeasurementModel::LikelihoodField, false),
    );
    bench_update(
        c,
        &s,
        "mcl_update/likelihood_field/1000_particles/37_beams_resample_every_update",
        params(37, MeasurementModel::LikelihoodField, true),
    );
    bench_update(
        c,
        &s,
        "mcl_update/beam_model/1000_particles/37_of_181_beams",
        params(37, MeasurementModel::Beam, false),
    );

    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let particles: Vec<Pose2> = (0..1000)
        .map(|_| {
            let n: [f64; 3] = [
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
            ];
            Pose2::new(
                s.start.x + 0.05 * n[0],
                s.start.y + 0.05 * n[1],
                s.start.theta + 0.03 * n[2],
            )
        })
        .collect();
    let mut out = Vec::new();
    c.bench_function(
        "peer/textbook_likelihood_field_weights_only/1000_particles/37_of_181_beams",
        |b| {
            b.iter(|| {
                naive_weights(&s.map, &s.field, &particles, &s.obs.scan, 37, &mut out);
                black_box(out.len())
            })
        },
    );
}

criterion_group!(mcl, benches);
criterion_main!(mcl);
