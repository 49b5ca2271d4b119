//! Every expert flies the Crazyflie airframes through the firmware's controller
//! (`inner_loop="crazyflie"`) in ctbr and attitude modes as a user's
//! `action = expert(obs, info)` loop flies it (told the applied thrusts and the rotor
//! speeds, `rollout_user_loop`): no crash, and each figure within 1.25× its measurement
//! with `examples/expert_plants.rs ... inner_loop=crazyflie user_loop=1` (the firmware-loop
//! tables of docs/experts-on-every-plant.md).
//!
//! Before the firmware-aware inverse (`flight::plan_to_firmware_action`), Hover-v0 seeds
//! 0–4 on the cf2x in ctbr gave worst final errors of 87 cm (MPC) and 92 cm (NMPC), and the
//! blend crashed one start.

use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::keywords::ParamValue;
use rotorgym::rollout::{rollout_user_loop, RolloutData};

const EXPERTS: [&str; 4] = ["mpc", "sdre", "nmpc", "blended"];

fn config(airframe: &str, mode: &str, task: &str) -> EnvConfig {
    let kw = [
        ("airframe", airframe),
        ("action_mode", mode),
        ("inner_loop", "crazyflie"),
    ]
    .map(|(k, v)| (k.to_string(), ParamValue::Text(v.to_string())));
    EnvConfig::from_overrides(Task::parse(task).unwrap(), &kw).unwrap()
}

fn fly(airframe: &str, mode: &str, task: &str, expert: &str, seed: u64) -> RolloutData {
    let c = config(airframe, mode, task);
    rollout_user_loop(&c, expert, &ControllerOptions::default(), false, seed).unwrap()
}

fn final_error(d: &RolloutData) -> f64 {
    let (s, r) = (d.final_state, d.reference.last().unwrap());
    ((s[0] - r[0]).powi(2) + (s[1] - r[1]).powi(2) + (s[2] - r[2]).powi(2)).sqrt()
}

/// Hover-v0 seeds 0–1 of every expert on `airframe` in `mode`: no crash, the final errors
/// within 1.25× `worst` (m, per expert in [`EXPERTS`]' order: the worst of 10 starts
/// measured).
fn hovers(airframe: &str, mode: &str, worst: [f64; 4]) {
    for (expert, worst) in EXPERTS.iter().zip(worst) {
        for seed in 0..2 {
            let d = fly(airframe, mode, "hover", expert, seed);
            assert!(
                !d.terminated,
                "{expert} {airframe} {mode} seed {seed} crashed"
            );
            let e = final_error(&d);
            assert!(
                e <= 1.25 * worst,
                "{expert} {airframe} {mode} seed {seed}: final error {e} m > 1.25 × {worst}"
            );
        }
    }
}

/// Measured worst final error over Hover-v0 seeds 0–9, cf2x, ctbr (m): MPC 1.72 cm,
/// SDRE 0.014 cm, NMPC 10.31 cm, blend 0.48 cm (the NMPC's from seed 0, a start 1.17 m off:
/// its recovery still swings about the set point, down to about 10 cm, when the episode
/// ends; at 5 substeps the swing's phase gave 1.41 cm; its other starts end within 0.85 cm).
#[test]
fn experts_hover_the_cf2x_through_the_firmware_loop_in_ctbr() {
    hovers("cf2x", "ctbr", [0.01718, 0.00014, 0.10308, 0.00476]);
}

/// Measured worst final error over Hover-v0 seeds 0–9, cf2x, attitude (m): MPC 3.89 cm,
/// SDRE 0.015 cm, NMPC 3.01 cm, blend 0.48 cm.
#[test]
fn experts_hover_the_cf2x_through_the_firmware_loop_in_attitude_mode() {
    hovers("cf2x", "attitude", [0.03892, 0.00015, 0.03011, 0.00477]);
}

/// The spiral (seed 0) on the cf2x in ctbr: no crash, average RMS within 1.25× the
/// measured MPC 1.29 cm, SDRE 2.64 cm, NMPC 0.85 cm, blend 0.65 cm (under the default
/// rotorgym loop the same experts fly 1.30, 2.65, 0.85 and 0.64 cm).
#[test]
fn experts_track_the_spiral_on_the_cf2x_through_the_firmware_loop() {
    let measured = [0.01286, 0.02638, 0.00850, 0.00648];
    for (expert, rms) in EXPERTS.iter().zip(measured) {
        let d = fly("cf2x", "ctbr", "spiral", expert, 0);
        assert!(!d.terminated, "{expert} crashed the spiral");
        let avg = d.rms().iter().sum::<f64>() / 3.0;
        assert!(
            avg <= 1.25 * rms,
            "{expert}: average RMS {avg} m > 1.25 × {rms}"
        );
    }
}
