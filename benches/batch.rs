//! The batched environment step (all worlds, all threads) for several batch sizes.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rotorgym::env::batch::N_TERMS;
use rotorgym::env::{BatchEnv, BatchOutput, EnvConfig, Task, OBS_DIM};
use rotorgym::scenario::ScenarioName;

struct Buffers {
    obs: Vec<f32>,
    f64s: [Vec<f64>; 5],
    flags: [Vec<bool>; 2],
    terms: Vec<f64>,
}

fn batch(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_step");
    for n in [64usize, 1024, 4096] {
        let config = EnvConfig::new(Task::Track(ScenarioName::Random));
        let mut env = BatchEnv::new(&config, n, 0, 0).unwrap();
        let mut b = Buffers {
            obs: vec![0.0; n * OBS_DIM],
            f64s: [
                vec![0.0; n],
                vec![0.0; n * 12],
                vec![0.0; n],
                vec![0.0; n * 3],
                vec![0.0; n * 4],
            ],
            flags: [vec![false; n], vec![false; n]],
            terms: vec![0.0; n * N_TERMS],
        };
        let run = |env: &mut BatchEnv, b: &mut Buffers, actions: Option<&[f32]>| {
            let [reward, state, t, reference, thrust] = &mut b.f64s;
            let [terminated, truncated] = &mut b.flags;
            let mut out = BatchOutput {
                observation: &mut b.obs,
                reward,
                terminated,
                truncated,
                state,
                t,
                reference,
                thrust,
                reward_terms: &mut b.terms,
            };
            match actions {
                Some(a) => env.step(a, &mut out).unwrap(),
                None => {
                    let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
                    env.reset(&seeds, &vec![None; n], &mut out).unwrap()
                }
            }
        };
        run(&mut env, &mut b, None);
        // Near-hover actions with a little spread, as a policy early in training.
        let actions: Vec<f32> = (0..n * 4)
            .map(|k| -0.055 + 0.01 * ((k % 7) as f32 - 3.0) / 3.0)
            .collect();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
            bench.iter(|| run(&mut env, &mut b, Some(&actions)))
        });
    }
    group.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
