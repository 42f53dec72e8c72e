//! The sketcher's state, in named parts, and what can be read from it without changing it: the
//! persisted [`Settings`], the [`Document`], the mechanism and its run ([`Solved`]), [`Playback`],
//! the tool and the canvas gesture ([`Gesture`]). Nothing here edits: every change is a
//! [`Command`] applied by [`NbarApp::execute`](super::NbarApp::execute).
//!
//! The module depends on the document, the run and the view, never on the panels or the canvas
//! that read it (so the modules of `ui` import each other in one direction only).

use std::borrow::Cow;
use std::rc::Rc;
use std::sync::Arc;

use eframe::egui;
use glam::DVec2;
use nbar_solver::contour::{Quantity, Range, run_range};
use nbar_solver::{Inversion, Mechanism, Sketch, State, TracePoint};

use super::command::{Command, LinkEnd};
use super::document::{Document, Item};
use super::run::{self, Run};
use super::series::Plots;
use super::settings::{ScenePart, Session, Settings, Tool, TraceSpec};
use crate::render::motion_bounds;
use crate::render::scene::ContourOptions;
use crate::render::sketch::sketch_scene;
use crate::render::{Scene, SceneOptions, build_scene};

/// Every joint's band at every step, and the tolerance they were found for.
pub(crate) type BandCache = Option<(f64, Rc<Vec<Vec<f64>>>)>;

/// The mechanism built from the sketch, its run, and the configurations at the run's steps as they
/// are solved.
pub struct Solved {
    /// The mechanism (loops and plan).
    pub mechanism: Mechanism,
    /// Its run.
    pub run: Run,
    /// The configurations at each step, solved once each.
    pub listings: run::Listings,
    /// The contour ranges over the whole run, by quantity, computed once each (a frame of
    /// playback reads them instead of going over every state again).
    pub(crate) run_ranges: std::cell::RefCell<Vec<(Quantity, (f64, f64))>>,
    /// Its bodies and their pairs for the instant centres, found once per mechanism.
    pub centres: std::sync::Arc<nbar_solver::Centres>,
    /// Its force equations (from the sketch's dynamics), planned once per mechanism, or why not.
    pub forces: Result<std::sync::Arc<nbar_solver::forces::ForcePlan>, String>,
    /// The forces of every step of the run, solved on first use.
    pub(crate) force_run: std::cell::RefCell<Option<Rc<super::force_run::ForceRun>>>,
    /// Every joint's worst-case tolerance band at every step, for the tolerance the bands were
    /// found for, on first use.
    pub(crate) bands: std::cell::RefCell<BandCache>,
}

impl Solved {
    /// The forces of every step of the run (solved on first use), when the sketch has dynamics
    /// whose equations can be planned.
    pub fn force_run(&self) -> Option<Rc<super::force_run::ForceRun>> {
        self.mechanism.dynamics()?;
        let plan = self.forces.as_ref().ok()?;
        let mut cache = self.force_run.borrow_mut();
        let run = cache
            .get_or_insert_with(|| Rc::new(super::force_run::force_run(&self.mechanism, plan, &self.run)));
        Some(run.clone())
    }

    /// Every joint's worst-case band at every step of the run with every hole and link length
    /// within ±`t` (found on first use for each `t`); a step where the sensitivities cannot be
    /// found (a singular pose) has none (NaN), and its trace's band is not drawn.
    pub fn bands(&self, t: f64) -> Option<Rc<Vec<Vec<f64>>>> {
        if let Some((at, b)) = self.bands.borrow().as_ref()
            && *at == t
        {
            return Some(b.clone());
        }
        let m = &self.mechanism;
        let tolerances = m.uniform_tolerances(t, t).ok()?;
        let plan = m.band_plan(&tolerances).ok()?;
        let n = m.system().joints.len();
        let per_step: Vec<Vec<f64>> = (self.run.states.iter())
            .map(|s| plan.bands(s).map_or(vec![f64::NAN; n], |b| b.worst))
            .collect();
        let out = Rc::new(per_step);
        *self.bands.borrow_mut() = Some((t, out.clone()));
        Some(out)
    }

    /// The range of `quantity` over the whole run, computed on first use.
    pub fn run_range(&self, quantity: Quantity) -> (f64, f64) {
        if let Some(&(_, r)) = self.run_ranges.borrow().iter().find(|(q, _)| *q == quantity) {
            return r;
        }
        let bodies = self.mechanism.system().bodies();
        let r = match (quantity, &self.forces) {
            (Quantity::Force, Ok(plan)) => nbar_solver::contour::force_run_range(
                &bodies,
                self.mechanism.system(),
                plan,
                self.run.states.iter().zip(self.run.times.iter().copied()),
            ),
            _ => run_range(&bodies, &self.run.states, quantity),
        };
        self.run_ranges.borrow_mut().push((quantity, r));
        r
    }

    /// Step k's configurations: solved now unless `playing` (a frame during playback solves
    /// nothing; what was solved before, or ahead by [`run::Listings::prepare_all`], is shown).
    pub fn listing(&self, k: usize, playing: bool) -> Option<Rc<run::Listing>> {
        if playing {
            self.listings.cached(k)
        } else {
            self.listings.at(&self.mechanism, &self.run, k)
        }
    }
}

/// Where playback stands.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Playback {
    /// The position in the run (a step, fractional while playing).
    pub cursor: f64,
    /// Playing.
    pub playing: bool,
    /// Playing backwards.
    pub backwards: bool,
    /// The run starts at this time, in this assembly (set by switching configurations).
    pub anchor: (f64, Option<State>),
}

/// A drag in progress on the canvas.
#[derive(Debug, Clone, PartialEq)]
pub enum Drag {
    /// Moving a joint.
    Joint(String),
    /// Drawing a link from a joint or from a new joint at a point.
    Link(LinkEnd),
    /// Panning.
    Pan,
    /// Moving target k of the synthesis window.
    Target(usize),
}

/// The canvas's gesture state: what the pointer is doing and what the last frame laid out.
#[derive(Debug, Clone, PartialEq)]
pub struct Gesture {
    /// The drag in progress.
    pub drag: Option<Drag>,
    /// Joints picked so far with the plate tool.
    pub plate_pick: Vec<String>,
    /// The canvas rectangle of the last frame (screen points).
    pub canvas_rect: egui::Rect,
    /// Fit the view to the run at the next frame.
    pub fit_pending: bool,
}

impl Default for Gesture {
    fn default() -> Self {
        Gesture {
            drag: None,
            plate_pick: Vec::new(),
            canvas_rect: egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(800.0, 600.0)),
            fit_pending: true,
        }
    }
}

/// What a scene shows, to tell when the cached one is stale: the run it was built from, the step,
/// the settings it shows, and whether playback was on (ghosts are only shown as listed ahead then).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SceneKey {
    pub(crate) generation: u64,
    pub(crate) step: usize,
    pub(crate) playing: bool,
    pub(crate) settings: ScenePart,
}

/// The window's GPU, when eframe runs on wgpu: the device and queue for PNG exports, and the export
/// whose frame is on its way back.
#[derive(Default)]
pub(crate) struct WindowGpu {
    /// The canvas is drawn by the GPU renderer.
    pub(crate) renderer: bool,
    /// The app's device and queue (from egui_wgpu).
    pub(crate) device: Option<crate::render::gpu::Gpu>,
    /// A PNG export waiting for its frame to come back from the GPU (in a browser).
    pub(crate) pending_png: Option<crate::render::readback::Readback>,
    /// An animation export under way, a frame at a time.
    pub(crate) animation: Option<crate::render::animation::AnimationJob>,
}

/// The clearances over a build's run.
pub struct Interference {
    /// The build's generation.
    pub generation: u64,
    /// The shapes.
    pub build: nbar_solver::interference::Build,
    /// Every pair's clearance over the run.
    pub found: Vec<nbar_solver::interference::Clearance>,
}

/// The sketcher: its state in named parts (read them freely; change them with commands).
pub struct NbarApp {
    /// The settings (persisted).
    pub settings: Settings,
    /// The sketch, its file and its undo history.
    pub doc: Document,
    /// The mechanism and run of the last sketch that built, if any.
    pub solved: Option<Solved>,
    /// Why the current sketch does not make a mechanism (the canvas says so); the last good
    /// mechanism stays in `solved`.
    pub error: Option<nbar_solver::Error>,
    /// Where playback stands.
    pub playback: Playback,
    /// The current tool.
    pub tool: Tool,
    /// The selection.
    pub selection: Option<Item>,
    /// The canvas gesture.
    pub gesture: Gesture,
    /// A message for the status line.
    pub status: String,
    /// Plot series and axis.
    pub plots: Plots,
    /// The graphics backend in use ("Vulkan", "WebGPU", "WebGL2", …), for the status bar and the page.
    pub backend: String,
    /// Frames drawn so far.
    pub frames: u64,
    /// Commands pushed during this frame, applied at its end.
    pub(crate) commands: Vec<Command>,
    /// The commands of the last frame that applied any, in order: what the user's last action did.
    pub applied: Vec<Command>,
    /// The window's GPU (device, queue and the PNG export in flight), when there is one.
    pub(crate) gpu: WindowGpu,
    /// The platform's services: file dialogs, downloads, storage, the address bar.
    pub(crate) platform: Box<dyn super::platform::Platform>,
    /// The scene of the current frame and what it shows.
    pub(crate) scene: Option<(SceneKey, Arc<Scene>)>,
    /// Counts the builds of the mechanism and run (a scene built from an older one is stale).
    pub(crate) generation: u64,
    /// The sketch the mechanism was last built from.
    pub(crate) built_from: Option<Sketch>,
    /// Solves made so far: the runs' states and the configurations listed (see [`NbarApp::solves`]).
    pub(crate) solves: Rc<std::cell::Cell<u64>>,
    /// Solve plans made so far (see [`NbarApp::plans`]).
    pub(crate) plans: u64,
    /// What the last autosave wrote, to see whether a save is due.
    pub(crate) autosaved: Option<(Settings, Sketch, Option<String>)>,
    /// A share link for the frame to put on the clipboard.
    pub(crate) clipboard: Option<String>,
    /// The synthesis window: its form, the search under way, the designs found.
    pub synthesis: super::synthesis::Synthesis,
    /// The clearances over the current run, found once per build (View → Interference).
    pub(crate) interference: std::cell::RefCell<Option<Rc<Interference>>>,
    /// The live view being served (desktop), if on.
    #[cfg(not(target_arch = "wasm32"))]
    pub(crate) live: Option<crate::live::Feed>,
}

impl NbarApp {
    /// How many solves the app has made: one per state of every run computed, and those of the
    /// configurations listed (2ⁿ position solves and one per configuration). Frames that only show
    /// a computed run — playback above all — add none.
    pub fn solves(&self) -> u64 {
        self.solves.get()
    }

    /// How many solve plans the app has made: one per new mechanism; an edit that only moves
    /// numbers (a drag, a typed length) refits the last plan and adds none.
    pub fn plans(&self) -> u64 {
        self.plans
    }

    /// The mechanism and run of the sketch as it is now; `None` while it does not solve (the last
    /// good one is kept in `solved` for the next edit, but no panel shows it as the sketch's).
    pub fn current(&self) -> Option<&Solved> {
        self.solved.as_ref().filter(|_| self.error.is_none())
    }

    /// Whether the mechanism on show is built from the current sketch.
    pub fn is_current(&self) -> bool {
        self.error.is_none() && self.solved.is_some()
    }

    /// The step on show.
    pub fn step(&self) -> usize {
        let k = self.playback.cursor.max(0.0).round() as usize;
        self.solved.as_ref().map_or(k, |s| k.min(s.run.last()))
    }

    /// The state on show (in the ground frame), if the sketch solves.
    pub fn state(&self) -> Option<&State> {
        let s = self.solved.as_ref()?;
        if self.error.is_some() {
            return None;
        }
        s.run.states.get(self.step())
    }

    /// A state as seen from the chosen ground link (the state itself, not a copy, for the real
    /// ground).
    pub fn seen<'a>(&self, state: &'a State) -> Cow<'a, State> {
        match (&self.solved, &self.settings.ground) {
            (Some(s), Some(g)) => match s.mechanism.system().body(g) {
                Some(body) => Cow::Owned(Inversion::of(s.mechanism.system(), &body, state).invert(state)),
                None => Cow::Borrowed(state),
            },
            _ => Cow::Borrowed(state),
        }
    }

    /// The displayed position of every sketch joint, in sketch order: solved (and inverted) when the
    /// sketch solves, as sketched otherwise.
    pub fn joint_positions(&self) -> Vec<(String, DVec2)> {
        if let (Some(solved), Some(state)) = (&self.solved, self.state()) {
            let seen = self.seen(state);
            return solved
                .mechanism
                .system()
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
        self.settings
            .traces
            .iter()
            .filter_map(|t| match t {
                TraceSpec::Joint(id) => m
                    .system()
                    .joints
                    .iter()
                    .position(|j| &j.name == id)
                    .map(TracePoint::Joint),
                TraceSpec::OnLink(link, local) => m
                    .system()
                    .body(link)
                    .map(|b| TracePoint::OnBody(b, DVec2::from(*local))),
            })
            .collect()
    }

    /// The tolerance band's radius along each trace (empty for a point of a link, which has no
    /// band of its own), when the bands are on and the real ground is shown.
    fn trace_bands(&self, solved: &Solved, points: &[TracePoint]) -> Vec<Vec<f64>> {
        let Some(t) = self
            .settings
            .tolerance_bands
            .filter(|_| self.settings.ground.is_none())
        else {
            return Vec::new();
        };
        let Some(bands) = solved.bands(t) else {
            return Vec::new();
        };
        (points.iter())
            .map(|p| match p {
                TracePoint::Joint(j) => bands.iter().map(|b| b[*j]).collect(),
                TracePoint::OnBody(..) => Vec::new(),
            })
            .collect()
    }

    /// What the scene on show depends on.
    pub(crate) fn scene_key(&self) -> SceneKey {
        SceneKey {
            generation: self.generation,
            step: self.step(),
            playing: self.playback.playing,
            settings: self.settings.scene_part(),
        }
    }

    /// The scene on show: the mechanism at the cursor (with ghosts, traces, contours, arrows as set),
    /// or the bare sketch when it does not solve.
    pub fn build_scene(&self) -> Scene {
        self.scene_at(self.step())
    }

    /// The scene of step `k` of the run (clamped to the run) with everything the canvas shows: what
    /// the canvas draws at that step, and the frames of an animation export.
    pub fn scene_at(&self, k: usize) -> Scene {
        let theme = self.settings.theme();
        let state = self
            .solved
            .as_ref()
            .filter(|_| self.error.is_none())
            .and_then(|s| s.run.states.get(k.min(s.run.last())));
        let (Some(solved), Some(state)) = (&self.solved, state) else {
            // Sized by the sketch as drawn, not by the last mechanism that solved.
            return sketch_scene(&self.doc.sketch, theme, 0.0);
        };
        let m = &solved.mechanism;
        let seen = self.seen(state);
        let ghosts: Vec<State> = if self.settings.ghosts {
            solved
                .listing(k.min(solved.run.last()), self.playback.playing)
                .map(|l| l.others(state).map(|s| self.seen(s).into_owned()).collect())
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
                    .map(|s| p.position(m, &self.seen(s)))
                    .collect()
            })
            .collect();
        let (centres, centrodes) = self.centre_layer(solved, &seen);
        let contour = self.contour_options(solved);
        let force_contour = contour.is_some_and(|c| c.quantity == nbar_solver::contour::Quantity::Force);
        let options = SceneOptions {
            contour,
            traces,
            arrows: self.settings.arrows,
            acceleration_arrows: self.settings.acceleration_arrows,
            theme,
            ground: self.settings.ground.clone(),
            labels: self.settings.labels,
            centres,
            centrodes,
            // The forces of the step on show, solved once for the arrows and a force contour.
            forces: (self.settings.forces || force_contour)
                .then(|| solved.forces.as_ref().ok().cloned())
                .flatten()
                .filter(|_| self.settings.ground.is_none())
                .and_then(|plan| {
                    let time = solved.run.times.get(self.step()).copied().unwrap_or(0.0);
                    crate::render::scene::SolvedForces::solve(plan, solved.mechanism.system(), state, time)
                }),
            force_arrows: self.settings.forces,
            trace_bands: self.trace_bands(solved, &points),
        };
        let ghosts = if self.settings.all_ghosts {
            ghosts
        } else {
            crate::render::scene::nearest_ghosts(&seen, ghosts, crate::render::scene::DEFAULT_GHOSTS)
        };
        build_scene(m, &seen, &ghosts, &options)
    }

    /// The instant-centre layer of the scene at `seen`: the chosen pairs, and their centrodes over
    /// the run (seen from the chosen ground) when asked for.
    fn centre_layer(
        &self,
        solved: &Solved,
        seen: &State,
    ) -> (crate::render::centres::CentreLayer, [Vec<Vec<glam::DVec2>>; 2]) {
        let setting = &self.settings.centres;
        if !setting.show {
            return (None, Default::default());
        }
        let (m, run, centres) = (&solved.mechanism, &solved.run.states, &solved.centres);
        let pairs = setting.chosen(centres);
        let centrodes = if !setting.centrodes {
            Default::default()
        } else if self.settings.ground.is_none() {
            crate::render::centres::centrode_paths(m, centres, &pairs, run, seen)
        } else {
            let run: Vec<State> = run.iter().map(|s| self.seen(s).into_owned()).collect();
            crate::render::centres::centrode_paths(m, centres, &pairs, &run, seen)
        };
        (Some((centres.clone(), pairs)), centrodes)
    }

    /// The contour options the scene is drawn with: an automatic range over the whole run unless
    /// the frame's own is asked for.
    fn contour_options(&self, solved: &Solved) -> Option<ContourOptions> {
        let c = &self.settings.contour;
        if !c.on {
            return None;
        }
        let mut options = c.options;
        if options.range == Range::Auto && !c.per_frame {
            let (min, max) = solved.run_range(options.quantity);
            options.range = Range::Fixed { min, max };
        }
        Some(options)
    }

    /// The world box of the whole run (every step) as seen now, for fitting the view.
    pub fn run_bounds(&self) -> (DVec2, DVec2) {
        let scene = self.build_scene();
        match (&self.solved, self.is_current()) {
            (Some(solved), true) => {
                let n = solved.run.states.len();
                let states = solved.run.states.iter().step_by((n / 90).max(1));
                let seen = states.map(|s| self.seen(s));
                motion_bounds(&solved.mechanism, &scene, seen, self.settings.ground.clone())
            }
            _ => scene.bounds(),
        }
    }

    /// The canvas rectangle of the last frame (screen points).
    pub fn canvas_rect(&self) -> egui::Rect {
        self.gesture.canvas_rect
    }

    /// The screen point of world point `p` on the canvas.
    pub fn screen_of(&self, p: DVec2) -> egui::Pos2 {
        self.settings.view.to_screen(self.gesture.canvas_rect, p)
    }

    /// The session to autosave: the current sketch with the settings.
    pub fn session_to_save(&self) -> Session {
        Session {
            sketch: self.doc.sketch.clone(),
            path: self.doc.path.clone(),
            settings: self.settings.clone(),
        }
    }

    /// Whether the sketch or a setting changed since the last autosave. Compared in place, so it
    /// can run every frame without copying or serialising anything.
    pub fn autosave_due(&self) -> bool {
        self.autosaved.as_ref().is_none_or(|(settings, sketch, path)| {
            *settings != self.settings || *sketch != self.doc.sketch || *path != self.doc.path
        })
    }

    /// The app's state for the page and its tests, as JSON.
    pub fn status_json(&self) -> String {
        serde_json::json!({
            "solved": self.is_current(),
            "error": self.error.as_ref().map(ToString::to_string),
            "status": self.status,
            "backend": self.backend,
            "joints": self.doc.sketch.joints.len(),
            "links": self.doc.sketch.links.len(),
            "ground": self.doc.sketch.joints.iter().filter(|j| j.ground).count(),
            "drivers": self.solved.as_ref().filter(|_| self.is_current()).map_or(0, |s| s.mechanism.system().drivers.len()),
            "step": self.step(),
            "configuration": self.state().map(|s| s.configuration.to_string()),
            "tool": self.tool.name(),
            "frames": self.frames,
            "animation_frames": self.animation_steps().map_or(0, |(steps, _)| steps.len()),
            "synthesis": {
                "open": self.synthesis.open,
                "running": self.synthesis.is_running(),
                "done": self.synthesis.progress.map_or(0, |p| p.done),
                "total": self.synthesis.progress.map_or(0, |p| p.total),
                "found": self.synthesis.found.len(),
                "best": self.synthesis.found.first().map(|f| f.objective),
                "message": self.synthesis.message,
            },
        })
        .to_string()
    }
}
