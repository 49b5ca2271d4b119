//! Every expert on both airframes in ctbr mode (collective thrust and body rates, the mode
//! policies are trained in) with the aerodynamic effects on, and on a randomized plant
//! planning with the nominal or with the true plant: no crash on the four thesis scenarios
//! (seed 0) or on Hover-v0 (seeds 500–502), and every average RMS and final error within
//! 1.25× its measurement with `examples/expert_plants.rs` (the effects and randomization
//! tables of docs/experts-on-every-plant.md, which fly every mode and 10 Hover-v0 starts;
//! the hover figure is the worst of those 10).

use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::keywords::ParamValue;
use rotorgym::rollout::{rollout_expert, rollout_policy};

const TASKS: [&str; 5] = ["hover", "smooth", "helix", "lines", "spiral"];
const HOVER_SEEDS: std::ops::Range<u64> = 500..503;

/// Measured average RMS (tracking) or worst final error (hover), m, rounded up.
fn measured(condition: &str, airframe: &str, expert: &str, task: &str) -> f64 {
    match (condition, airframe, expert, task) {
        ("effects", "cf2x", "blended", "helix") => 0.017950,
        ("effects", "cf2x", "blended", "hover") => 0.016690,
        ("effects", "cf2x", "blended", "lines") => 0.010750,
        ("effects", "cf2x", "blended", "smooth") => 0.018550,
        ("effects", "cf2x", "blended", "spiral") => 0.010450,
        ("effects", "thesis", "blended", "helix") => 0.014050,
        ("effects", "thesis", "blended", "hover") => 0.016590,
        ("effects", "thesis", "blended", "lines") => 0.009050,
        ("effects", "thesis", "blended", "smooth") => 0.014650,
        ("effects", "thesis", "blended", "spiral") => 0.010050,
        ("effects", "cf2x", "mpc", "helix") => 0.025750,
        ("effects", "cf2x", "mpc", "hover") => 0.016730,
        ("effects", "cf2x", "mpc", "lines") => 0.011650,
        ("effects", "cf2x", "mpc", "smooth") => 0.040150,
        ("effects", "cf2x", "mpc", "spiral") => 0.014650,
        ("effects", "thesis", "mpc", "helix") => 0.023850,
        ("effects", "thesis", "mpc", "hover") => 0.030920,
        ("effects", "thesis", "mpc", "lines") => 0.010250,
        ("effects", "thesis", "mpc", "smooth") => 0.034850,
        ("effects", "thesis", "mpc", "spiral") => 0.014750,
        ("effects", "cf2x", "nmpc", "helix") => 0.020550,
        ("effects", "cf2x", "nmpc", "hover") => 0.018070,
        ("effects", "cf2x", "nmpc", "lines") => 0.010450,
        ("effects", "cf2x", "nmpc", "smooth") => 0.019450,
        ("effects", "cf2x", "nmpc", "spiral") => 0.012050,
        ("effects", "thesis", "nmpc", "helix") => 0.017150,
        ("effects", "thesis", "nmpc", "hover") => 0.018060,
        ("effects", "thesis", "nmpc", "lines") => 0.008650,
        ("effects", "thesis", "nmpc", "smooth") => 0.015250,
        ("effects", "thesis", "nmpc", "spiral") => 0.010950,
        ("effects", "cf2x", "sdre", "helix") => 0.046450,
        ("effects", "cf2x", "sdre", "hover") => 0.018370,
        ("effects", "cf2x", "sdre", "lines") => 0.035850,
        ("effects", "cf2x", "sdre", "smooth") => 0.055150,
        ("effects", "cf2x", "sdre", "spiral") => 0.030150,
        ("effects", "thesis", "sdre", "helix") => 0.036950,
        ("effects", "thesis", "sdre", "hover") => 0.017120,
        ("effects", "thesis", "sdre", "lines") => 0.031450,
        ("effects", "thesis", "sdre", "smooth") => 0.035250,
        ("effects", "thesis", "sdre", "spiral") => 0.024950,
        ("randomized", "cf2x", "blended", "helix") => 0.013650,
        ("randomized", "cf2x", "blended", "hover") => 0.010930,
        ("randomized", "cf2x", "blended", "lines") => 0.010250,
        ("randomized", "cf2x", "blended", "smooth") => 0.016650,
        ("randomized", "cf2x", "blended", "spiral") => 0.006450,
        ("randomized", "thesis", "blended", "helix") => 0.011050,
        ("randomized", "thesis", "blended", "hover") => 0.006830,
        ("randomized", "thesis", "blended", "lines") => 0.008350,
        ("randomized", "thesis", "blended", "smooth") => 0.012950,
        ("randomized", "thesis", "blended", "spiral") => 0.006150,
        ("randomized", "cf2x", "mpc", "helix") => 0.023850,
        ("randomized", "cf2x", "mpc", "hover") => 0.015040,
        ("randomized", "cf2x", "mpc", "lines") => 0.011350,
        ("randomized", "cf2x", "mpc", "smooth") => 0.040350,
        ("randomized", "cf2x", "mpc", "spiral") => 0.013050,
        ("randomized", "thesis", "mpc", "helix") => 0.021850,
        ("randomized", "thesis", "mpc", "hover") => 0.027830,
        ("randomized", "thesis", "mpc", "lines") => 0.009850,
        ("randomized", "thesis", "mpc", "smooth") => 0.035550,
        ("randomized", "thesis", "mpc", "spiral") => 0.013150,
        ("randomized", "cf2x", "nmpc", "helix") => 0.016150,
        ("randomized", "cf2x", "nmpc", "hover") => 0.016130,
        ("randomized", "cf2x", "nmpc", "lines") => 0.010050,
        ("randomized", "cf2x", "nmpc", "smooth") => 0.017150,
        ("randomized", "cf2x", "nmpc", "spiral") => 0.008550,
        ("randomized", "thesis", "nmpc", "helix") => 0.012250,
        ("randomized", "thesis", "nmpc", "hover") => 0.011540,
        ("randomized", "thesis", "nmpc", "lines") => 0.008050,
        ("randomized", "thesis", "nmpc", "smooth") => 0.012950,
        ("randomized", "thesis", "nmpc", "spiral") => 0.007050,
        ("randomized", "cf2x", "sdre", "helix") => 0.041250,
        ("randomized", "cf2x", "sdre", "hover") => 0.051910,
        ("randomized", "cf2x", "sdre", "lines") => 0.036150,
        ("randomized", "cf2x", "sdre", "smooth") => 0.052950,
        ("randomized", "cf2x", "sdre", "spiral") => 0.026750,
        ("randomized", "thesis", "sdre", "helix") => 0.037250,
        ("randomized", "thesis", "sdre", "hover") => 0.006210,
        ("randomized", "thesis", "sdre", "lines") => 0.031250,
        ("randomized", "thesis", "sdre", "smooth") => 0.035950,
        ("randomized", "thesis", "sdre", "spiral") => 0.025150,
        ("randomized_known", "cf2x", "blended", "helix") => 0.013750,
        ("randomized_known", "cf2x", "blended", "hover") => 0.008230,
        ("randomized_known", "cf2x", "blended", "lines") => 0.010250,
        ("randomized_known", "cf2x", "blended", "smooth") => 0.016850,
        ("randomized_known", "cf2x", "blended", "spiral") => 0.006450,
        ("randomized_known", "thesis", "blended", "helix") => 0.011150,
        ("randomized_known", "thesis", "blended", "hover") => 0.004600,
        ("randomized_known", "thesis", "blended", "lines") => 0.008450,
        ("randomized_known", "thesis", "blended", "smooth") => 0.013050,
        ("randomized_known", "thesis", "blended", "spiral") => 0.006150,
        ("randomized_known", "cf2x", "mpc", "helix") => 0.023750,
        ("randomized_known", "cf2x", "mpc", "hover") => 0.014630,
        ("randomized_known", "cf2x", "mpc", "lines") => 0.011250,
        ("randomized_known", "cf2x", "mpc", "smooth") => 0.040450,
        ("randomized_known", "cf2x", "mpc", "spiral") => 0.013050,
        ("randomized_known", "thesis", "mpc", "helix") => 0.021850,
        ("randomized_known", "thesis", "mpc", "hover") => 0.027950,
        ("randomized_known", "thesis", "mpc", "lines") => 0.009850,
        ("randomized_known", "thesis", "mpc", "smooth") => 0.035650,
        ("randomized_known", "thesis", "mpc", "spiral") => 0.013150,
        ("randomized_known", "cf2x", "nmpc", "helix") => 0.016350,
        ("randomized_known", "cf2x", "nmpc", "hover") => 0.012850,
        ("randomized_known", "cf2x", "nmpc", "lines") => 0.009650,
        ("randomized_known", "cf2x", "nmpc", "smooth") => 0.017250,
        ("randomized_known", "cf2x", "nmpc", "spiral") => 0.008650,
        ("randomized_known", "thesis", "nmpc", "helix") => 0.012350,
        ("randomized_known", "thesis", "nmpc", "hover") => 0.010120,
        ("randomized_known", "thesis", "nmpc", "lines") => 0.008050,
        ("randomized_known", "thesis", "nmpc", "smooth") => 0.012950,
        ("randomized_known", "thesis", "nmpc", "spiral") => 0.007050,
        ("randomized_known", "cf2x", "sdre", "helix") => 0.040850,
        ("randomized_known", "cf2x", "sdre", "hover") => 0.000070,
        ("randomized_known", "cf2x", "sdre", "lines") => 0.035850,
        ("randomized_known", "cf2x", "sdre", "smooth") => 0.052850,
        ("randomized_known", "cf2x", "sdre", "spiral") => 0.026450,
        ("randomized_known", "thesis", "sdre", "helix") => 0.036950,
        ("randomized_known", "thesis", "sdre", "hover") => 0.000070,
        ("randomized_known", "thesis", "sdre", "lines") => 0.031150,
        ("randomized_known", "thesis", "sdre", "smooth") => 0.035850,
        ("randomized_known", "thesis", "sdre", "spiral") => 0.024950,
        _ => unreachable!("no measurement for {condition} {airframe} {expert} {task}"),
    }
}

/// Env keywords of a condition, and how the expert flies: inside Rust (`None`, as
/// `expert_plants` flies without `known_plant`) or as a user's policy planning with the
/// nominal (`Some(false)`) or the true plant (`Some(true)`).
fn condition(name: &str) -> (Vec<(String, ParamValue)>, Option<bool>) {
    let kw = |k: &str, v: ParamValue| (k.to_string(), v);
    match name {
        "effects" => (
            vec![
                kw("rotor_drag", ParamValue::Number(0.01)),
                kw("ground_effect", ParamValue::Number(1.0)),
                kw("wind", ParamValue::List(vec![1.0, 0.0, 0.0])),
                kw("turbulence", ParamValue::Number(0.3)),
            ],
            None,
        ),
        "randomized" | "randomized_known" => {
            let h = |n: &str| (n.to_string(), ParamValue::Number(0.2));
            let table = ParamValue::Table(vec![h("mass"), h("inertia"), h("f_max")]);
            (
                vec![kw("randomize", table)],
                Some(name == "randomized_known"),
            )
        }
        other => unreachable!("{other}"),
    }
}

fn check(condition_name: &str, airframe: &str) {
    let (extra, known_plant) = condition(condition_name);
    for task in TASKS {
        let mut kw = vec![
            ("airframe".to_string(), ParamValue::Text(airframe.into())),
            ("action_mode".to_string(), ParamValue::Text("ctbr".into())),
        ];
        kw.extend(extra.iter().cloned());
        let config = EnvConfig::from_overrides(Task::parse(task).unwrap(), &kw).unwrap();
        let seeds: Vec<u64> = if task == "hover" {
            HOVER_SEEDS.collect()
        } else {
            vec![0]
        };
        for expert in ["mpc", "sdre", "nmpc", "blended"] {
            let expected = measured(condition_name, airframe, expert, task);
            for &seed in &seeds {
                let options = ControllerOptions::default();
                let d = match known_plant {
                    None => rollout_expert(&config, expert, &options, seed),
                    Some(known) => rollout_policy(&config, expert, &options, known, seed),
                }
                .unwrap();
                let what = format!("{condition_name} {airframe} {expert} {task} seed {seed}");
                assert!(!d.terminated, "{what}: {:?}", d.termination);
                let err = if task == "hover" {
                    let r = d.reference.last().unwrap();
                    let s = d.final_state;
                    ((s[0] - r[0]).powi(2) + (s[1] - r[1]).powi(2) + (s[2] - r[2]).powi(2)).sqrt()
                } else {
                    d.rms().iter().sum::<f64>() / 3.0
                };
                assert!(
                    err <= 1.25 * expected,
                    "{what}: {err} m, measured {expected} m"
                );
            }
        }
    }
}

#[test]
fn experts_fly_the_thesis_airframe_with_the_aerodynamic_effects() {
    check("effects", "thesis");
}

#[test]
fn experts_fly_the_crazyflie_with_the_aerodynamic_effects() {
    check("effects", "cf2x");
}

#[test]
fn experts_fly_a_randomized_thesis_airframe_planning_with_the_nominal_one() {
    check("randomized", "thesis");
}

#[test]
fn experts_fly_a_randomized_crazyflie_planning_with_the_nominal_one() {
    check("randomized", "cf2x");
}

#[test]
fn experts_fly_a_randomized_thesis_airframe_knowing_its_plant() {
    check("randomized_known", "thesis");
}

#[test]
fn experts_fly_a_randomized_crazyflie_knowing_its_plant() {
    check("randomized_known", "cf2x");
}
