//! The loop table: every loop's vectors with r, θ, v, ω, a and α at the step on show.

use eframe::egui;

use super::super::state::NbarApp;

/// The loop table.
pub fn show(app: &NbarApp, ui: &mut egui::Ui) {
    let Some(solved) = app.current() else {
        ui.label("The loops appear once the sketch solves.");
        return;
    };
    let state = &solved.run.states[app.step()];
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
