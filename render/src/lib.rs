//! # render: ray-traced refractive water
//!
//! The third stage of the pipeline (paper section 3, "ray tracing"; the paper used
//! POV-Ray): each frame's water mesh is put into an Embree 4 scene (Wald et al. 2014,
//! "Embree: a kernel framework for efficient CPU ray tracing", ACM TOG 33(4),
//! doi 10.1145/2601097.2601199) and traced from a pinhole camera ([`camera`]).
//!
//! The water is a smooth dielectric (index of refraction 1.333): exact unpolarised Fresnel
//! reflectance, Snell refraction and total internal reflection ([`scattering`], after
//! pbrt-v4's `Refract`/`FrDielectric`), Beer-Lambert absorption inside
//! ([`integrator`]). A checker floor under the water makes refraction visible. A thin
//! film's sheet (the mesher's, with its real thickness) is a second Embree geometry drawn
//! as a thin slab of water: reflected with the slab's reflectance, the multiply reflected
//! waves summed coherently below 2 um (a soap film's colours) and incoherently above, else
//! passed straight through ([`scattering::thin_film`]).
//!
//! Each pixel's positions and first reflect-or-refract choices are stratified (an
//! Owen-scrambled Sobol sequence); the other random numbers come from a hash of
//! (pixel, sample, seed) ([`sampling`]), so the path tracer's image is the same, bit for
//! bit, at any thread count. With `denoise` (the default) Intel Open Image Denoise then
//! filters it, guided by the albedo of the first diffuse surface seen through the water and
//! the water's normal ([`denoise`], [`integrator::radiance`]): at 6 samples per pixel the
//! error against a converged image is that of about 12 undenoised samples
//! (`pipeline bench render --error` measures it on a scene's frame, docs/render_error.md).
//! Radiance is linear; the PNG holds it scaled by `exposure`, clamped and encoded as sRGB.

pub mod camera;
pub mod denoise;
pub mod environment;
pub mod integrator;
pub mod sampling;
pub mod scattering;
pub mod scene;

use std::path::{Path, PathBuf};

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use camera::{Camera, Projection};
pub use environment::{Environment, EnvironmentKind};
pub use scene::{Backdrop, FilmSheet, RenderScene, Stage};

use mesher::Mesh;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("Embree: {0}")]
    Embree(String),
    #[error("cannot write image {path}: {what}")]
    Write { path: PathBuf, what: String },
    #[error("cannot read image {path}: {what}")]
    Read { path: PathBuf, what: String },
    #[error("denoiser (Open Image Denoise): {0}")]
    Denoise(String),
    #[error("an image of {0} x {1} px is empty or has more pixels than 32-bit indices count")]
    Size(u32, u32),
}

/// Image and material settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderParams {
    /// Image width (px). Default 512 (the high-speed video's).
    pub width: u32,
    /// Image height (px). Default 384.
    pub height: u32,
    /// Samples per pixel, stratified. Default 6 (denoised; `pipeline bench render --error`
    /// gives the error and time of each choice).
    pub spp: u32,
    /// Bounces before Russian roulette may end a path. Default 8.
    pub max_depth: u32,
    /// Water hits at which both the reflected and the refracted ray are traced (weighted by
    /// Fresnel) instead of one chosen at random: less noise for more rays. Default 0: with
    /// the denoiser, more samples of single paths lower the error more in the same time.
    pub split_depth: u32,
    /// Index of refraction of water (dimensionless). Default 1.333.
    pub ior: f32,
    /// Beer-Lambert absorption coefficient of water per RGB channel (1/m). Default
    /// [0.45, 0.07, 0.02] (pure water, Pope & Fry 1997, at about 650, 550, 450 nm).
    pub absorption: [f32; 3],
    /// The environment when no map is named: `studio` or `uniform`. Default `studio`.
    pub environment: EnvironmentKind,
    /// An equirectangular Radiance `.hdr` map to light the scene with instead (z up).
    pub environment_map: Option<PathBuf>,
    /// Scale of the map's radiance (dimensionless). Default 1.
    pub environment_scale: f32,
    /// Sky radiance straight up, and everywhere for `uniform` (linear RGB). Default
    /// [1.0, 1.0, 1.0].
    pub sky_zenith: [f32; 3],
    /// Sky radiance at the horizon (linear RGB). Default [0.55, 0.6, 0.68].
    pub sky_horizon: [f32; 3],
    /// Radiance below the horizon beyond the floor (linear RGB). Default [0.2, 0.2, 0.2].
    pub sky_ground: [f32; 3],
    /// Light falling on the floor, as the radiance of a white floor (linear RGB).
    /// Default [1.0, 1.0, 1.0].
    pub floor_light: [f32; 3],
    /// Scale from radiance to display value before clamping (dimensionless). Default 1.
    pub exposure: f32,
    /// Seed of the sample hash. Default 0.
    pub seed: u64,
    /// Denoise each image with Open Image Denoise, guided by albedo and normal images
    /// ([`denoise`]). Default true.
    pub denoise: bool,
    /// The denoiser's quality: `high`, `balanced` or `fast` (OIDN's filter qualities). On
    /// the CPU `fast` takes about half the time of the others at the same error at 6 spp
    /// and below (`pipeline bench render --error`, docs/render_error.md), so it is the
    /// default; `high` errs 2-3% less from 8 spp up. Default `fast`.
    pub denoise_quality: denoise::Quality,
}

impl Default for RenderParams {
    fn default() -> Self {
        Self {
            width: 512,
            height: 384,
            spp: 6,
            max_depth: 8,
            split_depth: 0,
            ior: 1.333,
            absorption: [0.45, 0.07, 0.02],
            environment: EnvironmentKind::Studio,
            environment_map: None,
            environment_scale: 1.0,
            sky_zenith: [1.0, 1.0, 1.0],
            sky_horizon: [0.55, 0.6, 0.68],
            sky_ground: [0.2, 0.2, 0.2],
            floor_light: [1.0, 1.0, 1.0],
            exposure: 1.0,
            seed: 0,
            denoise: true,
            denoise_quality: denoise::Quality::Fast,
        }
    }
}

/// An image in linear radiance, row-major from the top row.
pub struct LinearImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
    /// Rays traced for the image.
    pub rays: u64,
    /// Where the time went (s): building the ray-tracing scene, tracing, denoising.
    pub timings: RenderTimings,
}

/// Wall time of each part of [`render_frame`] (s).
#[derive(Debug, Default, Clone, Copy, PartialEq, Serialize)]
pub struct RenderTimings {
    /// The Embree scene over the mesh (its BVH).
    pub build_s: f64,
    /// The path tracer over every pixel.
    pub trace_s: f64,
    /// Open Image Denoise (0 with the denoiser off).
    pub denoise_s: f64,
}

/// Linear to sRGB-encoded 8 bit.
fn srgb8(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

impl LinearImage {
    /// The display image: radiance times `exposure`, clamped, sRGB-encoded.
    pub fn to_rgb8(&self, exposure: f32) -> image::RgbImage {
        let mut img = image::RgbImage::new(self.width, self.height);
        for (px, v) in img.pixels_mut().zip(&self.pixels) {
            let v = *v * exposure;
            *px = image::Rgb([srgb8(v.x), srgb8(v.y), srgb8(v.z)]);
        }
        img
    }
}

impl RenderParams {
    /// The environment these settings describe (loading the map, if one is named).
    pub fn environment(&self) -> Result<Environment, RenderError> {
        if let Some(path) = &self.environment_map {
            return Environment::load_hdr(path, self.environment_scale);
        }
        Ok(match self.environment {
            EnvironmentKind::Uniform => Environment::Uniform(Vec3::from(self.sky_zenith)),
            EnvironmentKind::Studio => Environment::Studio {
                zenith: Vec3::from(self.sky_zenith),
                horizon: Vec3::from(self.sky_horizon),
                ground: Vec3::from(self.sky_ground),
            },
        })
    }
}

/// One pixel's mean radiance, albedo and normal over its samples, and its ray count.
#[derive(Default)]
struct Traced {
    color: Vec3,
    albedo: Vec3,
    normal: Vec3,
    rays: u32,
}

/// Renders `mesh` seen by `camera`, lit by `environment` (see
/// [`RenderParams::environment`]). Tiles of 16 x 16 pixels are traced in parallel; each
/// pixel's samples depend only on its coordinates, the sample index and the seed. With
/// `denoise`, the image is denoised ([`denoise`]), guided by the albedo and normal that
/// the same paths gather ([`integrator::PathSample`]).
pub fn render_frame(mesh: &Mesh, camera: &Camera, stage: &Stage, params: &RenderParams, environment: &Environment) -> Result<LinearImage, RenderError> {
    let clock = std::time::Instant::now();
    let scene = RenderScene::new(mesh, stage, params, environment)?;
    let build_s = clock.elapsed().as_secs_f64();
    let mut image = render_scene(&scene, camera, params)?;
    image.timings.build_s = build_s;
    Ok(image)
}

/// Renders a scene already built (see [`render_frame`]): the cameras of one frame share
/// its acceleration structure. The timings' `build_s` is zero.
pub fn render_scene(scene: &RenderScene, camera: &Camera, params: &RenderParams) -> Result<LinearImage, RenderError> {
    let (w, h) = (params.width, params.height);
    if w == 0 || h == 0 || w.checked_mul(h).is_none() {
        return Err(RenderError::Size(w, h));
    }
    let clock = std::time::Instant::now();
    let proj = Projection::new(camera, w, h);
    let spp = params.spp.max(1);
    const TILE: u32 = 16;
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    // Pixels in tile order: tile by tile, rows within a tile.
    let order: Vec<u32> = (0..tx * ty)
        .flat_map(|t| {
            let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
            (y0..(y0 + TILE).min(h)).flat_map(move |y| (x0..(x0 + TILE).min(w)).map(move |x| x + w * y))
        })
        .collect();
    let tiled: Vec<Traced> = order
        .par_iter()
        .with_min_len((TILE * TILE) as usize)
        .map(|&p| {
            let (x, y) = (p % w, p / w);
            let mut t = Traced::default();
            let pattern = sampling::PixelPattern::new(p as u64, params.seed);
            for s in 0..spp {
                let mut rng = sampling::PixelSampler::new(p as u64, s as u64, params.seed);
                let (jx, jy) = pattern.position(s);
                let d = proj.direction(x as f32 + jx, y as f32 + jy);
                let ps = integrator::radiance(&scene, params, proj.origin, d, pattern.first_choice(s), &mut rng);
                t.color += ps.radiance;
                t.albedo += ps.albedo;
                t.normal += ps.normal;
                t.rays += ps.rays;
            }
            let inv = 1.0 / spp as f32;
            Traced { color: t.color * inv, albedo: t.albedo * inv, normal: t.normal * inv, rays: t.rays }
        })
        .collect();
    let rays = tiled.iter().map(|t| t.rays as u64).sum();
    let mut pixels = vec![Vec3::ZERO; (w * h) as usize];
    let (mut albedo, mut normal) = (vec![Vec3::ZERO; pixels.len()], vec![Vec3::ZERO; pixels.len()]);
    for (&p, t) in order.iter().zip(&tiled) {
        pixels[p as usize] = t.color;
        albedo[p as usize] = t.albedo;
        normal[p as usize] = t.normal;
    }
    let trace_s = clock.elapsed().as_secs_f64();
    if params.denoise {
        denoise::denoise(&mut pixels, &albedo, &normal, w, h, params.denoise_quality)?;
    }
    let denoise_s = clock.elapsed().as_secs_f64() - trace_s;
    Ok(LinearImage { width: w, height: h, pixels, rays, timings: RenderTimings { build_s: 0.0, trace_s, denoise_s } })
}

/// Writes an 8-bit RGB PNG with `text` as tEXt chunks, via a temporary file that no error
/// leaves behind and a rename.
pub fn write_png(path: &Path, img: &image::RgbImage, text: &[(&str, String)]) -> Result<(), RenderError> {
    let tmp = path.with_extension("png.tmp");
    let written = write_png_through(&tmp, path, img, text);
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

fn write_png_through(tmp: &Path, path: &Path, img: &image::RgbImage, text: &[(&str, String)]) -> Result<(), RenderError> {
    let err = |what: String| RenderError::Write { path: path.to_path_buf(), what };
    {
        let f = std::fs::File::create(tmp).map_err(|e| err(e.to_string()))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), img.width(), img.height());
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        for (k, v) in text {
            enc.add_text_chunk(k.to_string(), v.clone()).map_err(|e| err(e.to_string()))?;
        }
        let mut w = enc.write_header().map_err(|e| err(e.to_string()))?;
        w.write_image_data(img.as_raw()).map_err(|e| err(e.to_string()))?;
        w.finish().map_err(|e| err(e.to_string()))?;
    }
    std::fs::rename(tmp, path).map_err(|e| err(e.to_string()))
}

/// The tEXt chunks of a PNG (without decoding the image).
pub fn read_png_text(path: &Path) -> Result<Vec<(String, String)>, RenderError> {
    let err = |what: String| RenderError::Read { path: path.to_path_buf(), what };
    let f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let dec = png::Decoder::new(std::io::BufReader::new(f));
    let reader = dec.read_info().map_err(|e| err(e.to_string()))?;
    Ok(reader.info().uncompressed_latin1_text.iter().map(|t| (t.keyword.clone(), t.text.clone())).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Mesh, Camera, Stage, RenderParams) {
        let mesh = Mesh::uv_sphere(Vec3::new(0.0, 0.0, 0.02), 0.015, 32, 16);
        let cam = Camera { position: [0.0, -0.15, 0.08], target: [0.0, 0.0, 0.015], fov_deg: 30.0 };
        let params = RenderParams { width: 64, height: 48, spp: 4, denoise: false, ..Default::default() };
        (mesh, cam, Stage::default(), params)
    }

    #[test]
    fn same_image_at_any_thread_count() {
        let (mesh, cam, stage, params) = setup();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let env = params.environment().unwrap();
        let a = one.install(|| render_frame(&mesh, &cam, &stage, &params, &env)).unwrap();
        let b = two.install(|| render_frame(&mesh, &cam, &stage, &params, &env)).unwrap();
        assert_eq!(a.pixels, b.pixels);
    }

    #[test]
    fn png_text_round_trip() {
        let (mesh, cam, stage, params) = setup();
        let img = render_frame(&mesh, &cam, &stage, &params, &params.environment().unwrap()).unwrap().to_rgb8(1.0);
        let dir = std::env::temp_dir().join(format!("render_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.png");
        write_png(&path, &img, &[("time", "0.002".into()), ("input_hash", "abc".into())]).unwrap();
        let text = read_png_text(&path).unwrap();
        assert!(text.contains(&("time".into(), "0.002".into())));
        assert!(text.contains(&("input_hash".into(), "abc".into())));
        let back = image::open(&path).unwrap().to_rgb8();
        assert_eq!(back, img);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
