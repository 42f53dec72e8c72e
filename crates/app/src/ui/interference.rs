//! The sketcher's interference layer (View → Interference): the clearances over the run, found
//! once per build; on the canvas, at the step on show, the closest approach of the tightest pair
//! (a line between its closest points, with the clearance) and a red ring where shapes overlap; and
//! the layers under which the fewest pairs touch, set as one undoable edit.

use std::rc::Rc;

use nbar_solver::interference::{Build, Run, clearances, suggest_layers};

use super::command::{Command, Edit};
use super::state::{Interference, NbarApp};

impl NbarApp {
    /// The clearances over the current run (found once per build); `None` without a run or when
    /// the shapes are bad (the status line says why).
    pub(crate) fn interference(&self) -> Option<Rc<Interference>> {
        let solved = self.current()?;
        if let Some(i) = self
            .interference
            .borrow()
            .as_ref()
            .filter(|i| i.generation == self.generation)
        {
            return Some(Rc::clone(i));
        }
        let m = &solved.mechanism;
        let build = Build::new(m, self.doc.sketch.shapes.as_deref()).ok()?;
        let run = Run {
            states: &solved.run.states,
            inputs: &solved.run.inputs,
        };
        let found = clearances(m, &build, run);
        let i = Rc::new(Interference {
            generation: self.generation,
            build,
            found,
        });
        *self.interference.borrow_mut() = Some(Rc::clone(&i));
        Some(i)
    }

    /// The interference layer's summary (the View menu shows it): how many pairs touch over the
    /// run, or the tightest; `None` with the layer off.
    pub fn interference_summary(&self) -> Option<String> {
        if !self.settings.interference {
            return None;
        }
        let m = &self.current()?.mechanism;
        let Some(i) = self.interference() else {
            let why = (self.current())
                .and_then(|s| Build::new(&s.mechanism, self.doc.sketch.shapes.as_deref()).err())
                .map_or("no run".to_string(), |e| e.to_string());
            return Some(format!("interference: {why}"));
        };
        let touching = i.found.iter().filter(|c| c.contact.is_some()).count();
        let tightest = i
            .found
            .iter()
            .min_by(|a, b| a.least.clearance.total_cmp(&b.least.clearance));
        Some(match (touching, tightest) {
            (_, None) => "interference: no pairs to check".into(),
            (0, Some(c)) => format!(
                "interference: {} pairs keep clear over the run (least {:.4}, {} – {})",
                i.found.len(),
                c.least.clearance,
                i.build.name(m, c.pair.0),
                i.build.name(m, c.pair.1)
            ),
            (n, _) => format!("interference: {n} of {} pairs touch over the run", i.found.len()),
        })
    }

    /// Puts the links on the layers under which the fewest pairs touch (one undoable edit), and
    /// says what is left.
    pub(crate) fn suggest_layers(&mut self) {
        let Some(solved) = self.current() else {
            self.status = "suggest layers: the sketch does not run".into();
            return;
        };
        let m = &solved.mechanism;
        let build = match Build::new(m, self.doc.sketch.shapes.as_deref()) {
            Ok(b) => b,
            Err(e) => {
                self.status = format!("suggest layers: {e}");
                return;
            }
        };
        let run = Run {
            states: &solved.run.states,
            inputs: &solved.run.inputs,
        };
        let s = suggest_layers(m, &build, run);
        let layers: Vec<(String, u32)> = (build.links.iter().zip(&s.layers))
            .map(|(l, &layer)| (build.bodies[l.body].name.clone(), layer))
            .collect();
        self.execute(Command::edit(Edit::SetLayers { layers }));
        self.status = match s.remaining {
            0 => "layers set: nothing touches over the run".into(),
            n => format!("layers set: {n} pairs still touch (no layers keep them apart)"),
        };
    }

    /// Paints the layer: at the step on show, the tightest pair's closest approach and a ring where
    /// shapes overlap.
    pub(super) fn paint_interference(&self, painter: &eframe::egui::Painter, rect: eframe::egui::Rect) {
        use eframe::egui;
        if !self.settings.interference {
            return;
        }
        let (Some(i), Some(state)) = (self.interference(), self.state()) else {
            return;
        };
        let shown = self.seen(state);
        let view = self.settings.view;
        let mut scratch = [Vec::new(), Vec::new()];
        let now: Vec<_> = (i.found.iter())
            .map(|c| (c, i.build.clearance(c.pair, &shown, &mut scratch)))
            .collect();
        let red = egui::Color32::from_rgb(220, 30, 30);
        for (_, (_, p, _)) in now.iter().filter(|(_, (d, ..))| *d <= 0.0) {
            painter.circle_stroke(view.to_screen(rect, *p), 9.0, (2.5, red));
        }
        if let Some((_, (d, p, q))) = now
            .iter()
            .filter(|(_, (d, ..))| *d > 0.0)
            .min_by(|a, b| a.1.0.total_cmp(&b.1.0))
        {
            let (a, b) = (view.to_screen(rect, *p), view.to_screen(rect, *q));
            let ink = egui::Color32::from_rgb(230, 120, 0);
            painter.line_segment([a, b], (1.5, ink));
            painter.text(
                a.lerp(b, 0.5) + egui::vec2(6.0, -6.0),
                egui::Align2::LEFT_BOTTOM,
                format!("{d:.3}"),
                egui::FontId::proportional(12.0),
                ink,
            );
        }
    }
}
