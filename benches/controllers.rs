//! Per-controller `act` time at a representative mid-flight state, the DARE on the hover
//! model, and the forward pass of 34-64-64-4 (the distilled student's size), 34-128-128-4
//! and 34-256-256-4 tanh MLP policies on one observation, in the same run.
//! `cargo bench --bench controllers`.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rotorgym::control::{dare, make_controller, reference_state, zoh, ControllerOptions};
use rotorgym::model::sdc::hover_linearization;
use rotorgym::model::{idx, QuadParams, State};
use rotorgym::policy::{Activation, DenseLayer, MlpPolicy};

fn bench(c: &mut Criterion) {
    let params = QuadParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let scenario = rotorgym::scenario::from_name("helix", &mut rng).unwrap();
    // On the helix at t = 2 s, a few centimetres and degrees off the reference.
    let mut x: State = reference_state(&params, scenario.as_ref(), 2.0);
    x[idx::X] += 0.03;
    x[idx::Y] -= 0.02;
    x[idx::Z] += 0.01;
    x[idx::PHI] += 0.02;
    x[idx::THETA] -= 0.01;
    x[idx::U] += 0.05;
    x[idx::P] += 0.05;
    for name in ["mpc", "sdre", "nmpc", "blended"] {
        let mut ctrl =
            make_controller(name, "helix", &params, &ControllerOptions::default()).unwrap();
        c.bench_function(&format!("act/{name}"), |b| {
            b.iter(|| std::hint::black_box(ctrl.act(&x, 2.0, scenario.as_ref())))
        });
    }
    let (a, b) = hover_linearization(&params);
    let ad_bd = zoh(
        &nalgebra::DMatrix::from_fn(12, 12, |i, j| a[(i, j)]),
        &nalgebra::DMatrix::from_fn(12, 4, |i, j| b[(i, j)]),
        params.dt,
    )
    .unwrap();
    let q = nalgebra::DMatrix::<f64>::identity(12, 12);
    let r = nalgebra::DMatrix::<f64>::identity(4, 4) * 0.05;
    c.bench_function("dare/hover", |bch| {
        bch.iter(|| std::hint::black_box(dare(&ad_bd.0, &ad_bd.1, &q, &r).unwrap()))
    });
    for width in [64, 128, 256] {
        let student = student_sized_mlp(width);
        let mut scratch = student.scratch();
        let obs: Vec<f32> = (0..34).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut action = [0.0f32; 4];
        c.bench_function(&format!("mlp/34-{width}-{width}-4"), |bch| {
            bch.iter(|| {
                student
                    .act_into(std::hint::black_box(&obs), &mut scratch, &mut action)
                    .unwrap();
                std::hint::black_box(action)
            })
        });
    }
}

/// A 34-`width`-`width`-4 tanh MLP with weights of the size an orthogonal initialization
/// gives (the cost does not depend on their values).
fn student_sized_mlp(width: usize) -> MlpPolicy {
    let sizes = [34usize, width, width, 4];
    let layers = sizes
        .windows(2)
        .map(|w| {
            let scale = 1.0 / (w[0] as f32).sqrt();
            let weights = (0..w[0] * w[1])
                .map(|k| ((k as f32 * 0.618).fract() - 0.5) * 2.0 * scale)
                .collect();
            DenseLayer::new(w[0], w[1], weights, vec![0.0; w[1]]).unwrap()
        })
        .collect();
    let box_ = Some((vec![-1.0; 4], vec![1.0; 4]));
    MlpPolicy::new(layers, Activation::Tanh, None, box_).unwrap()
}

criterion_group!(benches, bench);
criterion_main!(benches);
