//! A driver as a file gives it, in either form: what it drives (a link's angle, a slider's or
//! extensible link's length, a free end along a line, a circle or a table of points) and its law,
//! θ(t) = θ₀ + ωt + ½αt² or s(t) = s₀ + vt + ½at².

use serde::{Deserialize, Serialize};

use super::check::{check_number, is_false};
use crate::error::ModelError;

/// What a driver acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DriverKind {
    /// The angle of a link (sketch) or vector (loops).
    Angle,
    /// The length of a slider or extensible link (sketch) or vector (loops).
    Length,
    /// A free end moving along a straight line (its virtual vector's length and angle together):
    /// s(t) = s₀ + vt + ½at² is the travel along the line from `start`, in direction `angle_deg`.
    Line,
    /// A free end moving around a circle about `centre` through its sketched place: ψ(t) = ψ₀ + ωt +
    /// ½αt² is its angle about the centre.
    Circle,
    /// A free end moving along the smooth curve through a table of `points` (closed back to the
    /// first when `closed`): s(t) = s₀ + vt + ½at² is the chord-length parameter from the first point.
    Points,
}

/// A driver, in either file form: θ(t) = θ₀ + ωt + ½αt², or s(t) = s₀ + vt + ½at².
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverSpec {
    /// Optional id, for messages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Angle or length.
    pub kind: DriverKind,
    /// Sketch: the driven link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
    /// Sketch, angle: the joint the angle is measured about (default: the link's first joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub about: Option<String>,
    /// Sketch, angle: the joint the angle points to (default: the link's next joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toward: Option<String>,
    /// Sketch, length: the driven slider.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slider: Option<String>,
    /// Loops: the driven vector.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vector: Option<String>,
    /// Sketch: the free end whose virtual vector is driven (angle, length, line, circle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<String>,
    /// Line: the point where s = 0 (default: the end's sketched place); in the loop form, from the
    /// virtual vector's tail.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 2]>,
    /// Line: its direction, degrees from +x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// Circle: its centre (sketch coordinates; in the loop form, from the virtual vector's tail).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre: Option<[f64; 2]>,
    /// Circle, loop form: its radius (a sketch's circle passes through the end's sketched place).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Points: the table the end's path passes through (sketch coordinates; in the loop form, from
    /// the virtual vector's tail).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 2]>>,
    /// Points: the path closes back to the first point (and the end goes round it for good).
    #[serde(default, skip_serializing_if = "is_false")]
    pub closed: bool,
    /// Initial angle, degrees (default: as sketched).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta0_deg: Option<f64>,
    /// Angular velocity, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// Angular acceleration, rad/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Initial length (default: as sketched).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s0: Option<f64>,
    /// Rate of the length, length/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<f64>,
    /// Acceleration of the length, length/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
}

impl Default for DriverSpec {
    /// An angle driver with nothing named and every number at its default.
    fn default() -> Self {
        DriverSpec {
            id: None,
            kind: DriverKind::Angle,
            link: None,
            about: None,
            toward: None,
            slider: None,
            vector: None,
            end: None,
            start: None,
            angle_deg: None,
            centre: None,
            radius: None,
            points: None,
            closed: false,
            theta0_deg: None,
            omega: None,
            alpha: None,
            s0: None,
            v: None,
            a: None,
        }
    }
}

impl DriverSpec {
    /// An angle driver of a link about a joint.
    pub fn angle(link: &str, about: &str, omega: f64) -> Self {
        DriverSpec {
            link: Some(link.into()),
            about: Some(about.into()),
            omega: Some(omega),
            alpha: Some(0.0),
            ..DriverSpec::default()
        }
    }

    /// A name for messages: its id, else what it drives.
    pub fn label(&self, index: usize) -> String {
        self.id
            .clone()
            .or_else(|| self.link.clone())
            .or_else(|| self.slider.clone())
            .or_else(|| self.vector.clone())
            .or_else(|| self.end.clone())
            .unwrap_or_else(|| format!("#{}", index + 1))
    }
}

/// The driver's numbers (initial value, rate, acceleration), checked.
pub(crate) fn driver_numbers(
    spec: &DriverSpec,
    label: &str,
    seed: f64,
) -> Result<(f64, f64, f64), ModelError> {
    let item = format!("driver `{label}`");
    let (v0, rate, accel) = match spec.kind {
        DriverKind::Angle | DriverKind::Circle => {
            for (f, v) in [("s0", spec.s0), ("v", spec.v), ("a", spec.a)] {
                if v.is_some() {
                    return Err(ModelError::BadDriver {
                        driver: label.into(),
                        message: format!("`{f}` belongs to a length driver; use theta0_deg, omega, alpha"),
                    });
                }
            }
            let v0 = match spec.theta0_deg {
                Some(d) => check_number(&item, "theta0_deg", d)?.to_radians(),
                None => seed,
            };
            (v0, spec.omega.unwrap_or(0.0), spec.alpha.unwrap_or(0.0))
        }
        DriverKind::Length | DriverKind::Line | DriverKind::Points => {
            for (f, v) in [
                ("theta0_deg", spec.theta0_deg),
                ("omega", spec.omega),
                ("alpha", spec.alpha),
            ] {
                if v.is_some() {
                    return Err(ModelError::BadDriver {
                        driver: label.into(),
                        message: format!("`{f}` belongs to an angle driver; use s0, v, a"),
                    });
                }
            }
            let v0 = match spec.s0 {
                Some(s) => check_number(&item, "s0", s)?,
                None => seed,
            };
            (v0, spec.v.unwrap_or(0.0), spec.a.unwrap_or(0.0))
        }
    };
    Ok((
        v0,
        check_number(&item, "rate", rate)?,
        check_number(&item, "acceleration", accel)?,
    ))
}
