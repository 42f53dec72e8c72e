//! The frame: how eframe drives the sketcher. Each frame reads the platform's requests and the
//! keyboard, lets the panels and the canvas draw and push commands, then applies the commands once,
//! at its end ([`NbarApp::execute_pending`]). Construction (with a platform and a restored session)
//! lives here too.

use eframe::egui;

use super::command::{Command, Export};
use super::document::Document;
use super::panels;
use super::platform::{PageView, Platform, Request};
use super::settings::{STORAGE_KEY, Session, Tool};
use super::state::{Gesture, NbarApp, Playback, WindowGpu};
use super::synthesis::SynthesisCommand;
use crate::render::gpu::{Gpu, Renderer};

impl NbarApp {
    /// The app as eframe starts it on `platform`: the renderer installed in egui_wgpu's callback
    /// resources, the session eframe's storage kept restored (else `fallback`, else the default
    /// four-bar).
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        platform: Box<dyn Platform>,
        fallback: Option<Session>,
    ) -> NbarApp {
        let stored = cc
            .storage
            .and_then(|s| s.get_string(STORAGE_KEY))
            .and_then(|json| serde_json::from_str::<Session>(&json).ok());
        let session = stored.or(fallback).unwrap_or_default();
        let mut app = NbarApp::on(session, platform);
        if let Some(rs) = &cc.wgpu_render_state {
            let renderer = Renderer::new(&rs.device, &rs.queue, rs.target_format);
            rs.renderer.write().callback_resources.insert(renderer);
            let info = rs.adapter.get_info();
            app.backend = match info.backend {
                wgpu::Backend::BrowserWebGpu => "WebGPU".into(),
                wgpu::Backend::Gl if app.platform.in_browser() => "WebGL2".into(),
                b => format!("{b:?} ({})", info.name),
            };
            app.gpu = WindowGpu {
                renderer: true,
                device: Some(Gpu {
                    device: rs.device.clone(),
                    queue: rs.queue.clone(),
                    info,
                }),
                pending_png: None,
                animation: None,
            };
        }
        cc.egui_ctx.set_theme(app.egui_theme());
        app
    }

    /// The app on `session` and `platform`, without a GPU.
    pub fn on(session: Session, platform: Box<dyn Platform>) -> NbarApp {
        let mut app = NbarApp {
            doc: Document::new(session.sketch, session.path),
            settings: session.settings,
            solved: None,
            error: None,
            playback: Playback::default(),
            tool: Tool::Select,
            selection: None,
            gesture: Gesture::default(),
            status: String::new(),
            plots: Default::default(),
            backend: String::new(),
            frames: 0,
            commands: Vec::new(),
            applied: Vec::new(),
            gpu: WindowGpu::default(),
            platform,
            scene: None,
            generation: 0,
            built_from: None,
            solves: Default::default(),
            plans: 0,
            autosaved: None,
            clipboard: None,
            synthesis: Default::default(),
            interference: Default::default(),
            #[cfg(not(target_arch = "wasm32"))]
            live: None,
        };
        app.rebuild();
        app
    }

    /// The session to write now, noted as autosaved.
    pub fn autosave(&mut self) -> Session {
        self.autosaved = Some((
            self.settings.clone(),
            self.doc.sketch.clone(),
            self.doc.path.clone(),
        ));
        self.session_to_save()
    }

    fn egui_theme(&self) -> egui::Theme {
        if self.settings.dark {
            egui::Theme::Dark
        } else {
            egui::Theme::Light
        }
    }

    /// The platform's requests (the page's hooks) as commands.
    fn requests(&mut self) {
        for r in self.platform.requests() {
            let c = match r {
                Request::Open(f) => Command::OpenText {
                    name: f.name,
                    text: f.text,
                    path: f.path,
                },
                Request::Synthesize(targets) => {
                    let form = super::synthesis::SynthesisForm {
                        targets,
                        ..self.synthesis.form.clone()
                    };
                    self.push(Command::Synthesis(SynthesisCommand::Show(true)));
                    self.push(Command::Synthesis(SynthesisCommand::Form(Box::new(form))));
                    Command::Synthesis(SynthesisCommand::Run)
                }
                Request::UseDesign(k) => Command::Synthesis(SynthesisCommand::Use(k)),
                Request::Export(kind) if kind == "json" => Command::Save { ask: false },
                Request::Export(kind) => match Export::named(&kind) {
                    Some(e) => Command::Export(e),
                    None => {
                        self.status = format!("unknown export `{kind}`");
                        continue;
                    }
                },
            };
            self.push(c);
        }
    }

    /// The keyboard's commands.
    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let cmd = |k| KeyboardShortcut::new(Modifiers::COMMAND, k);
        let cmd_shift = |k| KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, k);
        let pressed = |s: KeyboardShortcut| ctx.input_mut(|i| i.consume_shortcut(&s));
        if pressed(cmd_shift(Key::Z)) || pressed(cmd(Key::Y)) {
            self.push(Command::Redo);
        }
        if pressed(cmd(Key::Z)) {
            self.push(Command::Undo);
        }
        if pressed(cmd(Key::S)) {
            self.push(Command::Save { ask: false });
        }
        if pressed(cmd(Key::O)) {
            self.push(Command::OpenDialog);
        }
        if pressed(cmd(Key::N)) {
            self.push(Command::new_sketch());
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let plain = |k| ctx.input_mut(|i| i.consume_key(Modifiers::NONE, k));
        for t in Tool::ALL {
            if plain(t.key()) {
                self.push(Command::Tool(t));
            }
        }
        let keys = [
            (Key::Space, Command::Play(!self.playback.playing)),
            (Key::F, Command::Fit),
            (Key::Period, Command::StepBy(1)),
            (Key::Comma, Command::StepBy(-1)),
            (Key::Delete, Command::DeleteSelection),
            (Key::Backspace, Command::DeleteSelection),
            (Key::Escape, Command::Escape),
            (Key::C, Command::NextConfiguration),
        ];
        for (k, c) in keys {
            if plain(k) {
                self.push(c);
            }
        }
    }

    /// What the renderer could not draw in the last frame's paint callbacks, to the status line.
    fn render_failures(&mut self, frame: &eframe::Frame) {
        if let Some(rs) = frame.wgpu_render_state()
            && let Some(e) = rs
                .renderer
                .read()
                .callback_resources
                .get::<Renderer>()
                .and_then(Renderer::take_failure)
        {
            self.status = format!("the canvas could not be drawn: {e}");
        }
    }

    /// After the commands: the theme, the clipboard, the page's view, the autosave.
    fn after_commands(&mut self, ctx: &egui::Context) {
        if ctx.theme() != self.egui_theme() {
            ctx.set_theme(self.egui_theme());
        }
        if let Some(link) = self.clipboard.take() {
            ctx.copy_text(link);
        }
        if self.platform.stores_each_change() && self.autosave_due() {
            // A page may close at any moment, and egui draws no frames while nothing happens, so
            // a timer would miss the last edit.
            let stored = serde_json::to_string(&self.autosave())
                .map_err(|e| e.to_string())
                .and_then(|json| self.platform.store(&json).map_err(|e| e.to_string()));
            if let Err(e) = stored {
                self.status = format!("the session could not be autosaved: {e}");
            }
        }
        let rect = self.canvas_rect();
        let view = self.settings.view;
        let status = self.status_json();
        self.platform.publish(PageView {
            status_json: &status,
            sketch: &self.doc.sketch,
            view: [
                view.centre[0],
                view.centre[1],
                view.zoom,
                rect.min.x as f64,
                rect.min.y as f64,
                rect.width() as f64,
                rect.height() as f64,
            ],
        });
    }
}

impl eframe::App for NbarApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.frames += 1;
        self.requests();
        if let Some(f) = ctx.input(|i| i.raw.dropped_files.first().cloned()) {
            self.open_dropped(f);
        }
        self.poll_png();
        self.poll_animation();
        if self.gpu.pending_png.is_some() || self.gpu.animation.is_some() {
            // The frame comes back from the GPU asynchronously in a browser: keep polling (an
            // animation draws a frame each time).
            ctx.request_repaint();
        }
        self.shortcuts(&ctx);
        if self.playback.playing {
            // Ghosts over a whole run are solved once, before its first frame of playback.
            if self.settings.ghosts
                && let Some(s) = &self.solved
            {
                s.listings.prepare_all(&s.mechanism, &s.run);
            }
            let dt = ctx.input(|i| i.stable_dt).min(0.1) as f64;
            self.advance(dt);
            ctx.request_repaint();
        }
        #[cfg(not(target_arch = "wasm32"))]
        self.feed_live();
        let mut out = Vec::new();
        panels::menu_bar(self, ui, &mut out);
        panels::side_panel(self, ui, &mut out);
        panels::bottom_panel(self, ui, &mut out);
        self.commands.append(&mut out);
        egui::CentralPanel::no_frame().show(ui, |ui| self.canvas(ui));
        self.render_failures(frame);
        if self.settings.all_inversions {
            let mut out = Vec::new();
            panels::inversions_window(self, &ctx, &mut out);
            self.commands.append(&mut out);
        }
        if self.synthesis.open {
            let mut out = Vec::new();
            panels::synthesis_window(self, &ctx, &mut out);
            self.commands.append(&mut out);
        }
        if self.synthesis.is_running() {
            // A few generations a frame, as many as keep the frames short: in the browser too.
            self.synthesis.tick(std::time::Duration::from_millis(10));
            ctx.request_repaint();
        }
        if self.execute_pending() {
            ctx.request_repaint();
        }
        self.after_commands(&ctx);
        // eframe autosaves only at the end of a frame, and egui draws none while nothing happens:
        // while the session differs from the saved one, ask for a frame after the save interval so
        // that the last edit reaches the disk even if the app is then killed.
        if !self.platform.stores_each_change() && self.autosave_due() {
            ctx.request_repaint_after(eframe::App::auto_save_interval(self));
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        match serde_json::to_string(&self.autosave()) {
            Ok(json) => storage.set_string(STORAGE_KEY, json),
            Err(e) => self.status = format!("the session could not be autosaved: {e}"),
        }
    }

    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(2)
    }
}
