//! Open chains, closed by the paper's virtual ground vector (§2–3: "any open-loop mechanism can be
//! converted into a closed-loop mechanism by adding a stationary ground link"): a vector from a
//! ground point, its base, to the chain's free end, with its length and angle both variables. With
//! the chain's joints driven, its loop is position case 1 (r and θ of one vector) and gives the free
//! end's polar coordinates and their rates; with the virtual vector driven instead (its r and θ, or
//! the end along a path), the chain's joint angles are the unknowns — inverse kinematics by the same
//! loop equations (case 4 for a 2R arm: elbow up and elbow down).
//!
//! Which joints are free ends: a variable (a link's angle, a slider's travel) that no loop's
//! equations hold cannot be solved, and lies on a chain hanging from the ground or from a closed
//! mechanism. Each such chain's tip — a joint that only one vector reaches, not a ground joint — gets
//! a virtual vector, the farthest tips (in links from the ground) first, until every variable is in
//! a loop. A coupler point of a closed loop needs none: its link's angle is solved by the loop.

use std::collections::VecDeque;

use glam::DVec2;

use crate::error::ModelError;
use crate::model::{DriverKind, DriverSpec, check_number, virtual_name};
use crate::system::{Angle, EndPath, Length, LoopSystem, Role, Var, VarKind, Vector};

/// The free ends of `system` and their bases: those asked for (`declared`: a joint and, if chosen, a
/// ground joint for its base), then the tips of the chains whose variables no loop holds. The
/// base of an end not given one is the ground joint it hangs from, nearest by links. Also returns
/// the loops of `system` as it is (before any virtual vector), which it needed to find them.
pub(crate) fn free_ends(
    system: &LoopSystem,
    declared: &[(usize, Option<usize>)],
) -> (Vec<(usize, usize)>, Vec<crate::system::Loop>) {
    let n = system.joints.len();
    let mut adjacent: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (k, v) in system.vectors.iter().enumerate() {
        if let (Some(a), Some(b)) = (v.from, v.to) {
            adjacent[a].push((b, k));
            adjacent[b].push((a, k));
        }
    }
    // Links from the ground, the vector each joint was reached along, and its ground joint.
    let mut hops = vec![usize::MAX; n];
    let mut parent: Vec<Option<(usize, usize)>> = vec![None; n];
    let mut root = vec![usize::MAX; n];
    let mut queue = VecDeque::new();
    for (j, joint) in system.joints.iter().enumerate() {
        if joint.ground {
            hops[j] = 0;
            root[j] = j;
            queue.push_back(j);
        }
    }
    while let Some(j) = queue.pop_front() {
        for &(o, k) in &adjacent[j] {
            if hops[o] == usize::MAX {
                hops[o] = hops[j] + 1;
                parent[o] = Some((j, k));
                root[o] = root[j];
                queue.push_back(o);
            }
        }
    }
    // The variables the loops already hold.
    let mut held_angle = vec![false; system.angles.len()];
    let mut held_length = vec![false; system.lengths.len()];
    let hold = |k: usize, ha: &mut [bool], hl: &mut [bool]| {
        let v = &system.vectors[k];
        if let Angle::Var { var, .. } = v.theta {
            ha[var] = true;
        }
        if let Length::Var(var) = v.r {
            hl[var] = true;
        }
    };
    let loops = crate::model::find_loops(system);
    for lp in &loops {
        for t in &lp.terms {
            hold(t.vector, &mut held_angle, &mut held_length);
        }
    }
    // A vector's variables, held once every vector of the variable's body is: by the angle.
    let held = |k: usize, ha: &[bool], hl: &[bool]| {
        let v = &system.vectors[k];
        let angle = match v.theta {
            Angle::Var { var, .. } => ha[var],
            Angle::Fixed(_) => true,
        };
        let length = match v.r {
            Length::Var(var) => hl[var],
            Length::Fixed(_) => true,
        };
        angle && length
    };
    let mut ends: Vec<(usize, usize)> = Vec::new();
    // The loop of a new vector runs back along the chain: its variables are then held.
    let close = |end: usize, ha: &mut [bool], hl: &mut [bool]| {
        let mut j = end;
        while let Some((p, k)) = parent[j] {
            hold(k, ha, hl);
            j = p;
        }
    };
    for &(end, base) in declared {
        if root[end] == usize::MAX {
            continue;
        }
        close(end, &mut held_angle, &mut held_length);
        ends.push((end, base.unwrap_or(root[end])));
    }
    let mut tips: Vec<usize> = (0..n)
        .filter(|&j| {
            !system.joints[j].ground
                && adjacent[j].len() == 1
                && root[j] != usize::MAX
                && !ends.iter().any(|e| e.0 == j)
        })
        .collect();
    tips.sort_by_key(|&j| (std::cmp::Reverse(hops[j]), j));
    for j in tips {
        let (_, k) = adjacent[j][0];
        if !held(k, &held_angle, &held_length) {
            close(j, &mut held_angle, &mut held_length);
            ends.push((j, root[j]));
        }
    }
    (ends, loops)
}

/// Adds the virtual vector of each end (joint, base) to `system`: `virtual:<end>` from the base to
/// the end, with a new length and a new angle variable (unknown; a driver of the end sets them
/// later), seeded from the sketch. Returns each end's vector.
///
/// # Errors
/// When an end is at its base (its virtual vector would have no angle).
pub(crate) fn add_virtual_vectors(
    system: &mut LoopSystem,
    ends: &[(usize, usize)],
) -> Result<Vec<usize>, ModelError> {
    let min = system.size() * crate::model::MIN_RELATIVE_LENGTH;
    let mut out = Vec::with_capacity(ends.len());
    for &(end, base) in ends {
        let name = system.joints[end].name.clone();
        let d = system.joints[end].seed - system.joints[base].seed;
        let r = d.length();
        if !(r > min) {
            return Err(ModelError::BadLength {
                item: format!(
                    "free end `{name}`: it is at its virtual vector's base `{}`; choose another base",
                    system.joints[base].name
                ),
                value: r,
            });
        }
        let theta = d.y.atan2(d.x);
        let k = system.vectors.len();
        system.lengths.push(Var {
            name: format!("r({})", virtual_name(&name)),
            kind: VarKind::Unknown,
            root: k,
            seed: r,
            nonnegative: true,
        });
        system.angles.push(Var {
            name: format!("θ({})", virtual_name(&name)),
            kind: VarKind::Unknown,
            root: k,
            seed: theta,
            nonnegative: false,
        });
        system.vectors.push(Vector {
            name: virtual_name(&name),
            from: Some(base),
            to: Some(end),
            r: Length::Var(system.lengths.len() - 1),
            theta: Angle::Var {
                var: system.angles.len() - 1,
                offset: 0.0,
            },
            role: Role::Virtual { end: name },
            seed_r: r,
            seed_theta: theta,
        });
        out.push(k);
    }
    Ok(out)
}

/// Checks the path fields of a driver against its kind: `start` and `angle_deg` belong to a line,
/// `centre` and `radius` to a circle, `points` and `closed` to a table of points; each kind needs
/// its own.
pub(crate) fn check_path_fields(spec: &DriverSpec, label: &str) -> Result<(), ModelError> {
    let bad = |message: String| ModelError::BadDriver {
        driver: label.into(),
        message,
    };
    let fields = [
        ("start", spec.start.is_some(), DriverKind::Line),
        ("angle_deg", spec.angle_deg.is_some(), DriverKind::Line),
        ("centre", spec.centre.is_some(), DriverKind::Circle),
        ("radius", spec.radius.is_some(), DriverKind::Circle),
        ("points", spec.points.is_some(), DriverKind::Points),
        ("closed", spec.closed, DriverKind::Points),
    ];
    if let Some((f, _, owner)) = fields
        .iter()
        .find(|(_, given, owner)| *given && *owner != spec.kind)
    {
        return Err(bad(format!("`{f}` belongs to a {} driver", kind_word(*owner))));
    }
    match spec.kind {
        DriverKind::Line if spec.angle_deg.is_none() => {
            Err(bad("a line driver needs `angle_deg`, the line's direction".into()))
        }
        DriverKind::Circle if spec.centre.is_none() => Err(bad("a circle driver needs `centre`".into())),
        DriverKind::Points if spec.points.is_none() => Err(bad("a points driver needs its `points`".into())),
        _ => Ok(()),
    }
}

/// The spline of a points driver through `points` shifted by `-base`.
fn table(spec: &DriverSpec, label: &str, base: DVec2) -> Result<EndPath, ModelError> {
    let item = format!("driver `{label}`");
    let points = spec.points.as_deref().unwrap_or_default();
    if points.len() > crate::spline::MAX_POINTS {
        return Err(ModelError::TooLarge {
            what: "points of a path",
            count: points.len(),
            limit: crate::spline::MAX_POINTS,
        });
    }
    let mut out = Vec::with_capacity(points.len());
    for &[x, y] in points {
        out.push(
            DVec2::new(
                check_number(&item, "points", x)?,
                check_number(&item, "points", y)?,
            ) - base,
        );
    }
    let spline = crate::spline::Spline::new(out, spec.closed).map_err(|e| ModelError::BadDriver {
        driver: label.into(),
        message: format!("its path: {e}"),
    })?;
    Ok(EndPath::Points(Box::new(spline)))
}

/// The path of a line or circle driver of an end whose virtual vector runs from `base` to the end at
/// `end` (both in the frame, as sketched), relative to the base, and the path parameter's value at
/// the sketched end (the driver's default initial value): the travel from `start` along the line
/// (start defaults to the end itself), or the end's angle about the circle's centre.
///
/// # Errors
/// When a number is not finite or too large, or the circle has no radius.
pub(crate) fn path_of(
    spec: &DriverSpec,
    label: &str,
    base: DVec2,
    end: DVec2,
) -> Result<(EndPath, f64), ModelError> {
    let item = format!("driver `{label}`");
    match spec.kind {
        DriverKind::Line => {
            let deg = check_number(&item, "angle_deg", spec.angle_deg.unwrap_or_default())?;
            let dir = crate::complex::unit(deg.to_radians());
            let start = match spec.start {
                Some([x, y]) => {
                    DVec2::new(check_number(&item, "start", x)?, check_number(&item, "start", y)?)
                }
                None => end,
            };
            Ok((
                EndPath::Line {
                    start: start - base,
                    dir,
                },
                (end - start).dot(dir),
            ))
        }
        DriverKind::Circle => {
            let [x, y] = spec.centre.unwrap_or_default();
            let centre = DVec2::new(
                check_number(&item, "centre", x)?,
                check_number(&item, "centre", y)?,
            );
            let d = end - centre;
            let radius = d.length();
            if !(radius > 0.0) {
                return Err(ModelError::BadDriver {
                    driver: label.into(),
                    message: "the circle's centre is the end itself: the circle has no radius".into(),
                });
            }
            Ok((
                EndPath::Circle {
                    centre: centre - base,
                    radius,
                },
                d.y.atan2(d.x),
            ))
        }
        // From the first point (the end assembles there, nearest its sketched pose).
        DriverKind::Points => Ok((table(spec, label, base)?, 0.0)),
        DriverKind::Angle | DriverKind::Length => Err(ModelError::BadDriver {
            driver: label.into(),
            message: "only a line, circle or points driver has a path".into(),
        }),
    }
}

/// The path of a loop-form line or circle driver, relative to its virtual vector's tail: a line
/// through `start` (required) in direction `angle_deg`, a circle about `centre` of `radius`
/// (required). `None` for an angle or length driver.
///
/// # Errors
/// When a field is missing, not finite or too large, or the radius is not positive.
pub(crate) fn loop_path(spec: &DriverSpec, label: &str) -> Result<Option<EndPath>, ModelError> {
    let item = format!("driver `{label}`");
    let bad = |message: &str| ModelError::BadDriver {
        driver: label.into(),
        message: message.into(),
    };
    let point = |p: Option<[f64; 2]>, field: &'static str| -> Result<DVec2, ModelError> {
        let [x, y] = p.ok_or_else(|| {
            bad(&format!(
                "in loop form a {} driver needs `{field}`",
                spec_kind(spec)
            ))
        })?;
        Ok(DVec2::new(
            check_number(&item, field, x)?,
            check_number(&item, field, y)?,
        ))
    };
    match spec.kind {
        DriverKind::Line => {
            let deg = check_number(&item, "angle_deg", spec.angle_deg.unwrap_or_default())?;
            Ok(Some(EndPath::Line {
                start: point(spec.start, "start")?,
                dir: crate::complex::unit(deg.to_radians()),
            }))
        }
        DriverKind::Circle => {
            let centre = point(spec.centre, "centre")?;
            let radius = check_number(
                &item,
                "radius",
                spec.radius
                    .ok_or_else(|| bad("in loop form a circle driver needs `radius`"))?,
            )?;
            if !(radius > 0.0) {
                return Err(bad("a circle's `radius` must be positive"));
            }
            Ok(Some(EndPath::Circle { centre, radius }))
        }
        DriverKind::Points => Ok(Some(table(spec, label, DVec2::ZERO)?)),
        DriverKind::Angle | DriverKind::Length => Ok(None),
    }
}

fn spec_kind(spec: &DriverSpec) -> &'static str {
    kind_word(spec.kind)
}

/// A driver kind as the file writes it.
fn kind_word(kind: DriverKind) -> &'static str {
    match kind {
        DriverKind::Line => "line",
        DriverKind::Circle => "circle",
        DriverKind::Points => "points",
        DriverKind::Angle => "angle",
        DriverKind::Length => "length",
    }
}

/// The reachable region of an open chain's free end, where it is an annulus: a serial chain of
/// rigid links turning at revolute joints (from a ground pivot, possibly reached from the virtual
/// vector's base through fixed ground vectors), no link of it in any other loop and no length of
/// it variable. Its links' lengths l₁ … lₙ (a plate's the distance across it between the chain's
/// joints) give the annulus max(0, 2·max lₖ − Σ lₖ) ≤ |E − C| ≤ Σ lₖ about the pivot C: the outer
/// radius with the chain stretched straight, the inner with the longest link folded back on the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// The virtual vector of the end.
    pub vector: usize,
    /// The chain's ground pivot.
    pub centre: DVec2,
    /// The inner radius (0 when the end reaches its pivot).
    pub inner: f64,
    /// The outer radius.
    pub outer: f64,
}

/// The workspaces of `system`'s open chains that are annuli (see [`Workspace`]).
pub fn workspaces(system: &LoopSystem) -> Vec<Workspace> {
    let mut out = Vec::new();
    for (k, v) in system.vectors.iter().enumerate() {
        if !matches!(v.role, Role::Virtual { .. }) {
            continue;
        }
        let Some(lp) = system
            .loops
            .iter()
            .find(|l| l.terms.iter().any(|t| t.vector == k))
        else {
            continue;
        };
        let sign = lp.terms.iter().find(|t| t.vector == k).map_or(1.0, |t| t.sign);
        // Walking the loop the other way from the virtual vector's term: E − base = Σ −sign·sₜ·zₜ.
        let mut offset = DVec2::ZERO;
        let mut links: Vec<(usize, DVec2)> = Vec::new();
        let mut annulus = true;
        for t in lp.terms.iter().filter(|t| t.vector != k) {
            let w = &system.vectors[t.vector];
            let s = -sign * t.sign;
            match (w.r, w.theta) {
                (Length::Fixed(r), Angle::Fixed(th)) => offset += s * r * crate::complex::unit(th),
                (Length::Fixed(r), Angle::Var { var, offset: c }) => {
                    let z = s * r * crate::complex::unit(c);
                    match links.iter_mut().find(|(a, _)| *a == var) {
                        Some((_, sum)) => *sum += z,
                        None => links.push((var, z)),
                    }
                }
                _ => annulus = false,
            }
        }
        // Each link turns freely: its angle is in no other loop.
        let other_loop = |var: usize| {
            system.loops.iter().filter(|l| !std::ptr::eq(*l, lp)).any(|l| {
                l.terms
                    .iter()
                    .any(|t| matches!(system.vectors[t.vector].theta, Angle::Var { var: w, .. } if w == var))
            })
        };
        if !annulus || links.is_empty() || links.iter().any(|&(var, _)| other_loop(var)) {
            continue;
        }
        let lengths: Vec<f64> = links.iter().map(|(_, z)| z.length()).collect();
        let total: f64 = lengths.iter().sum();
        let longest = lengths.iter().copied().fold(0.0, f64::max);
        let base = v.from.map_or(DVec2::ZERO, |b| system.joints[b].seed);
        out.push(Workspace {
            vector: k,
            centre: base + offset,
            inner: (2.0 * longest - total).max(0.0),
            outer: total,
        });
    }
    out
}
