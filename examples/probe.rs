//! Steps a scene of pipeline.toml and prints the film's and the air's state per step:
//! `cargo run --release --example probe -- SCENE STEPS`.
use sim::{Kind, Simulation};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let cfg = pipeline::config::Config::load(std::path::Path::new("pipeline.toml")).unwrap();
    let (_, scene) = cfg.scene(Some(&a[1])).unwrap();
    let mut s = Simulation::new(scene.spec()).unwrap();
    let steps: u64 = a[2].parse().unwrap();
    let every: u64 = a.get(3).and_then(|v| v.parse().ok()).unwrap_or(1);
    for _ in 0..steps {
        s.step().unwrap();
        if s.state.clock.step % every != 0 { continue; }
        let p = &s.state.particles;
        let (mut pa, mut na, mut vf, mut nf, mut vmax) = (0.0, 0, 0.0, 0, 0.0f64);
        for i in 0..p.len() {
            if p.kind[i] == Kind::Air { pa += p.pressure[i]; na += 1; }
            if p.kind[i] == Kind::Film { vf += p.velocity[i].length(); nf += 1; vmax = vmax.max(p.velocity[i].length()); }
        }
        if let Some(id) = a.get(4).and_then(|v| v.parse::<u32>().ok()) {
            if let Some(i) = p.id.iter().position(|&x| x == id) {
                let close: Vec<_> = p.position.iter().enumerate().filter(|(j, r)| *j != i && r.distance(p.position[i]) < 3.1 * scene.numerics.l0).map(|(j, r)| (format!("{:?}", p.kind[j]), (r.distance(p.position[i]) / scene.numerics.l0 * 100.0).round() / 100.0, (p.pressure[j]).round())).collect();
                println!("  neighbours {close:?}");
                println!("  id {id}: {:?} at {:.4?} v {:.3?} p {:.1} Pa, {} bonds", p.kind[i], p.position[i], p.velocity[i], p.pressure[i], s.state.bonds.of[i].len());
            }
        }
        println!("step {:4} t {:.4}: air {} mean p {:.1} Pa | film {} mean |v| {:.3} max {:.3} m/s | bonds {} | {:?}", s.state.clock.step, s.state.clock.time, na, pa / na.max(1) as f64, nf, vf / nf.max(1) as f64, vmax, s.state.bonds.count(), s.state.counters);
    }
}
