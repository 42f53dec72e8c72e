//! A variant of a sketch by named values: `JOINT.x` and `JOINT.y` move a joint (and so change its
//! links' lengths); `driver.NAME.FIELD` sets a driver's initial value or law (`theta0_deg`,
//! `omega`, `alpha` for an angle, `s0`, `v`, `a` for a length). One parser and one edit, shared by
//! `Mechanism.with_dimensions` and `sweep`.

use nbar_solver::Sketch;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;

/// What one named value sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    /// A joint's x (true) or y (false), by index into the sketch's joints.
    Joint(usize, bool),
    /// A driver's field, by index into the sketch's drivers.
    Driver(usize, Field),
}

/// A driver's number a variant sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Field {
    Theta0Deg,
    Omega,
    Alpha,
    S0,
    V,
    A,
}

/// The targets of `names` in `sketch`, each checked.
pub(crate) fn targets(sketch: &Sketch, names: &[String]) -> PyResult<Vec<Target>> {
    names.iter().map(|n| target(sketch, n)).collect()
}

fn target(sketch: &Sketch, name: &str) -> PyResult<Target> {
    if let Some(rest) = name.strip_prefix("driver.") {
        let (driver, field) = rest
            .rsplit_once('.')
            .ok_or_else(|| PyValueError::new_err(format!("variables: `{name}` is not driver.NAME.FIELD")))?;
        let field = match field {
            "theta0_deg" => Field::Theta0Deg,
            "omega" => Field::Omega,
            "alpha" => Field::Alpha,
            "s0" => Field::S0,
            "v" => Field::V,
            "a" => Field::A,
            other => {
                return Err(PyValueError::new_err(format!(
                    "variables: `{name}`: a driver has no `{other}`; expected theta0_deg, omega, alpha (an angle) or s0, v, a (a length)"
                )));
            }
        };
        let index = (0..sketch.drivers.len())
            .find(|&k| sketch.drivers[k].label(k) == driver)
            .ok_or_else(|| {
                PyKeyError::new_err(format!(
                    "variables: no driver `{driver}` in the sketch's drivers (a sketch with default drivers lists none)"
                ))
            })?;
        let angular = sketch.drivers[index].kind().is_angular();
        if angular != matches!(field, Field::Theta0Deg | Field::Omega | Field::Alpha) {
            let (own, kind) = if angular {
                ("theta0_deg, omega, alpha", "an angle")
            } else {
                ("s0, v, a", "a length")
            };
            return Err(PyValueError::new_err(format!(
                "variables: `{name}`: driver `{driver}` has {kind} law; its fields are {own}"
            )));
        }
        return Ok(Target::Driver(index, field));
    }
    let (joint, axis) = name
        .rsplit_once('.')
        .filter(|(_, a)| *a == "x" || *a == "y")
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "variables: `{name}` is not JOINT.x, JOINT.y or driver.NAME.FIELD"
            ))
        })?;
    let index = sketch
        .joints
        .iter()
        .position(|j| j.id == joint)
        .ok_or_else(|| PyKeyError::new_err(format!("variables: no joint `{joint}`")))?;
    Ok(Target::Joint(index, axis == "x"))
}

/// `sketch` with each target set to its value.
pub(crate) fn apply(sketch: &Sketch, targets: &[Target], values: &[f64]) -> Sketch {
    let mut s = sketch.clone();
    for (&t, &v) in targets.iter().zip(values) {
        match t {
            Target::Joint(j, true) => s.joints[j].x = v,
            Target::Joint(j, false) => s.joints[j].y = v,
            Target::Driver(d, field) => {
                // `targets` checked the field against the driver's kind.
                let law = s.drivers[d].law_mut();
                let slot = match field {
                    Field::Theta0Deg | Field::S0 => &mut law.initial,
                    Field::Omega | Field::V => &mut law.rate,
                    Field::Alpha | Field::A => &mut law.accel,
                };
                *slot = Some(v);
            }
        }
    }
    s
}
