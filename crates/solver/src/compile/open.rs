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
use crate::format::{DriverKind, DriverSpec, Sketch, check_number, driver_numbers, virtual_name};
use crate::system::{
    Angle, AngleVar, Driver, DriverId, DriverTarget, EndPath, JointId, Length, LengthVar, Loop, LoopSystem,
    Role, Var, VarKind, Vector, VectorId,
};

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
            adjacent[a.0].push((b.0, k));
            adjacent[b.0].push((a.0, k));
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
    let loops = super::graph::find_loops(system);
    for lp in &loops {
        for t in &lp.terms {
            hold(t.vector.0, &mut held_angle, &mut held_length);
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
    let min = system.size() * crate::format::MIN_RELATIVE_LENGTH;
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
            root: VectorId(k),
            seed: r,
            nonnegative: true,
        });
        system.angles.push(Var {
            name: format!("θ({})", virtual_name(&name)),
            kind: VarKind::Unknown,
            root: VectorId(k),
            seed: theta,
            nonnegative: false,
        });
        system.vectors.push(Vector {
            name: virtual_name(&name),
            from: Some(JointId(base)),
            to: Some(JointId(end)),
            r: Length::Var(LengthVar(system.lengths.len() - 1)),
            theta: Angle::Var {
                var: AngleVar(system.angles.len() - 1),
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

/// The spline of a points driver through `points` shifted by `-base`.
fn table(points: &[[f64; 2]], closed: bool, label: &str, base: DVec2) -> Result<EndPath, ModelError> {
    let item = format!("driver `{label}`");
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
    let spline = crate::spline::Spline::new(out, closed).map_err(|e| ModelError::BadDriver {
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
    match spec {
        DriverSpec::Line { start, angle_deg, .. } => {
            let deg = check_number(&item, "angle_deg", *angle_deg)?;
            let dir = crate::complex::unit(deg.to_radians());
            let start = match start {
                Some([x, y]) => DVec2::new(
                    check_number(&item, "start", *x)?,
                    check_number(&item, "start", *y)?,
                ),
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
        DriverSpec::Circle { centre: [x, y], .. } => {
            let centre = DVec2::new(
                check_number(&item, "centre", *x)?,
                check_number(&item, "centre", *y)?,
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
        // From the first point (the end assembles there, nearest its sketched place).
        DriverSpec::Points { points, closed, .. } => Ok((table(points, *closed, label, base)?, 0.0)),
        DriverSpec::Angle { .. } | DriverSpec::Length { .. } => Err(ModelError::BadDriver {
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
                spec.kind().word()
            ))
        })?;
        Ok(DVec2::new(
            check_number(&item, field, x)?,
            check_number(&item, field, y)?,
        ))
    };
    match spec {
        DriverSpec::Line { start, angle_deg, .. } => {
            let deg = check_number(&item, "angle_deg", *angle_deg)?;
            Ok(Some(EndPath::Line {
                start: point(*start, "start")?,
                dir: crate::complex::unit(deg.to_radians()),
            }))
        }
        DriverSpec::Circle { centre, radius, .. } => {
            let centre = point(Some(*centre), "centre")?;
            let radius = check_number(
                &item,
                "radius",
                radius.ok_or_else(|| bad("in loop form a circle driver needs `radius`"))?,
            )?;
            if !(radius > 0.0) {
                return Err(bad("a circle's `radius` must be positive"));
            }
            Ok(Some(EndPath::Circle { centre, radius }))
        }
        DriverSpec::Points { points, closed, .. } => Ok(Some(table(points, *closed, label, DVec2::ZERO)?)),
        DriverSpec::Angle { .. } | DriverSpec::Length { .. } => Ok(None),
    }
}

impl Sketch {
    /// Closes the open chains of `system` with virtual vectors (see this module): one for each
    /// listed end (with its base), each end a driver names, and each free end found; then gives each
    /// driver of an end its variables: the virtual vector's angle, length, or both along a path.
    /// Returns the system's loops when no virtual vector was added (they were found on the way).
    pub(super) fn close_open_chains(
        &self,
        system: &mut LoopSystem,
        end_drivers: &[(usize, usize)],
        drivers: &mut [Option<Driver>],
    ) -> Result<Option<Vec<Loop>>, ModelError> {
        let mut declared = self.declared_ends(system)?;
        for &(_, end) in end_drivers {
            if !declared.iter().any(|d| d.0 == end) {
                declared.push((end, None));
            }
        }
        let (ends, loops) = free_ends(system, &declared);
        let vectors = add_virtual_vectors(system, &ends)?;
        for &(d, end) in end_drivers {
            self.drive_end(system, d, end, (&ends, &vectors), drivers)?;
        }
        Ok(ends.is_empty().then_some(loops))
    }

    /// The ends the sketch lists, each a moving joint, with its base (a ground joint) if given.
    fn declared_ends(&self, system: &LoopSystem) -> Result<Vec<(usize, Option<usize>)>, ModelError> {
        let mut declared: Vec<(usize, Option<usize>)> = Vec::new();
        for e in &self.ends {
            let item = format!("end `{}`", e.joint);
            let unknown = |id: &str, referrer: String| ModelError::UnknownId {
                kind: "joint",
                id: id.into(),
                referrer,
            };
            let end = system
                .joint_index(&e.joint)
                .ok_or_else(|| unknown(&e.joint, "ends".into()))?;
            if system.joints[end].ground {
                return Err(ModelError::BadValue {
                    item,
                    field: "joint",
                    message: "a ground joint cannot be a free end".into(),
                });
            }
            // Bases given by coordinates were made ground joints by `with_points`.
            let base = match &e.from {
                None => None,
                Some(p) => {
                    let id = p.joint().unwrap_or_default();
                    let b = system.joint_index(id).ok_or_else(|| unknown(id, item.clone()))?;
                    if !system.joints[b].ground {
                        return Err(ModelError::BadValue {
                            item,
                            field: "from",
                            message: format!(
                                "`{id}` is not a ground joint: a virtual vector starts on the ground"
                            ),
                        });
                    }
                    Some(b)
                }
            };
            if declared.iter().any(|d| d.0 == end) {
                return Err(ModelError::DuplicateId {
                    kind: "end",
                    id: e.joint.clone(),
                });
            }
            declared.push((end, base));
        }
        Ok(declared)
    }

    /// Gives driver `d` of the free end `end` its variables: the virtual vector's angle, length,
    /// or both along a path; `closed` holds the ends found and their virtual vectors.
    fn drive_end(
        &self,
        system: &mut LoopSystem,
        d: usize,
        end: usize,
        closed: (&[(usize, usize)], &[usize]),
        drivers: &mut [Option<Driver>],
    ) -> Result<(), ModelError> {
        let (ends, vectors) = closed;
        let spec = &self.drivers[d];
        let label = spec.label(d);
        let Some(k) = (ends.iter().position(|e| e.0 == end)).map(|i| vectors[i]) else {
            return Err(ModelError::BadDriver {
                driver: label,
                message: format!("`{}` is not connected to the ground", system.joints[end].name),
            });
        };
        let v = &system.vectors[k];
        let (Length::Var(lv), Angle::Var { var: av, .. }) = (v.r, v.theta) else {
            unreachable!("a virtual vector's length and angle are variables")
        };
        let (seed_r, seed_theta) = (v.seed_r, v.seed_theta);
        let base = v.from.map_or(DVec2::ZERO, |b| system.joints[b].seed);
        let take = |var: &mut Var, what: &str| {
            if var.kind != VarKind::Unknown {
                return Err(ModelError::BadDriver {
                    driver: label.clone(),
                    message: format!(
                        "the {what} of end `{}`'s virtual vector has two drivers",
                        system.joints[end].name
                    ),
                });
            }
            var.kind = VarKind::Driven(DriverId(d));
            Ok(())
        };
        let (target, path, seed) = match spec.kind() {
            DriverKind::Angle => {
                take(&mut system.angles[av], "angle")?;
                (DriverTarget::Angle(av), None, seed_theta)
            }
            DriverKind::Length => {
                take(&mut system.lengths[lv], "length")?;
                (DriverTarget::Length(lv), None, seed_r)
            }
            DriverKind::Line | DriverKind::Circle | DriverKind::Points => {
                take(&mut system.angles[av], "angle")?;
                take(&mut system.lengths[lv], "length")?;
                let (path, seed) = path_of(spec, &label, base, system.joints[end].seed)?;
                (
                    DriverTarget::Path {
                        length: lv,
                        angle: av,
                    },
                    Some(path),
                    seed,
                )
            }
        };
        let (value, rate, accel) = driver_numbers(spec, &label, seed)?;
        drivers[d] = Some(Driver {
            name: label,
            target,
            value,
            rate,
            accel,
            path,
        });
        Ok(())
    }
}
