//! Cost of each realism feature on a batch step (N = 1024), relative to the default plant,
//! measured interleaved (profiling aid for `benchmarks/plant_cost.py`).
use std::time::Instant;

use rotorgym::env::{BatchBuffers, BatchEnv, EnvConfig, ParamValue, Task};

fn config(pairs: &[(&str, ParamValue)]) -> EnvConfig {
    let o: Vec<(String, ParamValue)> = pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    EnvConfig::from_overrides(Task::Hover, &o).unwrap()
}

fn time(config: &EnvConfig, n: usize, steps: usize) -> f64 {
    let mut env = BatchEnv::new(config, n, 0, 0).unwrap();
    let mut b = BatchBuffers::new(n);
    let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
    env.reset(&seeds, &vec![None; n], &mut b.out()).unwrap();
    let hover = (2.0 * config.params.mass * config.params.gravity / (4.0 * config.params.f_max)
        - 1.0) as f32;
    let actions: Vec<f32> = (0..n * 4)
        .map(|k| hover + 0.02 * ((k % 7) as f32 - 3.0) / 3.0)
        .collect();
    let start = Instant::now();
    for _ in 0..steps {
        env.step(&actions, &mut b.out()).unwrap();
    }
    start.elapsed().as_secs_f64() * 1e6 / (n * steps) as f64
}

fn main() {
    use ParamValue::{List, Number, Table, Text};
    let t = |s: &str| Text(s.into());
    let rand = Table(vec![
        ("mass".into(), Number(0.2)),
        ("inertia".into(), Number(0.2)),
        ("f_max".into(), Number(0.2)),
    ]);
    let cases: Vec<(&str, EnvConfig)> = vec![
        ("default", config(&[])),
        ("cf2x motor", config(&[("airframe", t("cf2x"))])),
        (
            "cf2x motor 2 substeps",
            config(&[("airframe", t("cf2x")), ("substeps", Number(2.0))]),
        ),
        (
            "cf2x ctbr",
            config(&[("airframe", t("cf2x")), ("action_mode", t("ctbr"))]),
        ),
        (
            "+ rotor drag",
            config(&[
                ("airframe", t("cf2x")),
                ("action_mode", t("ctbr")),
                ("rotor_drag", Number(0.01)),
            ]),
        ),
        (
            "+ ground effect",
            config(&[
                ("airframe", t("cf2x")),
                ("action_mode", t("ctbr")),
                ("ground_effect", Number(1.0)),
            ]),
        ),
        (
            "+ turbulence",
            config(&[
                ("airframe", t("cf2x")),
                ("action_mode", t("ctbr")),
                ("turbulence", Number(0.3)),
                ("wind", List(vec![1.0, 0.5, 0.0])),
            ]),
        ),
        (
            "+ randomize",
            config(&[
                ("airframe", t("cf2x")),
                ("action_mode", t("ctbr")),
                ("randomize", rand.clone()),
            ]),
        ),
        (
            "everything",
            config(&[
                ("airframe", t("cf2x")),
                ("action_mode", t("ctbr")),
                ("rotor_drag", Number(0.01)),
                ("body_drag", Number(0.001)),
                ("ground_effect", Number(1.0)),
                ("turbulence", Number(0.3)),
                ("wind", List(vec![1.0, 0.5, 0.0])),
                ("randomize", rand),
            ]),
        ),
    ];
    let n = 1024;
    let mut totals = vec![0.0; cases.len()];
    for _ in 0..3 {
        for (k, (_, c)) in cases.iter().enumerate() {
            totals[k] += time(c, n, 300);
        }
    }
    let base = totals[0];
    for ((name, _), t) in cases.iter().zip(&totals) {
        println!(
            "{name:<24} {:.3} µs per env step  ({:.2}x the default's cost)",
            t / 3.0,
            t / base
        );
    }
}
