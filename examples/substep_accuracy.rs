//! Prints the substep tables of docs/physics.md, one per airframe preset: for each rotor layout and
//! physics configuration, the worst error of rapier against the fine-step RK4 model after
//! 1.5 s over the open-loop manoeuvres (ideal motors) and over the closed-loop manoeuvres
//! (the preset's inner-loop gains and motor time constant, inner loops at every substep),
//! and the cost of one closed-loop control step of a one-body world relative to the thesis
//! preset at its default configuration.
//!
//! `cargo run --release --example substep_accuracy`
use std::time::Instant;

use nalgebra::Vector3;
use rotorgym::airframe::{airframe, Airframe, AIRFRAME_NAMES};
use rotorgym::flight::{FlightController, RotorCommand};
use rotorgym::model::{idx, state::hover_state, QuadParams, RotorLayout};
use rotorgym::physics::maneuvers::{
    closed_loop_maneuvers, compare, compare_closed_loop, standard_maneuvers, ClosedLoopManeuver,
};
use rotorgym::physics::{PhysicsConfig, PlantEffects, QuadWorld};

const DURATION: f64 = 1.5;
const SUBSTEPS: [usize; 5] = [1, 2, 4, 8, 16];
const SOLVER_ITERATIONS: [usize; 2] = [1, 2];

fn effects(a: &Airframe) -> PlantEffects {
    PlantEffects {
        motor_time_constant: a.motor_time_constant,
        ..Default::default()
    }
}

fn physics(a: &Airframe, substeps: usize, solver_iterations: usize) -> PhysicsConfig {
    PhysicsConfig {
        substeps,
        solver_iterations,
        effects: effects(a),
    }
}

/// RK4 steps per physics substep of the reference: at least 64 per control period.
fn rk4_per_substep(substeps: usize) -> usize {
    64usize.div_ceil(substeps).max(4)
}

/// Mean wall time of one control step of a one-body world flying a rate command through
/// the inner loops, s.
fn step_cost(a: &Airframe, config: &PhysicsConfig) -> rotorgym::Result<f64> {
    let params = &a.params;
    let mut world = QuadWorld::new(params, config, 1)?;
    world.set_flight_controller(Some(FlightController::new(
        params,
        &a.gains,
        world.substep(),
    )));
    world.set_state(0, &hover_state(Vector3::new(0.0, 0.0, -2.0)));
    let command = [RotorCommand::Rates {
        collective: params.mass * params.gravity,
        rates: Vector3::zeros(),
    }];
    for _ in 0..500 {
        world.step_commands(&command);
    }
    // The fastest of a few runs: the least disturbed by other work on the machine.
    let steps = 3_000;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        for _ in 0..steps {
            world.step_commands(&command);
        }
        best = best.min(start.elapsed().as_secs_f64() / steps as f64);
    }
    Ok(best)
}

/// Peak tilt (rad), peak |p|, |q|, |r| (rad/s) and the range of mean rotor thrusts as
/// fractions of f_max of a closed-loop manoeuvre flown by rapier at 16 × 2.
fn excursion(a: &Airframe, m: &ClosedLoopManeuver) -> rotorgym::Result<(f64, [f64; 3], f64, f64)> {
    let params = &a.params;
    let mut world = QuadWorld::new(params, &physics(a, 16, 2), 1)?;
    world.set_flight_controller(Some(FlightController::new(
        params,
        &a.gains,
        world.substep(),
    )));
    world.set_state(0, &m.initial);
    let (mut tilt, mut rates, mut lo, mut hi) = (0.0f64, [0.0f64; 3], f64::INFINITY, 0.0f64);
    for k in 0..(DURATION / params.dt).round() as usize {
        world.step_commands(&[(m.command)(params, k)]);
        let s = world.state(0);
        tilt = tilt.max((s[idx::PHI].cos() * s[idx::THETA].cos()).acos());
        for (j, r) in rates.iter_mut().enumerate() {
            *r = r.max(s[idx::P + j].abs());
        }
        for f in world.applied_thrust(0).iter() {
            lo = lo.min(f / params.f_max);
            hi = hi.max(f / params.f_max);
        }
    }
    Ok((tilt, rates, lo, hi))
}

/// Worst (position m, attitude rad, manoeuvre) of one kind of manoeuvre; a manoeuvre is
/// worse when its error relative to the bound (1 cm, 0.5°) is larger.
#[derive(Default)]
struct Worst {
    pos: f64,
    att: f64,
    score: f64,
    name: &'static str,
}

impl Worst {
    fn add(&mut self, name: &'static str, (pos, att): (f64, f64)) {
        let pos = if pos.is_finite() { pos } else { f64::INFINITY };
        let att = if att.is_finite() { att } else { f64::INFINITY };
        let score = (pos / 0.01).max(att.to_degrees() / 0.5);
        if score >= self.score {
            self.score = score;
            self.name = name;
        }
        self.pos = self.pos.max(pos);
        self.att = self.att.max(att);
    }
}

fn main() -> rotorgym::Result<()> {
    let thesis = airframe("thesis")?;
    let baseline = step_cost(
        &thesis,
        &physics(&thesis, thesis.substeps, thesis.solver_iterations),
    )?;
    for name in AIRFRAME_NAMES {
        let a = airframe(name)?;
        println!(
            "\n### {name} (τ_m = {} s, rate gains {:?}, rate damping {:?}, attitude gain {}; preset default {} × {})\n",
            a.motor_time_constant,
            a.gains.rate,
            a.gains.rate_damping,
            a.gains.attitude,
            a.substeps,
            a.solver_iterations
        );
        for m in closed_loop_maneuvers() {
            let (tilt, rates, lo, hi) = excursion(&a, &m)?;
            println!(
                "- {}: peak tilt {:.2} rad, peak |p|, |q|, |r| = {:.2}, {:.2}, {:.2} rad/s, mean rotor thrust {:.0}–{:.0} % of f_max",
                m.name, tilt, rates[0], rates[1], rates[2], 100.0 * lo, 100.0 * hi
            );
        }
        println!();
        println!("| layout | substeps | solver iterations | open-loop pos (mm) | open-loop att (deg) | worst open-loop | closed-loop pos (mm) | closed-loop att (deg) | worst closed-loop | worst / bound | cost / thesis default |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        for layout in [RotorLayout::Plus, RotorLayout::X] {
            let params = QuadParams {
                layout,
                ..a.params.clone()
            };
            let a = Airframe {
                params: params.clone(),
                ..a.clone()
            };
            for substeps in SUBSTEPS {
                for solver_iterations in SOLVER_ITERATIONS {
                    let ideal = PhysicsConfig {
                        substeps,
                        solver_iterations,
                        ..Default::default()
                    };
                    let mut open = Worst::default();
                    for m in standard_maneuvers() {
                        open.add(m.name, compare(&params, &m, DURATION, &ideal, 64)?);
                    }
                    let config = physics(&a, substeps, solver_iterations);
                    let mut closed = Worst::default();
                    for m in closed_loop_maneuvers() {
                        let loops =
                            FlightController::new(&params, &a.gains, params.dt / substeps as f64);
                        let e = compare_closed_loop(
                            &params,
                            &effects(&a),
                            &loops,
                            &m,
                            DURATION,
                            &config,
                            rk4_per_substep(substeps),
                        )?;
                        closed.add(m.name, e);
                    }
                    let cost = step_cost(&a, &config)?;
                    println!(
                        "| {} | {substeps} | {solver_iterations} | {:.2} | {:.3} | {} | {:.2} | {:.3} | {} | {:.0} % | {:.2} |",
                        layout.as_str(),
                        open.pos * 1e3,
                        open.att.to_degrees(),
                        open.name,
                        closed.pos * 1e3,
                        closed.att.to_degrees(),
                        closed.name,
                        100.0 * open.score.max(closed.score),
                        cost / baseline
                    );
                }
            }
        }
    }
    Ok(())
}
