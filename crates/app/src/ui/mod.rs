//! The interactive sketcher: an eframe app that sketches, edits, plays, colours, switches
//! configurations, inverts and plots a mechanism. The canvas is drawn by the same renderer as the
//! off-screen PNGs, through an egui paint callback.
//!
//! Data flows one way: the canvas, the panels, the keyboard and the page push [`Command`]s; they are
//! applied once, at the end of the frame ([`NbarApp::execute`]); an edit changes the [`Document`]'s
//! sketch, and [`NbarApp::rebuild`] turns it into a mechanism (loops and plan built once) and a
//! [`Run`] (every state of the schedule); the canvas, the loop table and the plots only read the
//! run. The configurations of a step (the configurations panel, the ghosts) are solved once and kept
//! with the run ([`run::Listings`]), so a frame that only shows a computed run solves nothing
//! ([`NbarApp::solves`] counts).
//!
//! The modules import each other in one direction: `settings`, `points`, `document`, `ends`, `blocks`, `dynamics`, `run`, `force_run`, `series`, `view`,
//! `platform` (plain data and services) → `command` → `state` → `apply`, `files`, `animate`, `canvas`,
//! `panels` → `app` (the frame).

mod animate;
mod app;
mod apply;
pub mod blocks;
pub mod canvas;
pub mod command;
mod design;
pub mod document;
pub mod dynamics;
pub mod ends;
pub mod examples;
pub mod files;
pub mod force_run;
mod interference;
#[cfg(not(target_arch = "wasm32"))]
pub mod live;
mod panels;
pub mod platform;
pub mod points;
pub mod run;
pub mod series;
pub mod settings;
pub mod share;
pub mod state;
pub mod synthesis;
pub mod view;
mod words;

pub use command::{Command, Edit, Export};
pub use document::Document;
pub use examples::{EXAMPLES, example};
pub use run::Run;
pub use series::{Axis, Plots, Value};
pub use settings::{STORAGE_KEY, Session, Settings, Tool, TraceSpec};
pub use state::NbarApp;
