fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&a[1]).join("frames");
    for k in (0..=300).step_by(a.get(2).and_then(|s| s.parse().ok()).unwrap_or(2)) {
        let Ok(f) = sim::frame::read(&dir.join(format!("frame_{k:06}.h5"))) else { break };
        let film: Vec<usize> = (0..f.kind.len()).filter(|&i| f.kind[i] == 2).collect();
        let v = f.velocity.as_ref().unwrap();
        let sp = |i: usize| (v[i][0].powi(2) + v[i][1].powi(2) + v[i][2].powi(2)).sqrt();
        let rim: Vec<usize> = film.iter().copied().filter(|&i| f.film.as_ref().map_or(false, |m| m.rim[i])).collect();
        let intact: Vec<usize> = film.iter().copied().filter(|i| !rim.contains(i)).collect();
        let zs: Vec<String> = intact.iter().take(8).map(|&i| format!("({:.1},{:.1},{:.1} |{:.2}|)", f.position[i][0]*1e3, f.position[i][1]*1e3, f.position[i][2]*1e3, sp(i))).collect();
        let vmax = intact.iter().map(|&i| sp(i)).fold(0.0, f64::max);
        println!("t {:6.2} ms film {:4} rim {:3} intact max speed {:.3}  {}", f.meta.time*1e3, film.len(), rim.len(), vmax, if intact.len() < 12 { zs.join(" ") } else { String::new() });
    }
}
