//! The PLY reader on truncated, bit-flipped and made-up files: an error that names the
//! file, never a panic. Cases that once failed belong in `regressions` below.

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
    if let Err(e) = ply::read(&path) {
        assert!(e.to_string().contains("frame_000004.ply"), "{e}");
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
}
