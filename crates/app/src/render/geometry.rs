//! The plane geometry of a picture's layout: plates' outlines (convex hulls), where a joint's label
//! goes (away from its bodies), where a link's label goes, and the dashes of the virtual vectors
//! that close open chains.

use glam::DVec2;
use nbar_solver::{LoopSystem, Mechanism, State, system::Role};

use super::theme::Rgba;

/// A polyline (a trace).
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// Points.
    pub points: Vec<DVec2>,
    /// Line half-width.
    pub radius: f64,
    /// Colour.
    pub colour: Rgba,
}

/// The construction lines of open chains: their virtual vectors (labelled into `labels`) and, seen
/// from the ground (not `inverted`), their ends' workspaces and driven paths, faint.
pub(super) fn construction(
    m: &Mechanism,
    state: &State,
    theme: super::theme::Theme,
    unit: f64,
    inverted: bool,
    labels: &mut Vec<LinkLabel>,
) -> Vec<Polyline> {
    let system = m.system();
    let mut out = virtual_vectors(system, state, theme.construction(), unit, labels);
    // Not in an inversion: a spring's fixed end is fixed in the real ground's frame.
    if !inverted {
        out.extend(springs_and_dampers(m, state, theme.construction(), unit));
        out.extend(workspace_rings(system, theme.faint_construction(), unit));
        out.extend(end_paths(system, theme.faint_construction(), unit));
    }
    out
}

/// The springs (a zigzag of eight teeth between straight ends) and linear dampers (a rod into an
/// open box) of the system's dynamics at `state`, between their attachments.
fn springs_and_dampers(m: &Mechanism, state: &State, colour: Rgba, unit: f64) -> Vec<Polyline> {
    use nbar_solver::forces::attachment_point;
    let system = m.system();
    let Some(d) = &m.dynamics() else {
        return Vec::new();
    };
    let ends = |a, b| {
        Some((
            attachment_point(system, a, state)?,
            attachment_point(system, b, state)?,
        ))
    };
    let radius = 0.0025 * unit;
    let width = 0.04 * unit;
    let mut out = Vec::new();
    for s in &d.springs {
        let Some((a, b)) = ends(&s.from, &s.to) else {
            continue;
        };
        let length = (b - a).length();
        if !(length > 0.0) || !length.is_finite() {
            continue;
        }
        let (u, n) = ((b - a) / length, (b - a).perp() / length);
        let mut points = vec![a, a + 0.2 * length * u];
        for k in 0..16 {
            let s = 0.2 + 0.6 * (k as f64 + 0.5) / 16.0;
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            points.push(a + s * length * u + side * 0.5 * width * n);
        }
        points.extend([a + 0.8 * length * u, b]);
        out.push(Polyline {
            points,
            radius,
            colour,
        });
    }
    for damper in &d.dampers {
        let (Some(from), Some(to)) = (&damper.from, &damper.to) else {
            continue;
        };
        let Some((a, b)) = ends(from, to) else { continue };
        let length = (b - a).length();
        if !(length > 0.0) || !length.is_finite() {
            continue;
        }
        let (u, n) = ((b - a) / length, (b - a).perp() / length);
        let (mid, h) = (a + 0.5 * length * u, 0.5 * width * n);
        // The box, open toward b, and the rod with its piston from b.
        let box_start = mid - 0.15 * length * u;
        out.push(Polyline {
            points: vec![a, box_start],
            radius,
            colour,
        });
        out.push(Polyline {
            points: vec![
                mid + 0.15 * length * u + h,
                box_start + h,
                box_start - h,
                mid + 0.15 * length * u - h,
            ],
            radius,
            colour,
        });
        out.push(Polyline {
            points: vec![b, mid],
            radius,
            colour,
        });
        out.push(Polyline {
            points: vec![mid + 0.7 * h, mid - 0.7 * h],
            radius,
            colour,
        });
    }
    out
}

/// The virtual vectors of `system` at `state` (the paper's virtual ground vectors from a ground
/// point to an open chain's free end): each drawn dashed, a dash and a gap of 2 % of the
/// mechanism's size each, from its base to the end, and labelled with its name like a link.
fn virtual_vectors(
    system: &LoopSystem,
    state: &State,
    colour: Rgba,
    unit: f64,
    labels: &mut Vec<LinkLabel>,
) -> Vec<Polyline> {
    let period = 0.04 * unit;
    let mut out = Vec::new();
    for v in &system.vectors {
        let (Role::Virtual { .. }, Some(from), Some(to)) = (&v.role, v.from, v.to) else {
            continue;
        };
        let (a, b) = (state.joints[from].p, state.joints[to].p);
        let length = (b - a).length();
        if !(length > 0.0) || !length.is_finite() {
            continue;
        }
        let u = (b - a) / length;
        // At most 200 dashes: a vector far longer than the mechanism is drawn with longer ones.
        let period = period.max(length / 400.0);
        let mut s = 0.0;
        while s < length {
            let e = (s + 0.5 * period).min(length);
            out.push(Polyline {
                points: vec![a + s * u, a + e * u],
                radius: 0.003 * unit,
                colour,
            });
            s += period;
        }
        labels.push(link_label(&v.name, &[a, b]));
    }
    out
}

/// The paths the drivers of free ends move them along, thin and faint: a line's chord across the
/// end's workspace (or two sizes of the mechanism either way), a whole circle, a table's whole
/// curve (at most 4 096 samples).
fn end_paths(system: &LoopSystem, colour: Rgba, unit: f64) -> Vec<Polyline> {
    let mut out = Vec::new();
    for d in &system.drivers {
        let (Some(path), nbar_solver::DriverTarget::Path { length, .. }) = (&d.path, d.target) else {
            continue;
        };
        let Some(base) = system.vectors[system.lengths[length].root]
            .from
            .map(|b| system.joints[b].seed)
        else {
            continue;
        };
        let (from, to, samples) = match path {
            nbar_solver::system::EndPath::Line { start, dir } => {
                // The reachable chord: within the workspace's outer circle, else two sizes either way.
                let k = system.lengths[length].root;
                let chord = (nbar_solver::open::workspaces(system).iter())
                    .find(|w| k == w.vector)
                    .and_then(|w| {
                        let c = *start - (w.centre - base);
                        let (b, q) = (c.dot(*dir), c.length_squared() - w.outer * w.outer);
                        let disc = b * b - q;
                        (disc > 0.0).then(|| (-b - disc.sqrt(), -b + disc.sqrt()))
                    });
                let (a, b) = chord.unwrap_or((d.value - 2.0 * unit, d.value + 2.0 * unit));
                (a, b, 1)
            }
            nbar_solver::system::EndPath::Circle { .. } => (0.0, std::f64::consts::TAU, 256),
            nbar_solver::system::EndPath::Points(spline) => {
                (0.0, spline.length(), (16 * spline.points.len()).min(4096))
            }
        };
        let points = (0..=samples)
            .filter_map(|k| path.at(from + (to - from) * k as f64 / samples as f64, 0.0, 0.0))
            .map(|[z, ..]| base + z)
            .collect();
        out.push(faint(points, colour, unit));
    }
    out
}

/// A thin construction line through `points`.
fn faint(points: Vec<DVec2>, colour: Rgba, unit: f64) -> Polyline {
    Polyline {
        points,
        radius: 0.002 * unit,
        colour,
    }
}

/// The workspaces of the open chains whose free end reaches an annulus (see
/// [`nbar_solver::open::Workspace`]): its inner and outer circles, thin, 256 segments each.
fn workspace_rings(system: &LoopSystem, colour: Rgba, unit: f64) -> Vec<Polyline> {
    let mut out = Vec::new();
    for w in nbar_solver::open::workspaces(system) {
        for r in [w.inner, w.outer] {
            if !(r > 1e-9 * unit) {
                continue;
            }
            let points = (0..=256)
                .map(|k| w.centre + r * DVec2::from_angle(std::f64::consts::TAU * k as f64 / 256.0))
                .collect();
            out.push(faint(points, colour, unit));
        }
    }
    out
}

/// A link's name and where a label or a dimension of it goes.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkLabel {
    /// The link's name.
    pub name: String,
    /// Where the label goes (world): a binary link's midpoint, a plate's centroid.
    pub at: DVec2,
    /// The direction (world, unit) to move the label off the link: a binary link's left normal.
    pub off: DVec2,
    /// A binary link's length (the distance between its joints), for dimensions.
    pub length: Option<f64>,
}

/// Convex hull of points, counter-clockwise (monotone chain).
pub(super) fn hull(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut lower: Vec<DVec2> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<DVec2> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The direction (unit) in which joint `j`'s label goes: away from the joints it shares a body with
/// (the sum of the unit vectors toward them, reversed); up and to the right when they balance out.
pub(super) fn away_from_bodies(j: usize, positions: &[DVec2], bodies: &[Vec<usize>]) -> DVec2 {
    let at = positions[j];
    let mut sum = DVec2::ZERO;
    let mut first = None;
    for body in bodies.iter().filter(|b| b.contains(&j)) {
        for &k in body.iter().filter(|&&k| k != j) {
            let d = (positions[k] - at).normalize_or_zero();
            first.get_or_insert(d);
            sum += d;
        }
    }
    let fallback = first.map_or(DVec2::new(1.0, 1.0).normalize(), |d: DVec2| d.perp());
    let away = -sum;
    if away.length() > 0.2 {
        away.normalize()
    } else {
        fallback
    }
}

/// The label place of a link over joints at `pts`: a binary link's midpoint with its left normal and
/// length, a plate's centroid.
pub(super) fn link_label(name: &str, pts: &[DVec2]) -> LinkLabel {
    let centre = pts.iter().copied().sum::<DVec2>() / pts.len().max(1) as f64;
    let (off, length) = match pts {
        [a, b] => ((*b - *a).normalize_or_zero().perp(), Some((*b - *a).length())),
        _ => (DVec2::ZERO, None),
    };
    LinkLabel {
        name: name.to_string(),
        at: centre,
        off,
        length,
    }
}
