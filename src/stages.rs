//! What every stage shares: the scene it runs on, its outputs' layout and hashes, and the
//! selection of frames.

use std::ops::Range;
use std::path::Path;
use std::str::FromStr;

use anyhow::{bail, Result};

use crate::cache::{Hashes, Layout, SimManifest};
use crate::config::{Config, SceneConfig};
use crate::progress::Reporter;

/// One scene of one config, and where its outputs go.
pub struct Ctx<'a> {
    pub cfg: &'a Config,
    pub name: &'a str,
    pub scene: &'a SceneConfig,
    pub layout: Layout,
    pub hashes: Hashes,
    pub rep: Reporter,
}

impl<'a> Ctx<'a> {
    pub fn new(cfg: &'a Config, scene: Option<&str>, out: &Path, rep: Reporter) -> Result<Self> {
        let (name, scene) = cfg.scene(scene)?;
        Ok(Self { cfg, name, scene, layout: Layout::new(out, name), hashes: Hashes::new(cfg, scene), rep })
    }

    /// The command that regenerates `stage`'s outputs for this scene.
    pub fn command(&self, stage: &str) -> String {
        let config = if self.cfg.path == Path::new("pipeline.toml") { String::new() } else { format!(" --config {}", self.cfg.path.display()) };
        format!("pipeline {stage} --scene {}{config}", self.name)
    }

    /// The frames the simulation has written under the current config: `0..n`.
    pub fn frames_available(&self) -> Result<usize> {
        let path = self.layout.sim_manifest();
        let Some(m) = SimManifest::read(&path)? else {
            bail!("no simulation frames for scene `{}` ({} is missing): run `{}` first", self.name, path.display(), self.command("sim"));
        };
        if m.sim_hash != self.hashes.sim {
            bail!(
                "the frames in {} were simulated with other settings than the config's: run `{}` to regenerate them",
                self.layout.frames_dir().display(),
                self.command("sim")
            );
        }
        Ok(m.frames.len())
    }

    /// `range` (or all frames) checked against the `available` ones.
    pub fn select(&self, range: Option<&FrameRange>, available: usize) -> Result<Range<usize>> {
        let r = match range {
            None => 0..available,
            Some(r) => r.start..r.end.unwrap_or(available),
        };
        if r.end > available {
            bail!(
                "frames {}..{} asked for, but the simulation wrote frames 0..{available} only: run `{}` (with a later --until)",
                r.start,
                r.end,
                self.command("sim")
            );
        }
        Ok(r)
    }
}

/// A half-open range of frame numbers from `--frames`: `A..B`, `A..=B`, `A..` or `A`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRange {
    pub start: usize,
    pub end: Option<usize>,
}

impl FromStr for FrameRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let num = |t: &str| t.trim().parse::<usize>().map_err(|_| format!("`{s}` is not a frame range (A..B, A..=B, A.. or A)"));
        // The frame after `t`, refused where it does not exist (usize::MAX).
        let r = if let Some((a, b)) = s.split_once("..=") {
            let end = num(b)?.checked_add(1).ok_or_else(|| format!("`{s}`: frame {b} is past the last frame number this program counts"))?;
            FrameRange { start: num(a)?, end: Some(end) }
        } else if let Some((a, b)) = s.split_once("..") {
            FrameRange { start: num(a)?, end: if b.trim().is_empty() { None } else { Some(num(b)?) } }
        } else {
            let a = num(s)?;
            let end = a.checked_add(1).ok_or_else(|| format!("`{s}`: frame {a} is past the last frame number this program counts"))?;
            FrameRange { start: a, end: Some(end) }
        };
        if matches!(r.end, Some(e) if e <= r.start) {
            return Err(format!("`{s}` is an empty frame range"));
        }
        Ok(r)
    }
}

/// One line per stage at the end of a run.
/// `unit` names what was counted (frames, images).
pub fn summary(stage: &str, count: usize, unit: &str, skipped: usize, wall_s: f64, detail: &str) -> String {
    let per = unit.trim_end_matches('s');
    let rate = if wall_s > 0.0 && count > 0 { format!(", {:.3} s/{per}", wall_s / count as f64) } else { String::new() };
    let skip = if skipped > 0 { format!(" ({skipped} up to date, skipped)") } else { String::new() };
    format!("{stage:>7}: {count} {unit} in {wall_s:.2} s{rate}{skip}{detail}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges_parse() {
        assert_eq!("2..5".parse::<FrameRange>().unwrap(), FrameRange { start: 2, end: Some(5) });
        assert_eq!("2..=5".parse::<FrameRange>().unwrap(), FrameRange { start: 2, end: Some(6) });
        assert_eq!("3..".parse::<FrameRange>().unwrap(), FrameRange { start: 3, end: None });
        assert_eq!("7".parse::<FrameRange>().unwrap(), FrameRange { start: 7, end: Some(8) });
        assert!("5..2".parse::<FrameRange>().is_err());
        assert!("x..2".parse::<FrameRange>().is_err());
        assert!(format!("0..={}", usize::MAX).parse::<FrameRange>().unwrap_err().contains("past the last frame"));
    }
}
