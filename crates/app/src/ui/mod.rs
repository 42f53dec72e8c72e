//! The interactive sketcher: an eframe app that sketches, edits, plays, colours, switches
//! configurations, inverts and plots a mechanism. The canvas is drawn by the same [`Renderer`] as
//! the off-screen PNGs, through an egui paint callback.
//!
//! Data flows one way: every edit changes the [`Document`]'s sketch; [`NbarApp::rebuild`] turns the
//! sketch into a mechanism (loops and plan built once) and a [`Run`] (every state of the schedule);
//! the canvas, the loop table and the plots only read the run. The configurations of a step (the
//! configurations panel, the ghosts) are solved once and kept with the run ([`run::Listings`]), so
//! a frame that only shows a computed run solves nothing ([`NbarApp::solves`] counts).

pub mod canvas;
pub mod document;
mod panels;
pub mod run;
pub mod share;

pub use panels::{Axis, EXAMPLES, Plots, Value, example};

use std::sync::Arc;

use eframe::egui;
use glam::DVec2;
use nbar_solver::contour::{ColourMap, Quantity, Range};
use nbar_solver::{Configuration, Frame, Mechanism, Sketch, State, TracePoint};
use serde::{Deserialize, Serialize};

use crate::render::gpu::Renderer;
use crate::render::{Scene, SceneOptions, Theme, build_scene, scene::ContourOptions, scene::sketch_scene};
use canvas::View;
use document::{Document, Item};
use run::{Run, RunSettings};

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
    /// The options passed to the scene.
    pub options: ContourOptions,
}

impl Default for ContourSetting {
    fn default() -> Self {
        ContourSetting {
            on: false,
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

/// Settings that survive restarts, with the sketch (the autosave).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Session {
    /// The sketch.
    pub sketch: Sketch,
    /// Its file.
    pub path: Option<String>,
    /// Dark canvas and UI.
    pub dark: bool,
    /// Contour colouring.
    pub contour: ContourSetting,
    /// Draw the other configurations as ghosts.
    pub ghosts: bool,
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
    /// The view.
    pub view: View,
}

impl Default for Session {
    fn default() -> Self {
        Session {
            sketch: Sketch::default_four_bar(),
            path: None,
            dark: false,
            contour: ContourSetting::default(),
            ghosts: false,
            grid_snap: true,
            arrows: false,
            acceleration_arrows: false,
            run: RunSettings::default(),
            speed: 1.0,
            ground: None,
            all_inversions: false,
            traces: Vec::new(),
            view: View::default(),
        }
    }
}

/// The mechanism built from the sketch, its run, and the configurations at the run's steps as they
/// are solved.
pub struct Solved {
    /// The mechanism (loops and plan).
    pub mechanism: Mechanism,
    /// Its run.
    pub run: Run,
    /// The configurations at each step, solved once each.
    pub listings: run::Listings,
}

impl Solved {
    /// Step k's configurations: solved now unless `playing` (a frame during playback solves
    /// nothing; what was solved before, or ahead by [`run::Listings::prepare_all`], is shown).
    pub fn listing(&self, k: usize, playing: bool) -> Option<std::rc::Rc<run::Listing>> {
        if playing {
            self.listings.cached(k)
        } else {
            self.listings.at(&self.mechanism, &self.run, k)
        }
    }
}

/// A drag in progress on the canvas.
#[derive(Debug, Clone, PartialEq)]
enum Drag {
    /// Moving a joint.
    Joint(String),
    /// Drawing a link from a joint.
    Link(String),
    /// Panning.
    Pan,
}

/// The sketcher.
pub struct NbarApp {
    /// The sketch and its history.
    pub doc: Document,
    /// Settings (persisted with the sketch).
    pub session: Session,
    /// The mechanism and run of the last sketch that built, if any.
    pub solved: Option<Solved>,
    /// Why the current sketch does not make a mechanism (the canvas says so); the last good
    /// mechanism stays in `solved`.
    pub error: Option<String>,
    /// The current tool.
    pub tool: Tool,
    /// The selection.
    pub selection: Option<Item>,
    /// Joints picked so far with the plate tool.
    pub plate_pick: Vec<String>,
    /// The position in the run (a step, fractional while playing).
    pub cursor: f64,
    /// Playing.
    pub playing: bool,
    /// Playing backwards.
    pub backwards: bool,
    /// The run starts at this time, in this configuration (set by switching configurations).
    pub anchor: (f64, Option<Configuration>),
    /// A message for the status line.
    pub status: String,
    /// Plot series and axis.
    pub plots: panels::Plots,
    drag: Option<Drag>,
    built_from: Option<Sketch>,
    fit_pending: bool,
    gpu: bool,
    canvas_rect: egui::Rect,
    /// The scene of the current frame, built when something it shows changed.
    scene: Option<Arc<Scene>>,
    /// The graphics backend in use ("Vulkan", "WebGPU", "WebGL2", …), for the status bar and the page.
    pub backend: String,
    /// The app's device and queue (from egui_wgpu), for PNG exports.
    device: Option<crate::render::gpu::Gpu>,
    /// Frames drawn so far.
    pub frames: u64,
    /// Solves made so far: the runs' states and the configurations listed (see [`NbarApp::solves`]).
    solves: std::rc::Rc<std::cell::Cell<u64>>,
    /// A PNG export waiting for its frame to come back from the GPU (in a browser).
    pending_png: Option<crate::render::gpu::Readback>,
    /// What the last autosave wrote: the settings, the sketch and its path (kept apart because
    /// `session.sketch` is only the sketch the app started with), to see whether a save is due.
    autosaved: Option<(Session, Sketch, Option<String>)>,
}

impl NbarApp {
    /// The app as eframe starts it: the renderer installed in egui_wgpu's callback resources, the
    /// autosaved session restored (else the default four-bar).
    pub fn new(cc: &eframe::CreationContext<'_>) -> NbarApp {
        #[cfg(not(target_arch = "wasm32"))]
        let session = cc
            .storage
            .and_then(|s| eframe::get_value::<Session>(s, STORAGE_KEY))
            .unwrap_or_default();
        #[cfg(target_arch = "wasm32")]
        let session = crate::web::load_session().unwrap_or_default();
        let mut app = NbarApp::with_session(session);
        if let Some(rs) = &cc.wgpu_render_state {
            let renderer = Renderer::new(&rs.device, &rs.queue, rs.target_format);
            rs.renderer.write().callback_resources.insert(renderer);
            app.gpu = true;
            let info = rs.adapter.get_info();
            app.backend = match info.backend {
                wgpu::Backend::BrowserWebGpu => "WebGPU".into(),
                wgpu::Backend::Gl if cfg!(target_arch = "wasm32") => "WebGL2".into(),
                b => format!("{b:?} ({})", info.name),
            };
            app.device = Some(crate::render::gpu::Gpu {
                device: rs.device.clone(),
                queue: rs.queue.clone(),
                info,
            });
        }
        cc.egui_ctx.set_theme(if app.session.dark {
            egui::Theme::Dark
        } else {
            egui::Theme::Light
        });
        app
    }

    /// The app on `session`, without a GPU (the canvas then says so).
    pub fn with_session(session: Session) -> NbarApp {
        let doc = Document::new(session.sketch.clone(), session.path.clone());
        let mut app = NbarApp {
            doc,
            session,
            solved: None,
            error: None,
            tool: Tool::Select,
            selection: None,
            plate_pick: Vec::new(),
            cursor: 0.0,
            playing: false,
            backwards: false,
            anchor: (0.0, None),
            status: String::new(),
            plots: panels::Plots::default(),
            drag: None,
            built_from: None,
            fit_pending: true,
            gpu: false,
            canvas_rect: egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(800.0, 600.0)),
            scene: None,
            backend: String::new(),
            device: None,
            pending_png: None,
            autosaved: None,
            frames: 0,
            solves: std::rc::Rc::default(),
        };
        app.rebuild();
        app
    }

    /// Rebuilds the mechanism and its run when the sketch changed since the last build (or always,
    /// with `force`, after run settings changed). On failure the reason goes to `error` and the last
    /// good mechanism stays.
    pub fn rebuild(&mut self) {
        self.rebuild_with(false);
    }

    fn rebuild_with(&mut self, force: bool) {
        if !force && self.built_from.as_ref() == Some(&self.doc.sketch) {
            return;
        }
        self.built_from = Some(self.doc.sketch.clone());
        self.scene = None;
        let built = Mechanism::from_sketch(&self.doc.sketch)
            .map_err(|e| e.to_string())
            .and_then(|m| {
                Run::compute(&m, &self.session.run, self.anchor.0, self.anchor.1.clone())
                    .map(|run| {
                        self.solves.set(self.solves.get() + run.states.len() as u64);
                        let listings = run::Listings::new(run.states.len(), self.solves.clone());
                        Solved {
                            mechanism: m,
                            run,
                            listings,
                        }
                    })
                    .map_err(|e| e.to_string())
            });
        match built {
            Ok(s) => {
                self.cursor = self.cursor.min(s.run.last() as f64);
                if let Some(g) = &self.session.ground
                    && s.mechanism.system.body(g).is_none()
                {
                    self.session.ground = None;
                }
                if self.plots.series.is_empty() || self.plots.for_sketch != self.doc.sketch.name {
                    self.plots.series = panels::default_series(&s.mechanism);
                    self.plots.for_sketch = self.doc.sketch.name.clone();
                }
                self.plots.series.retain(|v| v.fits(&s.mechanism));
                self.solved = Some(s);
                self.error = None;
            }
            Err(e) => {
                self.error = Some(e);
                self.playing = false;
            }
        }
    }

    /// How many solves the app has made: one per state of every run computed, and those of the
    /// configurations listed (2ⁿ position solves and one per configuration). Frames that only show
    /// a computed run — playback above all — add none.
    pub fn solves(&self) -> u64 {
        self.solves.get()
    }

    /// Whether the mechanism on show is built from the current sketch.
    pub fn is_current(&self) -> bool {
        self.error.is_none() && self.solved.is_some()
    }

    /// The step on show.
    pub fn step(&self) -> usize {
        self.cursor.max(0.0).round() as usize
    }

    /// The state on show (in the ground frame), if the sketch solves.
    pub fn state(&self) -> Option<&State> {
        let s = self.solved.as_ref()?;
        if self.error.is_some() {
            return None;
        }
        s.run.states.get(self.step().min(s.run.last()))
    }

    /// A state as seen from the chosen ground link.
    fn seen(&self, state: &State) -> State {
        match (&self.solved, &self.session.ground) {
            (Some(s), Some(g)) => match s.mechanism.system.body(g) {
                Some(body) => Frame::of(&s.mechanism.system, &body, state).invert(state),
                None => state.clone(),
            },
            _ => state.clone(),
        }
    }

    /// The displayed position of every sketch joint, in sketch order: solved (and inverted) when the
    /// sketch solves, as sketched otherwise.
    pub fn joint_positions(&self) -> Vec<(String, DVec2)> {
        if let (Some(solved), Some(state)) = (&self.solved, self.state()) {
            let seen = self.seen(state);
            return solved
                .mechanism
                .system
                .joints
                .iter()
                .zip(&seen.joints)
                .map(|(j, s)| (j.name.clone(), s.p))
                .collect();
        }
        self.doc
            .sketch
            .joints
            .iter()
            .map(|j| (j.id.clone(), DVec2::new(j.x, j.y)))
            .collect()
    }

    /// The traced points as the solver names them.
    fn trace_points(&self, m: &Mechanism) -> Vec<TracePoint> {
        self.session
            .traces
            .iter()
            .filter_map(|t| match t {
                TraceSpec::Joint(id) => m
                    .system
                    .joints
                    .iter()
                    .position(|j| &j.name == id)
                    .map(TracePoint::Joint),
                TraceSpec::OnLink(link, local) => m
                    .system
                    .body(link)
                    .map(|b| TracePoint::OnBody(b, DVec2::from(*local))),
            })
            .collect()
    }

    /// The scene on show: the mechanism at the cursor (with ghosts, traces, contours, arrows as set),
    /// or the bare sketch when it does not solve.
    pub fn build_scene(&self) -> Scene {
        let theme = if self.session.dark {
            Theme::Dark
        } else {
            Theme::Light
        };
        let (Some(solved), Some(state)) = (&self.solved, self.state()) else {
            let unit = self.solved.as_ref().map_or(0.0, |s| s.mechanism.system.size());
            return sketch_scene(&self.doc.sketch, theme, unit);
        };
        let m = &solved.mechanism;
        let k = self.step().min(solved.run.last());
        let seen = self.seen(state);
        let ghosts: Vec<State> = if self.session.ghosts {
            solved
                .listing(k, self.playing)
                .map(|l| l.others(&state.configuration).map(|s| self.seen(s)).collect())
                .unwrap_or_default()
        } else {
            Vec::new()
        };
        let points = self.trace_points(m);
        let traces = points
            .iter()
            .map(|p| {
                solved
                    .run
                    .states
                    .iter()
                    .map(|s| {
                        let seen = self.seen(s);
                        p.position(m, &seen)
                    })
                    .collect()
            })
            .collect();
        let options = SceneOptions {
            contour: self.session.contour.on.then_some(self.session.contour.options),
            traces,
            arrows: self.session.arrows,
            acceleration_arrows: self.session.acceleration_arrows,
            theme,
            ground: self.session.ground.clone(),
        };
        build_scene(m, &seen, &ghosts, &options)
    }

    /// The world box of the whole run (every step) as seen now, for fitting the view.
    pub fn run_bounds(&self) -> (DVec2, DVec2) {
        let scene = self.build_scene();
        let (mut lo, mut hi) = scene.bounds();
        if let (Some(solved), true) = (&self.solved, self.is_current()) {
            let theme = scene.theme;
            let plain = SceneOptions {
                theme,
                ground: self.session.ground.clone(),
                ..Default::default()
            };
            let n = solved.run.states.len();
            for s in solved.run.states.iter().step_by((n / 90).max(1)) {
                let (a, b) = build_scene(&solved.mechanism, &self.seen(s), &[], &plain).bounds();
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
        (lo, hi)
    }

    /// Applies an edit as one undoable step and rebuilds; a refused edit goes to the status line.
    pub fn apply(
        &mut self,
        label: &str,
        merge: Option<&str>,
        edit: impl FnOnce(&mut Sketch) -> Result<(), document::EditError>,
    ) {
        // Edits are made on the sketch as drawn, at the start of the run, in the ground frame.
        self.playing = false;
        self.cursor = 0.0;
        self.anchor = (0.0, None);
        match self.doc.edit(label, merge, edit) {
            Ok(()) => {
                self.status.clear();
                self.rebuild();
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    /// Replaces the whole sketch (new, open, example) and fits the view to it.
    pub fn open_sketch(&mut self, sketch: Sketch, path: Option<String>, label: &str) {
        self.doc.replace(sketch, path, label);
        self.after_replace();
    }

    fn after_replace(&mut self) {
        self.selection = None;
        self.plate_pick.clear();
        self.session.traces.clear();
        self.session.ground = None;
        self.cursor = 0.0;
        self.anchor = (0.0, None);
        self.playing = false;
        self.rebuild();
        self.fit_pending = true;
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) {
        if self.doc.undo() {
            self.cursor = 0.0;
            self.rebuild();
        }
    }

    /// Redoes the last undone edit.
    pub fn redo(&mut self) {
        if self.doc.redo() {
            self.cursor = 0.0;
            self.rebuild();
        }
    }

    /// Switches to configuration `c`, listed at the current input: the run restarts here in it.
    pub fn switch_configuration(&mut self, c: Configuration) {
        let Some(solved) = &self.solved else { return };
        let k = self.step().min(solved.run.last());
        let t = solved.run.times[k];
        let before = (self.anchor.clone(), self.cursor);
        self.anchor = (t, Some(c));
        self.cursor = 0.0;
        self.rebuild_with(true);
        if self.error.is_some() {
            // Back to the run that worked.
            (self.anchor, self.cursor) = before;
            let why = self.error.take().unwrap_or_default();
            self.rebuild_with(true);
            self.status = format!("that configuration cannot start here: {why}");
        }
    }

    /// Sees the mechanism from link `ground` (`None`: the real ground) and refits the view.
    pub fn set_ground(&mut self, ground: Option<String>) {
        self.session.ground = ground;
        self.scene = None;
        self.fit_pending = true;
    }

    /// Advances playback by `seconds` of wall time.
    pub fn advance(&mut self, seconds: f64) {
        let Some(solved) = &self.solved else { return };
        if !self.playing || self.error.is_some() {
            return;
        }
        let last = solved.run.last() as f64;
        let steps = seconds * self.session.speed / solved.run.dt.max(1e-12);
        let sign = if self.backwards { -1.0 } else { 1.0 };
        let mut c = self.cursor + sign * steps;
        let ended =
            solved.run.limit_before(solved.run.last()).is_some() && !self.session.run.reverse_at_limit;
        if c > last {
            if ended {
                c = last;
                self.playing = false;
            } else {
                c = if last > 0.0 { c % (last + 1.0) } else { 0.0 };
            }
        } else if c < 0.0 {
            c = if last > 0.0 {
                last + 1.0 + c % (last + 1.0)
            } else {
                0.0
            };
        }
        self.cursor = c.clamp(0.0, last);
        self.scene = None;
    }

    /// Steps the cursor by `n` (negative: back), stopping playback.
    pub fn step_by(&mut self, n: i64) {
        let Some(solved) = &self.solved else { return };
        self.playing = false;
        self.cursor = (self.step() as i64 + n).clamp(0, solved.run.last() as i64) as f64;
        self.scene = None;
    }

    /// The run settings changed: rebuild the run.
    pub fn run_changed(&mut self) {
        self.anchor = (0.0, None);
        self.cursor = 0.0;
        self.rebuild_with(true);
    }

    /// Sets the view (cancelling a pending fit).
    pub fn set_view(&mut self, view: View) {
        self.session.view = view;
        self.fit_pending = false;
    }

    /// The canvas rectangle of the last frame (screen points).
    pub fn canvas_rect(&self) -> egui::Rect {
        self.canvas_rect
    }

    /// The screen point of world point `p` on the canvas.
    pub fn screen_of(&self, p: DVec2) -> egui::Pos2 {
        self.session.view.to_screen(self.canvas_rect, p)
    }

    /// The session to autosave: the current sketch with the settings.
    pub fn session_to_save(&self) -> Session {
        Session {
            sketch: self.doc.sketch.clone(),
            path: self.doc.path.clone(),
            ..self.session.clone()
        }
    }

    /// Whether the sketch or a setting changed since the last autosave. Compared in place, so it
    /// can run every frame without copying or serialising anything.
    pub fn autosave_due(&self) -> bool {
        self.autosaved.as_ref().is_none_or(|(session, sketch, path)| {
            *session != self.session || *sketch != self.doc.sketch || *path != self.doc.path
        })
    }

    /// The session to write now, noted as autosaved.
    pub fn autosave(&mut self) -> Session {
        self.autosaved = Some((
            self.session.clone(),
            self.doc.sketch.clone(),
            self.doc.path.clone(),
        ));
        self.session_to_save()
    }

    /// Opens a file dropped on the window (read at once natively; in a browser read asynchronously
    /// and opened at a later frame).
    fn dropped_files(&mut self, ctx: &egui::Context) {
        let files = ctx.input(|i| i.raw.dropped_files.clone());
        let Some(f) = files.into_iter().next() else { return };
        let name = f.path().display().to_string();
        #[cfg(not(target_arch = "wasm32"))]
        match f.bytes().map(String::from_utf8) {
            Ok(Ok(text)) => self.open_text(&name, &text),
            Ok(Err(e)) => self.status = format!("{name}: not a text file ({e})"),
            Err(e) => self.status = format!("cannot read {name}: {e}"),
        }
        #[cfg(target_arch = "wasm32")]
        wasm_bindgen_futures::spawn_local(async move {
            let text = match f.bytes_async().await.map(String::from_utf8) {
                Ok(Ok(text)) => text,
                // An unreadable file still reaches the app, which says why it cannot be opened.
                Ok(Err(e)) => format!("not a text file: {e}"),
                Err(e) => format!("cannot be read: {e}"),
            };
            crate::web::open_text(name, text);
        });
    }

    /// Opens a mechanism file's text; a bad file leaves the current sketch and says why.
    pub fn open_text(&mut self, name: &str, text: &str) {
        match panels::sketch_of(text) {
            Ok(s) => {
                let path = (!cfg!(target_arch = "wasm32")).then(|| name.to_string());
                self.open_sketch(s, path, &format!("open {name}"));
                self.status.clear();
            }
            Err(e) => self.status = format!("{name}: {e}"),
        }
    }

    /// Opens the sketch a share link's fragment carries; a damaged link says why.
    pub fn open_share_link(&mut self, fragment: &str) {
        match share::decode(fragment) {
            Ok(s) => {
                self.open_sketch(s, None, "open shared sketch");
                self.status.clear();
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    /// The app's state for the page and its tests, as JSON.
    pub fn status_json(&self) -> String {
        serde_json::json!({
            "solved": self.is_current(),
            "error": self.error,
            "status": self.status,
            "backend": self.backend,
            "joints": self.doc.sketch.joints.len(),
            "links": self.doc.sketch.links.len(),
            "ground": self.doc.sketch.joints.iter().filter(|j| j.ground).count(),
            "drivers": self.solved.as_ref().filter(|_| self.is_current()).map_or(0, |s| s.mechanism.system.drivers.len()),
            "step": self.step(),
            "tool": self.tool.name(),
            "frames": self.frames,
        })
        .to_string()
    }

    /// Starts a PNG export of the canvas as drawn (1280×800) on the app's own device; the file is
    /// written (natively) or downloaded (in a browser) when the frame is back.
    pub fn export_png(&mut self) {
        let Some(gpu) = &self.device else {
            // No window device (tests): the blocking off-screen path.
            match self.export_bytes("png") {
                Ok(b) => self.write_file("nbar.png", "PNG", "png", b),
                Err(e) => self.status = e,
            }
            return;
        };
        let (scene, camera) = self.export_frame();
        let mut r =
            crate::render::gpu::Renderer::new(&gpu.device, &gpu.queue, crate::render::gpu::OFFSCREEN_FORMAT);
        match crate::render::gpu::Readback::start(gpu, &mut r, &scene, &camera) {
            Ok(rb) => {
                #[cfg(not(target_arch = "wasm32"))]
                if let Err(e) = gpu.device.poll(wgpu::PollType::wait_indefinitely()) {
                    self.status = format!("PNG export: the GPU did not finish the frame: {e}");
                }
                self.pending_png = Some(rb);
                self.poll_png();
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    fn poll_png(&mut self) {
        let Some(rb) = &self.pending_png else { return };
        if let Some(gpu) = &self.device
            && let Err(e) = gpu.device.poll(wgpu::PollType::Poll)
        {
            self.status = format!("PNG export: the GPU did not answer: {e}");
        }
        match rb.pixels() {
            Ok(None) => {}
            Ok(Some(px)) => {
                let size = rb.size();
                self.pending_png = None;
                match crate::render::gpu::encode_png(&px, size) {
                    Ok(b) => self.write_file("nbar.png", "PNG", "png", b),
                    Err(e) => self.status = e.to_string(),
                }
            }
            Err(e) => {
                self.pending_png = None;
                self.status = e.to_string();
            }
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let cmd = |k| KeyboardShortcut::new(Modifiers::COMMAND, k);
        let cmd_shift = |k| KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, k);
        if ctx.input_mut(|i| i.consume_shortcut(&cmd_shift(Key::Z)) || i.consume_shortcut(&cmd(Key::Y))) {
            self.redo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&cmd(Key::Z))) {
            self.undo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&cmd(Key::S))) {
            self.save(false);
        }
        if ctx.input_mut(|i| i.consume_shortcut(&cmd(Key::O))) {
            self.open_dialog();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&cmd(Key::N))) {
            self.open_sketch(Document::empty().sketch, None, "new sketch");
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let plain = |i: &mut egui::InputState, k| i.consume_key(Modifiers::NONE, k);
        for t in Tool::ALL {
            if ctx.input_mut(|i| plain(i, t.key())) {
                self.tool = t;
                self.plate_pick.clear();
            }
        }
        if ctx.input_mut(|i| plain(i, Key::Space)) {
            self.playing = !self.playing;
        }
        if ctx.input_mut(|i| plain(i, Key::F)) {
            self.fit_pending = true;
        }
        if ctx.input_mut(|i| plain(i, Key::Period)) {
            self.step_by(1);
        }
        if ctx.input_mut(|i| plain(i, Key::Comma)) {
            self.step_by(-1);
        }
        if ctx.input_mut(|i| plain(i, Key::Delete) || plain(i, Key::Backspace))
            && let Some(item) = self.selection.take()
        {
            self.apply("delete", None, |s| document::delete(s, &item));
        }
        if ctx.input_mut(|i| plain(i, Key::Escape)) {
            self.selection = None;
            self.plate_pick.clear();
            self.drag = None;
        }
    }
}

impl eframe::App for NbarApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.frames += 1;
        #[cfg(target_arch = "wasm32")]
        self.page_frame();
        self.dropped_files(&ctx);
        self.poll_png();
        if self.pending_png.is_some() {
            // The frame comes back from the GPU asynchronously in a browser: keep polling.
            ctx.request_repaint();
        }
        self.shortcuts(&ctx);
        if self.playing {
            // Ghosts over a whole run are solved once, before its first frame of playback.
            if self.session.ghosts
                && let Some(s) = &self.solved
            {
                s.listings.prepare_all(&s.mechanism, &s.run);
            }
            let dt = ctx.input(|i| i.stable_dt).min(0.1) as f64;
            self.advance(dt);
            ctx.request_repaint();
        }
        panels::menu_bar(self, ui);
        panels::side_panel(self, ui);
        panels::bottom_panel(self, ui);
        egui::CentralPanel::no_frame().show(ui, |ui| self.canvas(ui));
        // What the renderer could not draw in the last frame's paint callbacks.
        if let Some(rs) = frame.wgpu_render_state()
            && let Some(e) = rs
                .renderer
                .read()
                .callback_resources
                .get::<Renderer>()
                .and_then(Renderer::take_failure)
        {
            self.status = format!("the canvas could not be drawn: {e}");
        }
        if self.session.all_inversions {
            panels::inversions_window(self, &ctx);
        }
        // eframe autosaves only at the end of a frame, and egui draws none while nothing happens:
        // while the session differs from the saved one, ask for a frame after the save interval so
        // that the last edit reaches the disk even if the app is then killed.
        #[cfg(not(target_arch = "wasm32"))]
        if self.autosave_due() {
            ctx.request_repaint_after(eframe::App::auto_save_interval(self));
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, STORAGE_KEY, &self.autosave());
    }

    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(2)
    }
}

/// Opens the sketcher in a window (wgpu backend), on `file` if given. Returns when the window closes.
#[cfg(not(target_arch = "wasm32"))]
pub fn run_native(file: Option<&std::path::Path>) -> Result<(), String> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("nbar")
            .with_inner_size([1280.0, 800.0]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let file = file.map(|p| p.to_path_buf());
    eframe::run_native(
        "nbar",
        options,
        Box::new(move |cc| {
            let mut app = NbarApp::new(cc);
            if let Some(p) = &file {
                app.open_path(p);
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| format!("cannot open the sketcher window: {e}"))
}
