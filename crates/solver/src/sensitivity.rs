//! Sensitivities: how a solved pose moves when a dimension of the mechanism changes, the drivers
//! held — ∂(every joint), ∂(every vector's r and θ) / ∂(a sketch coordinate or a driver's value),
//! exact, at any state. Synthesis polishes designs with them (the Jacobian of its residuals) and
//! tolerance analysis sums them into bands.
//!
//! A dimension p enters the loop equations F(q, p) = Σ sₖ rₖ e^{iθₖ} = 0 through the constants
//! the compiler derives from the sketch: a fixed vector from joint a to joint b has
//! r = |P_b − P_a|, and its direction σ = arg(P_b − P_a) sets a fixed angle θ = σ or a body's
//! offset c = σ − σ_root (σ_root the direction of its angle variable's root vector); a slider's
//! line toward a joint has σ = arg(P_toward − P_through). Moving P_j by dP changes them by
//! dr = u·dP_ab and dσ = (u × dP_ab)/r with u = e^{iσ} and dP_ab = dP_b − dP_a.
//!
//! Differentiating the loops at the state (q the unknown angles and lengths), each vector moves by
//! dzₖ = (drₖ + i rₖ dθₖ) e^{iθₖ}, drₖ and dθₖ the constants' changes plus the unknowns' (dq),
//! so Σ sₖ dzₖ = 0 is linear in dq: F_q dq = −F_p, two rows per loop and a column per unknown —
//! by the implicit-function theorem, the same matrix as the velocity solve's, whose right-hand side
//! is the drivers' rates instead. A driver's value as the dimension gives dq = q̇ at unit rate:
//! the velocity solve's answer by another route (tested). The system is solved by a singular value
//! decomposition: a redundant loop adds consistent rows; a singular pose or a mechanism with free
//! motion left is an error naming it. Joints follow their placements: a ground joint moves by dP
//! when it is the one moved, any other by its parent's change plus sign·dz of its vector.

use glam::DVec2;
use nalgebra::DMatrix;
use thiserror::Error;

use crate::complex::{cross, i_times, mul, unit};
use crate::plan::State;
use crate::system::{Angle, DriverTarget, JointId, JointPlacement, Length, Role, VarKind};
use crate::{LoopSystem, Mechanism};

/// A dimension of a mechanism a pose depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dimension {
    /// A sketch joint's or point's coordinate (x when `x`, else y), by index into the system's
    /// joints: moving it changes the lengths and angles of the links it belongs to.
    Coordinate {
        /// The joint (index into [`LoopSystem::joints`]).
        joint: usize,
        /// The x coordinate (else y).
        x: bool,
    },
    /// A driver's value (its angle or travel), by index into the system's drivers.
    Driver(usize),
    /// The length of a moving link's edge (a vector of fixed length at a body's angle), alone: the
    /// link made longer along itself, its other edges and every other link as they are — a
    /// length tolerance.
    Length(usize),
}

/// How a pose moves with one dimension: the derivative of every joint's position and every
/// vector's length and angle.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// ∂p / ∂dimension of each joint, in system order.
    pub joints: Vec<DVec2>,
    /// (∂r, ∂θ) / ∂dimension of each vector, in system order.
    pub vectors: Vec<[f64; 2]>,
}

/// Why sensitivities could not be found.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SensitivityError {
    /// Occurs when a dimension's name is not one of the mechanism's.
    #[error("dimension `{name}`: {message}")]
    UnknownDimension {
        /// The name given.
        name: String,
        /// What was expected.
        message: String,
    },
    /// Occurs when sketch coordinates are asked of a mechanism given in loop form.
    #[error("dimension `{0}`: a loop-form mechanism has no sketch coordinates")]
    NoSketch(String),
    /// Occurs for a driver along a path, whose sensitivity needs the path's parameter.
    #[error("driver `{0}` moves an end along a path: its sensitivity is the run's velocity")]
    PathDriver(String),
    /// Occurs when the state's loop equations do not determine the unknowns (a singular pose, or
    /// free motion left undriven).
    #[error("the loop equations are singular at this pose (rank {rank} of {unknowns} unknowns)")]
    Singular {
        /// The rank found.
        rank: usize,
        /// The unknowns.
        unknowns: usize,
    },
    /// Occurs when a state does not belong to the mechanism.
    #[error("the state has {got} vectors, the mechanism {expected}")]
    WrongState {
        /// The mechanism's vectors.
        expected: usize,
        /// The state's.
        got: usize,
    },
}

impl Mechanism {
    /// The dimension of a name: `JOINT.x` / `JOINT.y` (a sketch joint or point) or `driver.NAME`.
    ///
    /// # Errors
    /// When the name is not of that form or names nothing of this mechanism.
    pub fn dimension(&self, name: &str) -> Result<Dimension, SensitivityError> {
        let unknown = |message: String| SensitivityError::UnknownDimension {
            name: name.to_string(),
            message,
        };
        if let Some(driver) = name.strip_prefix("driver.") {
            return (self.system.drivers.iter().position(|d| d.name == driver))
                .map(Dimension::Driver)
                .ok_or_else(|| {
                    let names: Vec<&str> = self.system.drivers.iter().map(|d| d.name.as_str()).collect();
                    unknown(format!(
                        "no driver `{driver}` (the drivers: {})",
                        names.join(", ")
                    ))
                });
        }
        if let Some(vector) = name.strip_suffix(".length") {
            let k = (self.system.vectors.iter())
                .position(|v| {
                    v.name == vector
                        && matches!(v.r, crate::system::Length::Fixed(_))
                        && matches!(v.theta, Angle::Var { .. })
                        && matches!(v.role, Role::Link { .. })
                })
                .ok_or_else(|| unknown(format!("no fixed edge `{vector}` of a moving link")))?;
            return Ok(Dimension::Length(k));
        }
        let Some((id, axis)) = name.rsplit_once('.').filter(|(_, a)| *a == "x" || *a == "y") else {
            return Err(unknown(
                "expected JOINT.x, JOINT.y, EDGE.length or driver.NAME".into(),
            ));
        };
        let Some(sketch) = &self.sketch else {
            return Err(SensitivityError::NoSketch(name.to_string()));
        };
        let in_sketch = sketch.joints.iter().any(|j| j.id == id) || sketch.points.iter().any(|p| p.id == id);
        let joint = (self.system.joints.iter().position(|j| j.name == id))
            .filter(|_| in_sketch)
            .ok_or_else(|| unknown(format!("no joint or point `{id}` in the sketch")))?;
        Ok(Dimension::Coordinate {
            joint,
            x: axis == "x",
        })
    }

    /// The name of a dimension, as [`Mechanism::dimension`] reads it.
    pub fn dimension_name(&self, dimension: Dimension) -> String {
        match dimension {
            Dimension::Coordinate { joint, x } => {
                format!("{}.{}", self.system.joints[joint].name, if x { "x" } else { "y" })
            }
            Dimension::Driver(d) => format!("driver.{}", self.system.drivers[d].name),
            Dimension::Length(k) => format!("{}.length", self.system.vectors[k].name),
        }
    }

    /// The sensitivities of `state` (a solved state of this mechanism) to each of `dimensions`,
    /// the drivers held (see the module's documentation for the formulation).
    ///
    /// # Errors
    /// When the pose is singular, a dimension cannot be differentiated, or the state is another's.
    pub fn sensitivities(
        &self,
        state: &State,
        dimensions: &[Dimension],
    ) -> Result<Vec<Sensitivity>, SensitivityError> {
        let system = &self.system;
        if state.vectors.len() != system.vectors.len() {
            return Err(SensitivityError::WrongState {
                expected: system.vectors.len(),
                got: state.vectors.len(),
            });
        }
        let toward = self.slider_targets();
        let direct: Vec<Vec<[f64; 2]>> = (dimensions.iter())
            .map(|&d| self.direct_changes(d, &toward))
            .collect::<Result<_, _>>()?;
        let (columns, angle_col, length_col) = unknown_columns(system);
        let rows = 2 * system.loops.len();
        let mut a = DMatrix::<f64>::zeros(rows, columns);
        let mut b = DMatrix::<f64>::zeros(rows, dimensions.len());
        for (li, lp) in system.loops.iter().enumerate() {
            for t in &lp.terms {
                let v = &system.vectors[t.vector];
                let vs = state.vectors[t.vector];
                let su = t.sign * unit(vs.theta);
                let isu = vs.r * i_times(su);
                if let Angle::Var { var, .. } = v.theta
                    && let Some(c) = angle_col[var]
                {
                    add(&mut a, li, c, isu);
                }
                if let Length::Var(l) = v.r
                    && let Some(c) = length_col[l]
                {
                    add(&mut a, li, c, su);
                }
                for (d, changes) in direct.iter().enumerate() {
                    let [dr, dth] = changes[t.vector];
                    add(&mut b, li, d, -(dr * su + dth * isu));
                }
            }
        }
        let dq = solve(a, b)?;
        Ok((0..dimensions.len())
            .map(|d| {
                assemble(
                    system,
                    state,
                    dimensions[d],
                    &direct[d],
                    &angle_col,
                    &length_col,
                    &dq,
                    d,
                )
            })
            .collect())
    }

    /// For each vector of a slider whose line runs toward a joint: that joint (else `None`).
    pub(crate) fn slider_targets(&self) -> Vec<Option<usize>> {
        let system = &self.system;
        let mut toward = vec![None; system.vectors.len()];
        let Some(sketch) = &self.sketch else {
            return toward;
        };
        for (k, v) in system.vectors.iter().enumerate() {
            if let Role::Slider { slider, .. } = &v.role
                && let Some(s) = sketch.sliders.iter().find(|s| &s.id == slider)
                && let Some(t) = &s.toward
            {
                toward[k] = system.joints.iter().position(|j| &j.name == t);
            }
        }
        toward
    }

    /// The change of each vector's constants (dr, dθ) with the dimension, the unknowns held: for a
    /// coordinate, from the sketch's geometry (the module's formulas); for a driver, its variable's
    /// unit change.
    pub(crate) fn direct_changes(
        &self,
        dimension: Dimension,
        toward: &[Option<usize>],
    ) -> Result<Vec<[f64; 2]>, SensitivityError> {
        let system = &self.system;
        let mut out = vec![[0.0; 2]; system.vectors.len()];
        match dimension {
            Dimension::Length(k) => out[k][0] = 1.0,
            Dimension::Driver(d) => {
                let driver = &system.drivers[d];
                let (angle, length) = match driver.target {
                    DriverTarget::Angle(a) => (Some(a), None),
                    DriverTarget::Length(l) => (None, Some(l)),
                    DriverTarget::Path { .. } => {
                        return Err(SensitivityError::PathDriver(driver.name.clone()));
                    }
                };
                for (k, v) in system.vectors.iter().enumerate() {
                    if let Angle::Var { var, .. } = v.theta
                        && Some(var) == angle
                    {
                        out[k][1] = 1.0;
                    }
                    if let Length::Var(l) = v.r
                        && Some(l) == length
                    {
                        out[k][0] = 1.0;
                    }
                }
            }
            Dimension::Coordinate { joint, x } => {
                if self.sketch.is_none() {
                    return Err(SensitivityError::NoSketch(self.dimension_name(dimension)));
                }
                let e = if x { DVec2::X } else { DVec2::Y };
                let moved = |j: Option<JointId>| {
                    if j.is_some_and(|j| j == joint) {
                        e
                    } else {
                        DVec2::ZERO
                    }
                };
                let seed = |j: Option<JointId>| j.map_or(DVec2::ZERO, |j| system.joints[j].seed);
                // The change of each vector's direction σ and length, from its joints' seeds.
                let mut dsigma = vec![0.0; system.vectors.len()];
                for (k, v) in system.vectors.iter().enumerate() {
                    let (from, to) = match (v.r, toward[k]) {
                        (Length::Fixed(_), _) => (v.from, v.to),
                        (Length::Var(_), Some(t)) => (v.from, Some(JointId(t))),
                        (Length::Var(_), None) => continue,
                    };
                    let (Some(_), Some(_)) = (from, to) else { continue };
                    let chord = seed(to) - seed(from);
                    let d = moved(to) - moved(from);
                    let u = chord.normalize_or_zero();
                    dsigma[k] = cross(u, d) / chord.length();
                    if matches!(v.r, Length::Fixed(_)) {
                        out[k][0] = u.dot(d);
                    }
                }
                for (k, v) in system.vectors.iter().enumerate() {
                    out[k][1] = match v.theta {
                        Angle::Fixed(_) => dsigma[k],
                        Angle::Var { var, .. } => dsigma[k] - dsigma[system.angles[var].root],
                    };
                }
            }
        }
        Ok(out)
    }
}

/// The columns of the unknowns: angle variables first, then lengths (`None` for driven ones).
pub(crate) fn unknown_columns(system: &LoopSystem) -> (usize, Vec<Option<usize>>, Vec<Option<usize>>) {
    let mut n = 0;
    let mut column = |kind: VarKind| {
        (kind == VarKind::Unknown).then(|| {
            n += 1;
            n - 1
        })
    };
    let angles: Vec<Option<usize>> = system.angles.iter().map(|v| column(v.kind)).collect();
    let lengths: Vec<Option<usize>> = system.lengths.iter().map(|v| column(v.kind)).collect();
    (n, angles, lengths)
}

/// Adds a complex entry to the two rows of loop `li`.
pub(crate) fn add(m: &mut DMatrix<f64>, li: usize, col: usize, z: DVec2) {
    m[(2 * li, col)] += z.x;
    m[(2 * li + 1, col)] += z.y;
}

/// Solves A·X = B by a singular value decomposition, every column of A determined.
fn solve(a: DMatrix<f64>, b: DMatrix<f64>) -> Result<DMatrix<f64>, SensitivityError> {
    let unknowns = a.ncols();
    if unknowns == 0 {
        return Ok(DMatrix::zeros(0, b.ncols()));
    }
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let svd = a.svd(true, true);
    let eps = scale * 1e-11;
    let rank = svd.singular_values.iter().filter(|&&s| s > eps).count();
    if rank < unknowns || !scale.is_finite() {
        return Err(SensitivityError::Singular { rank, unknowns });
    }
    svd.solve(&b, eps)
        .map_err(|_| SensitivityError::Singular { rank, unknowns })
}

/// Solves A·X = B: by LU when A is square and its pivots lie within 10⁹ of each other (a
/// well-conditioned pose, the usual case, at a fraction of the cost), else by [`solve`]'s singular
/// value decomposition, which decides the rank.
pub(crate) fn solve_fast(a: DMatrix<f64>, b: DMatrix<f64>) -> Result<DMatrix<f64>, SensitivityError> {
    if a.is_square() && a.ncols() > 0 {
        let lu = a.clone().lu();
        let (lo, hi) = (lu.u().diagonal().iter()).fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
            (lo.min(x.abs()), hi.max(x.abs()))
        });
        if hi.is_finite()
            && lo > 1e-9 * hi
            && let Some(x) = lu.solve(&b)
            && x.iter().all(|v| v.is_finite())
        {
            return Ok(x);
        }
    }
    solve(a, b)
}

/// One dimension's sensitivity from the unknowns' changes: each vector's (dr, dθ), then the joints
/// along their placements.
#[allow(clippy::too_many_arguments)]
fn assemble(
    system: &LoopSystem,
    state: &State,
    dimension: Dimension,
    direct: &[[f64; 2]],
    angle_col: &[Option<usize>],
    length_col: &[Option<usize>],
    dq: &DMatrix<f64>,
    d: usize,
) -> Sensitivity {
    let of = |col: Option<usize>| col.map_or(0.0, |c| dq[(c, d)]);
    let vectors: Vec<[f64; 2]> = (system.vectors.iter().zip(direct))
        .map(|(v, &[dr, dth])| {
            let dr = dr
                + if let Length::Var(l) = v.r {
                    of(length_col[l])
                } else {
                    0.0
                };
            let dth = dth
                + if let Angle::Var { var, .. } = v.theta {
                    of(angle_col[var])
                } else {
                    0.0
                };
            [dr, dth]
        })
        .collect();
    let mut joints = vec![DVec2::ZERO; system.joints.len()];
    let units: Vec<DVec2> = state.vectors.iter().map(|v| unit(v.theta)).collect();
    place_changes(system, state, &units, (dimension, &vectors), &mut joints);
    Sensitivity { joints, vectors }
}

/// The joints' changes along their placements (`out`, one per joint) from the vectors' changes
/// (dr, dθ) under `dimension`: a ground joint moves by the unit step when it is the coordinate
/// moved, any other by its parent's change plus sign·(dr + i r dθ)·e^{iθ} of its vector
/// (`units` holds each vector's e^{iθ} at `state`).
pub(crate) fn place_changes(
    system: &LoopSystem,
    state: &State,
    units: &[DVec2],
    (dimension, vectors): (Dimension, &[[f64; 2]]),
    out: &mut [DVec2],
) {
    for &(j, placement) in &system.placement {
        out[j] = match placement {
            JointPlacement::Fixed(_) => match dimension {
                Dimension::Coordinate { joint, x } if j == joint => {
                    if x {
                        DVec2::X
                    } else {
                        DVec2::Y
                    }
                }
                _ => DVec2::ZERO,
            },
            JointPlacement::Along { parent, vector, sign } => {
                let [dr, dth] = vectors[vector];
                out[parent] + sign * mul(units[vector.0], DVec2::new(dr, state.vectors[vector].r * dth))
            }
        };
    }
}
