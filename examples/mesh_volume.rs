//! Volume of cached meshes over time: `cargo run --release --example mesh_volume -- out/SCENE [every]`.
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let every: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(25);
    for k in (0..=300).step_by(every) {
        let p = std::path::Path::new(&a[1]).join(format!("meshes/frame_{k:06}.ply"));
        let Ok(f) = mesher::ply::read(&p) else { break };
        println!("frame {k:3} (t = {:.1} ms): volume {:.4e} m^3", k as f64 * 0.2, f.mesh.volume());
    }
}
