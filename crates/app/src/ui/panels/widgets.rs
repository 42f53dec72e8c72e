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

/// A labelled number field: pushes `edit` of the new value when the user changed it to another
/// finite one, and ends the field's undo step when the entry is confirmed or the drag of it ends.
pub fn number(
    ui: &mut egui::Ui,
    label: &str,
    value: f64,
    out: &mut Vec<Command>,
    edit: impl FnOnce(f64) -> Command,
) {
    let mut v = value;
    let r = ui
        .horizontal(|ui| {
            let l = ui.label(label);
            ui.add(egui::DragValue::new(&mut v).speed(0.01).max_decimals(9))
                .labelled_by(l.id)
        })
        .inner;
    // The field shows at most 9 decimals: a confirmed entry re-read as the value it set (2.6 for
    // a length that came out 2.6000000000000005) is no new change.
    let same = (v - value).abs() <= 1e-12 * value.abs().max(1.0);
    if r.changed() && v.is_finite() && !same {
        out.push(edit(v));
    }
    // A value typed and confirmed (or a drag of it ended) is one undo step: the next change of the
    // field starts another.
    if r.lost_focus() || r.drag_stopped() {
        out.push(Command::EndMerge);
    }
}
