//! The settings that survive restarts and the autosaved session, as plain data: the tools, contour
//! and trace choices, the run's settings and the view. No egui state, no sketch edits.

use eframe::egui;
use nbar_solver::Sketch;
use nbar_solver::contour::{ColourMap, Quantity, Range};
use serde::{Deserialize, Serialize};

use super::run::RunSettings;
use super::view::View;
use crate::render::{Theme, scene::ContourOptions};

/// The storage key of the autosaved session.
pub const STORAGE_KEY: &str = "nbar-session";

/// The sketching tools.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Tool {
    /// Select and drag joints; drag the background to pan.
    #[default]
    Select,
    /// Place joints.
    Joint,
    /// Drag from joint to joint to draw a link.
    Link,
    /// Click a joint to make it a ground pivot (again to free it).
    Ground,
    /// Click a binary link to turn it into a slider.
    Slider,
    /// Click three joints to merge them into a rigid plate.
    Plate,
    /// Click a joint or a point on a link to trace its path.
    Trace,
    /// Click a joint or link to delete it.
    Delete,
}

impl Tool {
    /// Every tool, in toolbar order.
    pub const ALL: [Tool; 8] = [
        Tool::Select,
        Tool::Joint,
        Tool::Link,
        Tool::Ground,
        Tool::Slider,
        Tool::Plate,
        Tool::Trace,
        Tool::Delete,
    ];

    /// Its keyboard shortcut.
    pub fn key(self) -> egui::Key {
        match self {
            Tool::Select => egui::Key::S,
            Tool::Joint => egui::Key::J,
            Tool::Link => egui::Key::L,
            Tool::Ground => egui::Key::G,
            Tool::Slider => egui::Key::K,
            Tool::Plate => egui::Key::P,
            Tool::Trace => egui::Key::T,
            Tool::Delete => egui::Key::X,
        }
    }

    /// Its name on the toolbar.
    pub fn name(self) -> &'static str {
        match self {
            Tool::Select => "Select",
            Tool::Joint => "Joint",
            Tool::Link => "Link",
            Tool::Ground => "Ground",
            Tool::Slider => "Slider",
            Tool::Plate => "Plate",
            Tool::Trace => "Trace",
            Tool::Delete => "Delete",
        }
    }

    /// What it does, for its tooltip.
    pub fn help(self) -> &'static str {
        match self {
            Tool::Select => {
                "Select a joint or link; drag a joint to reshape (re-solves live); drag the background to pan"
            }
            Tool::Joint => "Click to place a joint (snaps to the grid and to joints)",
            Tool::Link => {
                "Drag from a joint to another (or to empty space, which places a joint) to draw a link"
            }
            Tool::Ground => "Click a joint to make it a ground pivot; click again to free it",
            Tool::Slider => "Click a link P–Q: Q then slides along the line PQ, on what P belongs to",
            Tool::Plate => "Click three joints to merge them into one rigid plate",
            Tool::Trace => "Click a joint or a point on a link to draw its path; again to remove it",
            Tool::Delete => "Click a joint or link to delete it (with what depends on it)",
        }
    }
}

/// What a contour shows, as the user set it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ContourSetting {
    /// Contours on.
    pub on: bool,
    /// With an automatic range, the range of the frame on show (else of the whole run, so that a
    /// colour means one value in every frame).
    pub per_frame: bool,
    /// The options passed to the scene.
    pub options: ContourOptions,
}

impl Default for ContourSetting {
    fn default() -> Self {
        ContourSetting {
            on: false,
            per_frame: false,
            options: ContourOptions {
                quantity: Quantity::Omega,
                gradient: false,
                map: ColourMap::Paper,
                range: Range::Auto,
            },
        }
    }
}

/// A traced point, as the user picked it: a joint by id, or a point of a link in the link's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TraceSpec {
    /// A joint.
    Joint(String),
    /// A point of a link at local coordinates.
    OnLink(String, [f64; 2]),
}

/// The instant-centre layer of the canvas.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct CentreSetting {
    /// Mark the centres of the chosen pairs.
    pub show: bool,
    /// Draw their fixed and moving centrodes over the run.
    pub centrodes: bool,
    /// The pairs shown, by their bodies' names; `None`: every pair that is not a pin or a slide.
    pub pairs: Option<Vec<(String, String)>>,
}

impl CentreSetting {
    /// The pairs shown, as indices into `centres.pairs` (names the mechanism no longer has are
    /// skipped).
    pub fn chosen(&self, centres: &nbar_solver::Centres) -> Vec<usize> {
        match &self.pairs {
            None => crate::render::centres::chosen_pairs(centres, None).unwrap_or_default(),
            Some(list) => list
                .iter()
                .filter_map(|(a, b)| centres.pair_index(centres.body_index(a)?, centres.body_index(b)?))
                .collect(),
        }
    }
}

/// The settings that survive restarts (no sketch inside: that is the [`Document`](super::document::Document)'s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Dark canvas and UI.
    pub dark: bool,
    /// Contour colouring.
    pub contour: ContourSetting,
    /// Draw the other configurations as ghosts.
    pub ghosts: bool,
    /// Ghost every other configuration, not only the nearest two.
    pub all_ghosts: bool,
    /// The labels on the canvas (joint names; link names and lengths on request).
    pub labels: crate::render::scene::Labels,
    /// Snap to the grid.
    pub grid_snap: bool,
    /// Velocity arrows.
    pub arrows: bool,
    /// Acceleration arrows.
    pub acceleration_arrows: bool,
    /// The run's schedule and limit behaviour.
    pub run: RunSettings,
    /// Playback speed (× real time).
    pub speed: f64,
    /// The link seen as ground (an inversion); `None` for the real ground.
    pub ground: Option<String>,
    /// All inversions side by side.
    pub all_inversions: bool,
    /// Traced points.
    pub traces: Vec<TraceSpec>,
    /// The instant-centre layer.
    pub centres: CentreSetting,
    /// Each pin's force drawn as an arrow (kinetostatics from the sketch's dynamics).
    pub forces: bool,
    /// The interference layer: clearances over the run, the closest approach and contacts drawn.
    pub interference: bool,
    /// Each traced joint's tolerance band drawn around its path, with every hole and link length
    /// within ± this (worst case, first order); `None`: no bands.
    pub tolerance_bands: Option<f64>,
    /// The view.
    pub view: View,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            dark: false,
            contour: ContourSetting::default(),
            ghosts: false,
            all_ghosts: false,
            labels: crate::render::scene::Labels::default(),
            grid_snap: true,
            arrows: false,
            acceleration_arrows: false,
            run: RunSettings::default(),
            speed: 1.0,
            ground: None,
            all_inversions: false,
            traces: Vec::new(),
            centres: CentreSetting::default(),
            forces: false,
            interference: false,
            tolerance_bands: None,
            view: View::default(),
        }
    }
}

impl Settings {
    /// The canvas theme.
    pub fn theme(&self) -> Theme {
        if self.dark { Theme::Dark } else { Theme::Light }
    }

    /// What of the settings the scene shows (the view and the playback speed are not in it).
    pub(crate) fn scene_part(&self) -> ScenePart {
        ScenePart {
            dark: self.dark,
            contour: self.contour,
            ghosts: (self.ghosts, self.all_ghosts),
            labels: self.labels,
            arrows: (self.arrows, self.acceleration_arrows),
            ground: self.ground.clone(),
            traces: self.traces.clone(),
            centres: self.centres.clone(),
            tolerance_bands: self.tolerance_bands,
        }
    }
}

/// What the autosave writes: the sketch and its file with the settings (the settings' fields at the
/// top level, as before the sketch had a part of its own).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Session {
    /// The sketch.
    pub sketch: Sketch,
    /// Its file.
    pub path: Option<String>,
    /// The settings.
    #[serde(flatten)]
    pub settings: Settings,
}

impl Default for Session {
    fn default() -> Self {
        Session {
            sketch: Sketch::default_four_bar(),
            path: None,
            settings: Settings::default(),
        }
    }
}

/// What of the settings a scene shows.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ScenePart {
    dark: bool,
    contour: ContourSetting,
    ghosts: (bool, bool),
    labels: crate::render::scene::Labels,
    arrows: (bool, bool),
    ground: Option<String>,
    traces: Vec<TraceSpec>,
    centres: CentreSetting,
    tolerance_bands: Option<f64>,
}
