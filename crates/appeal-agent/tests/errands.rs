//! Ordering errands on the generated office: projected task times are real projections (at
//! least the drive at top speed, asymmetric), and unreachable goals are errors, not panics.

use appeal_agent::errands::{
    ErrandError, best_route, cost_matrix, held_karp, path_length, projected_seconds,
};
use appeal_agent::projection::ProjectionConfig;
use appeal_agent::{AgentConfig, AnalyticModel, World};
use appeal_core::Vec2;
use appeal_map::{OfficeParams, generate_office};

#[test]
fn projected_times_order_office_goals() {
    let office = generate_office(&OfficeParams::default()).unwrap();
    let world = World::new(office.grid.clone(), AgentConfig::default()).unwrap();
    let v_max = world.behaviour().config().dwa.max_speed;
    let model = AnalyticModel::default();
    let stops: Vec<Vec2> = office.goals.iter().take(5).map(|g| g.position()).collect();
    let times = cost_matrix::<ErrandError>(stops.len(), |i, j| {
        projected_seconds(
            &world,
            &model,
            ProjectionConfig::default(),
            stops[i],
            stops[j],
        )
    })
    .unwrap();
    let lengths =
        cost_matrix::<ErrandError>(stops.len(), |i, j| path_length(&world, stops[i], stops[j]))
            .unwrap();
    let mut asymmetric = false;
    for i in 0..stops.len() {
        for j in 0..stops.len() {
            if i != j {
                assert!(lengths[i][j] > 0.5, "{i}→{j}: {}", lengths[i][j]);
                assert!(times[i][j] >= lengths[i][j] / v_max - 1e-6, "{i}→{j}");
                asymmetric |= (times[i][j] - times[j][i]).abs() > 1e-6;
            }
        }
    }
    assert!(
        asymmetric,
        "projections from either end should differ somewhere"
    );
    let r = best_route(stops.len(), |i, j| times[i][j], false);
    assert_eq!(
        r,
        held_karp(stops.len(), |i, j| times[i][j], false).unwrap()
    );
}

#[test]
fn an_unreachable_goal_is_an_error() {
    let office = generate_office(&OfficeParams::default()).unwrap();
    let world = World::new(office.grid.clone(), AgentConfig::default()).unwrap();
    let from = office.goals[0].position();
    let e = projected_seconds(
        &world,
        &AnalyticModel::default(),
        ProjectionConfig::default(),
        from,
        Vec2::new(-100.0, -100.0),
    )
    .unwrap_err();
    assert!(matches!(e, ErrandError::NoPath { .. }), "{e}");
    assert!(e.to_string().contains("-100"), "{e}");
}
