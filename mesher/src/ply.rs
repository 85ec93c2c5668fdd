//! PLY meshes (Turk 1994, <http://paulbourke.net/dataformats/ply/>).
//!
//! Written: `binary_little_endian 1.0`, vertices with float `x y z nx ny nz`, faces as
//! `list uchar int vertex_indices`, plus `comment key value` lines for metadata (the hash
//! of the inputs, the simulated time), through a temporary file and a rename.
//! Read: binary little-endian or ASCII files with any vertex properties (x, y, z and,
//! when present, nx, ny, nz are used) and polygon faces, which are split into fans.
//!
//! Reading trusts nothing in the file: header lines are read at most 4096 bytes at a time
//! and the header at most 1 MiB; every element count is checked against the bytes the body
//! holds before anything is allocated for it; every coordinate and normal must be finite,
//! every face must have at least three corners, and every corner must be a whole number
//! indexing one of the vertices.

use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::mesh::Mesh;

#[derive(Debug, thiserror::Error)]
pub enum PlyError {
    /// The cause is the error's source (printed once, by the caller's cause chain).
    #[error("cannot write mesh {path}")]
    Write { path: PathBuf, source: std::io::Error },
    #[error("cannot read mesh {path}: {what}")]
    Read { path: PathBuf, what: String },
}

/// Writes `mesh` with `comments` (`(key, value)` pairs, no newlines) to `path`, through a
/// temporary file that no error leaves behind.
pub fn write(path: &Path, mesh: &Mesh, comments: &[(&str, String)]) -> Result<(), PlyError> {
    let tmp = path.with_extension("ply.tmp");
    let written = write_through(&tmp, path, mesh, comments);
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

fn write_through(tmp: &Path, path: &Path, mesh: &Mesh, comments: &[(&str, String)]) -> Result<(), PlyError> {
    let wrap = |source| PlyError::Write { path: path.to_path_buf(), source };
    let mut w = BufWriter::new(std::fs::File::create(tmp).map_err(wrap)?);
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    for (k, v) in comments {
        header += &format!("comment {k} {v}\n");
    }
    header += &format!(
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    );
    let mut body = Vec::with_capacity(header.len() + mesh.positions.len() * 24 + mesh.triangles.len() * 13);
    body.extend_from_slice(header.as_bytes());
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        for v in [p.x, p.y, p.z, n.x, n.y, n.z] {
            body.extend_from_slice(&v.to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        body.push(3);
        for i in t {
            body.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
    w.write_all(&body).map_err(wrap)?;
    w.flush().map_err(wrap)?;
    drop(w);
    std::fs::rename(tmp, path).map_err(wrap)
}

#[derive(Clone, Copy, Debug)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn decode(self, b: &[u8]) -> f64 {
        match self {
            Self::I8 => b[0] as i8 as f64,
            Self::U8 => b[0] as f64,
            Self::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Self::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Self::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Self::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Self::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Self::F64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        }
    }
}

enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

/// A mesh read back, with the header's `comment key value` lines.
pub struct PlyFile {
    pub mesh: Mesh,
    pub comments: Vec<(String, String)>,
}

/// Reads only the header's comments (cheap: stops at `end_header`).
pub fn read_comments(path: &Path) -> Result<Vec<(String, String)>, PlyError> {
    Ok(header(&mut open(path)?.0, path)?.2)
}

/// What a PLY file holds, from its header and its size: for a check of the memory a read
/// would need before it is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlyInfo {
    /// Size of the file (bytes).
    pub bytes: u64,
    pub vertices: u64,
    pub faces: u64,
}

/// The header's element counts and the file's size.
pub fn inspect(path: &Path) -> Result<PlyInfo, PlyError> {
    let (mut r, bytes) = open(path)?;
    let elements = header(&mut r, path)?.1;
    let count = |name: &str| elements.iter().filter(|e| e.name == name).map(|e| e.count as u64).sum();
    Ok(PlyInfo { bytes, vertices: count("vertex"), faces: count("face") })
}

/// A regular file opened for reading, and its size.
fn open(path: &Path) -> Result<(BufReader<std::fs::File>, u64), PlyError> {
    let err = |what: String| PlyError::Read { path: path.to_path_buf(), what };
    let f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let meta = f.metadata().map_err(|e| err(e.to_string()))?;
    if !meta.is_file() {
        return Err(err("not a regular file".into()));
    }
    Ok((BufReader::new(f), meta.len()))
}

type Header = (bool, Vec<Element>, Vec<(String, String)>);

/// Longest header line, and longest header (bytes).
const MAX_LINE: u64 = 4096;
const MAX_HEADER: usize = 1 << 20;

fn header(r: &mut impl BufRead, path: &Path) -> Result<Header, PlyError> {
    let err = |what: String| PlyError::Read { path: path.to_path_buf(), what };
    let mut line = String::new();
    let mut total = 0usize;
    let mut next = |line: &mut String| -> Result<bool, PlyError> {
        line.clear();
        let mut raw = Vec::new();
        let n = r.by_ref().take(MAX_LINE + 1).read_until(b'\n', &mut raw).map_err(|e| err(e.to_string()))?;
        if raw.len() as u64 > MAX_LINE {
            return Err(err(format!("header line longer than {MAX_LINE} bytes: not a PLY file")));
        }
        total += n;
        if total > MAX_HEADER {
            return Err(err(format!("header longer than {MAX_HEADER} bytes: not a PLY file")));
        }
        *line = String::from_utf8_lossy(&raw).trim_end().to_string();
        Ok(n > 0)
    };
    if !next(&mut line)? || line != "ply" {
        return Err(err("does not start with `ply`: not a PLY file".into()));
    }
    let (mut binary, mut elements, mut comments) = (None, Vec::<Element>::new(), Vec::new());
    loop {
        if !next(&mut line)? {
            return Err(err("the header has no `end_header` (truncated file?)".into()));
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["end_header"] => break,
            ["format", "binary_little_endian", _] => binary = Some(true),
            ["format", "ascii", _] => binary = Some(false),
            ["format", f, ..] => return Err(err(format!("format `{f}` is not supported (binary_little_endian or ascii)"))),
            ["comment", key, rest @ ..] => comments.push((key.to_string(), rest.join(" "))),
            ["comment"] | ["obj_info", ..] => {}
            ["element", name, count] => {
                if elements.iter().any(|e| e.name == *name) {
                    return Err(err(format!("element `{name}` is declared twice")));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count: count.parse().map_err(|_| err(format!("bad element count `{count}` (a whole number below 2^64 is expected)")))?,
                    props: Vec::new(),
                })
            }
            ["property", "list", c, v, name] => {
                let (c, v) = (Scalar::parse(c), Scalar::parse(v));
                let (Some(c), Some(v), Some(e)) = (c, v, elements.last_mut()) else {
                    return Err(err(format!("bad property line `{line}`")));
                };
                e.props.push(Property::List(name.to_string(), c, v));
            }
            ["property", t, name] => {
                let (Some(t), Some(e)) = (Scalar::parse(t), elements.last_mut()) else {
                    return Err(err(format!("bad property line `{line}`")));
                };
                e.props.push(Property::Scalar(name.to_string(), t));
            }
            _ => return Err(err(format!("unexpected header line `{line}`"))),
        }
    }
    let binary = binary.ok_or_else(|| err("the header has no `format` line".into()))?;
    Ok((binary, elements, comments))
}

/// Reads a mesh. Faces with more than three corners are split into fans; missing normals
/// are left empty.
pub fn read(path: &Path) -> Result<PlyFile, PlyError> {
    let err = |what: String| PlyError::Read { path: path.to_path_buf(), what };
    let (mut r, size) = open(path)?;
    let (binary, elements, comments) = header(&mut r, path)?;
    let mut rest = Vec::new();
    r.take(size).read_to_end(&mut rest).map_err(|e| err(e.to_string()))?;
    check_counts(binary, &elements, rest.len()).map_err(err)?;
    if !elements.iter().any(|e| e.name == "vertex") {
        let declared: Vec<String> = elements.iter().map(|e| format!("{} `{}`", e.count, e.name)).collect();
        return Err(err(format!(
            "the header declares no `vertex` element (it declares {}), and the body holds {} bytes: a mesh's PLY declares `element vertex N` with x, y and z",
            if declared.is_empty() { "none".to_string() } else { declared.join(", ") },
            rest.len()
        )));
    }
    let mut src = Source { binary, bytes: &rest, pos: 0, words: None };
    let mut mesh = Mesh::default();
    for e in &elements {
        let col = |n: &str| e.props.iter().position(|p| matches!(p, Property::Scalar(m, _) if m == n));
        let (xyz, nrm) = ([col("x"), col("y"), col("z")], [col("nx"), col("ny"), col("nz")]);
        if e.name == "vertex" && xyz.iter().any(|c| c.is_none()) && e.count > 0 {
            return Err(err("vertices lack x, y or z".into()));
        }
        let lists = e.props.iter().filter(|p| matches!(p, Property::List(..))).count();
        if e.name == "face" && e.count > 0 && lists != 1 {
            return Err(err(format!("faces must have one list of vertex indices, not {lists}")));
        }
        if e.props.is_empty() {
            if e.count > 0 {
                return Err(err(format!(
                    "the header declares {} `{}` elements with no properties, which say nothing, and the body holds {} bytes: its header is wrong",
                    e.count,
                    e.name,
                    rest.len()
                )));
            }
            continue;
        }
        for index in 0..e.count {
            let mut scalars = Vec::with_capacity(e.props.len());
            let mut list = Vec::new();
            for p in &e.props {
                match p {
                    Property::Scalar(_, t) => scalars.push(src.value(*t).ok_or_else(|| err(format!("element `{}` ends early (truncated file?)", e.name)))?),
                    Property::List(name, c, v) => {
                        scalars.push(0.0);
                        let n = src.value(*c).ok_or_else(|| err(format!("element `{}` ends early (truncated file?)", e.name)))?;
                        if !(0.0..=1024.0).contains(&n) {
                            return Err(err(format!("list `{name}` has {n} entries")));
                        }
                        list.clear();
                        for _ in 0..n as usize {
                            list.push(src.value(*v).ok_or_else(|| err(format!("element `{}` ends early (truncated file?)", e.name)))?);
                        }
                    }
                }
            }
            match e.name.as_str() {
                "vertex" => {
                    let get = |c: Option<usize>| c.map(|k| scalars[k] as f32);
                    let [Some(x), Some(y), Some(z)] = xyz.map(get) else {
                        return Err(err("vertices lack x, y or z".into()));
                    };
                    let p = Vec3::new(x, y, z);
                    if !p.is_finite() {
                        return Err(err(format!("vertex {index} is at {p}: its coordinates must be finite numbers")));
                    }
                    mesh.positions.push(p);
                    if let [Some(a), Some(b), Some(c)] = nrm.map(get) {
                        let n = Vec3::new(a, b, c);
                        if !n.is_finite() {
                            return Err(err(format!("vertex {index} has the normal {n}: its components must be finite numbers")));
                        }
                        mesh.normals.push(n);
                    }
                }
                "face" => {
                    if list.len() < 3 {
                        return Err(err(format!("face {index} has {} corners: a face needs at least 3", list.len())));
                    }
                    let mut corners = Vec::with_capacity(list.len());
                    for &v in &list {
                        if !(v >= 0.0 && v.fract() == 0.0 && v < u32::MAX as f64) {
                            return Err(err(format!("face {index} has the vertex index {v}: indices are whole numbers from 0")));
                        }
                        corners.push(v as u32);
                    }
                    for k in 1..corners.len() - 1 {
                        mesh.triangles.push([corners[0], corners[k], corners[k + 1]]);
                    }
                }
                _ => {}
            }
        }
    }
    let n = mesh.positions.len() as u32;
    if let Some(t) = mesh.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
        return Err(err(format!("a face {t:?} indexes past the {n} vertices (0..{n})")));
    }
    if !mesh.normals.is_empty() && mesh.normals.len() != mesh.positions.len() {
        mesh.normals.clear();
    }
    Ok(PlyFile { mesh, comments })
}

/// Checks that the body's `len` bytes can hold every element the header declares, so that
/// no count in a corrupt or hostile header makes the reader allocate or loop beyond the
/// file: a binary element takes at least its scalars' and list counts' bytes, an ASCII
/// one at least a character per property.
fn check_counts(binary: bool, elements: &[Element], len: usize) -> Result<(), String> {
    let mut need: u128 = 0;
    for e in elements {
        let per: u128 = if binary {
            e.props
                .iter()
                .map(|p| match p {
                    Property::Scalar(_, t) | Property::List(_, t, _) => t.size() as u128,
                })
                .sum()
        } else {
            e.props.len() as u128
        };
        need += per * e.count as u128;
        if need > len as u128 {
            return Err(format!(
                "the header declares {} `{}` elements, which need at least {need} bytes, but the body holds {len}: \
                 the file is truncated or its header is wrong",
                e.count, e.name
            ));
        }
    }
    Ok(())
}

/// Sequential values from a binary or ASCII body.
struct Source<'a> {
    binary: bool,
    bytes: &'a [u8],
    pos: usize,
    words: Option<std::str::SplitAsciiWhitespace<'a>>,
}

impl Source<'_> {
    fn value(&mut self, t: Scalar) -> Option<f64> {
        if self.binary {
            let b = self.bytes.get(self.pos..self.pos + t.size())?;
            self.pos += t.size();
            Some(t.decode(b))
        } else {
            if self.words.is_none() {
                self.words = Some(std::str::from_utf8(self.bytes).ok()?.split_ascii_whitespace());
            }
            self.words.as_mut()?.next()?.parse().ok()
        }
    }
}

#[cfg(test)]
mod tests;
