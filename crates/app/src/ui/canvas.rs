//! The mechanism canvas: the view transform (pan, zoom, fit), hit tests, snapping, and the paint
//! callback through which the egui window draws with the same [`Renderer`] as the off-screen PNGs.

use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;
use glam::DVec2;

use super::document::{self, Item};
use super::{Drag, Tool};
use crate::render::gpu::Renderer;
use crate::render::{Camera, Scene};

/// What the canvas shows: the world point at its centre and the zoom in points per world unit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct View {
    /// World point at the centre of the canvas.
    pub centre: [f64; 2],
    /// Points per world unit.
    pub zoom: f64,
}

impl Default for View {
    fn default() -> Self {
        View {
            centre: [3.0, 2.0],
            zoom: 40.0,
        }
    }
}

impl View {
    /// The world point under screen point `pos` of canvas `rect` (y up in the world).
    pub fn to_world(&self, rect: egui::Rect, pos: egui::Pos2) -> DVec2 {
        let c = rect.center();
        DVec2::new(
            self.centre[0] + (pos.x - c.x) as f64 / self.zoom,
            self.centre[1] - (pos.y - c.y) as f64 / self.zoom,
        )
    }

    /// The screen point of world point `p`.
    pub fn to_screen(&self, rect: egui::Rect, p: DVec2) -> egui::Pos2 {
        let c = rect.center();
        egui::pos2(
            c.x + ((p.x - self.centre[0]) * self.zoom) as f32,
            c.y - ((p.y - self.centre[1]) * self.zoom) as f32,
        )
    }

    /// The renderer's camera for `rect` at `pixels_per_point`.
    pub fn camera(&self, rect: egui::Rect, pixels_per_point: f32) -> Camera {
        let size = rect.size() * pixels_per_point;
        Camera {
            centre: DVec2::from(self.centre),
            scale: self.zoom * pixels_per_point as f64,
            size: [size.x.round().max(1.0) as u32, size.y.round().max(1.0) as u32],
        }
    }

    /// Zooms by `factor` keeping the world point under `pos` where it is.
    pub fn zoom_about(&mut self, rect: egui::Rect, pos: egui::Pos2, factor: f64) {
        let before = self.to_world(rect, pos);
        self.zoom = (self.zoom * factor).clamp(1e-6, 1e9);
        let after = self.to_world(rect, pos);
        self.centre[0] += before.x - after.x;
        self.centre[1] += before.y - after.y;
    }

    /// Shows the world box `bounds` whole in `rect`, with a 6 % margin and `reserve_right` points
    /// kept free for the colour bar.
    pub fn fit(&mut self, rect: egui::Rect, bounds: (DVec2, DVec2), reserve_right: f32) {
        let extent = bounds.1 - bounds.0;
        if !extent.is_finite() || extent.max_element() < 1e-9 {
            // Nothing (or one point) to fit: centre on it and keep the zoom.
            if bounds.0.is_finite() {
                self.centre = ((bounds.0 + bounds.1) * 0.5).into();
            }
            return;
        }
        let cam = crate::render::fit_camera(
            bounds,
            [rect.width().max(1.0) as u32, rect.height().max(1.0) as u32],
            0.06,
            reserve_right as f64,
        );
        if cam.scale.is_finite() && cam.scale > 0.0 && cam.centre.is_finite() {
            self.zoom = cam.scale;
            self.centre = cam.centre.into();
        }
    }

    /// A grid spacing of 1, 2 or 5 × 10ⁿ world units that is at least 24 points on screen.
    pub fn grid_step(&self) -> f64 {
        let min = 24.0 / self.zoom;
        let e = 10f64.powf(min.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * e)
            .find(|s| *s >= min)
            .unwrap_or(10.0 * e)
    }
}

/// Rounds `p` to the nearest grid point.
pub fn snap_to_grid(p: DVec2, step: f64) -> DVec2 {
    (p / step).round() * step
}

/// The distance from `p` to the segment a–b.
pub fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let t = if d.length_squared() > 0.0 {
        ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t - p).length()
}

/// Whether `p` is inside the triangle/convex polygon `corners` (any winding).
pub fn inside_polygon(p: DVec2, corners: &[DVec2]) -> bool {
    if corners.len() < 3 {
        return false;
    }
    let mut sign = 0.0f64;
    for k in 0..corners.len() {
        let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
        let c = (b - a).perp_dot(p - a);
        if c != 0.0 {
            if sign != 0.0 && c.signum() != sign {
                return false;
            }
            sign = c.signum();
        }
    }
    true
}

/// The paint callback: a prepared scene handed to the [`Renderer`] kept in egui_wgpu's callback
/// resources; `prepare` uploads into the view's slot, `paint` draws into egui's render pass, whose
/// viewport egui sets to the canvas rectangle.
pub struct CanvasCallback {
    /// The renderer's view slot (one per canvas on screen).
    pub slot: u64,
    /// What to draw.
    pub scene: Arc<Scene>,
    /// Through which camera (its size is the canvas in pixels).
    pub camera: Camera,
}

impl egui_wgpu::CallbackTrait for CanvasCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<Renderer>() {
            if self.slot == 0 {
                r.trim();
            }
            // A failure here (text shaping) leaves the previous picture; the app puts it in the
            // status line on its next frame.
            if let Err(e) = r.prepare(device, queue, self.slot, &self.scene, &self.camera) {
                r.note_failure(&e);
            }
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<Renderer>()
            && let Err(e) = r.paint(self.slot, pass)
        {
            r.note_failure(&e);
        }
    }
}

/// Puts `scene` on the canvas `rect` through the GPU renderer, as slot `slot`.
pub fn paint_scene(ui: &egui::Ui, rect: egui::Rect, slot: u64, scene: Arc<Scene>, camera: Camera) {
    ui.painter().add(egui_wgpu::Callback::new_paint_callback(
        rect,
        CanvasCallback { slot, scene, camera },
    ));
}

/// Pick radius of joints and links, in points.
const PICK: f32 = 9.0;

/// The colour bar's width on screen, points (as in the SVG/PNG layout).
const BAR_RESERVE: f32 = 90.0;

impl super::NbarApp {
    /// The nearest joint within the pick radius of screen point `pos`.
    pub(super) fn joint_at(&self, rect: egui::Rect, pos: egui::Pos2) -> Option<String> {
        let view = self.session.view;
        self.joint_positions()
            .into_iter()
            .map(|(id, p)| (id, view.to_screen(rect, p).distance(pos)))
            .filter(|(_, d)| *d <= PICK)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    /// The link under screen point `pos`: near a binary link's bar, or inside/near a plate.
    pub(super) fn link_at(&self, rect: egui::Rect, pos: egui::Pos2) -> Option<String> {
        let view = self.session.view;
        let joints = self.joint_positions();
        let at = |id: &str| joints.iter().find(|(j, _)| j == id).map(|(_, p)| *p);
        let w = view.to_world(rect, pos);
        let tol = PICK as f64 / view.zoom;
        let mut best: Option<(String, f64)> = None;
        for l in &self.doc.sketch.links {
            let pts: Vec<DVec2> = l.joints.iter().filter_map(|j| at(j)).collect();
            let mut d = f64::INFINITY;
            for k in 0..pts.len() {
                let next = pts[(k + 1) % pts.len()];
                if pts.len() == 2 && k == 1 {
                    break;
                }
                d = d.min(distance_to_segment(w, pts[k], next));
            }
            if pts.len() > 2 && inside_polygon(w, &pts) {
                d = 0.0;
            }
            if d <= tol && best.as_ref().is_none_or(|(_, b)| d < *b) {
                best = Some((l.id.clone(), d));
            }
        }
        best.map(|(id, _)| id)
    }

    /// Where a click at `pos` places a point: on a joint it snaps to, else on the grid (when on).
    pub(super) fn snapped(&self, rect: egui::Rect, pos: egui::Pos2) -> (DVec2, Option<String>) {
        if let Some(j) = self.joint_at(rect, pos)
            && let Some((_, p)) = self.joint_positions().into_iter().find(|(id, _)| *id == j)
        {
            return (p, Some(j));
        }
        let w = self.session.view.to_world(rect, pos);
        if self.session.grid_snap {
            (snap_to_grid(w, self.session.view.grid_step()), None)
        } else {
            (w, None)
        }
    }

    /// The canvas: input (tools, pan, zoom), then the picture and the overlays.
    pub(super) fn canvas(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "mechanism canvas"));
        self.canvas_rect = rect;
        if self.fit_pending && rect.width() > 1.0 {
            let reserve = if self.session.contour.on { BAR_RESERVE } else { 0.0 };
            let bounds = self.run_bounds();
            self.session.view.fit(rect, bounds, reserve);
            self.fit_pending = false;
        }
        self.handle_input(ui, rect, &response);
        let theme_bg = if self.session.dark {
            crate::render::Theme::Dark.background()
        } else {
            crate::render::Theme::Light.background()
        };
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, colour(theme_bg));
        self.paint_grid(&painter, rect);
        let scene = match &self.scene {
            Some(s) => s.clone(),
            None => {
                let s = Arc::new(self.build_scene());
                self.scene = Some(s.clone());
                s
            }
        };
        if self.gpu {
            let ppp = ui.ctx().pixels_per_point();
            let camera = self.session.view.camera(rect, ppp);
            if !Renderer::DRAWS_TEXT {
                // This build's renderer draws no text: the labels go over the canvas through egui.
                for l in crate::render::gpu::labels(&scene, &camera) {
                    painter.text(
                        rect.min + egui::vec2(l.at.x as f32, l.at.y as f32) / ppp,
                        egui::Align2::LEFT_TOP,
                        l.text,
                        egui::FontId::proportional(l.size / ppp),
                        colour(l.colour),
                    );
                }
            }
            paint_scene(ui, rect, 0, scene, camera);
        } else {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "No GPU renderer: start with the wgpu backend (on a machine without a GPU install Mesa's lavapipe)",
                egui::FontId::proportional(14.0),
                ui.visuals().error_fg_color,
            );
        }
        let lines = self.paint_overlays(ui, &painter, rect, &response);
        self.messages(ui, rect, lines);
    }

    fn handle_input(&mut self, ui: &egui::Ui, rect: egui::Rect, response: &egui::Response) {
        // Zoom with the wheel (or pinch) about the pointer.
        if response.hovered() {
            let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            if let Some(pos) = response.hover_pos() {
                let factor = zoom as f64 * (scroll as f64 / 200.0).exp();
                if (factor - 1.0).abs() > 1e-6 {
                    self.session.view.zoom_about(rect, pos, factor);
                }
            }
        }
        let secondary = ui.input(|i| i.pointer.secondary_down() || i.pointer.middle_down());
        if response.dragged() && secondary {
            self.pan(rect, response.drag_delta());
            return;
        }
        let Some(pos) = response.interact_pointer_pos().or(response.hover_pos()) else {
            return;
        };
        if response.drag_started_by(egui::PointerButton::Primary) {
            let press = ui.input(|i| i.pointer.press_origin()).unwrap_or(pos);
            let on_joint = self.joint_at(rect, press);
            self.drag = match (self.tool, on_joint) {
                (Tool::Select, Some(j)) => {
                    if self.session.ground.is_some() {
                        self.status = "switch the view back to the real ground to reshape the sketch".into();
                        None
                    } else {
                        self.selection = Some(Item::Joint(j.clone()));
                        Some(Drag::Joint(j))
                    }
                }
                (Tool::Link, Some(j)) => Some(Drag::Link(j)),
                (Tool::Link, None) => {
                    // Start a link from a new joint placed where the drag began.
                    let (p, _) = self.snapped(rect, press);
                    let mut id = String::new();
                    self.apply("add joint", None, |s| {
                        id = document::add_joint(s, p);
                        Ok(())
                    });
                    Some(Drag::Link(id))
                }
                _ => Some(Drag::Pan),
            };
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            match self.drag.clone() {
                Some(Drag::Joint(j)) => {
                    let (mut p, _) = self.snapped(rect, pos);
                    if self.joint_at(rect, pos).is_some_and(|o| o != j) || !self.session.grid_snap {
                        p = self.session.view.to_world(rect, pos);
                    }
                    let key = format!("drag {j}");
                    self.apply(&format!("move {j}"), Some(&key), |s| {
                        document::move_joint(s, &j, p)
                    });
                }
                Some(Drag::Pan) => self.pan(rect, response.drag_delta()),
                _ => {}
            }
        }
        if response.drag_stopped() {
            if let Some(Drag::Link(from)) = self.drag.clone() {
                let (p, target) = self.snapped(rect, pos);
                self.apply("add link", None, |s| {
                    let to = match target {
                        Some(t) => t,
                        None => document::add_joint(s, p),
                    };
                    document::add_link(s, &from, &to).map(|_| ())
                });
            }
            self.doc.end_merge();
            self.drag = None;
        }
        if response.clicked() {
            self.click(rect, pos);
        }
    }

    fn pan(&mut self, _rect: egui::Rect, delta: egui::Vec2) {
        let v = &mut self.session.view;
        v.centre[0] -= delta.x as f64 / v.zoom;
        v.centre[1] += delta.y as f64 / v.zoom;
    }

    /// A click with the current tool.
    pub(super) fn click(&mut self, rect: egui::Rect, pos: egui::Pos2) {
        let joint = self.joint_at(rect, pos);
        let link = if joint.is_none() {
            self.link_at(rect, pos)
        } else {
            None
        };
        match self.tool {
            Tool::Select => {
                self.selection = joint.map(Item::Joint).or(link.map(Item::Link));
            }
            Tool::Joint => match joint {
                Some(j) => self.selection = Some(Item::Joint(j)),
                None => {
                    let (p, _) = self.snapped(rect, pos);
                    let mut id = String::new();
                    self.apply("add joint", None, |s| {
                        id = document::add_joint(s, p);
                        Ok(())
                    });
                    self.selection = Some(Item::Joint(id));
                }
            },
            Tool::Ground => {
                if let Some(j) = joint {
                    let now = self.doc.sketch.joints.iter().any(|x| x.id == j && x.ground);
                    self.apply(if now { "free joint" } else { "ground joint" }, None, |s| {
                        document::set_ground(s, &j, !now)
                    });
                    self.selection = Some(Item::Joint(j));
                }
            }
            Tool::Slider => {
                if let Some(l) = link {
                    let mut id = String::new();
                    self.apply("make slider", None, |s| {
                        id = document::make_slider(s, &l)?;
                        Ok(())
                    });
                    if !id.is_empty() {
                        self.selection = Some(Item::Slider(id));
                    }
                }
            }
            Tool::Plate => {
                if let Some(j) = joint {
                    if !self.plate_pick.contains(&j) {
                        self.plate_pick.push(j);
                    }
                    if let [a, b, c] = self.plate_pick.as_slice() {
                        let picks = [a.clone(), b.clone(), c.clone()];
                        let mut id = String::new();
                        self.apply("make plate", None, |s| {
                            id = document::make_plate(s, [&picks[0], &picks[1], &picks[2]])?;
                            Ok(())
                        });
                        self.plate_pick.clear();
                        if !id.is_empty() {
                            self.selection = Some(Item::Link(id));
                        }
                    }
                }
            }
            Tool::Trace => self.toggle_trace(rect, pos, joint, link),
            Tool::Delete => {
                if let Some(item) = joint.map(Item::Joint).or(link.map(Item::Link)) {
                    self.apply("delete", None, |s| document::delete(s, &item));
                    self.selection = None;
                }
            }
            Tool::Link => {}
        }
    }

    fn toggle_trace(
        &mut self,
        rect: egui::Rect,
        pos: egui::Pos2,
        joint: Option<String>,
        link: Option<String>,
    ) {
        let spec = if let Some(j) = joint {
            super::TraceSpec::Joint(j)
        } else if let (Some(l), Some(solved), Some(state)) = (link, &self.solved, self.state()) {
            let Some(body) = solved.mechanism.system.body(&l) else {
                return;
            };
            let seen = self.seen(state);
            let w = self.session.view.to_world(rect, pos);
            let local = body.local(&solved.mechanism.system, &seen, w);
            super::TraceSpec::OnLink(l, local.into())
        } else {
            return;
        };
        let traces = &mut self.session.traces;
        let same = |t: &super::TraceSpec| match (t, &spec) {
            (super::TraceSpec::Joint(a), super::TraceSpec::Joint(b)) => a == b,
            _ => false,
        };
        if let Some(k) = traces.iter().position(same) {
            traces.remove(k);
        } else {
            traces.push(spec);
        }
        self.scene = None;
    }

    fn paint_grid(&self, painter: &egui::Painter, rect: egui::Rect) {
        if !self.session.grid_snap {
            return;
        }
        let view = self.session.view;
        let step = view.grid_step();
        let lo = view.to_world(rect, rect.left_bottom());
        let hi = view.to_world(rect, rect.right_top());
        let mut c = if self.session.dark {
            egui::Color32::from_gray(48)
        } else {
            egui::Color32::from_gray(232)
        };
        let n = ((hi.x - lo.x) / step).ceil() as i64 + ((hi.y - lo.y) / step).ceil() as i64;
        if n > 400 {
            return;
        }
        let mut x = (lo.x / step).floor() * step;
        while x <= hi.x {
            let s = view.to_screen(rect, DVec2::new(x, 0.0)).x;
            c = if x.abs() < step * 0.5 {
                c.gamma_multiply(1.0)
            } else {
                c
            };
            painter.line_segment(
                [egui::pos2(s, rect.top()), egui::pos2(s, rect.bottom())],
                (1.0, c),
            );
            x += step;
        }
        let mut y = (lo.y / step).floor() * step;
        while y <= hi.y {
            let s = view.to_screen(rect, DVec2::new(0.0, y)).y;
            painter.line_segment(
                [egui::pos2(rect.left(), s), egui::pos2(rect.right(), s)],
                (1.0, c),
            );
            y += step;
        }
    }

    fn paint_overlays(
        &self,
        ui: &egui::Ui,
        painter: &egui::Painter,
        rect: egui::Rect,
        response: &egui::Response,
    ) -> Vec<(String, egui::Color32)> {
        let view = self.session.view;
        let joints = self.joint_positions();
        let at = |id: &str| {
            joints
                .iter()
                .find(|(j, _)| j == id)
                .map(|(_, p)| view.to_screen(rect, *p))
        };
        let accent = ui.visuals().selection.bg_fill;
        let ink = if self.session.dark {
            egui::Color32::from_gray(220)
        } else {
            egui::Color32::from_gray(40)
        };
        // Joint names.
        for (id, p) in &joints {
            let s = view.to_screen(rect, *p);
            painter.text(
                s + egui::vec2(7.0, -7.0),
                egui::Align2::LEFT_BOTTOM,
                id,
                egui::FontId::proportional(11.0),
                ink.gamma_multiply(0.8),
            );
        }
        // Selection.
        match &self.selection {
            Some(Item::Joint(j)) => {
                if let Some(s) = at(j) {
                    painter.circle_stroke(s, 8.0, (2.0, accent));
                }
            }
            Some(Item::Link(l)) => {
                if let Some(link) = self.doc.sketch.links.iter().find(|x| x.id == *l) {
                    let pts: Vec<egui::Pos2> = link.joints.iter().filter_map(|j| at(j)).collect();
                    for k in 0..pts.len() {
                        painter.line_segment([pts[k], pts[(k + 1) % pts.len()]], (3.0, accent));
                    }
                }
            }
            Some(Item::Slider(x)) => {
                if let Some(sl) = self.doc.sketch.sliders.iter().find(|s| s.id == *x)
                    && let Some(s) = at(&sl.joint)
                {
                    painter.rect_stroke(
                        egui::Rect::from_center_size(s, egui::vec2(18.0, 18.0)),
                        2.0,
                        (2.0, accent),
                        egui::StrokeKind::Outside,
                    );
                }
            }
            None => {}
        }
        for j in &self.plate_pick {
            if let Some(s) = at(j) {
                painter.circle_stroke(s, 10.0, (2.0, egui::Color32::from_rgb(230, 140, 20)));
            }
        }
        // Snap feedback and the link being drawn.
        if let Some(pos) = response.hover_pos()
            && matches!(self.tool, Tool::Joint | Tool::Link)
        {
            let (p, target) = self.snapped(rect, pos);
            let s = view.to_screen(rect, p);
            if target.is_some() {
                painter.circle_stroke(s, 11.0, (2.0, egui::Color32::from_rgb(40, 170, 90)));
            } else {
                painter.circle_stroke(s, 4.0, (1.5, accent));
            }
            if let Some(Drag::Link(from)) = &self.drag
                && let Some(a) = at(from)
            {
                painter.line_segment([a, s], (2.0, accent));
            }
        }
        // Why it does not solve, or where the run stopped.
        let mut lines: Vec<(String, egui::Color32)> = Vec::new();
        if let Some(e) = &self.error {
            lines.push((format!("Not solvable: {e}"), ui.visuals().error_fg_color));
            if self.solved.is_some() {
                lines.push((
                    "Showing the sketch as drawn; the values shown are from the last sketch that solved."
                        .into(),
                    ink,
                ));
            }
        } else if let Some(solved) = &self.solved
            && let Some((step, value)) = solved.run.limit_before(self.step())
        {
            let v = if solved.mechanism.first_driver_is_angle() {
                format!("{:.4}°", value.to_degrees())
            } else {
                format!("{value:.6}")
            };
            let what = if self.session.run.reverse_at_limit {
                "reversed"
            } else {
                "stopped"
            };
            lines.push((
                format!("Limit position at {v} (after step {step}): the driver {what} there."),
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
    fn messages(&self, ui: &mut egui::Ui, rect: egui::Rect, lines: Vec<(String, egui::Color32)>) {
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
                    ui.add(egui::Label::new(egui::RichText::new(text).color(c)).wrap());
                }
            });
    }
}

fn colour(c: crate::render::scene::Rgba) -> egui::Color32 {
    let to8 = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    egui::Color32::from_rgba_unmultiplied(to8(c[0]), to8(c[1]), to8(c[2]), to8(c[3]))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn view_round_trips_and_zooms_about_the_pointer() {
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(400.0, 300.0));
        let mut v = View::default();
        let p = egui::pos2(123.0, 77.0);
        let w = v.to_world(rect, p);
        let back = v.to_screen(rect, w);
        assert!((back - p).length() < 1e-3);
        v.zoom_about(rect, p, 2.5);
        assert!((v.to_world(rect, p) - w).length() < 1e-9);
        assert_eq!(View { zoom: 40.0, ..v }.grid_step(), 1.0);
    }

    #[test]
    fn hit_tests() {
        let (a, b) = (DVec2::ZERO, DVec2::new(2.0, 0.0));
        assert!((distance_to_segment(DVec2::new(1.0, 0.5), a, b) - 0.5).abs() < 1e-15);
        assert!((distance_to_segment(DVec2::new(3.0, 0.0), a, b) - 1.0).abs() < 1e-15);
        let tri = [DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0)];
        assert!(inside_polygon(DVec2::splat(0.2), &tri));
        assert!(!inside_polygon(DVec2::splat(0.8), &tri));
        assert_eq!(snap_to_grid(DVec2::new(1.26, -0.74), 0.5), DVec2::new(1.5, -0.5));
    }
}
