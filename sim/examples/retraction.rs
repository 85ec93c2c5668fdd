//! Flat-film retraction against Taylor-Culick: `cargo run --release -p sim --example
//! retraction -- [h_film in m | paper] [nu] [dt] [layers]`.
use sim::cases::retraction;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let h = a.get(1).and_then(|s| s.parse::<f64>().ok());
    let nu = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-6);
    let dt = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(2.5e-5);
    let layers = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(2);
    let l0 = 1e-3;
    let spec = retraction::spec(l0, a.get(8).and_then(|s| s.parse().ok()).unwrap_or(0.06), layers, 0.005, h, nu, dt, 0.0727);
    let t0 = std::time::Instant::now();
    let r = retraction::run(spec, a.get(6).and_then(|s| s.parse().ok()).unwrap_or(0.0), a.get(9).and_then(|s| s.parse().ok()).unwrap_or(0.009), a.get(7).and_then(|s| s.parse().ok()).unwrap_or(0.020), a.get(5).and_then(|s| s.parse().ok()).unwrap_or(20_000)).unwrap();
    for i in (0..r.times.len()).step_by((r.times.len() / 20).max(1)) {
        println!("t {:.5} s  swept {:.3} mm  inner edge {:.3} mm", r.times[i], r.swept[i] * 1e3, r.inner[i] * 1e3);
    }
    println!(
        "h {:.2e} m: rim {:.3} m/s (by the {}), swept {:.3} m/s, inner edge {:.3} m/s, Taylor-Culick {:.3} m/s, ratios {:.3} / {:.3}, {} steps, {:.1} s",
        r.thickness,
        r.speed,
        if r.by_sweep { "swept radius" } else { "inner edge" },
        r.swept_speed,
        r.inner_speed,
        r.taylor_culick,
        r.swept_speed / r.taylor_culick,
        r.inner_speed / r.taylor_culick,
        r.steps,
        t0.elapsed().as_secs_f64()
    );
}
