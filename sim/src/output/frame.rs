//! Particle frames in HDF5: one file per output frame.
//!
//! Layout (`N` particles):
//!
//! | name       | type        | content                                                  |
//! |------------|-------------|----------------------------------------------------------|
//! | `position` | f64, N x 3  | m                                                        |
//! | `velocity` | f64, N x 3  | m/s                                                      |
//! | `pressure` | f64, N      | Pa (gauge)                                               |
//! | `kind`     | u8, N       | 0 water, 1 free-surface water, 2 film, 3 air, 4 wall     |
//! | `id`       | u32, N      | stable across frames                                     |
//! | `film_mass`| f64, N      | kg: the mass of real film a film particle stands for; 0 for other kinds |
//! | `rim`      | u8, N       | 1: the particle is part of a hole's rim (a thread of gathered film), else 0 |
//!
//! `film_mass` and `rim` are written only by a film model whose particles carry a real
//! film's mass (the rim film, `sim::film::rim`): its intact film is a thin sheet and its
//! rims a thread whose thickness follows the mass it has gathered.
//!
//! A scene with spray ([`crate::models::spray`]) adds its drops in flight (`M` of them,
//! possibly none):
//!
//! | name            | type        | content                                            |
//! |-----------------|-------------|----------------------------------------------------|
//! | `drop_position` | f64, M x 3  | m                                                  |
//! | `drop_velocity` | f64, M x 3  | m/s                                                |
//! | `drop_diameter` | f64, M      | m                                                  |
//! | `drop_id`       | u32, M      | in the order the drops were shed                   |
//!
//! and the film's mass account as attributes (kg): `film_mass_start`, `film_mass_to_water`
//! (rim that reached the water), `drop_mass_to_water`, `drop_mass_left` (drops that left
//! the tank).
//!
//! Attributes: `time` (s), `step`, `l0` (m), `scene`, `config_hash`, `version`,
//! `kind_names`. A dataset that a scene does not produce is left out. A frame is written
//! under a temporary name and renamed into place, so a killed run never leaves half a frame.
//!
//! Each file is then sealed by a sidecar `<name>.crc32` holding the CRC-32 of its bytes.
//! Readers check the seal before the HDF5 library opens the file: a truncated, corrupted or
//! foreign file is refused with an error, since libhdf5 itself may crash on one.

use std::path::{Path, PathBuf};

use hdf5::types::VarLenUnicode;

use crate::particles::{Kind, Particles};

/// The format version written to every frame; readers refuse other versions.
pub const FORMAT_VERSION: u32 = 1;

#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The cause is the error's source (printed once, by the caller's cause chain).
    #[error("cannot write frame {path}")]
    Write { path: PathBuf, source: Box<dyn std::error::Error + Send + Sync> },
    #[error("cannot read frame {path}: {what}")]
    Read { path: PathBuf, what: String },
}

/// A libhdf5 failure in one line: the system's reason from its error stack
/// (`error message = 'No space left on device'`) and the call that met it, where the stack
/// names one, else the stack's first line.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Hdf5Failure(String);

/// The write error of `path` for the libhdf5 error `e`.
pub fn write_error(path: &Path, e: hdf5::Error) -> FrameError {
    let full = e.to_string();
    let call: Vec<&str> = full.lines().next().unwrap_or("").split(": ").take(2).collect();
    let text = match full.split("error message = '").nth(1).and_then(|r| r.split('\'').next()) {
        Some(reason) => format!("{reason} ({})", call.join(": ")),
        None => call.join(": "),
    };
    FrameError::Write { path: path.to_path_buf(), source: Box::new(Hdf5Failure(text)) }
}

/// Passes `written` on; on an error first removes what a write to `path` through the
/// temporary file `tmp` may have left (the file and its seal's temporary).
pub fn discard_on_error(tmp: &Path, path: &Path, written: Result<(), FrameError>) -> Result<(), FrameError> {
    if written.is_err() {
        let _ = std::fs::remove_file(tmp);
        let _ = std::fs::remove_file(path.with_extension("crc32.tmp"));
    }
    written
}

fn seal_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".crc32");
    PathBuf::from(s)
}

fn crc_of(path: &Path) -> std::io::Result<u32> {
    let bytes = std::fs::read(path)?;
    let mut h = crc32fast::Hasher::new();
    h.update(&bytes);
    Ok(h.finalize())
}

/// Seals the finished temporary file `tmp` as `path`: writes the seal of its bytes, then
/// renames it into place, so that a file under its final name always has its seal.
pub fn seal_and_rename(tmp: &Path, path: &Path) -> Result<(), FrameError> {
    let wrap = |e: std::io::Error| FrameError::Write { path: path.to_path_buf(), source: Box::new(e) };
    let crc = crc_of(tmp).map_err(wrap)?;
    let (seal, seal_tmp) = (seal_path(path), path.with_extension("crc32.tmp"));
    std::fs::write(&seal_tmp, format!("{crc:08x}\n")).map_err(wrap)?;
    std::fs::rename(&seal_tmp, &seal).map_err(wrap)?;
    std::fs::rename(tmp, path).map_err(wrap)
}

/// Seals a finished file in place.
pub fn seal(path: &Path) -> Result<(), FrameError> {
    let wrap = |e: std::io::Error| FrameError::Write { path: path.to_path_buf(), source: Box::new(e) };
    let crc = crc_of(path).map_err(wrap)?;
    std::fs::write(seal_path(path), format!("{crc:08x}\n")).map_err(wrap)
}

/// Checks `path` against its seal.
pub fn verify(path: &Path) -> Result<(), FrameError> {
    let err = |what: String| FrameError::Read { path: path.to_path_buf(), what };
    if !path.exists() {
        return Err(err("no such file".into()));
    }
    let seal = seal_path(path);
    let want = std::fs::read_to_string(&seal)
        .map_err(|_| err(format!("no seal {}: not a complete file written by this program", seal.display())))?;
    let got = crc_of(path).map_err(|e| err(e.to_string()))?;
    if u32::from_str_radix(want.trim(), 16).ok() != Some(got) {
        return Err(err("its contents do not match its seal: the file is truncated or corrupted".into()));
    }
    Ok(())
}

/// Frame metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameMeta {
    /// Simulated time (s).
    pub time: f64,
    pub step: u64,
    /// Particle spacing (m).
    pub l0: f64,
    pub scene: String,
    /// Hash of the config sections the frame depends on (hex).
    pub config_hash: String,
    /// Version of the program that wrote it.
    pub version: String,
}

/// The real film's datasets (see the module doc): per particle, the film's mass (kg, 0 for
/// other kinds) and whether it is part of a rim.
#[derive(Debug, Clone, PartialEq)]
pub struct FilmMass {
    pub mass: Vec<f64>,
    pub rim: Vec<bool>,
}

/// The spray's drops in a frame, and the film's mass account (kg; see the module doc).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameDrops {
    pub position: Vec<[f64; 3]>,
    pub velocity: Vec<[f64; 3]>,
    pub diameter: Vec<f64>,
    pub id: Vec<u32>,
    pub film_mass_start: f64,
    pub film_mass_to_water: f64,
    pub drop_mass_to_water: f64,
    pub drop_mass_left: f64,
}

impl FrameDrops {
    /// The drops of `state` and its film's account.
    pub fn of(state: &crate::state::State) -> Self {
        let (d, c) = (&state.drops, &state.counters);
        Self {
            position: d.position.iter().map(|p| p.to_array()).collect(),
            velocity: d.velocity.iter().map(|p| p.to_array()).collect(),
            diameter: d.diameter.clone(),
            id: d.id.clone(),
            film_mass_start: c.film_mass_start,
            film_mass_to_water: c.film_mass_to_water,
            drop_mass_to_water: c.drop_mass_to_water,
            drop_mass_left: c.drop_mass_left,
        }
    }
}

/// A frame as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub meta: FrameMeta,
    pub position: Vec<[f64; 3]>,
    pub velocity: Option<Vec<[f64; 3]>>,
    pub pressure: Option<Vec<f64>>,
    pub kind: Vec<u8>,
    pub id: Vec<u32>,
    /// Present in the frames of a film model with a real film's mass.
    pub film: Option<FilmMass>,
    /// Present in the frames of a scene with spray.
    pub drops: Option<FrameDrops>,
}

fn attr_str(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v: VarLenUnicode = value.parse().map_err(|e| hdf5::Error::from(format!("{e}")))?;
    loc.new_attr::<VarLenUnicode>().create(name)?.write_scalar(&v)
}

fn flat3(v: &[glam::DVec3]) -> Vec<f64> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

/// Writes `particles` (and the real film's datasets, where the model has them) to `path`
/// (via `path` + `.tmp` and a rename); on an error no temporary file is left.
pub fn write(path: &Path, particles: &Particles, film: Option<&FilmMass>, drops: Option<&FrameDrops>, meta: &FrameMeta) -> Result<(), FrameError> {
    let tmp = path.with_extension("h5.tmp");
    discard_on_error(&tmp, path, write_sealed(&tmp, path, particles, film, drops, meta))
}

fn write_sealed(tmp: &Path, path: &Path, particles: &Particles, film: Option<&FilmMass>, drops: Option<&FrameDrops>, meta: &FrameMeta) -> Result<(), FrameError> {
    let wrap = |e: hdf5::Error| write_error(path, e);
    {
        let f = hdf5::File::create(tmp).map_err(wrap)?;
        let n = particles.len();
        let write3 = |name: &str, v: &[glam::DVec3]| -> hdf5::Result<()> {
            f.new_dataset::<f64>().shape((n, 3)).create(name)?.write_raw(&flat3(v)[..])
        };
        write3("position", &particles.position).map_err(wrap)?;
        write3("velocity", &particles.velocity).map_err(wrap)?;
        f.new_dataset::<f64>().shape(n).create("pressure").and_then(|d| d.write_raw(&particles.pressure[..])).map_err(wrap)?;
        let kind: Vec<u8> = particles.kind.iter().map(|k| k.frame_code()).collect();
        f.new_dataset::<u8>().shape(n).create("kind").and_then(|d| d.write_raw(&kind[..])).map_err(wrap)?;
        f.new_dataset::<u32>().shape(n).create("id").and_then(|d| d.write_raw(&particles.id[..])).map_err(wrap)?;
        if let Some(film) = film {
            f.new_dataset::<f64>().shape(n).create("film_mass").and_then(|d| d.write_raw(&film.mass[..])).map_err(wrap)?;
            let rim: Vec<u8> = film.rim.iter().map(|&r| r as u8).collect();
            f.new_dataset::<u8>().shape(n).create("rim").and_then(|d| d.write_raw(&rim[..])).map_err(wrap)?;
        }
        if let Some(d) = drops {
            write_drops(&f, d).map_err(wrap)?;
        }
        let attrs = || -> hdf5::Result<()> {
            f.new_attr::<f64>().create("time")?.write_scalar(&meta.time)?;
            f.new_attr::<u64>().create("step")?.write_scalar(&meta.step)?;
            f.new_attr::<f64>().create("l0")?.write_scalar(&meta.l0)?;
            f.new_attr::<u32>().create("format_version")?.write_scalar(&FORMAT_VERSION)?;
            attr_str(&f, "scene", &meta.scene)?;
            attr_str(&f, "config_hash", &meta.config_hash)?;
            attr_str(&f, "version", &meta.version)?;
            attr_str(&f, "kind_names", &Kind::FRAME_NAMES.join(","))
        };
        attrs().map_err(wrap)?;
        f.close().map_err(wrap)?;
    }
    seal_and_rename(tmp, path)
}

fn write_drops(f: &hdf5::File, d: &FrameDrops) -> hdf5::Result<()> {
    let m = d.diameter.len();
    let flat = |v: &[[f64; 3]]| -> Vec<f64> { v.iter().flatten().copied().collect() };
    f.new_dataset::<f64>().shape((m, 3)).create("drop_position")?.write_raw(&flat(&d.position))?;
    f.new_dataset::<f64>().shape((m, 3)).create("drop_velocity")?.write_raw(&flat(&d.velocity))?;
    f.new_dataset::<f64>().shape(m).create("drop_diameter")?.write_raw(&d.diameter)?;
    f.new_dataset::<u32>().shape(m).create("drop_id")?.write_raw(&d.id)?;
    for (name, v) in [
        ("film_mass_start", d.film_mass_start),
        ("film_mass_to_water", d.film_mass_to_water),
        ("drop_mass_to_water", d.drop_mass_to_water),
        ("drop_mass_left", d.drop_mass_left),
    ] {
        f.new_attr::<f64>().create(name)?.write_scalar(&v)?;
    }
    Ok(())
}

/// The drops of a frame, where it has them, each diameter checked.
fn read_drops(f: &hdf5::File, err: &dyn Fn(String) -> FrameError) -> Result<Option<FrameDrops>, FrameError> {
    if !f.link_exists("drop_diameter") {
        return Ok(None);
    }
    let f64s = |name: &str| f.dataset(name).and_then(|d| d.read_raw::<f64>()).map_err(|e| err(format!("dataset `{name}`: {e}")));
    let diameter = f64s("drop_diameter")?;
    let m = diameter.len();
    let v3 = |name: &str| -> Result<Vec<[f64; 3]>, FrameError> {
        let raw = f64s(name)?;
        if raw.len() != 3 * m {
            return Err(err(format!("dataset `{name}` has {} values, expected {m} x 3 (one per drop of `drop_diameter`)", raw.len())));
        }
        Ok(raw.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    };
    let (position, velocity) = (v3("drop_position")?, v3("drop_velocity")?);
    let id: Vec<u32> = f.dataset("drop_id").and_then(|d| d.read_raw()).map_err(|e| err(format!("dataset `drop_id`: {e}")))?;
    if id.len() != m {
        return Err(err(format!("dataset `drop_id` has {} values, expected {m}", id.len())));
    }
    if let Some((k, d)) = diameter.iter().enumerate().find(|(_, d)| !(d.is_finite() && **d > 0.0)) {
        return Err(err(format!("dataset `drop_diameter` gives drop {k} the diameter {d} m: a drop's diameter is a positive length; re-simulate the frame")));
    }
    let attr = |name: &str| f.attr(name).and_then(|a| a.read_scalar::<f64>()).map_err(|e| err(format!("attribute `{name}`: {e}")));
    Ok(Some(FrameDrops {
        position,
        velocity,
        diameter,
        id,
        film_mass_start: attr("film_mass_start")?,
        film_mass_to_water: attr("film_mass_to_water")?,
        drop_mass_to_water: attr("drop_mass_to_water")?,
        drop_mass_left: attr("drop_mass_left")?,
    }))
}

/// Reads the metadata of a frame only.
pub fn read_meta(path: &Path) -> Result<FrameMeta, FrameError> {
    let f = open(path)?;
    meta_of(&f, path)
}

fn open(path: &Path) -> Result<hdf5::File, FrameError> {
    verify(path)?;
    hdf5::File::open(path).map_err(|e| FrameError::Read {
        path: path.to_path_buf(),
        what: format!("not a readable HDF5 file ({e})"),
    })
}

fn meta_of(f: &hdf5::File, path: &Path) -> Result<FrameMeta, FrameError> {
    let err = |what: String| FrameError::Read { path: path.to_path_buf(), what };
    let version: u32 = f
        .attr("format_version")
        .and_then(|a| a.read_scalar())
        .map_err(|_| err("no `format_version` attribute: not a frame written by this program".into()))?;
    if version != FORMAT_VERSION {
        return Err(err(format!("frame format version {version}, this program reads {FORMAT_VERSION}")));
    }
    let num = |name: &str| f.attr(name).and_then(|a| a.read_scalar::<f64>()).map_err(|e| err(format!("attribute `{name}`: {e}")));
    let text = |name: &str| {
        f.attr(name)
            .and_then(|a| a.read_scalar::<VarLenUnicode>())
            .map(|s| s.as_str().to_string())
            .map_err(|e| err(format!("attribute `{name}`: {e}")))
    };
    Ok(FrameMeta {
        time: num("time")?,
        step: f.attr("step").and_then(|a| a.read_scalar::<u64>()).map_err(|e| err(format!("attribute `step`: {e}")))?,
        l0: num("l0")?,
        scene: text("scene")?,
        config_hash: text("config_hash")?,
        version: text("version")?,
    })
}

/// Reads a whole frame, checking that every dataset has the particle count.
pub fn read(path: &Path) -> Result<Frame, FrameError> {
    let f = open(path)?;
    let meta = meta_of(&f, path)?;
    let err = |what: String| FrameError::Read { path: path.to_path_buf(), what };
    let kind: Vec<u8> = f.dataset("kind").and_then(|d| d.read_raw()).map_err(|e| err(format!("dataset `kind`: {e}")))?;
    let n = kind.len();
    let vec3 = |name: &str| -> Result<Option<Vec<[f64; 3]>>, FrameError> {
        if !f.link_exists(name) {
            return Ok(None);
        }
        let raw: Vec<f64> = f.dataset(name).and_then(|d| d.read_raw()).map_err(|e| err(format!("dataset `{name}`: {e}")))?;
        if raw.len() != 3 * n {
            return Err(err(format!("dataset `{name}` has {} values, expected {} x 3", raw.len(), n)));
        }
        Ok(Some(raw.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()))
    };
    let position = vec3("position")?.ok_or_else(|| err("no `position` dataset".into()))?;
    let velocity = vec3("velocity")?;
    let pressure = if f.link_exists("pressure") {
        let v: Vec<f64> = f.dataset("pressure").and_then(|d| d.read_raw()).map_err(|e| err(format!("dataset `pressure`: {e}")))?;
        if v.len() != n {
            return Err(err(format!("dataset `pressure` has {} values, expected {n}", v.len())));
        }
        Some(v)
    } else {
        None
    };
    let id: Vec<u32> = f.dataset("id").and_then(|d| d.read_raw()).map_err(|e| err(format!("dataset `id`: {e}")))?;
    if id.len() != n {
        return Err(err(format!("dataset `id` has {} values, expected {n}", id.len())));
    }
    if let Some(k) = kind.iter().find(|&&k| k as usize >= Kind::FRAME_NAMES.len()) {
        return Err(err(format!("dataset `kind` holds the unknown code {k}")));
    }
    let film = match (f.link_exists("film_mass"), f.link_exists("rim")) {
        (false, false) => None,
        (true, true) => {
            let mass: Vec<f64> = f.dataset("film_mass").and_then(|d| d.read_raw()).map_err(|e| err(format!("dataset `film_mass`: {e}")))?;
            let rim: Vec<u8> = f.dataset("rim").and_then(|d| d.read_raw()).map_err(|e| err(format!("dataset `rim`: {e}")))?;
            if mass.len() != n || rim.len() != n {
                return Err(err(format!("datasets `film_mass` and `rim` have {} and {} values, expected {n}", mass.len(), rim.len())));
            }
            Some(FilmMass { mass, rim: rim.iter().map(|&r| r != 0).collect() })
        }
        _ => return Err(err("one of the datasets `film_mass` and `rim` without the other: the real film needs both".into())),
    };
    let drops = read_drops(&f, &err)?;
    Ok(Frame { meta, position, velocity, pressure, kind, id, film, drops })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame_000003.h5");
        let mut p = Particles::default();
        p.push(DVec3::new(1.0, 2.0, 3.0), Kind::Water);
        p.push(DVec3::new(-1.0, 0.5, 0.25), Kind::Dummy);
        p.push(DVec3::new(0.1, 0.2, 0.3), Kind::Surface);
        p.velocity[0] = DVec3::new(0.5, -0.5, 1e-9);
        p.pressure[2] = 123.456;
        let meta = FrameMeta {
            time: 0.06,
            step: 600,
            l0: 1e-3,
            scene: "dam_break".into(),
            config_hash: "abc123".into(),
            version: "0.1.0".into(),
        };
        write(&path, &p, None, None, &meta).unwrap();
        assert!(!path.with_extension("h5.tmp").exists());
        let f = read(&path).unwrap();
        assert_eq!(f.meta, meta);
        assert_eq!(f.kind, vec![0, 4, 1]);
        assert_eq!(f.id, vec![0, 1, 2]);
        assert_eq!(f.position[1], [-1.0, 0.5, 0.25]);
        assert_eq!(f.velocity.unwrap()[0], [0.5, -0.5, 1e-9]);
        assert_eq!(f.pressure.unwrap()[2], 123.456);
        assert_eq!(read_meta(&path).unwrap(), meta);
        assert_eq!(f.film, None, "no real film written, none read");
        let film = FilmMass { mass: vec![0.0, 0.0, 2.5e-9], rim: vec![false, false, true] };
        write(&path, &p, Some(&film), None, &meta).unwrap();
        assert_eq!(read(&path).unwrap().film, Some(film.clone()));
        assert_eq!(read(&path).unwrap().drops, None, "no spray written, none read");
        // A scene with spray but no drop in flight, then with two.
        let none = FrameDrops { film_mass_start: 3e-5, ..Default::default() };
        write(&path, &p, Some(&film), Some(&none), &meta).unwrap();
        assert_eq!(read(&path).unwrap().drops, Some(none));
        let two = FrameDrops {
            position: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
            velocity: vec![[0.5, 0.0, -1.0], [0.0; 3]],
            diameter: vec![3e-4, 1.5e-4],
            id: vec![7, 9],
            film_mass_start: 3e-5,
            film_mass_to_water: 1e-5,
            drop_mass_to_water: 2e-6,
            drop_mass_left: 1e-8,
        };
        write(&path, &p, Some(&film), Some(&two), &meta).unwrap();
        assert_eq!(read(&path).unwrap().drops, Some(two));
    }

    /// A frame whose drop has a negative diameter is refused, naming the file, the dataset
    /// and the drop.
    #[test]
    fn a_negative_drop_diameter_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame_000004.h5");
        let mut p = Particles::default();
        p.push(DVec3::ZERO, Kind::Water);
        let meta = FrameMeta { time: 0.0, step: 0, l0: 1e-3, scene: "s".into(), config_hash: "h".into(), version: "v".into() };
        let drops = FrameDrops { position: vec![[0.0; 3]; 2], velocity: vec![[0.0; 3]; 2], diameter: vec![2e-4, -1e-4], id: vec![0, 1], ..Default::default() };
        write(&path, &p, None, Some(&drops), &meta).unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("frame_000004.h5") && e.contains("`drop_diameter`") && e.contains("drop 1") && e.contains("-0.0001 m"), "{e}");
    }

    #[test]
    fn foreign_and_missing_files_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame_000000.h5");
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("frame_000000.h5") && e.contains("no such file"), "{e}");
        std::fs::write(&path, b"not hdf5 at all").unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("frame_000000.h5") && e.contains("seal"), "{e}");
    }

    #[test]
    fn a_failed_write_says_why_once_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame_000000.h5");
        // Every write to /dev/full fails as on a full disk.
        std::os::unix::fs::symlink("/dev/full", path.with_extension("h5.tmp")).unwrap();
        let mut p = Particles::default();
        p.push(DVec3::ZERO, Kind::Water);
        let meta = FrameMeta { time: 0.0, step: 0, l0: 1e-3, scene: "s".into(), config_hash: "h".into(), version: "v".into() };
        let e = write(&path, &p, None, None, &meta).unwrap_err();
        let chain = format!("{}: {}", e, std::error::Error::source(&e).unwrap());
        assert!(chain.contains("No space left on device") && chain.matches("No space").count() == 1, "{chain}");
        assert!(!chain.contains('\n'), "{chain}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "a temporary file is left");
    }
}
