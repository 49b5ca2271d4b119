//! The batched environment step (all worlds, all threads) for several batch sizes.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rotorgym::env::{BatchBuffers, BatchEnv, EnvConfig, Task};
use rotorgym::scenario::ScenarioName;

fn batch(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_step");
    for n in [64usize, 1024, 4096] {
        let config = EnvConfig::new(Task::Track(ScenarioName::Random));
        let mut env = BatchEnv::new(&config, n, 0, 0).unwrap();
        let mut b = BatchBuffers::new(n);
        let run = |env: &mut BatchEnv, b: &mut BatchBuffers, actions: Option<&[f32]>| {
            let mut out = b.out();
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
