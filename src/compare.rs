//! `pipeline compare`: simulation frames next to high-speed video, like the paper's Fig. 8.
//!
//! A contact sheet of the rendered frames at given times, each labelled with its time;
//! with `--video DIR` (image files, sorted by name, one per video frame at `--video-fps`,
//! `--video-offset` seconds of video before the simulation's t = 0), video and simulation
//! side by side on the sheet and as a PNG sequence of every simulated frame, optionally
//! encoded to MP4 by ffmpeg.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use image::{imageops, RgbImage};

use crate::label;
use crate::stages::Ctx;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The camera whose frames to use (default: `side`, or the scene's first camera).
    #[arg(long)]
    pub camera: Option<String>,
    /// Times on the contact sheet, in milliseconds (finite, >= 0).
    #[arg(long, value_delimiter = ',', default_value = "0,2,4,6,10,41", value_parser = crate::cli::non_negative)]
    pub times_ms: Vec<f64>,
    /// A folder of high-speed video frames (PNG or JPEG), in name order.
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Frames per second of the video (finite, > 0).
    #[arg(long, default_value_t = 5000.0, value_parser = rate)]
    pub video_fps: f64,
    /// Video time (s) at the simulation's t = 0 (finite).
    #[arg(long, default_value_t = 0.0, value_parser = offset, allow_negative_numbers = true)]
    pub video_offset: f64,
    /// Also encode the side-by-side sequence as MP4 (needs ffmpeg on the PATH).
    #[arg(long)]
    pub mp4: bool,
}

/// A frame rate on the command line (1/s): finite and > 0.
fn rate(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a frame rate: a finite number of frames per second > 0 is expected")),
    }
}

/// A time offset on the command line (s): finite, of either sign.
fn offset(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a time offset: a finite number of seconds is expected")),
    }
}

fn load(path: &Path) -> Result<RgbImage> {
    Ok(image::open(path).with_context(|| format!("cannot read image {}", path.display()))?.to_rgb8())
}

/// Image `img` with a label bar of `text` above it.
fn labelled(img: &RgbImage, text: &str) -> RgbImage {
    let bar = 24;
    let mut out = RgbImage::from_pixel(img.width(), img.height() + bar, image::Rgb([20, 20, 20]));
    imageops::replace(&mut out, img, 0, bar as i64);
    label::draw(&mut out, 6, 5, 2, [255, 255, 255], text);
    out
}

fn side_by_side(a: &RgbImage, b: &RgbImage) -> RgbImage {
    let b = if b.height() != a.height() {
        imageops::resize(b, b.width() * a.height() / b.height().max(1), a.height(), imageops::FilterType::Triangle)
    } else {
        b.clone()
    };
    let mut out = RgbImage::new(a.width() + b.width(), a.height());
    imageops::replace(&mut out, a, 0, 0);
    imageops::replace(&mut out, &b, a.width() as i64, 0);
    out
}

pub fn run(ctx: &Ctx, args: &CompareArgs) -> Result<String> {
    let cams = &ctx.scene.cameras;
    let camera = match &args.camera {
        Some(c) if cams.contains_key(c) => c.clone(),
        Some(c) => bail!("scene `{}` has no camera `{c}`; its cameras: {}", ctx.name, cams.keys().cloned().collect::<Vec<_>>().join(", ")),
        None => if cams.contains_key("side") { "side".into() } else { cams.keys().next().cloned().unwrap_or_default() },
    };
    let available = ctx.frames_available()?;
    let frame_of = |t: f64| ((t * ctx.scene.frame_rate).round() as usize).min(available.saturating_sub(1));
    let png = |k: usize| -> Result<RgbImage> {
        let p = ctx.layout.png(&camera, k);
        if !p.exists() {
            bail!("{} is missing: run `{}`", p.display(), ctx.command("render"));
        }
        load(&p)
    };
    let video: Option<Vec<PathBuf>> = match &args.video {
        None => None,
        Some(dir) => {
            let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
                .with_context(|| format!("cannot read the video folder {}", dir.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| ["png", "jpg", "jpeg"].contains(&x.to_string_lossy().to_lowercase().as_str())))
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("no PNG or JPEG frames in {}", dir.display());
            }
            Some(files)
        }
    };
    let video_frame = |t: f64| -> Option<&PathBuf> {
        let v = video.as_ref()?;
        let k = ((t + args.video_offset) * args.video_fps).round();
        (k >= 0.0).then(|| v.get(k as usize)).flatten()
    };
    let dir = ctx.layout.root.join("compare");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;

    // The contact sheet: one tile per time, three to a row (two with video: video | sim).
    let mut tiles = Vec::new();
    for &ms in &args.times_ms {
        let t = ms * 1e-3;
        let sim = labelled(&png(frame_of(t))?, &format!("sim t = {ms:.1} ms"));
        tiles.push(match video_frame(t) {
            Some(v) => side_by_side(&labelled(&load(v)?, &format!("video t = {ms:.1} ms")), &sim),
            None => sim,
        });
    }
    let per_row = if video.is_some() { 2 } else { 3 };
    let (tw, th) = (tiles.iter().map(|t| t.width()).max().unwrap_or(1), tiles.iter().map(|t| t.height()).max().unwrap_or(1));
    let rows = tiles.len().div_ceil(per_row) as u32;
    let mut sheet = RgbImage::from_pixel(tw * per_row as u32, th * rows, image::Rgb([20, 20, 20]));
    for (n, tile) in tiles.iter().enumerate() {
        let (c, r) = ((n % per_row) as u32, (n / per_row) as u32);
        imageops::replace(&mut sheet, tile, (c * tw) as i64, (r * th) as i64);
    }
    let sheet_path = dir.join(format!("contact_{camera}.png"));
    render::write_png(&sheet_path, &sheet, &[("scene", ctx.name.to_string()), ("camera", camera.clone())])?;
    let mut said = format!("compare: contact sheet {}", sheet_path.display());

    // The side-by-side sequence of every frame.
    if video.is_some() {
        let seq = dir.join(&camera);
        std::fs::create_dir_all(&seq).with_context(|| format!("cannot create {}", seq.display()))?;
        let mut written = 0;
        for k in 0..available {
            let t = k as f64 / ctx.scene.frame_rate;
            let Some(v) = video_frame(t) else { continue };
            let pair = side_by_side(&labelled(&load(v)?, &format!("video t = {:.1} ms", t * 1e3)), &labelled(&png(k)?, &format!("sim t = {:.1} ms", t * 1e3)));
            render::write_png(&seq.join(format!("frame_{written:06}.png")), &pair, &[("time", format!("{t}"))])?;
            written += 1;
        }
        said += &format!(", {written} side-by-side frames in {}", seq.display());
        if args.mp4 {
            let mp4 = dir.join(format!("{camera}.mp4"));
            let status = std::process::Command::new("ffmpeg")
                .args(["-y", "-loglevel", "error", "-framerate", "30", "-i"])
                .arg(seq.join("frame_%06d.png"))
                .args(["-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
                .arg(&mp4)
                .status();
            match status {
                Ok(s) if s.success() => said += &format!(", {}", mp4.display()),
                Ok(s) => bail!("ffmpeg failed ({s}) encoding {}", mp4.display()),
                Err(_) => bail!("--mp4 needs ffmpeg on the PATH (apt-get install ffmpeg); the PNG sequence is in {}", seq.display()),
            }
        }
    } else if args.mp4 {
        bail!("--mp4 encodes the side-by-side sequence, which needs --video DIR");
    }
    Ok(said)
}
