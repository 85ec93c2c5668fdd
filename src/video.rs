//! High-speed video for `pipeline compare`: a folder of frame images, or a video file that
//! the `ffmpeg` program decodes (AVI, MP4, MOV, MKV: whatever the local ffmpeg reads).
//!
//! Video frame `n` is the `n`-th image of the folder in name order, or the `n`-th frame the
//! decoder returns (`-fps_mode passthrough`: no frame duplicated or dropped to fit a rate).
//! A file's frame rate is read with `ffprobe` where the file records one; a high-speed
//! camera's software often writes its files with a playback rate (30 fps, say) rather than
//! the recording rate, which `--video-fps` then gives instead.
//!
//! Frames are read in one pass, in order, and only those asked for are kept: a file is
//! streamed from ffmpeg as PPM images and never decoded whole into memory.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{bail, Context, Result};
use image::RgbImage;

/// Where the video frames come from.
pub enum Video {
    /// Image files (PNG or JPEG), in name order.
    Folder(Vec<PathBuf>),
    /// A video file decoded by ffmpeg.
    File(PathBuf),
}

/// How to install ffmpeg, for messages.
const INSTALL: &str = "install it with `apt-get install ffmpeg` (scripts/setup.sh does), or export the video's frames as PNG files into a folder and pass that folder";

impl Video {
    /// The video at `path`: a folder of frames or a file.
    pub fn open(path: &Path) -> Result<Self> {
        if path.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(path)
                .with_context(|| format!("cannot read the video folder {}", path.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| ["png", "jpg", "jpeg"].contains(&x.to_string_lossy().to_lowercase().as_str())))
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("no PNG or JPEG frames in the video folder {}: --video takes a video file or a folder of frame images", path.display());
            }
            return Ok(Video::Folder(files));
        }
        if !path.exists() {
            bail!("the video {} does not exist: --video takes a video file (AVI, MP4, MOV, ...) or a folder of frame images", path.display());
        }
        Ok(Video::File(path.to_path_buf()))
    }

    /// The frame rate (1/s) the video records, where it records one: `None` for a folder
    /// and for a file without a rate.
    pub fn recorded_fps(&self) -> Result<Option<f64>> {
        let Video::File(path) = self else { return Ok(None) };
        let out = Command::new("ffprobe")
            .args(["-v", "error", "-select_streams", "v:0", "-show_entries", "stream=avg_frame_rate,r_frame_rate", "-of", "default=noprint_wrappers=1"])
            .arg(path)
            .stdin(Stdio::null())
            .output()
            .map_err(|e| missing_program("ffprobe", path, e))?;
        let text = String::from_utf8_lossy(&out.stdout);
        if !out.status.success() || text.trim().is_empty() {
            bail!(
                "ffprobe finds no video stream in {}: {}; check that the file plays (`ffplay {}`), or export its frames as PNG files into a folder and pass that folder",
                path.display(),
                first_line(&out.stderr).unwrap_or("the file holds no video"),
                path.display()
            );
        }
        // avg_frame_rate is the mean over the file; r_frame_rate the container's base rate.
        let rate = |key: &str| text.lines().find_map(|l| l.strip_prefix(key)).and_then(parse_rate);
        Ok(rate("avg_frame_rate=").or_else(|| rate("r_frame_rate=")))
    }

    /// Calls `f(n, image)` for each wanted frame `n` that the video has, in increasing `n`.
    /// Returns the number of frames read (at least up to the last wanted one, or the whole
    /// video where it is shorter).
    pub fn for_each(&self, wanted: &BTreeSet<usize>, mut f: impl FnMut(usize, RgbImage) -> Result<()>) -> Result<usize> {
        let Some(&last) = wanted.last() else { return Ok(0) };
        match self {
            Video::Folder(files) => {
                for &n in wanted.iter().filter(|&&n| n < files.len()) {
                    let img = image::open(&files[n]).with_context(|| format!("cannot read the video frame {}", files[n].display()))?;
                    f(n, img.to_rgb8())?;
                }
                Ok(files.len().min(last + 1))
            }
            Video::File(path) => decode(path, wanted, last, &mut f),
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Video::Folder(files) => format!("{} frames in a folder", files.len()),
            Video::File(path) => path.display().to_string(),
        }
    }
}

/// "1/3" or "30000/1001" or "25" to frames per second; `None` for "0/0" (unknown).
fn parse_rate(s: &str) -> Option<f64> {
    let s = s.trim();
    let v = match s.split_once('/') {
        Some((a, b)) => a.trim().parse::<f64>().ok()? / b.trim().parse::<f64>().ok()?,
        None => s.parse::<f64>().ok()?,
    };
    (v.is_finite() && v > 0.0).then_some(v)
}

fn first_line(bytes: &[u8]) -> Option<&str> {
    std::str::from_utf8(bytes).ok()?.lines().map(str::trim).find(|l| !l.is_empty())
}

fn missing_program(program: &str, video: &Path, e: std::io::Error) -> anyhow::Error {
    if e.kind() == std::io::ErrorKind::NotFound {
        anyhow::anyhow!("reading the video file {} needs the `{program}` program, which is not on the PATH: {INSTALL}", video.display())
    } else {
        anyhow::anyhow!("cannot run `{program}` to read the video file {}: {e}", video.display())
    }
}

/// Streams frames 0..=last of `path` from ffmpeg as binary PPM (P6) images.
fn decode(path: &Path, wanted: &BTreeSet<usize>, last: usize, f: &mut impl FnMut(usize, RgbImage) -> Result<()>) -> Result<usize> {
    let mut child = Command::new("ffmpeg")
        .args(["-nostdin", "-v", "error", "-i"])
        .arg(path)
        .args(["-map", "0:v:0", "-fps_mode", "passthrough", "-frames:v"])
        .arg((last + 1).to_string())
        .args(["-f", "image2pipe", "-c:v", "ppm", "-pix_fmt", "rgb24", "-"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| missing_program("ffmpeg", path, e))?;
    // stderr is drained on its own thread so that a chatty decoder cannot block.
    let mut stderr = child.stderr.take().expect("stderr is piped");
    let errors = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = stderr.read_to_end(&mut s);
        s
    });
    let mut input = BufReader::new(child.stdout.take().expect("stdout is piped"));
    let mut n = 0;
    let result = (|| -> Result<()> {
        while let Some(img) = read_ppm(&mut input).with_context(|| format!("frame {n} of {} as ffmpeg decoded it", path.display()))? {
            if wanted.contains(&n) {
                f(n, img)?;
            }
            n += 1;
        }
        Ok(())
    })();
    drop(input);
    let status = child.wait().with_context(|| format!("waiting for ffmpeg decoding {}", path.display()))?;
    let errors = errors.join().unwrap_or_default();
    result?;
    if !status.success() || n == 0 {
        bail!(
            "ffmpeg cannot decode {} ({}): {}; check that the file plays (`ffplay {}`), or export its frames as PNG files into a folder and pass that folder",
            path.display(),
            if status.success() { "no video frame in it".to_string() } else { status.to_string() },
            first_line(&errors).unwrap_or("no message"),
            path.display()
        );
    }
    Ok(n)
}

/// One binary PPM image from `r`, or `None` at the end of the stream.
fn read_ppm(r: &mut impl BufRead) -> Result<Option<RgbImage>> {
    if r.fill_buf()?.is_empty() {
        return Ok(None);
    }
    // Header: "P6", width, height, maxval, each separated by white space (no comments from
    // ffmpeg), then exactly one white-space byte before the pixels.
    let mut fields = Vec::new();
    while fields.len() < 4 {
        let mut tok = Vec::new();
        loop {
            let mut b = [0u8];
            if r.read(&mut b)? == 0 {
                bail!("the PPM stream ends inside a header");
            }
            if b[0].is_ascii_whitespace() {
                if !tok.is_empty() {
                    break;
                }
            } else {
                tok.push(b[0]);
            }
        }
        fields.push(String::from_utf8_lossy(&tok).to_string());
    }
    let num = |s: &str| s.parse::<u32>().map_err(|_| anyhow::anyhow!("bad PPM header field `{s}`"));
    if fields[0] != "P6" || num(&fields[3])? != 255 {
        bail!("unexpected PPM header {fields:?} (8-bit P6 expected)");
    }
    let (w, h) = (num(&fields[1])?, num(&fields[2])?);
    let mut px = vec![0u8; w as usize * h as usize * 3];
    r.read_exact(&mut px).context("the PPM stream ends inside an image")?;
    Ok(RgbImage::from_raw(w, h, px))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_parse() {
        assert_eq!(parse_rate("25/1"), Some(25.0));
        assert!((parse_rate("30000/1001").unwrap() - 29.97).abs() < 1e-2);
        assert_eq!(parse_rate("0/0"), None);
        assert_eq!(parse_rate("5000"), Some(5000.0));
    }

    #[test]
    fn ppm_stream_reads_image_by_image() {
        let mut s = b"P6\n2 1\n255\n".to_vec();
        s.extend([1, 2, 3, 4, 5, 6]);
        s.extend(b"P6 1 1 255\n");
        s.extend([7, 8, 9]);
        let mut r = std::io::Cursor::new(s);
        let a = read_ppm(&mut r).unwrap().unwrap();
        assert_eq!((a.width(), a.height(), a.get_pixel(1, 0).0), (2, 1, [4, 5, 6]));
        let b = read_ppm(&mut r).unwrap().unwrap();
        assert_eq!(b.get_pixel(0, 0).0, [7, 8, 9]);
        assert!(read_ppm(&mut r).unwrap().is_none());
    }
}
