//! A driver as a file gives it, in either form: what it drives (a link's angle, a slider's or
//! extensible link's length, a free end along a line, a circle or a table of points) and its law,
//! θ(t) = θ₀ + ωt + ½αt² or s(t) = s₀ + vt + ½at².
//!
//! [`DriverSpec`] is a tagged enum, one variant per `kind`, each holding only what that kind can
//! name, so that a driver which names both a slider and an end, or an angle driver with a length
//! law, cannot be built. The file keeps its flat JSON object: `driver_fields` reads it and turns
//! it into the enum, and writes it back.

use serde::{Deserialize, Serialize};

use super::check::check_number;
use crate::error::ModelError;

/// What a driver acts on: the file's `kind`.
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

impl DriverKind {
    /// The kind as the file writes it.
    pub fn word(self) -> &'static str {
        match self {
            DriverKind::Angle => "angle",
            DriverKind::Length => "length",
            DriverKind::Line => "line",
            DriverKind::Circle => "circle",
            DriverKind::Points => "points",
        }
    }

    /// Whether its law is an angle's (θ₀ in degrees, ω, α): an angle or a circle driver.
    pub fn is_angular(self) -> bool {
        matches!(self, DriverKind::Angle | DriverKind::Circle)
    }
}

/// A driver's law, x(t) = x₀ + ẋ₀t + ½ẍt²: for an angle or circle driver the file's `theta0_deg`
/// (degrees), `omega` (rad/s), `alpha` (rad/s²); for the others `s0`, `v`, `a` (length, length/s,
/// length/s²). Each is optional: the initial value defaults to the sketched pose (a loop-form file
/// must give it), the rate and acceleration to 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Law {
    /// The initial value (degrees for an angular law).
    pub initial: Option<f64>,
    /// The rate.
    pub rate: Option<f64>,
    /// The acceleration.
    pub accel: Option<f64>,
}

/// What an angle driver turns.
#[derive(Debug, Clone, PartialEq)]
pub enum AngleOf {
    /// Sketch: a link, its angle measured about one of its joints toward another (by default its
    /// first joint and the next).
    Link {
        /// The link's id.
        link: String,
        /// The joint the angle is measured about.
        about: Option<String>,
        /// The joint the angle points to.
        toward: Option<String>,
    },
    /// Loops: a vector.
    Vector(String),
    /// Sketch: the virtual vector of a free end (the joint's id).
    End(String),
}

/// What a length driver stretches.
#[derive(Debug, Clone, PartialEq)]
pub enum LengthOf {
    /// Sketch: a slider's travel.
    Slider(String),
    /// Sketch: an extensible link.
    Link(String),
    /// Loops: a vector.
    Vector(String),
    /// Sketch: the virtual vector of a free end (the joint's id).
    End(String),
}

/// What a line, circle or points driver moves along its path: a free end.
#[derive(Debug, Clone, PartialEq)]
pub enum PathOf {
    /// Sketch: the free end's joint id.
    End(String),
    /// Loops: the end's virtual vector.
    Vector(String),
}

/// A driver, in either file form: θ(t) = θ₀ + ωt + ½αt², or s(t) = s₀ + vt + ½at², one variant per
/// kind with the fields that kind uses.
///
/// It reads and writes as the file's flat object (see `DriverFields`).
#[derive(Debug, Clone, PartialEq)]
pub enum DriverSpec {
    /// A link's (or vector's, or free end's) angle.
    Angle {
        /// Optional id, for messages.
        id: Option<String>,
        /// What it turns.
        of: AngleOf,
        /// θ₀ (degrees), ω, α.
        law: Law,
    },
    /// A slider's, extensible link's, vector's or free end's length.
    Length {
        /// Optional id, for messages.
        id: Option<String>,
        /// What it stretches.
        of: LengthOf,
        /// s₀, v, a.
        law: Law,
    },
    /// A free end along a straight line.
    Line {
        /// Optional id, for messages.
        id: Option<String>,
        /// The end.
        of: PathOf,
        /// Where s = 0 (default in a sketch: the end's sketched place; in the loop form, from the
        /// virtual vector's tail and required).
        start: Option<[f64; 2]>,
        /// The line's direction, degrees from +x.
        angle_deg: f64,
        /// s₀, v, a.
        law: Law,
    },
    /// A free end around a circle.
    Circle {
        /// Optional id, for messages.
        id: Option<String>,
        /// The end.
        of: PathOf,
        /// The centre (sketch coordinates; in the loop form, from the virtual vector's tail).
        centre: [f64; 2],
        /// Loop form: the radius (a sketch's circle passes through the end's sketched place).
        radius: Option<f64>,
        /// ψ₀ (degrees), ω, α.
        law: Law,
    },
    /// A free end along the smooth curve through a table of points.
    Points {
        /// Optional id, for messages.
        id: Option<String>,
        /// The end.
        of: PathOf,
        /// The table (sketch coordinates; in the loop form, from the virtual vector's tail).
        points: Vec<[f64; 2]>,
        /// The path closes back to the first point (and the end goes round it for good).
        closed: bool,
        /// s₀, v, a.
        law: Law,
    },
}

impl Default for DriverSpec {
    /// An angle driver of nothing yet named, every number at its default.
    fn default() -> Self {
        DriverSpec::Angle {
            id: None,
            of: AngleOf::Link {
                link: String::new(),
                about: None,
                toward: None,
            },
            law: Law::default(),
        }
    }
}

impl DriverSpec {
    /// An angle driver of a link about a joint, turning at ω with no acceleration.
    pub fn angle(link: &str, about: &str, omega: f64) -> Self {
        DriverSpec::Angle {
            id: None,
            of: AngleOf::Link {
                link: link.into(),
                about: Some(about.into()),
                toward: None,
            },
            law: Law {
                initial: None,
                rate: Some(omega),
                accel: Some(0.0),
            },
        }
    }

    /// A length driver of a slider at rate v with no acceleration.
    pub fn slider_travel(slider: &str, v: f64) -> Self {
        DriverSpec::Length {
            id: None,
            of: LengthOf::Slider(slider.into()),
            law: Law {
                initial: None,
                rate: Some(v),
                accel: Some(0.0),
            },
        }
    }

    /// Its kind.
    pub fn kind(&self) -> DriverKind {
        match self {
            DriverSpec::Angle { .. } => DriverKind::Angle,
            DriverSpec::Length { .. } => DriverKind::Length,
            DriverSpec::Line { .. } => DriverKind::Line,
            DriverSpec::Circle { .. } => DriverKind::Circle,
            DriverSpec::Points { .. } => DriverKind::Points,
        }
    }

    /// Its id, if it has one.
    pub fn id(&self) -> Option<&str> {
        match self {
            DriverSpec::Angle { id, .. }
            | DriverSpec::Length { id, .. }
            | DriverSpec::Line { id, .. }
            | DriverSpec::Circle { id, .. }
            | DriverSpec::Points { id, .. } => id.as_deref(),
        }
    }

    /// Sets its id.
    pub fn set_id(&mut self, new: Option<String>) {
        match self {
            DriverSpec::Angle { id, .. }
            | DriverSpec::Length { id, .. }
            | DriverSpec::Line { id, .. }
            | DriverSpec::Circle { id, .. }
            | DriverSpec::Points { id, .. } => *id = new,
        }
    }

    /// Its law.
    pub fn law(&self) -> &Law {
        match self {
            DriverSpec::Angle { law, .. }
            | DriverSpec::Length { law, .. }
            | DriverSpec::Line { law, .. }
            | DriverSpec::Circle { law, .. }
            | DriverSpec::Points { law, .. } => law,
        }
    }

    /// Its law, to change.
    pub fn law_mut(&mut self) -> &mut Law {
        match self {
            DriverSpec::Angle { law, .. }
            | DriverSpec::Length { law, .. }
            | DriverSpec::Line { law, .. }
            | DriverSpec::Circle { law, .. }
            | DriverSpec::Points { law, .. } => law,
        }
    }

    /// The sketch link whose angle or length it drives.
    pub fn link(&self) -> Option<&str> {
        match self {
            DriverSpec::Angle {
                of: AngleOf::Link { link, .. },
                ..
            }
            | DriverSpec::Length {
                of: LengthOf::Link(link),
                ..
            } => Some(link),
            _ => None,
        }
    }

    /// A link's angle driver: the joints its angle is measured about and toward, where the file
    /// names them.
    pub fn about_toward(&self) -> (Option<&str>, Option<&str>) {
        match self {
            DriverSpec::Angle {
                of: AngleOf::Link { about, toward, .. },
                ..
            } => (about.as_deref(), toward.as_deref()),
            _ => (None, None),
        }
    }

    /// The sketch slider whose travel it drives.
    pub fn slider(&self) -> Option<&str> {
        match self {
            DriverSpec::Length {
                of: LengthOf::Slider(s),
                ..
            } => Some(s),
            _ => None,
        }
    }

    /// The sketch free end it moves (its joint id).
    pub fn end(&self) -> Option<&str> {
        match self {
            DriverSpec::Angle {
                of: AngleOf::End(e), ..
            }
            | DriverSpec::Length {
                of: LengthOf::End(e), ..
            } => Some(e),
            DriverSpec::Line { of, .. } | DriverSpec::Circle { of, .. } | DriverSpec::Points { of, .. } => {
                match of {
                    PathOf::End(e) => Some(e),
                    PathOf::Vector(_) => None,
                }
            }
            _ => None,
        }
    }

    /// The loop-form vector it drives.
    pub fn vector(&self) -> Option<&str> {
        match self {
            DriverSpec::Angle {
                of: AngleOf::Vector(v),
                ..
            }
            | DriverSpec::Length {
                of: LengthOf::Vector(v),
                ..
            } => Some(v),
            DriverSpec::Line { of, .. } | DriverSpec::Circle { of, .. } | DriverSpec::Points { of, .. } => {
                match of {
                    PathOf::Vector(v) => Some(v),
                    PathOf::End(_) => None,
                }
            }
            _ => None,
        }
    }

    /// The name of what it drives: a link, slider, vector or end.
    pub fn target(&self) -> &str {
        match self {
            DriverSpec::Angle { of, .. } => match of {
                AngleOf::Link { link, .. } => link,
                AngleOf::Vector(x) | AngleOf::End(x) => x,
            },
            DriverSpec::Length { of, .. } => match of {
                LengthOf::Slider(x) | LengthOf::Link(x) | LengthOf::Vector(x) | LengthOf::End(x) => x,
            },
            DriverSpec::Line { of, .. } | DriverSpec::Circle { of, .. } | DriverSpec::Points { of, .. } => {
                match of {
                    PathOf::End(x) | PathOf::Vector(x) => x,
                }
            }
        }
    }

    /// A name for messages: its id, else what it drives (else its place in the list).
    pub fn label(&self, index: usize) -> String {
        match self.id() {
            Some(id) => id.into(),
            None if !self.target().is_empty() => self.target().into(),
            None => format!("#{}", index + 1),
        }
    }

    /// Whether it names only sketch items (a link, a slider, an end), not a loop-form vector.
    pub fn is_sketch(&self) -> bool {
        self.vector().is_none()
    }
}

/// The driver's numbers (initial value, rate, acceleration), checked; the initial value is `seed`
/// when the file leaves it to the sketch, an angle's in radians.
pub(crate) fn driver_numbers(
    spec: &DriverSpec,
    label: &str,
    seed: f64,
) -> Result<(f64, f64, f64), ModelError> {
    let item = format!("driver `{label}`");
    let law = spec.law();
    let angular = spec.kind().is_angular();
    let v0 = match law.initial {
        Some(x) if angular => check_number(&item, "theta0_deg", x)?.to_radians(),
        Some(x) => check_number(&item, "s0", x)?,
        None => seed,
    };
    Ok((
        v0,
        check_number(&item, "rate", law.rate.unwrap_or(0.0))?,
        check_number(&item, "acceleration", law.accel.unwrap_or(0.0))?,
    ))
}
