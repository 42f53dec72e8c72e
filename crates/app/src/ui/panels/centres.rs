//! The Centres panel: the instant-centre layer on or off, the centrodes, and which pairs of bodies
//! (numbered from the ground as 1, as the canvas labels them) are shown.

use eframe::egui;

use super::super::settings::Settings;
use super::super::state::NbarApp;

/// The Centres panel, edited on the draft settings.
pub fn show(app: &NbarApp, draft: &mut Settings, ui: &mut egui::Ui) {
    ui.heading("Centres");
    ui.checkbox(&mut draft.centres.show, "Show instant centres");
    if !draft.centres.show {
        return;
    }
    ui.checkbox(&mut draft.centres.centrodes, "Centrodes over the run");
    let Some(solved) = &app.solved else {
        ui.label("The sketch does not solve: no centres to show.");
        return;
    };
    let centres = &solved.centres;
    let chosen = draft.centres.chosen(centres);
    let mut next = chosen.clone();
    egui::CollapsingHeader::new(format!("Pairs ({} of {})", chosen.len(), centres.pairs.len()))
        .id_salt("centre pairs")
        .default_open(true)
        .show(ui, |ui| {
            for k in 0..centres.pairs.len() {
                let mut on = chosen.contains(&k);
                let text = format!(
                    "{} {}",
                    centres.label(k),
                    centres.describe(solved.mechanism.system(), k)
                );
                if ui.checkbox(&mut on, text).changed() {
                    if on {
                        next.push(k);
                    } else {
                        next.retain(|&x| x != k);
                    }
                }
            }
        });
    if next != chosen {
        draft.centres.pairs = Some(
            next.iter()
                .map(|&k| {
                    let p = centres.pairs[k];
                    (centres.bodies[p.a].name.clone(), centres.bodies[p.b].name.clone())
                })
                .collect(),
        );
    }
    ui.label("Centres at infinity (a translation) or far off are not drawn.");
}
