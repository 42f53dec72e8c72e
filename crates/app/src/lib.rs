//! The nbar renderer and interactive sketcher.
//!
//! For now this crate only re-exports the solver; the renderer and the sketcher build on it.

pub use nbar_solver as solver;
