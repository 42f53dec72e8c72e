//! Building a [`ForcePlan`]: the equation bodies and their mass properties, the pins, sliders and
//! drivers with their unknown columns, and the loads, springs and dampers resolved to where they act.

use glam::DVec2;

use super::{
    Attachment, Dynamics, Element, EqBody, ForceError, ForcePlan, Frame, Load, LoadKind, MAX_UNKNOWNS, Pin,
    Place, SliderPair, Strut, Table,
};
use crate::complex::{cross, mul, mul_conj, unit};
use crate::error::ModelError;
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
        let seed = |j: usize| system.joints[j].seed;
        // Equation bodies: links (not extensible), then massless slider blocks.
        let mut bodies: Vec<EqBody> = Vec::new();
        let mut struts: Vec<Strut> = Vec::new();
        let all = system.bodies();
        for b in all.iter().filter(|b| b.name != "ground") {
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
        let body_index = |name: &str, bodies: &[EqBody]| bodies.iter().position(|b| b.name == name);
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
            let Some(e) = body_index(&m.link, &bodies) else {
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
        // Slider blocks: massless bodies at the sliding joint unless a link is the block.
        let mut sliders = Vec::new();
        for (k, v) in system.vectors.iter().enumerate() {
            let Role::Slider { slider, on } = &v.role else {
                continue;
            };
            let Some(joint) = v.to else { continue };
            let block = match system.block_of_slider(k).and_then(|b| body_index(&b, &bodies)) {
                Some(b) => b,
                None => {
                    bodies.push(EqBody {
                        name: format!("{slider} block"),
                        reference: None,
                        joint: Some(joint),
                        slider: Some(k),
                        com: DVec2::ZERO,
                        mass: 0.0,
                        inertia: 0.0,
                        turn: turn_of(system, Some(k)),
                    });
                    bodies.len() - 1
                }
            };
            let carrier = on.as_deref().and_then(|c| body_index(c, &bodies));
            sliders.push(SliderPair {
                vector: k,
                joint,
                block,
                carrier,
                normal: 0,
                moment: 0,
                driven: None,
            });
        }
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
        // Columns: each pin's non-reference body sides, then sliders, drivers.
        let mut n = 0;
        for p in &mut pins {
            for side in &mut p.bodies {
                if Some(side.0) != p.reference {
                    side.1 = Some(n);
                    n += 2;
                }
            }
        }
        for s in &mut sliders {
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
                    let Some(e) = body_index(link, &bodies) else {
                        return Err(ForceError::EndDriver(driver.name.clone()));
                    };
                    torques.push((d, e, n));
                }
                DriverTarget::Length(l) => {
                    let root = system.lengths[l].root;
                    if let Some(s) = sliders.iter_mut().find(|s| s.vector == root) {
                        s.driven = Some(n);
                    } else if let Some(st) = struts.iter_mut().find(|s| s.vector == root) {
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
        // Rows: three per body, two per pin with no body to take the rest.
        let mut rows = 3 * bodies.len();
        for p in &mut pins {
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
                "an open chain's end is free (its chain needs its joints driven and its end unloaded)"
                    .to_string()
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

/// How a body's angle is read from a state: the slot of its vector's angle variable and the unit
/// of the vector's offset from it, or the unit of a fixed angle.
fn turn_of(system: &LoopSystem, vector: Option<usize>) -> (Option<usize>, DVec2) {
    match vector.map(|k| system.vectors[k].theta) {
        Some(crate::system::Angle::Var { var, offset }) => (Some(var + 1), unit(offset)),
        Some(crate::system::Angle::Fixed(a)) => (None, unit(a)),
        None => (None, DVec2::X),
    }
}

/// Where a point of the sketch is in an equation body's frame (its origin and angle in the sketch).
fn to_local(system: &LoopSystem, body: &EqBody, p: DVec2) -> DVec2 {
    let (origin, theta) = match (body.reference, body.joint) {
        (Some(r), _) => {
            let v = &system.vectors[r];
            (
                v.from.map_or(DVec2::ZERO, |j| system.joints[j].seed),
                v.seed_theta,
            )
        }
        (None, Some(j)) => (
            system.joints[j].seed,
            body.slider.map_or(0.0, |k| system.vectors[k].seed_theta),
        ),
        _ => (DVec2::ZERO, 0.0),
    };
    mul_conj(p - origin, unit(theta))
}

/// The equation body named `link` (a moving rigid link), or `None` for `ground`.
fn body_named(link: &str, bodies: &[EqBody], referrer: &str) -> Result<Option<usize>, ForceError> {
    if link == "ground" {
        return Ok(None);
    }
    match bodies.iter().position(|b| b.name == link) {
        Some(e) => Ok(Some(e)),
        None => Err(ModelError::UnknownId {
            kind: "moving rigid link",
            id: link.into(),
            referrer: referrer.into(),
        }
        .into()),
    }
}

fn joint_named(system: &LoopSystem, id: &str, referrer: &str) -> Result<usize, ForceError> {
    system.joint_index(id).ok_or_else(|| {
        ForceError::from(ModelError::UnknownId {
            kind: "joint",
            id: id.into(),
            referrer: referrer.into(),
        })
    })
}

fn vector_of(item: &str, field: &'static str, v: [f64; 2]) -> Result<DVec2, ForceError> {
    Ok(DVec2::new(
        check_number(item, field, v[0])?,
        check_number(item, field, v[1])?,
    ))
}

/// An attachment's place: a joint's pin, a point of a body, or a fixed point.
fn place_of(system: &LoopSystem, bodies: &[EqBody], a: &Attachment, item: &str) -> Result<Place, ForceError> {
    match a {
        Attachment::Joint(j) => Ok(Place::Joint(joint_named(system, j, item)?)),
        Attachment::Point { link, at } => {
            let p = vector_of(item, "at", *at)?;
            Ok(match body_named(link, bodies, item)? {
                Some(e) => Place::Body(e, to_local(system, &bodies[e], p)),
                None => Place::Ground(p),
            })
        }
    }
}

/// The loads of `dynamics`, checked, and the index of the output load.
fn resolve_loads(
    system: &LoopSystem,
    dynamics: &Dynamics,
    bodies: &[EqBody],
    sliders: &[SliderPair],
) -> Result<(Vec<Load>, Option<usize>), ForceError> {
    let mut loads = Vec::new();
    for (k, l) in dynamics.loads.iter().enumerate() {
        let item =
            l.id.as_ref()
                .map_or_else(|| format!("loads[{k}]"), |id| format!("load `{id}`"));
        let link = match &l.link {
            Some(name) => body_named(name, bodies, &item)?,
            None => None,
        };
        let bad = |field: &'static str, message: &str| -> ForceError {
            ModelError::BadValue {
                item: item.clone(),
                field,
                message: message.into(),
            }
            .into()
        };
        let time = match &l.time_table {
            Some(rows) => Some(Table::new(&item, "time_table", rows)?),
            None => None,
        };
        let along = l.along.is_some() || l.along_table.is_some();
        let (place, kind) = match (&l.joint, l.force, l.point, l.torque, &l.slider) {
            (Some(_), Some(_), None, None, None) | (None, Some(_), Some(_), None, None) if !along => {
                let f = vector_of(&item, "force", l.force.unwrap_or_default())?;
                let place = match (&l.joint, l.point, link) {
                    (Some(j), _, _) => Place::Joint(joint_named(system, j, &item)?),
                    (None, Some(p), Some(e)) => {
                        Place::Body(e, to_local(system, &bodies[e], vector_of(&item, "point", p)?))
                    }
                    _ => return Err(bad("link", "a force at a point names the moving link it acts on")),
                };
                let turns_with = match (l.frame.unwrap_or_default(), link) {
                    (Frame::Ground, _) => None,
                    (Frame::Link, Some(e)) => Some(e),
                    (Frame::Link, None) => {
                        return Err(bad("frame", "a force in a link's frame names the moving link"));
                    }
                };
                let f = match turns_with {
                    Some(e) => mul_conj(f, unit(to_local_angle(system, &bodies[e]))),
                    None => f,
                };
                (place, LoadKind::Force { f, turns_with })
            }
            (None, None, None, Some(t), None) if !along => match link {
                Some(e) => (
                    Place::Ground(DVec2::ZERO),
                    LoadKind::Torque(e, check_number(&item, "torque", t)?),
                ),
                None => return Err(bad("link", "a torque names the moving link it acts on")),
            },
            (None, None, None, None, Some(name)) if along && l.link.is_none() => {
                let Some(s) = sliders.iter().position(|s| {
                    matches!(&system.vectors[s.vector].role, crate::system::Role::Slider { slider, .. } if slider == name)
                }) else {
                    return Err(ModelError::UnknownId {
                        kind: "slider",
                        id: name.clone(),
                        referrer: item,
                    }
                    .into());
                };
                let (force, table) = match (l.along, &l.along_table) {
                    (Some(f), None) => (check_number(&item, "along", f)?, None),
                    (None, Some(rows)) => (0.0, Some(Table::new(&item, "along_table", rows)?)),
                    _ => return Err(bad("along", "give `along` or `along_table`, not both")),
                };
                (
                    Place::Joint(sliders[s].joint),
                    LoadKind::Along {
                        slider: s,
                        force,
                        table,
                    },
                )
            }
            _ => {
                return Err(bad(
                    "load",
                    "give a `joint` and a `force`; a `link`, a `point` and a `force`; a `link` and a `torque`; or a `slider` and `along` or `along_table`",
                ));
            }
        };
        loads.push(Load {
            id: l.id.clone(),
            place,
            kind,
            time,
        });
    }
    let output = match &dynamics.output {
        None => None,
        Some(id) => Some(
            loads
                .iter()
                .position(|l| l.id.as_ref() == Some(id))
                .ok_or_else(|| {
                    ForceError::from(ModelError::UnknownId {
                        kind: "load",
                        id: id.clone(),
                        referrer: "dynamics.output".into(),
                    })
                })?,
        ),
    };
    Ok((loads, output))
}

/// The sketch angle of a body's frame.
fn to_local_angle(system: &LoopSystem, body: &EqBody) -> f64 {
    match (body.reference, body.slider) {
        (Some(r), _) => system.vectors[r].seed_theta,
        (None, Some(k)) => system.vectors[k].seed_theta,
        _ => 0.0,
    }
}

/// The springs and dampers of `dynamics`, checked.
fn resolve_elements(
    system: &LoopSystem,
    dynamics: &Dynamics,
    bodies: &[EqBody],
) -> Result<Vec<Element>, ForceError> {
    let mut out = Vec::new();
    let non_negative = |item: &str, field: &'static str, x: f64| -> Result<f64, ForceError> {
        if check_number(item, field, x)? < 0.0 {
            return Err(ModelError::BadValue {
                item: item.into(),
                field,
                message: "must not be negative".into(),
            }
            .into());
        }
        Ok(x)
    };
    for s in &dynamics.springs {
        let item = format!("spring `{}`", s.id);
        let ends = [
            place_of(system, bodies, &s.from, &item)?,
            place_of(system, bodies, &s.to, &item)?,
        ];
        let stiffness = check_number(&item, "stiffness", s.stiffness)?;
        let free = match s.free_length {
            Some(l) => non_negative(&item, "free_length", l)?,
            None => {
                let seed = |p: Place| match p {
                    Place::Joint(j) => system.joints[j].seed,
                    Place::Body(e, local) => sketch_point(system, &bodies[e], local),
                    Place::Ground(p) => p,
                };
                (seed(ends[1]) - seed(ends[0])).length()
            }
        };
        out.push(Element::Spring {
            ends,
            stiffness,
            free,
        });
    }
    for d in &dynamics.dampers {
        let item = format!("damper `{}`", d.id);
        let c = non_negative(&item, "coefficient", d.coefficient)?;
        out.push(match (&d.from, &d.to, &d.links) {
            (Some(a), Some(b), None) => Element::Linear {
                ends: [
                    place_of(system, bodies, a, &item)?,
                    place_of(system, bodies, b, &item)?,
                ],
                c,
            },
            (None, None, Some([a, b])) => Element::Rotational {
                bodies: [body_named(a, bodies, &item)?, body_named(b, bodies, &item)?],
                c,
            },
            _ => {
                return Err(ModelError::BadValue {
                    item,
                    field: "damper",
                    message: "give `from` and `to` (linear), or `links` (rotational)".into(),
                }
                .into());
            }
        });
    }
    Ok(out)
}

/// Where a body's local point is in the sketch (the inverse of [`to_local`]).
fn sketch_point(system: &LoopSystem, body: &EqBody, local: DVec2) -> DVec2 {
    let origin = match (body.reference, body.joint) {
        (Some(r), _) => system.vectors[r]
            .from
            .map_or(DVec2::ZERO, |j| system.joints[j].seed),
        (None, Some(j)) => system.joints[j].seed,
        _ => DVec2::ZERO,
    };
    origin + mul(unit(to_local_angle(system, body)), local)
}
