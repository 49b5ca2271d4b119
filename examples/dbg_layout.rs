use rotorgym::model::{airframe, QuadParams, RotorLayout};
use rotorgym::physics::maneuvers::{compare, standard_maneuvers};
use rotorgym::physics::PhysicsConfig;
fn main() {
    for name in ["thesis", "cf2x"] {
        let a = airframe(name).unwrap();
        for layout in [RotorLayout::Plus, RotorLayout::X] {
            let p = QuadParams { layout, ..a.params.clone() };
            for m in standard_maneuvers() {
                let mut line = format!("{name} {layout:?} {:>15}:", m.name);
                for (sub, it) in [(1,1),(1,2),(2, 1),(2, 2), (4, 2), (8, 2)] {
                    let c = PhysicsConfig { substeps: sub, solver_iterations: it, ..Default::default() };
                    let (pos, att) = compare(&p, &m, 1.5, &c, 50).unwrap();
                    line += &format!("  {sub}x{it}: {:.4} m {:.3}°", pos, att.to_degrees());
                }
                println!("{line}");
            }
        }
    }
}
