//! Every expert reaches and holds the Hover-v0 set point from the task's random starts
//! (seeds 500–519: up to ~1.7 m away, tilted up to 0.3 rad, moving and turning) on both
//! airframes as shipped (the Crazyflie with its 0.15 s motor lag) in every action mode,
//! through the environment (rapier physics): no crash, the final position error of every
//! start within 1.25× the worst measured with `examples/expert_plants.rs` and their mean
//! within 1.25× the mean this test measured
//! (`cargo run --release --example expert_plants -- all thesis,cf2x all hover 20`; the
//! tables of docs/experts-on-every-plant.md). Before the `hover` task had its own weights
//! and tilt limit (`control::defaults::HOVER_Q`, `HOVER_MAX_TILT`), the SDRE crashed 20 of
//! these 20 starts on the thesis airframe in motor mode, the NMPC 3 and the blend 6; before
//! the hover weights gave the yaw rate 10, the NMPC lost 4 of them on the Crazyflie.

use std::sync::Arc;

use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::keywords::ParamValue;
use rotorgym::rollout::{rollout_many, RolloutJob};

const SEEDS: std::ops::Range<u64> = 500..520;

/// Measured worst final position error (m) over [`SEEDS`].
fn measured_worst(expert: &str, airframe: &str, mode: &str) -> f64 {
    match (airframe, mode, expert) {
        ("thesis", "motor", "mpc") => 0.0324650,
        ("thesis", "motor", "sdre") => 0.0000250,
        ("thesis", "motor", "nmpc") => 0.0107450,
        ("thesis", "motor", "blended") => 0.0044350,
        ("thesis", "ctbr", "mpc") => 0.0298950,
        ("thesis", "ctbr", "sdre") => 0.0000250,
        ("thesis", "ctbr", "nmpc") => 0.0102050,
        ("thesis", "ctbr", "blended") => 0.0041750,
        ("thesis", "attitude", "mpc") => 0.0122150,
        ("thesis", "attitude", "sdre") => 0.0000250,
        ("thesis", "attitude", "nmpc") => 0.0101450,
        ("thesis", "attitude", "blended") => 0.0041950,
        ("cf2x", "motor", "mpc") => 0.0171250,
        ("cf2x", "motor", "sdre") => 0.0000250,
        ("cf2x", "motor", "nmpc") => 0.0094950,
        ("cf2x", "motor", "blended") => 0.0077350,
        ("cf2x", "ctbr", "mpc") => 0.0164250,
        ("cf2x", "ctbr", "sdre") => 0.0000250,
        ("cf2x", "ctbr", "nmpc") => 0.0191650,
        ("cf2x", "ctbr", "blended") => 0.0073350,
        ("cf2x", "attitude", "mpc") => 0.0522950,
        ("cf2x", "attitude", "sdre") => 0.0000350,
        ("cf2x", "attitude", "nmpc") => 0.0155850,
        ("cf2x", "attitude", "blended") => 0.0095750,
        _ => unreachable!("no measurement for {expert} {airframe} {mode}"),
    }
}

/// Measured mean final position error (m) over [`SEEDS`].
fn measured_mean(expert: &str, airframe: &str, mode: &str) -> f64 {
    match (airframe, mode, expert) {
        ("thesis", "motor", "mpc") => 0.009554006,
        ("thesis", "motor", "sdre") => 0.000006537,
        ("thesis", "motor", "nmpc") => 0.007001172,
        ("thesis", "motor", "blended") => 0.003215517,
        ("thesis", "ctbr", "mpc") => 0.008822964,
        ("thesis", "ctbr", "sdre") => 0.000006519,
        ("thesis", "ctbr", "nmpc") => 0.006661102,
        ("thesis", "ctbr", "blended") => 0.003062482,
        ("thesis", "attitude", "mpc") => 0.007090090,
        ("thesis", "attitude", "sdre") => 0.000006508,
        ("thesis", "attitude", "nmpc") => 0.006590608,
        ("thesis", "attitude", "blended") => 0.003059721,
        ("cf2x", "motor", "mpc") => 0.006250646,
        ("cf2x", "motor", "sdre") => 0.000008529,
        ("cf2x", "motor", "nmpc") => 0.005739751,
        ("cf2x", "motor", "blended") => 0.004194755,
        ("cf2x", "ctbr", "mpc") => 0.005692497,
        ("cf2x", "ctbr", "sdre") => 0.000008305,
        ("cf2x", "ctbr", "nmpc") => 0.007452792,
        ("cf2x", "ctbr", "blended") => 0.004021056,
        ("cf2x", "attitude", "mpc") => 0.010133641,
        ("cf2x", "attitude", "sdre") => 0.000010303,
        ("cf2x", "attitude", "nmpc") => 0.007206673,
        ("cf2x", "attitude", "blended") => 0.003665732,
        _ => unreachable!("no measurement for {expert} {airframe} {mode}"),
    }
}

fn check(airframe: &str, mode: &str) {
    let kw = vec![
        ("airframe".to_string(), ParamValue::Text(airframe.into())),
        ("action_mode".to_string(), ParamValue::Text(mode.into())),
    ];
    let config = Arc::new(EnvConfig::from_overrides(Task::Hover, &kw).unwrap());
    let jobs: Vec<RolloutJob> = SEEDS
        .map(|seed| RolloutJob {
            config: Arc::clone(&config),
            seed,
        })
        .collect();
    for expert in ["mpc", "sdre", "nmpc", "blended"] {
        let worst = measured_worst(expert, airframe, mode);
        let runs = rollout_many(&jobs, expert, &ControllerOptions::default()).unwrap();
        let mut total = 0.0;
        for (d, seed) in runs.iter().zip(SEEDS) {
            assert!(
                !d.terminated,
                "{expert} {airframe} {mode} seed {seed}: {:?}",
                d.termination
            );
            let r = d.reference.last().unwrap();
            let s = d.final_state;
            let err =
                ((s[0] - r[0]).powi(2) + (s[1] - r[1]).powi(2) + (s[2] - r[2]).powi(2)).sqrt();
            assert!(
                err <= 1.25 * worst,
                "{expert} {airframe} {mode} seed {seed}: final error {err} m, measured worst {worst} m"
            );
            total += err;
        }
        // Each start within 1.25× the worst, and together within 1.25× the mean: a law
        // that holds the set point several times worse from most starts fails here.
        let mean = total / runs.len() as f64;
        let measured = measured_mean(expert, airframe, mode);
        assert!(
            mean <= 1.25 * measured,
            "{expert} {airframe} {mode}: mean final error {mean} m, measured {measured} m"
        );
    }
}

#[test]
fn experts_hover_the_thesis_airframe_in_motor_mode() {
    check("thesis", "motor");
}

#[test]
fn experts_hover_the_thesis_airframe_in_ctbr_mode() {
    check("thesis", "ctbr");
}

#[test]
fn experts_hover_the_thesis_airframe_in_attitude_mode() {
    check("thesis", "attitude");
}

#[test]
fn experts_hover_the_crazyflie_in_motor_mode() {
    check("cf2x", "motor");
}

#[test]
fn experts_hover_the_crazyflie_in_ctbr_mode() {
    check("cf2x", "ctbr");
}

#[test]
fn experts_hover_the_crazyflie_in_attitude_mode() {
    check("cf2x", "attitude");
}
