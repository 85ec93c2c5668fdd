//! The denoiser: Intel Open Image Denoise 2.5 (Áfra et al., "Intel Open Image Denoise",
//! <https://www.openimagedenoise.org>), its `RT` filter for Monte Carlo path-traced images,
//! on the CPU, guided by an albedo and a normal image.
//!
//! The guides ([`crate::integrator::radiance`]) are averaged over the pixel's samples like
//! the colour. The normal is the first hit's shading normal, so the water's outline and its
//! curvature stay sharp. The albedo follows OIDN's advice for delta surfaces, the albedo of
//! the first diffuse surface seen through them: the checker of the floor or the backdrop
//! (the backlight's radiance, the sky's) reached by the transmitted branch, times the
//! water's transmittance, so the refracted checker's edges are kept; where that view
//! crosses more than two water surfaces (a thin film's faces) it changes within a pixel,
//! and the guide is white, the water's own, as it is for a delta surface seen on its own.

use std::sync::{Mutex, OnceLock};

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::RenderError;

/// The CPU device, made once per process (it loads its module and starts its threads).
static DEVICE: OnceLock<Result<Mutex<oidn::Device>, String>> = OnceLock::new();

/// The filter's quality (OIDN's `quality` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quality {
    High,
    Balanced,
    Fast,
}

impl Quality {
    fn oidn(self) -> oidn::Quality {
        match self {
            Quality::High => oidn::Quality::High,
            Quality::Balanced => oidn::Quality::Balanced,
            Quality::Fast => oidn::Quality::Fast,
        }
    }
}

/// The largest side (px) of an image the denoiser takes: Open Image Denoise 2.5 refuses a
/// wider or taller one ("image size is too large"), whatever its area.
pub const MAX_SIDE: u32 = 65_536;

/// Denoises `color` (linear HDR radiance, `w x h`, row-major) in place, guided by `albedo`
/// and `normal` of the same size; an image with a side over [`MAX_SIDE`] is refused.
pub fn denoise(color: &mut [Vec3], albedo: &[Vec3], normal: &[Vec3], w: u32, h: u32, quality: Quality) -> Result<(), RenderError> {
    let err = |what: String| RenderError::Denoise(what);
    let flat = |v: &[Vec3]| -> Vec<f32> { v.iter().flat_map(|p| p.to_array()).collect() };
    let device = DEVICE
        .get_or_init(|| oidn::Device::cpu().map(Mutex::new).map_err(|e| format!("no CPU device: {e}; run scripts/setup.sh to install Open Image Denoise")))
        .as_ref()
        .map_err(|e| err(e.clone()))?;
    let device = device.lock().unwrap_or_else(|e| e.into_inner());
    let mut filter = oidn::RayTracing::try_new(&device).map_err(|e| err(e.to_string()))?;
    let (a, n) = (flat(albedo), flat(normal));
    filter.filter_quality(quality.oidn()).image_dimensions(w as usize, h as usize).hdr(true).clean_aux(true).albedo_normal(&a, &n);
    let mut c = flat(color);
    filter.filter_in_place(&mut c).map_err(|e| err(e.to_string()))?;
    device.get_error().map_err(|e| err(e.to_string()))?;
    for (p, v) in color.iter_mut().zip(c.chunks_exact(3)) {
        *p = Vec3::new(v[0], v[1], v[2]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat grey image with white noise, a flat albedo and one normal: the denoiser must
    /// bring it much closer to the grey than the noise was.
    #[test]
    fn removes_white_noise_on_a_flat_image() {
        let (w, h) = (64u32, 48u32);
        let mut s = 7u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f32 / (1u64 << 53) as f32
        };
        let mut img: Vec<Vec3> = (0..w * h).map(|_| Vec3::splat(0.5) + (Vec3::new(rnd(), rnd(), rnd()) - 0.5) * 0.4).collect();
        let rms = |v: &[Vec3]| (v.iter().map(|p| (*p - Vec3::splat(0.5)).length_squared()).sum::<f32>() / v.len() as f32).sqrt();
        let before = rms(&img);
        let albedo = vec![Vec3::splat(0.5); img.len()];
        let normal = vec![Vec3::Z; img.len()];
        denoise(&mut img, &albedo, &normal, w, h, Quality::High).unwrap();
        let after = rms(&img);
        assert!(after < 0.25 * before, "rms {before} -> {after}");
    }

    /// [`MAX_SIDE`] is the library's: a line of that many pixels is denoised, one more is
    /// refused, across or down.
    #[test]
    fn max_side_is_the_denoisers_limit() {
        let run = |w: u32, h: u32| {
            let n = (w * h) as usize;
            let mut c = vec![Vec3::splat(0.5); n];
            denoise(&mut c, &vec![Vec3::splat(0.5); n], &vec![Vec3::Z; n], w, h, Quality::Fast)
        };
        assert!(run(MAX_SIDE, 1).is_ok() && run(1, MAX_SIDE).is_ok());
        for (w, h) in [(MAX_SIDE + 1, 1), (1, MAX_SIDE + 1)] {
            let e = run(w, h).unwrap_err().to_string();
            assert!(e.contains("too large"), "{w} x {h}: {e}");
        }
    }
}
