//! Interference over a run (`nbar_solver::interference`) against independent answers: the shapes'
//! distances against `parry2d` on random capsules and convex polygons at extreme scales; a crank
//! passing a pin against the closed form of its first contact; the least clearance of every pair of
//! Jansen's leg against a sampling ten times finer; the default layers; bad shapes named.
#![allow(clippy::unwrap_used)]

use glam::DVec2;
use nbar_solver::interference::{Build, Part, Run, clearances, geometry};
use nbar_solver::{DriverValue, Mechanism, Schedule, Simulation, SimulationOptions, State};
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::{Ball, ConvexPolygon, Segment, Shape};

/// A drag link whose crank sweeps over the follower's ground pivot and the follower over the
/// crank's (bars 0.2 wide, pins of radius 0.05).
const DRAG_LINK: &str = include_str!("../../../../tests/data/drag-link-interference.json");

/// A small deterministic generator (xorshift), uniform in [−1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn point(&mut self, scale: f64) -> DVec2 {
        DVec2::new(self.next(), self.next()) * scale
    }
}

fn v(p: DVec2) -> Vector {
    Vector::new(p.x, p.y)
}

/// A core (points, as the interference module takes them) and the same core as parry's shape and
/// its pose.
fn shape(rng: &mut Rng, scale: f64, kind: u64) -> (Vec<DVec2>, Box<dyn Shape>, Pose) {
    let centre = rng.point(2.0 * scale);
    let id = Pose::IDENTITY;
    match kind % 3 {
        0 => (
            vec![centre],
            Box::new(Ball::new(0.0)),
            Pose::from_translation(v(centre)),
        ),
        1 => {
            let (a, b) = (centre + rng.point(scale), centre + rng.point(scale));
            (vec![a, b], Box::new(Segment::new(v(a), v(b))), id)
        }
        _ => {
            let cloud: Vec<Vector> = (0..6).map(|_| v(centre + rng.point(scale))).collect();
            let hull = ConvexPolygon::from_convex_hull(&cloud).unwrap();
            let points = hull.points().iter().map(|p| DVec2::new(p.x, p.y)).collect();
            (points, Box::new(hull), id)
        }
    }
}

/// Clearances of random discs, capsules and rounded convex polygons agree with parry's distances
/// between their cores (points, segments, convex polygons) less the radii (zero where they overlap)
/// to 10⁻¹² (its capsules, through its iterative GJK, agree only to about 10⁻⁹), and ours scale with
/// the shapes to 10⁻¹² over twelve decades of scale.
#[test]
fn shape_distances_agree_with_parry() {
    let mut rng = Rng(0x5eed_1234_abcd_9876);
    let (mut overlaps, mut worst) = (0, 0.0f64);
    for k in 0..6000u64 {
        let (ra, rb) = (0.1 * (1.0 + rng.next()), 0.1 * (1.0 + rng.next()));
        let (ka, kb) = (k, k / 3);
        let ra = if ka % 3 == 2 { 0.0 } else { ra };
        let rb = if kb % 3 == 2 { 0.0 } else { rb };
        let (a, sa, pa) = shape(&mut rng, 1.0, ka);
        let (b, sb, pb) = shape(&mut rng, 1.0, kb);
        let (core, p, q) = geometry::core_distance(&a, &b);
        let ours = (core - ra - rb).max(0.0);
        // Parry's cores (a point, a segment, a polygon) and their distance less the radii: its
        // capsules go through GJK, whose tolerance is looser than the closed forms'.
        let theirs = parry2d_f64::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
            .unwrap()
            .distance;
        let theirs = (theirs - ra - rb).max(0.0);
        worst = worst.max((ours - theirs).abs());
        assert!(
            (ours - theirs).abs() <= 1e-12,
            "case {k} (kinds {}, {}): {ours:e} vs parry's {theirs:e}",
            ka % 3,
            kb % 3
        );
        assert!(
            ((p - q).length() - core).abs() <= 1e-12,
            "the closest points are that far apart"
        );
        overlaps += usize::from(theirs == 0.0);
        let scale = 10f64.powi((k % 13) as i32 - 6);
        let scaled = |c: &[DVec2]| c.iter().map(|&x| x * scale).collect::<Vec<_>>();
        let at_scale = geometry::core_distance(&scaled(&a), &scaled(&b)).0;
        assert!(
            (at_scale - core * scale).abs() <= 1e-12 * scale,
            "case {k} at scale {scale:e}"
        );
    }
    assert!(
        overlaps > 300,
        "too few overlapping cases to test them ({overlaps})"
    );
    println!("worst difference from parry: {worst:e}");
    // A segment against parry's segment, exactly parallel and collinear.
    let (a, b) = (DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0));
    for (c, d) in [
        (DVec2::new(2.0, 0.0), DVec2::new(3.0, 0.0)),
        (DVec2::new(0.5, 1.0), DVec2::new(1.5, 1.0)),
    ] {
        let theirs = parry2d_f64::query::distance(
            &Pose::IDENTITY,
            &Segment::new(v(a), v(b)),
            &Pose::IDENTITY,
            &Segment::new(v(c), v(d)),
        )
        .unwrap()
        .distance;
        assert!((geometry::segment_segment(a, b, c, d).0 - theirs).abs() < 1e-15);
    }
}

/// The run of `m` over `steps` steps of `dt`: states and inputs.
fn run_of(m: &Mechanism, steps: usize, dt: f64) -> (Vec<State>, Vec<Vec<DriverValue>>) {
    let options = SimulationOptions {
        schedule: Schedule::Time { dt, steps },
        ..Default::default()
    };
    let mut sim = Simulation::new(m, options).unwrap();
    let (mut states, mut inputs) = (vec![sim.state().clone()], vec![sim.input().to_vec()]);
    while sim.advance().unwrap() {
        states.push(sim.state().clone());
        inputs.push(sim.input().to_vec());
    }
    (states, inputs)
}

/// A drag link whose crank (O2 A, 3 long) sweeps over the pin O4 one unit from O2: the crank's
/// edge first touches the pin's boss where d·|sin θ| = R (R the bar's half-width plus the pin's
/// radius), at θ = 2π − asin(R/d) turning from π/2; there the clearance is zero, and the least is
/// −R, where the crank's centre line crosses the pin's centre.
#[test]
fn a_crank_passing_a_pin_touches_it_where_the_closed_form_says() {
    let json = DRAG_LINK;
    let m = Mechanism::from_json(json).unwrap();
    let sketch = m.sketch().unwrap();
    let build = Build::new(&m, sketch.shapes.as_deref()).unwrap();
    let (states, inputs) = run_of(&m, 360, std::f64::consts::TAU / 360.0);
    let found = clearances(
        &m,
        &build,
        Run {
            states: &states,
            inputs: &inputs,
        },
    );
    let o4 = m.system().joints.iter().position(|j| j.name == "O4").unwrap();
    let l2 = build.bodies.iter().position(|b| b.name == "L2").unwrap();
    let c = found
        .iter()
        .find(|c| c.pair == (Part::Pin(o4), Part::Link(l2)))
        .unwrap();
    let r: f64 = 0.1 + 0.05;
    let theta0 = inputs[0][0].value;
    let want = theta0 + (std::f64::consts::TAU - r.asin() - std::f64::consts::FRAC_PI_2);
    let contact = c.contact.unwrap();
    assert!(
        (contact.driver - want).abs() < 1e-10,
        "first contact at {} rad, {want} expected",
        contact.driver
    );
    assert!(contact.clearance.abs() < 1e-9, "{}", contact.clearance);
    assert!(
        (c.least.clearance + r).abs() < 1e-9,
        "least {} (−{r} expected)",
        c.least.clearance
    );
}

/// Every pair of Jansen's leg (default shapes and layers): the least clearance found is no more than
/// any at a run ten times finer, and within 10⁻⁴ of the size of its least (the refinement finds the
/// minimum between the coarse steps); links sharing a pin are on different layers.
#[test]
fn jansen_s_least_clearances_hold_against_a_finer_run() {
    let m = Mechanism::from_json(include_str!("../../../../assets/examples/jansen.json")).unwrap();
    let build = Build::new(&m, None).unwrap();
    for (i, a) in build.links.iter().enumerate() {
        for b in &build.links[i + 1..] {
            if a.joints.iter().any(|j| b.joints.contains(j)) {
                assert_ne!(a.layer, b.layer, "links sharing a pin on one layer");
            }
        }
    }
    let dt = m.turn_dt();
    let (states, inputs) = run_of(&m, 360, dt);
    let (fine, fine_inputs) = run_of(&m, 3600, dt / 10.0);
    let coarse = clearances(
        &m,
        &build,
        Run {
            states: &states,
            inputs: &inputs,
        },
    );
    let finer = clearances(
        &m,
        &build,
        Run {
            states: &fine,
            inputs: &fine_inputs,
        },
    );
    assert!(!coarse.is_empty());
    let mut scratch = [Vec::new(), Vec::new()];
    let size = m.system().size();
    for (c, f) in coarse.iter().zip(&finer) {
        assert_eq!(c.pair, f.pair);
        let sampled = fine
            .iter()
            .map(|s| build.clearance(c.pair, s, &mut scratch).0)
            .fold(f64::INFINITY, f64::min);
        assert!(
            c.least.clearance <= sampled + 1e-12 * size,
            "{:?}: {} above a finer sample {sampled}",
            c.pair,
            c.least.clearance
        );
        assert!(
            (c.least.clearance - f.least.clearance).abs() < 1e-4 * size,
            "{:?}",
            c.pair
        );
    }
}

/// Bad shapes are refused when the file is read, naming the item: a negative width, a layer that is
/// not whole, layer 0, a link the sketch does not have; and by `Build::new` for shapes made in code.
#[test]
fn bad_shapes_are_named() {
    let base = include_str!("../../../../assets/examples/fourbar-crank-rocker.json");
    for (shapes, wanted) in [
        (r#"{"width": -1}"#, "shapes: width: -1 is not a positive length"),
        (
            r#"{"pin_radius": 0}"#,
            "shapes: pin_radius: 0 is not a positive length",
        ),
        (
            r#"{"links": {"L3": {"layer": 1.5}}}"#,
            "shapes.links.L3: layer: 1.5 is not a whole number",
        ),
        (
            r#"{"links": {"L3": {"layer": 0}}}"#,
            "layer: 0 is not a whole number from 1",
        ),
        (
            r#"{"links": {"L3": {"width": -0.5}}}"#,
            "shapes.links.L3: width: -0.5",
        ),
        (
            r#"{"links": {"L9": {"layer": 2}}}"#,
            "shapes.links refers to unknown link `L9`",
        ),
    ] {
        let mut v: serde_json::Value = serde_json::from_str(base).unwrap();
        v["shapes"] = serde_json::from_str(shapes).unwrap();
        let err = Mechanism::from_json(&v.to_string()).unwrap_err().to_string();
        assert!(err.contains(wanted), "{shapes}: {err}");
    }
    let m = Mechanism::from_json(base).unwrap();
    let bad = nbar_solver::format::Shapes {
        width: Some(-2.0),
        ..Default::default()
    };
    assert!(
        Build::new(&m, Some(&bad))
            .unwrap_err()
            .to_string()
            .contains("width: -2 is not a positive length")
    );
}

/// The layers suggested for the drag link, whose crank sweeps over the follower's ground pivot and
/// whose follower over the crank's: no layers keep both apart (each link would have to lie above
/// the other, the pivots rising from the frame), so one contact remains, and the clearances
/// recomputed with the suggestion find just that one; Jansen's leg, clear as drawn, stays clear.
/// Links sharing a pin stay on different layers.
#[test]
fn suggested_layers_remove_the_contacts_layers_can_remove() {
    use nbar_solver::interference::suggest_layers;
    let json = DRAG_LINK;
    let jansen = include_str!("../../../../assets/examples/jansen.json");
    for (text, drawn, left) in [(json, 3, 1), (jansen, 0, 0)] {
        let m = Mechanism::from_json(text).unwrap();
        let build = Build::new(&m, m.sketch().unwrap().shapes.as_deref()).unwrap();
        let (states, inputs) = run_of(&m, 360, m.turn_dt());
        let run = Run {
            states: &states,
            inputs: &inputs,
        };
        let touching = |b: &Build| {
            clearances(&m, b, run)
                .iter()
                .filter(|c| c.contact.is_some())
                .count()
        };
        assert_eq!(touching(&build), drawn, "as drawn");
        let s = suggest_layers(&m, &build, run);
        let better = build.with_layers(&s.layers);
        assert_eq!((s.remaining, touching(&better)), (left, left), "{:?}", s.layers);
        for (i, a) in better.links.iter().enumerate() {
            for b in &better.links[i + 1..] {
                if a.joints.iter().any(|j| b.joints.contains(j)) {
                    assert_ne!(a.layer, b.layer);
                }
            }
        }
    }
}

/// An in-line slider-crank (crank 1, coupler 3, the block's rail along x through the crank's
/// pivot), the block 0.4 long and 0.2 wide, bars 0.1 wide. The block passes the crank on the
/// crank's layer: its near edge is at s − 0.2 with s = cos θ + √(9 − sin²θ), and the crank's core
/// nearest it is its pivot O while it points away, so the least clearance is (3 − 1) − 0.2 − 0.05
/// = 1.75, at θ = π; pointing toward the block its tip is farther (s − cos θ ≥ √8). A block of a
/// prismatic pair (the Scotch yoke's) is a link already: no rectangle of its own.
#[test]
fn a_slider_block_keeps_the_closed_form_clearance() {
    let json = r#"{
      "joints": [
        {"id": "O", "x": 0, "y": 0, "ground": true},
        {"id": "A", "x": 1, "y": 0},
        {"id": "B", "x": 4, "y": 0}
      ],
      "links": [{"id": "crank", "joints": ["O", "A"]}, {"id": "rod", "joints": ["A", "B"]}],
      "sliders": [{"id": "S", "joint": "B", "on": "ground", "through": "O", "angle_deg": 0}],
      "drivers": [{"kind": "angle", "link": "crank", "about": "O", "omega": 1.0}],
      "shapes": {"width": 0.1, "block_length": 0.4, "block_width": 0.2}
    }"#;
    let m = Mechanism::from_json(json).unwrap();
    let build = Build::new(&m, m.sketch().unwrap().shapes.as_deref()).unwrap();
    let b = m.system().joint_index("B").unwrap();
    assert_eq!(build.blocks.len(), 1);
    assert_eq!(build.blocks[0].half, DVec2::new(0.2, 0.1));
    assert_eq!(build.part_at(b), Some(Part::Block(b)));
    let (states, inputs) = run_of(&m, 360, std::f64::consts::TAU / 360.0);
    let found = clearances(
        &m,
        &build,
        Run {
            states: &states,
            inputs: &inputs,
        },
    );
    let crank = build.bodies.iter().position(|x| x.name == "crank").unwrap();
    let c = found
        .iter()
        .find(|c| c.pair == (Part::Block(b), Part::Link(crank)))
        .unwrap_or_else(|| panic!("{found:?}"));
    assert!((c.least.clearance - 1.75).abs() < 1e-9, "{}", c.least.clearance);
    let theta = c.least.driver.rem_euclid(std::f64::consts::TAU);
    assert!((theta - std::f64::consts::PI).abs() < 1e-5, "at {theta}");
    assert!(c.contact.is_none());
    assert_eq!(build.name(&m, Part::Block(b)), "block S");
    // The Scotch yoke's guide is the yoke itself: no block shape there, and no pair of it.
    let yoke_path = format!(
        "{}/../../assets/examples/scotch-yoke.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let yoke = Mechanism::from_json(&std::fs::read_to_string(yoke_path).unwrap()).unwrap();
    let yb = Build::new(&yoke, None).unwrap();
    let y = yoke.system().joint_index("Y").unwrap();
    assert_eq!(yb.part_at(y), None);
}
