//! Drawing a mechanism: a [`Scene`] built on the CPU from a solved state (bars, plates, pins, ground
//! symbols, sliders, contour colours, traces, ghosts, arrows, a colour bar), a [`Camera`] that fits a
//! run's motion, vector writers ([`svg`], [`dxf`] for fabrication) and animations of a run ([`Film`], [`animation`]). The GPU renderer draws the same scene.

pub mod animation;
pub mod band;
pub mod camera;
pub mod centres;
pub mod colour_bar;
pub mod dxf;
pub mod forces;
pub mod frame;
mod geometry;
mod ghosts;
pub mod gpu;
pub mod labels;
pub mod marks;
pub mod readback;
pub mod scene;
pub mod sketch;
pub mod svg;
mod tessellate;
mod text;
pub use text::TextError;
pub mod theme;

pub use animation::{AnimationEncoder, AnimationError, AnimationFormat};
pub use camera::{Camera, fit_camera, motion_bounds};
pub use frame::{Film, FrameError, FrameOptions, frame};
pub use scene::{ColourBar, Scene, SceneOptions, Theme, build_scene};
