//! One control step (Ts = 10 ms) of the rapier physics against one of the analytic model
//! integrated with RK4 at the same substep count, for a lone body and per body in a shared
//! world of 128. The bodies hover clear of the ground, as in flight.
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rotorgym::model::state::hover_state;
use rotorgym::model::{rk4_integrate, QuadParams, Thrust};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

fn physics(c: &mut Criterion) {
    let params = QuadParams::default();
    let config = PhysicsConfig::default();
    let start = hover_state(Vector3::new(0.0, 0.0, -2.0));
    // Exact hover thrust: the bodies stay in the air (no contacts) however long it runs.
    let thrust = Thrust::repeat(params.hover_thrust());
    let mut group = c.benchmark_group("control_step");

    let mut world = QuadWorld::new(&params, &config, 1).unwrap();
    world.set_state(0, &start);
    group.bench_function("rapier_one_body", |b| {
        b.iter(|| {
            world.step(black_box(std::slice::from_ref(&thrust)));
        })
    });

    let n = 128;
    let mut shared = QuadWorld::new(&params, &config, n).unwrap();
    for i in 0..n {
        shared.set_state(i, &hover_state(Vector3::new(i as f64 * 0.1, 0.0, -2.0)));
    }
    let thrusts = vec![thrust; n];
    group.bench_function("rapier_128_bodies_world", |b| {
        b.iter(|| shared.step(black_box(&thrusts)))
    });

    let mut x = start;
    group.bench_function("rk4_same_substeps", |b| {
        b.iter(|| {
            x = rk4_integrate(&params, black_box(&x), &thrust, params.dt, config.substeps);
            if x[2] > 0.0 {
                x = start;
            }
        })
    });
    group.finish();
}

criterion_group!(benches, physics);
criterion_main!(benches);
