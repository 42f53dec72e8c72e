//! The panels around the canvas: the menu, the tools, the inspector, playback, contours,
//! configurations, inversions, traces, the loop table and the plots; and the file commands.

use std::sync::Arc;

use eframe::egui;
use glam::DVec2;
use nbar_solver::contour::{ColourMap, Quantity, Range};
use nbar_solver::{DriverKind, DriverSpec, Mechanism, MechanismFile, Sketch};

use super::document::{self, Item};
use super::{NbarApp, Tool};
use crate::render::{SceneOptions, Theme, build_scene};

/// The examples shipped with the app, by name.
pub const EXAMPLES: [(&str, &str); 11] = [
    (
        "Four-bar crank-rocker",
        include_str!("../../../../assets/examples/fourbar-crank-rocker.json"),
    ),
    (
        "Four-bar (loop form)",
        include_str!("../../../../assets/examples/fourbar-loops.json"),
    ),
    (
        "Triple rocker",
        include_str!("../../../../assets/examples/triple-rocker.json"),
    ),
    (
        "Slider-crank",
        include_str!("../../../../assets/examples/slider-crank.json"),
    ),
    (
        "Quick return",
        include_str!("../../../../assets/examples/quick-return.json"),
    ),
    (
        "Crank and cylinder",
        include_str!("../../../../assets/examples/crank-cylinder.json"),
    ),
    (
        "Elliptical trammel",
        include_str!("../../../../assets/examples/elliptical-trammel.json"),
    ),
    (
        "Watt II six-bar",
        include_str!("../../../../assets/examples/watt2-sixbar.json"),
    ),
    (
        "Stephenson III six-bar",
        include_str!("../../../../assets/examples/stephenson3-sixbar.json"),
    ),
    (
        "Jansen linkage",
        include_str!("../../../../assets/examples/jansen.json"),
    ),
    (
        "Triad ten-bar",
        include_str!("../../../../assets/examples/triad-tenbar.json"),
    ),
];

/// The text of the example named `name` in [`EXAMPLES`].
pub fn example(name: &str) -> Option<&'static str> {
    EXAMPLES.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// A mechanism file's text as a sketch (a loop-form file is converted).
pub fn sketch_of(text: &str) -> Result<Sketch, String> {
    let file = MechanismFile::from_json(text).map_err(|e| e.to_string())?;
    match file {
        MechanismFile::Sketch(s) => Ok(s),
        MechanismFile::Loops(l) => Mechanism::from_loop_file(&l)
            .and_then(|m| m.to_sketch())
            .map_err(|e| e.to_string()),
    }
}

/// What a plot series shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Value {
    /// A vector's θ (degrees).
    Theta(usize),
    /// A vector's ω.
    Omega(usize),
    /// A vector's α.
    Alpha(usize),
    /// A vector's r.
    R(usize),
    /// A vector's ṙ.
    V(usize),
    /// A vector's r̈.
    A(usize),
    /// A joint's x.
    X(usize),
    /// A joint's y.
    Y(usize),
}

impl Value {
    /// Whether the value names a vector or joint of `m`.
    pub fn fits(self, m: &Mechanism) -> bool {
        match self {
            Value::Theta(k) | Value::Omega(k) | Value::Alpha(k) | Value::R(k) | Value::V(k) | Value::A(k) => {
                k < m.system.vectors.len()
            }
            Value::X(k) | Value::Y(k) => k < m.system.joints.len(),
        }
    }

    fn of(self, s: &nbar_solver::State) -> f64 {
        let vec = |k: usize| s.vectors.get(k).copied().unwrap_or_default();
        let joint = |k: usize| s.joints.get(k).copied().unwrap_or_default();
        match self {
            Value::Theta(k) => vec(k).theta.to_degrees(),
            Value::Omega(k) => vec(k).omega,
            Value::Alpha(k) => vec(k).alpha,
            Value::R(k) => vec(k).r,
            Value::V(k) => vec(k).v,
            Value::A(k) => vec(k).a,
            Value::X(k) => joint(k).p.x,
            Value::Y(k) => joint(k).p.y,
        }
    }

    /// "θ(r3) (°)".
    pub fn label(self, m: &Mechanism) -> String {
        let v = |k: usize| m.system.vectors.get(k).map_or("?".into(), |v| v.name.clone());
        let j = |k: usize| m.system.joints.get(k).map_or("?".into(), |v| v.name.clone());
        match self {
            Value::Theta(k) => format!("θ({}) (°)", v(k)),
            Value::Omega(k) => format!("ω({}) (rad/s)", v(k)),
            Value::Alpha(k) => format!("α({}) (rad/s²)", v(k)),
            Value::R(k) => format!("r({})", v(k)),
            Value::V(k) => format!("v({})", v(k)),
            Value::A(k) => format!("a({})", v(k)),
            Value::X(k) => format!("x({})", j(k)),
            Value::Y(k) => format!("y({})", j(k)),
        }
    }
}

/// The plot's horizontal axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axis {
    /// Time (s).
    #[default]
    Time,
    /// The first driver's value (degrees for an angle).
    Driver,
    /// The step number.
    Step,
}

/// The plotted series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plots {
    /// The series.
    pub series: Vec<Value>,
    /// The horizontal axis.
    pub axis: Axis,
    /// The bottom panel shows the plot (else the loop table).
    pub show_plot: bool,
    /// The sketch name the series were chosen for.
    pub for_sketch: Option<String>,
}

/// The series a new mechanism starts with: the angles of its first two unknown-angle vectors (for a
/// four-bar θ of the coupler and the rocker, as in the paper's Fig. 6).
pub fn default_series(m: &Mechanism) -> Vec<Value> {
    use nbar_solver::{Angle, VarKind};
    m.system
        .vectors
        .iter()
        .enumerate()
        .filter(|(_, v)| match v.theta {
            Angle::Var { var, offset } => {
                offset == 0.0
                    && m.system
                        .angles
                        .get(var)
                        .is_some_and(|a| a.kind == VarKind::Unknown)
            }
            Angle::Fixed(_) => false,
        })
        .take(2)
        .map(|(k, _)| Value::Theta(k))
        .collect()
}

impl Plots {
    /// The x values of the run.
    pub fn xs(&self, m: &Mechanism, run: &super::Run) -> Vec<f64> {
        let angle = m.first_driver_is_angle();
        (0..run.states.len())
            .map(|k| match self.axis {
                Axis::Time => run.times[k],
                Axis::Step => k as f64,
                Axis::Driver if angle => run.input(k).to_degrees(),
                Axis::Driver => run.input(k),
            })
            .collect()
    }

    /// The plotted data as CSV: a header of the axis and series labels, one row per step, numbers
    /// that read back to the same doubles.
    pub fn csv(&self, m: &Mechanism, run: &super::Run) -> String {
        let axis = match self.axis {
            Axis::Time => "t (s)",
            Axis::Step => "step",
            Axis::Driver => "driver",
        };
        let mut out = crate::record::csv_field(axis);
        for s in &self.series {
            out.push(',');
            out.push_str(&crate::record::csv_field(&s.label(m)));
        }
        out.push('\n');
        for (k, x) in self.xs(m, run).into_iter().enumerate() {
            crate::record::push_number(&mut out, x);
            for s in &self.series {
                out.push(',');
                crate::record::push_number(&mut out, s.of(&run.states[k]));
            }
            out.push('\n');
        }
        out
    }
}

/// The menu bar: files, examples, exports, edit, view.
pub fn menu_bar(app: &mut NbarApp, ui: &mut egui::Ui) {
    egui::Panel::top("menu").show(ui, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New").on_hover_text("Ctrl+N").clicked() {
                    app.open_sketch(document::Document::empty().sketch, None, "new sketch");
                }
                if ui.button("Open…").on_hover_text("Ctrl+O").clicked() {
                    app.open_dialog();
                }
                if ui.button("Save").on_hover_text("Ctrl+S").clicked() {
                    app.save(false);
                }
                if ui.button("Save as…").clicked() {
                    app.save(true);
                }
                ui.menu_button("Examples", |ui| {
                    for (name, text) in EXAMPLES {
                        if ui.button(name).clicked() {
                            app.open_example(name, text);
                        }
                    }
                });
                ui.separator();
                if ui.button("Export PNG…").clicked() {
                    app.export("png");
                }
                if ui.button("Export run as CSV…").clicked() {
                    app.export("csv");
                }
                if ui.button("Export run as MCAP…").clicked() {
                    app.export("mcap");
                }
                ui.separator();
                if ui
                    .button("Copy share link")
                    .on_hover_text("A link that carries this sketch whole (in its #fragment)")
                    .clicked()
                {
                    app.copy_share_link(ui.ctx());
                }
            });
            ui.menu_button("Edit", |ui| {
                let undo = app.doc.undo_label().map(|l| format!("Undo {l}"));
                if ui
                    .add_enabled(undo.is_some(), egui::Button::new(undo.unwrap_or("Undo".into())))
                    .on_hover_text("Ctrl+Z")
                    .clicked()
                {
                    app.undo();
                }
                let redo = app.doc.redo_label().map(|l| format!("Redo {l}"));
                if ui
                    .add_enabled(redo.is_some(), egui::Button::new(redo.unwrap_or("Redo".into())))
                    .on_hover_text("Ctrl+Shift+Z")
                    .clicked()
                {
                    app.redo();
                }
                if ui
                    .add_enabled(app.selection.is_some(), egui::Button::new("Delete selection"))
                    .on_hover_text("Delete")
                    .clicked()
                    && let Some(item) = app.selection.take()
                {
                    app.apply("delete", None, |s| document::delete(s, &item));
                }
            });
            ui.menu_button("View", |ui| {
                if ui.button("Fit to view").on_hover_text("F").clicked() {
                    app.fit_pending = true;
                }
                if ui.checkbox(&mut app.session.dark, "Dark theme").changed() {
                    ui.ctx().set_theme(if app.session.dark {
                        egui::Theme::Dark
                    } else {
                        egui::Theme::Light
                    });
                    app.scene = None;
                }
                ui.checkbox(&mut app.session.grid_snap, "Grid and snapping");
                if ui
                    .checkbox(&mut app.session.all_inversions, "All inversions side by side")
                    .changed()
                {
                    app.scene = None;
                }
            });
            ui.separator();
            let name = app
                .doc
                .path
                .clone()
                .or(app.doc.sketch.name.clone())
                .unwrap_or_else(|| "untitled".into());
            ui.label(format!("{name}{}", if app.doc.dirty { " •" } else { "" }));
            if !app.backend.is_empty() {
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    ui.weak(format!("renderer: {}", app.backend));
                });
            }
        });
    });
}

/// The side panel: tools, inspector, playback, contours, configurations, inversion, traces.
pub fn side_panel(app: &mut NbarApp, ui: &mut egui::Ui) {
    egui::Panel::left("side").default_size(290.0).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading("Tools");
            ui.horizontal_wrapped(|ui| {
                for t in Tool::ALL {
                    let key = format!("{:?}", t.key());
                    if ui
                        .selectable_label(app.tool == t, t.name())
                        .on_hover_text(format!("{} ({key})", t.help()))
                        .clicked()
                    {
                        app.tool = t;
                        app.plate_pick.clear();
                    }
                }
            });
            ui.separator();
            inspector(app, ui);
            ui.separator();
            playback(app, ui);
            ui.separator();
            contours(app, ui);
            ui.separator();
            configurations(app, ui);
            ui.separator();
            inversion(app, ui);
            ui.separator();
            traces(app, ui);
        });
    });
}

fn number(ui: &mut egui::Ui, label: &str, value: f64) -> Option<f64> {
    let mut v = value;
    let r = ui
        .horizontal(|ui| {
            let l = ui.label(label);
            ui.add(egui::DragValue::new(&mut v).speed(0.01).max_decimals(9))
                .labelled_by(l.id)
        })
        .inner;
    (r.changed() && v.is_finite() && v != value).then_some(v)
}

fn inspector(app: &mut NbarApp, ui: &mut egui::Ui) {
    ui.heading("Inspector");
    let Some(item) = app.selection.clone() else {
        ui.label("Select a joint or link to edit its values.");
        return;
    };
    match item {
        Item::Joint(id) => {
            let Some(j) = app.doc.sketch.joints.iter().find(|j| j.id == id).cloned() else {
                app.selection = None;
                return;
            };
            ui.label(format!("Joint {id}"));
            if let Some(x) = number(ui, "x", j.x) {
                app.apply(&format!("move {id}"), Some(&format!("x {id}")), |s| {
                    document::move_joint(s, &id, DVec2::new(x, j.y))
                });
            }
            if let Some(y) = number(ui, "y", j.y) {
                app.apply(&format!("move {id}"), Some(&format!("y {id}")), |s| {
                    document::move_joint(s, &id, DVec2::new(j.x, y))
                });
            }
            let mut ground = j.ground;
            if ui.checkbox(&mut ground, "Ground pivot").changed() {
                app.apply("ground joint", None, |s| document::set_ground(s, &id, ground));
            }
            if let Some(sl) = app.doc.sketch.sliders.iter().find(|s| s.joint == id).cloned() {
                ui.separator();
                slider_inspector(app, ui, &sl.id);
            }
        }
        Item::Link(id) => link_inspector(app, ui, &id),
        Item::Slider(id) => slider_inspector(app, ui, &id),
    }
}

fn link_inspector(app: &mut NbarApp, ui: &mut egui::Ui, id: &str) {
    let Some(link) = app.doc.sketch.links.iter().find(|l| l.id == id).cloned() else {
        app.selection = None;
        return;
    };
    ui.label(format!("Link {id}: {}", link.joints.join("–")));
    let pos = |j: &str| {
        app.doc
            .sketch
            .joints
            .iter()
            .find(|x| x.id == j)
            .map(|x| DVec2::new(x.x, x.y))
            .unwrap_or_default()
    };
    if link.joints.len() == 2 {
        let len = (pos(&link.joints[1]) - pos(&link.joints[0])).length();
        if let Some(r) = number(ui, "length", len) {
            app.apply(&format!("length of {id}"), Some(&format!("length {id}")), |s| {
                document::set_link_length(s, id, r)
            });
        }
        if let Ok(deg) = document::link_angle(&app.doc.sketch, id)
            && let Some(x) = number(ui, "angle (°)", deg)
        {
            app.apply(&format!("angle of {id}"), Some(&format!("angle {id}")), |s| {
                document::set_link_angle(s, id, x)
            });
        }
        let mut ext = link.extensible;
        if ui
            .checkbox(&mut ext, "Length unknown (extensible)")
            .on_hover_text("An actuator or telescoping link: its length is solved (or driven)")
            .changed()
        {
            app.apply("extensible", None, |s| document::set_extensible(s, id, ext));
        }
    }
    let drivers = document::effective_drivers(&app.doc.sketch);
    let driver = drivers.iter().find(|d| d.link.as_deref() == Some(id)).cloned();
    let mut driven = driver.is_some();
    if ui
        .checkbox(&mut driven, "Driven (angle)")
        .on_hover_text("θ(t) = θ₀ + ωt + ½αt² about the link's ground pivot (else its first joint)")
        .changed()
    {
        let about = link
            .joints
            .iter()
            .find(|j| app.doc.sketch.joints.iter().any(|x| x.id == **j && x.ground))
            .or(link.joints.first())
            .cloned()
            .unwrap_or_default();
        let spec = driven.then(|| DriverSpec::angle(id, &about, 1.0));
        app.apply("driver", None, |s| {
            document::set_driver(s, document::Driven::Link(id), spec)
        });
    }
    if let Some(d) = driver {
        driver_fields(app, ui, id, d, true);
    }
}

fn driver_fields(app: &mut NbarApp, ui: &mut egui::Ui, id: &str, d: DriverSpec, link: bool) {
    let (rate, accel) = match d.kind {
        DriverKind::Angle => (d.omega.unwrap_or(1.0), d.alpha.unwrap_or(0.0)),
        DriverKind::Length => (d.v.unwrap_or(0.0), d.a.unwrap_or(0.0)),
    };
    let set = |app: &mut NbarApp, d: DriverSpec| {
        let merge = format!("driver {id}");
        app.apply("driver value", Some(&merge), |s| {
            let driven = if link {
                document::Driven::Link(id)
            } else {
                document::Driven::Slider(id)
            };
            document::set_driver(s, driven, Some(d))
        });
    };
    let (rl, al) = if d.kind == DriverKind::Angle {
        ("ω (rad/s)", "α (rad/s²)")
    } else {
        ("v", "a")
    };
    if let Some(x) = number(ui, rl, rate) {
        let mut n = d.clone();
        match n.kind {
            DriverKind::Angle => n.omega = Some(x),
            DriverKind::Length => n.v = Some(x),
        }
        set(app, n);
    }
    if let Some(x) = number(ui, al, accel) {
        let mut n = d.clone();
        match n.kind {
            DriverKind::Angle => n.alpha = Some(x),
            DriverKind::Length => n.a = Some(x),
        }
        set(app, n);
    }
    if d.kind == DriverKind::Angle {
        let shown = d.theta0_deg.unwrap_or(f64::NAN);
        let mut as_sketched = d.theta0_deg.is_none();
        ui.horizontal(|ui| {
            if ui.checkbox(&mut as_sketched, "θ₀ as sketched").changed() {
                let mut n = d.clone();
                n.theta0_deg = if as_sketched {
                    None
                } else {
                    Some(current_angle(app, &d))
                };
                set(app, n);
            }
        });
        if !as_sketched && let Some(x) = number(ui, "θ₀ (°)", shown) {
            let mut n = d.clone();
            n.theta0_deg = Some(x);
            set(app, n);
        }
    }
}

/// The sketched angle of a driver's link, degrees.
fn current_angle(app: &NbarApp, d: &DriverSpec) -> f64 {
    let s = &app.doc.sketch;
    let pos = |j: &str| s.joints.iter().find(|x| x.id == j).map(|x| DVec2::new(x.x, x.y));
    let link = s.links.iter().find(|l| Some(&l.id) == d.link.as_ref());
    let about = d.about.clone().or(link.and_then(|l| l.joints.first().cloned()));
    let toward = d
        .toward
        .clone()
        .or(link.and_then(|l| l.joints.iter().find(|j| Some(*j) != about.as_ref()).cloned()));
    match (about.and_then(|a| pos(&a)), toward.and_then(|t| pos(&t))) {
        (Some(a), Some(b)) => (b - a).y.atan2((b - a).x).to_degrees(),
        _ => 0.0,
    }
}

fn slider_inspector(app: &mut NbarApp, ui: &mut egui::Ui, id: &str) {
    let Some(sl) = app.doc.sketch.sliders.iter().find(|s| s.id == id).cloned() else {
        return;
    };
    ui.label(format!(
        "Slider {id}: {} on {} through {}",
        sl.joint, sl.on, sl.through
    ));
    let drivers = document::effective_drivers(&app.doc.sketch);
    let driver = drivers.iter().find(|d| d.slider.as_deref() == Some(id)).cloned();
    let mut driven = driver.is_some();
    if ui.checkbox(&mut driven, "Driven (travel)").changed() {
        let spec = driven.then(|| document::slider_driver(id, 1.0));
        app.apply("driver", None, |s| {
            document::set_driver(s, document::Driven::Slider(id), spec)
        });
    }
    if let Some(d) = driver {
        driver_fields(app, ui, id, d, false);
    }
    if ui.button("Delete slider").clicked() {
        let item = Item::Slider(id.to_string());
        app.apply("delete", None, |s| document::delete(s, &item));
        app.selection = None;
    }
}

fn playback(app: &mut NbarApp, ui: &mut egui::Ui) {
    ui.heading("Play");
    let Some(solved) = &app.solved else {
        ui.label("Nothing to play until the sketch solves.");
        return;
    };
    let last = solved.run.last();
    let angle = solved.mechanism.first_driver_is_angle();
    let k = app.step().min(last);
    let (t, input) = (solved.run.times[k], solved.run.input(k));
    let run_dt = solved.run.dt;
    ui.horizontal(|ui| {
        if ui.button("|< Step").on_hover_text("Step back (,)").clicked() {
            app.step_by(-1);
        }
        let label = if app.playing { "Pause" } else { "Play" };
        if ui.button(label).on_hover_text("Space").clicked() {
            app.playing = !app.playing;
        }
        if ui.button("Step >|").on_hover_text("Step forward (.)").clicked() {
            app.step_by(1);
        }
        ui.toggle_value(&mut app.backwards, "Backwards")
            .on_hover_text("Play backwards");
    });
    let mut cursor = k;
    if ui
        .add(egui::Slider::new(&mut cursor, 0..=last).text("step"))
        .changed()
    {
        app.cursor = cursor as f64;
        app.playing = false;
        app.scene = None;
    }
    let shown = if angle {
        format!("t = {t:.4} s, driver θ = {:.3}°", input.to_degrees())
    } else {
        format!("t = {t:.4} s, driver s = {input:.5}")
    };
    ui.label(shown);
    ui.add(
        egui::Slider::new(&mut app.session.speed, 0.05..=20.0)
            .logarithmic(true)
            .text("speed ×"),
    );
    let mut changed = false;
    let mut dt = if app.session.run.dt > 0.0 {
        app.session.run.dt
    } else {
        run_dt
    };
    ui.horizontal(|ui| {
        let l = ui.label("Δt (s)");
        if ui
            .add(
                egui::DragValue::new(&mut dt)
                    .speed(0.0001)
                    .range(1e-6..=10.0)
                    .max_decimals(6),
            )
            .labelled_by(l.id)
            .changed()
        {
            app.session.run.dt = dt;
            changed = true;
        }
        let l = ui.label("steps");
        let mut steps = app.session.run.steps;
        if ui
            .add(
                egui::DragValue::new(&mut steps)
                    .range(0..=super::run::MAX_RUN_STEPS)
                    .custom_formatter(|n, _| {
                        if n == 0.0 {
                            "one turn".into()
                        } else {
                            format!("{n}")
                        }
                    }),
            )
            .labelled_by(l.id)
            .on_hover_text("0 (one turn): as many steps as one turn of the first driver takes")
            .changed()
        {
            app.session.run.steps = steps;
            changed = true;
        }
    });
    let mut sweep = app.session.run.sweep.is_some();
    if ui
        .checkbox(&mut sweep, "Sweep the driver instead of stepping time")
        .changed()
    {
        app.session.run.sweep = sweep.then_some((0.0, if angle { 360.0 } else { 1.0 }));
        changed = true;
    }
    if let Some((mut a, mut b)) = app.session.run.sweep {
        ui.horizontal(|ui| {
            let l = ui.label(if angle { "from (°)" } else { "from" });
            changed |= ui.add(egui::DragValue::new(&mut a)).labelled_by(l.id).changed();
            let l = ui.label("to");
            changed |= ui.add(egui::DragValue::new(&mut b)).labelled_by(l.id).changed();
        });
        app.session.run.sweep = Some((a, b));
    }
    ui.horizontal(|ui| {
        ui.label("At a limit:");
        changed |= ui
            .radio_value(&mut app.session.run.reverse_at_limit, false, "stop")
            .changed();
        changed |= ui
            .radio_value(&mut app.session.run.reverse_at_limit, true, "reverse")
            .changed();
    });
    ui.horizontal(|ui| {
        ui.label("At a change point:");
        changed |= ui
            .radio_value(&mut app.session.run.switch_at_change_point, false, "continue")
            .on_hover_text(
                "Follow the branch on which the velocities are continuous (a parallelogram stays one)",
            )
            .changed();
        changed |= ui
            .radio_value(&mut app.session.run.switch_at_change_point, true, "switch")
            .on_hover_text("Take the other branch (a parallelogram turns into an anti-parallelogram)")
            .changed();
    });
    if changed {
        app.run_changed();
    }
}

fn contours(app: &mut NbarApp, ui: &mut egui::Ui) {
    ui.heading("Contours");
    let before = app.session.contour;
    let arrows_before = (app.session.arrows, app.session.acceleration_arrows);
    let c = &mut app.session.contour;
    ui.checkbox(&mut c.on, "Colour links by");
    ui.add_enabled_ui(c.on, |ui| {
        ui.horizontal(|ui| {
            for (q, name) in [
                (Quantity::Omega, "ω"),
                (Quantity::Alpha, "α"),
                (Quantity::Speed, "|v|"),
                (Quantity::Acceleration, "|a|"),
            ] {
                ui.selectable_value(&mut c.options.quantity, q, name);
            }
        });
        ui.horizontal(|ui| {
            ui.radio_value(&mut c.options.gradient, false, "per link");
            ui.radio_value(&mut c.options.gradient, true, "gradient");
        });
        ui.horizontal(|ui| {
            ui.label("map");
            ui.radio_value(&mut c.options.map, ColourMap::Paper, "red–blue");
            ui.radio_value(&mut c.options.map, ColourMap::Turbo, "turbo");
        });
        let mut fixed = matches!(c.options.range, Range::Fixed { .. });
        if ui.checkbox(&mut fixed, "fixed range").changed() {
            c.options.range = if fixed {
                Range::Fixed { min: -1.0, max: 1.0 }
            } else {
                Range::Auto
            };
        }
        if let Range::Fixed { min, max } = &mut c.options.range {
            ui.horizontal(|ui| {
                let l = ui.label("min");
                ui.add(egui::DragValue::new(min).speed(0.01)).labelled_by(l.id);
                let l = ui.label("max");
                ui.add(egui::DragValue::new(max).speed(0.01)).labelled_by(l.id);
            });
            if !(*max > *min) {
                *max = *min + 1e-9_f64.max(min.abs() * 1e-9);
            }
        }
    });
    ui.checkbox(&mut app.session.arrows, "Velocity arrows");
    ui.checkbox(&mut app.session.acceleration_arrows, "Acceleration arrows");
    if before != app.session.contour {
        if before.on != app.session.contour.on {
            app.fit_pending = true;
        }
        app.scene = None;
    }
    if arrows_before != (app.session.arrows, app.session.acceleration_arrows) {
        app.scene = None;
    }
}

fn configurations(app: &mut NbarApp, ui: &mut egui::Ui) {
    ui.heading("Configurations");
    if ui
        .checkbox(&mut app.session.ghosts, "Show the others ghosted")
        .changed()
    {
        app.scene = None;
    }
    let Some(solved) = &app.solved else { return };
    let Some(state) = app.state() else { return };
    let k = app.step().min(solved.run.last());
    let Some(listing) = solved.listing(k, app.playing) else {
        ui.label(if app.session.ghosts {
            "Too many configurations to solve ahead: pause to list them and see the ghosts."
        } else {
            "Pause to list the configurations here."
        });
        return;
    };
    match &listing.list {
        Ok(list) => {
            let current = state.configuration.clone();
            let mut pick = None;
            for (n, c) in list.iter().enumerate() {
                let label = format!("#{} {}", n + 1, describe(c));
                if ui.selectable_label(*c == current, label).clicked() && *c != current {
                    pick = Some(c.clone());
                }
            }
            if list.len() <= 1 {
                ui.label("One configuration assembles here.");
            }
            if let Some(c) = pick {
                app.switch_configuration(c);
            }
        }
        Err(e) => {
            ui.label(e.to_string());
        }
    }
}

/// "+ − +": the root taken at each two-root step.
fn describe(c: &nbar_solver::Configuration) -> String {
    format!("roots {c}")
}

fn inversion(app: &mut NbarApp, ui: &mut egui::Ui) {
    ui.heading("Inversion");
    let Some(solved) = &app.solved else { return };
    let bodies: Vec<String> = solved
        .mechanism
        .system
        .inversions()
        .into_iter()
        .map(|b| b.name)
        .collect();
    let mut ground = app.session.ground.clone();
    ui.label("Seen with this link fixed (the view recentres on it):");
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(&mut ground, None, "real ground");
        for b in &bodies {
            ui.selectable_value(&mut ground, Some(b.clone()), format!("{b} as ground"));
        }
    });
    if ground != app.session.ground {
        app.set_ground(ground);
    }
}

fn traces(app: &mut NbarApp, ui: &mut egui::Ui) {
    ui.heading("Traces");
    let joints: Vec<String> = app.doc.sketch.joints.iter().map(|j| j.id.clone()).collect();
    ui.horizontal_wrapped(|ui| {
        for j in joints {
            let spec = super::TraceSpec::Joint(j.clone());
            let mut on = app.session.traces.contains(&spec);
            if ui.checkbox(&mut on, &j).changed() {
                if on {
                    app.session.traces.push(spec);
                } else {
                    app.session.traces.retain(|t| *t != spec);
                }
                app.scene = None;
            }
        }
    });
    let points: Vec<super::TraceSpec> = app
        .session
        .traces
        .iter()
        .filter(|t| matches!(t, super::TraceSpec::OnLink(..)))
        .cloned()
        .collect();
    for p in points {
        if let super::TraceSpec::OnLink(l, [x, y]) = &p {
            ui.horizontal(|ui| {
                ui.label(format!("point ({x:.3}, {y:.3}) of {l}"));
                if ui.small_button("✕").clicked() {
                    app.session.traces.retain(|t| *t != p);
                    app.scene = None;
                }
            });
        }
    }
    ui.label("Trace tool (T): click a link to trace a point of it.");
}

/// The bottom panel: the loop table or the plots.
pub fn bottom_panel(app: &mut NbarApp, ui: &mut egui::Ui) {
    egui::Panel::bottom("data")
        .resizable(true)
        .default_size(220.0)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut app.plots.show_plot, false, "Loop table");
                ui.selectable_value(&mut app.plots.show_plot, true, "Plot");
            });
            ui.separator();
            if app.plots.show_plot {
                plot(app, ui);
            } else {
                loop_table(app, ui);
            }
        });
}

fn loop_table(app: &NbarApp, ui: &mut egui::Ui) {
    let Some(solved) = &app.solved else {
        ui.label("No mechanism yet.");
        return;
    };
    let k = app.step().min(solved.run.last());
    let state = &solved.run.states[k];
    let sys = &solved.mechanism.system;
    egui::ScrollArea::both().show(ui, |ui| {
        egui::Grid::new("loops")
            .striped(true)
            .num_columns(9)
            .show(ui, |ui| {
                for h in [
                    "loop",
                    "vector",
                    "",
                    "r",
                    "θ (°)",
                    "v",
                    "ω (rad/s)",
                    "a",
                    "α (rad/s²)",
                ] {
                    ui.strong(h);
                }
                ui.end_row();
                for (n, lp) in sys.loops.iter().enumerate() {
                    for t in &lp.terms {
                        let v = &sys.vectors[t.vector];
                        let s = state.vectors[t.vector];
                        ui.label(format!("{}", n + 1));
                        ui.label(&v.name);
                        ui.label(if t.sign > 0.0 { "+" } else { "−" });
                        for x in [s.r, s.theta.to_degrees(), s.v, s.omega, s.a, s.alpha] {
                            ui.monospace(format!("{x:>12.6}"));
                        }
                        ui.end_row();
                    }
                }
            });
    });
}

fn plot(app: &mut NbarApp, ui: &mut egui::Ui) {
    let Some(solved) = &app.solved else {
        ui.label("No mechanism yet.");
        return;
    };
    let m = &solved.mechanism;
    let mut add = None;
    let mut export = false;
    ui.horizontal(|ui| {
        ui.label("x:");
        ui.selectable_value(&mut app.plots.axis, Axis::Time, "time");
        ui.selectable_value(&mut app.plots.axis, Axis::Driver, "driver");
        ui.selectable_value(&mut app.plots.axis, Axis::Step, "step");
        ui.separator();
        ui.menu_button("Add series", |ui| {
            ui.menu_button("Vectors", |ui| {
                for (k, v) in m.system.vectors.iter().enumerate() {
                    ui.menu_button(&v.name, |ui| {
                        for (name, value) in [
                            ("θ", Value::Theta(k)),
                            ("ω", Value::Omega(k)),
                            ("α", Value::Alpha(k)),
                            ("r", Value::R(k)),
                            ("v = dr/dt", Value::V(k)),
                            ("a = d²r/dt²", Value::A(k)),
                        ] {
                            if ui.button(name).clicked() {
                                add = Some(value);
                            }
                        }
                    });
                }
            });
            ui.menu_button("Joints", |ui| {
                for (k, j) in m.system.joints.iter().enumerate() {
                    ui.menu_button(&j.name, |ui| {
                        if ui.button("x").clicked() {
                            add = Some(Value::X(k));
                        }
                        if ui.button("y").clicked() {
                            add = Some(Value::Y(k));
                        }
                    });
                }
            });
        });
        if ui.button("Clear").clicked() {
            app.plots.series.clear();
        }
        if ui.button("Export CSV…").clicked() {
            export = true;
        }
    });
    if let Some(v) = add
        && !app.plots.series.contains(&v)
    {
        app.plots.series.push(v);
    }
    let xs = app.plots.xs(m, &solved.run);
    let k = app.step().min(solved.run.last());
    let series = app.plots.series.clone();
    egui_plot::Plot::new("plot")
        .legend(egui_plot::Legend::default())
        .x_axis_label(match app.plots.axis {
            Axis::Time => "t (s)",
            Axis::Driver => "driver",
            Axis::Step => "step",
        })
        .show(ui, |p| {
            for s in &series {
                let pts: Vec<[f64; 2]> = xs
                    .iter()
                    .zip(&solved.run.states)
                    .map(|(x, st)| [*x, s.of(st)])
                    .collect();
                p.line(egui_plot::Line::new(s.label(m), pts));
            }
            if let Some(x) = xs.get(k) {
                p.vline(egui_plot::VLine::new("now", *x));
            }
        });
    if export {
        let csv = app.plots.csv(m, &solved.run);
        app.write_file("plot.csv", "CSV", "csv", csv.into_bytes());
    }
}

/// A window of small views, one per choice of ground link; clicking one picks it.
pub fn inversions_window(app: &mut NbarApp, ctx: &egui::Context) {
    let Some(solved) = &app.solved else { return };
    let Some(state) = app.state().cloned() else { return };
    let m = &solved.mechanism;
    let mut names: Vec<Option<String>> = vec![None];
    names.extend(m.system.inversions().into_iter().map(|b| Some(b.name)));
    let theme = if app.session.dark {
        Theme::Dark
    } else {
        Theme::Light
    };
    let mut pick = None;
    let mut open = true;
    let gpu = app.gpu;
    egui::Window::new("Inversions")
        .open(&mut open)
        .default_width(520.0)
        .show(ctx, |ui| {
            ui.horizontal_wrapped(|ui| {
                for (n, name) in names.iter().enumerate() {
                    ui.vertical(|ui| {
                        let (rect, resp) =
                            ui.allocate_exact_size(egui::vec2(160.0, 120.0), egui::Sense::click());
                        let seen = match name.as_ref().and_then(|g| m.system.body(g)) {
                            Some(b) => nbar_solver::Frame::of(&m.system, &b, &state).invert(&state),
                            None => state.clone(),
                        };
                        let options = SceneOptions {
                            theme,
                            ground: name.clone(),
                            ..Default::default()
                        };
                        let scene = build_scene(m, &seen, &[], &options);
                        let mut view = super::canvas::View::default();
                        view.fit(rect, scene.bounds(), 0.0);
                        ui.painter().rect_filled(rect, 2.0, colour_of(theme));
                        if gpu {
                            super::canvas::paint_scene(
                                ui,
                                rect,
                                1 + n as u64,
                                Arc::new(scene),
                                view.camera(rect, ui.ctx().pixels_per_point()),
                            );
                        }
                        let selected = *name == app.session.ground;
                        if selected {
                            ui.painter().rect_stroke(
                                rect,
                                2.0,
                                (2.0, ui.visuals().selection.bg_fill),
                                egui::StrokeKind::Inside,
                            );
                        }
                        ui.label(name.clone().unwrap_or_else(|| "ground".into()));
                        if resp.clicked() {
                            pick = Some(name.clone());
                        }
                    });
                }
            });
        });
    if !open {
        app.session.all_inversions = false;
    }
    if let Some(g) = pick {
        app.set_ground(g);
    }
}

fn colour_of(theme: Theme) -> egui::Color32 {
    let c = theme.background();
    egui::Color32::from_rgb((c[0] * 255.0) as u8, (c[1] * 255.0) as u8, (c[2] * 255.0) as u8)
}

impl NbarApp {
    /// Copies a link carrying the sketch: in a browser the page's address with the sketch in its
    /// fragment (also put in the address bar); natively the fragment alone, to append to the web
    /// app's address.
    pub fn copy_share_link(&mut self, ctx: &egui::Context) {
        let fragment = super::share::encode(&self.doc.sketch);
        #[cfg(target_arch = "wasm32")]
        let link = crate::web::set_fragment(&fragment).unwrap_or_else(|| format!("#{fragment}"));
        #[cfg(not(target_arch = "wasm32"))]
        let link = format!("#{fragment}");
        self.status = format!("share link copied ({} characters)", link.len());
        ctx.copy_text(link);
    }

    /// Opens an example from the gallery.
    pub fn open_example(&mut self, name: &str, text: &str) {
        match sketch_of(text) {
            Ok(s) => self.open_sketch(s, None, &format!("open {name}")),
            Err(e) => self.status = format!("example {name}: {e}"),
        }
    }

    /// Opens the mechanism file at `path`; a bad file leaves the current sketch and says why.
    pub fn open_path(&mut self, path: &std::path::Path) {
        let shown = path.display().to_string();
        match crate::record::read_input(path) {
            Ok(b) => match std::str::from_utf8(&b) {
                Ok(text) => self.open_text(&shown, text),
                Err(e) => self.status = format!("{shown}: not a text file ({e})"),
            },
            Err(e) => self.status = format!("cannot read {shown}: {e}"),
        }
    }

    /// Asks for a file to open.
    pub fn open_dialog(&mut self) {
        #[cfg(target_arch = "wasm32")]
        if let Err(e) = crate::web::pick_file() {
            self.status = e;
        }
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(p) = rfd::FileDialog::new()
            .add_filter("mechanism", &["json"])
            .pick_file()
        {
            self.open_path(&p);
        }
    }

    /// The sketch as its file's bytes (pretty JSON, the sketch form).
    pub fn sketch_bytes(&self) -> Vec<u8> {
        let mut s = self.doc.sketch.clone();
        s.form = Some("sketch".into());
        serde_json::to_vec_pretty(&s).unwrap_or_default()
    }

    /// Saves to `path` atomically (the old file stays whole if writing fails).
    pub fn save_to(&mut self, path: &std::path::Path) {
        match crate::record::write_atomic(path, &self.sketch_bytes()) {
            Ok(()) => {
                self.doc.path = Some(path.display().to_string());
                self.doc.dirty = false;
                self.status = format!("saved {}", path.display());
            }
            Err(e) => self.status = format!("cannot save {}: {e}", path.display()),
        }
    }

    /// Saves to the document's file, or asks where (always with `ask`).
    pub fn save(&mut self, ask: bool) {
        #[cfg(target_arch = "wasm32")]
        {
            let _ = ask;
            let name = format!(
                "{}.json",
                self.doc
                    .sketch
                    .name
                    .clone()
                    .unwrap_or_else(|| "mechanism".into())
                    .replace(['/', '\\', ' '], "-")
            );
            let bytes = self.sketch_bytes();
            self.write_file(&name, "mechanism", "json", bytes);
            self.doc.dirty = false;
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            let path = match (&self.doc.path, ask) {
                (Some(p), false) => Some(std::path::PathBuf::from(p)),
                _ => self.pick_save("mechanism.json", "mechanism", "json"),
            };
            if let Some(p) = path {
                self.save_to(&p);
            }
        }
    }

    /// Asks where to save a file (a native dialog).
    #[cfg(not(target_arch = "wasm32"))]
    fn pick_save(&self, name: &str, kind: &str, ext: &str) -> Option<std::path::PathBuf> {
        rfd::FileDialog::new()
            .add_filter(kind, &[ext])
            .set_file_name(name)
            .save_file()
    }

    /// Asks where to write `bytes` and writes them atomically (in a browser: downloads them).
    pub fn write_file(&mut self, name: &str, kind: &str, ext: &str, bytes: Vec<u8>) {
        #[cfg(target_arch = "wasm32")]
        {
            let _ = kind;
            let mime = match ext {
                "png" => "image/png",
                "json" => "application/json",
                "csv" => "text/csv",
                _ => "application/octet-stream",
            };
            if let Err(e) = crate::web::download(name, mime, &bytes) {
                self.status = e;
            }
        }
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(p) = self.pick_save(name, kind, ext) {
            self.status = match crate::record::write_atomic(&p, &bytes) {
                Ok(()) => format!("wrote {}", p.display()),
                Err(e) => format!("cannot write {}: {e}", p.display()),
            };
        }
    }

    /// The scene and camera of a PNG export: the canvas as drawn, framed on the whole run, 1280×800.
    pub fn export_frame(&self) -> (crate::render::Scene, crate::render::Camera) {
        let scene = self.build_scene();
        let reserve = if scene.colour_bar.is_some() {
            crate::render::ColourBar::WIDTH
        } else {
            0.0
        };
        let camera = crate::render::fit_camera(self.run_bounds(), [1280, 800], 0.05, reserve);
        (scene, camera)
    }

    /// The bytes of an export: "png" (the canvas as drawn, 1280×800, off-screen), "csv" or "mcap"
    /// (the current run, as `nbar simulate` writes them).
    pub fn export_bytes(&self, kind: &str) -> Result<Vec<u8>, String> {
        let solved = self.solved.as_ref().filter(|_| self.is_current());
        match kind {
            "png" => {
                let scene = self.build_scene();
                let size = [1280, 800];
                let reserve = if scene.colour_bar.is_some() {
                    crate::render::ColourBar::WIDTH
                } else {
                    0.0
                };
                let camera = crate::render::fit_camera(self.run_bounds(), size, 0.05, reserve);
                let gpu = crate::render::gpu::Gpu::new().map_err(|e| e.to_string())?;
                let mut r = crate::render::gpu::Renderer::new(
                    &gpu.device,
                    &gpu.queue,
                    crate::render::gpu::OFFSCREEN_FORMAT,
                );
                let px = crate::render::gpu::render_offscreen(&gpu, &mut r, &scene, &camera)
                    .map_err(|e| e.to_string())?;
                crate::render::gpu::encode_png(&px, size).map_err(|e| e.to_string())
            }
            "csv" | "mcap" => {
                let Some(s) = solved else {
                    return Err("the sketch does not solve, so there is no run to export".into());
                };
                use crate::record::Recorder;
                let mut out = std::io::Cursor::new(Vec::new());
                {
                    let mut rec: Box<dyn Recorder + '_> = if kind == "csv" {
                        Box::new(
                            crate::record::CsvRecorder::new(&mut out, &s.mechanism.system)
                                .map_err(|e| e.to_string())?,
                        )
                    } else {
                        let bytes = self.sketch_bytes();
                        Box::new(
                            crate::record::McapRecorder::new(
                                &mut out,
                                &s.mechanism,
                                ("mechanism.json", &bytes),
                                self.session.run.sweep.is_some(),
                                s.mechanism.system.bodies(),
                            )
                            .map_err(|e| e.to_string())?,
                        )
                    };
                    for (k, st) in s.run.states.iter().enumerate() {
                        rec.record(k, s.run.times[k], &s.run.inputs[k], st)
                            .map_err(|e| e.to_string())?;
                    }
                    rec.finish(&s.run.events).map_err(|e| e.to_string())?;
                }
                Ok(out.into_inner())
            }
            other => Err(format!("unknown export `{other}`")),
        }
    }

    /// Exports the picture or the run, asking where.
    pub fn export(&mut self, kind: &str) {
        if kind == "png" {
            self.export_png();
            return;
        }
        match self.export_bytes(kind) {
            Ok(bytes) => {
                let kind_name = kind.to_uppercase();
                self.write_file(&format!("nbar.{kind}"), &kind_name, kind, bytes);
            }
            Err(e) => self.status = e,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The plot export: a header of the axis and the series' labels, quoted where a field needs it
    /// (a link named with a comma or a quote), and one row per step whose numbers read back exactly.
    #[test]
    fn the_plot_csv_quotes_fields_that_need_it_and_reads_back() {
        let mut sketch = Sketch::default_four_bar();
        let old = sketch.links[1].id.clone();
        let new = "coupler, \"long\"".to_string();
        sketch.links[1].id = new.clone();
        for d in &mut sketch.drivers {
            if d.link.as_deref() == Some(old.as_str()) {
                d.link = Some(new.clone());
            }
        }
        let m = Mechanism::from_sketch(&sketch).unwrap();
        let run = super::super::Run::compute(&m, &super::super::RunSettings::default(), 0.0, None).unwrap();
        let plots = Plots {
            series: default_series(&m),
            ..Plots::default()
        };
        let csv = plots.csv(&m, &run);
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with("t (s),"), "{header}");
        assert!(header.contains("\"θ(coupler, \"\"long\"\") (°)\""), "{header}");
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), run.states.len());
        let first: Vec<f64> = rows[1].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(first.len(), plots.series.len() + 1);
        assert_eq!(first[0], run.times[1]);
        assert_eq!(first[1], plots.series[0].of(&run.states[1]));
    }
}
