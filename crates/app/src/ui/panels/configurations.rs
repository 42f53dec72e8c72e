//! The Configurations panel: the assemblies of the mechanism at the current input (solved once per
//! step and kept with the run), the one on show highlighted; a click restarts the run in another.

use eframe::egui;

use super::super::command::Command;
use super::super::settings::Settings;
use super::super::state::NbarApp;

/// The Configurations panel.
pub fn show(app: &NbarApp, draft: &mut Settings, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    ui.heading("Configurations");
    ui.checkbox(&mut draft.ghosts, "Show the others ghosted");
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
            let current = &state.configuration;
            for (n, c) in list.iter().enumerate() {
                let label = format!("#{} roots {c}", n + 1);
                if ui.selectable_label(c == current, label).clicked() && c != current {
                    out.push(Command::SwitchConfiguration(c.clone()));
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
