//! The file's loads, springs and dampers resolved to where they act (a joint, a point of a body,
//! a slider), and the frames the force plan reads a body's angle and points in.

use glam::DVec2;

use super::{
    Attachment, Dynamics, Element, EqBody, ForceError, Load, LoadFrame, LoadKind, Place, SliderPair, Table,
};
use crate::complex::{mul, mul_conj, unit};
use crate::error::ModelError;
use crate::format::GROUND;
use crate::format::check_number;
use crate::system::LoopSystem;

/// How a body's angle is read from a state: the slot of its vector's angle variable and the unit
/// of the vector's offset from it, or the unit of a fixed angle.
pub(super) fn turn_of(system: &LoopSystem, vector: Option<usize>) -> (Option<usize>, DVec2) {
    match vector.map(|k| system.vectors[k].theta) {
        Some(crate::system::Angle::Var { var, offset }) => (Some(var + 1), unit(offset)),
        Some(crate::system::Angle::Fixed(a)) => (None, unit(a)),
        None => (None, DVec2::X),
    }
}

/// Where a point of the sketch is in an equation body's frame (its origin and angle in the sketch).
pub(super) fn to_local(system: &LoopSystem, body: &EqBody, p: DVec2) -> DVec2 {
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
    if link == GROUND {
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
pub(super) fn resolve_loads(
    system: &LoopSystem,
    dynamics: &Dynamics,
    bodies: &[EqBody],
    sliders: &[SliderPair],
) -> Result<(Vec<Load>, Option<usize>), ForceError> {
    let mut loads = Vec::new();
    for (k, l) in dynamics.loads.iter().enumerate() {
        loads.push(load(system, bodies, sliders, k, l)?);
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

/// The `k`-th load of the file: a force at a joint or a body's point (in the ground's frame or the
/// link's), a torque on a link, or a force along a slider.
fn load(
    system: &LoopSystem,
    bodies: &[EqBody],
    sliders: &[SliderPair],
    k: usize,
    l: &crate::format::LoadSpec,
) -> Result<Load, ForceError> {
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
                (LoadFrame::Ground, _) => None,
                (LoadFrame::Link, Some(e)) => Some(e),
                (LoadFrame::Link, None) => {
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
            slider_load(system, sliders, l, name, &item)?
        }
        _ => {
            return Err(bad(
                "load",
                "give a `joint` and a `force`; a `link`, a `point` and a `force`; a `link` and a `torque`; or a `slider` and `along` or `along_table`",
            ));
        }
    };
    Ok(Load {
        id: l.id.clone(),
        place,
        kind,
        time,
    })
}

/// A force along slider `name` (a number or a table over its travel), applied at its joint.
fn slider_load(
    system: &LoopSystem,
    sliders: &[SliderPair],
    l: &crate::format::LoadSpec,
    name: &str,
    item: &str,
) -> Result<(Place, LoadKind), ForceError> {
    let Some(s) = sliders.iter().position(|s| {
        matches!(&system.vectors[s.vector].role, crate::system::Role::Slider { slider, .. } if slider == name)
    }) else {
        return Err(ModelError::UnknownId {
            kind: "slider",
            id: name.into(),
            referrer: item.into(),
        }
        .into());
    };
    let (force, table) = match (l.along, &l.along_table) {
        (Some(f), None) => (check_number(item, "along", f)?, None),
        (None, Some(rows)) => (0.0, Some(Table::new(item, "along_table", rows)?)),
        _ => {
            return Err(ModelError::BadValue {
                item: item.into(),
                field: "along",
                message: "give `along` or `along_table`, not both".into(),
            }
            .into());
        }
    };
    Ok((
        Place::Joint(sliders[s].joint),
        LoadKind::Along {
            slider: s,
            force,
            table,
        },
    ))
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
pub(super) fn resolve_elements(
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
