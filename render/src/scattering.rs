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

#[cfg(test)]
mod tests {
    use super::*;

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
