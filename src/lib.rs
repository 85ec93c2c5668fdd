//! # pipeline: the bursting-bubble film, from particles to PNG
//!
//! The thin orchestrating crate over the three stage crates: [`sim`] (MPS simulation to
//! HDF5 frames), [`mesher`] (marching-cubes water surface to PLY) and [`render`] (Embree
//! ray tracing to PNG). It owns the command line ([`cli`]), the config file ([`config`],
//! with scene inheritance in [`inherit`]), the cache of every stage's outputs and their
//! hashes ([`cache`]), progress ([`progress`]), the estimate of each stage's work and
//! memory that refuses what the machine or the config's `[limits]` cannot take before
//! anything is written ([`budget`]), and the validation and stability cases read from
//! `validation.toml` ([`cases`], plotted by [`plot`]), and `compare`'s high-speed video,
//! read from a folder of frames or through the ffmpeg program ([`video`]). The stage
//! crates read and write only the files they are handed.

pub mod bench;
pub mod budget;
pub mod cache;
pub mod cases;
pub mod cli;
pub mod compare;
pub mod config;
pub mod inherit;
pub mod label;
pub mod lock;
pub mod memory;
pub mod plot;
pub mod mesh_stage;
pub mod movie;
pub mod progress;
pub mod render_error;
pub mod render_stage;
pub mod roughness;
pub mod sim_stage;
pub mod stages;
pub mod text;
pub mod video;
pub mod xdmf;
