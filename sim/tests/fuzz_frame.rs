//! The HDF5 frame and checkpoint readers on truncated and bit-flipped files: an error that
//! names the file, never a panic or a crash. Fuzzing found that libhdf5 itself can crash
//! (SIGSEGV) on a bit-flipped file, so every file we write is sealed by a checksum that the
//! readers check first; these cases keep the corrupted file beside the original's seal.
//! Cases that once failed belong in `regressions` below.

use std::path::Path;

use glam::DVec3;
use proptest::prelude::*;
use sim::output::frame::{self, FrameMeta};
use sim::{Kind, Particles};

fn valid_frame(path: &Path) -> Vec<u8> {
    let mut p = Particles::default();
    for i in 0..40 {
        p.push(DVec3::new(i as f64 * 1e-3, 0.5e-3, 2e-3), if i % 3 == 0 { Kind::Surface } else { Kind::Water });
    }
    let meta = FrameMeta { time: 0.001, step: 10, l0: 1e-3, scene: "s".into(), config_hash: "h".into(), version: "v".into() };
    frame::write(path, &p, None, None, &meta).unwrap();
    std::fs::read(path).unwrap()
}

/// Writes `bytes` with the seal of `original` beside them and reads them back.
fn check(bytes: &[u8], original: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frame_000007.h5");
    std::fs::write(&path, original).unwrap();
    frame::seal(&path).unwrap();
    std::fs::write(&path, bytes).unwrap();
    if bytes != original {
        let e = frame::read(&path).unwrap_err().to_string();
        assert!(e.contains("seal"), "{e}");
    }
    if let Err(e) = frame::read(&path) {
        assert!(e.to_string().contains("frame_000007.h5"), "{e}");
    }
    if let Err(e) = sim::output::checkpoint::read(&path) {
        assert!(e.to_string().contains("frame_000007.h5"), "{e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    #[test]
    fn truncated_frames_are_errors(cut in 0.0f64..1.0) {
        let dir = tempfile::tempdir().unwrap();
        let bytes = valid_frame(&dir.path().join("v.h5"));
        check(&bytes[..(cut * bytes.len() as f64) as usize], &bytes);
    }

    #[test]
    fn bit_flipped_frames_are_errors_or_frames(flips in proptest::collection::vec((0.0f64..1.0, 0u8..8), 1..6)) {
        let dir = tempfile::tempdir().unwrap();
        let original = valid_frame(&dir.path().join("v.h5"));
        let mut bytes = original.clone();
        for (at, bit) in flips {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] ^= 1 << bit;
        }
        check(&bytes, &original);
    }
}

#[test]
fn regressions() {
    let dir = tempfile::tempdir().unwrap();
    let original = valid_frame(&dir.path().join("v.h5"));
    // Empty and header-only files, and one byte flipped at the superblock.
    check(b"", &original);
    check(b"\x89HDF\r\n\x1a\n", &original);
    let mut flipped = original.clone();
    flipped[20] ^= 0x10;
    check(&flipped, &original);
    // A file with no seal at all (foreign, or a write killed before its seal).
    let path = dir.path().join("foreign.h5");
    std::fs::write(&path, &original).unwrap();
    let e = frame::read(&path).unwrap_err().to_string();
    assert!(e.contains("foreign.h5") && e.contains("no seal"), "{e}");
}
