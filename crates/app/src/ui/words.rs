//! What the canvas says in words: its messages (why the sketch does not solve, in the sketcher's
//! words; the limit or change point passed; the status line; a hint on an empty canvas) and the
//! readout at its foot of what the pointer is over.

use eframe::egui;

use super::state::NbarApp;

/// What an empty canvas says.
pub const EMPTY_HINT: &str = "An empty sketch: J places joints, L draws links from joint to joint, G makes a joint a \
     ground pivot. Once the links close a loop with the ground the mechanism solves, its first link driven.";

/// Why a sketch does not solve, in the sketcher's words (tools, not the file's fields) where they
/// differ.
fn in_sketcher_words(e: &nbar_solver::Error) -> String {
    use nbar_solver::{Error, ModelError};
    match e {
        Error::Model(ModelError::NoGround) => {
            "nothing is fixed: make a joint a ground pivot with the Ground tool (G)".into()
        }
        Error::Model(ModelError::Disconnected(j)) => {
            format!("joint `{j}` is not connected to the ground: draw a link to it (L) or delete it (X)")
        }
        e => e.to_string(),
    }
}

impl NbarApp {
    /// What the pointer is over, for the readout at the canvas's foot: the world point, and the
    /// joint's position, |v| and |a| or the link's θ, ω and α there, in the frame on show.
    pub(super) fn readout(&self, rect: egui::Rect, pos: egui::Pos2) -> String {
        let w = self.settings.view.to_world(rect, pos);
        let mut text = format!("x = {:.4}, y = {:.4}", w.x, w.y);
        if let Some(j) = self.joint_at(rect, pos)
            && let Some(now) = self.joint_now(&j)
        {
            text += &format!("  ·  joint {j}: {now}");
        } else if let Some(l) = self.link_at(rect, pos)
            && let Some(now) = self.link_now(&l)
        {
            text += &format!("  ·  link {l}: {now}");
        }
        text
    }

    /// Joint `id`'s values at the step on show, in the frame on show: "(x, y), |v| = …, |a| = …";
    /// `None` when the sketch does not solve or has no such joint.
    pub(crate) fn joint_now(&self, id: &str) -> Option<String> {
        let (solved, state) = (self.current()?, self.state()?);
        let k = solved.mechanism.system().joint_index(id)?;
        let s = self.seen(state).joints[k];
        Some(format!(
            "({:.4}, {:.4}), |v| = {:.4}, |a| = {:.4}",
            s.p.x,
            s.p.y,
            s.v.length(),
            s.a.length()
        ))
    }

    /// Link `id`'s angle and rates at the step on show, in the frame on show: "θ = …°, ω = … rad/s,
    /// α = … rad/s²"; `None` when the sketch does not solve or has no such link.
    pub(crate) fn link_now(&self, id: &str) -> Option<String> {
        let (solved, state) = (self.current()?, self.state()?);
        let r = solved.mechanism.system().body(id)?.reference?;
        let v = self.seen(state).vectors[r];
        Some(format!(
            "θ = {:.3}°, ω = {:.4} rad/s, α = {:.4} rad/s²",
            v.theta.to_degrees(),
            v.omega,
            v.alpha
        ))
    }

    /// Free end `id`'s virtual vector at the step on show: "r = …, θ = …°, v = …, ω = … rad/s" (v = ṙ);
    /// `None` when the sketch does not solve or `id` is no free end.
    pub(crate) fn end_now(&self, id: &str) -> Option<String> {
        let (solved, state) = (self.current()?, self.state()?);
        let k = solved
            .mechanism
            .system()
            .vector_index(&nbar_solver::format::virtual_name(id))?;
        let v = self.seen(state).vectors[k];
        Some(format!(
            "r = {:.4}, θ = {:.3}°, v = {:.4}, ω = {:.4} rad/s",
            v.r,
            v.theta.to_degrees(),
            v.v,
            v.omega
        ))
    }

    /// The run's forces, when they are known at the step on show (the sketch solves and has
    /// dynamics, and the step is not at a dead centre): read from the run's forces, solved once.
    fn forces_now(&self) -> Option<std::rc::Rc<super::force_run::ForceRun>> {
        let run = self.current()?.force_run()?;
        run.at(self.step())?;
        Some(run)
    }

    /// Joint `id`'s pin forces at the step on show: "on L3 (x, y), on L2 (x, y)".
    pub(crate) fn joint_forces_now(&self, id: &str) -> Option<String> {
        let run = self.forces_now()?;
        let f = run.at(self.step())?;
        let parts: Vec<String> = (run.reactions.iter().zip(&f.reactions))
            .filter(|((j, _), _)| j == id)
            .map(|((_, b), r)| format!("on {b} ({:.4}, {:.4})", r.x, r.y))
            .collect();
        (!parts.is_empty()).then(|| format!("pin forces: {}", parts.join(", ")))
    }

    /// The effort of the driver of link or slider `id` at the step on show: "driver torque …".
    pub(crate) fn effort_now(&self, id: &str) -> Option<String> {
        let run = self.forces_now()?;
        let f = run.at(self.step())?;
        let sys = &self.current()?.mechanism.system();
        let k = (sys.drivers.iter()).position(|d| {
            let root = match d.target {
                nbar_solver::DriverTarget::Angle(a) => sys.angles[a].root,
                nbar_solver::DriverTarget::Length(l) | nbar_solver::DriverTarget::Path { length: l, .. } => {
                    sys.lengths[l].root
                }
            };
            sys.vectors[root].name == id
        })?;
        let what = if sys.drivers[k].is_angle() {
            "torque"
        } else {
            "force"
        };
        Some(format!("driver {what} {:.4}", f.efforts.get(k)?))
    }

    /// The readout at the canvas's foot, while the pointer is over it and not dragging.
    pub(super) fn show_readout(&self, ui: &mut egui::Ui, rect: egui::Rect, response: &egui::Response) {
        if let Some(pos) = response.hover_pos()
            && self.gesture.drag.is_none()
        {
            let text = self.readout(rect, pos);
            let strip = egui::Rect::from_min_max(
                egui::pos2(rect.left() + 8.0, rect.bottom() - 28.0),
                egui::pos2(rect.right() - 8.0, rect.bottom() - 4.0),
            );
            let mut child = ui.new_child(egui::UiBuilder::new().max_rect(strip));
            egui::Frame::new()
                .fill(ui.visuals().extreme_bg_color.gamma_multiply(0.92))
                .inner_margin(4.0)
                .corner_radius(4.0)
                .show(&mut child, |ui| {
                    ui.add(egui::Label::new(egui::RichText::new(text).monospace()).selectable(false));
                });
        }
    }

    /// The canvas's messages: why the sketch does not solve, the limit or change point the run
    /// passed last, and the status line.
    pub(super) fn message_lines(&self, ui: &egui::Ui, ink: egui::Color32) -> Vec<(String, egui::Color32)> {
        // Why it does not solve, or where the run stopped.
        let mut lines: Vec<(String, egui::Color32)> = Vec::new();
        if self.doc.sketch.joints.is_empty() {
            lines.push((EMPTY_HINT.into(), ink));
        } else if let Some(e) = &self.error {
            lines.push((
                format!("Not solvable: {}", in_sketcher_words(e)),
                ui.visuals().error_fg_color,
            ));
        } else if let Some(solved) = &self.solved
            && let Some((step, value, end)) = solved.run.limit_event_before(self.step())
        {
            let v = if solved.mechanism.first_driver_is_angle() {
                format!("{:.4}°", value.to_degrees())
            } else {
                format!("{value:.6}")
            };
            let what = if self.settings.run.reverse_at_limit {
                "reversed"
            } else {
                "stopped"
            };
            let why = match end {
                nbar_solver::SolveError::OutOfReach { end, .. } => {
                    format!(" The end {end} is at the edge of its workspace: beyond it, out of reach.")
                }
                nbar_solver::SolveError::PastPathEnd { end, .. } => {
                    format!(" The end {end} is at the end of its path of points.")
                }
                _ => String::new(),
            };
            lines.push((
                format!("Limit position at {v} (after step {step}): the driver {what} there.{why}"),
                ink,
            ));
        }
        if self.error.is_none()
            && let Some(solved) = &self.solved
            && let Some((step, value, taken)) = solved.run.change_point_before(self.step())
        {
            let v = if solved.mechanism.first_driver_is_angle() {
                format!("{:.4}°", value.to_degrees())
            } else {
                format!("{value:.6}")
            };
            let what = match taken {
                nbar_solver::AtChangePoint::Continue => {
                    "following the branch on which the velocities are continuous"
                }
                _ => "took the other branch (Play panel, At a change point: switch)",
            };
            lines.push((
                format!("Change point at {v} (before step {step}): two branches meet; {what}."),
                ink,
            ));
        }
        if !self.status.is_empty() {
            lines.push((self.status.clone(), ui.visuals().warn_fg_color));
        }
        lines
    }

    /// The canvas's messages (why it does not solve, a limit reached, a refused edit) as labels over
    /// the top-left corner.
    pub(super) fn messages(&self, ui: &mut egui::Ui, rect: egui::Rect, lines: Vec<(String, egui::Color32)>) {
        if lines.is_empty() {
            return;
        }
        let mut child = ui.new_child(egui::UiBuilder::new().max_rect(rect.shrink(8.0)));
        egui::Frame::new()
            .fill(ui.visuals().extreme_bg_color.gamma_multiply(0.92))
            .inner_margin(6.0)
            .corner_radius(4.0)
            .show(&mut child, |ui| {
                ui.set_max_width(rect.width() * 0.7);
                for (text, c) in lines {
                    // Not selectable: a message never takes a click meant for the canvas under it.
                    ui.add(
                        egui::Label::new(egui::RichText::new(text).color(c))
                            .wrap()
                            .selectable(false),
                    );
                }
            });
    }
}
