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
use crate::scattering::{fresnel_dielectric, reflect, refract};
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
    /// The denoiser's albedo guide ([`crate::denoise`]) at the first hit: white on the
    /// water (a delta dielectric), the checker's albedo on the floor, the backlight's and
    /// the sky's radiance clamped to [0, 1].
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
/// samples, [`crate::sampling::PixelPattern`]), `rng` deeper. The guides are the first
/// hit's: they cost no ray of their own.
pub fn radiance(scene: &RenderScene, params: &RenderParams, origin: Vec3, dir: Vec3, first_choice: f32, rng: &mut PixelSampler) -> PathSample {
    trace(scene, params, origin, dir, Some(first_choice), rng, 0)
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
    // The first hit's guides: (albedo, normal).
    let mut guide = None;
    let end = |throughput: Vec3, l: Vec3, first: (Vec3, Vec3), guide: Option<(Vec3, Vec3)>, rays: u32| {
        let (albedo, normal) = guide.unwrap_or(first);
        PathSample { radiance: throughput * l, albedo: albedo.clamp(Vec3::ZERO, Vec3::ONE), normal, rays }
    };
    loop {
        rays += 1;
        match scene.intersect(origin, dir) {
            Hit::Sky => {
                let l = scene.sky(dir);
                return end(throughput, l, (l, Vec3::ZERO), guide, rays);
            }
            Hit::Floor { point } => return end(throughput, scene.floor(point), (scene.floor_albedo(point), Vec3::Z), guide, rays),
            Hit::Backdrop { point } => {
                let l = scene.backdrop(point);
                return end(throughput, l, (scene.backdrop_albedo(point), Vec3::NEG_Y), guide, rays);
            }
            Hit::Water { t, point, geometric, shading } => {
                let (albedo, normal) = *guide.get_or_insert((Vec3::ONE, shading));
                let s = scatter(scene, params, dir, t, point, geometric, shading);
                throughput *= s.attenuation;
                if depth < params.split_depth {
                    if let Some((o_t, d_t)) = s.refracted {
                        let r = trace(scene, params, s.reflected.0, s.reflected.1, None, rng, depth + 1);
                        let t = trace(scene, params, o_t, d_t, None, rng, depth + 1);
                        return PathSample {
                            radiance: throughput * (r.radiance * s.fresnel + t.radiance * (1.0 - s.fresnel)),
                            albedo,
                            normal,
                            rays: rays + r.rays + t.rays,
                        };
                    }
                }
                let u = first_choice.take().unwrap_or_else(|| rng.uniform());
                (origin, dir) = match s.refracted {
                    Some(r) if u >= s.fresnel => r,
                    _ => s.reflected,
                };
            }
        }
        depth += 1;
        let dead = |guide: Option<(Vec3, Vec3)>| {
            let (albedo, normal) = guide.unwrap_or((Vec3::ZERO, Vec3::ZERO));
            PathSample { radiance: Vec3::ZERO, albedo, normal, rays }
        };
        if depth >= params.max_depth {
            let q = throughput.max_element().min(0.95);
            if rng.uniform() >= q {
                return dead(guide);
            }
            throughput /= q;
        }
        if depth >= 4 * params.max_depth + 64 {
            return dead(guide);
        }
    }
}
