//! The Configurations panel: the assemblies of the mechanism at the current input — the roots of its
//! two-root loops and the other solutions of its blocks — solved once per step and kept with the
//! run, the one on show highlighted; a click restarts the run in another.

use eframe::egui;

use super::super::command::Command;
use super::super::settings::Settings;
use super::super::state::NbarApp;

/// The Configurations panel.
pub fn show(app: &NbarApp, draft: &mut Settings, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    ui.heading("Configurations");
    ui.checkbox(&mut draft.ghosts, "Show the others ghosted");
    if draft.ghosts {
        ui.checkbox(&mut draft.all_ghosts, "All of them (not only the nearest two)");
    }
    let (Some(solved), Some(state)) = (&app.solved, app.state()) else {
        return;
    };
    let Some(listing) = solved.listing(app.step(), app.playback.playing) else {
        ui.label(if app.settings.ghosts {
            "Too many configurations to solve ahead: pause to list them and see the ghosts."
        } else {
            "Pause to list the configurations here."
        });
        return;
    };
    match &listing.list {
        Ok(list) => {
            let current = listing.index_of(state);
            let blocks = solved.mechanism.plan().blocks() > 0;
            for (n, s) in list.iter().enumerate() {
                let c = &s.configuration;
                let label = match (blocks, c.0.is_empty()) {
                    (false, _) => format!("#{} roots {c}", n + 1),
                    (true, true) => format!("#{} assembly", n + 1),
                    (true, false) => format!("#{} assembly, roots {c}", n + 1),
                };
                let on = current == Some(n);
                if ui
                    .selectable_label(on, label)
                    .on_hover_text("C switches to the next one")
                    .clicked()
                    && !on
                {
                    out.push(Command::SwitchConfiguration(n));
                }
            }
            if list.len() <= 1 {
                ui.label("One configuration assembles here.");
            }
        }
        Err(e) => {
            ui.label(e.to_string());
        }
    }
}
