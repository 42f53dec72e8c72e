//! The one place where the sketcher's state changes: [`NbarApp::execute`] applies a [`Command`], and
//! [`NbarApp::rebuild`] turns a changed sketch into a mechanism and its run. What a command changed
//! reaches the canvas through the scene's key (the build's generation, the step, the settings
//! shown), so no command clears a cache by hand.

use nbar_solver::Mechanism;

use super::command::{Command, Edit};
use super::run::{self, Run};
use super::series::default_series;
use super::settings::{Settings, TraceSpec};
use super::state::{NbarApp, Solved};

impl NbarApp {
    /// Queues `command`, to be applied at the end of this frame (with the others, in order).
    pub fn push(&mut self, command: Command) {
        self.commands.push(command);
    }

    /// Applies the commands queued during the frame, in order, each once; true when there were
    /// any (they are then kept in [`NbarApp::applied`]).
    pub fn execute_pending(&mut self) -> bool {
        let commands = std::mem::take(&mut self.commands);
        if commands.is_empty() {
            return false;
        }
        for c in &commands {
            self.execute(c.clone());
        }
        self.applied = commands;
        true
    }

    /// Applies `command` now. A refused edit or a failed action says why in the status line and
    /// changes nothing else.
    pub fn execute(&mut self, command: Command) {
        match command {
            Command::Edit { edit, merge } => self.edit(&edit, merge.as_deref()),
            Command::EndMerge => self.doc.end_merge(),
            Command::Undo => {
                if self.doc.undo() {
                    self.after_history();
                }
            }
            Command::Redo => {
                if self.doc.redo() {
                    self.after_history();
                }
            }
            Command::Open { sketch, path, label } => self.open_sketch(*sketch, path, &label),
            Command::OpenText { name, text, path } => self.open_text(&name, &text, path),
            Command::OpenShareLink(fragment) => self.open_share_link(&fragment),
            Command::OpenDialog => self.open_dialog(),
            Command::Save { ask } => self.save(ask),
            Command::Export(kind) => self.export(kind),
            Command::CopyShareLink => self.copy_share_link(),
            Command::SwitchConfiguration(c) => self.switch_configuration(c),
            Command::NextConfiguration => {
                if let Some((current, n)) = self.configuration_on_show() {
                    self.switch_configuration((current + 1) % n);
                }
            }
            Command::SeeFrom(ground) => {
                self.settings.ground = ground;
                self.gesture.fit_pending = true;
            }
            Command::Settings(s) => self.set_settings(*s),
            Command::Run(run) => {
                self.settings.run = run;
                self.playback.anchor = (0.0, None);
                self.playback.cursor = 0.0;
                self.rebuild_with(true);
            }
            Command::Plots(p) => self.plots = p,
            Command::Tool(t) => {
                self.tool = t;
                self.gesture.plate_pick.clear();
            }
            Command::Select(item) => self.selection = item,
            Command::PickForPlate(j) => self.pick_for_plate(j),
            Command::DeleteSelection => {
                if let Some(item) = self.selection.take() {
                    self.edit(&Edit::Delete(item), None);
                }
            }
            Command::Play(on) => self.playback.playing = on && self.is_current(),
            #[cfg(not(target_arch = "wasm32"))]
            Command::Live(on) => self.set_live(on),
            #[cfg(target_arch = "wasm32")]
            Command::Live(_) => self.status = "the live view needs the desktop app".into(),
            Command::SuggestLayers => self.suggest_layers(),
            Command::Backwards(on) => self.playback.backwards = on,
            Command::Seek(k) => {
                self.playback.playing = false;
                self.playback.cursor = k as f64;
            }
            Command::StepBy(n) => self.step_by(n),
            Command::View(v) => {
                self.settings.view = v;
                self.gesture.fit_pending = false;
            }
            Command::Fit => self.gesture.fit_pending = true,
            Command::Synthesis(c) => self.synthesis_command(c),
            Command::Escape => {
                self.selection = None;
                self.gesture.plate_pick.clear();
                self.gesture.drag = None;
            }
        }
    }

    /// Applies an edit as one undoable step (merged with the previous one of the same key) and
    /// rebuilds; selects what it made. Edits are made on the sketch as drawn, at the start of the
    /// run, in the ground frame.
    fn edit(&mut self, edit: &Edit, merge: Option<&str>) {
        self.playback.playing = false;
        self.playback.cursor = 0.0;
        self.playback.anchor = (0.0, None);
        match self.doc.edit(&edit.label(), merge, |s| edit.apply(s)) {
            Ok(made) => {
                self.status.clear();
                if let Some(item) = made {
                    self.selection = Some(item);
                } else if matches!(edit, Edit::Delete(_)) {
                    self.selection = None;
                }
                self.rebuild();
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    /// After an undo or redo: back to the start of the run, the selection kept if it still exists.
    fn after_history(&mut self) {
        self.playback.cursor = 0.0;
        self.playback.anchor = (0.0, None);
        if let Some(item) = &self.selection
            && !self.doc.has(item)
        {
            self.selection = None;
        }
        self.rebuild();
    }

    /// The plate tool's picks: the third distinct joint makes the plate.
    fn pick_for_plate(&mut self, joint: String) {
        if !self.gesture.plate_pick.contains(&joint) {
            self.gesture.plate_pick.push(joint);
        }
        if let [a, b, c] = self.gesture.plate_pick.as_slice() {
            let joints = [a.clone(), b.clone(), c.clone()];
            self.gesture.plate_pick.clear();
            self.edit(&Edit::MakePlate { joints }, None);
        }
    }

    /// New settings: a change of contours on or off refits the view (the colour bar takes room);
    /// traces of joints or links that no longer exist are kept (they come back with an undo).
    fn set_settings(&mut self, s: Settings) {
        if s.contour.on != self.settings.contour.on {
            self.gesture.fit_pending = true;
        }
        if s.ground != self.settings.ground {
            self.gesture.fit_pending = true;
        }
        if s.run != self.settings.run {
            self.settings = s;
            self.playback.anchor = (0.0, None);
            self.playback.cursor = 0.0;
            self.rebuild_with(true);
        } else {
            self.settings = s;
        }
    }

    /// Replaces the whole sketch (new, open, example) as one undoable step and fits the view to it.
    pub fn open_sketch(&mut self, sketch: nbar_solver::Sketch, path: Option<String>, label: &str) {
        self.doc.replace(sketch, path, label);
        self.selection = None;
        self.gesture.plate_pick.clear();
        self.settings.traces.clear();
        self.settings.ground = None;
        self.playback = Default::default();
        self.rebuild();
        self.gesture.fit_pending = true;
    }

    /// Rebuilds the mechanism and its run when the sketch changed since the last build. On failure
    /// the reason goes to `error` and the last good mechanism stays.
    pub fn rebuild(&mut self) {
        self.rebuild_with(false);
    }

    /// As [`NbarApp::rebuild`]; with `force` also when only the run's settings or start changed.
    pub(crate) fn rebuild_with(&mut self, force: bool) {
        if !force && self.built_from.as_ref() == Some(&self.doc.sketch) {
            return;
        }
        self.built_from = Some(self.doc.sketch.clone());
        self.generation += 1;
        let built = self.build();
        match built {
            Ok(s) => {
                self.playback.cursor = self.playback.cursor.min(s.run.last() as f64);
                if let Some(g) = &self.settings.ground
                    && s.mechanism.system().body(g).is_none()
                {
                    self.settings.ground = None;
                }
                if self.plots.series.is_empty() || self.plots.for_sketch != self.doc.sketch.name {
                    self.plots.series = default_series(&s.mechanism);
                    self.plots.for_sketch = self.doc.sketch.name.clone();
                }
                self.plots.series.retain(|v| v.fits(&s.mechanism));
                self.solved = Some(s);
                self.error = None;
            }
            Err(e) => {
                self.error = Some(e);
                self.playback.playing = false;
            }
        }
    }

    /// The mechanism of the sketch and its run. The last plan is kept when only numbers changed, and
    /// the last run's buffers are reused (a drag recomputes runs of the same size); when the new
    /// run cannot start, the last one is left whole.
    fn build(&mut self) -> Result<Solved, nbar_solver::Error> {
        // An edit that only moved numbers keeps the plan, refitted to the new geometry.
        let (m, kept) = match &self.solved {
            Some(old) => old.mechanism.rebuilt(&self.doc.sketch)?,
            None => (Mechanism::from_sketch(&self.doc.sketch)?, false),
        };
        if !kept {
            self.plans += 1;
        }
        let (t0, start) = self.playback.anchor.clone();
        let run = match self.solved.take() {
            Some(mut old) => match old.run.recompute(&m, &self.settings.run, t0, start.as_ref()) {
                Ok(()) => old.run,
                Err(e) => {
                    self.solved = Some(old);
                    return Err(e.into());
                }
            },
            None => Run::compute(&m, &self.settings.run, t0, start.as_ref())?,
        };
        self.solves.set(self.solves.get() + run.states.len() as u64);
        let listings = run::Listings::new(run.states.len(), self.solves.clone());
        Ok(Solved {
            centres: std::sync::Arc::new(nbar_solver::Centres::new(m.system())),
            forces: m
                .force_plan(true)
                .map(std::sync::Arc::new)
                .map_err(|e| e.to_string()),
            mechanism: m,
            run,
            listings,
            run_ranges: Default::default(),
            force_run: Default::default(),
            bands: Default::default(),
        })
    }

    /// Switches to the `n`-th assembly listed at the current step: the run restarts here in it.
    /// The listed assembly on show at the current step and how many are listed, when more than
    /// one is.
    pub(crate) fn configuration_on_show(&self) -> Option<(usize, usize)> {
        let (solved, state) = (self.solved.as_ref()?, self.state()?);
        let listing = solved.listing(self.step(), false)?;
        let n = listing.list.as_ref().ok()?.len();
        (n > 1).then(|| (listing.index_of(state).unwrap_or(0), n))
    }

    fn switch_configuration(&mut self, n: usize) {
        let Some(solved) = &self.solved else { return };
        let k = self.step();
        let t = solved.run.times[k];
        let listed = solved.listing(k, false);
        let Some(start) = listed
            .as_ref()
            .and_then(|l| l.list.as_ref().ok()?.get(n).cloned())
        else {
            self.status = format!("no configuration #{} is listed here", n + 1);
            return;
        };
        let before = (self.playback.anchor.clone(), self.playback.cursor);
        self.playback.anchor = (t, Some(start));
        self.playback.cursor = 0.0;
        self.rebuild_with(true);
        if self.error.is_some() {
            // Back to the run that worked.
            (self.playback.anchor, self.playback.cursor) = before;
            let why = self.error.take().map(|e| e.to_string()).unwrap_or_default();
            self.rebuild_with(true);
            self.status = format!("that configuration cannot start here: {why}");
        } else {
            // Another assembly can lie elsewhere on the canvas: frame it.
            self.gesture.fit_pending = true;
        }
    }

    /// Advances playback by `seconds` of wall time (no solve: the run is computed ahead).
    pub fn advance(&mut self, seconds: f64) {
        let Some(solved) = &self.solved else { return };
        let p = &mut self.playback;
        if !p.playing || self.error.is_some() {
            return;
        }
        let last = solved.run.last() as f64;
        let steps = seconds * self.settings.speed / solved.run.dt.max(1e-12);
        let sign = if p.backwards { -1.0 } else { 1.0 };
        let mut c = p.cursor + sign * steps;
        let ended =
            solved.run.limit_before(solved.run.last()).is_some() && !self.settings.run.reverse_at_limit;
        if c > last {
            if ended {
                c = last;
                p.playing = false;
            } else {
                c = if last > 0.0 { c % (last + 1.0) } else { 0.0 };
            }
        } else if c < 0.0 {
            c = if last > 0.0 {
                last + 1.0 + c % (last + 1.0)
            } else {
                0.0
            };
        }
        p.cursor = c.clamp(0.0, last);
    }

    /// Steps the cursor by `n` (negative: back), stopping playback.
    fn step_by(&mut self, n: i64) {
        let Some(solved) = &self.solved else { return };
        self.playback.playing = false;
        self.playback.cursor = (self.step() as i64 + n).clamp(0, solved.run.last() as i64) as f64;
    }

    /// The traces with `spec` toggled: a joint's trace removed if on, else added; a point of a link
    /// always added.
    pub fn traces_toggled(&self, spec: TraceSpec) -> Vec<TraceSpec> {
        let mut traces = self.settings.traces.clone();
        let same = |t: &TraceSpec| matches!((t, &spec), (TraceSpec::Joint(a), TraceSpec::Joint(b)) if a == b);
        if let Some(k) = traces.iter().position(same) {
            traces.remove(k);
        } else {
            traces.push(spec);
        }
        traces
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use glam::DVec2;
    use nbar_solver::DriverSpec;

    use super::super::command::{DrivenId, LinkEnd};
    use super::super::document::Item;
    use super::super::settings::Session;
    use super::*;

    /// Which variant an edit is, so that a new variant must be added to the test below.
    fn variant(e: &Edit) -> usize {
        match e {
            Edit::AddJoint { .. } => 0,
            Edit::MoveJoint { .. } => 1,
            Edit::AddLink { .. } => 2,
            Edit::SetGround { .. } => 3,
            Edit::MakeSlider { .. } => 4,
            Edit::MakePlate { .. } => 5,
            Edit::Delete(_) => 6,
            Edit::SetLinkLength { .. } => 7,
            Edit::SetLinkAngle { .. } => 8,
            Edit::SetExtensible { .. } => 9,
            Edit::SetDriver { .. } => 10,
            Edit::SetSliderBlock { .. } => 11,
            Edit::AddPoint { .. } => 12,
            Edit::SetMass { .. } => 13,
            Edit::SetLoad { .. } => 14,
            Edit::SetGravity { .. } => 15,
            Edit::SetMassProperties { .. } => 16,
            Edit::SetTorque { .. } => 17,
            Edit::AddSpring { .. } => 18,
            Edit::SetSpring { .. } => 19,
            Edit::SetLayers { .. } => 20,
        }
    }

    fn app() -> NbarApp {
        NbarApp::with_session(Session::default())
    }

    /// One edit of every kind, in the order of [`variant`].
    fn one_of_each() -> Vec<Edit> {
        vec![
            Edit::AddJoint {
                at: DVec2::new(1.0, 5.0),
            },
            Edit::MoveJoint {
                id: "A".into(),
                to: DVec2::new(2.0, 0.5),
            },
            Edit::AddLink {
                from: LinkEnd::Joint("A".into()),
                to: LinkEnd::New(DVec2::new(3.0, 5.0)),
            },
            Edit::SetGround {
                id: "A".into(),
                ground: true,
            },
            Edit::MakeSlider { link: "L4".into() },
            Edit::MakePlate {
                joints: ["O2".into(), "A".into(), "B".into()],
            },
            Edit::Delete(Item::Link("L3".into())),
            Edit::SetLinkLength {
                id: "L2".into(),
                length: 2.5,
            },
            Edit::SetLinkAngle {
                id: "L2".into(),
                degrees: 30.0,
            },
            Edit::SetExtensible {
                id: "L3".into(),
                extensible: true,
            },
            Edit::SetDriver {
                driven: DrivenId::Link("L4".into()),
                driver: Some(Box::new(DriverSpec::angle("L4", "O4", 2.0))),
            },
            // On the Scotch yoke: its guide's block made a free pin.
            Edit::SetSliderBlock {
                slider: "guide".into(),
                block: None,
            },
            Edit::AddPoint { link: "L3".into() },
            Edit::SetMass {
                link: "L3".into(),
                mass: 2.0,
            },
            Edit::SetLoad {
                joint: "B".into(),
                force: [0.0, -5.0],
            },
            Edit::SetGravity { on: true },
            // On a sketch whose L2 has a mass and O2–A a spring (set up below).
            Edit::SetMassProperties {
                link: "L2".into(),
                com: Some([0.5, 0.1]),
                inertia: Some(0.2),
            },
            Edit::SetTorque {
                link: "L4".into(),
                torque: 1.5,
            },
            Edit::AddSpring {
                from: "A".into(),
                to: "B".into(),
            },
            Edit::SetSpring {
                id: "k1".into(),
                values: Some((10.0, 1.0)),
            },
            Edit::SetLayers {
                layers: vec![("L3".into(), 3)],
            },
        ]
    }

    /// Every kind of edit, on the default four-bar (O2, O4, A, B; links L2, L3, L4), changes the
    /// sketch as one undo step named by the edit; undo restores the sketch exactly, redo repeats it.
    #[test]
    fn every_edit_is_one_undo_step() {
        let edits = one_of_each();
        let mut covered: Vec<usize> = edits.iter().map(variant).collect();
        covered.dedup();
        assert_eq!(
            covered,
            (0..=20).collect::<Vec<_>>(),
            "every variant once, in order"
        );
        for edit in edits {
            let mut app = app();
            if matches!(edit, Edit::SetSliderBlock { .. }) {
                let text = super::super::examples::example("Scotch yoke").unwrap();
                let sketch = super::super::examples::sketch_of(text).unwrap();
                app.execute(Command::Open {
                    sketch: Box::new(sketch),
                    path: None,
                    label: "Scotch yoke".into(),
                });
            }
            if matches!(edit, Edit::SetMassProperties { .. } | Edit::SetSpring { .. }) {
                app.execute(Command::edit(Edit::SetMass {
                    link: "L2".into(),
                    mass: 1.0,
                }));
                app.execute(Command::edit(Edit::AddSpring {
                    from: "O2".into(),
                    to: "A".into(),
                }));
            }
            let before = app.doc.sketch.clone();
            let label_before = app.doc.undo_label().map(str::to_string);
            app.execute(Command::edit(edit.clone()));
            assert_eq!(app.status, "", "{edit:?}");
            let after = app.doc.sketch.clone();
            assert_ne!(after, before, "{edit:?} changed nothing");
            assert_eq!(app.doc.undo_label(), Some(edit.label().as_str()));
            app.execute(Command::Undo);
            assert_eq!(app.doc.sketch, before, "undo of {edit:?}");
            assert_eq!(app.doc.undo_label().map(str::to_string), label_before);
            app.execute(Command::Redo);
            assert_eq!(app.doc.sketch, after, "redo of {edit:?}");
        }
    }

    /// A refused edit changes nothing, joins no history and says why.
    #[test]
    fn a_refused_edit_changes_nothing_and_says_why() {
        let mut app = app();
        let before = app.doc.sketch.clone();
        app.execute(Command::edit(Edit::MakeSlider { link: "nope".into() }));
        assert_eq!(app.doc.sketch, before);
        assert_eq!(app.doc.undo_label(), None);
        assert!(app.status.contains("nope"), "{}", app.status);
    }

    /// Consecutive edits with one merge key are one step (a drag); another key starts a new one.
    #[test]
    fn merged_edits_are_one_step() {
        let mut app = app();
        let before = app.doc.sketch.clone();
        for k in 1..=5 {
            let to = DVec2::new(2.0, 0.1 * k as f64);
            let edit = Edit::MoveJoint { id: "A".into(), to };
            app.execute(Command::merged(edit, "drag A"));
        }
        app.execute(Command::EndMerge);
        let edit = Edit::MoveJoint {
            id: "A".into(),
            to: DVec2::new(2.0, 0.9),
        };
        app.execute(Command::merged(edit, "drag A"));
        app.execute(Command::Undo);
        assert_eq!(app.doc.sketch.joints[2].y, 0.5);
        app.execute(Command::Undo);
        assert_eq!(app.doc.sketch, before);
    }

    /// Replacing the sketch (File → New, an example) is undoable too; the other commands change
    /// no sketch and are not in the history.
    #[test]
    fn opening_is_undoable_and_views_are_not_edits() {
        let mut app = app();
        let before = app.doc.sketch.clone();
        let open = Command::new_sketch();
        assert!(open.is_undoable());
        app.execute(open);
        assert!(app.doc.sketch.joints.is_empty());
        app.execute(Command::Undo);
        assert_eq!(app.doc.sketch, before);
        for c in [
            Command::Fit,
            Command::StepBy(3),
            Command::Seek(10),
            Command::Play(true),
            Command::SeeFrom(Some("L3".into())),
            Command::Select(Some(Item::Joint("A".into()))),
        ] {
            assert!(!c.is_undoable(), "{c:?}");
            app.execute(c);
            assert_eq!(app.doc.sketch, before);
        }
        assert_eq!(app.settings.ground.as_deref(), Some("L3"));
        assert!(app.playback.playing);
        assert_eq!(app.doc.undo_label(), None, "only the open was undone");
    }

    /// A sketch that does not solve is drawn at its own size, not the last mechanism's (File → New
    /// after a large example, then two joints a unit apart); another configuration refits the view.
    #[test]
    fn an_unsolved_sketch_is_drawn_at_its_own_size_and_a_new_configuration_is_framed() {
        let mut app = app();
        let text = crate::ui::example("Jansen linkage").unwrap();
        app.open_example("Jansen linkage", text);
        assert!(app.solved.as_ref().unwrap().mechanism.system().size() > 10.0);
        app.execute(Command::new_sketch());
        for x in [0.0, 1.0] {
            app.execute(Command::edit(Edit::AddJoint {
                at: DVec2::new(x, 0.0),
            }));
        }
        assert!(!app.is_current());
        assert_eq!(app.build_scene().unit, 1.0, "the span of the sketch as drawn");
        let mut app = super::NbarApp::with_session(Session::default());
        app.gesture.fit_pending = false;
        let listed = app.solved.as_ref().unwrap().listing(0, false).unwrap();
        assert!(listed.list.as_ref().unwrap().len() >= 2);
        app.execute(Command::SwitchConfiguration(1));
        assert!(app.gesture.fit_pending);
    }

    /// The automatic contour range is the whole run's by default, so a colour means one value in
    /// every frame of playback; the frame's own range is an option.
    #[test]
    fn the_automatic_contour_range_holds_over_the_run() {
        let mut app = app();
        let mut s = app.settings.clone();
        s.contour.on = true;
        app.execute(Command::Settings(Box::new(s.clone())));
        let bar = |app: &NbarApp| {
            let c = app.build_scene().colour_bar.unwrap();
            (c.min, c.max)
        };
        let ranges: Vec<(f64, f64)> = [0, 90, 200]
            .iter()
            .map(|&k| {
                app.execute(Command::Seek(k));
                bar(&app)
            })
            .collect();
        assert!(ranges.windows(2).all(|w| w[0] == w[1]), "{ranges:?}");
        let solved = app.current().unwrap();
        let bodies = solved.mechanism.system().bodies();
        let whole = nbar_solver::contour::run_range(&bodies, &solved.run.states, s.contour.options.quantity);
        assert_eq!(ranges[0], whole);
        s.contour.per_frame = true;
        app.execute(Command::Settings(Box::new(s)));
        let frames: Vec<(f64, f64)> = [0, 90]
            .iter()
            .map(|&k| {
                app.execute(Command::Seek(k));
                bar(&app)
            })
            .collect();
        assert_ne!(frames[0], frames[1], "the frame's own range moves");
        assert!(frames[0].0 >= whole.0 && frames[0].1 <= whole.1);
    }

    /// Pushed commands wait for the end of the frame and are applied there once, in order.
    #[test]
    fn pushed_commands_apply_once_at_the_end_of_the_frame() {
        let mut app = app();
        app.push(Command::Seek(10));
        app.push(Command::StepBy(2));
        assert_eq!(app.step(), 0, "nothing applied yet");
        assert!(app.execute_pending());
        assert_eq!(app.step(), 12);
        assert_eq!(app.applied, [Command::Seek(10), Command::StepBy(2)]);
        assert!(!app.execute_pending(), "each applied once");
        assert_eq!(app.step(), 12);
    }

    /// The scene cache follows what the scene shows: a step, a setting shown, a rebuild; not the
    /// view or the speed.
    #[test]
    fn the_scene_key_changes_with_what_the_scene_shows() {
        let mut app = app();
        let k0 = app.scene_key();
        let mut s = app.settings.clone();
        s.speed = 3.0;
        s.view.zoom *= 2.0;
        app.execute(Command::Settings(Box::new(s.clone())));
        assert_eq!(app.scene_key(), k0, "view and speed");
        s.arrows = true;
        app.execute(Command::Settings(Box::new(s)));
        let k1 = app.scene_key();
        assert_ne!(k1, k0, "arrows");
        app.execute(Command::Seek(5));
        assert_ne!(app.scene_key(), k1, "step");
        let k2 = app.scene_key();
        app.execute(Command::edit(Edit::MoveJoint {
            id: "A".into(),
            to: DVec2::new(2.0, 0.2),
        }));
        app.execute(Command::Seek(5));
        assert_ne!(app.scene_key(), k2, "a rebuild");
    }

    /// A random user: one of the edits and actions, its items picked by index among those the
    /// sketch has when it runs (so most are valid, some refused).
    #[derive(Debug, Clone)]
    enum Op {
        AddJoint(f64, f64),
        Move(usize, f64, f64),
        AddLink(usize, Option<usize>, f64, f64),
        Ground(usize, bool),
        Slider(usize),
        Plate(usize, usize, usize),
        DeleteJoint(usize),
        DeleteLink(usize),
        Length(usize, f64),
        Angle(usize, f64),
        Extensible(usize, bool),
        Drive(usize, bool, f64),
        Undo,
        Redo,
        Seek(usize),
        Play(bool),
        SeeFrom(usize),
        Configuration(usize),
    }

    fn op() -> impl proptest::strategy::Strategy<Value = Op> {
        use proptest::prelude::*;
        let x = -8.0..8.0f64;
        prop_oneof![
            (x.clone(), x.clone()).prop_map(|(a, b)| Op::AddJoint(a, b)),
            (any::<usize>(), x.clone(), x.clone()).prop_map(|(j, a, b)| Op::Move(j, a, b)),
            (
                any::<usize>(),
                proptest::option::of(any::<usize>()),
                x.clone(),
                x.clone()
            )
                .prop_map(|(a, b, px, py)| Op::AddLink(a, b, px, py)),
            (any::<usize>(), any::<bool>()).prop_map(|(j, g)| Op::Ground(j, g)),
            any::<usize>().prop_map(Op::Slider),
            (any::<usize>(), any::<usize>(), any::<usize>()).prop_map(|(a, b, c)| Op::Plate(a, b, c)),
            any::<usize>().prop_map(Op::DeleteJoint),
            any::<usize>().prop_map(Op::DeleteLink),
            (any::<usize>(), 0.01..10.0f64).prop_map(|(l, r)| Op::Length(l, r)),
            (any::<usize>(), -360.0..360.0f64).prop_map(|(l, d)| Op::Angle(l, d)),
            (any::<usize>(), any::<bool>()).prop_map(|(l, e)| Op::Extensible(l, e)),
            (any::<usize>(), any::<bool>(), -5.0..5.0f64).prop_map(|(l, on, w)| Op::Drive(l, on, w)),
            Just(Op::Undo),
            Just(Op::Redo),
            (0..400usize).prop_map(Op::Seek),
            any::<bool>().prop_map(Op::Play),
            any::<usize>().prop_map(Op::SeeFrom),
            any::<usize>().prop_map(Op::Configuration),
        ]
    }

    /// The command an op makes on the app as it is now.
    fn command(app: &NbarApp, op: &Op) -> Command {
        let s = &app.doc.sketch;
        let joint = |k: usize| {
            s.joints
                .get(k % s.joints.len().max(1))
                .map_or("none".into(), |j| j.id.clone())
        };
        let link = |k: usize| {
            s.links
                .get(k % s.links.len().max(1))
                .map_or("none".into(), |l| l.id.clone())
        };
        let edit = |e| Command::edit(e);
        match op.clone() {
            Op::AddJoint(x, y) => edit(Edit::AddJoint { at: DVec2::new(x, y) }),
            Op::Move(j, x, y) => Command::merged(
                Edit::MoveJoint {
                    id: joint(j),
                    to: DVec2::new(x, y),
                },
                format!("drag {}", joint(j)),
            ),
            Op::AddLink(a, b, x, y) => edit(Edit::AddLink {
                from: LinkEnd::Joint(joint(a)),
                to: b.map_or(LinkEnd::New(DVec2::new(x, y)), |b| LinkEnd::Joint(joint(b))),
            }),
            Op::Ground(j, ground) => edit(Edit::SetGround { id: joint(j), ground }),
            Op::Slider(l) => edit(Edit::MakeSlider { link: link(l) }),
            Op::Plate(a, b, c) => edit(Edit::MakePlate {
                joints: [joint(a), joint(b), joint(c)],
            }),
            Op::DeleteJoint(j) => edit(Edit::Delete(Item::Joint(joint(j)))),
            Op::DeleteLink(l) => edit(Edit::Delete(Item::Link(link(l)))),
            Op::Length(l, length) => edit(Edit::SetLinkLength { id: link(l), length }),
            Op::Angle(l, degrees) => edit(Edit::SetLinkAngle { id: link(l), degrees }),
            Op::Extensible(l, extensible) => edit(Edit::SetExtensible {
                id: link(l),
                extensible,
            }),
            Op::Drive(l, on, w) => {
                let id = link(l);
                let about = s
                    .links
                    .iter()
                    .find(|x| x.id == id)
                    .and_then(|x| x.joints.first().cloned())
                    .unwrap_or_default();
                edit(Edit::SetDriver {
                    driven: DrivenId::Link(id.clone()),
                    driver: on.then(|| Box::new(DriverSpec::angle(&id, &about, w))),
                })
            }
            Op::Undo => Command::Undo,
            Op::Redo => Command::Redo,
            Op::Seek(k) => Command::Seek(k),
            Op::Play(on) => Command::Play(on),
            Op::SeeFrom(b) => {
                let bodies = app
                    .solved
                    .as_ref()
                    .map(|s| s.mechanism.system().inversions())
                    .unwrap_or_default();
                Command::SeeFrom(bodies.get(b % bodies.len().max(1)).map(|b| b.name.clone()))
            }
            Op::Configuration(c) => {
                let listed = app
                    .solved
                    .as_ref()
                    .and_then(|s| s.listing(app.step(), false))
                    .and_then(|l| l.list.as_ref().ok().map(Vec::len))
                    .unwrap_or_default();
                match listed {
                    0 => Command::Fit,
                    n => Command::SwitchConfiguration(c % n),
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 64,
            failure_persistence: None,
            ..Default::default()
        })]

        /// Random sequences of edits and actions, valid and not, on the default four-bar: no panic,
        /// the app's state stays consistent (the step on show exists, a refused edit changes no
        /// sketch, the scene and the page's status can be made), and undoing every step returns to
        /// the sketch it started from, redoing them to the sketch it reached.
        #[test]
        fn random_commands_keep_the_app_consistent_and_undo_to_the_start(ops in proptest::collection::vec(op(), 1..24)) {
            let mut app = app();
            let start = app.doc.sketch.clone();
            for op in &ops {
                let before = app.doc.sketch.clone();
                let c = command(&app, op);
                let edit = matches!(c, Command::Edit { .. });
                app.execute(c);
                if edit && !app.status.is_empty() {
                    proptest::prop_assert_eq!(&app.doc.sketch, &before, "a refused edit changed the sketch");
                }
                if let Some(s) = &app.solved {
                    proptest::prop_assert!(app.step() <= s.run.last());
                    proptest::prop_assert_eq!(s.run.states.len(), s.run.times.len());
                    proptest::prop_assert_eq!(s.run.states.len(), s.run.inputs.len());
                }
                proptest::prop_assert_eq!(app.is_current(), app.error.is_none() && app.solved.is_some());
                let scene = app.build_scene();
                proptest::prop_assert!(scene.bounds().0.is_finite() || app.doc.sketch.joints.is_empty());
                let status: serde_json::Value = serde_json::from_str(&app.status_json()).unwrap();
                proptest::prop_assert_eq!(&status["joints"], &serde_json::json!(app.doc.sketch.joints.len()));
            }
            let end = app.doc.sketch.clone();
            let mut undone = 0;
            while app.doc.undo_label().is_some() {
                app.execute(Command::Undo);
                undone += 1;
            }
            proptest::prop_assert_eq!(&app.doc.sketch, &start);
            for _ in 0..undone {
                app.execute(Command::Redo);
            }
            proptest::prop_assert_eq!(&app.doc.sketch, &end);
        }
    }
}
