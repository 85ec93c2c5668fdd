//! Compares two runs' frames bit for bit: every `frame_NNNNNN.h5` of folder A against the
//! frame of the same name in folder B (positions, velocities, pressures, kinds, ids and the
//! time). Prints the first difference of each frame that differs and exits 1 if any does.
//!
//! `cargo run --release -p sim --example frame_diff -- OUT_A/scene/frames OUT_B/scene/frames`

use std::path::PathBuf;
use std::process::ExitCode;

use sim::output::frame;

fn main() -> ExitCode {
    let args: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let [a, b] = &args[..] else {
        eprintln!("usage: frame_diff FRAMES_A FRAMES_B");
        return ExitCode::from(2);
    };
    let mut names: Vec<_> = match std::fs::read_dir(a) {
        Ok(d) => d.filter_map(|e| e.ok()).map(|e| e.file_name()).filter(|n| { let n = n.to_string_lossy(); n.starts_with("frame_") && n.ends_with(".h5") }).collect(),
        Err(e) => {
            eprintln!("cannot read {}: {e}", a.display());
            return ExitCode::from(2);
        }
    };
    names.sort();
    let (mut same, mut differ) = (0, 0);
    for name in &names {
        let (fa, fb) = match (frame::read(&a.join(name)), frame::read(&b.join(name))) {
            (Ok(x), Ok(y)) => (x, y),
            (Err(e), _) | (_, Err(e)) => {
                eprintln!("{}: {e}", name.to_string_lossy());
                differ += 1;
                continue;
            }
        };
        let why = first_difference(&fa, &fb);
        match why {
            None => same += 1,
            Some(w) => {
                differ += 1;
                println!("{}: {w}", name.to_string_lossy());
            }
        }
    }
    println!("{same} frames identical, {differ} differ (of {} in {})", names.len(), a.display());
    if differ == 0 && !names.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}

/// The first field in which the two frames differ, with the largest difference there.
fn first_difference(a: &frame::Frame, b: &frame::Frame) -> Option<String> {
    if a.meta.time.to_bits() != b.meta.time.to_bits() {
        return Some(format!("time {} vs {}", a.meta.time, b.meta.time));
    }
    if a.position.len() != b.position.len() {
        return Some(format!("{} vs {} particles", a.position.len(), b.position.len()));
    }
    if a.kind != b.kind || a.id != b.id {
        return Some("kinds or ids differ".into());
    }
    let bits3 = |x: &[[f64; 3]]| x.iter().flat_map(|v| v.map(f64::to_bits)).collect::<Vec<u64>>();
    let diff3 = |x: &[[f64; 3]], y: &[[f64; 3]]| x.iter().zip(y).flat_map(|(u, v)| (0..3).map(move |k| (u[k] - v[k]).abs())).fold(0.0, f64::max);
    if bits3(&a.position) != bits3(&b.position) {
        return Some(format!("positions differ by up to {:.3e} m", diff3(&a.position, &b.position)));
    }
    match (&a.velocity, &b.velocity) {
        (Some(x), Some(y)) if bits3(x) != bits3(y) => return Some(format!("velocities differ by up to {:.3e} m/s", diff3(x, y))),
        (Some(_), None) | (None, Some(_)) => return Some("one frame has no velocities".into()),
        _ => {}
    }
    match (&a.pressure, &b.pressure) {
        (Some(x), Some(y)) if x.iter().zip(y).any(|(p, q)| p.to_bits() != q.to_bits()) => {
            let d = x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            Some(format!("pressures differ by up to {d:.3e} Pa"))
        }
        (Some(_), None) | (None, Some(_)) => Some("one frame has no pressures".into()),
        _ => None,
    }
}
