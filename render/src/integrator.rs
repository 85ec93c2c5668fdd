//! Radiance along camera rays: a path tracer for a specular dielectric water surface over a
//! checker floor, before a checker backdrop, under a studio sky.
//!
//! At a water hit the path continues by reflection with the Fresnel probability and by
//! refraction otherwise (total internal reflection when Snell's law has no solution), so
//! the estimator stays unbiased with one branch per bounce (at the first `split_depth`
//! hits both branches are traced and weighted instead); segments that run inside the
//! water are attenuated by Beer-Lambert absorption `exp(-sigma t)`. The floor, the backdrop
//! and the sky end a path: floor and backdrop are diffuse checkers lit uniformly, the sky a
//! vertical gradient.
//! After `max_depth` bounces Russian roulette ends paths with probability `1 - throughput`.

use glam::Vec3;

use crate::sampling::PixelSampler;
use crate::scattering::{fresnel_dielectric, reflect, refract, thin_film};
use crate::scene::{Hit, RenderScene};
use crate::RenderParams;

/// Where a path goes on from a water hit: `(origin, direction)` of the reflected and the
/// refracted ray (`None` under total internal reflection), the Fresnel reflectance, and the
/// transmittance of the segment that ended there.
struct Scatter {
    reflected: (Vec3, Vec3),
    refracted: Option<(Vec3, Vec3)>,
    fresnel: f32,
    attenuation: Vec3,
}

fn scatter(scene: &RenderScene, params: &RenderParams, dir: Vec3, t: f32, point: Vec3, geometric: Vec3, shading: Vec3) -> Scatter {
    // The ray meets the surface from inside when it runs along the outward normal.
    let inside = dir.dot(geometric) > 0.0;
    let attenuation = if inside { (-Vec3::from(params.absorption) * t).exp() } else { Vec3::ONE };
    let (ng, mut ns) = if inside { (-geometric, -shading) } else { (geometric, shading) };
    if ns.dot(ng) <= 0.0 {
        ns = ng;
    }
    let wo = -dir;
    let eta = if inside { 1.0 / params.ior } else { params.ior };
    let fresnel = fresnel_dielectric(wo.dot(ns).max(1e-6), eta);
    // Keep each new direction on the geometric side it was meant for.
    let on_side = |d: Vec3, side: Vec3| {
        if d.dot(side) <= 0.0 {
            (point + ng * scene.epsilon, reflect(wo, ng))
        } else {
            (point + side * scene.epsilon, d)
        }
    };
    let reflected = on_side(reflect(wo, ns), ng);
    let refracted = refract(wo, ns, eta).map(|wt| on_side(wt, -ng));
    Scatter { reflected, refracted, fresnel: if refracted.is_some() { fresnel } else { 1.0 }, attenuation }
}

/// What one camera ray brings back: the radiance (linear RGB), the denoiser's albedo guide,
/// the first hit's shading normal, and the rays traced.
#[derive(Debug, Default, Clone, Copy)]
pub struct PathSample {
    pub radiance: Vec3,
    /// The denoiser's albedo guide ([`crate::denoise`]): the albedo of the first diffuse
    /// surface seen through the water, times the water's transmittance on the way (see
    /// [`radiance`]); the backlight's and the sky's radiance clamped to [0, 1] where the
    /// guide ends there.
    pub albedo: Vec3,
    /// Shading normal at the first hit (zero for the sky).
    pub normal: Vec3,
    pub rays: u32,
}

/// Radiance (linear RGB) arriving at `origin` from direction `dir`, with the denoiser's
/// guides. At the first `split_depth` water hits both the reflected and the refracted ray
/// are followed, weighted by the Fresnel reflectance (the main source of noise in a water
/// render is the choice between them); deeper, one is chosen at random with that
/// probability: `first_choice` for the first hit (a stratified number over the pixel's
/// samples, [`crate::sampling::PixelPattern`]), `rng` deeper.
///
/// The guides follow the recommendation for delta surfaces (OIDN's documentation: the
/// albedo and normal of the first diffuse bounce): the albedo is that of the first floor,
/// backdrop or sky reached by always taking the transmitted branch (the reflected one under
/// total internal reflection), so the refracted checker's edges guide the filter, through
/// at most [`GUIDE_CROSSINGS`] water surfaces (white beyond, the water's own); the
/// normal is the first water hit's, which carries the surface's shape. The guide path is
/// the sampled one while that took the transmitted branch at every hit, and costs no ray;
/// where the sample reflects instead, the guide path is finished on its own, so the guide
/// does not depend on the random choices (a noisy guide would be kept as detail).
pub fn radiance(
    scene: &RenderScene,
    params: &RenderParams,
    origin: Vec3,
    dir: Vec3,
    first_choice: f32,
    rng: &mut PixelSampler,
) -> PathSample {
    trace(scene, params, origin, dir, Some(first_choice), rng, 0)
}

/// What a path ends on: its radiance, and its albedo and normal as a guide.
fn terminal(scene: &RenderScene, dir: Vec3, hit: &Hit) -> Option<(Vec3, Vec3, Vec3)> {
    match *hit {
        Hit::Sky => {
            let l = scene.sky(dir);
            Some((l, l, Vec3::ZERO))
        }
        Hit::Floor { point } => Some((scene.floor(point), scene.floor_albedo(point), Vec3::Z)),
        Hit::Backdrop { point } => Some((
            scene.backdrop(point),
            scene.backdrop_albedo(point),
            Vec3::NEG_Y,
        )),
        Hit::Water { .. } | Hit::Film { .. } => None,
    }
}

/// Hits before which a film's reflected and transmitted branches are both traced (the
/// camera ray's, and the next one's); deeper, one is chosen at random.
const FILM_SPLIT_DEPTH: u32 = 2;

/// A thin film's slab at a hit from direction `dir`: the normal on the ray's side and the
/// slab's reflectance per channel ([`thin_film`]).
fn film_slab(params: &RenderParams, dir: Vec3, normal: Vec3, thickness: f32) -> (Vec3, Vec3) {
    let n = if normal.dot(dir) < 0.0 { normal } else { -normal };
    (n, thin_film((-dir).dot(n), params.ior, thickness))
}

/// The water surfaces the albedo guide looks through: into one body of water and out of it
/// (the floor seen through the pool). Beyond that the view is a tangle of refractions (the
/// two faces of a thin film on either side of a cap, say) whose albedo changes within a
/// pixel; a guide that noisy would be kept as detail, and the water's own guide, white, is
/// used instead.
const GUIDE_CROSSINGS: u32 = 2;

/// The albedo guide of the path from `origin` along `dir`, after `crossed` water hits, that
/// takes the transmitted branch at every water hit (the reflected one under total internal
/// reflection): the first diffuse albedo times the transmittance (`transmittance` so far),
/// or white beyond
/// [`GUIDE_CROSSINGS`] hits. `rays` counts the rays it traces.
fn guide_albedo(
    scene: &RenderScene,
    params: &RenderParams,
    mut origin: Vec3,
    mut dir: Vec3,
    mut crossed: u32,
    mut transmittance: Vec3,
    rays: &mut u32,
) -> Vec3 {
    while crossed <= GUIDE_CROSSINGS {
        crossed += 1;
        *rays += 1;
        let hit = scene.intersect(origin, dir);
        if let Some((_, albedo, _)) = terminal(scene, dir, &hit) {
            return transmittance * albedo;
        }
        if let Hit::Film { point, normal, thickness } = hit {
            // Through the slab, dimmed by what it reflects.
            let (_, r) = film_slab(params, dir, normal, thickness);
            transmittance *= Vec3::ONE - r;
            origin = point + dir * scene.epsilon;
            continue;
        }
        let Hit::Water { t, point, geometric, shading } = hit else { unreachable!("terminal() took every other hit") };
        let s = scatter(scene, params, dir, t, point, geometric, shading);
        transmittance *= s.attenuation;
        (origin, dir) = s.refracted.unwrap_or(s.reflected);
    }
    Vec3::ONE
}

fn trace(
    scene: &RenderScene,
    params: &RenderParams,
    mut origin: Vec3,
    mut dir: Vec3,
    mut first_choice: Option<f32>,
    rng: &mut PixelSampler,
    start: u32,
) -> PathSample {
    let mut throughput = Vec3::ONE;
    let mut depth = start;
    let mut rays = 0u32;
    // The first water hit's shading normal; the albedo guide once the path has left the
    // guide path, and the transmittance along the guide path while it has not.
    let mut normal = None;
    let mut albedo = None;
    let mut transmittance = Vec3::ONE;
    loop {
        rays += 1;
        let hit = scene.intersect(origin, dir);
        if let Some((l, a, n)) = terminal(scene, dir, &hit) {
            let albedo = albedo
                .unwrap_or(transmittance * a)
                .clamp(Vec3::ZERO, Vec3::ONE);
            return PathSample {
                radiance: throughput * l,
                albedo,
                normal: normal.unwrap_or(n),
                rays,
            };
        }
        if let Hit::Film { point, normal: n_film, thickness } = hit {
            // A thin slab: reflected with its reflectance, else on in the same direction
            // (its two refractions cancel), the choice weighted by the channels' mean.
            normal.get_or_insert(n_film);
            let (n, r) = film_slab(params, dir, n_film, thickness);
            if depth < FILM_SPLIT_DEPTH {
                // Both branches, weighted: the film's faint, angle-dependent reflection
                // without the noise of choosing between them.
                let rf = trace(scene, params, point + n * scene.epsilon, reflect(-dir, n), None, rng, depth + 1);
                let tr = trace(scene, params, point + dir * scene.epsilon, dir, first_choice, rng, depth + 1);
                return PathSample {
                    radiance: throughput * (r * rf.radiance + (Vec3::ONE - r) * tr.radiance),
                    albedo: albedo.unwrap_or(transmittance * (Vec3::ONE - r) * tr.albedo).clamp(Vec3::ZERO, Vec3::ONE),
                    normal: normal.unwrap_or(n_film),
                    rays: rays + rf.rays + tr.rays,
                };
            }
            let p = (r.element_sum() / 3.0).clamp(1e-4, 1.0 - 1e-4);
            let u = first_choice.take().unwrap_or_else(|| rng.uniform());
            if u < p {
                if albedo.is_none() {
                    albedo = Some(guide_albedo(scene, params, point + dir * scene.epsilon, dir, depth + 1, transmittance * (Vec3::ONE - r), &mut rays));
                }
                throughput *= r / p;
                (origin, dir) = (point + n * scene.epsilon, reflect(-dir, n));
            } else {
                throughput *= (Vec3::ONE - r) / (1.0 - p);
                transmittance *= Vec3::ONE - r;
                origin = point + dir * scene.epsilon;
            }
            depth += 1;
            if depth >= params.max_depth {
                let q = throughput.max_element().min(0.95);
                if rng.uniform() >= q {
                    return dead(albedo.unwrap_or(Vec3::ONE), normal.unwrap_or(n_film), rays);
                }
                throughput /= q;
            }
            if depth >= 4 * params.max_depth + 64 {
                return dead(albedo.unwrap_or(Vec3::ONE), normal.unwrap_or(n_film), rays);
            }
            continue;
        }
        let Hit::Water { t, point, geometric, shading } = hit else { unreachable!("terminal() took every other hit") };
        let normal = *normal.get_or_insert(shading);
        let s = scatter(scene, params, dir, t, point, geometric, shading);
        throughput *= s.attenuation;
        transmittance *= s.attenuation;
        if depth < params.split_depth {
            if let Some((o_t, d_t)) = s.refracted {
                let r = trace(
                    scene,
                    params,
                    s.reflected.0,
                    s.reflected.1,
                    None,
                    rng,
                    depth + 1,
                );
                let t = trace(scene, params, o_t, d_t, None, rng, depth + 1);
                return PathSample {
                    radiance: throughput
                        * (r.radiance * s.fresnel + t.radiance * (1.0 - s.fresnel)),
                    albedo: albedo
                        .unwrap_or(transmittance * t.albedo)
                        .clamp(Vec3::ZERO, Vec3::ONE),
                    normal,
                    rays: rays + r.rays + t.rays,
                };
            }
        }
        let u = first_choice.take().unwrap_or_else(|| rng.uniform());
        (origin, dir) = match s.refracted {
            Some(r) if u >= s.fresnel => r,
            Some((o_t, d_t)) => {
                if albedo.is_none() {
                    albedo = Some(guide_albedo(
                        scene,
                        params,
                        o_t,
                        d_t,
                        depth + 1,
                        transmittance,
                        &mut rays,
                    ));
                }
                s.reflected
            }
            None => s.reflected,
        };
        depth += 1;
        if depth > GUIDE_CROSSINGS && albedo.is_none() {
            albedo = Some(Vec3::ONE);
        }
        if depth >= params.max_depth {
            let q = throughput.max_element().min(0.95);
            if rng.uniform() >= q {
                return dead(albedo.unwrap_or(Vec3::ONE), normal, rays);
            }
            throughput /= q;
        }
        if depth >= 4 * params.max_depth + 64 {
            return dead(albedo.unwrap_or(Vec3::ONE), normal, rays);
        }
    }
}

/// A path ended without light: its guides are what it had gathered.
fn dead(albedo: Vec3, normal: Vec3, rays: u32) -> PathSample {
    PathSample {
        radiance: Vec3::ZERO,
        albedo: albedo.clamp(Vec3::ZERO, Vec3::ONE),
        normal,
        rays,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Stage;

    /// The albedo guide is the floor's seen through the water, whichever branch the sample
    /// takes at the surface: a reflected and a refracted sample of one ray share it.
    /// Horizontal squares of water surface (normal up) at heights `zs` (m), 0.1 m wide.
    fn sheets(zs: &[f32]) -> mesher::Mesh {
        let a = 0.05;
        let mut mesh = mesher::Mesh {
            positions: Vec::new(),
            normals: Vec::new(),
            triangles: Vec::new(),
        };
        for &z in zs {
            let k = mesh.positions.len() as u32;
            mesh.positions.extend([
                Vec3::new(-a, -a, z),
                Vec3::new(a, -a, z),
                Vec3::new(a, a, z),
                Vec3::new(-a, a, z),
            ]);
            mesh.normals.extend([Vec3::Z; 4]);
            mesh.triangles
                .extend([[k, k + 1, k + 2], [k, k + 2, k + 3]]);
        }
        mesh
    }

    /// Through more than [`GUIDE_CROSSINGS`] surfaces the albedo guide is white, for
    /// either branch at the first surface.
    #[test]
    fn albedo_guide_is_white_through_many_surfaces() {
        let mesh = sheets(&[0.03, 0.02, 0.01]);
        let params = RenderParams::default();
        let env = params.environment().unwrap();
        let scene = RenderScene::new(&mesh, &Stage::default(), &params, &env).unwrap();
        let (origin, dir) = (Vec3::new(0.013, 0.007, 0.08), Vec3::NEG_Z);
        let mut rng = PixelSampler::new(0, 0, 0);
        for choice in [0.0, 0.999] {
            let s = radiance(&scene, &params, origin, dir, choice, &mut rng);
            assert_eq!(s.albedo, Vec3::ONE, "first choice {choice}");
        }
    }

    #[test]
    fn albedo_guide_is_the_refracted_floor_for_either_branch() {
        let mesh = sheets(&[0.03]);
        let params = RenderParams::default();
        let env = params.environment().unwrap();
        let stage = Stage::default();
        let scene = RenderScene::new(&mesh, &stage, &params, &env).unwrap();
        let (origin, dir) = (Vec3::new(0.013, 0.007, 0.08), Vec3::NEG_Z);
        // Embree's geometric normal has the winding's orientation: (b - a) x (c - a).
        let Hit::Water { geometric, .. } = scene.intersect(origin, dir) else {
            panic!("missed the water")
        };
        assert!(geometric.distance(Vec3::Z) < 1e-6, "{geometric}");
        let mut rng = PixelSampler::new(0, 0, 0);
        let reflected = radiance(&scene, &params, origin, dir, 0.0, &mut rng);
        let refracted = radiance(&scene, &params, origin, dir, 0.999, &mut rng);
        let floor = scene.floor_albedo(Vec3::new(origin.x, origin.y, 0.0));
        assert!(
            (reflected.radiance - refracted.radiance).length() > 0.1,
            "the two samples took the same branch"
        );
        assert!(floor.distance(Vec3::ONE) > 0.1);
        assert!(
            refracted.albedo.distance(floor) < 1e-5,
            "{} against {floor}",
            refracted.albedo
        );
        assert!(
            reflected.albedo.distance(floor) < 1e-5,
            "{} against {floor}",
            reflected.albedo
        );
        assert_eq!((reflected.normal, refracted.normal), (Vec3::Z, Vec3::Z));
        assert_eq!((reflected.rays, refracted.rays), (3, 2));
    }

    /// A horizontal film over the floor, seen straight down: the floor comes through dimmed
    /// by the slab's reflectance at normal incidence, and the sky reflected adds that
    /// reflectance of its own radiance; a film too thin to reflect (1 nm, the black film)
    /// passes the floor whole. No random choice is made (both branches are traced).
    #[test]
    fn a_thin_film_passes_the_floor_dimmed_by_its_reflectance() {
        let sheet = sheets(&[0.03]);
        let water = mesher::Mesh::default();
        let params = RenderParams::default();
        let env = params.environment().unwrap();
        let stage = Stage::default();
        let (origin, dir) = (Vec3::new(0.013, 0.007, 0.08), Vec3::NEG_Z);
        for thickness in [45e-6f32, 1e-9] {
            let film = crate::scene::FilmSheet { mesh: &sheet, thickness };
            let scene = RenderScene::with_film(&water, Some(film), &stage, &params, &env).unwrap();
            assert!(matches!(scene.intersect(origin, dir), Hit::Film { .. }));
            let r = thin_film(1.0, params.ior, thickness);
            let floor = scene.floor(Vec3::new(origin.x, origin.y, 0.0));
            let sky = scene.sky(Vec3::Z);
            let mut rng = PixelSampler::new(0, 0, 0);
            let s = radiance(&scene, &params, origin, dir, 0.5, &mut rng);
            let expected = floor * (Vec3::ONE - r) + sky * r;
            assert!(s.radiance.distance(expected) < 1e-5, "{thickness} m: {} against {expected}", s.radiance);
            assert!(s.albedo.distance(scene.floor_albedo(Vec3::new(origin.x, origin.y, 0.0)) * (Vec3::ONE - r)) < 1e-5);
        }
    }
}
