//! The plot: the chosen series over the run against time, the driver or the step, one subplot per
//! unit (angles, angular rates, lengths, …) stacked on a shared x axis, with the step on show
//! marked; series are added from the menus of vectors and joints; exported as CSV.

use eframe::egui;

use super::super::command::{Command, Export};
use super::super::series::{Axis, Plots, Value, by_unit};
use super::super::state::NbarApp;

/// The plot, its series edited on `plots`.
pub fn show(app: &NbarApp, plots: &mut Plots, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    let Some(solved) = app.current() else {
        // Filling the panel, as the plot does.
        egui::ScrollArea::both()
            .auto_shrink([false, false])
            .show(ui, |ui| ui.label("Nothing to plot until the sketch solves."));
        return;
    };
    let m = &solved.mechanism;
    // The run's forces, solved once when a force series is first plotted.
    let forces = (plots.series.iter().any(|s| s.is_force()))
        .then(|| solved.force_run())
        .flatten();
    ui.horizontal(|ui| {
        ui.label("x:");
        ui.selectable_value(&mut plots.axis, Axis::Time, "time");
        ui.selectable_value(&mut plots.axis, Axis::Driver, "driver");
        ui.selectable_value(&mut plots.axis, Axis::Step, "step");
        ui.separator();
        let mut add = None;
        ui.menu_button("Add series", |ui| add = series_menu(solved, ui));
        if let Some(v) = add
            && !plots.series.contains(&v)
        {
            plots.series.push(v);
        }
        if ui.button("Clear").clicked() {
            plots.series.clear();
        }
        if ui.button("Export CSV…").clicked() {
            out.push(Command::Export(Export::PlotCsv));
        }
    });
    if let Some(f) = &forces
        && f.failed() > 0
    {
        ui.label(format!(
            "The forces failed their power-balance check at {} steps: they are not plotted there.",
            f.failed()
        ));
    }
    let xs = plots.xs(m, &solved.run);
    let groups = by_unit(&plots.series);
    let x_label = match plots.axis {
        Axis::Time => "t (s)",
        Axis::Driver => "driver",
        Axis::Step => "step",
    };
    // One subplot per unit, stacked, sharing the x axis (pan and zoom one, the others follow) and
    // the cursor; each at least 100 points high.
    let n = groups.len().max(1);
    let height = ((ui.available_height() - 4.0 * n as f32) / n as f32).max(100.0);
    let link = egui::Id::unique("nbar plots");
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            for (k, (unit, series)) in groups.iter().enumerate() {
                let last = k + 1 == groups.len();
                let mut plot = egui_plot::Plot::new(("plot", *unit))
                    .height(height)
                    .legend(egui_plot::Legend::default().position(egui_plot::Corner::LeftTop))
                    .y_axis_label(*unit)
                    .y_axis_min_width(56.0)
                    .link_axis(link, [true, false])
                    .link_cursor(link, [true, false]);
                if last {
                    plot = plot.x_axis_label(x_label);
                }
                plot.show(ui, |p| {
                    for s in series {
                        let pts: Vec<[f64; 2]> = (xs.iter().enumerate())
                            .map(|(k, x)| [*x, s.at(&solved.run, forces.as_deref(), k)])
                            .filter(|p| p[1].is_finite())
                            .collect();
                        p.line(egui_plot::Line::new(s.label(m, forces.as_deref()), pts));
                    }
                    if let Some(x) = xs.get(app.step()) {
                        // Unnamed, so it is not in every legend.
                        p.vline(egui_plot::VLine::new("", *x));
                    }
                });
            }
            if groups.is_empty() {
                ui.label("Add a series to plot it against the run.");
            }
        });
}

/// The Add series menu: a value of a vector or a joint, of a four-bar loop, or of the forces.
fn series_menu(solved: &super::super::state::Solved, ui: &mut egui::Ui) -> Option<Value> {
    let m = &solved.mechanism;
    let mut add = None;
    ui.menu_button("Vectors", |ui| {
        for (k, v) in m.system().vectors.iter().enumerate() {
            ui.menu_button(&v.name, |ui| {
                for (name, value) in [
                    ("θ", Value::Theta(k)),
                    ("ω", Value::Omega(k)),
                    ("α", Value::Alpha(k)),
                    ("r", Value::R(k)),
                    ("v = dr/dt", Value::V(k)),
                    ("a = d²r/dt²", Value::A(k)),
                ] {
                    if ui.button(name).clicked() {
                        add = Some(value);
                    }
                }
            });
        }
    });
    ui.menu_button("Joints", |ui| {
        for (k, j) in m.system().joints.iter().enumerate() {
            ui.menu_button(&j.name, |ui| {
                if ui.button("x").clicked() {
                    add = Some(Value::X(k));
                }
                if ui.button("y").clicked() {
                    add = Some(Value::Y(k));
                }
            });
        }
    });
    let four_bars = m.system().four_bars();
    if !four_bars.is_empty() {
        ui.menu_button("Four-bar loops", |ui| {
            for fb in &four_bars {
                ui.menu_button(format!("loop {}", m.system().loops[fb.loop_index].name), |ui| {
                    if ui.button("Transmission angle μ").clicked() {
                        add = Some(Value::Transmission {
                            coupler: fb.coupler,
                            output: fb.output,
                        });
                    }
                    if ui.button("Mechanical advantage ω_in/ω_out").clicked() {
                        add = Some(Value::Advantage {
                            input: fb.input,
                            output: fb.output,
                        });
                    }
                });
            }
        });
    }
    if m.dynamics().is_some() {
        ui.menu_button("Forces", |ui| add = add.or(forces_menu(solved, ui)));
    }
    add
}

/// The Forces menu: the drivers' efforts, every pin's force, the springs, the mechanical advantage,
/// the power and the kinetic energy; or why the forces cannot be found.
fn forces_menu(solved: &super::super::state::Solved, ui: &mut egui::Ui) -> Option<Value> {
    let m = &solved.mechanism;
    let Some(forces) = solved.force_run() else {
        let why = solved.forces.as_ref().err().cloned().unwrap_or_default();
        ui.label(format!("No forces: {why}"));
        return None;
    };
    let mut add = None;
    let mut item = |ui: &mut egui::Ui, label: String, value: Value| {
        if ui.button(label).clicked() {
            add = Some(value);
        }
    };
    for (d, driver) in m.system().drivers.iter().enumerate() {
        let what = if driver.is_angle() { "torque" } else { "force" };
        item(ui, format!("Driver {what} ({})", driver.name), Value::Effort(d));
    }
    ui.menu_button("Pin forces", |ui| {
        for (k, (j, b)) in forces.reactions.iter().enumerate() {
            item(ui, format!("pin {j} on {b}"), Value::Reaction(k));
        }
    });
    for (k, s) in (m.dynamics().iter()).flat_map(|d| &d.springs).enumerate() {
        item(ui, format!("Spring tension ({})", s.id), Value::Tension(k));
    }
    if m.dynamics().is_some_and(|d| d.output.is_some()) {
        item(
            ui,
            "Mechanical advantage (load/effort)".into(),
            Value::LoadAdvantage,
        );
    }
    item(ui, "Power in".into(), Value::Power);
    item(ui, "Kinetic energy".into(), Value::Energy);
    add
}
