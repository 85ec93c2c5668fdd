//! Radiance along camera rays: a path tracer for a specular dielectric water surface over a
//! checker floor, before a checker backdrop, under a studio sky.
//!
//! At a water hit the path continues by reflection with the Fresnel probability and by
//! refraction otherwise (total internal reflection when Snell's law has no solution), so
//! the estimator stays unbiased with one branch per bounce; segments that run inside the
//! water are attenuated by Beer-Lambert absorption `exp(-sigma t)`. The floor, the backdrop
//! and the sky end a path: floor and backdrop are diffuse checkers lit uniformly, the sky a
//! vertical gradient.
//! After `max_depth` bounces Russian roulette ends paths with probability `1 - throughput`.

use glam::Vec3;

use crate::sampling::PixelSampler;
use crate::scattering::{fresnel_dielectric, reflect, refract};
use crate::scene::{Hit, RenderScene};
use crate::RenderParams;

/// Radiance (linear RGB) arriving at `origin` from direction `dir`, and the number of rays
/// traced for it.
pub fn radiance(scene: &RenderScene, params: &RenderParams, mut origin: Vec3, mut dir: Vec3, rng: &mut PixelSampler) -> (Vec3, u32) {
    let sigma = Vec3::from(params.absorption);
    let mut throughput = Vec3::ONE;
    let mut depth = 0u32;
    loop {
        let rays = depth + 1;
        match scene.intersect(origin, dir) {
            Hit::Sky => return (throughput * scene.sky(dir), rays),
            Hit::Floor { point } => return (throughput * scene.floor(point), rays),
            Hit::Backdrop { point } => return (throughput * scene.backdrop(point), rays),
            Hit::Water { t, point, geometric, shading } => {
                // The ray meets the surface from inside when it runs along the outward normal.
                let inside = dir.dot(geometric) > 0.0;
                if inside {
                    throughput *= (-sigma * t).exp();
                }
                let (ng, mut ns) = if inside { (-geometric, -shading) } else { (geometric, shading) };
                if ns.dot(ng) <= 0.0 {
                    ns = ng;
                }
                let wo = -dir;
                let eta = if inside { 1.0 / params.ior } else { params.ior };
                let f = fresnel_dielectric(wo.dot(ns).max(1e-6), eta);
                let (next, side) = if rng.next() < f {
                    (reflect(wo, ns), ng)
                } else {
                    match refract(wo, ns, eta) {
                        Some(wt) => (wt, -ng),
                        None => (reflect(wo, ns), ng),
                    }
                };
                // Keep the new direction on the geometric side it was meant for.
                if next.dot(side) <= 0.0 {
                    dir = reflect(wo, ng);
                    origin = point + ng * scene.epsilon;
                } else {
                    dir = next;
                    origin = point + side * scene.epsilon;
                }
            }
        }
        depth += 1;
        if depth >= params.max_depth {
            let q = throughput.max_element().min(0.95);
            if rng.next() >= q {
                return (Vec3::ZERO, depth);
            }
            throughput /= q;
        }
        if depth >= 4 * params.max_depth + 64 {
            return (Vec3::ZERO, depth);
        }
    }
}
