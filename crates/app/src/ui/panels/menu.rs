//! The menu bar: File (new, open, save, examples, exports, share link), Edit (undo, redo, delete),
//! View (fit, theme, grid, inversions, labels, instant centres), the document's name and the renderer in use.

use eframe::egui;

use super::super::command::{Command, Edit, Export};
use super::super::examples::EXAMPLES;
use super::super::state::NbarApp;
use super::super::synthesis::SynthesisCommand;
use super::widgets::push_settings;

/// The menu bar.
pub fn menu_bar(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    egui::Panel::top("menu").show(ui, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| file_menu(ui, out));
            ui.menu_button("Edit", |ui| edit_menu(app, ui, out));
            ui.menu_button("View", |ui| {
                if ui.button("Fit to view").on_hover_text("F").clicked() {
                    out.push(Command::Fit);
                }
                let mut draft = app.settings.clone();
                ui.checkbox(&mut draft.dark, "Dark theme");
                ui.checkbox(&mut draft.grid_snap, "Grid and snapping");
                ui.checkbox(&mut draft.all_inversions, "All inversions side by side");
                ui.separator();
                ui.checkbox(&mut draft.labels.joints, "Joint names");
                ui.checkbox(&mut draft.labels.links, "Link names");
                ui.checkbox(&mut draft.labels.dimensions, "Link lengths (dimensions)");
                ui.checkbox(&mut draft.labels.scale_bar, "Scale bar");
                ui.separator();
                ui.checkbox(&mut draft.centres.show, "Instant centres");
                ui.add_enabled(
                    draft.centres.show,
                    egui::Checkbox::new(&mut draft.centres.centrodes, "Centrodes"),
                );
                live_item(app, ui, out);
                ui.separator();
                ui.checkbox(&mut draft.interference, "Interference (clearances over the run)");
                if let Some(summary) = app.interference_summary() {
                    ui.label(summary);
                    if ui
                        .button("Suggest layers")
                        .on_hover_text("put the links on the layers under which the fewest pairs touch")
                        .clicked()
                    {
                        out.push(Command::SuggestLayers);
                    }
                }
                tolerance_item(app, ui, &mut draft);
                ui.checkbox(&mut draft.forces, "Forces (each pin's, as arrows)");
                let mut gravity = app
                    .doc
                    .sketch
                    .dynamics
                    .as_ref()
                    .is_some_and(|d| d.gravity.is_some());
                if ui.checkbox(&mut gravity, "Gravity (9.81 down)").changed() {
                    out.push(Command::edit(Edit::SetGravity { on: gravity }));
                }
                push_settings(app, draft, out);
            });
            ui.menu_button("Design", |ui| {
                if ui.button("Synthesis…").clicked() {
                    out.push(Command::Synthesis(SynthesisCommand::Show(!app.synthesis.open)));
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

/// View → "Live view in Foxglove" (desktop): a check box that starts and stops the live view.
fn live_item(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        ui.separator();
        let mut on = app.live.is_some();
        let hover = match &app.live {
            Some(l) => format!("serving at ws://{}", l.addr()),
            None => format!(
                "serve the run over the Foxglove WebSocket protocol at ws://{}",
                super::super::live::LIVE_ADDR
            ),
        };
        if ui
            .checkbox(&mut on, "Live view in Foxglove")
            .on_hover_text(hover)
            .changed()
        {
            out.push(Command::Live(on));
        }
    }
    #[cfg(target_arch = "wasm32")]
    let _ = (app, ui, out);
}

fn file_menu(ui: &mut egui::Ui, out: &mut Vec<Command>) {
    if ui.button("New").on_hover_text("Ctrl+N").clicked() {
        out.push(Command::new_sketch());
    }
    if ui.button("Open…").on_hover_text("Ctrl+O").clicked() {
        out.push(Command::OpenDialog);
    }
    if ui.button("Save").on_hover_text("Ctrl+S").clicked() {
        out.push(Command::Save { ask: false });
    }
    if ui.button("Save as…").clicked() {
        out.push(Command::Save { ask: true });
    }
    ui.menu_button("Examples", |ui| {
        for (name, text) in EXAMPLES {
            if ui.button(name).clicked() {
                out.push(Command::OpenText {
                    name: name.into(),
                    text: text.into(),
                    path: None,
                });
            }
        }
    });
    ui.separator();
    for (label, kind) in [
        ("Export PNG…", Export::Png),
        ("Export animation (GIF)…", Export::Gif),
        ("Export DXF…", Export::Dxf),
        ("Export run as CSV…", Export::Csv),
        ("Export run as MCAP…", Export::Mcap),
        ("Report (HTML)…", Export::Report),
    ] {
        if ui.button(label).clicked() {
            out.push(Command::Export(kind));
        }
    }
    ui.separator();
    if ui
        .button("Copy share link")
        .on_hover_text("A link that carries this sketch whole (in its #fragment)")
        .clicked()
    {
        out.push(Command::CopyShareLink);
    }
}

fn edit_menu(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    let undo = app.doc.undo_label().map(|l| format!("Undo {l}"));
    if ui
        .add_enabled(undo.is_some(), egui::Button::new(undo.unwrap_or("Undo".into())))
        .on_hover_text("Ctrl+Z")
        .clicked()
    {
        out.push(Command::Undo);
    }
    let redo = app.doc.redo_label().map(|l| format!("Redo {l}"));
    if ui
        .add_enabled(redo.is_some(), egui::Button::new(redo.unwrap_or("Redo".into())))
        .on_hover_text("Ctrl+Shift+Z")
        .clicked()
    {
        out.push(Command::Redo);
    }
    if ui
        .add_enabled(app.selection.is_some(), egui::Button::new("Delete selection"))
        .on_hover_text("Delete")
        .clicked()
    {
        out.push(Command::DeleteSelection);
    }
}

/// View → Tolerance bands: each traced joint's band around its path, with every hole and link
/// length within ±T (by default 0.1 % of the mechanism's size).
fn tolerance_item(app: &NbarApp, ui: &mut egui::Ui, draft: &mut super::super::settings::Settings) {
    let mut on = draft.tolerance_bands.is_some();
    if ui
        .checkbox(&mut on, "Tolerance bands around traces")
        .on_hover_text("how far each traced joint may stray when every hole and link length is off by up to ±T (worst case, first order)")
        .changed()
    {
        let size = app.solved.as_ref().map_or(1.0, |s| s.mechanism.system().size());
        draft.tolerance_bands = on.then_some(1e-3 * size);
    }
    if let Some(t) = &mut draft.tolerance_bands {
        // A step that stays useful at zero (a tolerance dragged down to nothing can come back).
        let size = app.solved.as_ref().map_or(1.0, |s| s.mechanism.system().size());
        let speed = (*t * 0.05).max(1e-5 * size);
        ui.horizontal(|ui| {
            ui.label("± holes and lengths");
            ui.add(
                egui::DragValue::new(t)
                    .speed(speed)
                    .range(0.0..=f64::MAX)
                    .max_decimals(6),
            );
        });
    }
}
