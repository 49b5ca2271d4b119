//! Steps one 128-body world for a few seconds (a target for perf).
use rotorgym::model::{state::hover_state, QuadParams, Thrust};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

fn main() -> rotorgym::Result<()> {
    let params = QuadParams::default();
    let n = 128;
    let mut world = QuadWorld::new(&params, &PhysicsConfig::default(), n)?;
    for i in 0..n {
        world.set_state(
            i,
            &hover_state(nalgebra::Vector3::new(i as f64 * 0.1, 0.0, -2.0)),
        );
    }
    let thrust = vec![Thrust::repeat(params.hover_thrust()); n];
    for k in 0..10_000 {
        world.step(&thrust);
        if k % 2000 == 0 {
            println!(
                "step {k}: {} active contact pairs",
                world.active_contact_pairs()
            );
        }
    }
    Ok(())
}
