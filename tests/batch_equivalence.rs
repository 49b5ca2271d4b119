//! The batched env equals N single envs step for step, autoresets included.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rotorgym::env::batch::N_TERMS;
use rotorgym::env::{BatchEnv, BatchOutput, Env, EnvConfig, Task, OBS_DIM};
use rotorgym::scenario::ScenarioName;

struct Buffers {
    obs: Vec<f32>,
    reward: Vec<f64>,
    term: Vec<bool>,
    trunc: Vec<bool>,
    state: Vec<f64>,
    t: Vec<f64>,
    reference: Vec<f64>,
    thrust: Vec<f64>,
    terms: Vec<f64>,
}

impl Buffers {
    fn new(n: usize) -> Self {
        Self {
            obs: vec![0.0; n * OBS_DIM],
            reward: vec![0.0; n],
            term: vec![false; n],
            trunc: vec![false; n],
            state: vec![0.0; n * 12],
            t: vec![0.0; n],
            reference: vec![0.0; n * 3],
            thrust: vec![0.0; n * 4],
            terms: vec![0.0; n * N_TERMS],
        }
    }
    fn out(&mut self) -> BatchOutput<'_> {
        BatchOutput {
            observation: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.term,
            truncated: &mut self.trunc,
            state: &mut self.state,
            t: &mut self.t,
            reference: &mut self.reference,
            thrust: &mut self.thrust,
            reward_terms: &mut self.terms,
        }
    }
}

fn check(task: Task, n: usize, chunks: usize, steps: usize) {
    let config = EnvConfig::new(task);
    let mut batch = BatchEnv::new(&config, n, chunks, 0).unwrap();
    let mut singles: Vec<Env> = (0..n)
        .map(|_| Env::new(config.clone(), 0).unwrap())
        .collect();
    let mut buf = Buffers::new(n);
    let seeds: Vec<Option<u64>> = (0..n).map(|i| Some(100 + i as u64)).collect();
    batch.reset(&seeds, &vec![None; n], &mut buf.out()).unwrap();
    for (i, env) in singles.iter_mut().enumerate() {
        let snap = env.reset(seeds[i], None);
        assert_eq!(
            &buf.obs[i * OBS_DIM..(i + 1) * OBS_DIM],
            &snap.observation[..]
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut done = vec![false; n];
    let mut episodes_ended = 0;
    for _ in 0..steps {
        // Mostly near-hover actions; env 0 dives so that terminations and autoresets occur.
        let actions: Vec<f32> = (0..n * 4)
            .map(|k| {
                if k < 4 {
                    -0.6
                } else {
                    -0.05 + rng.random_range(-0.1..0.1)
                }
            })
            .collect();
        batch.step(&actions, &mut buf.out()).unwrap();
        for (i, env) in singles.iter_mut().enumerate() {
            let (obs, reward, term, trunc) = if done[i] {
                let snap = env.reset(None, None);
                (snap.observation, 0.0, false, false)
            } else {
                let (snap, report) = env.step(&actions[i * 4..i * 4 + 4]).unwrap();
                (
                    snap.observation,
                    report.reward,
                    report.terminated,
                    report.truncated,
                )
            };
            assert_eq!(
                &buf.obs[i * OBS_DIM..(i + 1) * OBS_DIM],
                &obs[..],
                "env {i}"
            );
            assert_eq!(buf.reward[i], reward, "env {i}");
            assert_eq!((buf.term[i], buf.trunc[i]), (term, trunc), "env {i}");
            done[i] = term || trunc;
            episodes_ended += usize::from(done[i]);
        }
    }
    assert!(episodes_ended > 0, "the test must exercise autoreset");
}

#[test]
fn batch_equals_single_envs_bit_for_bit_one_chunk() {
    check(Task::Hover, 5, 1, 400);
}

#[test]
fn batch_equals_single_envs_bit_for_bit_several_chunks() {
    check(Task::Track(ScenarioName::Random), 7, 3, 300);
}

#[test]
fn invalid_actions_are_refused_before_anything_moves() {
    let config = EnvConfig::new(Task::Hover);
    let mut batch = BatchEnv::new(&config, 3, 1, 0).unwrap();
    let mut buf = Buffers::new(3);
    assert!(
        batch.step(&[0.0; 12], &mut buf.out()).is_err(),
        "step before reset"
    );
    batch
        .reset(
            &[Some(1), Some(2), Some(3)],
            &[None, None, None],
            &mut buf.out(),
        )
        .unwrap();
    let before = buf.state.clone();
    let mut bad = vec![0.0f32; 12];
    bad[9] = f32::NAN;
    let err = batch.step(&bad, &mut buf.out()).unwrap_err().to_string();
    assert!(err.contains("environment 2"), "{err}");
    assert!(batch.step(&[0.0; 8], &mut buf.out()).is_err());
    assert_eq!(buf.state, before);
}
