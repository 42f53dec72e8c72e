//! The loop form of a mechanism, the paper's own input: link vectors with r and θ each a number,
//! unknown, driven, or (θ) tied to another vector's angle plus a constant; loops as signed lists of
//! vectors (serde types only; `compile` turns them into the same loop system as a sketch).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::driver::DriverSpec;

/// A mechanism in loop form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopFile {
    /// `"loops"`; optional when reading (a file with `loops` is in loop form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub form: Option<String>,
    /// A short name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A longer description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Where the first joint sits (default: the first vector's `from` at (0, 0)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<Origin>,
    /// The vectors.
    pub vectors: Vec<LoopVector>,
    /// The loops.
    pub loops: Vec<LoopSpec>,
    /// The drivers (each names a vector whose `theta_deg` or `r` is `"driven"`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub drivers: Vec<DriverSpec>,
    /// Masses (by body name), gravity, loads and springs, for the forces (see [`crate::forces`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<super::dynamics::Dynamics>,
}

/// The placed joint of a loop-form file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// A joint named by some vector.
    pub joint: String,
    /// Its x.
    pub x: f64,
    /// Its y.
    pub y: f64,
}

/// One vector of a loop-form file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopVector {
    /// Unique id.
    pub id: String,
    /// The joint at its tail (optional; needed for joint output and conversion to a sketch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// The joint at its head.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// The rigid body it belongs to (a link id or `"ground"`), for conversion to a sketch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
    /// The slider whose travel it is, for conversion to a sketch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slider: Option<String>,
    /// A positive number, `"unknown"`, `{"unknown": guess}` or `"driven"`.
    pub r: Value,
    /// Degrees: a number, `"unknown"`, `{"unknown": guess}`, `"driven"` or `{"tie": vector, "plus_deg": c}`.
    pub theta_deg: Value,
    /// The paper's virtual ground vector closing an open chain (from a ground point to the chain's
    /// free end `to`): its r and θ unknown or driven, no body's.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub r#virtual: bool,
}

/// One loop: its id and its terms, each a vector id with an optional sign (`"+r2"`, `"-r4"`, `"r3"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopSpec {
    /// Unique id.
    pub id: String,
    /// Signed vector ids.
    pub terms: Vec<String>,
}
