//! The scene: what to draw, in world coordinates (the mechanism's units, y up), with colours
//! resolved. Built from one state of a mechanism; knows nothing of pixels or files.

use glam::DVec2;

pub use super::band::Band;
pub use super::ghosts::{DEFAULT_GHOSTS, nearest_ghosts};
use nbar_solver::contour::{ColourMap, Quantity, Range};
use nbar_solver::{Body, Mechanism, State, system::Role};

pub use super::colour_bar::{ColourBar, text_scale};
pub use super::theme::{Rgba, Theme};

use super::centres::{CentreLayer, CentreMark, centre_marks, centrode_lines};
pub use super::forces::SolvedForces;
pub use super::geometry::LinkLabel;
pub use super::geometry::Polyline;
use super::geometry::{away_from_bodies, construction, hull, link_label};

/// A link between two joints: a capsule of half-width `radius`, coloured `from` at `a` to `to` at `b`
/// (equal for one colour per link).
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    /// One end.
    pub a: DVec2,
    /// The other end.
    pub b: DVec2,
    /// Half-width.
    pub radius: f64,
    /// Colour at `a`.
    pub from: Rgba,
    /// Colour at `b`.
    pub to: Rgba,
    /// Outline colour.
    pub outline: Rgba,
    /// A contour gradient: the normalised values at `a` and `b` and their map. Drawn by mapping the
    /// value interpolated along the bar (not by mixing the two end colours, which would pass
    /// through colours that are not on the map).
    pub ramp: Option<([f64; 2], ColourMap)>,
}

/// A rigid plate over three or more joints: a filled polygon with rounded corners.
#[derive(Debug, Clone, PartialEq)]
pub struct Plate {
    /// Corners, counter-clockwise (the convex hull of the joints).
    pub corners: Vec<DVec2>,
    /// Corner rounding.
    pub radius: f64,
    /// Fill.
    pub fill: Rgba,
    /// Outline.
    pub outline: Rgba,
}

/// A joint pin.
#[derive(Debug, Clone, PartialEq)]
pub struct Pin {
    /// Centre.
    pub at: DVec2,
    /// Radius.
    pub radius: f64,
    /// Fixed to the frame (drawn with a ground symbol under it).
    pub ground: bool,
    /// The joint's id, for labels.
    pub label: String,
    /// The direction (world, unit) in which its label goes: away from the bodies at the joint.
    pub away: DVec2,
    /// A point of the frame that no link is pinned to (a slider line's reference point): drawn as
    /// a small cross on the frame, not as a pivot.
    pub point: bool,
}

/// Which labels a picture carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Labels {
    /// Each joint's name beside it.
    pub joints: bool,
    /// Each link's name.
    pub links: bool,
    /// Each binary link's length, like a drawing's dimension.
    pub dimensions: bool,
    /// A scale bar of a round length at the foot of the picture, in the file's units.
    pub scale_bar: bool,
}

impl Default for Labels {
    /// Joints named; links and dimensions on request.
    fn default() -> Self {
        Labels {
            joints: true,
            links: false,
            dimensions: false,
            scale_bar: false,
        }
    }
}

/// A driver's mark: an arc about its pivot from the driven link, with an arrowhead the way it turns.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverMark {
    /// The pivot.
    pub pivot: DVec2,
    /// The driven link's other joint.
    pub moving: DVec2,
    /// It turns counter-clockwise at this state (θ̇ > 0; at rest, the file's ω ≥ 0).
    pub ccw: bool,
}

/// A slider block on its rail.
#[derive(Debug, Clone, PartialEq)]
pub struct SliderBlock {
    /// The block's centre (the sliding joint).
    pub at: DVec2,
    /// The rail's direction (unit).
    pub dir: DVec2,
    /// Half length and half height of the block.
    pub half: DVec2,
    /// The rail's ends.
    pub rail: [DVec2; 2],
}

/// An arrow from `from` to `to` (a velocity or acceleration at a joint).
#[derive(Debug, Clone, PartialEq)]
pub struct Arrow {
    /// Tail.
    pub from: DVec2,
    /// Head.
    pub to: DVec2,
    /// Colour.
    pub colour: Rgba,
}

/// Everything to draw, in world coordinates.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Tolerance bands around traces, drawn under everything.
    pub bands: Vec<Band>,
    /// Other configurations, drawn faint and first.
    pub ghosts: Vec<Bar>,
    /// Traces.
    pub traces: Vec<Polyline>,
    /// Centrodes, drawn with the traces (not counted in the bounds: they may reach far).
    pub centrodes: Vec<Polyline>,
    /// The virtual vectors that close open chains, dashed, and the rings of their ends' workspaces
    /// (drawn with the traces).
    pub construction: Vec<Polyline>,
    /// Instant centres.
    pub centres: Vec<CentreMark>,
    /// Plates.
    pub plates: Vec<Plate>,
    /// Binary links.
    pub bars: Vec<Bar>,
    /// Sliders.
    pub sliders: Vec<SliderBlock>,
    /// Joints.
    pub pins: Vec<Pin>,
    /// The drivers' marks.
    pub drivers: Vec<DriverMark>,
    /// The links' names and where their labels go.
    pub links: Vec<LinkLabel>,
    /// Which labels to draw.
    pub labels: Labels,
    /// Velocity and acceleration arrows.
    pub arrows: Vec<Arrow>,
    /// The colour bar, with a contour.
    pub colour_bar: Option<ColourBar>,
    /// Theme.
    pub theme: Theme,
    /// The size that sets line widths and pin radii (the mechanism's size).
    pub unit: f64,
}

/// How a contour colours the links.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContourOptions {
    /// The quantity.
    pub quantity: Quantity,
    /// A gradient along each link from its joints' values (|v| and |a| only), else one colour per link.
    pub gradient: bool,
    /// The colour map.
    pub map: ColourMap,
    /// The range.
    pub range: Range,
}

/// What to put in a scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneOptions {
    /// Contour colouring, if any.
    pub contour: Option<ContourOptions>,
    /// Paths to draw (traces), in world coordinates.
    pub traces: Vec<Vec<DVec2>>,
    /// The tolerance band's radius at each point of each trace (as long as its trace), or none.
    pub trace_bands: Vec<Vec<f64>>,
    /// Draw velocity arrows at the joints.
    pub arrows: bool,
    /// Draw acceleration arrows at the joints.
    pub acceleration_arrows: bool,
    /// Theme.
    pub theme: Theme,
    /// The link shown as the ground (an inversion): its joints get ground symbols and the original
    /// ground is drawn as a link.
    pub ground: Option<String>,
    /// Which labels to draw.
    pub labels: Labels,
    /// Mark the instant centres of these pairs (indices into the bodies' [`nbar_solver::Centres::pairs`]).
    pub centres: CentreLayer,
    /// Centrodes to draw, fixed and moving ([`super::centres::centrode_paths`]).
    pub centrodes: [Vec<Vec<DVec2>>; 2],
    /// The forces of the state drawn, solved once by the caller ([`SolvedForces::solve`]): what the
    /// pins' arrows and a force contour read. Not in an inversion (they are the real ground's).
    pub forces: Option<SolvedForces>,
    /// Draw each pin's force (red, the largest a quarter of the size).
    pub force_arrows: bool,
}

fn rgba([r, g, b]: [f64; 3], a: f32) -> Rgba {
    [r as f32, g as f32, b as f32, a]
}

/// A body's colours: at its two ends, as a plate, and its contour ramp (the theme's link colour
/// without a contour).
type BodyColours = (Rgba, Rgba, Rgba, Option<([f64; 2], ColourMap)>);

/// The colours of body `bi` under a contour's values (or the theme's without one).
fn body_colours(
    contour_values: Option<&(ContourOptions, nbar_solver::contour::Contour)>,
    bi: usize,
    theme: Theme,
) -> BodyColours {
    match contour_values {
        Some((c, values)) => {
            let link = &values.links[bi];
            let one = rgba(c.map.rgb(link.level.t), 1.0);
            if c.gradient && link.joints.len() >= 2 {
                let t = [link.joints[0].t, link.joints[1].t];
                (
                    rgba(c.map.rgb(t[0]), 1.0),
                    rgba(c.map.rgb(t[1]), 1.0),
                    one,
                    Some((t, c.map)),
                )
            } else {
                (one, one, one, None)
            }
        }
        None => (theme.link(), theme.link(), theme.link(), None),
    }
}

/// The body over `joints` in each of `ghosts`, as faint thin bars.
fn add_ghosts(scene: &mut Scene, joints: &[usize], ghosts: &[State], radius: f64) {
    let mut c = scene.theme.ink();
    c[3] = 0.18;
    for g in ghosts {
        for w in joints.windows(2) {
            scene.ghosts.push(Bar {
                a: g.joints[w[0]].p,
                b: g.joints[w[1]].p,
                radius: radius * 0.6,
                from: c,
                to: c,
                outline: c,
                ramp: None,
            });
        }
    }
}

/// Builds the scene of `state` (and of `ghosts`, other configurations at the same input).
pub fn build_scene(m: &Mechanism, state: &State, ghosts: &[State], options: &SceneOptions) -> Scene {
    let sys = m.system();
    let theme = options.theme;
    let unit = sys.size();
    let radius = 0.022 * unit;
    let bodies: Vec<Body> = sys.bodies();
    // The forces are the real ground's: none in an inversion.
    let forces = options.forces.as_ref().filter(|_| options.ground.is_none());
    let contour_values = (options.contour).map(|c| {
        (
            c,
            super::forces::contour(&bodies, state, (c.quantity, c.range), forces),
        )
    });
    let mut scene = Scene {
        theme,
        unit,
        labels: options.labels,
        ..Default::default()
    };
    let p = |s: &State, j: usize| s.joints[j].p;
    let ground_name = options.ground.as_deref().unwrap_or(nbar_solver::format::GROUND);
    for body in bodies.iter().filter(|b| b.name != ground_name) {
        let pts: Vec<DVec2> = body.joints.iter().map(|&j| p(state, j)).collect();
        scene.links.push(link_label(&body.name, &pts));
    }
    for (bi, body) in bodies.iter().enumerate() {
        if body.name == ground_name {
            continue;
        }
        let (from_col, to_col, plate_col, ramp) = body_colours(contour_values.as_ref(), bi, theme);
        let joints = &body.joints;
        if joints.len() == 2 {
            let bar = Bar {
                a: p(state, joints[0]),
                b: p(state, joints[1]),
                radius,
                from: from_col,
                to: to_col,
                outline: theme.ink(),
                ramp,
            };
            match extensible_barrel(m, body) {
                Some(barrel) => scene.bars.extend(cylinder(bar, barrel)),
                None => scene.bars.push(bar),
            }
        } else if joints.len() > 2 {
            // Plates of one mechanism in shades of their own, so that two touching plates read
            // as two bodies (a contour colours them by value instead).
            let fill = match &contour_values {
                Some(_) => plate_col,
                None => plate_shade(plate_col, theme, scene.plates.len()),
            };
            scene.plates.push(Plate {
                corners: hull(joints.iter().map(|&j| p(state, j)).collect()),
                radius,
                fill,
                outline: theme.ink(),
            });
        }
        add_ghosts(&mut scene, joints, ghosts, radius);
    }
    add_sliders(&mut scene, sys, state, &bodies, ground_name);
    add_pins_and_drivers(&mut scene, sys, state, &bodies, ground_name, radius);
    for (path, radii) in options.traces.iter().zip(&options.trace_bands) {
        if radii.len() == path.len() && radii.iter().all(|r| r.is_finite()) {
            scene.bands.push(Band {
                points: path.clone(),
                radii: radii.clone(),
                colour: theme.band(),
            });
        }
    }
    for path in &options.traces {
        scene.traces.push(Polyline {
            points: path.clone(),
            radius: radius * 0.25,
            colour: theme.trace(),
        });
    }
    scene.centrodes = centrode_lines(&options.centrodes, theme, unit);
    let inverted = options.ground.is_some();
    scene.construction = construction(m, state, theme, unit, inverted, &mut scene.links);
    if let Some((centres, pairs)) = &options.centres {
        scene.centres = centre_marks(m, centres, pairs, state);
    }
    add_arrows(&mut scene, m, state, options);
    if let Some((c, values)) = contour_values {
        scene.colour_bar = Some(ColourBar {
            quantity: c.quantity,
            map: c.map,
            min: values.min,
            max: values.max,
        });
    }
    scene
}

/// The pins (ground pins marked, the ground being the body named `ground_name`) and the driver
/// marks.
fn add_pins_and_drivers(
    scene: &mut Scene,
    sys: &nbar_solver::LoopSystem,
    state: &State,
    bodies: &[Body],
    ground_name: &str,
    radius: f64,
) {
    let ground_joints: Vec<usize> = bodies
        .iter()
        .find(|b| b.name == ground_name)
        .map(|b| b.joints.clone())
        .unwrap_or_default();
    let positions: Vec<DVec2> = state.joints.iter().map(|j| j.p).collect();
    let groups: Vec<Vec<usize>> = bodies.iter().map(|b| b.joints.clone()).collect();
    let pinned = |j: usize| {
        bodies
            .iter()
            .any(|b| b.name != ground_name && b.joints.contains(&j))
    };
    for (j, joint) in sys.joints.iter().enumerate() {
        let ground = ground_joints.contains(&j);
        scene.pins.push(Pin {
            at: state.joints[j].p,
            radius: radius * 0.55,
            ground,
            label: joint.name.clone(),
            away: away_from_bodies(j, &positions, &groups),
            point: ground && !pinned(j),
        });
    }
    for d in &sys.drivers {
        if let nbar_solver::DriverTarget::Angle(a) = d.target {
            let root = &sys.vectors[sys.angles[a].root];
            if let (Some(f), Some(t)) = (root.from, root.to) {
                // The way the driver turns now (it rocks back after a limit), the file's way at rest.
                let rate = state.angle_var(a).1;
                scene.drivers.push(DriverMark {
                    pivot: state.joints[f].p,
                    moving: state.joints[t].p,
                    ccw: if rate == 0.0 { d.rate >= 0.0 } else { rate > 0.0 },
                });
            }
        }
    }
}

/// The barrel length of an extensible link drawn as a hydraulic cylinder: 55 % of its sketched
/// length (constant over a run, so the barrel does not change in an animation); `None` for a link
/// of fixed length.
fn extensible_barrel(m: &Mechanism, body: &Body) -> Option<f64> {
    let sys = m.system();
    sys.vectors
        .iter()
        .any(|v| matches!(&v.role, Role::Extensible { link } if *link == body.name))
        .then_some(())?;
    let sketch = m.sketch()?;
    let at = |j: usize| {
        let name = &sys.joints[j].name;
        let sj = sketch.joints.iter().find(|x| x.id == *name)?;
        Some(DVec2::new(sj.x, sj.y))
    };
    let (a, b) = (at(*body.joints.first()?)?, at(*body.joints.get(1)?)?);
    Some(0.55 * (b - a).length())
}

/// A hydraulic cylinder for the extensible link `bar`: a barrel of length `barrel` from `a` (at most
/// nine tenths of the link) and a rod of under half its width out to `b`, the rod first so the
/// barrel covers its end. A contour gradient runs on through both as along the link.
fn cylinder(bar: Bar, barrel: f64) -> [Bar; 2] {
    let len = (bar.b - bar.a).length();
    let dir = (bar.b - bar.a).normalize_or(DVec2::X);
    let f = (barrel / len.max(1e-300)).min(0.9);
    let split = |t: [f64; 2], at: f64| t[0] + (t[1] - t[0]) * at;
    let mix = |a: Rgba, b: Rgba, t: f32| std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t);
    let mid = bar.a + dir * (len * f);
    let rod_start = bar.a + dir * (len * f * 0.8);
    let rod = Bar {
        a: rod_start,
        radius: bar.radius * 0.42,
        from: mix(bar.from, bar.to, (f * 0.8) as f32),
        ramp: bar.ramp.map(|(t, map)| ([split(t, f * 0.8), t[1]], map)),
        ..bar.clone()
    };
    let barrel = Bar {
        b: mid,
        to: mix(bar.from, bar.to, f as f32),
        ramp: bar.ramp.map(|(t, map)| ([t[0], split(t, f)], map)),
        ..bar
    };
    [rod, barrel]
}

/// The fill of plate `k`: the link colour, a little darker for every other plate and darker again
/// for every third, so that neighbouring plates differ.
fn plate_shade(base: Rgba, theme: Theme, k: usize) -> Rgba {
    let ink = theme.ink();
    let t = [0.0, 0.14, 0.26][k % 3];
    std::array::from_fn(|i| {
        if i == 3 {
            base[3]
        } else {
            base[i] + (ink[i] - base[i]) * t * 0.5
        }
    })
}

/// The sliders' blocks and rails. A rail on the frame runs from a little behind the line's point past
/// the block; a rail carried by a moving link (a quick-return's block on its rocker) ends where that
/// link ends: it spans the link's joints (and the block) along the line.
fn add_sliders(
    scene: &mut Scene,
    sys: &nbar_solver::LoopSystem,
    state: &State,
    bodies: &[Body],
    ground_name: &str,
) {
    for (k, v) in sys.vectors.iter().enumerate() {
        if let (Role::Slider { on, .. }, Some(from), Some(to)) = (&v.role, v.from, v.to) {
            let s = state.vectors[k];
            let dir = DVec2::new(s.theta.cos(), s.theta.sin());
            let at = state.joints[to].p;
            let base = state.joints[from].p;
            let half = DVec2::new(0.06 * scene.unit, 0.035 * scene.unit);
            let carrier = on
                .as_deref()
                .filter(|c| *c != ground_name)
                .and_then(|c| bodies.iter().find(|b| b.name == c));
            let rail = match carrier {
                Some(body) => {
                    let along = |p: DVec2| (p - base).dot(dir);
                    let (lo, hi) = body
                        .joints
                        .iter()
                        .map(|&j| along(state.joints[j].p))
                        .chain([s.r - half.x, s.r + half.x])
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
                            (lo.min(t), hi.max(t))
                        });
                    [base + dir * lo, base + dir * hi]
                }
                None => {
                    let side = if s.r < 0.0 { -1.0 } else { 1.0 };
                    [
                        base - dir * (0.1 * scene.unit * side),
                        base + dir * (s.r + 0.15 * scene.unit * side),
                    ]
                }
            };
            scene.sliders.push(SliderBlock { at, dir, half, rail });
        }
    }
}

/// The velocity and acceleration arrows of the joints, as the options ask: each kind scaled so
/// that its longest is a quarter of the mechanism's size.
fn add_arrows(scene: &mut Scene, m: &Mechanism, state: &State, options: &SceneOptions) {
    let mut push = |arrows: Vec<(DVec2, DVec2)>, colour: Rgba| {
        let max = arrows.iter().map(|(_, v)| v.length()).fold(0.0, f64::max);
        let k = if max > 0.0 { 0.25 * scene.unit / max } else { 0.0 };
        (arrows.into_iter().filter(|(_, v)| v.length() > 1e-12 * max)).for_each(|(p, v)| {
            scene.arrows.push(Arrow {
                from: p,
                to: p + v * k,
                colour,
            })
        });
    };
    if let (true, Some(f), None) = (options.force_arrows, &options.forces, &options.ground) {
        push(
            super::forces::pins_of(m.system(), &f.forces, state),
            [0.80, 0.12, 0.12, 1.0],
        );
    }
    type Of = fn(&nbar_solver::JointState) -> DVec2;
    let kinds: [(bool, Of, Rgba); 2] = [
        (options.arrows, |j| j.v, [0.10, 0.55, 0.25, 1.0]),
        (options.acceleration_arrows, |j| j.a, [0.85, 0.45, 0.05, 1.0]),
    ];
    for (_, of, colour) in kinds.into_iter().filter(|k| k.0) {
        push(state.joints.iter().map(|j| (j.p, of(j))).collect(), colour);
    }
}

impl Scene {
    /// The world box of everything drawn, grown by the line widths.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        let mut add = |p: DVec2, r: f64| {
            lo = lo.min(p - DVec2::splat(r));
            hi = hi.max(p + DVec2::splat(r));
        };
        for b in self.bars.iter().chain(&self.ghosts) {
            add(b.a, b.radius);
            add(b.b, b.radius);
        }
        for pl in &self.plates {
            pl.corners.iter().for_each(|&c| add(c, pl.radius));
        }
        for t in self.traces.iter().chain(&self.construction) {
            t.points.iter().for_each(|&c| add(c, t.radius));
        }
        for b in &self.bands {
            b.points.iter().zip(&b.radii).for_each(|(&c, &r)| add(c, r));
        }
        for s in &self.sliders {
            s.rail.iter().for_each(|&c| add(c, s.half.y));
            add(s.at, s.half.x);
        }
        for p in &self.pins {
            // Room for the ground symbol under a ground pin.
            add(p.at, if p.ground { p.radius * 4.0 } else { p.radius });
        }
        for a in &self.arrows {
            add(a.from, 0.0);
            add(a.to, 0.0);
        }
        if !lo.is_finite() {
            return (DVec2::splat(-1.0), DVec2::splat(1.0));
        }
        (lo, hi)
    }
}
