//! The nbar application crate: recording runs (CSV, JSON, MCAP), drawing mechanisms (the CPU scene,
//! its SVG form and the wgpu renderer) and, with the `gui` feature (on by default), the interactive
//! sketcher (`ui::NbarApp`). `record` and `render` need no egui: a build without `gui` links neither
//! eframe nor rfd.

// The app's functions stay short (also checked from the source by tests/architecture.rs).
#![warn(clippy::too_many_lines)]

#[cfg(any(test, feature = "bench-hooks"))]
pub mod bench_hooks;
#[cfg(not(target_arch = "wasm32"))]
pub mod live;
#[cfg(all(feature = "gui", not(target_arch = "wasm32")))]
pub mod native;
pub mod record;
pub mod render;
pub mod report;
#[cfg(feature = "gui")]
pub mod ui;
#[cfg(all(feature = "gui", target_arch = "wasm32"))]
pub mod web;

pub use nbar_solver as solver;
#[cfg(feature = "gui")]
pub use ui::NbarApp;
