//! Time from a joint drag event to the scene of the next frame, in the sketcher: the edit (one
//! undoable, merged step), the rebuild (sketch → loops → solve plan → a full 360-step run) and the
//! scene with a full trace of one joint over the run — everything the CPU does before the GPU
//! draws. For the four-bar and Jansen's linkage. No GPU is involved.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec2;
use nbar_app::ui::{Command, Edit, NbarApp, Session, TraceSpec};

#[path = "../src/bench_hooks.rs"]
mod bench_hooks;

fn app_on(text: &str, trace: &str) -> NbarApp {
    let mut app = NbarApp::with_session(Session::default());
    app.open_example("bench", text);
    let mut settings = app.settings.clone();
    settings.traces = vec![TraceSpec::Joint(trace.into())];
    app.execute(Command::Settings(Box::new(settings)));
    assert!(app.is_current(), "{:?}", app.error);
    app
}

fn drag(c: &mut Criterion) {
    let cases = [
        ("four-bar", "Four-bar crank-rocker", "A", "B"),
        ("jansen", "Jansen linkage", "E", "H"),
    ];
    for (name, example, joint, trace) in cases {
        let text = nbar_app::ui::example(example).expect("a shipped example");
        let mut app = app_on(text, trace);
        let start = app
            .doc
            .sketch
            .joints
            .iter()
            .find(|j| j.id == joint)
            .map(|j| DVec2::new(j.x, j.y))
            .unwrap_or_default();
        let mut k = 0u64;
        c.bench_function(&format!("drag_to_scene/{name}"), |b| {
            b.iter(|| {
                // Alternate between two nearby positions so every event changes the sketch.
                k += 1;
                let p = start + DVec2::new(0.0, if k.is_multiple_of(2) { 0.01 } else { -0.01 });
                let edit = Edit::MoveJoint {
                    id: joint.into(),
                    to: p,
                };
                app.execute(Command::merged(edit, "drag"));
                let scene = app.build_scene();
                black_box(scene.traces.len())
            })
        });
        assert!(app.is_current(), "{name}: {:?}", app.error);
        assert_eq!(app.solved.as_ref().map(|s| s.run.states.len()), Some(361));
    }
}

/// The same call the page times in the browser: `jansen_sweeps(20)`, twenty 360-step turns of
/// Jansen's linkage after one parse and plan (divide by 20 for one sweep).
fn sweep(c: &mut Criterion) {
    c.bench_function("jansen_sweeps_20", |b| {
        b.iter(|| black_box(bench_hooks::jansen_sweeps(20)))
    });
}

criterion_group!(benches, drag, sweep);
criterion_main!(benches);
