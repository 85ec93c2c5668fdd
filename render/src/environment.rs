//! The light from far away: a procedural studio sky, a uniform environment, or an
//! equirectangular HDR map (z up; u runs with the azimuth from +x towards +y, v from the
//! zenith down).

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::RenderError;

/// The environment's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvironmentKind {
    /// Ground colour below the horizon, a blend from horizon to zenith above.
    Studio,
    /// `sky_zenith` in every direction.
    Uniform,
}

/// Environment radiance, ready to look up.
pub enum Environment {
    Studio { zenith: Vec3, horizon: Vec3, ground: Vec3 },
    Uniform(Vec3),
    Map { width: usize, height: usize, texels: Vec<Vec3>, scale: f32 },
}

impl Environment {
    /// Loads an equirectangular Radiance `.hdr` map, its radiance multiplied by `scale`.
    pub fn load_hdr(path: &Path, scale: f32) -> Result<Self, RenderError> {
        let err = |what: String| RenderError::Read { path: PathBuf::from(path), what };
        let img = image::open(path).map_err(|e| err(format!("{e} (an equirectangular .hdr map is expected)")))?.to_rgb32f();
        let (w, h) = (img.width() as usize, img.height() as usize);
        if w == 0 || h == 0 {
            return Err(err("the map is empty".into()));
        }
        let texels = img.pixels().map(|p| Vec3::new(p.0[0], p.0[1], p.0[2])).collect();
        Ok(Self::Map { width: w, height: h, texels, scale })
    }

    /// Radiance arriving from direction `d` (unit, pointing away from the scene).
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        match self {
            Environment::Studio { zenith, horizon, ground } => {
                if d.z < 0.0 {
                    *ground
                } else {
                    horizon.lerp(*zenith, d.z.sqrt())
                }
            }
            Environment::Uniform(l) => *l,
            Environment::Map { width, height, texels, scale } => {
                let u = (d.y.atan2(d.x) / std::f32::consts::TAU).rem_euclid(1.0);
                let v = d.z.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
                let x = ((u * *width as f32) as usize).min(width - 1);
                let y = ((v * *height as f32) as usize).min(height - 1);
                texels[x + width * y] * *scale
            }
        }
    }
}
