//! Kinematic inversion: the choice of the link seen as fixed (the Inversion panel), and the window
//! of small views, one per choice, where a click picks one.

use std::sync::Arc;

use eframe::egui;

use super::super::canvas::paint_scene;
use super::super::command::Command;
use super::super::state::NbarApp;
use super::super::view::View;
use crate::render::{SceneOptions, build_scene};

/// The Inversion panel.
pub fn choice(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    ui.heading("Inversion");
    let Some(solved) = app.current() else {
        ui.label("The links to see the mechanism from appear once the sketch solves.");
        return;
    };
    let bodies = solved.mechanism.system().inversions();
    let mut ground = app.settings.ground.clone();
    ui.label("Seen with this link fixed (the view recentres on it):");
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(&mut ground, None, "real ground");
        for b in bodies {
            let label = format!("{} as ground", b.name);
            ui.selectable_value(&mut ground, Some(b.name), label);
        }
    });
    if ground != app.settings.ground {
        out.push(Command::SeeFrom(ground));
    }
}

/// A window of small views, one per choice of ground link; clicking one picks it.
pub fn inversions_window(app: &NbarApp, ctx: &egui::Context, out: &mut Vec<Command>) {
    let (Some(solved), Some(state)) = (&app.solved, app.state()) else {
        return;
    };
    let m = &solved.mechanism;
    let mut names: Vec<Option<String>> = vec![None];
    names.extend(m.system().inversions().into_iter().map(|b| Some(b.name)));
    let theme = app.settings.theme();
    let mut open = true;
    // Over the canvas, clear of the tools, the thumbnails as large as four fit across it.
    let canvas = app.canvas_rect();
    let across = 4.0f32.min(names.len() as f32).max(1.0);
    let thumb_w = ((canvas.width() - 60.0) / across - 12.0).clamp(160.0, 320.0);
    let thumb = egui::vec2(thumb_w, thumb_w * 0.75);
    egui::Window::new("Inversions")
        .open(&mut open)
        .default_pos(canvas.left_top() + egui::vec2(12.0, 12.0))
        .default_width((thumb.x + 12.0) * across)
        .show(ctx, |ui| {
            ui.horizontal_wrapped(|ui| {
                for (n, name) in names.iter().enumerate() {
                    ui.vertical(|ui| {
                        let (rect, resp) = ui.allocate_exact_size(thumb, egui::Sense::click());
                        let seen = match name.as_ref().and_then(|g| m.system().body(g)) {
                            Some(b) => nbar_solver::Inversion::of(m.system(), &b, state).invert(state),
                            None => state.clone(),
                        };
                        // Small pictures: the ground link's name below says what each is.
                        let options = SceneOptions {
                            theme,
                            ground: name.clone(),
                            labels: crate::render::scene::Labels {
                                joints: false,
                                ..Default::default()
                            },
                            ..Default::default()
                        };
                        let scene = build_scene(m, &seen, &[], &options);
                        let mut view = View::default();
                        view.fit(rect, scene.bounds(), 0.0);
                        let [r, g, b, _] = theme.background().map(|c| (c * 255.0) as u8);
                        ui.painter()
                            .rect_filled(rect, 2.0, egui::Color32::from_rgb(r, g, b));
                        if app.gpu.renderer {
                            let camera = view.camera(rect, ui.ctx().pixels_per_point());
                            paint_scene(ui, rect, 1 + n as u64, Arc::new(scene), camera);
                        }
                        if *name == app.settings.ground {
                            ui.painter().rect_stroke(
                                rect,
                                2.0,
                                (2.0, ui.visuals().selection.bg_fill),
                                egui::StrokeKind::Inside,
                            );
                        }
                        ui.label(match name {
                            Some(g) => format!("{g} fixed"),
                            None => "the real ground fixed".into(),
                        });
                        if resp.clicked() {
                            out.push(Command::SeeFrom(name.clone()));
                        }
                    });
                }
            });
        });
    if !open {
        let mut s = app.settings.clone();
        s.all_inversions = false;
        out.push(Command::Settings(Box::new(s)));
    }
}
