//! The small pieces the panels share: a labelled number field, and pushing a panel's draft of the
//! settings as one command.

use eframe::egui;

use super::super::command::Command;
use super::super::settings::Settings;
use super::super::state::NbarApp;

/// Pushes the draft settings as a command when a panel changed them.
pub fn push_settings(app: &NbarApp, draft: Settings, out: &mut Vec<Command>) {
    if draft != app.settings {
        out.push(Command::Settings(Box::new(draft)));
    }
}

/// A labelled number field; the new value when the user changed it to another finite one.
pub fn number(ui: &mut egui::Ui, label: &str, value: f64) -> Option<f64> {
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
