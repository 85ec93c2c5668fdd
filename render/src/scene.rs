//! The scene to trace: the water mesh and a thin film's sheet in Embree, an analytic floor
//! and the sky.

use embree4_rs::geometry::TriangleMeshGeometry;
use embree4_rs::{CommittedScene, Device, Scene, SceneOptions};
use embree4_sys::{RTCBuildQuality, RTCRay, RTCSceneFlags};
use glam::Vec3;
use mesher::Mesh;
use serde::{Deserialize, Serialize};

use crate::environment::Environment;
use crate::{RenderError, RenderParams};

/// What stands behind the tank.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backdrop {
    /// A bright diffuse backlight panel, as on a high-speed video set, with faint grid
    /// lines every `checker_size` so that refraction shows.
    Backlight,
    /// A checker wall lit like the floor.
    Checker,
    /// Nothing: the environment.
    None,
}

/// The set around the water: a checker floor over the tank's bottom, a plain floor around
/// it, and a backdrop behind the tank (at larger y). Lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Stage {
    /// The tank's inside, (min, max) corners (m): set by the pipeline from the scene, not
    /// read from the config. The floor lies at the bottom, the backdrop behind it.
    #[serde(skip)]
    pub tank: ([f32; 3], [f32; 3]),
    /// Side of a checker square on the floor and the backdrop (m). Default 0.01.
    pub checker_size: f32,
    /// The two checker albedos (linear RGB, 0..1). Default light and dark grey.
    pub checker_albedo: [[f32; 3]; 2],
    /// Albedo of the floor outside the tank (linear RGB). Default [0.35, 0.35, 0.35].
    pub floor_albedo: [f32; 3],
    /// Distance of the backdrop behind the tank's back wall (m). Default 0.05.
    pub backdrop_distance: f32,
    /// The backdrop. Default `backlight`.
    pub backdrop: Backdrop,
    /// Radiance of the backlight panel (linear RGB). Default [1.0, 1.0, 1.0].
    pub backlight_radiance: [f32; 3],
    /// Width of the backlight's grid lines as a fraction of `checker_size` (0..1; 0 for
    /// none). Default 0.08.
    pub grid_line_width: f32,
}

impl Default for Stage {
    fn default() -> Self {
        Self {
            tank: ([-0.05, -0.05, 0.0], [0.05, 0.05, 0.1]),
            checker_size: 0.01,
            checker_albedo: [[0.8, 0.8, 0.8], [0.15, 0.15, 0.18]],
            floor_albedo: [0.35, 0.35, 0.35],
            backdrop_distance: 0.05,
            backdrop: Backdrop::Backlight,
            backlight_radiance: [1.0, 1.0, 1.0],
            grid_line_width: 0.08,
        }
    }
}

/// What a ray meets first.
pub enum Hit {
    Sky,
    Floor { point: Vec3 },
    Backdrop { point: Vec3 },
    Water {
        t: f32,
        point: Vec3,
        /// Outward geometric normal of the triangle.
        geometric: Vec3,
        /// Interpolated vertex normal (outward).
        shading: Vec3,
    },
    /// A thin film's sheet: a slab `thickness` (m) thick about the surface, of water's
    /// index, seen from either side.
    Film {
        point: Vec3,
        /// Unit normal of the sheet (its interpolated vertex normal), either way.
        normal: Vec3,
        thickness: f32,
    },
}

fn err(e: impl std::fmt::Display) -> RenderError {
    RenderError::Embree(e.to_string())
}

/// A thin film to draw as a slab: its mid-surface and its thickness (m).
pub struct FilmSheet<'a> {
    pub mesh: &'a Mesh,
    pub thickness: f32,
}

pub struct RenderScene<'a> {
    embree: Option<CommittedScene>,
    /// The vertex normals of each triangle's corners, side by side: a hit reads one
    /// triangle's 36 bytes instead of its indices and three scattered vertices.
    corner_normals: Vec<[Vec3; 3]>,
    /// The film's Embree geometry id, its triangles' corner normals and its thickness (m).
    film: Option<(u32, Vec<[Vec3; 3]>, f32)>,
    stage: Stage,
    environment: &'a Environment,
    floor_light: Vec3,
    /// Offset (m) of a new ray's origin from the surface it leaves.
    pub epsilon: f32,
}

impl<'a> RenderScene<'a> {
    pub fn new(mesh: &'a Mesh, stage: &Stage, params: &RenderParams, environment: &'a Environment) -> Result<Self, RenderError> {
        Self::with_film(mesh, None, stage, params, environment)
    }

    /// The scene of the water's `mesh` and, where given, a thin film's sheet.
    pub fn with_film(mesh: &'a Mesh, film: Option<FilmSheet>, stage: &Stage, params: &RenderParams, environment: &'a Environment) -> Result<Self, RenderError> {
        let film = film.filter(|f| !f.mesh.triangles.is_empty());
        let corners = |m: &Mesh| -> Vec<[Vec3; 3]> {
            if m.normals.len() == m.positions.len() {
                m.triangles.iter().map(|t| t.map(|i| m.normals[i as usize])).collect()
            } else {
                Vec::new()
            }
        };
        let (embree, film_id) = if mesh.triangles.is_empty() && film.is_none() {
            (None, None)
        } else {
            let device = Device::try_new(None).map_err(err)?;
            let scene = Scene::try_new(
                device,
                SceneOptions { build_quality: RTCBuildQuality::HIGH, flags: RTCSceneFlags::ROBUST },
            )
            .map_err(err)?;
            let attach = |m: &Mesh| -> Result<u32, RenderError> {
                let vertices: Vec<(f32, f32, f32)> = m.positions.iter().map(|p| (p.x, p.y, p.z)).collect();
                let indices: Vec<(u32, u32, u32)> = m.triangles.iter().map(|t| (t[0], t[1], t[2])).collect();
                let geometry = TriangleMeshGeometry::try_new(&scene.device, &vertices, &indices).map_err(err)?;
                scene.attach_geometry(&geometry).map_err(err)
            };
            if !mesh.triangles.is_empty() {
                attach(mesh)?;
            }
            let film_id = film.as_ref().map(|f| attach(f.mesh)).transpose()?;
            (Some(scene.commit().map_err(err)?), film_id)
        };
        let extent = mesh.bounds().map_or(1.0, |(lo, hi)| (hi - lo).max_element().max(1e-3));
        Ok(Self {
            embree,
            corner_normals: corners(mesh),
            film: film.zip(film_id).map(|(f, id)| (id, corners(f.mesh), f.thickness)),
            stage: stage.clone(),
            environment,
            floor_light: Vec3::from(params.floor_light),
            epsilon: 1e-5 * extent,
        })
    }

    /// First hit along the ray from `o` in direction `d` (unit).
    pub fn intersect(&self, o: Vec3, d: Vec3) -> Hit {
        let (lo, hi) = (Vec3::from(self.stage.tank.0), Vec3::from(self.stage.tank.1));
        let t_floor = if d.z < 0.0 && o.z > lo.z { (lo.z - o.z) / d.z } else { f32::INFINITY };
        let back_y = hi.y + self.stage.backdrop_distance;
        let t_back = if self.stage.backdrop != Backdrop::None && d.y > 0.0 && o.y < back_y {
            (back_y - o.y) / d.y
        } else {
            f32::INFINITY
        };
        let (t_set, set_hit) = if t_back < t_floor {
            (t_back, Hit::Backdrop { point: o + d * t_back })
        } else if t_floor.is_finite() {
            (t_floor, Hit::Floor { point: o + d * t_floor })
        } else {
            (f32::INFINITY, Hit::Sky)
        };
        if let Some(scene) = &self.embree {
            let ray = RTCRay {
                org_x: o.x,
                org_y: o.y,
                org_z: o.z,
                dir_x: d.x,
                dir_y: d.y,
                dir_z: d.z,
                tnear: 0.0,
                tfar: t_set,
                ..Default::default()
            };
            if let Ok(Some(rh)) = scene.intersect_1(ray, None) {
                // Embree's geometric normal is (b - a) x (c - a) of the triangle (a, b, c).
                let geometric = Vec3::new(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalize_or_zero();
                let (u, v) = (rh.hit.u, rh.hit.v);
                let t = rh.ray.tfar;
                if let Some((id, corners, thickness)) = &self.film {
                    if rh.hit.geomID == *id {
                        let normal = match corners.get(rh.hit.primID as usize) {
                            Some([na, nb, nc]) => (*na * (1.0 - u - v) + *nb * u + *nc * v).normalize_or(geometric),
                            None => geometric,
                        };
                        return Hit::Film { point: o + d * t, normal, thickness: *thickness };
                    }
                }
                let shading = match self.corner_normals.get(rh.hit.primID as usize) {
                    Some([na, nb, nc]) => {
                        (*na * (1.0 - u - v) + *nb * u + *nc * v).normalize_or(geometric)
                    }
                    None => geometric,
                };
                return Hit::Water { t, point: o + d * t, geometric, shading };
            }
        }
        set_hit
    }

    /// Radiance of the environment in direction `d`.
    pub fn sky(&self, d: Vec3) -> Vec3 {
        self.environment.radiance(d)
    }

    /// Radiance leaving the floor at `p`: the checker over the tank's bottom, plain
    /// outside, times the uniform light on it.
    pub fn floor(&self, p: Vec3) -> Vec3 {
        self.floor_albedo(p) * self.floor_light
    }

    /// Radiance leaving the backdrop at `p`: the backlight with its grid, or a checker in x
    /// and z lit like the floor.
    pub fn backdrop(&self, p: Vec3) -> Vec3 {
        let (u, v) = (p.x - self.stage.tank.0[0], p.z - self.stage.tank.0[2]);
        match self.stage.backdrop {
            Backdrop::Checker => self.checker(u, v) * self.floor_light,
            _ => {
                let s = self.stage.checker_size.max(1e-6);
                let half = 0.5 * self.stage.grid_line_width;
                let on_line = |t: f32| {
                    let f = (t / s).rem_euclid(1.0);
                    f < half || f > 1.0 - half
                };
                let l = Vec3::from(self.stage.backlight_radiance);
                if on_line(u) || on_line(v) { l * 0.55 } else { l }
            }
        }
    }

    /// Albedo of the floor at `p` (linear RGB): the checker over the tank's bottom, plain
    /// outside; [`Self::floor`] without the light.
    pub fn floor_albedo(&self, p: Vec3) -> Vec3 {
        let (lo, hi) = (self.stage.tank.0, self.stage.tank.1);
        if p.x < lo[0] || p.x > hi[0] || p.y < lo[1] || p.y > hi[1] {
            return Vec3::from(self.stage.floor_albedo);
        }
        self.checker(p.x - lo[0], p.y - lo[1])
    }

    /// The backdrop's albedo guide at `p` for the denoiser: the checker's albedo, or the
    /// backlight's radiance (an emitter has none of its own).
    pub fn backdrop_albedo(&self, p: Vec3) -> Vec3 {
        match self.stage.backdrop {
            Backdrop::Checker => self.checker(p.x - self.stage.tank.0[0], p.z - self.stage.tank.0[2]),
            _ => self.backdrop(p),
        }
    }

    fn checker(&self, u: f32, v: f32) -> Vec3 {
        let s = self.stage.checker_size.max(1e-6);
        let parity = ((u / s).floor() as i64 + (v / s).floor() as i64).rem_euclid(2) as usize;
        Vec3::from(self.stage.checker_albedo[parity])
    }
}
