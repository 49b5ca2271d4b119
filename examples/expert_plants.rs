//! Every expert on every airframe, action mode and task, flown whole inside Rust through
//! the environment (rapier physics, the airframe's motor lag): crashes and errors.
//!
//! Usage: `cargo run --release --example expert_plants [experts] [airframes] [modes] [tasks]
//! [hover seeds] [KEY=VALUE ...]`, each list comma-separated or `all`; e.g.
//! `expert_plants nmpc cf2x ctbr hover,helix 20 motor_time_constant=0`. Tasks: `hover`
//! (seeds 500.., Hover-v0's random starts; `first_seed=N` starts them at N) and the four thesis scenarios (seed 0). Extra
//! `KEY=VALUE` pairs are env keywords (numbers, or lists as `a;b;c`); `expert.KEY=VALUE`
//! pairs are expert options (`ControllerOptions` keywords, e.g. `expert.r=1`);
//! `randomize=mass:0.2/inertia:0.2/f_max:0.2` randomizes the plant, and `known_plant=0|1`
//! flies the expert as `rotorgym.experts.make(name, env, known_plant=...)` does (planning
//! on the nominal or on each episode's true plant, told the applied rotor thrusts);
//! `user_loop=1` adds the rotor speeds (`info["rotor_speed"]`) a user's
//! `action = expert(obs, info)` loop also hands the expert (`rollout_user_loop`).
//! Prints per row: crashes, mean RMS (track: average of the three axes over the whole
//! scenario; hover: final position error), worst, fallbacks.

use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::keywords::ParamValue;
use rotorgym::rollout::{rollout_expert, rollout_policy, rollout_user_loop};

fn list(arg: Option<&String>, all: &[&str]) -> Vec<String> {
    match arg {
        Some(a) if a != "all" => a.split(',').map(str::to_string).collect(),
        _ => all.iter().map(|s| s.to_string()).collect(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let experts = list(args.get(1), &["mpc", "sdre", "nmpc", "blended"]);
    let airframes = list(args.get(2), &rotorgym::airframe::AIRFRAME_NAMES);
    let modes = list(args.get(3), &["motor", "ctbr", "attitude"]);
    let tasks = list(
        args.get(4),
        &["hover", "smooth", "helix", "lines", "spiral"],
    );
    let hover_seeds: u64 = args.get(5).map_or(20, |s| s.parse().expect("hover seeds"));
    let pairs: Vec<(String, ParamValue)> = args
        .iter()
        .skip(6)
        .map(|kv| {
            let (k, v) = kv.split_once('=').expect("KEY=VALUE");
            let value = if v.contains(':') {
                ParamValue::Table(
                    v.split('/')
                        .map(|entry| {
                            let (name, h) = entry.split_once(':').expect("name:value");
                            (name.to_string(), ParamValue::Number(h.parse().unwrap()))
                        })
                        .collect(),
                )
            } else if v.contains(';') {
                ParamValue::List(v.split(';').map(|x| x.parse().unwrap()).collect())
            } else if let Ok(x) = v.parse::<f64>() {
                ParamValue::Number(x)
            } else {
                ParamValue::Text(v.to_string())
            };
            (k.to_string(), value)
        })
        .collect();
    let mut options = ControllerOptions::default();
    let mut extra = Vec::new();
    let mut known_plant = None;
    let mut user_loop = false;
    let mut first_seed = 500;
    for (k, v) in pairs {
        match k.strip_prefix("expert.") {
            Some(key) => options.apply(key, &v).expect("expert option"),
            None if k == "known_plant" => known_plant = Some(v.boolean(&k).expect("0 or 1")),
            None if k == "user_loop" => user_loop = v.boolean(&k).expect("0 or 1"),
            None if k == "first_seed" => first_seed = v.number(&k).expect("a seed") as u64,
            None => extra.push((k, v)),
        }
    }
    println!("expert   airframe mode     task    crashes  mean_cm  worst_cm  fallbacks");
    for airframe in &airframes {
        for mode in &modes {
            for task in &tasks {
                let mut kw = vec![
                    ("airframe".to_string(), ParamValue::Text(airframe.clone())),
                    ("action_mode".to_string(), ParamValue::Text(mode.clone())),
                ];
                kw.extend(extra.iter().cloned());
                let config = EnvConfig::from_overrides(Task::parse(task).unwrap(), &kw)
                    .expect("env keywords");
                let seeds: Vec<u64> = if task == "hover" {
                    (first_seed..first_seed + hover_seeds).collect()
                } else {
                    vec![0]
                };
                for expert in &experts {
                    let (mut crashes, mut sum, mut worst, mut fallbacks) = (0, 0.0, 0.0f64, 0);
                    for &seed in &seeds {
                        let d = match known_plant {
                            _ if user_loop => {
                                let known = known_plant.unwrap_or(false);
                                rollout_user_loop(&config, expert, &options, known, seed)
                            }
                            None => rollout_expert(&config, expert, &options, seed),
                            Some(known) => rollout_policy(&config, expert, &options, known, seed),
                        }
                        .expect("rollout");
                        let err = if task == "hover" {
                            let r = d.reference.last().unwrap();
                            let s = d.final_state;
                            ((s[0] - r[0]).powi(2) + (s[1] - r[1]).powi(2) + (s[2] - r[2]).powi(2))
                                .sqrt()
                        } else {
                            d.rms().iter().sum::<f64>() / 3.0
                        };
                        if d.terminated {
                            crashes += 1;
                        } else {
                            sum += err;
                            worst = worst.max(err);
                        }
                        fallbacks += d.fallbacks;
                    }
                    let flown = (seeds.len() - crashes).max(1) as f64;
                    println!(
                        "{expert:8} {airframe:8} {mode:8} {task:7} {crashes:3}/{:<4} {:8.2} {:9.3} {fallbacks:9}",
                        seeds.len(),
                        100.0 * sum / flown,
                        100.0 * worst
                    );
                }
            }
        }
    }
}
