//! # Numerics: the MPS method's discrete operators and solvers
//!
//! What every model is written with, knowing nothing of the scene or the models:
//! the weight function of eq. (7) and the number density of eq. (8) ([`kernel`]), the
//! neighbour lists ([`grid`]), the MPS gradient, divergence and Laplacian ([`operators`]),
//! the one assembly of every Laplacian-type system ([`system`]), the preconditioned
//! conjugate-gradient solver and its settings ([`ppe`]) with the two-level preconditioner
//! ([`deflation`]), and the time-step limits ([`limits`]).

pub mod deflation;
pub mod grid;
pub mod kernel;
pub mod limits;
pub mod operators;
pub mod ppe;
pub mod system;
