//! Checkpoints: everything a step needs, so that a killed run resumes and gives the same
//! frames, bit for bit, as one that was never interrupted.
//!
//! One HDF5 file holds the state after an output frame: positions, velocities and pressures
//! (f64; the pressures are the PPE's warm start), the internal kinds (dummy wall layers
//! included), ids, the film's bonds with their rest lengths in their order, the time, the
//! step counter, the events and counters so far. The solver draws no random numbers. It is
//! written through a temporary file and a rename, like a frame.

use std::path::{Path, PathBuf};

use glam::DVec3;
use hdf5::types::VarLenUnicode;

use crate::output::frame::FrameError;
use crate::particles::{Kind, Particles};
use crate::state::{Bonds, Counters, Drops, Events, Pocket, State};

const FORMAT: u32 = 2;

/// The saved state of a simulation after output frame `frame`.
pub struct Saved {
    pub frame: usize,
    pub config_hash: String,
    pub particles: Particles,
    pub bonds: Bonds,
    pub time: f64,
    pub step: u64,
    pub events: Events,
    pub counters: Counters,
    pub total_iterations: u64,
    /// The spray's drops and their record (empty without spray).
    pub drops: Drops,
    /// The pockets of trapped air (empty without the trapped-air model or without pockets).
    pub pockets: Vec<Pocket>,
}

fn wrap(path: &Path) -> impl Fn(hdf5::Error) -> FrameError + '_ {
    move |e| crate::output::frame::write_error(path, e)
}

/// Saves `state` as the state after output frame `frame`, computed under `config_hash`; on
/// an error no temporary file is left.
pub fn write(path: &Path, state: &State, frame: usize, config_hash: &str) -> Result<(), FrameError> {
    let tmp = path.with_extension("h5.tmp");
    crate::output::frame::discard_on_error(&tmp, path, write_sealed(&tmp, path, state, frame, config_hash))
}

fn write_sealed(tmp: &Path, path: &Path, sim: &State, frame: usize, config_hash: &str) -> Result<(), FrameError> {
    let e = wrap(path);
    {
        let f = hdf5::File::create(tmp).map_err(&e)?;
        let p = &sim.particles;
        let n = p.len();
        let flat = |v: &[DVec3]| -> Vec<f64> { v.iter().flat_map(|x| x.to_array()).collect() };
        let put_f64 = |name: &str, v: &[f64], shape: (usize, usize)| -> hdf5::Result<()> {
            f.new_dataset::<f64>().shape(shape).create(name)?.write_raw(v)
        };
        put_f64("position", &flat(&p.position), (n, 3)).map_err(&e)?;
        put_f64("velocity", &flat(&p.velocity), (n, 3)).map_err(&e)?;
        f.new_dataset::<f64>().shape(n).create("pressure").and_then(|d| d.write_raw(&p.pressure[..])).map_err(&e)?;
        let kind: Vec<u8> = p.kind.iter().map(|k| *k as u8).collect();
        f.new_dataset::<u8>().shape(n).create("kind_internal").and_then(|d| d.write_raw(&kind[..])).map_err(&e)?;
        f.new_dataset::<u32>().shape(n).create("id").and_then(|d| d.write_raw(&p.id[..])).map_err(&e)?;
        let mut start = vec![0u32];
        let (mut partner, mut rest) = (Vec::new(), Vec::new());
        for b in &sim.bonds.of {
            for &(j, r) in b {
                partner.push(j);
                rest.push(r);
            }
            start.push(partner.len() as u32);
        }
        f.new_dataset::<u32>().shape(start.len()).create("bond_start").and_then(|d| d.write_raw(&start[..])).map_err(&e)?;
        f.new_dataset::<u32>().shape(partner.len()).create("bond_partner").and_then(|d| d.write_raw(&partner[..])).map_err(&e)?;
        f.new_dataset::<f64>().shape(rest.len()).create("bond_rest").and_then(|d| d.write_raw(&rest[..])).map_err(&e)?;
        let retired: Vec<u8> = sim.bonds.retired.iter().map(|&r| r as u8).collect();
        f.new_dataset::<u8>().shape(n).create("film_retired").and_then(|d| d.write_raw(&retired[..])).map_err(&e)?;
        f.new_dataset::<f64>().shape(n).create("film_mass").and_then(|d| d.write_raw(&sim.bonds.mass[..])).map_err(&e)?;
        let lost: Vec<u8> = sim.bonds.lost.iter().map(|&r| r as u8).collect();
        f.new_dataset::<u8>().shape(n).create("film_lost").and_then(|d| d.write_raw(&lost[..])).map_err(&e)?;
        write_drops(&f, &sim.drops).map_err(&e)?;
        write_pockets(&f, &sim.pockets).map_err(&e)?;
        let text = |name: &str, v: &str| -> hdf5::Result<()> {
            let s: VarLenUnicode = v.parse().map_err(|x| hdf5::Error::from(format!("{x}")))?;
            f.new_attr::<VarLenUnicode>().create(name)?.write_scalar(&s)
        };
        let attrs = || -> hdf5::Result<()> {
            f.new_attr::<u32>().create("checkpoint_format")?.write_scalar(&FORMAT)?;
            f.new_attr::<u64>().create("frame")?.write_scalar(&(frame as u64))?;
            f.new_attr::<f64>().create("time")?.write_scalar(&sim.clock.time)?;
            f.new_attr::<u64>().create("step")?.write_scalar(&sim.clock.step)?;
            f.new_attr::<u64>().create("total_iterations")?.write_scalar(&sim.solves.iterations)?;
            text("config_hash", config_hash)?;
            text("events", &serde_json::to_string(&sim.events).unwrap_or_default())?;
            text("counters", &serde_json::to_string(&sim.counters).unwrap_or_default())
        };
        attrs().map_err(&e)?;
        f.close().map_err(&e)?;
    }
    crate::output::frame::seal_and_rename(tmp, path)
}

/// The drops in flight, the record of those shed and each rim particle's count, where there
/// are any (`drop_*` datasets; `drop_next_id` attribute).
fn write_drops(f: &hdf5::File, d: &Drops) -> hdf5::Result<()> {
    if d.next_id == 0 {
        return Ok(());
    }
    let flat = |v: &[DVec3]| -> Vec<f64> { v.iter().flat_map(|x| x.to_array()).collect() };
    if !d.is_empty() {
        let m = d.len();
        f.new_dataset::<f64>().shape((m, 3)).create("drop_position")?.write_raw(&flat(&d.position))?;
        f.new_dataset::<f64>().shape((m, 3)).create("drop_velocity")?.write_raw(&flat(&d.velocity))?;
        f.new_dataset::<f64>().shape(m).create("drop_diameter")?.write_raw(&d.diameter)?;
        f.new_dataset::<u32>().shape(m).create("drop_id")?.write_raw(&d.id)?;
    }
    let log: Vec<f64> = d.log.iter().flatten().copied().collect();
    f.new_dataset::<f64>().shape((d.log.len(), 2)).create("drop_log")?.write_raw(&log)?;
    let (ids, counts): (Vec<u32>, Vec<u32>) = d.shed_by.iter().map(|(a, b)| (*a, *b)).unzip();
    f.new_dataset::<u32>().shape(ids.len()).create("drop_shed_ids")?.write_raw(&ids)?;
    f.new_dataset::<u32>().shape(counts.len()).create("drop_shed_counts")?.write_raw(&counts)?;
    f.new_attr::<u32>().create("drop_next_id")?.write_scalar(&d.next_id)
}

/// The pockets of trapped air, where there are any: one row of `pocket` per pocket, its
/// centre (m), closing volume (m^3), closing pressure (Pa), volume (m^3), pressure (Pa) and
/// the steps since it was last found.
fn write_pockets(f: &hdf5::File, pockets: &[Pocket]) -> hdf5::Result<()> {
    if pockets.is_empty() {
        return Ok(());
    }
    let rows: Vec<f64> = pockets
        .iter()
        .flat_map(|q| [q.centre.x, q.centre.y, q.centre.z, q.closed_volume, q.closing_pressure, q.volume, q.pressure, q.missed as f64])
        .collect();
    f.new_dataset::<f64>().shape((pockets.len(), 8)).create("pocket")?.write_raw(&rows)
}

/// The pockets written by [`write_pockets`], or none.
fn read_pockets(f: &hdf5::File, err: &dyn Fn(String) -> FrameError) -> Result<Vec<Pocket>, FrameError> {
    if !f.link_exists("pocket") {
        return Ok(Vec::new());
    }
    let v = f.dataset("pocket").and_then(|d| d.read_raw::<f64>()).map_err(|x| err(format!("dataset `pocket`: {x}")))?;
    if v.len() % 8 != 0 {
        return Err(err(format!("dataset `pocket` has {} values, not rows of 8", v.len())));
    }
    Ok(v.chunks_exact(8)
        .map(|c| Pocket { centre: DVec3::new(c[0], c[1], c[2]), closed_volume: c[3], closing_pressure: c[4], volume: c[5], pressure: c[6], missed: c[7] as u32 })
        .collect())
}

/// The drops written by [`write_drops`], or none.
fn read_drops(f: &hdf5::File, err: &dyn Fn(String) -> FrameError) -> Result<Drops, FrameError> {
    let Ok(next_id) = f.attr("drop_next_id").and_then(|a| a.read_scalar::<u32>()) else { return Ok(Drops::default()) };
    let f64s = |name: &str| f.dataset(name).and_then(|d| d.read_raw::<f64>()).map_err(|x| err(format!("dataset `{name}`: {x}")));
    let u32s = |name: &str| f.dataset(name).and_then(|d| d.read_raw::<u32>()).map_err(|x| err(format!("dataset `{name}`: {x}")));
    let mut d = Drops { next_id, ..Default::default() };
    if f.link_exists("drop_position") {
        let v3 = |v: Vec<f64>| -> Vec<DVec3> { v.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect() };
        d.position = v3(f64s("drop_position")?);
        d.velocity = v3(f64s("drop_velocity")?);
        d.diameter = f64s("drop_diameter")?;
        d.id = u32s("drop_id")?;
        let m = d.position.len();
        if d.velocity.len() != m || d.diameter.len() != m || d.id.len() != m {
            return Err(err("the `drop_*` datasets have different lengths".into()));
        }
    }
    d.log = f64s("drop_log")?.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let (ids, counts) = (u32s("drop_shed_ids")?, u32s("drop_shed_counts")?);
    if ids.len() != counts.len() {
        return Err(err("datasets `drop_shed_ids` and `drop_shed_counts` have different lengths".into()));
    }
    d.shed_by = ids.into_iter().zip(counts).collect();
    Ok(d)
}

/// Reads a checkpoint back.
pub fn read(path: &Path) -> Result<Saved, FrameError> {
    let err = |what: String| FrameError::Read { path: PathBuf::from(path), what };
    crate::output::frame::verify(path)?;
    let f = hdf5::File::open(path).map_err(|x| err(format!("not a readable HDF5 file ({x})")))?;
    let format: u32 = f.attr("checkpoint_format").and_then(|a| a.read_scalar()).map_err(|_| err("not a checkpoint of this program".into()))?;
    if format != FORMAT {
        return Err(err(format!("checkpoint format {format}, this program reads {FORMAT}")));
    }
    let num_u64 = |name: &str| f.attr(name).and_then(|a| a.read_scalar::<u64>()).map_err(|x| err(format!("attribute `{name}`: {x}")));
    let text = |name: &str| {
        f.attr(name).and_then(|a| a.read_scalar::<VarLenUnicode>()).map(|s| s.as_str().to_string()).map_err(|x| err(format!("attribute `{name}`: {x}")))
    };
    let f64s = |name: &str| f.dataset(name).and_then(|d| d.read_raw::<f64>()).map_err(|x| err(format!("dataset `{name}`: {x}")));
    let u32s = |name: &str| f.dataset(name).and_then(|d| d.read_raw::<u32>()).map_err(|x| err(format!("dataset `{name}`: {x}")));
    let kinds: Vec<u8> = f.dataset("kind_internal").and_then(|d| d.read_raw()).map_err(|x| err(format!("dataset `kind_internal`: {x}")))?;
    let n = kinds.len();
    let vec3 = |v: Vec<f64>, name: &str| -> Result<Vec<DVec3>, FrameError> {
        if v.len() != 3 * n {
            return Err(err(format!("dataset `{name}` has {} values, expected {n} x 3", v.len())));
        }
        Ok(v.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect())
    };
    let kind = kinds.iter().map(|&c| Kind::from_code(c).ok_or_else(|| err(format!("unknown kind code {c}")))).collect::<Result<Vec<_>, _>>()?;
    let particles = Particles {
        position: vec3(f64s("position")?, "position")?,
        velocity: vec3(f64s("velocity")?, "velocity")?,
        pressure: f64s("pressure")?,
        kind,
        id: u32s("id")?,
    };
    if particles.pressure.len() != n || particles.id.len() != n {
        return Err(err("datasets of different lengths".into()));
    }
    let (start, partner, rest) = (u32s("bond_start")?, u32s("bond_partner")?, f64s("bond_rest")?);
    if start.len() != n + 1 || partner.len() != rest.len() || start.last().copied() != Some(partner.len() as u32) {
        return Err(err("inconsistent bond lists".into()));
    }
    let mut bonds = Bonds::new(n);
    let retired: Vec<u8> = f.dataset("film_retired").and_then(|d| d.read_raw()).map_err(|x| err(format!("dataset `film_retired`: {x}")))?;
    if retired.len() != n {
        return Err(err("dataset `film_retired` has the wrong length".into()));
    }
    bonds.retired = retired.iter().map(|&r| r != 0).collect();
    let mass = f64s("film_mass")?;
    let lost: Vec<u8> = f.dataset("film_lost").and_then(|d| d.read_raw()).map_err(|x| err(format!("dataset `film_lost`: {x}")))?;
    if mass.len() != n || lost.len() != n {
        return Err(err("dataset `film_mass` or `film_lost` has the wrong length".into()));
    }
    bonds.mass = mass;
    bonds.lost = lost.iter().map(|&r| r != 0).collect();
    for i in 0..n {
        let (a, b) = (start[i] as usize, start[i + 1] as usize);
        if a > b || b > partner.len() || partner[a..b].iter().any(|&j| j as usize >= n) {
            return Err(err(format!("bond list of particle {i} is out of range")));
        }
        bonds.of[i] = partner[a..b].iter().copied().zip(rest[a..b].iter().copied()).collect();
    }
    Ok(Saved {
        frame: num_u64("frame")? as usize,
        config_hash: text("config_hash")?,
        particles,
        bonds,
        time: f.attr("time").and_then(|a| a.read_scalar::<f64>()).map_err(|x| err(format!("attribute `time`: {x}")))?,
        step: num_u64("step")?,
        events: serde_json::from_str(&text("events")?).map_err(|x| err(format!("attribute `events`: {x}")))?,
        counters: serde_json::from_str(&text("counters")?).map_err(|x| err(format!("attribute `counters`: {x}")))?,
        total_iterations: num_u64("total_iterations")?,
        drops: read_drops(&f, &err)?,
        pockets: read_pockets(&f, &err)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spray's drops, their record and each rim particle's count come back as written,
    /// so that a resumed run sheds the same drops.
    #[test]
    fn drops_survive_a_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("checkpoint_a.h5");
        let mut p = Particles::default();
        p.push(DVec3::new(0.0, 0.0, 1e-3), Kind::Water);
        let mut s = State::new(p, 3.1e-3, 3e-4, 1e-4);
        s.drops.push(DVec3::new(1e-3, 2e-3, 3e-3), DVec3::new(1.5, 0.0, -0.25), 3.1e-4, 0.007);
        s.drops.push(DVec3::new(-1e-3, 0.0, 0.0), DVec3::ZERO, 1.2e-4, 0.008);
        s.drops.retain(&[false, true]);
        s.drops.shed_by.insert(41, 2);
        s.counters.drops_shed = 2;
        s.counters.drop_mass_to_water = 1.5e-8;
        write(&path, &s, 3, "hash").unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back.drops, s.drops);
        assert_eq!(back.drops.log.len(), 2, "the record keeps the drop that landed");
        assert_eq!(back.counters.drops_shed, 2);
        // A scene without spray writes no drop datasets and reads none back.
        let mut p = Particles::default();
        p.push(DVec3::ZERO, Kind::Water);
        write(&path, &State::new(p, 3.1e-3, 3e-4, 1e-4), 0, "hash").unwrap();
        assert_eq!(read(&path).unwrap().drops, Drops::default());
    }

    /// The pockets of trapped air come back as written (their closing volumes and
    /// pressures decide the gas's next pressure), and a scene without pockets reads none.
    #[test]
    fn pockets_survive_a_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("checkpoint_a.h5");
        let mut p = Particles::default();
        p.push(DVec3::ZERO, Kind::Water);
        let mut s = State::new(p, 3.1e-3, 3e-4, 1e-4);
        s.pockets.push(Pocket { centre: DVec3::new(1e-3, 2e-3, 3e-3), closed_volume: 4.2e-10, closing_pressure: 61.5, volume: 4.0e-10, pressure: 702.25, missed: 0 });
        s.pockets.push(Pocket { centre: DVec3::new(-1e-3, 0.0, 0.0), closed_volume: 1.5e-10, closing_pressure: 0.0, volume: 1.75e-10, pressure: -125.0, missed: 3 });
        write(&path, &s, 3, "hash").unwrap();
        assert_eq!(read(&path).unwrap().pockets, s.pockets);
        s.pockets.clear();
        write(&path, &s, 4, "hash").unwrap();
        assert!(read(&path).unwrap().pockets.is_empty());
    }
}
