//! The loop table: each four-bar loop's Grashof class and transmission angle, and every loop's
//! vectors with r, θ, v, ω, a and α at the step on show, in the frame on show (an inversion's angles
//! and rates are relative to its ground link); with dynamics, the force table beside it: each
//! driver's effort, every pin's force on each body, each spring's tension, the power in and the
//! kinetic energy at the step on show (the run's checked forces).

use eframe::egui;

use super::super::state::NbarApp;

/// The loop table.
pub fn show(app: &NbarApp, ui: &mut egui::Ui) {
    // The table fills the panel whatever it holds, so the panel keeps its height (and the
    // canvas, with every joint on it, its place).
    let area = egui::ScrollArea::both().auto_shrink([false, false]);
    let Some(solved) = app.current() else {
        area.show(ui, |ui| ui.label("The loops appear once the sketch solves."));
        return;
    };
    let sys = solved.mechanism.system();
    let rows = rows(app);
    let four_bars = four_bar_lines(app);
    area.show(ui, |ui| {
        for line in four_bars {
            ui.label(line);
        }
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
                for row in rows {
                    ui.label(format!("{}", row.lp + 1));
                    ui.label(&sys.vectors[row.vector].name);
                    ui.label(if row.sign > 0.0 { "+" } else { "−" });
                    for x in row.values {
                        ui.monospace(format!("{x:>12.6}"));
                    }
                    ui.end_row();
                }
            });
        if let Some(forces) = force_rows(app) {
            ui.separator();
            match forces {
                Ok(rows) => {
                    egui::Grid::new("forces")
                        .striped(true)
                        .num_columns(4)
                        .show(ui, |ui| {
                            for h in ["force", "x", "y", "magnitude"] {
                                ui.strong(h);
                            }
                            ui.end_row();
                            for (name, values) in rows {
                                ui.label(name);
                                for x in values {
                                    match x {
                                        Some(x) => ui.monospace(format!("{x:>12.6}")),
                                        None => ui.label(""),
                                    };
                                }
                                ui.end_row();
                            }
                        });
                }
                Err(why) => {
                    ui.label(format!("No forces at this step: {why}"));
                }
            }
        }
    });
}

/// A force table row: what it is, and its x, y and magnitude (a scalar in the magnitude column).
type ForceRow = (String, [Option<f64>; 3]);

/// The force table at the step on show: `None` without dynamics (or forces that cannot be planned),
/// why there are none at this step (a dead centre), or the rows.
fn force_rows(app: &NbarApp) -> Option<Result<Vec<ForceRow>, String>> {
    let solved = app.current()?;
    let run = solved.force_run()?;
    let k = app.step();
    let f = match run.steps.get(k)? {
        Ok(f) => f,
        Err(e) => return Some(Err(e.to_string())),
    };
    let sys = solved.mechanism.system();
    let scalar = |x: f64| [None, None, Some(x)];
    let mut rows: Vec<ForceRow> = Vec::new();
    for (d, e) in sys.drivers.iter().zip(&f.efforts) {
        let what = if d.is_angle() { "torque" } else { "force" };
        rows.push((format!("driver {} {what}", d.name), scalar(*e)));
    }
    for ((j, b), r) in run.reactions.iter().zip(&f.reactions) {
        rows.push((
            format!("pin {j} on {b}"),
            [Some(r.x), Some(r.y), Some(r.length())],
        ));
    }
    for (s, t) in (solved.mechanism.dynamics().iter())
        .flat_map(|d| &d.springs)
        .zip(&f.springs)
    {
        rows.push((format!("spring {} tension", s.id), scalar(*t)));
    }
    if let Some(ma) = f.mechanical_advantage {
        rows.push(("mechanical advantage".into(), scalar(ma)));
    }
    rows.push(("power in".into(), scalar(f.input_power)));
    rows.push(("kinetic energy".into(), scalar(f.kinetic_energy)));
    Some(Ok(rows))
}

/// For each four-bar loop: its Grashof class and its transmission angle μ at the step on show,
/// with the least and greatest over the run (a designer's first check of a linkage).
pub(super) fn four_bar_lines(app: &NbarApp) -> Vec<String> {
    let Some(solved) = app.current() else {
        return Vec::new();
    };
    let sys = solved.mechanism.system();
    let now = &solved.run.states[app.step()];
    sys.four_bars()
        .into_iter()
        .map(|fb| {
            let mu = |s: &nbar_solver::State| fb.transmission_angle(s).to_degrees();
            let (lo, hi) = solved
                .run
                .states
                .iter()
                .map(mu)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(x), hi.max(x))
                });
            format!(
                "Loop {} is a {} four-bar; transmission angle μ = {:.2}° (over the run {:.2}°–{:.2}°)",
                sys.loops[fb.loop_index].name,
                fb.class,
                mu(now),
                lo,
                hi
            )
        })
        .collect()
}

/// One row of the table: a term of a loop and its vector's values.
struct Row {
    lp: usize,
    vector: usize,
    sign: f64,
    /// r, θ (°), v, ω, a, α.
    values: [f64; 6],
}

/// The table's rows at the step on show, seen from the frame on show.
fn rows(app: &NbarApp) -> Vec<Row> {
    let Some(solved) = app.current() else {
        return Vec::new();
    };
    let state = app.seen(&solved.run.states[app.step()]);
    let sys = solved.mechanism.system();
    sys.loops
        .iter()
        .enumerate()
        .flat_map(|(lp, l)| l.terms.iter().map(move |t| (lp, t)))
        .map(|(lp, t)| {
            let s = state.vectors[t.vector];
            Row {
                lp,
                vector: t.vector.0,
                sign: t.sign,
                values: [s.r, s.theta.to_degrees(), s.v, s.omega, s.a, s.alpha],
            }
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::super::command::Command;
    use super::super::super::settings::Session;
    use super::*;

    /// Seen from the coupler L3, the table shows L3 at rest (θ, ω, α of 0) and the real ground
    /// turning: the table follows the frame on show.
    #[test]
    fn the_table_follows_the_inversion() {
        let mut app = NbarApp::with_session(Session::default());
        app.execute(Command::Seek(30));
        let real = rows(&app);
        app.execute(Command::SeeFrom(Some("L3".into())));
        let seen = rows(&app);
        let sys = &app.current().unwrap().mechanism.system();
        let name = |r: &Row| sys.vectors[r.vector].name.clone();
        let l3 = seen.iter().find(|r| name(r) == "L3").unwrap();
        assert!(l3.values[1].abs() < 1e-9 && l3.values[3].abs() < 1e-12 && l3.values[5].abs() < 1e-12);
        let real_l3 = real.iter().find(|r| name(r) == "L3").unwrap();
        assert!(real_l3.values[3].abs() > 1e-3, "it turns in the real frame");
        assert_eq!(
            l3.values[0], real_l3.values[0],
            "lengths do not change with the frame"
        );
    }

    /// With dynamics, the force table at the step on show holds the driver's torque, every pin's
    /// force on each body (its magnitude that of its components) and the power, equal to the
    /// solver's at that state; without, there is none.
    #[test]
    fn the_force_table_follows_the_step() {
        let mut app = NbarApp::with_session(Session::default());
        assert!(force_rows(&app).is_none(), "no dynamics, no table");
        let text = super::super::super::examples::example("Four-bar lifting a weight (forces)").unwrap();
        let sketch = super::super::super::examples::sketch_of(text).unwrap();
        app.execute(Command::Open {
            sketch: Box::new(sketch),
            path: None,
            label: "weight".into(),
        });
        app.execute(Command::Seek(40));
        let rows = force_rows(&app).unwrap().unwrap();
        let solved = app.current().unwrap();
        let (m, k) = (&solved.mechanism, app.step());
        let plan = m.force_plan(true).unwrap();
        let mut f = nbar_solver::forces::Forces::default();
        plan.solve_checked(m.system(), &solved.run.states[k], solved.run.times[k], &mut f)
            .unwrap();
        assert_eq!(
            rows[0],
            ("driver L2 torque".to_string(), [None, None, Some(f.efforts[0])])
        );
        let names = plan.reaction_names(m.system());
        for ((j, b), r) in names.iter().zip(&f.reactions) {
            let row = rows
                .iter()
                .find(|(n, _)| *n == format!("pin {j} on {b}"))
                .unwrap();
            assert_eq!(row.1, [Some(r.force.x), Some(r.force.y), Some(r.force.length())]);
        }
        let power = rows.iter().find(|(n, _)| n == "power in").unwrap();
        assert_eq!(power.1[2], Some(f.input_power));
    }

    /// The default four-bar reads as a crank-rocker, with its transmission angle now and its range
    /// over the run, from the solver's four-bar classification.
    #[test]
    fn four_bar_loops_show_their_class_and_transmission_angle() {
        let app = NbarApp::with_session(Session::default());
        let lines = four_bar_lines(&app);
        assert_eq!(lines.len(), 1, "{lines:?}");
        let solved = app.current().unwrap();
        let fb = &solved.mechanism.system().four_bars()[0];
        let mu = |s: &nbar_solver::State| fb.transmission_angle(s).to_degrees();
        let mu0 = mu(&solved.run.states[0]);
        assert!(lines[0].contains("a crank-rocker four-bar"), "{}", lines[0]);
        assert!(lines[0].contains(&format!("μ = {mu0:.2}°")), "{}", lines[0]);
        let lo = solved.run.states.iter().map(mu).fold(f64::INFINITY, f64::min);
        let hi = solved.run.states.iter().map(mu).fold(f64::NEG_INFINITY, f64::max);
        assert!(lo <= mu0 && mu0 <= hi && hi - lo > 10.0, "{lo} {mu0} {hi}");
        assert!(
            lines[0].contains(&format!("over the run {lo:.2}°–{hi:.2}°")),
            "{}",
            lines[0]
        );
    }
}
