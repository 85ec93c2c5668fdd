//! Steps a scene of pipeline.toml with a part switched off and prints the water's bulk:
//! `cargo run --release --example bulk_probe -- SCENE STEPS [no_surface_tension|...]`.
use sim::{Kind, Simulation};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let cfg = pipeline::config::Config::load(std::path::Path::new("pipeline.toml")).unwrap();
    let (_, scene) = cfg.scene(Some(&a[1])).unwrap();
    let mut spec = scene.spec();
    let steps: u64 = a[2].parse().unwrap();
    for opt in &a[3..] {
        match opt.as_str() {
            "no_surface_tension" => spec.surface_tension = None,
            "implicit_viscosity" => spec.numerics.viscosity_solve = sim::params::ViscositySolve::Implicit,
            _ => panic!("unknown option {opt}"),
        }
    }
    let l0 = spec.numerics.l0;
    let mut s = Simulation::new(spec).unwrap();
    for _ in 0..steps {
        s.step().unwrap();
        if s.state.clock.step % 25 != 0 { continue; }
        let p = &s.state.particles;
        let w: Vec<usize> = (0..p.len()).filter(|&i| matches!(p.kind[i], Kind::Water | Kind::Surface)).collect();
        let mean_z = w.iter().map(|&i| p.position[i].z).sum::<f64>() / w.len() as f64;
        let surf = w.iter().filter(|&&i| p.kind[i] == Kind::Surface).count();
        let bulk = w.iter().filter(|&&i| { let r = p.position[i]; r.x > 0.015 && r.x < 0.035 && r.y > 0.015 && r.y < 0.035 && r.z > 0.003 && r.z < 0.015 }).count() as f64 / (0.02 * 0.02 * 0.012 / l0.powi(3));
        let umax = w.iter().map(|&i| p.velocity[i].length()).fold(0.0, f64::max);
        println!("step {} t {:.1} ms: water {} surface {} mean z {:.3} mm bulk {:.4} u_max {:.3} m/s", s.state.clock.step, s.state.clock.time * 1e3, w.len(), surf, mean_z * 1e3, bulk, umax);
    }
}
