//! The loop form's fields read: a vector's `r` and `theta_deg` (a number, `{"unknown": guess}`,
//! `"driven"`, or for θ a tie `{"tie": id, "plus": deg}`), a loop's signed terms, the closed walk a
//! loop's joints must make, and a path driver's vector at its start.

use serde_json::Value;

use crate::error::ModelError;
use crate::format::{DriverSpec, check_number};
use crate::system::{JointId, LoopSystem, Term};

/// A vector's length as the file gives it: a number, an unknown with its guess, or driven.
pub(super) enum RSpec {
    Fixed(f64),
    Unknown(f64),
    Driven,
}

/// A vector's angle as the file gives it (radians): a number, an unknown with its guess, driven,
/// or tied to another vector's angle plus a constant.
pub(super) enum ThetaSpec {
    Fixed(f64),
    Unknown(f64),
    Driven,
    Tie(String, f64),
}

/// The error of a vector's field `field`.
pub(super) fn bad(item: &str, field: &'static str, message: &str) -> ModelError {
    ModelError::BadValue {
        item: format!("vector `{item}`"),
        field,
        message: message.into(),
    }
}

fn number(item: &str, field: &'static str, v: &Value) -> Result<f64, ModelError> {
    match v.as_f64() {
        Some(x) => check_number(&format!("vector `{item}`"), field, x),
        None => Err(bad(item, field, &format!("expected a number, got {v}"))),
    }
}

pub(super) fn parse_r(id: &str, v: &Value) -> Result<RSpec, ModelError> {
    const ALLOWED: &str = "expected a positive number, \"unknown\", {\"unknown\": guess} or \"driven\"";
    match v {
        Value::Number(_) => {
            let r = number(id, "r", v)?;
            if !(r > 0.0) || r < f64::MIN_POSITIVE {
                return Err(ModelError::BadLength {
                    item: format!("vector `{id}`"),
                    value: r,
                });
            }
            Ok(RSpec::Fixed(r))
        }
        Value::String(s) if s == "unknown" => Ok(RSpec::Unknown(0.0)),
        Value::String(s) if s == "driven" => Ok(RSpec::Driven),
        Value::Object(m) if m.len() == 1 && m.contains_key("unknown") => {
            Ok(RSpec::Unknown(number(id, "r", &m["unknown"])?))
        }
        _ => Err(bad(id, "r", &format!("{ALLOWED}, got {v}"))),
    }
}

pub(super) fn parse_theta(id: &str, v: &Value) -> Result<ThetaSpec, ModelError> {
    const ALLOWED: &str = "expected degrees, \"unknown\", {\"unknown\": guess_deg}, \"driven\" or {\"tie\": vector, \"plus_deg\": offset}";
    match v {
        Value::Number(_) => Ok(ThetaSpec::Fixed(number(id, "theta_deg", v)?.to_radians())),
        Value::String(s) if s == "unknown" => Ok(ThetaSpec::Unknown(0.0)),
        Value::String(s) if s == "driven" => Ok(ThetaSpec::Driven),
        Value::Object(m) if m.len() == 1 && m.contains_key("unknown") => Ok(ThetaSpec::Unknown(
            number(id, "theta_deg", &m["unknown"])?.to_radians(),
        )),
        Value::Object(m) if m.contains_key("tie") && m.keys().all(|k| k == "tie" || k == "plus_deg") => {
            let Some(target) = m["tie"].as_str() else {
                return Err(bad(id, "theta_deg", "`tie` must name a vector"));
            };
            let plus = match m.get("plus_deg") {
                Some(p) => number(id, "theta_deg", p)?.to_radians(),
                None => 0.0,
            };
            Ok(ThetaSpec::Tie(target.into(), plus))
        }
        _ => Err(bad(id, "theta_deg", &format!("{ALLOWED}, got {v}"))),
    }
}

/// Splits `"+r2"`, `"-r2"`, `"r2"` into sign and id. The id is what follows the sign exactly (ids may
/// hold spaces), so a written file reads back; a hand-written `"+ r2"` falls back to the trimmed id.
pub(super) fn parse_term(t: &str) -> (f64, &str, &str) {
    let (sign, rest) = if let Some(rest) = t.strip_prefix('-') {
        (-1.0, rest)
    } else if let Some(rest) = t.strip_prefix('+') {
        (1.0, rest)
    } else {
        (1.0, t)
    };
    (sign, rest, rest.trim())
}

/// When every vector of a loop names its joints, the loop must walk them head to tail back to its
/// start (Σ sᵢ rᵢ e^{iθᵢ} = 0 is then the closure of a real chain of links); otherwise the joints
/// contradict the loop, and a sketch made from them would not be the same mechanism.
pub(super) fn check_closed_walk(
    system: &LoopSystem,
    loop_id: &str,
    terms: &[Term],
) -> Result<(), ModelError> {
    let ends: Option<Vec<(JointId, JointId)>> = terms
        .iter()
        .map(|t| {
            let v = &system.vectors[t.vector];
            let (a, b) = (v.from?, v.to?);
            Some(if t.sign > 0.0 { (a, b) } else { (b, a) })
        })
        .collect();
    let Some(ends) = ends else { return Ok(()) };
    let name = |j: JointId| system.joints[j].name.as_str();
    for (k, pair) in ends.iter().enumerate() {
        let next = ends[(k + 1) % ends.len()];
        if pair.1 != next.0 {
            let next_vector = &system.vectors[terms[(k + 1) % terms.len()].vector].name;
            return Err(ModelError::BadValue {
                item: format!("loop `{loop_id}`"),
                field: "terms",
                message: format!(
                    "the vectors do not run head to tail: `{}` ends at joint `{}` but the next one, `{next_vector}`, starts at `{}`",
                    system.vectors[terms[k].vector].name,
                    name(pair.1),
                    name(next.0)
                ),
            });
        }
    }
    Ok(())
}

/// A loop-form path driver's vector at its initial value: its polar form (see
/// [`crate::system::EndPath::polar`]), or an error naming the driver when the path starts at the vector's tail.
pub(super) fn path_start(
    path: &crate::system::EndPath,
    spec: &DriverSpec,
    d: usize,
    v0: f64,
    rate: f64,
    accel: f64,
) -> Result<([f64; 3], [f64; 3]), ModelError> {
    path.polar(v0, rate, accel, 0.0)
        .map_err(|stop| ModelError::BadDriver {
            driver: spec.label(d),
            message: match stop {
                crate::system::PathStop::AtBase => {
                    "the path starts at the virtual vector's tail, where its angle is undefined".into()
                }
                crate::system::PathStop::PastEnd => "its `s0` is past the ends of its points".into(),
            },
        })
}
