//! # Cases: validation runs that the solver measures itself on
//!
//! Scenes with known answers that need more than a scene builder: a film's retraction,
//! its hole's radius tracked over time against Taylor-Culick's speed ([`retraction`]).
//! The pipeline's `validate` command runs them beside its own cases.

pub mod retraction;
