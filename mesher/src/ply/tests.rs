//! The PLY writer's and reader's round trips and refusals.

use super::*;

fn tetra() -> Mesh {
    Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
        normals: vec![Vec3::ONE.normalize(); 4],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}

#[test]
fn round_trip_with_comments() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ply");
    write(&path, &tetra(), &[("input_hash", "ab12".into()), ("time", "0.002".into())]).unwrap();
    let back = read(&path).unwrap();
    assert_eq!(back.mesh, tetra());
    assert_eq!(back.comments, vec![("input_hash".into(), "ab12".into()), ("time".into(), "0.002".into())]);
    assert_eq!(read_comments(&path).unwrap(), back.comments);
    assert!((tetra().volume() - 1.0 / 6.0).abs() < 1e-9);
    assert_eq!(tetra().open_edges(), 0);
}

#[test]
fn reads_ascii_quads() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.ply");
    std::fs::write(&path, "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n\
        property double z\nproperty uchar red\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n\
        0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n4 0 1 2 3\n").unwrap();
    let m = read(&path).unwrap().mesh;
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert!(m.normals.is_empty());
}

fn ascii(path: &Path, vertices: &str, faces: &str, nv: usize, nf: usize) {
    std::fs::write(
        path,
        format!(
            "ply\nformat ascii 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n\
             element face {nf}\nproperty list uchar int vertex_indices\nend_header\n{vertices}{faces}"
        ),
    )
    .unwrap();
}

#[test]
fn vertices_and_faces_that_are_not_what_they_say_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.ply");
    let three = "0 0 0\n1 0 0\n0 1 0\n";
    for (vertices, faces, nf, want) in [
        ("0 0 0\nnan 0 0\n0 1 0\n", "3 0 1 2\n", 1, "vertex 1 is at"),
        ("0 0 0\n1 inf 0\n0 1 0\n", "3 0 1 2\n", 1, "must be finite"),
        (three, "3 0 -1 2\n", 1, "vertex index -1"),
        (three, "3 0 1 3\n", 1, "indexes past the 3 vertices"),
        (three, "2 0 1\n", 1, "at least 3"),
        (three, "3 0 1 2\n", 5, "truncated"),
    ] {
        ascii(&path, vertices, faces, 3, nf);
        let e = read(&path).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains(want) && e.contains("bad.ply"), "{want}: {e}");
    }
    ascii(&path, three, "3 0 1 2\n", 3, 1);
    assert_eq!(read(&path).unwrap().mesh.triangles, vec![[0, 1, 2]]);
}

#[test]
fn huge_declared_counts_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.ply");
    let max = u64::MAX;
    // An element without properties would loop 2^64 times; one with them would
    // allocate for 2^64 vertices.
    std::fs::write(&path, format!("ply\nformat binary_little_endian 1.0\nelement junk {max}\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n")).unwrap();
    let t0 = std::time::Instant::now();
    assert!(read(&path).is_err());
    std::fs::write(&path, format!("ply\nformat binary_little_endian 1.0\nelement vertex {max}\nproperty float x\nproperty float y\nproperty float z\nend_header\n0000")).unwrap();
    let e = read(&path).err().unwrap().to_string();
    assert!(e.contains(&max.to_string()) && e.contains("the body holds 4"), "{e}");
    assert_eq!(inspect(&path).unwrap().vertices, max);
    assert!(t0.elapsed().as_secs() < 5);
    // A header that never ends a line.
    std::fs::write(&path, vec![b'p'; 1 << 16]).unwrap();
    assert!(read(&path).err().unwrap().to_string().contains("longer than 4096"));
}

#[test]
fn truncated_file_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.ply");
    write(&path, &tetra(), &[]).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
    let e = read(&path).err().unwrap().to_string();
    assert!(e.contains("t.ply") && e.contains("truncated"), "{e}");
}
