//! The PLY reader on truncated, bit-flipped and made-up files: an error that names the
//! file, never a panic, a hang or a mesh with a non-finite vertex or a face that indexes
//! past the vertices. Cases that once failed belong in `regressions` below.

use glam::Vec3;
use mesher::{ply, Mesh};
use proptest::prelude::*;

fn valid() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ply");
    let m = Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
        normals: vec![Vec3::Z; 4],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    };
    ply::write(&path, &m, &[("input_hash", "x".into())]).unwrap();
    std::fs::read(&path).unwrap()
}

fn check(bytes: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frame_000004.ply");
    std::fs::write(&path, bytes).unwrap();
    match ply::read(&path) {
        Err(e) => assert!(e.to_string().contains("frame_000004.ply"), "{e}"),
        Ok(f) => {
            let m = f.mesh;
            assert!(m.positions.iter().chain(&m.normals).all(|p| p.is_finite()), "a non-finite vertex was read");
            assert!(m.triangles.iter().flatten().all(|&i| (i as usize) < m.positions.len()), "a face indexes past the vertices");
        }
    }
    let _ = ply::read_comments(&path);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn truncated(cut in 0.0f64..1.0) {
        let bytes = valid();
        check(&bytes[..(cut * bytes.len() as f64) as usize]);
    }

    #[test]
    fn bit_flipped(flips in proptest::collection::vec((0.0f64..1.0, 0u8..8), 1..8)) {
        let mut bytes = valid();
        for (at, bit) in flips {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] ^= 1 << bit;
        }
        check(&bytes);
    }

    /// Any element count up to 2^64 - 1, on an element with or without properties: an
    /// answer at once (an element without properties once looped that many times).
    #[test]
    fn huge_declared_counts(count in any::<u64>(), props in 0usize..3, ascii in any::<bool>()) {
        let format = if ascii { "ascii" } else { "binary_little_endian" };
        let mut text = format!("ply\nformat {format} 1.0\nelement junk {count}\n");
        for k in 0..props {
            text += &format!("property float p{k}\n");
        }
        text += "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
        let t0 = std::time::Instant::now();
        check(text.as_bytes());
        prop_assert!(t0.elapsed().as_secs_f64() < 2.0);
    }

    #[test]
    fn arbitrary_headers(body in "ply\nformat (ascii|binary_little_endian) 1\\.0\n(element (vertex|face) [0-9]{1,6}\nproperty (float|uchar|int|list uchar int) [a-z_]{1,6}\n){0,4}end_header\n[ -~\n]{0,64}") {
        check(body.as_bytes());
    }
}

#[test]
fn regressions() {
    check(b"");
    check(b"ply\n");
    check(b"ply\nformat ascii 1.0\nelement vertex 99999999\nproperty float x\nend_header\n");
    check(b"ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\x03\x00\x00\x00\x00");
    // Read as meshes on 0.2.0: a NaN vertex, a negative index (read as 0).
    let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    check(format!("{head}0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n").as_bytes());
    check(format!("{head}0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n").as_bytes());
}
