//! `pipeline compare`: simulation frames next to high-speed video, like the paper's Fig. 8.
//!
//! A contact sheet of the rendered frames at given times, each labelled with its time;
//! with `--video FILE` (any video the `ffmpeg` program reads, see [`crate::video`]) or
//! `--video DIR` (image files, sorted by name, one per video frame), the video's frame under
//! each simulated one on the sheet, and video and simulation side by side as a PNG
//! sequence of every simulated frame, optionally encoded to MP4 by ffmpeg.
//!
//! Simulated time `t` is shown next to video frame `round((t + offset) fps)`, where `fps`
//! is `--video-fps` or, for a file, the rate the file records, and `offset` is
//! `--video-offset`, the video time (s) at the simulation's t = 0:
//!
//! ```text
//! video frames   0    1    2    3    4    5    6    7    8    9   ...   (fps = 100 1/s)
//!                          |              |              |
//! sim t (s)               0.0            0.03           0.06  ...       (offset = 0.02 s)
//! ```

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use image::{imageops, RgbImage};

use crate::label;
use crate::stages::Ctx;
use crate::video::Video;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The camera whose frames to use (default: `side`, or the scene's first camera).
    #[arg(long)]
    pub camera: Option<String>,
    /// Times on the contact sheet, in milliseconds (finite, >= 0).
    #[arg(long, value_delimiter = ',', default_value = "0,2,4,6,10,41", value_parser = crate::cli::non_negative)]
    pub times_ms: Vec<f64>,
    /// High-speed video: a file ffmpeg reads (AVI, MP4, MOV, ...) or a folder of frame
    /// images (PNG or JPEG) in name order.
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Frames per second at which the video was recorded (finite, > 0). Default: the rate
    /// a video file records; needed for a folder, and for a file whose recorded rate is a
    /// playback rate rather than the camera's.
    #[arg(long, value_parser = rate)]
    pub video_fps: Option<f64>,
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

/// `a` over `b`, `b` scaled to `a`'s width.
fn stacked(a: &RgbImage, b: &RgbImage) -> RgbImage {
    let b = if b.width() != a.width() {
        imageops::resize(b, a.width(), b.height() * a.width() / b.width().max(1), imageops::FilterType::Triangle)
    } else {
        b.clone()
    };
    let mut out = RgbImage::new(a.width(), a.height() + b.height());
    imageops::replace(&mut out, a, 0, 0);
    imageops::replace(&mut out, &b, 0, a.height() as i64);
    out
}

/// What a video frame is wanted for.
enum Use {
    /// The contact sheet's tile `i`.
    Tile(usize),
    /// The side-by-side sequence's frame of simulated frame `k`.
    Sequence(usize),
}

pub fn run(ctx: &Ctx, args: &CompareArgs) -> Result<String> {
    let cams = &ctx.scene.cameras;
    let camera = match &args.camera {
        Some(c) if cams.contains_key(c) => c.clone(),
        Some(c) => bail!("scene `{}` has no camera `{c}`; its cameras: {}", ctx.name, cams.keys().cloned().collect::<Vec<_>>().join(", ")),
        None => if cams.contains_key("side") { "side".into() } else { cams.keys().next().cloned().unwrap_or_default() },
    };
    if args.mp4 && args.video.is_none() {
        bail!("--mp4 encodes the side-by-side sequence, which needs --video FILE or --video DIR");
    }
    let available = ctx.frames_available()?;
    let frame_of = |t: f64| ((t * ctx.scene.frame_rate).round() as usize).min(available.saturating_sub(1));
    let png = |k: usize| -> Result<RgbImage> {
        let p = ctx.layout.png(&camera, k);
        if !p.exists() {
            bail!("{} is missing: run `{}`", p.display(), ctx.command("render"));
        }
        load(&p)
    };
    let dir = ctx.layout.root.join("compare");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let sim_tile = |ms: f64| -> Result<RgbImage> { Ok(labelled(&png(frame_of(ms * 1e-3))?, &format!("sim t = {ms:.1} ms"))) };

    let Some(path) = &args.video else {
        // The contact sheet alone: one tile per time, three to a row.
        let tiles = args.times_ms.iter().map(|&ms| sim_tile(ms)).collect::<Result<Vec<_>>>()?;
        let sheet_path = write_sheet(ctx, &dir, &camera, &tiles, 3)?;
        return Ok(format!("compare: contact sheet {}", sheet_path.display()));
    };

    let video = Video::open(path)?;
    let (fps, fps_from) = match (args.video_fps, video.recorded_fps()?) {
        (Some(f), _) => (f, "--video-fps"),
        (None, Some(f)) => (f, "the file"),
        (None, None) => match &video {
            Video::Folder(_) => bail!("a folder of video frames records no frame rate: give the camera's with --video-fps (e.g. --video-fps 5000)"),
            Video::File(p) => bail!("the video file {} records no frame rate: give the camera's with --video-fps (e.g. --video-fps 5000)", p.display()),
        },
    };
    // The video frame beside simulated time t (s), if it is not before the video's start.
    let index = |t: f64| -> Option<usize> {
        let n = ((t + args.video_offset) * fps).round();
        (n >= 0.0 && n < usize::MAX as f64).then_some(n as usize)
    };
    let mut uses: BTreeMap<usize, Vec<Use>> = BTreeMap::new();
    for (i, &ms) in args.times_ms.iter().enumerate() {
        if let Some(n) = index(ms * 1e-3) {
            uses.entry(n).or_default().push(Use::Tile(i));
        }
    }
    for k in 0..available {
        if let Some(n) = index(k as f64 / ctx.scene.frame_rate) {
            uses.entry(n).or_default().push(Use::Sequence(k));
        }
    }

    // The side-by-side sequence is written as its video frames are decoded, in order;
    // the frames of an earlier run go first, so that the sequence has no stale tail.
    let seq = dir.join(&camera);
    std::fs::create_dir_all(&seq).with_context(|| format!("cannot create {}", seq.display()))?;
    for e in std::fs::read_dir(&seq).with_context(|| format!("cannot read {}", seq.display()))? {
        let p = e?.path();
        if p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("frame_")) {
            std::fs::remove_file(&p).with_context(|| format!("cannot remove the old {}", p.display()))?;
        }
    }
    let mut tile_video: Vec<Option<RgbImage>> = vec![None; args.times_ms.len()];
    let mut written = 0usize;
    let wanted: BTreeSet<usize> = uses.keys().copied().collect();
    let read = video.for_each(&wanted, |n, frame| {
        for u in &uses[&n] {
            match *u {
                Use::Tile(i) => tile_video[i] = Some(labelled(&frame, &format!("video t = {:.1} ms", args.times_ms[i]))),
                Use::Sequence(k) => {
                    let t = k as f64 / ctx.scene.frame_rate;
                    let pair = side_by_side(&labelled(&frame, &format!("video t = {:.1} ms", t * 1e3)), &labelled(&png(k)?, &format!("sim t = {:.1} ms", t * 1e3)));
                    let text = [("time", format!("{t}")), ("sim_frame", k.to_string()), ("video_frame", n.to_string())];
                    render::write_png(&seq.join(format!("frame_{written:06}.png")), &pair, &text)?;
                    written += 1;
                }
            }
        }
        Ok(())
    })?;

    // The contact sheet: per time the simulated frame with the video's under it, three to
    // a row.
    // A time before or after the video gets a blank tile of the video's size.
    let video_size = tile_video.iter().flatten().next().map(|v| v.dimensions());
    let mut tiles = Vec::new();
    for (i, &ms) in args.times_ms.iter().enumerate() {
        let sim = sim_tile(ms)?;
        let left = tile_video[i].take().unwrap_or_else(|| {
            let (w, h) = video_size.unwrap_or(sim.dimensions());
            let mut blank = RgbImage::from_pixel(w, h, image::Rgb([20, 20, 20]));
            label::draw(&mut blank, 6, 5, 2, [255, 255, 255], &format!("no video at {ms:.1} ms"));
            blank
        });
        tiles.push(stacked(&sim, &left));
    }
    let sheet_path = write_sheet(ctx, &dir, &camera, &tiles, 3)?;
    let mut said = format!(
        "compare: video {} at {fps} fps (from {fps_from}), {read} video frames read; contact sheet {}, {written} side-by-side frames in {}",
        video.describe(),
        sheet_path.display(),
        seq.display()
    );
    if written == 0 {
        said += &format!(" (no simulated frame falls within the video: check --video-offset {} and the frame rate)", args.video_offset);
    }
    if args.mp4 && written > 0 {
        let mp4 = dir.join(format!("{camera}.mp4"));
        let status = std::process::Command::new("ffmpeg")
            .args(["-nostdin", "-y", "-loglevel", "error", "-framerate", "30", "-i"])
            .arg(seq.join("frame_%06d.png"))
            .args(["-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .arg(&mp4)
            .status();
        match status {
            Ok(s) if s.success() => said += &format!(", {}", mp4.display()),
            Ok(s) => bail!("ffmpeg failed ({s}) encoding {}; the PNG sequence is in {}", mp4.display(), seq.display()),
            Err(_) => bail!("--mp4 needs the ffmpeg program on the PATH (apt-get install ffmpeg, or scripts/setup.sh); the PNG sequence is in {}", seq.display()),
        }
    }
    Ok(said)
}

/// The contact sheet of `tiles`, `per_row` to a row, to `DIR/contact_<camera>.png`.
fn write_sheet(ctx: &Ctx, dir: &Path, camera: &str, tiles: &[RgbImage], per_row: usize) -> Result<PathBuf> {
    let (tw, th) = (tiles.iter().map(|t| t.width()).max().unwrap_or(1), tiles.iter().map(|t| t.height()).max().unwrap_or(1));
    let rows = tiles.len().div_ceil(per_row) as u32;
    let mut sheet = RgbImage::from_pixel(tw * per_row as u32, th * rows, image::Rgb([20, 20, 20]));
    for (n, tile) in tiles.iter().enumerate() {
        let (c, r) = ((n % per_row) as u32, (n / per_row) as u32);
        imageops::replace(&mut sheet, tile, (c * tw) as i64, (r * th) as i64);
    }
    let path = dir.join(format!("contact_{camera}.png"));
    render::write_png(&path, &sheet, &[("scene", ctx.name.to_string()), ("camera", camera.to_string())])?;
    Ok(path)
}
