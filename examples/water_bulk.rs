//! The water's bulk over a bubble scene's cached frames: count, mean height, and the
//! particles per l0^3 in a probe box away from walls, bubble and surface:
//! `cargo run --release --example water_bulk -- out/bubble [step]`.
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&a[1]).join("frames");
    let every: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(25);
    for k in (0..=300).step_by(every) {
        let Ok(f) = sim::output::frame::read(&dir.join(format!("frame_{k:06}.h5"))) else { break };
        let l0 = f.meta.l0;
        let water: Vec<[f64; 3]> = f.position.iter().zip(&f.kind).filter(|(_, k)| **k <= 1).map(|(r, _)| *r).collect();
        let n = water.len() as f64;
        let mean_z = water.iter().map(|r| r[2]).sum::<f64>() / n;
        let top = water.iter().map(|r| r[2]).fold(0.0, f64::max);
        // Probe boxes: the bulk under the bubble's cavity (z 3..15 mm), and the corner column.
        let count = |x0: f64, x1: f64, z0: f64, z1: f64| water.iter().filter(|r| r[0] > x0 && r[0] < x1 && r[1] > x0 && r[1] < x1 && r[2] > z0 && r[2] < z1).count() as f64 / ((x1 - x0) * (x1 - x0) * (z1 - z0) / l0.powi(3));
        let bulk = count(0.015, 0.035, 0.003, 0.015);
        // Mean height of the surface particles in the tank's corners (outside 1.5 R of the axis).
        let surf: Vec<f64> = f.position.iter().zip(&f.kind).filter(|(r, k)| **k == 1 && ((r[0] - 0.025).powi(2) + (r[1] - 0.025).powi(2)).sqrt() > 0.016 && r[2] > 0.02).map(|(r, _)| r[2]).collect();
        let level = surf.iter().sum::<f64>() / surf.len().max(1) as f64;
        println!("t {:6.2} ms  water {:6}  mean z {:.3} mm  top {:.1} mm  bulk {:.4} per l0^3  far surface {:.3} mm ({} particles)", f.meta.time * 1e3, water.len(), mean_z * 1e3, top * 1e3, bulk, level * 1e3, surf.len());
    }
}
