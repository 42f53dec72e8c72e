//! The nbar application crate: recording runs (CSV, JSON, MCAP) for now; the renderer and the
//! sketcher build on it.

pub mod record;

pub use nbar_solver as solver;
