use rotorgym::env::batch::N_TERMS;
use rotorgym::env::{BatchEnv, BatchOutput, Env, EnvConfig, Task, OBS_DIM};
use std::time::Instant;
fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let config = EnvConfig::new(Task::Hover);
    if which == "single" {
        let mut env = Env::new(config, 0).unwrap();
        env.reset(Some(0), None);
        let n: usize = std::env::var("STEPS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(300_000);
        let start = Instant::now();
        for k in 0..n {
            let a = [
                -0.054 + 0.01 * ((k % 7) as f32 - 3.0) / 3.0,
                -0.054,
                -0.05,
                -0.058,
            ];
            match env.step(&a) {
                Ok((_, r)) => {
                    if r.terminated || r.truncated {
                        env.reset(None, None);
                    }
                }
                Err(_) => {
                    env.reset(None, None);
                }
            }
        }
        println!("{:.0}", n as f64 / start.elapsed().as_secs_f64());
    } else {
        let n = 1024;
        let mut env = BatchEnv::new(&config, n, 0, 0).unwrap();
        let mut obs = vec![0f32; n * OBS_DIM];
        let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let (mut s, mut t, mut re, mut th, mut terms) = (
            vec![0.0; n * 12],
            vec![0.0; n],
            vec![0.0; n * 3],
            vec![0.0; n * 4],
            vec![0.0; n * N_TERMS],
        );
        let (mut q, mut w, mut p) = (vec![0.0; n * 4], vec![0.0; n * 4], vec![0f32; n * 17]);
        macro_rules! out {
            () => {
                BatchOutput {
                    observation: &mut obs,
                    reward: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                    state: &mut s,
                    t: &mut t,
                    reference: &mut re,
                    thrust: &mut th,
                    reward_terms: &mut terms,
                    quaternion: &mut q,
                    rotor_speed: &mut w,
                    plant: &mut p,
                }
            };
        }
        let seeds: Vec<Option<u64>> = (0..n).map(|i| Some(i as u64)).collect();
        env.reset(&seeds, &vec![None; n], &mut out!()).unwrap();
        let actions: Vec<f32> = (0..n * 4)
            .map(|k| -0.055 + 0.01 * ((k % 7) as f32 - 3.0) / 3.0)
            .collect();
        let steps: usize = std::env::var("STEPS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(600);
        let start = Instant::now();
        for _ in 0..steps {
            env.step(&actions, &mut out!()).unwrap();
        }
        println!("{:.0}", (n * steps) as f64 / start.elapsed().as_secs_f64());
    }
}
