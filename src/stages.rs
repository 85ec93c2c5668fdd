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

    /// The frames of `sel` (all frames by default) checked against the `available` ones.
    pub fn select(&self, sel: &Selection, available: usize) -> Result<Range<usize>> {
        let r = match (&sel.frames, &sel.shard) {
            (_, Some(shard)) => return Ok(shard.frames(available)),
            (None, None) => 0..available,
            (Some(r), None) => r.start..r.end.unwrap_or(available),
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

/// Part `index` of `count` equal parts of the written frames, from `--shard INDEX/COUNT`
/// (a cluster's array task: `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`).
/// Of `n` frames, part `i` is frames `i n / count .. (i + 1) n / count`: the parts cover
/// every frame once, and differ in size by at most one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The frames of this part of `0..available`; empty where there are fewer frames than
    /// parts.
    pub fn frames(&self, available: usize) -> Range<usize> {
        let at = |i: usize| (i as u128 * available as u128 / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a shard: INDEX/COUNT with 0 <= INDEX < COUNT is expected, e.g. 0/8");
        let (a, b) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (a.trim().parse::<usize>().map_err(|_| bad())?, b.trim().parse::<usize>().map_err(|_| bad())?);
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// The frames a stage is asked for: a `--frames` range, a `--shard`, or all.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    pub frames: Option<FrameRange>,
    pub shard: Option<Shard>,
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

    #[test]
    fn shards_cover_every_frame_once() {
        assert_eq!("2/8".parse::<Shard>().unwrap(), Shard { index: 2, count: 8 });
        for bad in ["8/8", "1", "a/2", "0/0", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        for (n, count) in [(18, 4), (3, 5), (0, 2), (100, 7)] {
            let mut next = 0;
            for index in 0..count {
                let r = Shard { index, count }.frames(n);
                assert_eq!(r.start, next, "{n} frames, shard {index}/{count}");
                assert!(r.len() <= n.div_ceil(count));
                next = r.end;
            }
            assert_eq!(next, n);
        }
    }
}
