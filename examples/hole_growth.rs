//! The widest hole in a bubble scene's film over its cached frames, and the rim speed (half
//! the width's growth rate): `cargo run --release --example hole_growth -- out/bubble [step]`.
use glam::DVec3;
use sim::{Kind, Particles};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&a[1]).join("frames");
    let every: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let (c, radius) = (DVec3::new(0.025, 0.025, 0.03), 0.01);
    let mut last: Option<(f64, f64)> = None;
    for k in (0..=300).step_by(every) {
        let Ok(f) = sim::output::frame::read(&dir.join(format!("frame_{k:06}.h5"))) else { break };
        let mut p = Particles::default();
        for (r, &code) in f.position.iter().zip(&f.kind) {
            let kind = match code { 0 => Kind::Water, 1 => Kind::Surface, 2 => Kind::Film, 3 => Kind::Air, _ => Kind::Wall };
            p.push(DVec3::from_array(*r), kind);
        }
        let (w, at_line) = sim::state::events::widest_hole(&p, sim::state::events::Dome { centre: c, radius, water_line: std::f64::consts::FRAC_PI_2, level: 0.03 }, f.meta.l0);
        let film = f.kind.iter().filter(|&&k| k == 2).count();
        let zs: Vec<f64> = f.position.iter().zip(&f.kind).filter(|(_, k)| **k == 2).map(|(r, _)| r[2]).collect();
        let vs: Vec<f64> = f.velocity.as_ref().map(|v| v.iter().zip(&f.kind).filter(|(_, k)| **k == 2).map(|(u, _)| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()).collect()).unwrap_or_default();
        if !zs.is_empty() {
            print!("[film z {:.1}..{:.1} mm, mean speed {:.2} m/s] ", zs.iter().cloned().fold(f64::INFINITY, f64::min) * 1e3, zs.iter().cloned().fold(0.0, f64::max) * 1e3, vs.iter().sum::<f64>() / vs.len().max(1) as f64);
        }
        let speed = last.map(|(t0, w0)| 0.5 * (w - w0) / (f.meta.time - t0)).unwrap_or(0.0);
        println!("t {:6.2} ms  widest hole {:6.2} mm  rim speed {:5.2} m/s  film {:5}  at water line {}", f.meta.time * 1e3, w * 1e3, speed, film, at_line);
        last = Some((f.meta.time, w));
    }
}
