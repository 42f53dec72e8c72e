//! The Play panel: play, pause, step, scrub, the speed, and the run's schedule (time step, steps,
//! sweep) and what it does at a limit and at a change point.

use eframe::egui;

use super::super::command::Command;
use super::super::run::MAX_RUN_STEPS;
use super::super::settings::Settings;
use super::super::state::NbarApp;

/// The Play panel.
pub fn show(app: &NbarApp, draft: &mut Settings, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    ui.heading("Play");
    let Some(solved) = app.current() else {
        ui.label("Nothing to play until the sketch solves.");
        return;
    };
    let last = solved.run.last();
    let angle = solved.mechanism.first_driver_is_angle();
    let k = app.step();
    let (t, input) = (solved.run.times[k], solved.run.input(k));
    ui.horizontal(|ui| {
        if ui.button("|< Step").on_hover_text("Step back (,)").clicked() {
            out.push(Command::StepBy(-1));
        }
        let label = if app.playback.playing { "Pause" } else { "Play" };
        if ui.button(label).on_hover_text("Space").clicked() {
            out.push(Command::Play(!app.playback.playing));
        }
        if ui.button("Step >|").on_hover_text("Step forward (.)").clicked() {
            out.push(Command::StepBy(1));
        }
        let mut backwards = app.playback.backwards;
        if ui
            .toggle_value(&mut backwards, "Backwards")
            .on_hover_text("Play backwards")
            .changed()
        {
            out.push(Command::Backwards(backwards));
        }
    });
    let mut cursor = k;
    if ui
        .add(egui::Slider::new(&mut cursor, 0..=last).text("step"))
        .changed()
    {
        out.push(Command::Seek(cursor));
    }
    ui.label(if angle {
        format!("t = {t:.4} s, driver θ = {:.3}°", input.to_degrees())
    } else {
        format!("t = {t:.4} s, driver s = {input:.5}")
    });
    ui.add(
        egui::Slider::new(&mut draft.speed, 0.05..=20.0)
            .logarithmic(true)
            .text("speed ×"),
    );
    schedule(draft, solved.run.dt, angle, ui);
}

/// The run's schedule, edited on the draft (a change computes the run again).
fn schedule(draft: &mut Settings, run_dt: f64, angle: bool, ui: &mut egui::Ui) {
    let run = &mut draft.run;
    let mut dt = if run.dt > 0.0 { run.dt } else { run_dt };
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
            run.dt = dt;
        }
        let l = ui.label("steps");
        ui.add(
            egui::DragValue::new(&mut run.steps)
                .range(0..=MAX_RUN_STEPS)
                .custom_formatter(|n, _| {
                    if n == 0.0 {
                        "one turn".into()
                    } else {
                        format!("{n}")
                    }
                }),
        )
        .labelled_by(l.id)
        .on_hover_text("0 (one turn): as many steps as one turn of the first driver takes");
    });
    let mut sweep = run.sweep.is_some();
    if ui
        .checkbox(&mut sweep, "Sweep the driver instead of stepping time")
        .changed()
    {
        run.sweep = sweep.then_some((0.0, if angle { 360.0 } else { 1.0 }));
    }
    if let Some((a, b)) = &mut run.sweep {
        ui.horizontal(|ui| {
            let l = ui.label(if angle { "from (°)" } else { "from" });
            ui.add(egui::DragValue::new(a)).labelled_by(l.id);
            let l = ui.label("to");
            ui.add(egui::DragValue::new(b)).labelled_by(l.id);
        });
    }
    ui.horizontal(|ui| {
        ui.label("At a limit:");
        ui.radio_value(&mut run.reverse_at_limit, false, "stop");
        ui.radio_value(&mut run.reverse_at_limit, true, "reverse");
    });
    ui.horizontal(|ui| {
        ui.label("At a change point:");
        ui.radio_value(&mut run.switch_at_change_point, false, "continue")
            .on_hover_text(
                "Follow the branch on which the velocities are continuous (a parallelogram stays one)",
            );
        ui.radio_value(&mut run.switch_at_change_point, true, "switch")
            .on_hover_text("Take the other branch (a parallelogram turns into an anti-parallelogram)");
    });
}
