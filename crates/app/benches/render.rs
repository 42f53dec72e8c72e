//! Frame time of the GPU renderer: scene build + render + readback of one frame, for Jansen's linkage
//! and for a synthetic chain of 500 links, at 1280×720 and 1920×1080 (on lavapipe where there is no
//! GPU). The adapter, device and pipelines are made once, outside the timed loop.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec2;
use nbar_app::render::gpu::{Gpu, OFFSCREEN_FORMAT, Renderer};
use nbar_app::render::readback::render_offscreen;
use nbar_app::render::{SceneOptions, build_scene, fit_camera};
use nbar_solver::{DriverSpec, Mechanism, Sketch, format::SketchJoint, format::SketchLink};

/// A four-bar with 249 dyads hung from successive joints: 3 + 2 × 249 = 501 moving links.
fn chain() -> Mechanism {
    let j = |id: String, x: f64, y: f64, ground: bool| SketchJoint { id, x, y, ground };
    let l = |id: String, a: String, b: String| SketchLink {
        id,
        joints: vec![a, b],
        ground: false,
        extensible: false,
    };
    let mut joints = vec![
        j("O2".into(), 0.0, 0.0, true),
        j("O4".into(), 6.0, 0.0, true),
        j("A".into(), 2.0, 0.0, false),
        j("B".into(), 0.0, 45f64.sqrt(), false),
    ];
    let mut links = vec![
        l("a".into(), "O2".into(), "A".into()),
        l("b".into(), "A".into(), "B".into()),
        l("c".into(), "O4".into(), "B".into()),
    ];
    let mut prev = ("B".to_string(), DVec2::new(0.0, 45f64.sqrt()));
    for k in 0..249 {
        let n = prev.1 + DVec2::new(1.0, 0.6);
        let g = n + DVec2::new(0.8, -1.4);
        joints.push(j(format!("N{k}"), n.x, n.y, false));
        joints.push(j(format!("G{k}"), g.x, g.y, true));
        links.push(l(format!("d{k}"), prev.0.clone(), format!("N{k}")));
        links.push(l(format!("e{k}"), format!("G{k}"), format!("N{k}")));
        prev = (format!("N{k}"), n);
    }
    let sketch = Sketch {
        form: None,
        name: None,
        description: None,
        joints,
        links,
        sliders: vec![],
        points: vec![],
        ends: vec![],
        dynamics: None,
        tolerances: None,
        shapes: None,
        drivers: vec![DriverSpec::angle("a", "O2", 1.0)],
    };
    match Mechanism::from_sketch(&sketch) {
        Ok(m) => m,
        Err(e) => panic!("chain: {e}"),
    }
}

fn bench(c: &mut Criterion) {
    let gpu = match Gpu::new() {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    };
    eprintln!("rendering on {}", gpu.describe());
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, OFFSCREEN_FORMAT);
    let jansen = match Mechanism::from_json(include_str!("../../../assets/examples/jansen.json")) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    for (name, m) in [("jansen", jansen), ("chain-500", chain())] {
        let Ok(state) = m.initial_state() else {
            panic!("{name} does not solve")
        };
        let options = SceneOptions::default();
        let bounds = build_scene(&m, &state, &[], &options).bounds();
        for size in [[1280u32, 720u32], [1920, 1080]] {
            let camera = fit_camera(bounds, size, 0.05, 0.0);
            c.bench_function(&format!("{name}/{}x{}", size[0], size[1]), |b| {
                b.iter(|| {
                    let scene = build_scene(&m, black_box(&state), &[], &options);
                    match render_offscreen(&gpu, &mut renderer, &scene, &camera) {
                        Ok(px) => black_box(px.len()),
                        Err(e) => panic!("{e}"),
                    }
                })
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
