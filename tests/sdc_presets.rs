//! The state-dependent coefficient form of the model (`model::sdc`) on every airframe
//! preset, in both rotor layouts.

use rand::{Rng, SeedableRng};
use rotorgym::airframe::{airframe, AIRFRAME_NAMES};
use rotorgym::model::sdc::{input_matrix, sdc_matrices, sdc_matrices_split};
use rotorgym::model::{derivative, idx, QuadParams, RotorLayout, State, Thrust};

/// Every airframe preset in both rotor layouts.
fn plants() -> Vec<QuadParams> {
    let mut out = Vec::new();
    for name in AIRFRAME_NAMES {
        let p = airframe(name).unwrap().params;
        for layout in [RotorLayout::Plus, RotorLayout::X] {
            out.push(QuadParams {
                layout,
                ..p.clone()
            });
        }
    }
    out
}

#[test]
fn sdc_reproduces_the_nonlinear_model_exactly() {
    for params in plants() {
        let fh = params.hover_thrust();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
        let mut worst = 0.0_f64;
        for i in 0..2000 {
            let mut x = State::zeros();
            for j in 0..3 {
                x[j] = rng.random_range(-10.0..10.0);
                x[idx::U + j] = rng.random_range(-5.0..5.0);
                x[idx::P + j] = rng.random_range(-4.0..4.0);
            }
            // Include tiny angles to exercise the series branches.
            let scale = if i % 10 == 0 { 1e-5 } else { 1.0 };
            x[idx::PHI] = rng.random_range(-1.3..1.3) * scale;
            x[idx::THETA] = rng.random_range(-1.3..1.3) * scale;
            x[idx::PSI] = rng.random_range(-3.1..3.1);
            let f = Thrust::from_fn(|_, _| rng.random_range(0.0..params.f_max));
            let exact = derivative(&params, &x, &f);
            // Every split of the ω × v terms is exact (the default puts them on the
            // velocity columns, the NMPC's three quarters).
            for share in [1.0, 0.75, 0.5, 0.0] {
                let (a, b) = sdc_matrices_split(&params, &x, share);
                let sdc = a * x + b * (f - Thrust::repeat(fh));
                let rel = (sdc - exact).norm() / exact.norm().max(1.0);
                worst = worst.max(rel);
            }
            assert_eq!(
                sdc_matrices(&params, &x),
                sdc_matrices_split(&params, &x, 1.0)
            );
        }
        assert!(
            worst < 1e-12,
            "{:?}: worst relative error {worst}",
            params.layout
        );
    }
}

#[test]
fn input_matrix_is_the_rotor_geometry_by_hand() {
    // Independent of the allocation matrix: moments r_i × (0, 0, −F_i) plus the spin
    // torques, divided by the inertias, for a unit thrust on each rotor in turn.
    for params in plants() {
        let b = input_matrix(&params);
        let [ix, iy, iz] = params.inertia;
        for (j, r) in params.rotor_positions().iter().enumerate() {
            let m = nalgebra::Vector3::from(*r).cross(&nalgebra::Vector3::new(0.0, 0.0, -1.0));
            let yaw = QuadParams::YAW_SIGNS[j] * params.yaw_coeff;
            let expected = [-1.0 / params.mass, m.x / ix, m.y / iy, yaw / iz];
            let got = [
                b[(idx::W, j)],
                b[(idx::P, j)],
                b[(idx::Q, j)],
                b[(idx::R, j)],
            ];
            for k in 0..4 {
                assert!((got[k] - expected[k]).abs() < 1e-12 * expected[k].abs().max(1.0));
            }
        }
    }
}
