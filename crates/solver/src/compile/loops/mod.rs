//! A loop-form file compiled to its loop system: each vector's r and θ read as a number, an unknown
//! (with its guess), a driver's or a tie to another vector's angle; each loop's signed terms
//! checked to walk a closed path over the joints when the vectors name them.

mod parse;
mod ties;

use std::collections::BTreeMap;

use glam::DVec2;

use crate::error::ModelError;
use crate::format::GROUND;
use crate::format::{DriverKind, DriverSpec, LoopFile, check_count, check_ids, check_number, driver_numbers};
use crate::system::{
    Angle, AngleVar, Driver, DriverId, DriverTarget, Joint, JointId, Length, LengthVar, Loop, LoopSystem,
    Role, Term, Var, VarKind, Vector, VectorId,
};

use parse::{RSpec, ThetaSpec, bad, check_closed_walk, parse_r, parse_term, parse_theta, path_start};

/// One loop-form file's compilation in progress: its lookups, its parsed r and θ, and the system as
/// built so far. Its methods are the stages, run in order by [`LoopFile::compile`].
struct LoopCompiler<'a> {
    file: &'a LoopFile,
    index: BTreeMap<&'a str, usize>,
    rs: Vec<RSpec>,
    thetas: Vec<ThetaSpec>,
    /// The driver of each driven angle and length, by vector.
    angle_driver: BTreeMap<usize, usize>,
    length_driver: BTreeMap<usize, usize>,
    system: LoopSystem,
    drivers: Vec<Option<Driver>>,
    /// The angle variable of each vector that is a root (unknown or driven), and every vector's
    /// angle once its ties are resolved.
    var_of: Vec<Option<AngleVar>>,
    angles: Vec<Option<Angle>>,
    joint_of: BTreeMap<String, usize>,
}

impl LoopFile {
    /// Compiles the loop form into a loop system.
    ///
    /// # Errors
    /// When an id is repeated or unknown, a value is out of range, or the loops do not make a system (the error names the loop, vector or value).
    pub fn compile(&self) -> Result<LoopSystem, ModelError> {
        let mut c = LoopCompiler::new(self)?;
        for (d, spec) in self.drivers.iter().enumerate() {
            c.driver(d, spec)?;
        }
        c.driven_have_drivers()?;
        c.angle_vars()?;
        c.resolve_ties()?;
        c.joints_by_name();
        for k in 0..self.vectors.len() {
            c.vector(k)?;
        }
        c.check_bodies()?;
        c.loops()?;
        c.place()
    }
}

impl<'a> LoopCompiler<'a> {
    /// The file's form, counts and ids checked, its vectors indexed and their r and θ parsed.
    fn new(file: &'a LoopFile) -> Result<LoopCompiler<'a>, ModelError> {
        if let Some(f) = &file.form
            && f != "loops"
        {
            return Err(ModelError::UnknownForm(f.clone()));
        }
        for (what, empty) in [
            ("vectors", file.vectors.is_empty()),
            ("loops", file.loops.is_empty()),
        ] {
            if empty {
                return Err(ModelError::EmptyList(what));
            }
        }
        check_count("vectors", file.vectors.len())?;
        check_count("loops", file.loops.len())?;
        check_count("drivers", file.drivers.len())?;
        check_ids(
            "vector",
            file.vectors
                .iter()
                .enumerate()
                .map(|(k, v)| ("vectors", k, v.id.as_str())),
        )?;
        check_ids(
            "loop",
            file.loops
                .iter()
                .enumerate()
                .map(|(k, l)| ("loops", k, l.id.as_str())),
        )?;
        let index: BTreeMap<&str, usize> = file
            .vectors
            .iter()
            .enumerate()
            .map(|(k, v)| (v.id.as_str(), k))
            .collect();
        let rs: Vec<RSpec> = file
            .vectors
            .iter()
            .map(|v| parse_r(&v.id, &v.r))
            .collect::<Result<_, _>>()?;
        let thetas: Vec<ThetaSpec> = file
            .vectors
            .iter()
            .map(|v| parse_theta(&v.id, &v.theta_deg))
            .collect::<Result<_, _>>()?;
        Ok(LoopCompiler {
            file,
            index,
            rs,
            thetas,
            angle_driver: BTreeMap::new(),
            length_driver: BTreeMap::new(),
            system: LoopSystem {
                name: file.name.clone(),
                ..LoopSystem::default()
            },
            drivers: vec![None; file.drivers.len()],
            var_of: vec![None; file.vectors.len()],
            angles: vec![None; file.vectors.len()],
            joint_of: BTreeMap::new(),
        })
    }

    /// A driver: the `vector` it names (driven in the fields its kind drives, once), a virtual one
    /// for a path, and its initial value given.
    fn driver(&mut self, d: usize, spec: &DriverSpec) -> Result<(), ModelError> {
        let label = spec.label(d);
        let bad_driver = |message: String| ModelError::BadDriver {
            driver: label.clone(),
            message,
        };
        let Some(vid) = spec.vector() else {
            return Err(bad_driver(format!(
                "in loop form a driver names a `vector`, not the sketch's `{}`",
                spec.target()
            )));
        };
        let Some(&k) = self.index.get(vid) else {
            return Err(ModelError::UnknownId {
                kind: "vector",
                id: vid.into(),
                referrer: format!("driver `{label}`"),
            });
        };
        let path = matches!(
            spec.kind(),
            DriverKind::Line | DriverKind::Circle | DriverKind::Points
        );
        let angle = path || spec.kind() == DriverKind::Angle;
        let length = path || spec.kind() == DriverKind::Length;
        for (on, map, ok, field) in [
            (
                angle,
                &mut self.angle_driver,
                matches!(self.thetas[k], ThetaSpec::Driven),
                "theta_deg",
            ),
            (
                length,
                &mut self.length_driver,
                matches!(self.rs[k], RSpec::Driven),
                "r",
            ),
        ] {
            if !on {
                continue;
            }
            if !ok {
                return Err(bad_driver(format!(
                    "vector `{vid}` must have `{field}: \"driven\"`"
                )));
            }
            if map.insert(k, d).is_some() {
                return Err(bad_driver(format!("vector `{vid}` has two drivers")));
            }
        }
        if path && !self.file.vectors[k].r#virtual {
            return Err(bad_driver(format!(
                "a line, circle or points driver moves a free end: vector `{vid}` must be `\"virtual\": true`"
            )));
        }
        if spec.law().initial.is_none() {
            let f = if spec.kind().is_angular() {
                "theta0_deg"
            } else {
                "s0"
            };
            return Err(bad_driver(format!(
                "in loop form the initial value `{f}` is required"
            )));
        }
        Ok(())
    }

    /// Every `"driven"` r and θ is named by a driver.
    fn driven_have_drivers(&self) -> Result<(), ModelError> {
        for (k, v) in self.file.vectors.iter().enumerate() {
            if matches!(self.thetas[k], ThetaSpec::Driven) && !self.angle_driver.contains_key(&k) {
                return Err(bad(
                    &v.id,
                    "theta_deg",
                    "is \"driven\" but no angle driver names this vector",
                ));
            }
            if matches!(self.rs[k], RSpec::Driven) && !self.length_driver.contains_key(&k) {
                return Err(bad(
                    &v.id,
                    "r",
                    "is \"driven\" but no length driver names this vector",
                ));
            }
        }
        Ok(())
    }

    /// Angle variables for the unknown and driven roots (a driver of an angle alone made here).
    fn angle_vars(&mut self) -> Result<(), ModelError> {
        for (k, v) in self.file.vectors.iter().enumerate() {
            let (kind, seed) = match self.thetas[k] {
                ThetaSpec::Unknown(g) => (VarKind::Unknown, g),
                ThetaSpec::Driven => {
                    let d = self.angle_driver[&k];
                    let spec = &self.file.drivers[d];
                    let (v0, rate, accel) = driver_numbers(spec, &spec.label(d), 0.0)?;
                    if let Some(path) = super::open::loop_path(spec, &spec.label(d))? {
                        // The vector's angle at the path's start; its driver is made with its length.
                        let (_, [theta, ..]) = path_start(&path, spec, d, v0, rate, accel)?;
                        (VarKind::Driven(DriverId(d)), theta)
                    } else {
                        self.drivers[d] = Some(Driver {
                            name: spec.label(d),
                            target: DriverTarget::Angle(AngleVar(self.system.angles.len())),
                            value: v0,
                            rate,
                            accel,
                            path: None,
                        });
                        (VarKind::Driven(DriverId(d)), v0)
                    }
                }
                _ => continue,
            };
            self.var_of[k] = Some(AngleVar(self.system.angles.len()));
            self.system.angles.push(Var {
                name: format!("θ({})", v.body.clone().unwrap_or_else(|| v.id.clone())),
                kind,
                root: VectorId(k),
                seed,
                nonnegative: false,
            });
        }
        Ok(())
    }

    /// Joints by name, in order of first appearance.
    fn joints_by_name(&mut self) {
        for v in &self.file.vectors {
            for name in [&v.from, &v.to].into_iter().flatten() {
                if !self.joint_of.contains_key(name) {
                    self.joint_of.insert(name.clone(), self.system.joints.len());
                    self.system.joints.push(Joint {
                        name: name.clone(),
                        ground: false,
                        seed: DVec2::ZERO,
                    });
                }
            }
        }
    }

    /// Vector `k`: its length (fixed, unknown, or driven — a driver of a length or a path made
    /// here), its angle as resolved, and its role (virtual, ground, link, slider or extensible).
    fn vector(&mut self, k: usize) -> Result<(), ModelError> {
        let v = &self.file.vectors[k];
        let theta = self.angles[k].unwrap_or(Angle::Fixed(0.0));
        let (r, seed_r) = self.length_of(k, theta)?;
        let seed_theta = match theta {
            Angle::Fixed(t) => t,
            Angle::Var { var, offset } => self.system.angles[var].seed + offset,
        };
        let role = self.role_of(k, r, theta)?;
        if let (Role::Extensible { .. }, Length::Var(l)) = (&role, r) {
            self.system.lengths[l].nonnegative = true;
        }
        self.system.vectors.push(Vector {
            name: v.id.clone(),
            from: v.from.as_ref().map(|n| JointId(self.joint_of[n])),
            to: v.to.as_ref().map(|n| JointId(self.joint_of[n])),
            r,
            theta,
            role,
            seed_r,
            seed_theta,
        });
        Ok(())
    }

    /// Vector `k`'s length and its seed: fixed, a new unknown, or a new driven variable (its
    /// driver made here, of a length or, with the angle `theta`, of a path).
    fn length_of(&mut self, k: usize, theta: Angle) -> Result<(Length, f64), ModelError> {
        let v = &self.file.vectors[k];
        Ok(match self.rs[k] {
            RSpec::Fixed(r) => (Length::Fixed(r), r),
            RSpec::Unknown(g) => {
                self.system.lengths.push(Var {
                    name: format!("r({})", v.slider.clone().unwrap_or_else(|| v.id.clone())),
                    kind: VarKind::Unknown,
                    root: VectorId(k),
                    seed: g,
                    nonnegative: false,
                });
                (Length::Var(LengthVar(self.system.lengths.len() - 1)), g)
            }
            RSpec::Driven => {
                let d = self.length_driver[&k];
                let spec = &self.file.drivers[d];
                let (v0, rate, accel) = driver_numbers(spec, &spec.label(d), 0.0)?;
                let lv = LengthVar(self.system.lengths.len());
                let (target, path, seed) = match super::open::loop_path(spec, &spec.label(d))? {
                    Some(path) => {
                        let ([r, ..], _) = path_start(&path, spec, d, v0, rate, accel)?;
                        let angle = match theta {
                            Angle::Var { var, .. } => var,
                            Angle::Fixed(_) => unreachable!("a path driver's vector has a driven angle"),
                        };
                        (DriverTarget::Path { length: lv, angle }, Some(path), r)
                    }
                    None => (DriverTarget::Length(lv), None, v0),
                };
                self.drivers[d] = Some(Driver {
                    name: spec.label(d),
                    target,
                    value: v0,
                    rate,
                    accel,
                    path,
                });
                self.system.lengths.push(Var {
                    name: format!("r({})", v.slider.clone().unwrap_or_else(|| v.id.clone())),
                    kind: VarKind::Driven(DriverId(d)),
                    root: VectorId(k),
                    seed,
                    nonnegative: v.r#virtual,
                });
                (Length::Var(lv), seed)
            }
        })
    }

    /// Vector `k`'s role from its file entry and whether its length and angle are variables: a
    /// virtual vector, the ground, a link (the body named, else its angle's root), a slider, or an
    /// extensible link (a root of variable length whose angle no other vector shares).
    fn role_of(&self, k: usize, r: Length, theta: Angle) -> Result<Role, ModelError> {
        let v = &self.file.vectors[k];
        let body_of_var = |var: AngleVar| -> String {
            let root = self.system.angles[var].root;
            self.file.vectors[root]
                .body
                .clone()
                .unwrap_or_else(|| self.file.vectors[root].id.clone())
        };
        Ok(match (r, theta) {
            _ if v.r#virtual => {
                if !matches!((r, theta), (Length::Var(_), Angle::Var { .. })) {
                    return Err(bad(
                        &v.id,
                        "virtual",
                        "a virtual vector's `r` and `theta_deg` must each be unknown or driven",
                    ));
                }
                Role::Virtual {
                    end: v.to.clone().unwrap_or_else(|| v.id.clone()),
                }
            }
            // A body named in the file is kept: a block of a prismatic pair shares its
            // carrier's angle (or, on the ground, a fixed one) yet is a body of its own.
            (Length::Fixed(_), Angle::Fixed(_)) => match v.body.as_deref() {
                Some(b) if b != GROUND => Role::Link { link: b.to_string() },
                _ => Role::Ground,
            },
            (Length::Fixed(_), Angle::Var { var, .. }) => Role::Link {
                link: v.body.clone().unwrap_or_else(|| body_of_var(var)),
            },
            (Length::Var(_), Angle::Fixed(_)) => Role::Slider {
                slider: v.slider.clone().unwrap_or_else(|| v.id.clone()),
                on: v.body.clone().filter(|b| b != GROUND),
            },
            (Length::Var(_), Angle::Var { var, .. }) => {
                let shared = self.file.vectors.iter().enumerate().any(|(j, _)| {
                    j != k && matches!(self.angles[j], Some(Angle::Var { var: w, .. }) if w == var)
                });
                if v.slider.is_none() && self.system.angles[var].root == VectorId(k) && !shared {
                    Role::Extensible {
                        link: v.body.clone().unwrap_or_else(|| v.id.clone()),
                    }
                } else {
                    Role::Slider {
                        slider: v.slider.clone().unwrap_or_else(|| v.id.clone()),
                        on: Some(v.body.clone().unwrap_or_else(|| body_of_var(var))),
                    }
                }
            }
        })
    }

    /// Bodies named in the file agree with the angles: the vectors of one body share one angle
    /// variable, and the ground's angles are fixed (a vector of variable length on the ground is
    /// the travel of a slider along a ground line).
    fn check_bodies(&self) -> Result<(), ModelError> {
        let mut body_var: BTreeMap<&str, (Option<AngleVar>, &str)> = BTreeMap::new();
        for (v, spec) in self.system.vectors.iter().zip(&self.file.vectors) {
            let Some(body) = spec.body.as_deref() else {
                continue;
            };
            if spec.slider.is_some() {
                continue;
            }
            let var = match v.theta {
                Angle::Var { var, .. } => Some(var),
                Angle::Fixed(_) => None,
            };
            if body == GROUND && !matches!(v.theta, Angle::Fixed(_)) {
                return Err(bad(
                    &spec.id,
                    "theta_deg",
                    "belongs to `ground` but its angle is not fixed",
                ));
            }
            match body_var.get(body) {
                Some(&(other, first)) if other != var => {
                    return Err(ModelError::BadValue {
                        item: format!("vector `{}`", spec.id),
                        field: "body",
                        message: format!(
                            "it is on body `{body}` with `{first}`, but its angle is not tied to `{first}`'s: the vectors of one body share one angle"
                        ),
                    });
                }
                Some(_) => {}
                None => {
                    body_var.insert(body, (var, spec.id.as_str()));
                }
            }
        }
        Ok(())
    }

    /// The loops: each at least two terms, naming known vectors, walking a closed path.
    fn loops(&mut self) -> Result<(), ModelError> {
        for l in &self.file.loops {
            if l.terms.len() < 2 {
                return Err(ModelError::ShortLoop(l.id.clone()));
            }
            let mut terms = Vec::with_capacity(l.terms.len());
            for t in &l.terms {
                let (sign, exact, trimmed) = parse_term(t);
                let id = if self.index.contains_key(exact) {
                    exact
                } else {
                    trimmed
                };
                let Some(&vector) = self.index.get(id) else {
                    return Err(ModelError::UnknownId {
                        kind: "vector",
                        id: id.into(),
                        referrer: format!("loop `{}`", l.id),
                    });
                };
                terms.push(Term {
                    sign,
                    vector: VectorId(vector),
                });
            }
            self.check_cancelling(&l.id, &terms)?;
            check_closed_walk(&self.system, &l.id, &terms)?;
            self.system.loops.push(Loop {
                name: l.id.clone(),
                terms,
            });
        }
        if self.system.loops.is_empty() {
            return Err(ModelError::NoLoops);
        }
        Ok(())
    }

    /// A loop whose every vector cancels (its signs sum to zero for each: `+r5 −r5`) is no equation:
    /// an error naming the pairs.
    fn check_cancelling(&self, loop_id: &str, terms: &[Term]) -> Result<(), ModelError> {
        let mut net: BTreeMap<usize, f64> = BTreeMap::new();
        for t in terms {
            *net.entry(t.vector.0).or_default() += t.sign;
        }
        if net.values().any(|&s| s != 0.0) {
            return Ok(());
        }
        let pairs: Vec<String> = (net.keys())
            .map(|&k| {
                let id = &self.file.vectors[k].id;
                format!("+{id} and −{id}")
            })
            .collect();
        Err(ModelError::CancellingLoop {
            loop_id: loop_id.into(),
            terms: pairs.join(", "),
        })
    }

    /// The drivers in order, and the joints: ground joints are those fixed relative to the origin;
    /// seeds by walking the seeds.
    fn place(mut self) -> Result<LoopSystem, ModelError> {
        self.system.drivers = self.drivers.into_iter().flatten().collect();
        // Joints: ground joints are those fixed relative to the origin; seeds by walking the seeds.
        let origin = match &self.file.origin {
            Some(o) => {
                let Some(&j) = self.joint_of.get(&o.joint) else {
                    return Err(ModelError::UnknownId {
                        kind: "joint",
                        id: o.joint.clone(),
                        referrer: "origin".into(),
                    });
                };
                self.system.joints[j].seed = DVec2::new(
                    check_number("origin", "x", o.x)?,
                    check_number("origin", "y", o.y)?,
                );
                Some(j)
            }
            None => (!self.system.joints.is_empty()).then_some(0),
        };
        if let Some(o) = origin {
            // Pass 1: place by seeds from the origin to get every joint's sketched position.
            let unreached = self.system.place_joints(Some(o));
            if let Some(&j) = unreached.first() {
                return Err(ModelError::Disconnected(self.system.joints[j].name.clone()));
            }
            let order = self.system.placement.clone();
            for (j, p) in order {
                if let crate::system::JointPlacement::Along { parent, vector, sign } = p {
                    let v = &self.system.vectors[vector];
                    self.system.joints[j].seed = self.system.joints[parent].seed
                        + sign * v.seed_r * crate::complex::unit(v.seed_theta);
                }
            }
            // Pass 2: ground joints are reached from the origin through fixed vectors only.
            let mut ground = vec![false; self.system.joints.len()];
            ground[o] = true;
            let mut changed = true;
            while changed {
                changed = false;
                for v in &self.system.vectors {
                    if let (Role::Ground, Some(a), Some(b)) = (&v.role, v.from, v.to)
                        && ground[a] != ground[b]
                    {
                        ground[a] = true;
                        ground[b] = true;
                        changed = true;
                    }
                }
            }
            for (j, g) in ground.into_iter().enumerate() {
                self.system.joints[j].ground = g;
            }
            self.system.place_joints(Some(o));
        }
        Ok(self.system)
    }
}
