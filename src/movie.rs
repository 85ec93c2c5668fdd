//! The film users watch: `pipeline all` ends by encoding each camera's PNG sequence into
//! `OUT/<scene>/film_<camera>.mp4` with the ffmpeg program (H.264, yuv420p, so that
//! browsers and players read it), at the playback rate `[movie] fps`. The bubble scenes
//! write a frame per 0.2 ms of simulated time (the high-speed video's 5,000 fps): played at
//! 30 fps, a second of film shows 6 ms, 167 times slower than life, as the video is shown.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use crate::stages::Ctx;

/// `[movie]`: the MP4s of `pipeline all`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Movie {
    /// Encode the MP4s at the end of `pipeline all`. Default true.
    pub encode: bool,
    /// Playback rate, frames per second of film (1/s). Default 30.
    pub fps: f64,
}

impl Default for Movie {
    fn default() -> Self {
        Self { encode: true, fps: 30.0 }
    }
}

/// The MP4 of `camera`: `OUT/<scene>/film_<camera>.mp4`.
pub fn path(ctx: &Ctx, camera: &str) -> PathBuf {
    ctx.layout.root.join(format!("film_{camera}.mp4"))
}

/// Encodes the PNG sequence in `dir` (`frame_000000.png` on, contiguous) to `mp4` at `fps`.
pub fn encode(dir: &Path, mp4: &Path, fps: f64) -> Result<()> {
    let status = Command::new("ffmpeg")
        .args(["-nostdin", "-y", "-loglevel", "error", "-framerate"])
        .arg(format!("{fps}"))
        .args(["-start_number", "0", "-i"])
        .arg(dir.join("frame_%06d.png"))
        .args(["-c:v", "libx264", "-crf", "18", "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        .arg(mp4)
        .status();
    match status {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => bail!("ffmpeg failed ({s}) encoding {} from {}; the PNGs are kept", mp4.display(), dir.display()),
        Err(_) => bail!(
            "encoding {} needs the ffmpeg program on the PATH (apt-get install ffmpeg, or scripts/setup.sh), or `[movie] encode = false`; the PNGs in {} are kept",
            mp4.display(),
            dir.display()
        ),
    }
}

/// Encodes every camera's film; the line `pipeline all` prints.
pub fn run(ctx: &Ctx) -> Result<String> {
    let m = &ctx.cfg.movie;
    if !m.encode {
        return Ok("  movie: off ([movie] encode = false)".into());
    }
    let mut made = Vec::new();
    for cam in ctx.scene.cameras.keys() {
        let dir = ctx.layout.png_dir(cam);
        if !ctx.layout.png(cam, 0).exists() {
            bail!("{} has no frame_000000.png to start the film of camera `{cam}`: run `{}`", dir.display(), ctx.command("render"));
        }
        let mp4 = path(ctx, cam);
        encode(&dir, &mp4, m.fps)?;
        made.push(mp4.display().to_string());
    }
    Ok(format!("  movie: {} at {} fps", made.join(", "), m.fps))
}
