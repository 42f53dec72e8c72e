//! The sketcher driven headless through egui_kittest, as a user would: simulated clicks, drags and
//! keys on the real eframe app (with its wgpu renderer on whatever adapter wgpu finds — lavapipe on a
//! machine without a GPU), asserting the model and its solution; and UI snapshots.
//!
//! Snapshots: goldens in `crates/app/tests/snapshots/`, the failing ones rewritten with `UPDATE_SNAPSHOTS=1` (every one with `force`); a failure
//! writes `.new.png` and `.diff.png` beside the golden. Tolerance as for the renderer snapshots:
//! at most 0.5 % of the pixels may differ (lavapipe and GPUs rasterise edges a little differently).

#![allow(clippy::unwrap_used)]

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::DVec2;
use nbar_app::NbarApp;
use nbar_app::ui::platform::{Opened, PageView, Platform, PlatformError, Request, Target, Written};
use nbar_app::ui::view::View;
use nbar_app::ui::{Command, EXAMPLES, Edit, Export, Tool, example};
use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;

const SIZE: egui::Vec2 = egui::vec2(1280.0, 800.0);

/// What the test answers the app's dialogs with, and what the app published for the page.
#[derive(Default)]
struct Answers {
    /// The files the next Open dialogs pick (last first).
    open: Vec<PathBuf>,
    /// The paths the next Save dialogs pick (last first); none left: the dialog is cancelled.
    save: Vec<PathBuf>,
    /// Requests as the page would make them.
    requests: Vec<Request>,
    /// The status the app last published.
    published: String,
}

/// The desktop platform with its dialogs answered by the test.
#[derive(Clone, Default)]
struct Dialogs(Rc<RefCell<Answers>>);

impl Platform for Dialogs {
    fn open_dialog(&mut self) -> Result<Option<Opened>, PlatformError> {
        let next = self.0.borrow_mut().open.pop();
        next.map(|p| nbar_app::native::read_text(&p)).transpose()
    }

    fn read_dropped(&mut self, file: egui::DroppedFileHandle) -> Result<Option<Opened>, PlatformError> {
        nbar_app::native::Native.read_dropped(file)
    }

    fn write(&mut self, target: Target<'_>, bytes: &[u8]) -> Result<Written, PlatformError> {
        if target.path.is_some() {
            return nbar_app::native::Native.write(target, bytes);
        }
        let Some(p) = self.0.borrow_mut().save.pop() else {
            return Ok(Written::Cancelled);
        };
        let p = p.display().to_string();
        nbar_app::native::Native.write(
            Target {
                path: Some(&p),
                ..target
            },
            bytes,
        )
    }

    fn share_link(&mut self, fragment: &str) -> String {
        format!("https://nbar.example/#{fragment}")
    }

    fn requests(&mut self) -> Vec<Request> {
        std::mem::take(&mut self.0.borrow_mut().requests)
    }

    fn publish(&mut self, view: PageView<'_>) {
        self.0.borrow_mut().published = view.status_json.to_string();
    }
}

fn harness() -> Harness<'static, NbarApp> {
    harness_with(&Dialogs::default())
}

/// The sketcher with its dialogs answered from `dialogs`.
fn harness_with(dialogs: &Dialogs) -> Harness<'static, NbarApp> {
    let platform = dialogs.clone();
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .with_theme(egui::Theme::Light)
        .wgpu()
        .build_eframe(move |cc| NbarApp::new(cc, Box::new(platform), None));
    h.run_steps(3);
    h
}

/// A menu item clicked as a person would: the menu, then the item.
fn menu(h: &mut Harness<'_, NbarApp>, menu: &str, item: &str) {
    h.get_by_label(menu).click();
    h.run_steps(2);
    h.get_by_label(item).click();
    h.run_steps(2);
}

/// A click at world point `p`.
fn click(h: &mut Harness<'_, NbarApp>, p: DVec2) {
    let s = h.state().screen_of(p);
    h.hover_at(s);
    h.step();
    h.drag_at(s);
    h.step();
    h.drop_at(s);
    h.run_steps(2);
}

/// A drag from world point `a` to `b` in steps.
fn drag(h: &mut Harness<'_, NbarApp>, a: DVec2, b: DVec2) {
    let (sa, sb) = (h.state().screen_of(a), h.state().screen_of(b));
    h.hover_at(sa);
    h.step();
    h.drag_at(sa);
    h.step();
    for k in 1..=8 {
        h.hover_at(sa + (sb - sa) * (k as f32 / 8.0));
        h.step();
    }
    h.drop_at(sb);
    h.run_steps(2);
}

/// A value typed into the field labelled `label` as a person does: click it, select what is there,
/// type, press Enter.
fn type_into(h: &mut Harness<'_, NbarApp>, label: &str, value: &str) {
    h.get_by_label(label).click();
    h.run_steps(2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label(label).type_text(value);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
}

fn key(h: &mut Harness<'_, NbarApp>, k: egui::Key) {
    h.key_press(k);
    h.run_steps(2);
}

/// A fixed view of the default four-bar (50 points a unit about (3, 3)), so world points map to
/// known screen points.
fn four_bar_view(h: &mut Harness<'_, NbarApp>) {
    h.state_mut().execute(Command::View(View {
        centre: [3.0, 3.0],
        zoom: 50.0,
    }));
    h.run_steps(2);
}

fn new_empty(h: &mut Harness<'_, NbarApp>) {
    let app = h.state_mut();
    app.execute(Command::new_sketch());
    app.execute(Command::View(View {
        centre: [3.0, 2.0],
        zoom: 50.0,
    }));
    h.run_steps(2);
}

/// Where the drawing tests place a four-bar's joints (world units): a Grashof crank-rocker.
const FOUR_BAR_JOINTS: [DVec2; 4] = [
    DVec2::new(0.0, 0.0),
    DVec2::new(1.0, 1.0),
    DVec2::new(5.0, 3.0),
    DVec2::new(6.0, 0.0),
];

#[test]
fn a_four_bar_drawn_from_empty_by_clicks_and_drags_solves() {
    let mut h = harness();
    new_empty(&mut h);
    assert!(h.state().doc.sketch.joints.is_empty());
    key(&mut h, egui::Key::J);
    assert_eq!(h.state().tool, Tool::Joint);
    let pts = FOUR_BAR_JOINTS;
    for p in pts {
        click(&mut h, p);
    }
    assert_eq!(h.state().doc.sketch.joints.len(), 4);
    key(&mut h, egui::Key::L);
    for w in pts.windows(2) {
        drag(&mut h, w[0], w[1]);
    }
    assert_eq!(h.state().doc.sketch.links.len(), 3, "{:?}", h.state().status);
    key(&mut h, egui::Key::G);
    click(&mut h, pts[0]);
    click(&mut h, pts[3]);
    let app = h.state();
    let s = &app.doc.sketch;
    let ground: Vec<&str> = s
        .joints
        .iter()
        .filter(|j| j.ground)
        .map(|j| j.id.as_str())
        .collect();
    assert_eq!(ground, ["J1", "J4"]);
    for (j, p) in s.joints.iter().zip(pts) {
        // Grid snapping puts clicks exactly on the grid.
        assert_eq!(DVec2::new(j.x, j.y), p, "joint {}", j.id);
    }
    let links: Vec<Vec<String>> = s.links.iter().map(|l| l.joints.clone()).collect();
    assert_eq!(links, [["J1", "J2"], ["J2", "J3"], ["J3", "J4"]]);
    assert!(app.is_current(), "{:?}", app.error);
    let solved = app.solved.as_ref().unwrap();
    let m = &solved.mechanism;
    assert_eq!(
        m.system().drivers.len(),
        1,
        "the paper's default driver: the crank"
    );
    let d = &nbar_app::ui::document::effective_drivers(s)[0];
    assert_eq!((d.link(), d.about_toward().0), (Some("L1"), Some("J1")));
    // Grashof: 1.414 + 6 < 4.472 + 3.162, so the crank turns fully; every step closes its loop.
    assert!(solved.run.states.len() > 300);
    for st in &solved.run.states {
        let [p, v, a] = m.plan().residuals(m.system(), st);
        assert!(p < 1e-12 && v < 1e-12 && a < 1e-12, "{p} {v} {a}");
    }
}

#[test]
fn dragging_a_joint_resolves_live_and_undoes_in_one_step() {
    let mut h = harness();
    four_bar_view(&mut h);
    let before = h.state().doc.sketch.clone();
    key(&mut h, egui::Key::S);
    drag(&mut h, DVec2::new(2.0, 0.0), DVec2::new(2.0, 1.0));
    let app = h.state();
    let a = app.doc.sketch.joints.iter().find(|j| j.id == "A").unwrap();
    assert_eq!((a.x, a.y), (2.0, 1.0));
    assert!(app.is_current());
    // The solved state follows the sketch: joint A is where it was dragged.
    let st = app.state().unwrap();
    assert!((st.joints[2].p - DVec2::new(2.0, 1.0)).length() < 1e-12);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().doc.sketch, before, "the whole drag is one undo step");
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.run_steps(2);
    let a = h
        .state()
        .doc
        .sketch
        .joints
        .iter()
        .find(|j| j.id == "A")
        .unwrap()
        .clone();
    assert_eq!((a.x, a.y), (2.0, 1.0));
}

/// Storage in memory, standing in for eframe's file.
#[derive(Default)]
struct MemoryStorage(std::collections::BTreeMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.into(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

/// How long until the frame the app asked for (Duration::MAX: none asked for).
fn repaint_delay(h: &Harness<'_, NbarApp>) -> std::time::Duration {
    h.output().viewport_output[&egui::ViewportId::ROOT].repaint_delay
}

#[test]
fn the_session_autosaves_and_restores_the_sketch() {
    let mut app = NbarApp::with_session(nbar_app::ui::Session::default());
    assert!(app.autosave_due(), "never saved yet");
    let mut storage = MemoryStorage::default();
    eframe::App::save(&mut app, &mut storage);
    assert!(!app.autosave_due());
    app.execute(Command::edit(Edit::MoveJoint {
        id: "A".into(),
        to: DVec2::new(2.0, 0.5),
    }));
    assert!(app.autosave_due(), "an edit of the sketch");
    eframe::App::save(&mut app, &mut storage);
    let mut dark = app.settings.clone();
    dark.dark = true;
    app.execute(Command::Settings(Box::new(dark)));
    assert!(app.autosave_due(), "a change of a setting");
    eframe::App::save(&mut app, &mut storage);
    let back: nbar_app::ui::Session = serde_json::from_str(&storage.0[nbar_app::ui::STORAGE_KEY]).unwrap();
    assert_eq!(back.sketch, app.doc.sketch);
    assert!(back.settings.dark);
    let restored = NbarApp::with_session(back);
    assert!(restored.is_current());
    assert_eq!(restored.doc.sketch.joints[2].y, 0.5);
}

#[test]
fn an_edit_asks_for_the_frame_that_autosaves_it() {
    let mut h = harness();
    let interval = eframe::App::auto_save_interval(h.state());
    let mut storage = MemoryStorage::default();
    eframe::App::save(h.state_mut(), &mut storage);
    h.run_steps(2);
    assert_eq!(
        repaint_delay(&h),
        std::time::Duration::MAX,
        "nothing to save, no frame asked for"
    );
    four_bar_view(&mut h);
    key(&mut h, egui::Key::S);
    drag(&mut h, DVec2::new(2.0, 0.0), DVec2::new(2.0, 1.0));
    h.run_steps(60); // past egui's own short-lived repaint requests (hover, tooltips)
    // egui draws no more frames while the mouse rests, so eframe's timed autosave would never run:
    // the app asks for one after the interval, until the save has happened.
    assert!(repaint_delay(&h) <= interval, "{:?}", repaint_delay(&h));
    eframe::App::save(h.state_mut(), &mut storage);
    h.run_steps(2);
    assert_eq!(repaint_delay(&h), std::time::Duration::MAX);
    let saved: nbar_app::ui::Session = serde_json::from_str(&storage.0[nbar_app::ui::STORAGE_KEY]).unwrap();
    let a = saved.sketch.joints.iter().find(|j| j.id == "A").unwrap();
    assert_eq!((a.x, a.y), (2.0, 1.0));
}

#[test]
fn switching_configuration_and_inverting() {
    let mut h = harness();
    let b0 = h.state().state().unwrap().joints[3].p;
    assert!(b0.y > 0.0, "open assembly: B above the ground line");
    let view = h.state().settings.view;
    h.get_by_label("#2 roots −").click();
    h.run_steps(2);
    let app = h.state();
    assert!(
        app.settings.view.centre[1] < view.centre[1],
        "the view follows the crossed assembly below the ground line: {:?} → {:?}",
        view,
        app.settings.view
    );
    let st = app.state().unwrap();
    assert_eq!(st.configuration.to_string(), "−");
    let b = st.joints[3].p;
    // The crossed assembly at θ₂ = 0 is the mirror image of B in the line A–O4 (the x axis).
    assert!((b - DVec2::new(b0.x, -b0.y)).length() < 1e-12, "{b} vs {b0}");
    // Invert: the coupler L3 as ground.
    h.get_by_label("L3 as ground").click();
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.settings.ground.as_deref(), Some("L3"));
    // Seen from L3, its joints A and B stay where they are over the run while the real ground
    // pivot O2 moves.
    let first = app.joint_positions();
    let mut o2_moved = 0.0f64;
    for k in [45, 120, 250] {
        h.state_mut().execute(Command::Seek(k));
        let pos = h.state().joint_positions();
        for j in [2, 3] {
            assert!(
                (pos[j].1 - first[j].1).length() < 1e-12,
                "step {k}: {} moved",
                pos[j].0
            );
        }
        o2_moved = o2_moved.max((pos[0].1 - first[0].1).length());
    }
    assert!(o2_moved > 1.0, "{o2_moved}");
}

#[test]
fn undo_and_redo_of_every_kind_of_edit() {
    let mut h = harness();
    new_empty(&mut h);
    key(&mut h, egui::Key::J);
    click(&mut h, DVec2::new(0.0, 0.0));
    click(&mut h, DVec2::new(2.0, 0.0));
    key(&mut h, egui::Key::L);
    drag(&mut h, DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0));
    key(&mut h, egui::Key::G);
    click(&mut h, DVec2::new(0.0, 0.0));
    let full = h.state().doc.sketch.clone();
    assert_eq!((full.joints.len(), full.links.len()), (2, 1));
    // Back through ground, link, second joint, first joint.
    for (joints, links, grounds) in [(2, 1, 0), (2, 0, 0), (1, 0, 0), (0, 0, 0)] {
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
        h.run_steps(2);
        let s = &h.state().doc.sketch;
        let g = s.joints.iter().filter(|j| j.ground).count();
        assert_eq!((s.joints.len(), s.links.len(), g), (joints, links, grounds));
    }
    for _ in 0..4 {
        h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
        h.run_steps(2);
    }
    assert_eq!(h.state().doc.sketch, full);
    // Delete the link with the delete tool; undo brings it back.
    key(&mut h, egui::Key::X);
    click(&mut h, DVec2::new(1.0, 0.0));
    assert!(h.state().doc.sketch.links.is_empty());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().doc.sketch, full);
}

#[test]
fn every_example_opens_and_solves() {
    let mut h = harness();
    for (name, text) in EXAMPLES {
        h.state_mut().open_example(name, text);
        h.run_steps(2);
        let app = h.state();
        assert!(app.is_current(), "{name}: {:?}", app.error);
        assert!(app.status.is_empty(), "{name}: {}", app.status);
        let scene = app.build_scene();
        assert!(!scene.pins.is_empty(), "{name}");
    }
}

#[test]
fn an_unsolvable_sketch_shows_why_and_keeps_the_last_good_state() {
    let mut h = harness();
    let good = h.state().solved.as_ref().unwrap().run.states[0].clone();
    // Free the ground pivot O4: the four-bar becomes a chain with too few constraints.
    h.state_mut()
        .execute(Command::Select(Some(nbar_app::ui::document::Item::Joint(
            "O4".into(),
        ))));
    h.run_steps(2);
    h.get_by_label("Ground pivot").click();
    h.run_steps(2);
    let app = h.state();
    assert!(!app.is_current());
    let err = app.error.clone().unwrap();
    assert!(
        h.query_by_label_contains("Not solvable").is_some(),
        "the canvas says why: {err}"
    );
    let app = h.state();
    assert_eq!(
        app.solved.as_ref().unwrap().run.states[0],
        good,
        "the last good state stays"
    );
    // The canvas draws the sketch as it is now.
    assert_eq!(app.build_scene().pins.len(), 4);
}

#[test]
fn a_bad_file_leaves_the_sketch_and_says_why() {
    let dialogs = Dialogs::default();
    let mut h = harness_with(&dialogs);
    let before = h.state().doc.sketch.clone();
    let dir = std::env::temp_dir().join(format!("nbar-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        "{\"joints\": [ {\"id\": \"A\", \"x\": 1 } ], \"links\": []}",
    )
    .unwrap();
    dialogs.0.borrow_mut().open.push(bad.clone());
    menu(&mut h, "File", "Open…");
    let app = h.state();
    assert_eq!(app.doc.sketch, before);
    assert!(app.status.contains("bad.json"), "{}", app.status);
    // Save as… writes a file that opens back to the same sketch, and becomes the document's file.
    let good = dir.join("good.json");
    dialogs.0.borrow_mut().save.push(good.clone());
    menu(&mut h, "File", "Save as…");
    assert_eq!(h.state().doc.path.as_deref(), Some(good.to_str().unwrap()));
    assert!(!h.state().doc.dirty);
    menu(&mut h, "File", "New");
    assert!(h.state().doc.sketch.joints.is_empty());
    dialogs.0.borrow_mut().open.push(good.clone());
    menu(&mut h, "File", "Open…");
    assert_eq!(h.state().doc.sketch, before);
    // A cancelled Save as… writes nothing and keeps the file.
    menu(&mut h, "File", "Save as…");
    assert_eq!(h.state().doc.path.as_deref(), Some(good.to_str().unwrap()));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn exports_of_the_run() {
    let h = harness();
    let csv = String::from_utf8(h.state().export_bytes(Export::Csv).unwrap()).unwrap();
    // Plain RFC 4180: the header, one row per step, as many fields each; no comment lines.
    let table: Vec<&str> = csv.lines().collect();
    assert_eq!(table.len(), 1 + 361);
    assert!(table[0].starts_with("step,t,"), "{}", &csv[..200]);
    assert!(!csv.contains('#'));
    let fields = table[0].split(',').count();
    assert!(table.iter().all(|r| r.split(',').count() == fields));
    assert!(table[0].contains("L2.theta"), "{}", table[0]);
    let mcap = h.state().export_bytes(Export::Mcap).unwrap();
    assert_eq!(&mcap[..8], b"\x89MCAP0\r\n");
    let png = h.state().export_bytes(Export::Png).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // The drawing for fabrication: every joint a hole.
    let dxf = String::from_utf8(h.state().export_bytes(Export::Dxf).unwrap()).unwrap();
    assert!(dxf.starts_with("  0\nSECTION\n") && dxf.ends_with("  0\nEOF\n"));
    assert_eq!(
        dxf.matches("\nHOLES\n").count(),
        1 + h.state().doc.sketch.joints.len()
    );
}

/// View → Tolerance bands around traces, with B traced from the side panel as a person would:
/// the canvas draws B's band (the solver's worst case at every step, holes and lengths within
/// 0.1 % of the size) under its trace; a point of a link has none; unticked, none.
#[test]
fn tolerance_bands_from_the_view_menu() {
    use egui::accesskit::Role;
    let mut h = harness();
    h.get_by_role_and_label(Role::CheckBox, "B").scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::CheckBox, "B").click();
    h.run_steps(2);
    menu(&mut h, "View", "Tolerance bands around traces");
    let app = h.state();
    let t = app.settings.tolerance_bands.expect("the bands are on");
    let solved = app.solved.as_ref().unwrap();
    let m = &solved.mechanism;
    assert!((t - 1e-3 * m.system().size()).abs() < 1e-15);
    let scene = app.build_scene();
    assert_eq!(scene.bands.len(), 1);
    let b = m.system().joint_index("B").unwrap();
    let tolerances = m.uniform_tolerances(t, t).unwrap();
    for (k, state) in solved.run.states.iter().enumerate() {
        assert_eq!(scene.bands[0].points[k], state.joints[b].p);
        assert_eq!(
            scene.bands[0].radii[k],
            m.bands(state, &tolerances).unwrap().worst[b]
        );
    }
    menu(&mut h, "View", "Tolerance bands around traces");
    assert!(h.state().settings.tolerance_bands.is_none());
    assert!(h.state().build_scene().bands.is_empty());
}

/// File → Report (HTML)… writes the design report of the sketch on show, as `nbar report` would:
/// a self-contained page whose input is the sketch as saved, with its four-bar's class.
#[test]
fn writing_the_design_report_from_the_menu() {
    let dialogs = Dialogs::default();
    let mut h = harness_with(&dialogs);
    let dir = std::env::temp_dir().join(format!("nbar-ui-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("four-bar.html");
    dialogs.0.borrow_mut().save.push(out.clone());
    menu(&mut h, "File", "Report (HTML)…");
    h.run_steps(2);
    assert!(h.state().status.starts_with("wrote "), "{}", h.state().status);
    let page = std::fs::read_to_string(&out).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>") && page.trim_end().ends_with("</html>"));
    for id in ["drawing", "facts", "grashof", "frames", "bands", "input"] {
        assert!(page.contains(&format!("id=\"{id}\"")), "no {id}");
    }
    let m = nbar_solver::Mechanism::from_sketch(&h.state().doc.sketch).unwrap();
    let class = m.system().four_bars()[0].class.to_string();
    assert!(page.contains(&format!("<td>{class}</td>")), "{class}");
    assert!(!page.contains("<script"), "no scripts");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// File → Export animation (GIF)… draws the run as the canvas shows it a frame at a time, the
/// sketcher going on meanwhile (the status counts the frames), and writes a looping GIF whose frame
/// count is the run's frames at 30 a second.
#[test]
fn exporting_an_animation_from_the_menu() {
    let dialogs = Dialogs::default();
    let mut h = harness_with(&dialogs);
    let dir = std::env::temp_dir().join(format!("nbar-ui-gif-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("four-bar.gif");
    dialogs.0.borrow_mut().save.push(out.clone());
    let (steps, delay) = h.state().animation_steps().unwrap();
    assert!(steps.len() > 10, "{} frames", steps.len());
    menu(&mut h, "File", "Export animation (GIF)…");
    assert!(
        h.state().status.starts_with("exporting the animation: frame"),
        "{}",
        h.state().status
    );
    let mut frames = 0;
    while !out.exists() {
        h.step();
        frames += 1;
        assert!(frames < 10 * steps.len(), "the export ends: {}", h.state().status);
    }
    assert!(h.state().status.starts_with("wrote "), "{}", h.state().status);
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(std::fs::File::open(&out).unwrap()).unwrap();
    assert_eq!([d.width(), d.height()], [640, 400]);
    let mut n = 0;
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!(f.delay, (delay * 100.0).round() as u16);
        n += 1;
    }
    assert_eq!(n, steps.len());
    assert_eq!(d.repeat(), gif::Repeat::Infinite);
    // The run is a whole turn: its last step, the first pose again, is not a frame of its own.
    let last = h.state().solved.as_ref().unwrap().run.last();
    assert!(*steps.last().unwrap() < last);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The desktop's share link is a whole address: the web sketcher's (`NBAR_WEB_URL`, else where
/// `scripts/web.sh` serves it) with the sketch in the fragment, which decodes back to the sketch.
#[test]
fn the_desktop_share_link_is_a_whole_address() {
    use nbar_app::native::{DEFAULT_WEB_ADDRESS, share_address};
    let h = harness();
    let fragment = nbar_app::ui::share::encode(&h.state().doc.sketch).unwrap();
    let link = share_address(None, &fragment);
    assert_eq!(link, format!("http://127.0.0.1:8080/#{fragment}"));
    assert!(link.starts_with(DEFAULT_WEB_ADDRESS));
    let (_, back) = link.split_once('#').unwrap();
    assert_eq!(nbar_app::ui::share::decode(back).unwrap(), h.state().doc.sketch);
    assert_eq!(
        share_address(Some(" https://example.org/nbar/#s=old "), "s=new"),
        "https://example.org/nbar/#s=new"
    );
    assert_eq!(
        share_address(Some(""), "s=x"),
        format!("{DEFAULT_WEB_ADDRESS}#s=x")
    );
}

/// A mechanism solved by a block (Stephenson III driven from its five-link loop) lists its other
/// assemblies too, and a click on one restarts the run in it, framed.
#[test]
fn the_assemblies_of_a_block_are_listed_and_switched_to() {
    let mut h = harness();
    h.state_mut().open_example(
        "Stephenson III six-bar",
        example("Stephenson III six-bar").unwrap(),
    );
    h.run();
    assert!(h.query_by_label("One configuration assembles here.").is_none());
    assert!(h.query_by_label("#1 assembly").is_some());
    let listed = {
        let app = h.state();
        let l = app.solved.as_ref().unwrap().listing(app.step(), false).unwrap();
        assert_eq!(
            l.index_of(app.state().unwrap()),
            Some(0),
            "the sketch's assembly on show"
        );
        l.list.as_ref().unwrap().len()
    };
    assert!(listed >= 2, "{listed} assemblies");
    let before = h.state().state().unwrap().clone();
    h.get_by_label("#2 assembly").click();
    h.run();
    let app = h.state();
    let now = app.state().unwrap();
    let l = app.solved.as_ref().unwrap().listing(app.step(), false).unwrap();
    assert_eq!(l.index_of(now), Some(1), "{}", app.status);
    assert!(!l.same(now, &before));
    // The run goes on from there in that assembly: every loop closes along it.
    let run = &app.solved.as_ref().unwrap().run;
    assert!(run.states.len() > 100);
    for s in &run.states {
        let [p, _, _] = app
            .solved
            .as_ref()
            .unwrap()
            .mechanism
            .plan()
            .residuals(app.solved.as_ref().unwrap().mechanism.system(), s);
        assert!(p < 1e-12, "{p:e}");
    }
    // Framed: every joint of the new assembly is on the canvas.
    let rect = app.canvas_rect();
    for j in &now.joints {
        assert!(rect.contains(app.screen_of(j.p)), "{:?} outside {rect:?}", j.p);
    }
}

fn snapshot_options() -> egui_kittest::SnapshotOptions {
    // 0.5 % of 1280×800 pixels.
    egui_kittest::SnapshotOptions::new().max_failed_pixels(5120)
}

#[test]
fn snapshot_default_window() {
    let mut h = harness();
    h.run_steps(2);
    h.snapshot_options("ui_default", &snapshot_options());
}

#[test]
fn snapshot_contour_view() {
    let mut h = harness();
    {
        let app = h.state_mut();
        app.open_example("Watt II six-bar", example("Watt II six-bar").unwrap());
        let mut s = app.settings.clone();
        s.contour.on = true;
        s.contour.options.quantity = nbar_app::solver::contour::Quantity::Omega;
        s.traces = vec![nbar_app::ui::TraceSpec::Joint("D".into())];
        app.execute(Command::Settings(Box::new(s)));
        app.execute(Command::Seek(40));
    }
    h.run_steps(3);
    h.snapshot_options("ui_contour", &snapshot_options());
}

/// The plot with series of three units: three subplots stacked on one time axis, each with its
/// unit on its y axis.
#[test]
fn snapshot_plots_one_axis_per_unit() {
    let mut h = harness();
    {
        let app = h.state_mut();
        use nbar_app::ui::series::Value;
        app.plots.series = vec![
            Value::Theta(1),
            Value::Theta(2),
            Value::Omega(1),
            Value::Omega(2),
            Value::X(3),
        ];
    }
    h.get_by_label("Plot").click();
    h.run_steps(3);
    assert!(h.state().plots.show_plot);
    h.snapshot_options("ui_plots", &snapshot_options());
}

#[test]
fn a_limit_position_is_shown_where_the_driver_reverses() {
    let mut h = harness();
    h.state_mut()
        .open_example("Triple rocker", example("Triple rocker").unwrap());
    h.run_steps(2);
    let (step, value) = {
        let app = h.state();
        assert!(app.is_current(), "{:?}", app.error);
        let run = &app.solved.as_ref().unwrap().run;
        run.limit_before(run.last())
            .expect("a triple rocker reaches a limit")
    };
    assert!(
        h.query_by_label_contains("Limit position").is_none(),
        "not yet at step 0"
    );
    h.state_mut().execute(Command::Seek(step + 1));
    h.run_steps(2);
    let text = format!("Limit position at {:.4}°", value.to_degrees());
    assert!(
        h.query_by_label_contains(&text).is_some(),
        "the canvas shows `{text}`"
    );
    assert!(h.query_by_label_contains("the driver reversed there").is_some());
}

#[test]
fn typing_a_link_angle_and_length_in_the_inspector_reshapes_and_resolves() {
    let mut h = harness();
    four_bar_view(&mut h);
    key(&mut h, egui::Key::S);
    // The crank L2 runs from O2 (0, 0) to A (2, 0): click its middle to select it.
    click(&mut h, DVec2::new(1.0, 0.0));
    assert_eq!(
        h.state().selection,
        Some(nbar_app::ui::document::Item::Link("L2".into()))
    );
    type_into(&mut h, "angle (°)", "30");
    type_into(&mut h, "length", "2.5");
    // Each confirmed entry is an undo step of its own, even in the same field.
    type_into(&mut h, "length", "2.6");
    let length_of_l2 = |h: &Harness<'_, NbarApp>| {
        let s = &h.state().doc.sketch;
        let at = |id: &str| {
            s.joints
                .iter()
                .find(|j| j.id == id)
                .map(|j| DVec2::new(j.x, j.y))
                .unwrap()
        };
        (at("A") - at("O2")).length()
    };
    assert!((length_of_l2(&h) - 2.6).abs() < 1e-12);
    h.state_mut().execute(Command::Undo);
    assert!((length_of_l2(&h) - 2.5).abs() < 1e-12, "{}", length_of_l2(&h));
    h.state_mut().execute(Command::Redo);
    let app = h.state();
    let a = app.doc.sketch.joints.iter().find(|j| j.id == "A").unwrap();
    let want = DVec2::new(30f64.to_radians().cos(), 30f64.to_radians().sin()) * 2.6;
    assert!(
        (DVec2::new(a.x, a.y) - want).length() < 1e-9,
        "A at ({}, {})",
        a.x,
        a.y
    );
    assert!(app.is_current(), "{:?}", app.error);
    let st = app.state().unwrap();
    assert!((st.joints[2].p - want).length() < 1e-9);
}

/// The paper draws the frame as link 1, and so do users: a four-bar drawn with its ground link too
/// (J4–J1), every click a little off the joint it means, solves with the crank driven and turns.
#[test]
fn a_four_bar_drawn_with_its_ground_link_solves() {
    let mut h = harness();
    new_empty(&mut h);
    key(&mut h, egui::Key::J);
    let pts = FOUR_BAR_JOINTS;
    for p in pts {
        click(&mut h, p);
    }
    // Near, not on: a tenth of a unit (5 px) off.
    let off = DVec2::new(0.08, -0.06);
    key(&mut h, egui::Key::L);
    for k in 0..4 {
        drag(&mut h, pts[k] + off, pts[(k + 1) % 4] - off);
    }
    assert_eq!(
        h.state().doc.sketch.joints.len(),
        4,
        "no joint stacked on another"
    );
    assert_eq!(h.state().doc.sketch.links.len(), 4, "{:?}", h.state().status);
    key(&mut h, egui::Key::G);
    click(&mut h, pts[0] - off);
    click(&mut h, pts[3] + off);
    let app = h.state();
    assert!(app.is_current(), "{:?}", app.error);
    let solved = app.solved.as_ref().unwrap();
    let m = &solved.mechanism;
    assert_eq!(m.system().loops.len(), 1, "the ground link is part of the frame");
    let d = &nbar_app::ui::document::effective_drivers(&app.doc.sketch)[0];
    assert_eq!((d.link(), d.about_toward().0), (Some("L1"), Some("J1")));
    assert!(solved.run.states.len() > 300, "{}", solved.run.states.len());
}

/// A parallelogram turns through its change points on the parallelogram branch, and the canvas says
/// so once the cursor has passed one; choosing Play → At a change point: switch re-runs it on the
/// other branch (the coupler turns: an anti-parallelogram), and the canvas says that instead.
#[test]
fn a_change_point_is_shown_and_the_other_branch_can_be_chosen() {
    let mut h = harness();
    let text = r#"{"form":"sketch","name":"parallelogram","joints":[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":4,"y":0,"ground":true},{"id":"A","x":0,"y":1.5},{"id":"B","x":4,"y":1.5}],"links":[{"id":"crank","joints":["O2","A"]},{"id":"coupler","joints":["A","B"]},{"id":"rocker","joints":["O4","B"]}],"drivers":[{"kind":"angle","link":"crank","about":"O2","omega":1.0,"alpha":0.0}]}"#;
    h.state_mut().execute(Command::OpenText {
        name: "parallelogram.json".into(),
        text: text.into(),
        path: None,
    });
    h.run_steps(2);
    let coupler_turn = |app: &NbarApp| {
        let solved = app.solved.as_ref().unwrap();
        let sys = solved.mechanism.system();
        let (a, b) = (sys.joint_index("A").unwrap(), sys.joint_index("B").unwrap());
        solved
            .run
            .states
            .iter()
            .map(|s| {
                let d = s.joints[b].p - s.joints[a].p;
                d.y.atan2(d.x).abs()
            })
            .fold(0.0f64, f64::max)
    };
    assert!(h.state().is_current(), "{:?}", h.state().error);
    assert!(coupler_turn(h.state()) <= 1e-9, "the parallelogram stays one");
    assert!(
        h.query_by_label_contains("Change point at").is_none(),
        "not yet at step 0"
    );
    h.state_mut().execute(Command::Seek(200));
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("Change point at 180.0000° (before step 90): two branches meet; following")
            .is_some(),
        "the canvas names the change point"
    );
    h.get_by_label("switch").click();
    h.run_steps(3);
    assert!(h.state().settings.run.switch_at_change_point);
    assert!(h.state().is_current(), "{:?}", h.state().error);
    assert!(
        coupler_turn(h.state()) > 0.5,
        "the other branch: the coupler turns"
    );
    h.state_mut().execute(Command::Seek(200));
    h.run_steps(2);
    assert!(h.query_by_label_contains("took the other branch").is_some());
}

/// A frame during playback solves nothing: the run is computed ahead, and with ghosts on the other
/// configurations of every step are solved once, before the first frame of play; paused, a step's
/// configurations are solved when it is first shown and not again.
#[test]
fn a_frame_during_playback_solves_nothing() {
    let mut h = harness();
    for ghosts in [false, true] {
        if ghosts {
            h.get_by_label("Show the others ghosted").click();
            h.run_steps(2);
        }
        h.get_by_role_and_label(egui::accesskit::Role::Button, "Play")
            .click();
        h.run_steps(2);
        let (before, from) = (h.state().solves(), h.state().playback.cursor);
        for _ in 0..40 {
            h.step();
        }
        let app = h.state();
        assert!(app.playback.playing);
        assert!(
            (app.playback.cursor - from).abs() > 5.0,
            "it played: {from} → {}",
            app.playback.cursor
        );
        assert_eq!(app.solves(), before, "ghosts {ghosts}: frames of playback solved");
        // Playing, the configurations panel shows the step's list (solved ahead) or says why not.
        if ghosts {
            assert!(h.query_by_label("#2 roots −").is_some() || h.query_by_label("#2 roots +").is_some());
        } else {
            assert!(
                h.query_by_label("Pause to list the configurations here.")
                    .is_some()
            );
        }
        h.get_by_label("Pause").click();
        h.run_steps(2);
        // Paused on a step, its configurations are listed (solved once), then frames solve nothing.
        assert!(h.query_by_label_contains("#1 roots").is_some());
        let paused = h.state().solves();
        h.run_steps(5);
        assert_eq!(h.state().solves(), paused);
    }
}

/// A failure of the canvas's paint callback (which has no caller to return it to) reaches the
/// status line on the next frame, once.
#[test]
fn a_canvas_that_cannot_be_drawn_says_so_in_the_status_line() {
    use egui_kittest::wgpu::{WgpuTestRenderer, create_render_state, default_wgpu_setup};
    use nbar_app::render::gpu::{RenderError, Renderer};
    let rs = create_render_state(default_wgpu_setup(), Default::default());
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .renderer(WgpuTestRenderer::from_render_state(rs.clone()))
        .build_eframe(|cc| NbarApp::new(cc, Box::new(Dialogs::default()), None));
    h.run_steps(3);
    assert_eq!(h.state().status, "");
    rs.renderer
        .read()
        .callback_resources
        .get::<Renderer>()
        .expect("the app installs its renderer")
        .note_failure(&RenderError::Readback("lost".into()));
    h.run_steps(1);
    assert!(
        h.state().status.contains("the canvas could not be drawn") && h.state().status.contains("lost"),
        "{}",
        h.state().status
    );
    h.state_mut().status.clear();
    h.run_steps(2);
    assert_eq!(h.state().status, "", "a failure is reported once");
}

/// Each panel's widgets, the menus and the keyboard act through commands: one action, one command,
/// applied once at the end of its frame.
#[test]
fn each_panel_acts_by_one_command_applied_once() {
    use egui::accesskit::Role;
    use nbar_app::ui::document::Item;
    let mut h = harness();
    type Expect = fn(&Command) -> bool;
    let check = |h: &mut Harness<'_, NbarApp>, what: &str, expect: Expect| {
        let applied = &h.state().applied;
        assert!(
            applied.len() == 1 && expect(&applied[0]),
            "{what}: applied {applied:?}"
        );
    };
    h.get_by_label("Joint").click();
    h.run_steps(2);
    check(&mut h, "tool", |c| *c == Command::Tool(Tool::Joint));
    menu(&mut h, "View", "Fit to view");
    check(&mut h, "menu", |c| *c == Command::Fit);
    h.state_mut()
        .execute(Command::Select(Some(Item::Joint("O4".into()))));
    h.run_steps(2);
    h.get_by_label("Ground pivot").click();
    h.run_steps(2);
    check(&mut h, "inspector", |c| {
        matches!(
            c,
            Command::Edit {
                edit: Edit::SetGround { ground: false, .. },
                merge: None
            }
        )
    });
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    check(&mut h, "undo key", |c| *c == Command::Undo);
    assert!(h.state().is_current(), "{:?}", h.state().error);
    h.get_by_label("Step >|").click();
    h.run_steps(2);
    check(&mut h, "play panel", |c| *c == Command::StepBy(1));
    // Below the inspector, which a joint's dynamics make tall: scrolled to, as a person would.
    h.get_by_label("#2 roots −").scroll_to_me();
    h.run();
    h.get_by_label("#2 roots −").click();
    h.run_steps(2);
    check(&mut h, "configurations", |c| {
        matches!(c, Command::SwitchConfiguration(_))
    });
    key(&mut h, egui::Key::Escape);
    check(&mut h, "escape", |c| *c == Command::Escape);
    h.get_by_label("L3 as ground").click();
    h.run_steps(2);
    check(&mut h, "inversion", |c| *c == Command::SeeFrom(Some("L3".into())));
    // The traces are at the foot of the side panel: scrolled to, as a person would.
    h.get_by_role_and_label(Role::CheckBox, "B").scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::CheckBox, "B").click();
    h.run_steps(2);
    check(
        &mut h,
        "traces",
        |c| matches!(c, Command::Settings(s) if s.traces == [nbar_app::ui::TraceSpec::Joint("B".into())]),
    );
    h.get_by_label("Colour links by").click();
    h.run_steps(2);
    check(
        &mut h,
        "contours",
        |c| matches!(c, Command::Settings(s) if s.contour.on),
    );
    h.get_by_label("Plot").click();
    h.run_steps(2);
    check(
        &mut h,
        "bottom panel",
        |c| matches!(c, Command::Plots(p) if p.show_plot),
    );
    key(&mut h, egui::Key::Space);
    check(&mut h, "keyboard", |c| *c == Command::Play(true));
    let app = h.state();
    assert!(app.playback.playing && app.settings.contour.on && app.plots.show_plot);
    assert_eq!(app.settings.ground.as_deref(), Some("L3"));
}

/// Dragging a joint of Jansen's leg re-solves the whole run at every move without planning again:
/// the plan made when the linkage opened is refitted to each new geometry.
#[test]
fn a_drag_on_jansens_leg_keeps_the_plan() {
    let mut h = harness();
    h.state_mut().execute(Command::OpenText {
        name: "Jansen linkage".into(),
        text: example("Jansen linkage").unwrap().into(),
        path: None,
    });
    h.run_steps(3);
    let (plans, before) = (h.state().plans(), h.state().doc.sketch.clone());
    let e = before.joints.iter().find(|j| j.id == "E").unwrap();
    let from = DVec2::new(e.x, e.y);
    let grid = h.state().settings.view.grid_step();
    key(&mut h, egui::Key::S);
    drag(&mut h, from, from + DVec2::new(grid, grid));
    let app = h.state();
    assert_ne!(app.doc.sketch, before, "the joint moved");
    assert!(app.is_current(), "{:?}", app.error);
    let st = app.state().unwrap();
    let e_now = app.doc.sketch.joints.iter().find(|j| j.id == "E").unwrap();
    let k = app
        .solved
        .as_ref()
        .unwrap()
        .mechanism
        .system()
        .joint_index("E")
        .unwrap();
    assert!(
        (st.joints[k].p - DVec2::new(e_now.x, e_now.y)).length() < 1e-9,
        "solved where dragged"
    );
    assert_eq!(
        app.plans(),
        plans,
        "the drag refitted the plan instead of planning again"
    );
    // Another mechanism is planned anew.
    h.state_mut()
        .open_example("Four-bar crank-rocker", example("Four-bar crank-rocker").unwrap());
    assert!(h.state().is_current());
    assert_eq!(h.state().plans(), plans + 1);
}

/// File → New after a big example leaves nothing of it on show: the canvas gives a hint in the
/// sketcher's words, the panels wait for a sketch that solves; a sketch without a pivot is told
/// which tool makes one.
#[test]
fn file_new_after_a_big_example_shows_nothing_stale() {
    let mut h = harness();
    h.state_mut().execute(Command::OpenText {
        name: "Stephenson III".into(),
        text: example("Stephenson III six-bar").unwrap().into(),
        path: None,
    });
    h.run_steps(3);
    assert!(h.query_all_by_label_contains("as ground").count() > 1);
    menu(&mut h, "File", "New");
    assert!(
        h.query_by_label_contains("An empty sketch: J places joints")
            .is_some()
    );
    assert!(
        h.query_by_label("Nothing to play until the sketch solves.")
            .is_some()
    );
    assert_eq!(
        h.query_all_by_label_contains("as ground").count(),
        0,
        "no inversion of the old links"
    );
    assert!(
        h.query_by_label_contains("driver θ").is_none(),
        "no driver of the old sketch"
    );
    h.run();
    h.get_by_label("Plot").click();
    h.run_steps(2);
    assert!(h.state().plots.show_plot, "{:?}", h.state().applied);
    assert!(
        h.query_by_label("Nothing to plot until the sketch solves.")
            .is_some()
    );
    // Two joints and a link, nothing fixed.
    h.state_mut().execute(Command::View(View {
        centre: [3.0, 2.0],
        zoom: 50.0,
    }));
    key(&mut h, egui::Key::L);
    drag(&mut h, DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0));
    assert_eq!(h.state().doc.sketch.links.len(), 1);
    assert!(
        h.query_by_label_contains("make a joint a ground pivot with the Ground tool (G)")
            .is_some(),
        "{:?}",
        h.state().error
    );
    assert!(
        h.query_by_label_contains("\"ground\": true").is_none(),
        "no file-format wording"
    );
}

/// Zoomed in, a pin is drawn larger than the least pick radius: a link started on the pin's rim
/// starts from that joint (no joint stacked on it), and a click that snaps onto a joint selects it.
#[test]
fn a_link_started_on_a_pins_rim_starts_from_that_joint() {
    let mut h = harness();
    new_empty(&mut h);
    for x in [0.0, 1.0] {
        h.state_mut().execute(Command::edit(Edit::AddJoint {
            at: DVec2::new(x, 0.0),
        }));
    }
    h.state_mut().execute(Command::View(View {
        centre: [0.05, 0.0],
        zoom: 2000.0,
    }));
    h.run_steps(2);
    let pin = h.state().build_scene().pins[0].radius * 2000.0;
    assert!(pin > 15.0, "the pin is drawn {pin} points wide at this zoom");
    key(&mut h, egui::Key::L);
    // 22 points above the centre of J1: on its pin, outside the least pick radius.
    drag(&mut h, DVec2::new(0.0, 0.011), DVec2::new(0.1, 0.0));
    let s = &h.state().doc.sketch;
    assert_eq!(s.joints.len(), 3, "{:?}", s.joints);
    assert_eq!(s.links.len(), 1);
    assert_eq!(s.links[0].joints, ["J1", "J3"]);
    // The joint tool on the rim selects the joint instead of placing one on it.
    key(&mut h, egui::Key::J);
    click(&mut h, DVec2::new(0.0, -0.011));
    assert_eq!(h.state().doc.sketch.joints.len(), 3);
    assert_eq!(
        h.state().selection,
        Some(nbar_app::ui::document::Item::Joint("J1".into()))
    );
}

/// The canvas keeps its place whether or not the sketch solves (the side panel does not grow when
/// the Play panel fills in), so a joint is where the last frame drew it.
#[test]
fn the_canvas_keeps_its_place_when_the_sketch_starts_to_solve() {
    let mut h = harness();
    h.run();
    let solved = h.state().canvas_rect();
    menu(&mut h, "File", "New");
    h.run();
    assert_eq!(h.state().canvas_rect(), solved, "an empty sketch");
    h.state_mut()
        .open_example("Watt II six-bar", example("Watt II six-bar").unwrap());
    h.run();
    assert_eq!(h.state().canvas_rect(), solved, "a six-bar");
}

/// Readouts where the eye is: hovering a joint shows its position, |v| and |a|; hovering a link its
/// θ, ω and α; anywhere the pointer's world point — at the foot of the canvas.
#[test]
fn hovering_a_joint_or_a_link_reads_out_its_values() {
    let mut h = harness();
    four_bar_view(&mut h);
    // Near A (2, 0), not on it: the crank's tip moves at |v| = 2 · 1 rad/s.
    h.hover_at(h.state().screen_of(DVec2::new(2.05, 0.03)));
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("joint A: (2.0000, 0.0000), |v| = 2.0000")
            .is_some(),
        "the readout names A"
    );
    // The middle of the coupler A–B, whose ω is −0.5 rad/s at the start (the loop table's).
    let (a, b) = {
        let st = h.state().state().unwrap();
        (st.joints[2].p, st.joints[3].p)
    };
    h.hover_at(h.state().screen_of((a + b) * 0.5));
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("link L3: θ = 106.602°, ω = -0.5000 rad/s")
            .is_some()
    );
    h.hover_at(h.state().screen_of(DVec2::new(4.5, 4.5)));
    h.run_steps(2);
    assert!(h.query_by_label_contains("x = 4.5000, y = 4.5000").is_some());
}

/// The inspector shows the selected item's live values, which follow the step on show.
#[test]
fn the_inspector_shows_live_values() {
    let mut h = harness();
    four_bar_view(&mut h);
    // Select the crank's tip A near (2, 0), not on it.
    click(&mut h, DVec2::new(2.06, -0.04));
    assert!(
        h.query_by_label_contains("now (step 0): (2.0000, 0.0000), |v| = 2.0000")
            .is_some(),
        "{:?}",
        h.state().selection
    );
    h.get_by_label("Step >|").click();
    h.run_steps(2);
    let now = {
        let app = h.state();
        let a = app.state().unwrap().joints[2].p;
        format!("now (step 1): ({:.4}, {:.4})", a.x, a.y)
    };
    assert!(h.query_by_label_contains(&now).is_some(), "{now}");
    // The coupler: its θ and rates.
    let (a, b) = {
        let st = h.state().state().unwrap();
        (st.joints[2].p, st.joints[3].p)
    };
    click(&mut h, (a + b) * 0.5 + DVec2::new(0.03, 0.0));
    assert!(h.query_by_label_contains("now (step 1): θ = ").is_some());
    assert!(h.query_by_label_contains("Link L3: A–B").is_some());
}

/// View → All inversions side by side: a thumbnail per choice of ground, each named by the link
/// fixed, over the canvas and clear of the tools; a click on one sees the mechanism from that link.
#[test]
fn the_inversions_window_names_each_ground_and_leaves_the_tools_free() {
    let mut h = harness();
    h.run();
    menu(&mut h, "View", "All inversions side by side");
    key(&mut h, egui::Key::Escape);
    h.run();
    for name in ["the real ground fixed", "L2 fixed", "L3 fixed", "L4 fixed"] {
        assert!(h.query_by_label(name).is_some(), "{name}");
    }
    let canvas = h.state().canvas_rect();
    let thumb = h.get_by_label("L3 fixed").rect();
    assert!(
        thumb.left() >= canvas.left(),
        "the window opens over the canvas: {thumb:?} / {canvas:?}"
    );
    assert!(
        h.get_by_label("Select").rect().right() < canvas.left(),
        "the tools stay uncovered"
    );
    // The thumbnail above the label: a click on it sees the mechanism from L3.
    let above = egui::pos2(thumb.center().x, thumb.top() - 40.0);
    h.hover_at(above);
    h.step();
    h.drag_at(above);
    h.step();
    h.drop_at(above);
    h.run_steps(3);
    assert_eq!(h.state().settings.ground.as_deref(), Some("L3"));
    h.snapshot_options("ui_inversions", &snapshot_options());
}

/// A person turns the instant centres on in the View menu, then the centrodes, unticks one pair in
/// the side panel,
/// and plots the four-bar's transmission angle and mechanical advantage from the plot's menu: the
/// canvas marks the two secondary centres where the solver puts them, draws their centrodes, then
/// one; the plotted μ is the four-bar's transmission angle at every step.
#[test]
fn instant_centres_and_four_bar_series_from_the_panels() {
    let mut h = harness();
    // The side panel scrolled down, as with the wheel, until the item is on screen.
    let scroll_to = |h: &mut Harness<'_, NbarApp>, label: &str| {
        for _ in 0..20 {
            if h.get_by_label(label).rect().max.y < SIZE.y - 10.0 {
                break;
            }
            h.get_by_label(label).scroll_down();
            h.run_steps(2);
        }
        // Until the scrolling has settled.
        h.run_steps(10);
    };
    menu(&mut h, "View", "Instant centres");
    assert!(h.state().settings.centres.show, "the box is ticked");
    let scene = h.state().build_scene();
    assert_eq!(
        scene.centres.len(),
        2,
        "the four-bar's I₁₃ and I₂₄: {:?}",
        scene.centres
    );
    assert!(scene.centrodes.is_empty());
    {
        let app = h.state();
        let m = &app.solved.as_ref().unwrap().mechanism;
        let c = nbar_solver::Centres::new(m.system());
        let state = app.state().unwrap();
        for mark in &scene.centres {
            let k = (0..c.pairs.len()).find(|&k| c.label(k) == mark.label).unwrap();
            assert_eq!(c.centre(k, state).point(), Some(mark.at), "{}", mark.label);
        }
    }
    menu(&mut h, "View", "Centrodes");
    assert!(
        h.state().build_scene().centrodes.len() >= 4,
        "fixed and moving, two pairs"
    );
    // The pointer near (not on) I₁₃'s mark at step 40: Kennedy's lines through it and its pair's
    // name.
    h.state_mut().execute(Command::Seek(40));
    h.run_steps(2);
    {
        let app = h.state();
        let scene = app.build_scene();
        let mark = scene.centres.iter().find(|c| c.label == "I₁₃").unwrap();
        let s = app.screen_of(mark.at) + egui::vec2(3.0, -2.0);
        h.hover_at(s);
    }
    h.run_steps(3);
    h.snapshot_options("ui_kennedy_lines", &snapshot_options());
    assert!(h.query_by_label("Pairs (2 of 6)").is_some());
    scroll_to(&mut h, "I₂₄ L2 – L4");
    h.get_by_label("I₂₄ L2 – L4").click();
    h.run_steps(3);
    let scene = h.state().build_scene();
    assert_eq!(
        scene.centres.iter().map(|c| c.label.as_str()).collect::<Vec<_>>(),
        ["I₁₃"]
    );
    assert_eq!(
        h.state().settings.centres.pairs,
        Some(vec![("ground".into(), "L3".into())])
    );
    // The run exported as CSV carries the centres the layer shows.
    let csv = String::from_utf8(h.state().export_bytes(Export::Csv).unwrap()).unwrap();
    let header = csv.lines().find(|l| l.starts_with("step,")).unwrap();
    assert!(header.ends_with(",I1_3.x,I1_3.y,I1_3.at_infinity"), "{header}");

    h.get_by_label("Plot").click();
    h.run_steps(2);
    for item in ["Transmission angle μ", "Mechanical advantage ω_in/ω_out"] {
        h.get_by_label("Add series").click();
        h.run_steps(2);
        h.get_by_label("Four-bar loops").click();
        h.run_steps(2);
        h.get_by_label_contains("loop ").click();
        h.run_steps(2);
        h.get_by_label(item).click();
        h.run_steps(2);
    }
    let app = h.state();
    let m = &app.solved.as_ref().unwrap().mechanism;
    let fb = &m.system().four_bars()[0];
    let run = &app.solved.as_ref().unwrap().run;
    let n = app.plots.series.len();
    use nbar_app::ui::series::Value;
    assert!(
        matches!(app.plots.series[n - 2], Value::Transmission { .. }),
        "{:?}",
        app.plots.series
    );
    assert!(matches!(app.plots.series[n - 1], Value::Advantage { .. }));
    for s in &run.states {
        let mu = app.plots.series[n - 2].of(s);
        assert!((mu - fb.transmission_angle(s).to_degrees()).abs() < 1e-12);
        let ma = app.plots.series[n - 1].of(s);
        if let Some(ratio) = fb.velocity_ratio(m.system(), s) {
            assert!(
                (ma * ratio - 1.0).abs() < 1e-9,
                "MA {ma} × ω ratio from the centres {ratio}"
            );
        }
    }
}

/// An open 2R arm drawn from empty as a person would (joints, two links, the ground pivot, each
/// click a little off the joint meant) solves at once: its end is closed by the virtual vector and
/// both joints are driven. Driving the end along a line from the inspector takes the place of the
/// joints' drivers; the arm then has two configurations (elbow up and down), the end stays on the
/// line in both, and undriving the end gives the joints their drivers back.
#[test]
fn an_open_arm_is_drawn_driven_at_its_end_and_switched_between_elbows() {
    let mut h = harness();
    new_empty(&mut h);
    key(&mut h, egui::Key::J);
    let (o, a, e) = (DVec2::new(0.0, 0.0), DVec2::new(2.0, 1.0), DVec2::new(3.0, 3.0));
    for p in [o, a, e] {
        click(&mut h, p);
    }
    key(&mut h, egui::Key::L);
    let off = DVec2::new(0.04, -0.03);
    drag(&mut h, o + off, a - off);
    drag(&mut h, a + off, e - off);
    key(&mut h, egui::Key::G);
    click(&mut h, o - off);
    let app = h.state();
    assert!(app.is_current(), "{:?}", app.error);
    let m = &app.solved.as_ref().unwrap().mechanism;
    assert!(m.system().vector_index("virtual:J3").is_some());
    assert_eq!(m.system().drivers.len(), 2, "both joints driven by default");
    // Select the end and drive it along a line (+x through its place).
    key(&mut h, egui::Key::S);
    click(&mut h, e + off);
    assert!(h.query_by_label_contains("Free end: virtual:J3").is_some());
    assert!(h.query_by_label_contains("now (step 0): r = 4.2426").is_some());
    h.get_by_label("Along a line").click();
    h.run_steps(3);
    let app = h.state();
    assert!(app.is_current(), "{:?}", app.error);
    let drivers = nbar_app::ui::document::effective_drivers(&app.doc.sketch);
    assert_eq!(drivers.len(), 1, "{drivers:?}");
    assert_eq!(drivers[0].end(), Some("J3"));
    let solved = app.solved.as_ref().unwrap();
    assert_eq!(
        solved.mechanism.plan().branch_count(),
        1,
        "a two-root step: the elbows"
    );
    let j3 = solved.mechanism.system().joint_index("J3").unwrap();
    for st in &solved.run.states {
        assert!(
            (st.joints[j3].p.y - 3.0).abs() < 1e-9,
            "the end leaves the line: {}",
            st.joints[j3].p
        );
    }
    // The other elbow: the end on the same line, the elbow on the other side of O–E.
    let elbow = |h: &Harness<'_, NbarApp>| {
        let st = h.state().state().unwrap();
        let p = |j: usize| st.joints[j].p;
        (p(2) - p(0)).perp_dot(p(1) - p(0)).signum()
    };
    let before = elbow(&h);
    let other = if h.state().state().unwrap().configuration.to_string() == "+" {
        "#2 roots −"
    } else {
        "#1 roots +"
    };
    // Clear the selection (the inspector folds away, the configurations come into view), switch,
    // and select the end again.
    key(&mut h, egui::Key::Escape);
    h.get_by_label(other).click();
    h.run_steps(2);
    assert_eq!(elbow(&h), -before, "elbow flipped");
    let end_now = h.state().state().unwrap().joints[j3].p;
    click(&mut h, end_now - off);
    let st = h.state().state().unwrap();
    assert!((st.joints[j3].p.y - 3.0).abs() < 1e-9);
    // Type the line's direction: 90° (up through the end).
    type_into(&mut h, "line at (°)", "90");
    let app = h.state();
    assert!(app.is_current(), "{:?}", app.error);
    let solved = app.solved.as_ref().unwrap();
    for st in &solved.run.states {
        assert!(
            (st.joints[j3].p.x - 3.0).abs() < 1e-9,
            "the end leaves the line x = 3: {}",
            st.joints[j3].p
        );
    }
    // Up the line the end leaves the arm's reach (2√5 from O) within the run: a limit there, out
    // of reach, and no state beyond it.
    let limit = solved.run.limit_event_before(solved.run.last());
    assert!(
        matches!(limit, Some((_, _, nbar_solver::SolveError::OutOfReach { end, .. })) if end == "J3"),
        "{limit:?}"
    );
    let reach = 2.0 * 5f64.sqrt();
    for st in &solved.run.states {
        assert!(st.joints[j3].p.length() <= reach + 1e-9);
    }
    // Not driven: the joints get their drivers back.
    h.get_by_label("Not driven (its joints are)").click();
    h.run_steps(3);
    let app = h.state();
    assert!(app.is_current(), "{:?}", app.error);
    let drivers = nbar_app::ui::document::effective_drivers(&app.doc.sketch);
    let mut links: Vec<_> = drivers.iter().filter_map(|d| d.link()).collect();
    links.sort();
    assert_eq!(links, ["L1", "L2"]);
    // Through a table of points: a closed diamond from the end, round and round.
    h.get_by_label("Through points").click();
    h.run_steps(3);
    let app = h.state();
    assert!(app.is_current(), "{:?}", app.error);
    let d = nbar_app::ui::document::effective_drivers(&app.doc.sketch);
    assert!(
        d.len() == 1
            && matches!(&d[0], nbar_solver::DriverSpec::Points { closed: true, points, .. } if points.len() == 4),
        "{d:?}"
    );
    let solved = app.solved.as_ref().unwrap();
    let start = solved.run.states[0].joints[j3].p;
    assert!(
        solved
            .run
            .states
            .iter()
            .any(|st| (st.joints[j3].p - start).length() > 0.3),
        "the end goes round"
    );
}

/// A coupler point (a point of a link, not a joint) is picked and dragged on the canvas like a
/// joint, a little off it: the file's point moves, the mechanism solves with it carried rigidly by
/// its link, and its inspector types its place.
#[test]
fn a_point_of_a_link_is_dragged_and_typed_like_a_joint() {
    let mut h = harness();
    let text = nbar_app::ui::example("Coupler point").unwrap();
    let sketch = nbar_app::ui::examples::sketch_of(text).unwrap();
    h.state_mut().execute(Command::Open {
        sketch: Box::new(sketch),
        path: None,
        label: "Coupler point".into(),
    });
    four_bar_view(&mut h);
    key(&mut h, egui::Key::S);
    let p0 = DVec2::new(3.5, 4.5);
    drag(&mut h, p0 + DVec2::new(0.04, 0.03), DVec2::new(4.0, 5.0));
    let app = h.state();
    let p = &app.doc.sketch.points[0];
    assert!(
        (DVec2::new(p.x, p.y) - DVec2::new(4.0, 5.0)).length() < 0.06,
        "P at ({}, {})",
        p.x,
        p.y
    );
    assert!(app.is_current(), "{:?}", app.error);
    let m = &app.solved.as_ref().unwrap().mechanism;
    let (a, b, pj) = (
        m.system().joint_index("A").unwrap(),
        m.system().joint_index("B").unwrap(),
        m.system().joint_index("P").unwrap(),
    );
    let first = &app.solved.as_ref().unwrap().run.states[0];
    let (da, db) = (
        (first.joints[pj].p - first.joints[a].p).length(),
        (first.joints[pj].p - first.joints[b].p).length(),
    );
    for st in &app.solved.as_ref().unwrap().run.states {
        assert!(((st.joints[pj].p - st.joints[a].p).length() - da).abs() < 1e-9);
        assert!(((st.joints[pj].p - st.joints[b].p).length() - db).abs() < 1e-9);
    }
    // Its inspector: what it is, and its x typed.
    assert!(h.query_by_label_contains("P: point of L3").is_some());
    type_into(&mut h, "x", "3.25");
    assert_eq!(h.state().doc.sketch.points[0].x, 3.25);
    assert!(h.state().is_current());
}

/// A coupler point added from the link's inspector: the link L3 selected by a click near its
/// middle, "Add a point" pressed; the point is a point of L3 in the file, selected, and solved with
/// the link.
#[test]
fn a_point_is_added_to_a_link_from_its_inspector() {
    let mut h = harness();
    four_bar_view(&mut h);
    key(&mut h, egui::Key::S);
    let (a, b) = {
        let st = h.state().state().unwrap();
        (st.joints[2].p, st.joints[3].p)
    };
    click(&mut h, (a + b) * 0.5 + DVec2::new(0.03, -0.02));
    assert_eq!(
        h.state().selection,
        Some(nbar_app::ui::document::Item::Link("L3".into()))
    );
    h.get_by_label("Add a point").click();
    h.run_steps(3);
    let app = h.state();
    assert_eq!(app.doc.sketch.points.len(), 1);
    assert_eq!(app.doc.sketch.points[0].on, "L3");
    assert_eq!(
        app.selection,
        Some(nbar_app::ui::document::Item::Joint("P1".into()))
    );
    assert!(app.is_current(), "{:?}", app.error);
    assert!(
        app.solved
            .as_ref()
            .unwrap()
            .mechanism
            .system()
            .joint_index("P1")
            .is_some()
    );
}

/// Forces from the sketcher, as a person sets them up: the coupler selected by a click near it and
/// given a mass typed in, a load typed at B, gravity and the force arrows from the View menu; the
/// crank's inspector then reads the driver torque now, which balances the power the motion needs,
/// and the canvas draws a force arrow at every pin.
#[test]
fn masses_loads_and_gravity_give_the_driver_torque_and_pin_forces() {
    let mut h = harness();
    four_bar_view(&mut h);
    key(&mut h, egui::Key::S);
    let (a, b) = {
        let st = h.state().state().unwrap();
        (st.joints[2].p, st.joints[3].p)
    };
    click(&mut h, (a + b) * 0.5 + DVec2::new(0.03, -0.02));
    type_into(&mut h, "mass", "2");
    click(&mut h, b + DVec2::new(0.04, 0.03));
    type_into(&mut h, "load fy", "-10");
    menu(&mut h, "View", "Gravity (9.81 down)");
    menu(&mut h, "View", "Forces (each pin's, as arrows)");
    let app = h.state();
    let d = app.doc.sketch.dynamics.as_ref().unwrap();
    assert_eq!(d.masses.len(), 1);
    assert_eq!((d.masses[0].link.as_str(), d.masses[0].mass), ("L3", 2.0));
    assert_eq!(d.loads[0].force, Some([0.0, -10.0]));
    assert_eq!(d.gravity, Some([0.0, -9.81]));
    assert!(app.settings.forces && app.is_current(), "{:?}", app.error);
    let red = app
        .build_scene()
        .arrows
        .iter()
        .filter(|a| a.colour == [0.80, 0.12, 0.12, 1.0])
        .count();
    assert_eq!(red, 4, "an arrow at each pin");
    // The crank: its driver torque now, against the power balance.
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    click(&mut h, DVec2::new(1.0, 0.03));
    let solved = h.state().solved.as_ref().unwrap();
    let m = &solved.mechanism;
    let plan = m.force_plan(true).unwrap();
    let st = h.state().state().unwrap();
    let mut f = nbar_solver::forces::Forces::default();
    let t = solved.run.times[h.state().step()];
    plan.solve(m.system(), st, t, &mut f).unwrap();
    assert!(
        (f.input_power - plan.power_needed(st, m.system(), t)).abs() <= 1e-9 * f.input_power.abs().max(1.0)
    );
    let want = format!("now: driver torque {:.4}", f.efforts[0]);
    assert!(h.query_by_label_contains(&want).is_some(), "{want}");
}

/// The dynamics typed in the inspector as a person would (a mass, a centre of mass and an inertia
/// on the coupler, a torque on the rocker, a spring from B to O2 picked from the joint's menu and
/// its stiffness typed, gravity from the View menu), then the driver torque and a pin force plotted
/// from the Forces menu and the plot exported: every row's torque puts in the power the motion
/// needs (the power balance, from the kinematics alone), and the pin force is the solver's.
#[test]
fn dynamics_typed_in_the_inspector_plot_the_driver_torque() {
    let mut h = harness();
    four_bar_view(&mut h);
    key(&mut h, egui::Key::S);
    let (a, b) = {
        let st = h.state().state().unwrap();
        (st.joints[2].p, st.joints[3].p)
    };
    click(&mut h, (a + b) * 0.5 + DVec2::new(0.03, -0.02));
    type_into(&mut h, "mass", "2");
    type_into(&mut h, "centre of mass x", "1.5");
    type_into(&mut h, "inertia about it", "0.75");
    // The rocker O4–B: a resisting torque.
    let o4 = h.state().state().unwrap().joints[1].p;
    click(&mut h, (o4 + b) * 0.5 + DVec2::new(-0.02, 0.03));
    type_into(&mut h, "torque", "-3");
    click(&mut h, b + DVec2::new(0.04, 0.03));
    h.get_by_label("Add a spring to…").click();
    h.run_steps(2);
    h.get_by_label("to O2").click();
    h.run_steps(2);
    type_into(&mut h, "k1 stiffness", "40");
    menu(&mut h, "View", "Gravity (9.81 down)");
    {
        let d = h.state().doc.sketch.dynamics.clone().unwrap();
        let l3 = d.masses.iter().find(|m| m.link == "L3").unwrap();
        assert_eq!((l3.mass, l3.inertia), (2.0, Some(0.75)));
        assert_eq!(l3.com.unwrap()[0], 1.5);
        assert_eq!(d.loads.iter().find_map(|l| l.torque), Some(-3.0));
        assert_eq!(
            (d.springs[0].stiffness, d.springs[0].to.joint()),
            (40.0, Some("O2"))
        );
        assert_eq!(d.gravity, Some([0.0, -9.81]));
    }
    h.get_by_label("Plot").click();
    h.run_steps(2);
    for path in [
        vec!["Forces", "Driver torque (L2)"],
        vec!["Forces", "Pin forces", "pin B on L4"],
    ] {
        h.get_by_label("Add series").click();
        h.run_steps(2);
        for item in path {
            h.get_by_label(item).click();
            h.run_steps(2);
        }
    }
    let app = h.state();
    use nbar_app::ui::series::Value;
    assert!(
        matches!(app.plots.series[..], [.., Value::Effort(0), Value::Reaction(_)]),
        "{:?}",
        app.plots.series
    );
    let csv = String::from_utf8(app.export_bytes(Export::PlotCsv).unwrap()).unwrap();
    let solved = app.solved.as_ref().unwrap();
    let (m, run) = (&solved.mechanism, &solved.run);
    let plan = m.force_plan(true).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let torque_col = header.iter().position(|h| h.starts_with("torque(")).unwrap();
    let pin_col = header.iter().position(|h| *h == "|F| pin B on L4").unwrap();
    let mut f = nbar_solver::forces::Forces::default();
    for (k, row) in csv.lines().skip(1).enumerate() {
        let cells: Vec<&str> = row.split(',').collect();
        let torque: f64 = cells[torque_col].parse().unwrap();
        let (s, t) = (&run.states[k], run.times[k]);
        let need = plan.power_needed(s, m.system(), t);
        let omega = s.vectors[m.system().vector_index("L2").unwrap()].omega;
        assert!(
            (torque * omega - need).abs() <= 1e-9 * need.abs().max(1.0),
            "step {k}"
        );
        plan.solve(m.system(), s, t, &mut f).unwrap();
        let names = plan.reaction_names(m.system());
        let r = names.iter().position(|(j, b)| j == "B" && b == "L4").unwrap();
        assert_eq!(
            cells[pin_col].parse::<f64>().unwrap(),
            f.reactions[r].force.length()
        );
    }
}

/// Design → Synthesis… as a person uses it: targets typed (and one more placed by a click near,
/// not on, a spot of the canvas), Run, the progress, the designs ranked and re-checked, "Use #1"
/// makes the best the document in one step, and Undo brings the sketch back.
#[test]
fn a_four_bar_is_synthesised_from_typed_and_clicked_targets_and_used() {
    let mut h = harness();
    let before = h.state().doc.sketch.clone();
    menu(&mut h, "Design", "Synthesis…");
    assert!(h.state().synthesis.open);
    // A window sizes itself on its first frame and shows on the next.
    h.run_steps(3);
    h.get_by_label("targets (x, y a line; paste CSV)").click();
    h.run_steps(2);
    h.get_by_label("targets (x, y a line; paste CSV)")
        .type_text("3, 3\n2.759, 3.363\n2.372, 3.663\n1.890, 3.862\n");
    h.run_steps(2);
    h.get_by_label("a click on the canvas adds a target").click();
    h.run_steps(2);
    click(&mut h, DVec2::new(1.355, 3.943));
    // A target dragged (from near it) moves: its line of the text changes, no other.
    let pixel = 1.0 / h.state().settings.view.zoom;
    drag(&mut h, DVec2::new(3.0 + pixel, 3.0 - pixel), DVec2::new(3.1, 2.9));
    let first = h.state().synthesis.targets()[0];
    assert!(
        (first - DVec2::new(3.1, 2.9)).length() <= 3.0 * pixel,
        "{first:?}"
    );
    assert!(h.state().synthesis.form.targets.contains("2.759, 3.363\n"));
    h.get_by_label("a click on the canvas adds a target").click();
    h.run_steps(2);
    let targets = h.state().synthesis.targets();
    assert_eq!(targets.len(), 5, "{:?}", h.state().synthesis.form.targets);
    // The clicked target lands where the click was, to a pixel of the view.
    assert!(
        (targets[4] - DVec2::new(1.355, 3.943)).length() <= 2.0 * pixel,
        "{:?}",
        targets[4]
    );
    h.get_by_label("Run").click();
    h.run_steps(2);
    assert!(h.state().synthesis.is_running());
    assert!(h.query_by_label("Cancel").is_some());
    let mut frames = 0;
    while h.state().synthesis.is_running() && frames < 3000 {
        h.step();
        frames += 1;
    }
    h.run_steps(2);
    let s = &h.state().synthesis;
    assert!(!s.is_running(), "still searching after {frames} frames");
    assert!(!s.found.is_empty(), "{}", s.message);
    let best = &s.found[0];
    assert!(best.refused.is_none(), "{:?}", best.refused);
    assert!(best.feasible);
    // Five points with free timing: a four-bar passes through them (up to where the click put the
    // fifth), and the curve drawn is the design's own path.
    assert!(best.objective < 1e-3, "{}", best.objective);
    assert!(best.curve.len() > 100);
    h.get_by_label("Use #1").click();
    h.run_steps(3);
    let used = h.state().doc.sketch.clone();
    assert!(used.points.iter().any(|p| p.id == "C") || used.joints.iter().any(|j| j.id == "C"));
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    // The step is named for what it did.
    menu(&mut h, "Edit", "Undo use synthesized design #1");
    assert_eq!(
        h.state().doc.sketch,
        before,
        "one undo step brings the sketch back"
    );
}

/// Motion through four poses in the Synthesis window: the closed form's designs listed, the
/// Burmester curves drawn over the canvas, and two clicks near (not on) two of their centre points
/// make a four-bar of the two dyads, re-run by the solver through the poses.
#[test]
fn four_poses_draw_burmester_curves_and_two_clicks_pair_a_four_bar() {
    let mut h = harness();
    menu(&mut h, "Design", "Synthesis…");
    h.run_steps(3);
    h.get_by_label("motion (poses)").click();
    h.run_steps(2);
    let field = "poses (x, y, angle° a line; 2 to 5)";
    h.get_by_label(field).click();
    h.run_steps(2);
    h.get_by_label(field)
        .type_text("3.5, 4.5, 106.60155\n4.501939, 4.826051, 89.651288\n4.71478, 4.731346, 75.026952\n4.164684, 4.507714, 67.023629\n");
    h.run_steps(2);
    h.get_by_label("Run").click();
    h.run_steps(3);
    let s = &h.state().synthesis;
    assert!(!s.dyads.is_empty(), "{}", s.message);
    assert!(s.found.iter().any(|f| f.refused.is_none()), "{}", s.message);
    // Two centre points on the canvas, well apart, clicked a little off.
    let rect = h.state().canvas_rect();
    let on: Vec<(usize, egui::Pos2)> = (s.dyads.iter().enumerate())
        .map(|(k, d)| (k, h.state().screen_of(d.centre)))
        .filter(|(_, p)| rect.shrink(20.0).contains(*p))
        .collect();
    let first = on.first().copied().expect("a centre point on the canvas");
    let second = (on.iter())
        .filter(|(_, p)| p.distance(first.1) > 60.0)
        .min_by(|a, b| a.1.distance(first.1).total_cmp(&b.1.distance(first.1)))
        .copied()
        .expect("a second centre point on the canvas");
    let zoom = h.state().settings.view.zoom;
    let (a, b) = (first.0, second.0);
    let off = DVec2::new(1.5, -1.5) / zoom;
    let (pa, pb) = (s.dyads[a].centre + off, s.dyads[b].centre + off);
    click(&mut h, pa);
    assert_eq!(
        h.state().synthesis.picked,
        vec![a],
        "{}",
        h.state().synthesis.message
    );
    click(&mut h, pb);
    let s = &h.state().synthesis;
    assert!(s.picked.is_empty());
    let made = &s.found[0];
    let name = made.sketch.name.clone().unwrap_or_default();
    assert_eq!(
        name,
        format!("four-bar of dyads {} and {}", a + 1, b + 1),
        "{}",
        s.message
    );
    // Through every pose by the solver's run, or the defect named: never silent.
    match &made.refused {
        None => assert!(s.message.ends_with("through every pose"), "{}", s.message),
        Some(why) => assert!(s.message.contains(why.as_str()), "{}", s.message),
    }
    assert!(
        h.state().doc.sketch.joints.iter().all(|j| j.id != "C"),
        "nothing used yet"
    );
}

/// View → "Live view in Foxglove", as a person would: the status line says where it serves; a
/// client (offering the protocol, subscribing to both channels) then gets the steps the sketcher
/// plays — states and scenes, each scene with a sphere per joint — and the connection closes when
/// the item is unchecked.
#[test]
fn the_live_view_serves_what_the_sketcher_plays() {
    use tungstenite::client::IntoClientRequest;
    let mut h = harness();
    menu(&mut h, "View", "Live view in Foxglove");
    let status = h.state().status.clone();
    let addr = status
        .split("ws://")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("no address in the status line: {status}"))
        .to_string();
    let mut request = format!("ws://{addr}").into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.websocket.v1".parse().unwrap());
    let (mut ws, _) = tungstenite::connect(request).unwrap();
    for _ in 0..2 {
        assert!(ws.read().unwrap().is_text(), "the greeting");
    }
    let sub = r#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":2,"channelId":2}]}"#;
    ws.send(tungstenite::Message::text(sub)).unwrap();
    h.run_steps(5);
    h.get_by_role_and_label(egui::accesskit::Role::Button, "Play")
        .click();
    for _ in 0..40 {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let joints = h.state().current().unwrap().mechanism.system().joints.len();
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(std::time::Duration::from_secs(5)))
            .unwrap();
    }
    let (mut states, mut scenes) = (0, 0);
    while states < 10 || scenes < 10 {
        let tungstenite::Message::Binary(b) = ws.read().unwrap() else {
            continue;
        };
        assert_eq!(b[0], 1, "message data");
        match u32::from_le_bytes([b[1], b[2], b[3], b[4]]) {
            1 => states += 1,
            _ => {
                let scene = <foxglove::messages::SceneUpdate as prost::Message>::decode(&b[13..]).unwrap();
                assert_eq!(scene.entities[0].spheres.len(), joints);
                scenes += 1;
            }
        }
    }
    menu(&mut h, "View", "Live view in Foxglove");
    assert!(
        h.state().status.contains("live view stopped"),
        "{}",
        h.state().status
    );
    let closed = (0..20_000).any(|_| ws.read().is_err());
    assert!(closed, "the connection stays open");
}

/// View → "Interference", as a person would, on the Stephenson III six-bar (two of its links, as
/// drawn, sweep through each other): the View menu says how many pairs touch over the run; "Suggest
/// layers" puts the links on layers (one undoable edit, in the sketch's shapes) under which
/// nothing touches, and the menu then says every pair keeps clear; Undo brings the contacts back.
#[test]
fn the_interference_layer_finds_contacts_and_layers_that_remove_them() {
    let mut h = harness();
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Examples").hover();
    h.run_steps(3);
    h.get_by_label("Stephenson III six-bar").click();
    h.run_steps(3);
    menu(&mut h, "View", "Interference (clearances over the run)");
    h.run_steps(2);
    // A check box leaves its menu open; a person opens it again when it has closed.
    if h.query_by_label_contains("pairs touch over the run").is_none() {
        h.get_by_label("View").click();
        h.run_steps(2);
    }
    assert!(
        h.query_by_label_contains("1 of 24 pairs touch over the run")
            .is_some(),
        "{:?}",
        h.state().interference_summary()
    );
    h.get_by_label("Suggest layers").click();
    h.run_steps(3);
    assert!(
        h.state().status.contains("nothing touches"),
        "{}",
        h.state().status
    );
    let shapes = h.state().doc.sketch.shapes.clone().unwrap();
    assert!(shapes.links.values().all(|l| l.layer.is_some()), "{shapes:?}");
    let summary = h.state().interference_summary().unwrap();
    assert!(summary.contains("keep clear"), "{summary}");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(3);
    let summary = h.state().interference_summary().unwrap();
    assert!(summary.contains("1 of 24 pairs touch"), "undone: {summary}");
}
