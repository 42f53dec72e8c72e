//! The nbar application crate: recording runs (CSV, JSON, MCAP), drawing mechanisms (the CPU scene,
//! its SVG form and the wgpu renderer) and the interactive sketcher ([`ui::NbarApp`]).

pub mod record;
pub mod render;
pub mod ui;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use nbar_solver as solver;
pub use ui::NbarApp;
