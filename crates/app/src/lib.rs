//! The nbar application crate: recording runs (CSV, JSON, MCAP) and drawing mechanisms (the CPU
//! scene and its SVG form); the GPU renderer and the sketcher build on them.

pub mod record;
pub mod render;

pub use nbar_solver as solver;
