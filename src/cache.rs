//! Where each stage's outputs live, and the hashes that say whether they are up to date.
//!
//! Every output records a hash of the config sections it depends on and of its inputs'
//! hashes: a frame the scene's simulation settings, a mesh the mesh settings and its
//! frame's hash, a PNG the render settings, the stage, the camera and its mesh's hash. A
//! stage's output is up to date when its recorded hash equals the one the current config
//! gives.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::config::{Config, SceneConfig};

/// The program version written into every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// FNV-1a, 64 bit: stable across runs, platforms and Rust versions (unlike `DefaultHasher`).
fn fnv1a(parts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain([0xff]) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

fn json<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// The hashes of one scene under one config.
pub struct Hashes {
    pub sim: String,
    mesh_settings: String,
    render_settings: String,
}

impl Hashes {
    pub fn new(cfg: &Config, scene: &SceneConfig) -> Self {
        Self {
            sim: fnv1a(&["sim", VERSION, &json(&scene.spec()), &scene.frame_rate.to_string()]),
            mesh_settings: json(&cfg.mesh),
            render_settings: json(&(&cfg.render, &scene.stage)),
        }
    }

    /// Hash of the mesh of frame `k`.
    pub fn mesh(&self, k: usize) -> String {
        fnv1a(&["mesh", VERSION, &self.mesh_settings, &self.sim, &k.to_string()])
    }

    /// Hash of the PNG of frame `k` seen by `camera`.
    pub fn render(&self, k: usize, camera: &render::Camera) -> String {
        fnv1a(&["render", VERSION, &self.render_settings, &json(camera), &self.mesh(k)])
    }
}

/// The output folder of one scene: `OUT/<scene>/`.
pub struct Layout {
    pub root: PathBuf,
}

impl Layout {
    pub fn new(out: &Path, scene: &str) -> Self {
        Self { root: out.join(scene) }
    }
    pub fn frames_dir(&self) -> PathBuf {
        self.root.join("frames")
    }
    pub fn frame(&self, k: usize) -> PathBuf {
        self.frames_dir().join(format!("frame_{k:06}.h5"))
    }
    /// The checkpoint after frame `k`: two slots, used in turn, so that a run killed while
    /// writing one still has the other.
    pub fn checkpoint(&self, k: usize) -> PathBuf {
        self.frames_dir().join(format!("checkpoint_{}.h5", k % 2))
    }
    pub fn sim_manifest(&self) -> PathBuf {
        self.frames_dir().join("sim.json")
    }
    pub fn xdmf(&self) -> PathBuf {
        self.frames_dir().join("frames.xdmf")
    }
    pub fn meshes_dir(&self) -> PathBuf {
        self.root.join("meshes")
    }
    pub fn mesh(&self, k: usize) -> PathBuf {
        self.meshes_dir().join(format!("frame_{k:06}.ply"))
    }
    /// The sheet of a real film's particles at frame `k`, where the mesher draws one.
    pub fn film_mesh(&self, k: usize) -> PathBuf {
        self.meshes_dir().join(format!("film_{k:06}.ply"))
    }
    pub fn png_dir(&self, camera: &str) -> PathBuf {
        self.root.join("png").join(camera)
    }
    pub fn png(&self, camera: &str, k: usize) -> PathBuf {
        self.png_dir(camera).join(format!("frame_{k:06}.png"))
    }
}

/// One written frame, as listed in `sim.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct FrameRecord {
    /// Simulated time (s).
    pub time: f64,
    pub step: u64,
    pub particles: usize,
    /// The spray's drops in flight (0 without spray).
    #[serde(default)]
    pub drops: usize,
    /// The datasets the frame holds.
    pub datasets: Vec<String>,
}

/// `frames/sim.json`: what the last simulation run wrote, rewritten after every frame.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SimManifest {
    pub sim_hash: String,
    pub version: String,
    /// Frames 0..frames.len() are written and valid.
    pub frames: Vec<FrameRecord>,
    /// Whether the run reached the scene's end time.
    pub complete: bool,
}

impl SimManifest {
    pub fn read(path: &Path) -> Result<Option<Self>> {
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let m = serde_json::from_str(&text).with_context(|| {
            format!("{} is not a manifest this version wrote; delete it and run `pipeline sim`", path.display())
        })?;
        Ok(Some(m))
    }

    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomic(path, serde_json::to_string_pretty(self)?.as_bytes())
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename; on an error the
/// temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let written = std::fs::write(&tmp, bytes)
        .with_context(|| format!("cannot write {}", tmp.display()))
        .and_then(|_| std::fs::rename(&tmp, path).with_context(|| format!("cannot rename {} into place", path.display())));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// The value of `key` among `(key, value)` pairs.
pub fn lookup<'a>(pairs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_is_stable_and_sensitive() {
        assert_eq!(fnv1a(&["a", "b"]), fnv1a(&["a", "b"]));
        assert_ne!(fnv1a(&["a", "b"]), fnv1a(&["ab"]));
        // FNV-1a of the empty input is its offset basis.
        assert_eq!(fnv1a(&[]), "cbf29ce484222325");
    }
}
