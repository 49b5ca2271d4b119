//! Cost of one control step per body against the number of bodies sharing a rapier world.
use std::time::Instant;

use rotorgym::model::{state::hover_state, QuadParams, Thrust};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

fn main() -> rotorgym::Result<()> {
    let params = QuadParams::default();
    let config = PhysicsConfig::default();
    println!("| bodies per world | µs per body and control step |");
    println!("|---|---|");
    for n in [1usize, 4, 16, 32, 64, 128, 256, 512, 1024, 2048] {
        let mut world = QuadWorld::new(&params, &config, n)?;
        for i in 0..n {
            world.set_state(i, &hover_state(nalgebra::Vector3::new(0.0, 0.0, -2.0)));
        }
        let thrust = vec![Thrust::repeat(params.hover_thrust()); n];
        let steps = (200_000 / n).max(20);
        for _ in 0..10 {
            world.step(&thrust);
        }
        let start = Instant::now();
        for _ in 0..steps {
            world.step(&thrust);
        }
        let per = start.elapsed().as_secs_f64() / (steps * n) as f64;
        println!("| {n} | {:.3} |", per * 1e6);
    }
    Ok(())
}
