//! Steps the quick runs of validation.toml's `static_drop` whose setting contains every
//! argument, and prints every 50 steps the drop's speeds (largest, mean, inside 7 l0), its
//! free-surface count and the water whose pressure is below 14 Pa (half the Laplace
//! pressure: voids under the surface):
//! `cargo run --release --example drop_probe -- pressure_jump 0.000001`.
//! `SET='numerics.ppe.gamma = 0.002'` merges a TOML table over the scene, `STEPS` sets the
//! steps (default 1000), `RELAX=N` first runs N steps at nu = 1e-4 m^2/s (and `ZERO` then
//! zeroes the velocities): the drop relaxed from its lattice start before it is measured.
use pipeline::cases::{shipped, Suite};
use sim::{Kind, Simulation};
fn main() -> anyhow::Result<()> {
    let cases = shipped()?;
    let case = cases.of(Suite::Validation).iter().find(|c| c.name == "static_drop").unwrap();
    let want: Vec<String> = std::env::args().skip(1).collect();
    for run in cases.runs(case, true)? {
        let label = run.describe(case);
        if !want.iter().all(|w| label.contains(w.as_str())) { continue; }
        let mut spec = run.scene.clone().unwrap();
        if let Ok(v) = std::env::var("SET") {
            let mut doc: toml::Table = toml::Value::try_from(&spec)?.try_into()?;
            pipeline::cases::merge(&mut doc, &v.parse::<toml::Table>()?);
            spec = toml::Value::Table(doc).try_into()?;
        }
        let steps: usize = std::env::var("STEPS").ok().and_then(|v| v.parse().ok()).unwrap_or(1000);
        let l0 = spec.numerics.l0;
        let mut s = Simulation::new(spec)?;
        println!("{label}");
        let relax: usize = std::env::var("RELAX").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
        let nu = s.spec.physics.viscosity;
        if relax > 0 {
            s.spec.physics.viscosity = 1e-4;
            for _ in 0..relax { s.step()?; }
            s.spec.physics.viscosity = nu;
            if std::env::var("ZERO").is_ok() { s.state.particles.velocity.iter_mut().for_each(|u| *u = glam::DVec3::ZERO); }
            println!("relaxed {relax} steps at nu 1e-4");
        }
        for k in 0..steps {
            s.step()?;
            if k % 50 == 49 {
                let p = &s.state.particles;
                let c = p.position.iter().fold(glam::DVec3::ZERO, |a, r| a + *r) / p.len() as f64;
                let rmax = p.position.iter().map(|r| (*r - c).length()).fold(0.0, f64::max);
                let mut sp: Vec<(f64, usize)> = p.velocity.iter().enumerate().map(|(i, u)| (u.length(), i)).collect();
                sp.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
                let mean = sp.iter().map(|x| x.0).sum::<f64>() / sp.len() as f64;
                let top = sp[0].1;
                let rtop = (p.position[top] - c).length() / l0;
                let n_fast = sp.iter().filter(|x| x.0 > 0.01).count();
                let nsurf = p.kind.iter().filter(|k| **k == Kind::Surface).count();
                let inner_fast = sp.iter().filter(|x| (p.position[x.1] - c).length() < 7.0 * l0).map(|x| x.0).fold(0.0, f64::max);
                let low: Vec<f64> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Water && p.pressure[i] < 14.0).map(|i| (p.position[i] - c).length() / l0).collect();
                let low_s = (0..p.len()).filter(|&i| p.kind[i] == Kind::Surface && p.pressure[i] < 14.0).count();
                println!("  low-p water {} at mean r {:.2} l0 (min {:.2}); low-p surface {}", low.len(), low.iter().sum::<f64>() / low.len().max(1) as f64, low.iter().cloned().fold(99.0, f64::min), low_s);
                println!("t {:.4} max {:.4} ({:?}, r {:.2} l0, p {:.1}) 2nd {:.4} 10th {:.4} mean {:.5} inner-max {:.4} >0.01: {} surf {} rmax/l0 {:.2}", s.state.clock.time, sp[0].0, p.kind[top], rtop, p.pressure[top], sp[1].0, sp[9].0, mean, inner_fast, n_fast, nsurf, rmax / l0);
            }
        }
    }
    Ok(())
}
