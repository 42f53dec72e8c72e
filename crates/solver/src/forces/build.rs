//! Building a [`ForcePlan`]: the equation bodies and their mass properties, the pins, sliders and
//! drivers with their unknown columns, and the loads, springs and dampers resolved to where they act.

use glam::DVec2;

use super::loads::{resolve_elements, resolve_loads, to_local, turn_of};
use super::{Dynamics, EqBody, ForceError, ForcePlan, MAX_UNKNOWNS, Pin, SliderPair, Strut};
use crate::complex::cross;
use crate::error::ModelError;
use crate::format::GROUND;
use crate::format::check_number;
use crate::system::{DriverTarget, LoopSystem, Role, VarKind};

/// The polar second moment about its centroid of the polygon `pts` (counter-clockwise or not),
/// per unit area, and its centroid and area: J = Σ (xᵢyᵢ₊₁ − xᵢ₊₁yᵢ)(xᵢ² + xᵢxᵢ₊₁ + xᵢ₊₁² + yᵢ² + yᵢyᵢ₊₁ + yᵢ₊₁²)/12.
fn polygon_inertia(pts: &[DVec2]) -> Option<(f64, DVec2, f64)> {
    let n = pts.len();
    let (mut area2, mut c, mut j) = (0.0, DVec2::ZERO, 0.0);
    for k in 0..n {
        let (p, q) = (pts[k], pts[(k + 1) % n]);
        let w = cross(p, q);
        area2 += w;
        c += w * (p + q);
        j += w * (p.x * p.x + p.x * q.x + q.x * q.x + p.y * p.y + p.y * q.y + q.y * q.y);
    }
    if area2.abs() < 1e-300 {
        return None;
    }
    let area = area2 / 2.0;
    let centroid = c / (3.0 * area2);
    // About the origin, then moved to the centroid (parallel axes).
    let j_origin = j / 12.0;
    let j_c = j_origin - area * centroid.length_squared();
    Some(((j_c / area).abs(), centroid, area.abs()))
}

/// The convex hull of points, counter-clockwise (monotone chain): a plate's outline.
fn convex_hull(pts: &[DVec2]) -> Vec<DVec2> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(
                    hull[hull.len() - 1] - hull[hull.len() - 2],
                    q - hull[hull.len() - 2],
                ) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// A link's default moment of inertia about its centre of mass `com`, from its joints `pts`: a
/// slender bar's m·L²/12 for two joints; for more, a uniform plate over their convex hull (its
/// polar second moment about its centroid, moved to `com` by parallel axes); zero for one joint or
/// a plate of no area.
pub fn default_inertia(mass: f64, pts: &[DVec2], com: DVec2) -> f64 {
    match pts.len() {
        0 | 1 => 0.0,
        2 => mass * (pts[1] - pts[0]).length_squared() / 12.0,
        _ => match polygon_inertia(&convex_hull(pts)) {
            Some((per_area, c, _)) => mass * (per_area + (c - com).length_squared()),
            None => 0.0,
        },
    }
}

impl ForcePlan {
    /// The force equations of `system` with `dynamics` (gravity, masses, loads, springs, dampers): which
    /// unknowns enter which body's equations. Statics when `inertial` is false.
    ///
    /// # Errors
    /// When `dynamics` names what the mechanism lacks or holds a bad value, a driver is an end's, or
    /// the equations and unknowns differ in number.
    pub fn new(system: &LoopSystem, dynamics: &Dynamics, inertial: bool) -> Result<ForcePlan, ForceError> {
        let all = system.bodies();
        let (mut bodies, mut struts) = equation_bodies(system, &all);
        set_masses(system, dynamics, &all, &mut bodies)?;
        let mut sliders = slider_pairs(system, &mut bodies);
        let mut pins = pins_of(system, &all, &bodies, &struts);
        let (n, torques, effort_column) = columns(system, &bodies, &mut pins, &mut sliders, &mut struts)?;
        check_rows(system, &bodies, &mut pins, n)?;
        let (loads, output) = resolve_loads(system, dynamics, &bodies, &sliders)?;
        let elements = resolve_elements(system, dynamics, &bodies)?;
        let g = dynamics.gravity.unwrap_or([0.0, 0.0]);
        Ok(ForcePlan {
            bodies,
            pins,
            sliders,
            struts,
            torques,
            effort_column,
            gravity: DVec2::new(
                check_number("gravity", "x", g[0])?,
                check_number("gravity", "y", g[1])?,
            ),
            loads,
            elements,
            output,
            n,
            scale: system.size(),
            inertial,
            sparse: std::sync::OnceLock::new(),
        })
    }
}

/// Finds an equation body by name.
fn body_index(name: &str, bodies: &[EqBody]) -> Option<usize> {
    bodies.iter().position(|b| b.name == name)
}

/// The equation bodies (links that are not extensible; slider blocks come later) and the struts
/// (extensible links, two-force members).
fn equation_bodies(system: &LoopSystem, all: &[crate::links::Body]) -> (Vec<EqBody>, Vec<Strut>) {
    // Equation bodies: links (not extensible), then massless slider blocks.
    let mut bodies: Vec<EqBody> = Vec::new();
    let mut struts: Vec<Strut> = Vec::new();
    for b in all.iter().filter(|b| b.name != GROUND) {
        let reference = b.reference;
        if reference.is_some_and(|r| matches!(system.vectors[r].role, Role::Extensible { .. })) {
            struts.push(Strut {
                vector: reference.unwrap_or_default(),
                driven: None,
            });
            continue;
        }
        bodies.push(EqBody {
            name: b.name.clone(),
            reference,
            joint: None,
            slider: None,
            com: DVec2::ZERO,
            mass: 0.0,
            inertia: 0.0,
            turn: turn_of(system, reference),
        });
    }
    (bodies, struts)
}

/// The mass properties of `dynamics.masses` given to their bodies: each link once, a mass not
/// negative, the centre of mass (by default the centroid of the joints) in the body's frame.
fn set_masses(
    system: &LoopSystem,
    dynamics: &Dynamics,
    all: &[crate::links::Body],
    bodies: &mut [EqBody],
) -> Result<(), ForceError> {
    let seed = |j: usize| system.joints[j].seed;
    // Mass properties.
    for (k, m) in dynamics.masses.iter().enumerate() {
        let item = format!("mass of `{}`", m.link);
        if dynamics.masses[..k].iter().any(|x| x.link == m.link) {
            return Err(ModelError::DuplicateId {
                kind: "link in dynamics.masses",
                id: m.link.clone(),
            }
            .into());
        }
        let mass = check_number(&item, "mass", m.mass)?;
        if mass < 0.0 {
            return Err(ModelError::BadValue {
                item,
                field: "mass",
                message: "must not be negative".into(),
            }
            .into());
        }
        let Some(e) = body_index(&m.link, bodies) else {
            return Err(ModelError::UnknownId {
                kind: "moving rigid link",
                id: m.link.clone(),
                referrer: "dynamics.masses".into(),
            }
            .into());
        };
        let Some(body) = all.iter().find(|b| b.name == m.link) else {
            continue;
        };
        let pts: Vec<DVec2> = body.joints.iter().map(|&j| seed(j)).collect();
        let centroid = pts.iter().copied().sum::<DVec2>() / pts.len().max(1) as f64;
        let com = match m.com {
            Some([x, y]) => DVec2::new(check_number(&item, "com", x)?, check_number(&item, "com", y)?),
            None => centroid,
        };
        let inertia = match m.inertia {
            Some(i) => check_number(&item, "inertia", i)?,
            None => default_inertia(mass, &pts, com),
        };
        // The centre of mass in the body's frame, from the sketch.
        let eb = &mut bodies[e];
        eb.mass = mass;
        eb.inertia = inertia;
        eb.com = to_local(system, eb, com);
    }
    Ok(())
}

/// The slider pairs: a massless block at the sliding joint unless a link is the block.
fn slider_pairs(system: &LoopSystem, bodies: &mut Vec<EqBody>) -> Vec<SliderPair> {
    // Slider blocks: massless bodies at the sliding joint unless a link is the block.
    let mut sliders = Vec::new();
    for (k, v) in system.vectors.iter().enumerate() {
        let Role::Slider { slider, on } = &v.role else {
            continue;
        };
        let Some(joint) = v.to else { continue };
        let block = match system.block_of_slider(k).and_then(|b| body_index(&b, bodies)) {
            Some(b) => b,
            None => {
                bodies.push(EqBody {
                    name: format!("{slider} block"),
                    reference: None,
                    joint: Some(joint.0),
                    slider: Some(k),
                    com: DVec2::ZERO,
                    mass: 0.0,
                    inertia: 0.0,
                    turn: turn_of(system, Some(k)),
                });
                bodies.len() - 1
            }
        };
        let carrier = on.as_deref().and_then(|c| body_index(c, bodies));
        sliders.push(SliderPair {
            vector: k,
            joint: joint.0,
            block,
            carrier,
            normal: 0,
            moment: 0,
            driven: None,
        });
    }
    sliders
}

/// The pins: the sides at every joint (bodies and strut ends gathered in one pass each, so that the
/// plan of a large mechanism is linear in its size).
fn pins_of(system: &LoopSystem, all: &[crate::links::Body], bodies: &[EqBody], struts: &[Strut]) -> Vec<Pin> {
    // Pins: the sides at every joint (bodies and strut ends gathered in one pass each, so that
    // the plan of a large mechanism is linear in its size).
    let joints_of: std::collections::HashMap<&str, &[usize]> = all
        .iter()
        .map(|b| (b.name.as_str(), b.joints.as_slice()))
        .collect();
    let mut body_sides: Vec<Vec<(usize, Option<usize>)>> = vec![Vec::new(); system.joints.len()];
    for (e, b) in bodies.iter().enumerate() {
        match b.joint {
            Some(bj) => body_sides[bj].push((e, None)),
            None => (joints_of
                .get(b.name.as_str())
                .into_iter()
                .flat_map(|js| js.iter()))
            .for_each(|&j| body_sides[j].push((e, None))),
        }
    }
    let mut strut_ends: Vec<Vec<(usize, f64)>> = vec![Vec::new(); system.joints.len()];
    for (s, st) in struts.iter().enumerate() {
        let v = &system.vectors[st.vector];
        if let Some(j) = v.from {
            strut_ends[j].push((s, 1.0));
        }
        if let Some(j) = v.to {
            strut_ends[j].push((s, -1.0));
        }
    }
    let mut pins = Vec::new();
    for (j, (sides, strut_sides)) in body_sides.into_iter().zip(strut_ends).enumerate() {
        let ground = system.joints[j].ground;
        // Every joint with something at it: a joint of one body only still passes its loads on.
        if sides.len() + strut_sides.len() + usize::from(ground) < 1 {
            continue;
        }
        let reference = if ground { None } else { sides.first().map(|s| s.0) };
        pins.push(Pin {
            joint: j,
            bodies: sides,
            struts: strut_sides,
            reference,
            own_rows: None,
        });
    }
    pins
}

/// The unknowns' columns: each pin's non-reference body sides, then the sliders' normal forces and
/// moments, then the drivers' efforts. Returns their number, the driven links' torques and each
/// driver's column.
#[allow(clippy::type_complexity)]
fn columns(
    system: &LoopSystem,
    bodies: &[EqBody],
    pins: &mut [Pin],
    sliders: &mut [SliderPair],
    struts: &mut [Strut],
) -> Result<(usize, Vec<(usize, usize, usize)>, Vec<usize>), ForceError> {
    // Columns: each pin's non-reference body sides, then sliders, drivers.
    let mut n = 0;
    for p in pins.iter_mut() {
        for side in &mut p.bodies {
            if Some(side.0) != p.reference {
                side.1 = Some(n);
                n += 2;
            }
        }
    }
    for s in sliders.iter_mut() {
        s.normal = n;
        s.moment = n + 1;
        n += 2;
    }
    let mut torques = Vec::new();
    let mut effort_column = Vec::with_capacity(system.drivers.len());
    for (d, driver) in system.drivers.iter().enumerate() {
        match driver.target {
            DriverTarget::Angle(a) => {
                let root = system.angles[a].root;
                let Role::Link { link } = &system.vectors[root].role else {
                    return Err(ForceError::EndDriver(driver.name.clone()));
                };
                let Some(e) = body_index(link, bodies) else {
                    return Err(ForceError::EndDriver(driver.name.clone()));
                };
                torques.push((d, e, n));
            }
            DriverTarget::Length(l) => {
                let root = system.lengths[l].root;
                if let Some(s) = sliders.iter_mut().find(|s| s.vector == root.0) {
                    s.driven = Some(n);
                } else if let Some(st) = struts.iter_mut().find(|s| s.vector == root.0) {
                    st.driven = Some(n);
                } else {
                    return Err(ForceError::EndDriver(driver.name.clone()));
                }
            }
            DriverTarget::Path { .. } => return Err(ForceError::EndDriver(driver.name.clone())),
        }
        effort_column.push(n);
        n += 1;
    }
    if n > MAX_UNKNOWNS {
        return Err(ForceError::TooLarge(n));
    }
    Ok((n, torques, effort_column))
}

/// The equations' rows (three per body, two per pin with no body to take the rest) against the
/// `n` unknowns: an error saying why when they differ.
fn check_rows(system: &LoopSystem, bodies: &[EqBody], pins: &mut [Pin], n: usize) -> Result<(), ForceError> {
    // Rows: three per body, two per pin with no body to take the rest.
    let mut rows = 3 * bodies.len();
    for p in pins.iter_mut() {
        if p.reference.is_none() && !system.joints[p.joint].ground {
            p.own_rows = Some(rows);
            rows += 2;
        }
    }
    if rows != n {
        let undriven = (system.angles.iter())
            .filter(|a| {
                a.kind == VarKind::Unknown && matches!(system.vectors[a.root].role, Role::Virtual { .. })
            })
            .count();
        let why = if undriven > 0 {
            "an open chain's end is free (its chain needs its joints driven and its end unloaded)".to_string()
        } else if rows > n {
            "more equations than forces: a body is free to move that no driver holds".to_string()
        } else {
            "more forces than equations: redundant joints over-constrain the mechanism".to_string()
        };
        return Err(ForceError::Count {
            equations: rows,
            unknowns: n,
            why,
        });
    }
    Ok(())
}
