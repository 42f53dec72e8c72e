//! The mechanism canvas: the pointer's gestures (turned into commands), the picture through the paint
//! callback by which the egui window draws with the same [`Renderer`] as the off-screen PNGs, and
//! the overlays (names, selection, snapping, messages).

use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;
use glam::DVec2;

use super::command::{Command, Edit, LinkEnd};
use super::document::Item;
use super::settings::{Tool, TraceSpec};
use super::state::{Drag, NbarApp};
use super::view::{distance_to_segment, inside_polygon, snap_to_grid};
use crate::render::gpu::Renderer;
use crate::render::{Camera, ColourBar, Scene};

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

impl NbarApp {
    /// The radius within which a point picks a joint, in points: what is drawn (the pin with its
    /// outline, as the scene on show sizes it) and never less than [`PICK`].
    fn joint_pick_radius(&self) -> f32 {
        let pin = match &self.scene {
            Some((_, scene)) => scene.pins.first().map_or(0.0, |p| p.radius),
            None => 0.0,
        };
        PICK.max((pin * self.settings.view.zoom) as f32 + 2.0)
    }

    /// The nearest joint within the pick radius of screen point `pos`.
    pub(super) fn joint_at(&self, rect: egui::Rect, pos: egui::Pos2) -> Option<String> {
        let view = self.settings.view;
        let pick = self.joint_pick_radius();
        self.joint_positions()
            .into_iter()
            .map(|(id, p)| (id, view.to_screen(rect, p).distance(pos)))
            .filter(|(_, d)| *d <= pick)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    /// The link under screen point `pos`: near a binary link's bar, or inside/near a plate.
    pub(super) fn link_at(&self, rect: egui::Rect, pos: egui::Pos2) -> Option<String> {
        let view = self.settings.view;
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
        let w = self.settings.view.to_world(rect, pos);
        if !self.settings.grid_snap {
            return (w, None);
        }
        let p = snap_to_grid(w, self.settings.view.grid_step());
        // A grid point taken by a joint is that joint: a new joint never lands on another.
        let taken = self
            .joint_positions()
            .into_iter()
            .find(|(_, q)| (*q - p).length() <= 1e-9 * self.settings.view.grid_step());
        match taken {
            Some((id, q)) => (q, Some(id)),
            None => (p, None),
        }
    }

    /// The canvas: input (tools, pan, zoom) pushed as commands, then the picture (the cached scene
    /// unless what it shows changed) and the overlays.
    pub(super) fn canvas(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "mechanism canvas"));
        self.gesture.canvas_rect = rect;
        if self.gesture.fit_pending && rect.width() > 1.0 {
            let reserve = if self.settings.contour.on {
                let ppp = ui.ctx().pixels_per_point();
                let camera = self.settings.view.camera(rect, ppp);
                (ColourBar::reserve(camera.size) / f64::from(ppp)) as f32
            } else {
                0.0
            };
            let bounds = self.run_bounds();
            self.settings.view.fit(rect, bounds, reserve);
            self.gesture.fit_pending = false;
        }
        self.handle_input(ui, rect, &response);
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, colour(self.settings.theme().background()));
        self.paint_grid(&painter, rect);
        let key = self.scene_key();
        let scene = match &self.scene {
            Some((k, s)) if *k == key => s.clone(),
            _ => {
                let s = Arc::new(self.build_scene());
                self.scene = Some((key, s.clone()));
                s
            }
        };
        if self.gpu.renderer {
            let ppp = ui.ctx().pixels_per_point();
            let camera = self.settings.view.camera(rect, ppp);
            let labels = if Renderer::DRAWS_TEXT {
                Vec::new()
            } else {
                crate::render::gpu::labels(&scene, &camera)
            };
            paint_scene(ui, rect, 0, scene.clone(), camera);
            // This build's renderer draws no text: the labels go over the picture through egui.
            paint_labels(&painter, rect, &labels, ppp);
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
        self.paint_synthesis(&painter, rect);
        self.paint_interference(&painter, rect);
        self.paint_kennedy(&painter, rect, &response, &scene);
        self.messages(ui, rect, lines);
        self.show_readout(ui, rect, &response);
    }

    /// The pointer's gestures as commands: zoom, pan, dragging joints, drawing links, clicks.
    fn handle_input(&mut self, ui: &egui::Ui, rect: egui::Rect, response: &egui::Response) {
        // Zoom with the wheel (or pinch) about the pointer.
        if response.hovered() {
            let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            if let Some(pos) = response.hover_pos() {
                let factor = zoom as f64 * (scroll as f64 / 200.0).exp();
                if (factor - 1.0).abs() > 1e-6 {
                    let mut view = self.settings.view;
                    view.zoom_about(rect, pos, factor);
                    self.push(Command::View(view));
                }
            }
        }
        let secondary = ui.input(|i| i.pointer.secondary_down() || i.pointer.middle_down());
        if response.dragged() && secondary {
            self.pan(response.drag_delta());
            return;
        }
        let Some(pos) = response.interact_pointer_pos().or(response.hover_pos()) else {
            return;
        };
        if response.drag_started_by(egui::PointerButton::Primary) {
            let press = ui.input(|i| i.pointer.press_origin()).unwrap_or(pos);
            self.gesture.drag = self.drag_from(rect, press);
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            match self.gesture.drag.clone() {
                Some(Drag::Joint(j)) => {
                    let (mut p, _) = self.snapped(rect, pos);
                    if self.joint_at(rect, pos).is_some_and(|o| o != j) || !self.settings.grid_snap {
                        p = self.settings.view.to_world(rect, pos);
                    }
                    let key = format!("drag {j}");
                    self.push(Command::merged(Edit::MoveJoint { id: j, to: p }, key));
                }
                Some(Drag::Pan) => self.pan(response.drag_delta()),
                Some(Drag::Target(k)) => {
                    let at = self.settings.view.to_world(rect, pos);
                    self.push(Command::Synthesis(
                        super::synthesis::SynthesisCommand::MoveTarget(k, at),
                    ));
                }
                _ => {}
            }
        }
        if response.drag_stopped() {
            if let Some(Drag::Link(from)) = self.gesture.drag.take() {
                let (p, target) = self.snapped(rect, pos);
                let to = target.map_or(LinkEnd::New(p), LinkEnd::Joint);
                if from != to {
                    self.push(Command::edit(Edit::AddLink { from, to }));
                }
            }
            self.push(Command::EndMerge);
            self.gesture.drag = None;
        }
        if response.clicked() {
            self.click(rect, pos);
        }
    }

    /// What a primary drag starting at `press` does with the current tool.
    fn drag_from(&mut self, rect: egui::Rect, press: egui::Pos2) -> Option<Drag> {
        if let Some(k) = self.target_at(rect, press) {
            return Some(Drag::Target(k));
        }
        match (self.tool, self.joint_at(rect, press)) {
            (Tool::Select, Some(j)) => {
                if self.settings.ground.is_some() {
                    self.status = "switch the view back to the real ground to reshape the sketch".into();
                    None
                } else {
                    self.push(Command::Select(Some(Item::Joint(j.clone()))));
                    Some(Drag::Joint(j))
                }
            }
            (Tool::Link, Some(j)) => Some(Drag::Link(LinkEnd::Joint(j))),
            // A link from a new joint placed where the drag began.
            (Tool::Link, None) => Some(Drag::Link(match self.snapped(rect, press) {
                (_, Some(j)) => LinkEnd::Joint(j),
                (p, None) => LinkEnd::New(p),
            })),
            _ => Some(Drag::Pan),
        }
    }

    fn pan(&mut self, delta: egui::Vec2) {
        let mut v = self.settings.view;
        v.centre[0] -= delta.x as f64 / v.zoom;
        v.centre[1] += delta.y as f64 / v.zoom;
        self.push(Command::View(v));
    }

    /// A click with the current tool.
    pub(super) fn click(&mut self, rect: egui::Rect, pos: egui::Pos2) {
        if let Some(k) = self.dyad_at(rect, pos) {
            self.push(Command::Synthesis(super::synthesis::SynthesisCommand::PickDyad(
                k,
            )));
            return;
        }
        if self.synthesis.open && self.synthesis.form.placing {
            let at = self.settings.view.to_world(rect, pos);
            self.push(Command::Synthesis(super::synthesis::SynthesisCommand::AddTarget(
                at,
            )));
            return;
        }
        let joint = self.joint_at(rect, pos);
        let link = if joint.is_none() {
            self.link_at(rect, pos)
        } else {
            None
        };
        let command = match self.tool {
            Tool::Select => Command::Select(joint.map(Item::Joint).or(link.map(Item::Link))),
            Tool::Joint => match self.snapped(rect, pos) {
                (_, Some(j)) => Command::Select(Some(Item::Joint(j))),
                (at, None) => Command::edit(Edit::AddJoint { at }),
            },
            Tool::Ground => {
                let Some(j) = joint else { return };
                let now = self.doc.sketch.joints.iter().any(|x| x.id == j && x.ground);
                self.push(Command::edit(Edit::SetGround {
                    id: j.clone(),
                    ground: !now,
                }));
                Command::Select(Some(Item::Joint(j)))
            }
            Tool::Slider => match link {
                Some(l) => Command::edit(Edit::MakeSlider { link: l }),
                None => return,
            },
            Tool::Plate => match joint {
                Some(j) => Command::PickForPlate(j),
                None => return,
            },
            Tool::Trace => match self.trace_at(rect, pos, joint, link) {
                Some(spec) => {
                    let mut s = self.settings.clone();
                    s.traces = self.traces_toggled(spec);
                    Command::Settings(Box::new(s))
                }
                None => return,
            },
            Tool::Delete => match joint.map(Item::Joint).or(link.map(Item::Link)) {
                Some(item) => Command::edit(Edit::Delete(item)),
                None => return,
            },
            Tool::Link => return,
        };
        self.push(command);
    }

    /// The point a trace-tool click picks: the joint, or the point of the link under the pointer
    /// (in the link's frame, so that it moves with it).
    fn trace_at(
        &self,
        rect: egui::Rect,
        pos: egui::Pos2,
        joint: Option<String>,
        link: Option<String>,
    ) -> Option<TraceSpec> {
        if let Some(j) = joint {
            return Some(TraceSpec::Joint(j));
        }
        let (l, solved, state) = (link?, self.solved.as_ref()?, self.state()?);
        let body = solved.mechanism.system().body(&l)?;
        let seen = self.seen(state);
        let w = self.settings.view.to_world(rect, pos);
        let local = body.local(solved.mechanism.system(), &seen, w);
        Some(TraceSpec::OnLink(l, local.into()))
    }

    fn paint_grid(&self, painter: &egui::Painter, rect: egui::Rect) {
        if !self.settings.grid_snap {
            return;
        }
        let view = self.settings.view;
        let step = view.grid_step();
        let lo = view.to_world(rect, rect.left_bottom());
        let hi = view.to_world(rect, rect.right_top());
        let mut c = if self.settings.dark {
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

    /// The selection, the plate picks, snapping and the link being drawn; returns
    /// the messages to show over the canvas.
    fn paint_overlays(
        &self,
        ui: &egui::Ui,
        painter: &egui::Painter,
        rect: egui::Rect,
        response: &egui::Response,
    ) -> Vec<(String, egui::Color32)> {
        let view = self.settings.view;
        let joints = self.joint_positions();
        let at = |id: &str| {
            joints
                .iter()
                .find(|(j, _)| j == id)
                .map(|(_, p)| view.to_screen(rect, *p))
        };
        let accent = ui.visuals().selection.bg_fill;
        let ink = if self.settings.dark {
            egui::Color32::from_gray(220)
        } else {
            egui::Color32::from_gray(40)
        };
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
        for j in &self.gesture.plate_pick {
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
            let from = match &self.gesture.drag {
                Some(Drag::Link(LinkEnd::Joint(j))) => at(j),
                Some(Drag::Link(LinkEnd::New(p))) => Some(view.to_screen(rect, *p)),
                _ => None,
            };
            if let Some(a) = from {
                painter.line_segment([a, s], (2.0, accent));
            }
        }
        self.message_lines(ui, ink)
    }
}

impl NbarApp {
    /// With the pointer on an instant centre's mark: Kennedy's lines through it (for every third
    /// body, the line of its centres with the pair's two bodies, which passes through this centre)
    /// and the pair's name beside it.
    fn paint_kennedy(
        &self,
        painter: &egui::Painter,
        rect: egui::Rect,
        response: &egui::Response,
        scene: &Scene,
    ) {
        let (Some(pos), Some(solved), Some(state)) = (response.hover_pos(), &self.solved, self.state())
        else {
            return;
        };
        let view = self.settings.view;
        let Some(mark) = scene
            .centres
            .iter()
            .find(|c| view.to_screen(rect, c.at).distance(pos) <= 9.0)
        else {
            return;
        };
        let system = solved.mechanism.system();
        let centres = &solved.centres;
        let seen = self.seen(state);
        let c = colour(self.settings.theme().centre());
        let faint = c.gamma_multiply(0.55);
        let own = view.to_screen(rect, mark.at);
        for (_, p, q) in centres.kennedy_lines(mark.pair, &seen) {
            let (p, q) = (view.to_screen(rect, p), view.to_screen(rect, q));
            // From the farthest of the three to the farthest, a little beyond.
            let pts = [own, p, q];
            let (mut lo, mut hi) = (pts[0], pts[0]);
            for a in pts {
                for b in pts {
                    if a.distance(b) > lo.distance(hi) {
                        (lo, hi) = (a, b);
                    }
                }
            }
            let d = (hi - lo).normalized() * 12.0;
            painter.line_segment([lo - d, hi + d], (1.0, faint));
            painter.circle_filled(p, 2.5, faint);
            painter.circle_filled(q, 2.5, faint);
        }
        painter.text(
            own + egui::vec2(12.0, 10.0),
            egui::Align2::LEFT_TOP,
            format!("{} {}", mark.label, centres.describe(system, mark.pair)),
            egui::FontId::proportional(13.0),
            c,
        );
    }
}

fn colour(c: crate::render::scene::Rgba) -> egui::Color32 {
    let to8 = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    egui::Color32::from_rgba_unmultiplied(to8(c[0]), to8(c[1]), to8(c[2]), to8(c[3]))
}

/// Draws the picture's labels (pixel positions in a canvas at `rect`) with egui, each over a halo of
/// its halo colour, for a build whose renderer draws no text.
fn paint_labels(
    painter: &egui::Painter,
    rect: egui::Rect,
    labels: &[crate::render::labels::Label],
    ppp: f32,
) {
    for l in labels {
        let at = rect.min + egui::vec2(l.at.x as f32, l.at.y as f32) / ppp;
        let font = egui::FontId::proportional(l.size / ppp);
        if let Some(h) = l.halo {
            for (dx, dy) in [
                (-1.0, -1.0),
                (1.0, -1.0),
                (-1.0, 1.0),
                (1.0, 1.0),
                (0.0, -1.2),
                (0.0, 1.2),
                (-1.2, 0.0),
                (1.2, 0.0),
            ] {
                let off = egui::vec2(dx, dy);
                painter.text(at + off, egui::Align2::LEFT_TOP, &l.text, font.clone(), colour(h));
            }
        }
        painter.text(at, egui::Align2::LEFT_TOP, &l.text, font, colour(l.colour));
    }
}
