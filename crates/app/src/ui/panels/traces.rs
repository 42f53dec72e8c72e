//! The Traces panel: the joints whose paths are drawn, and the traced points of links (added with
//! the trace tool on the canvas).

use eframe::egui;

use super::super::settings::{Settings, TraceSpec};
use super::super::state::NbarApp;

/// The Traces panel, edited on the draft settings.
pub fn show(app: &NbarApp, draft: &mut Settings, ui: &mut egui::Ui) {
    ui.heading("Traces");
    ui.horizontal_wrapped(|ui| {
        for j in &app.doc.sketch.joints {
            let spec = TraceSpec::Joint(j.id.clone());
            let mut on = draft.traces.contains(&spec);
            if ui.checkbox(&mut on, &j.id).changed() {
                if on {
                    draft.traces.push(spec);
                } else {
                    draft.traces.retain(|t| *t != spec);
                }
            }
        }
    });
    let mut remove = None;
    for (k, t) in draft.traces.iter().enumerate() {
        if let TraceSpec::OnLink(l, [x, y]) = t {
            ui.horizontal(|ui| {
                ui.label(format!("point ({x:.3}, {y:.3}) of {l}"));
                if ui.small_button("✕").clicked() {
                    remove = Some(k);
                }
            });
        }
    }
    if let Some(k) = remove {
        draft.traces.remove(k);
    }
    ui.label("Trace tool (T): click a link to trace a point of it.");
}
