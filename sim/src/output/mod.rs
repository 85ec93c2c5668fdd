//! # Output: what the solver writes
//!
//! The HDF5 particle frames the mesher reads ([`frame`]) and the checkpoints a killed run
//! resumes from, bit for bit ([`checkpoint`]). Both are written through a temporary file
//! and a rename, and sealed with a checksum.

pub mod checkpoint;
pub mod frame;
