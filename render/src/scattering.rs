//! Specular scattering at a smooth dielectric interface (pbrt-v4, "Specular Reflection and
//! Transmission"). Directions are unit vectors pointing away from the surface: `wo` towards
//! where the light goes, `n` on the side of `wo`.

use glam::Vec3;

/// Mirror direction of `wo` about `n`.
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    -wo + n * (2.0 * wo.dot(n))
}

/// Refracted direction of `wo` through a surface with normal `n` (on `wo`'s side), with
/// `eta` = index of refraction of the far side over that of `wo`'s side (Snell's law).
/// Returns `None` on total internal reflection.
#[inline]
pub fn refract(wo: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_theta_i = wo.dot(n);
    let sin2_theta_i = (1.0 - cos_theta_i * cos_theta_i).max(0.0);
    let sin2_theta_t = sin2_theta_i / (eta * eta);
    if sin2_theta_t >= 1.0 {
        return None;
    }
    let cos_theta_t = (1.0 - sin2_theta_t).sqrt();
    Some((-wo / eta + n * (cos_theta_i / eta - cos_theta_t)).normalize())
}

/// Exact Fresnel reflectance of unpolarised light (the mean of the s and p terms) at
/// incidence cosine `cos_theta_i` (> 0, on the incident side) with relative index `eta`
/// (far side over incident side). 1 beyond the critical angle.
#[inline]
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> f32 {
    let cos_theta_i = cos_theta_i.clamp(0.0, 1.0);
    let sin2_theta_t = (1.0 - cos_theta_i * cos_theta_i) / (eta * eta);
    if sin2_theta_t >= 1.0 {
        return 1.0;
    }
    let cos_theta_t = (1.0 - sin2_theta_t).sqrt();
    let r_parl = (eta * cos_theta_i - cos_theta_t) / (eta * cos_theta_i + cos_theta_t);
    let r_perp = (cos_theta_i - eta * cos_theta_t) / (cos_theta_i + eta * cos_theta_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// Wavelengths (m) that stand for the red, green and blue channels in a thin film's
/// interference.
pub const RGB_WAVELENGTHS: [f32; 3] = [610e-9, 550e-9, 465e-9];

/// Films thicker than this (m) reflect as an incoherent slab: daylight's coherence length
/// is about a micrometre, so a film's interference fringes wash out past a few (and would
/// be finer than a pixel where they did not).
pub const COHERENT_BELOW: f32 = 2e-6;

/// Reflectance of a free thin film (a slab of index `eta` in air, thickness `d` m) for
/// unpolarised light at incidence cosine `cos_theta_i`, per RGB channel; its transmittance
/// is one minus that (no absorption across micrometres of water). Each polarisation's
/// single-interface amplitude `r` (Fresnel) gives, for a film thinner than
/// [`COHERENT_BELOW`], the Airy sum of the multiply reflected waves,
/// `R = 2 r^2 (1 - cos phi) / (1 + r^4 - 2 r^2 cos phi)` with the phase
/// `phi = 4 pi eta d cos theta_t / lambda` (Born & Wolf, Principles of Optics, 7th ed.,
/// section 7.6.1: the colours of a soap film), and beyond it the incoherent sum of the
/// slab's reflections, `2 R1 / (1 + R1)` with `R1 = r^2`.
pub fn thin_film(cos_theta_i: f32, eta: f32, d: f32) -> Vec3 {
    let cos_i = cos_theta_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let slab = |r: f32, lambda: f32| {
        let r2 = r * r;
        if d < COHERENT_BELOW {
            let c = (4.0 * std::f32::consts::PI * eta * d * cos_t / lambda).cos();
            2.0 * r2 * (1.0 - c) / (1.0 + r2 * r2 - 2.0 * r2 * c).max(1e-12)
        } else {
            2.0 * r2 / (1.0 + r2)
        }
    };
    Vec3::from_array(RGB_WAVELENGTHS.map(|l| 0.5 * (slab(r_parl, l) + slab(r_perp, l))))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A thick film at normal incidence reflects 2 R1 / (1 + R1) (about 3.9% for water); a
    /// film far thinner than the light's wavelength reflects nothing (the black film of a
    /// soap bubble about to burst); a quarter-wave film reflects the most,
    /// (2 r / (1 + r^2))^2, at its wavelength.
    #[test]
    fn thin_film_reflectance_limits() {
        let eta = 1.333f32;
        let r1 = fresnel_dielectric(1.0, eta);
        let thick = thin_film(1.0, eta, 45e-6);
        assert!((thick.x - 2.0 * r1 / (1.0 + r1)).abs() < 1e-6 && thick.x == thick.z);
        assert!(thin_film(1.0, eta, 1e-9).max_element() < 1e-3);
        let quarter = RGB_WAVELENGTHS[1] / (4.0 * eta);
        let r = (eta - 1.0) / (eta + 1.0);
        let peak = (2.0 * r / (1.0 + r * r)).powi(2);
        let g = thin_film(1.0, eta, quarter);
        assert!((g.y - peak).abs() < 1e-4, "{} against {peak}", g.y);
        assert!(g.x < g.y && g.z < g.y, "{g}: green reflects most");
        // Grazing light is all reflected.
        assert!(thin_film(0.0, eta, 45e-6).min_element() > 0.999);
    }

    #[test]
    fn normal_incidence_reflectance_of_water() {
        let eta = 1.333f32;
        let r0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        assert!((fresnel_dielectric(1.0, eta) - r0).abs() < 1e-6);
        // Seen from inside: the same at normal incidence.
        assert!((fresnel_dielectric(1.0, 1.0 / eta) - r0).abs() < 1e-6);
    }

    #[test]
    fn snell_law_holds() {
        let n = Vec3::Z;
        let theta_i = 40f32.to_radians();
        let wo = Vec3::new(theta_i.sin(), 0.0, theta_i.cos());
        let wt = refract(wo, n, 1.333).unwrap();
        let sin_t = (wt.x * wt.x + wt.y * wt.y).sqrt();
        assert!((theta_i.sin() - 1.333 * sin_t).abs() < 1e-5);
        assert!(wt.z < 0.0 && wt.x < 0.0, "transmitted ray crosses to the far side: {wt}");
    }

    /// Inside water beyond the critical angle asin(1/1.333) = 48.6 deg: no transmission,
    /// reflectance 1.
    #[test]
    fn total_internal_reflection_beyond_critical_angle() {
        let n = Vec3::Z;
        let eta = 1.0 / 1.333f32;
        let critical = (1.0f32 / 1.333).asin();
        for deg in [49.0f32, 60.0, 85.0] {
            let t = deg.to_radians();
            assert!(t > critical);
            let wo = Vec3::new(t.sin(), 0.0, t.cos());
            assert!(refract(wo, n, eta).is_none(), "{deg} deg");
            assert_eq!(fresnel_dielectric(t.cos(), eta), 1.0);
        }
        let t = 45f32.to_radians();
        assert!(refract(Vec3::new(t.sin(), 0.0, t.cos()), n, eta).is_some());
    }
}
