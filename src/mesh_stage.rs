//! The mesh stage: the water surface of each cached frame, to PLY.

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use glam::Vec3;
use mesher::{ply, Mesh, MeshParams};
use sim::Kind;

use crate::budget;
use crate::cache::lookup;
use crate::stages::{summary, Ctx, Selection};

/// The mesher's weight of a particle of frame code `code`, or `None` to leave it out:
/// interior, free-surface and film water; air and walls only when the config asks for them
/// (for debugging).
pub fn surface_weight(code: u8, p: &MeshParams) -> Option<f32> {
    match code {
        c if c == Kind::Water as u8 || c == Kind::Surface as u8 => Some(1.0),
        c if c == Kind::Film as u8 => Some(p.film_weight as f32),
        c if c == Kind::Air as u8 && p.include_air => Some(1.0),
        c if c == Kind::Wall as u8 && p.include_wall => Some(1.0),
        _ => None,
    }
}

/// Whether frame `f`'s film is drawn as a sheet under `p`: a real film (its mass in the
/// frame) with `film_sheet` on.
pub fn sheet_drawn(f: &sim::output::frame::Frame, p: &MeshParams) -> bool {
    p.film_sheet && f.film.is_some()
}

/// The positions (m, single precision) and weights of the particles the mesher's density
/// field uses: a real film's rim particles are left to [`rim_thread`], and its other
/// particles to [`film_sheet`] where that draws them.
pub fn surface_particles(f: &sim::output::frame::Frame, p: &MeshParams) -> (Vec<Vec3>, Vec<f32>) {
    select_surface(&f.position, &f.kind, f.film.as_ref(), p)
}

/// [`surface_particles`] of particles at `position` (m) with kind codes `kind` and, for a
/// real film, its mass account `film` (a frame's, or a simulation's before any is written).
pub fn select_surface(position: &[[f64; 3]], kind: &[u8], film: Option<&sim::output::frame::FilmMass>, p: &MeshParams) -> (Vec<Vec3>, Vec<f32>) {
    let rim = |i: usize| film.is_some_and(|film| film.rim[i]);
    let sheet = p.film_sheet && film.is_some();
    position
        .iter()
        .zip(kind)
        .enumerate()
        .filter(|(i, (_, &k))| !rim(*i) && !(sheet && k == Kind::Film as u8))
        .filter_map(|(_, (x, &k))| surface_weight(k, p).map(|w| (Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32), w)))
        .unzip()
}

/// The sheet of a real film's particles (not its rim's) where `p` draws one
/// ([`mesher::sheet`]), with the film's thickness (m); `None` where it does not.
pub fn film_sheet(f: &sim::output::frame::Frame, p: &MeshParams, thickness: Option<f64>) -> Option<(Mesh, f64)> {
    let film = f.film.as_ref().filter(|_| sheet_drawn(f, p))?;
    let points: Vec<Vec3> = (0..f.position.len())
        .filter(|&i| f.kind[i] == Kind::Film as u8 && !film.rim[i])
        .map(|i| Vec3::from_array(f.position[i].map(|x| x as f32)))
        .collect();
    let l0 = f.meta.l0;
    Some((mesher::sheet::sheet(&points, (p.film_sheet_reach * l0) as f32, (p.film_sheet_fit * l0) as f32, (p.grid_spacing * l0) as f32), thickness.unwrap_or(l0)))
}

/// The positions (m) of the frame's wall particles, near which the mesher's smoothing
/// holds the surface ([`mesher::reconstruct_against`]); none where `p` meshes the walls.
pub fn walls(f: &sim::output::frame::Frame, p: &MeshParams) -> Vec<Vec3> {
    if p.include_wall {
        return Vec::new();
    }
    f.position.iter().zip(&f.kind).filter(|(_, &k)| k == Kind::Wall as u8).map(|(x, _)| Vec3::from_array(x.map(|v| v as f32))).collect()
}

/// Reach (in l0) of a rim particle's links to its neighbours along the rim.
const RIM_LINK: f64 = 4.0;

/// The thread of a real film's rim (see [`mesher::thread`]), its particles' volumes their
/// mass over the water's `density` (kg/m^3); empty without one.
pub fn rim_thread(f: &sim::output::frame::Frame, density: f64) -> Mesh {
    let Some(film) = &f.film else { return Mesh::default() };
    let (points, volumes): (Vec<Vec3>, Vec<f64>) = (0..f.position.len())
        .filter(|&i| film.rim[i])
        .map(|i| (Vec3::from_array(f.position[i].map(|x| x as f32)), film.mass[i] / density))
        .unzip();
    mesher::thread::thread(&points, &volumes, (RIM_LINK * f.meta.l0) as f32)
}

/// The frame's drops as spheres of their diameter ([`mesher::drops`]); empty without spray.
pub fn drop_spheres(f: &sim::output::frame::Frame) -> Mesh {
    let Some(d) = &f.drops else { return Mesh::default() };
    let centres: Vec<Vec3> = d.position.iter().map(|p| Vec3::from_array(p.map(|x| x as f32))).collect();
    let diameters: Vec<f32> = d.diameter.iter().map(|&x| x as f32).collect();
    mesher::drops::spheres(&centres, &diameters)
}

/// Whether the mesh of frame `k` is written under the current config.
pub fn up_to_date(ctx: &Ctx, k: usize) -> bool {
    let path = ctx.layout.mesh(k);
    path.exists()
        && ply::read_comments(&path).ok().and_then(|c| lookup(&c, "input_hash").map(|h| h == ctx.hashes.mesh(k))).unwrap_or(false)
}

/// What the mesh stage makes of one frame: the water's surface (with the rim's thread), the
/// film's sheet and its thickness (m) where one is drawn, the frame's time (s) and the
/// particles in the water's field.
pub struct Surfaces {
    pub water: Mesh,
    pub film: Option<(Mesh, f64)>,
    pub time: f64,
    pub particles: usize,
}

/// Reads frame `k` and reconstructs its water surface (and its film's sheet), once its
/// needs are checked against the machine's memory.
pub fn mesh_frame(ctx: &Ctx, k: usize) -> Result<Surfaces> {
    let path = ctx.layout.frame(k);
    let f = sim::output::frame::read(&path).map_err(|e| {
        anyhow::anyhow!(
            "{e}\n  to write frame {k} again, re-simulate up to it (the later frames are kept): `{} --until {}`",
            ctx.command("sim"),
            ctx.scene.frame_time(k)
        )
    })?;
    if f.meta.config_hash != ctx.hashes.sim {
        bail!("{} was simulated with other settings than the config's: run `{}`", path.display(), ctx.command("sim"));
    }
    surfaces(ctx, &f, &format!("frame {k}"))
}

/// The surfaces of frame `f` (`what` names it in an error): the water's at the walls with
/// the rim's thread and the drops, and the film's sheet.
pub fn surfaces(ctx: &Ctx, f: &sim::output::frame::Frame, what: &str) -> Result<Surfaces> {
    let (points, weights) = surface_particles(f, &ctx.cfg.mesh);
    let n = points.len();
    if let Some((lo, hi)) = bounds(&points) {
        let e = mesher::reconstruct::estimate(n as f64, lo, hi, f.meta.l0, &ctx.cfg.mesh);
        let what = format!("meshing {what} ({n} particles over {:.3} x {:.3} x {:.3} m, {} grid cells)", hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], budget::count(e.cells));
        budget::check_mesh_estimate(&ctx.cfg.limits, &what, &e)?;
    }
    let (mut water, film) = water_and_film(f, &points, &weights, &ctx.cfg.mesh, ctx.scene.film.as_ref().and_then(|s| s.thickness()));
    mesher::thread::append(&mut water, rim_thread(f, ctx.scene.physics.density));
    mesher::thread::append(&mut water, drop_spheres(f));
    Ok(Surfaces { water, film, time: f.meta.time, particles: n })
}

/// The water's surface of the particles `points` with `weights` ([`surface_particles`]),
/// held at the frame's walls, and the film's sheet where `p` draws one ([`film_sheet`]),
/// made side by side: the sheet's serial steps run beside the surface's parallel ones.
pub fn water_and_film(f: &sim::output::frame::Frame, points: &[Vec3], weights: &[f32], p: &MeshParams, thickness: Option<f64>) -> (Mesh, Option<(Mesh, f64)>) {
    rayon::join(|| mesher::reconstruct_against(points, weights, &walls(f, p), f.meta.l0, p), || film_sheet(f, p, thickness))
}

/// The corners (m) of the box around `points`.
fn bounds(points: &[Vec3]) -> Option<([f64; 3], [f64; 3])> {
    let first = *points.first()?;
    let (lo, hi) = points.iter().fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    Some((lo.as_dvec3().to_array(), hi.as_dvec3().to_array()))
}

/// Meshes the frames of `sel` (all written frames by default). With `skip_current`,
/// frames whose mesh is up to date are left alone.
pub fn run(ctx: &Ctx, sel: &Selection, skip_current: bool) -> Result<String> {
    let frames = ctx.select(sel, ctx.frames_available()?)?;
    let dir = ctx.layout.meshes_dir();
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    let bar = ctx.rep.bar("mesh", frames.len() as u64, "frames");
    let t0 = Instant::now();
    let (mut done, mut skipped, mut triangles) = (0usize, 0usize, 0usize);
    for k in frames {
        if skip_current && up_to_date(ctx, k) {
            skipped += 1;
            bar.inc(1);
            continue;
        }
        let Surfaces { water: mesh, film, time, particles: n } = mesh_frame(ctx, k)?;
        // The film's sheet first: the water's mesh, written last, marks the frame done.
        let film_path = ctx.layout.film_mesh(k);
        match &film {
            Some((sheet, thickness)) if !sheet.triangles.is_empty() => write_mesh(ctx, &film_path, sheet, k, time, Some(*thickness))?,
            _ if film_path.exists() => std::fs::remove_file(&film_path).with_context(|| format!("cannot remove the stale {}", film_path.display()))?,
            _ => {}
        }
        write_mesh(ctx, &ctx.layout.mesh(k), &mesh, k, time, None)?;
        triangles += mesh.triangles.len();
        done += 1;
        bar.set_message(format!("{} triangles from {n} particles", mesh.triangles.len()));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let mean = triangles.checked_div(done).unwrap_or(0);
    Ok(summary("mesh", done, "frames", skipped, wall, &format!("; {mean} triangles per frame on average")))
}

/// Writes a mesh of frame `k` with its header comments; a film's sheet also names its
/// thickness (`film_thickness`, m), which the renderer and other readers take it at.
fn write_mesh(ctx: &Ctx, path: &Path, mesh: &Mesh, k: usize, time: f64, film_thickness: Option<f64>) -> Result<()> {
    let mut comments = vec![
        ("input_hash", ctx.hashes.mesh(k)),
        ("frame", k.to_string()),
        ("time", format!("{time}")),
        ("scene", ctx.name.to_string()),
        ("units", "m".into()),
    ];
    if let Some(h) = film_thickness {
        comments.push(("film_thickness", format!("{h}")));
        comments.push(("surface", "the mid-surface of a thin film of thickness film_thickness (m); open, not a solid".into()));
    }
    ply::write(path, mesh, &comments)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::output::frame::{FilmMass, Frame, FrameMeta};

    /// A pool 20 x 20 x 4 l0 under a dome of film particles (lattice sites within half a
    /// spacing of a sphere of 8 l0 about the pool's top), some of them rim.
    fn frame(with_mass: bool) -> Frame {
        let l0 = 1e-3;
        let (mut position, mut kind) = (Vec::new(), Vec::new());
        let c = [0.0, 0.0, 4e-3];
        for k in 0..14 {
            for j in -10..10 {
                for i in -10..10 {
                    let x = [(i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0, (k as f64 + 0.5) * l0];
                    let d = ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt();
                    if k < 4 {
                        position.push(x);
                        kind.push(if k == 3 { Kind::Surface as u8 } else { Kind::Water as u8 });
                    } else if (d - 8e-3).abs() <= 0.5e-3 {
                        position.push(x);
                        kind.push(Kind::Film as u8);
                    }
                }
            }
        }
        let n = position.len();
        let film = with_mass.then(|| FilmMass {
            mass: kind.iter().map(|&k| if k == Kind::Film as u8 { 2e-8 } else { 0.0 }).collect(),
            rim: (0..n).map(|i| kind[i] == Kind::Film as u8 && position[i][0] > 6e-3).collect(),
        });
        let meta = FrameMeta { time: 0.0, step: 0, l0, scene: "t".into(), config_hash: String::new(), version: String::new() };
        Frame { meta, position, velocity: None, pressure: None, kind, id: (0..n as u32).collect(), film, drops: None }
    }

    /// With `film_sheet`, a real film's particles leave the water's field for their sheet
    /// (open, over the dome, at the film's thickness), its rim for the thread; a film
    /// without mass (the paper's, water a particle thick) stays in the field.
    #[test]
    fn a_real_film_is_drawn_as_a_sheet_apart_from_the_water() {
        let p = MeshParams { film_sheet: true, ..Default::default() };
        let f = frame(true);
        let water = f.kind.iter().filter(|&&k| k <= Kind::Surface as u8).count();
        let (points, _) = surface_particles(&f, &p);
        assert_eq!(points.len(), water, "the water's field holds the water alone");
        let (sheet, h) = film_sheet(&f, &p, Some(4.5e-5)).expect("a sheet");
        assert_eq!(h, 4.5e-5);
        assert!(sheet.triangles.len() > 100 && sheet.open_edges() > 0);
        let top = sheet.positions.iter().fold(f32::MIN, |m, x| m.max(x.z));
        assert!((top - 12e-3).abs() < 0.6e-3, "the sheet's top at {top} m, the dome's at 12 mm");
        // The rim's side (x > 6 mm) is left to the thread.
        assert!(sheet.positions.iter().all(|x| x.x < 7.6e-3), "the sheet reaches over the rim");

        let off = MeshParams { film_sheet: false, ..Default::default() };
        assert!(film_sheet(&f, &off, Some(4.5e-5)).is_none());
        let rim = f.film.as_ref().unwrap().rim.iter().filter(|&&r| r).count();
        assert_eq!(surface_particles(&f, &off).0.len(), f.kind.len() - rim);
        let paper = frame(false);
        assert!(film_sheet(&paper, &p, None).is_none());
        assert_eq!(surface_particles(&paper, &p).0.len(), paper.kind.len());
    }
}
