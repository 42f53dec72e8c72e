//! A driver as the file writes it, one flat JSON object whose fields depend on `kind`: read into
//! [`DriverFields`] (every field optional), checked, and turned into the typed [`DriverSpec`],
//! with an error naming the driver and the field when the fields do not fit together; a
//! [`DriverSpec`] is written back through the same fields, so a file reads and writes as before.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::check::is_false;
use super::driver::{AngleOf, DriverKind, DriverSpec, Law, LengthOf, PathOf};

impl Serialize for DriverSpec {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        DriverFields::from(self.clone()).serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for DriverSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let fields = DriverFields::deserialize(deserializer)?;
        DriverSpec::try_from(fields).map_err(serde::de::Error::custom)
    }
}

/// A driver as the file writes it: one flat object whose fields depend on `kind`. Read, it is
/// checked and turned into a [`DriverSpec`]; a [`DriverSpec`] is written through it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverFields {
    /// Optional id, for messages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Angle, length, line, circle or points.
    pub kind: DriverKind,
    /// Sketch: the driven link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
    /// Sketch, angle: the joint the angle is measured about.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub about: Option<String>,
    /// Sketch, angle: the joint the angle points to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toward: Option<String>,
    /// Sketch, length: the driven slider.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slider: Option<String>,
    /// Loops: the driven vector.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vector: Option<String>,
    /// Sketch: the free end whose virtual vector is driven.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<String>,
    /// Line: where s = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 2]>,
    /// Line: its direction, degrees from +x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// Circle: its centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre: Option<[f64; 2]>,
    /// Circle, loop form: its radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Points: the table the end's path passes through.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 2]>>,
    /// Points: the path closes back to the first point.
    #[serde(default, skip_serializing_if = "is_false")]
    pub closed: bool,
    /// Initial angle, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta0_deg: Option<f64>,
    /// Angular velocity, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// Angular acceleration, rad/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Initial length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s0: Option<f64>,
    /// Rate of the length, length/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<f64>,
    /// Acceleration of the length, length/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
}

/// Why a driver's fields do not make a driver: the driver (its id or what it names, when it names
/// anything), its kind and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverFieldsError {
    /// The driver's id, else what it names.
    pub driver: Option<String>,
    /// Its kind.
    pub kind: DriverKind,
    /// What does not fit.
    pub message: String,
}

impl std::fmt::Display for DriverFieldsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.driver {
            Some(d) => write!(f, "driver `{d}`: {}", self.message),
            None => write!(
                f,
                "a driver of kind {} that names nothing: {}",
                self.kind.word(),
                self.message
            ),
        }
    }
}

impl std::error::Error for DriverFieldsError {}

impl DriverFields {
    /// The law, from the fields of the kind's law; the other law's fields are refused.
    fn law(&self) -> Result<Law, String> {
        let angle = [
            ("theta0_deg", self.theta0_deg),
            ("omega", self.omega),
            ("alpha", self.alpha),
        ];
        let length = [("s0", self.s0), ("v", self.v), ("a", self.a)];
        let (own, other, hint) = if self.kind.is_angular() {
            (
                angle,
                length,
                "belongs to a length driver; use theta0_deg, omega, alpha",
            )
        } else {
            (length, angle, "belongs to an angle driver; use s0, v, a")
        };
        if let Some((f, _)) = other.iter().find(|(_, v)| v.is_some()) {
            return Err(format!("`{f}` {hint}"));
        }
        Ok(Law {
            initial: own[0].1,
            rate: own[1].1,
            accel: own[2].1,
        })
    }

    /// Refuses a path field of another kind: `start` and `angle_deg` belong to a line, `centre` and
    /// `radius` to a circle, `points` and `closed` to a table of points.
    fn check_path_fields(&self) -> Result<(), String> {
        let fields = [
            ("start", self.start.is_some(), DriverKind::Line),
            ("angle_deg", self.angle_deg.is_some(), DriverKind::Line),
            ("centre", self.centre.is_some(), DriverKind::Circle),
            ("radius", self.radius.is_some(), DriverKind::Circle),
            ("points", self.points.is_some(), DriverKind::Points),
            ("closed", self.closed, DriverKind::Points),
        ];
        match fields
            .iter()
            .find(|(_, given, owner)| *given && *owner != self.kind)
        {
            Some((f, _, owner)) => Err(format!("`{f}` belongs to a {} driver", owner.word())),
            None => Ok(()),
        }
    }

    /// What a line, circle or points driver moves: an end (sketch) or a vector (loops).
    fn path_of(&self) -> Result<PathOf, String> {
        match (&self.end, &self.vector) {
            _ if self.link.is_some() || self.slider.is_some() => Err(
                "a line or circle driver moves a free end: name its `end`, not a `link` or `slider`".into(),
            ),
            (Some(e), None) => Ok(PathOf::End(e.clone())),
            (None, Some(v)) => Ok(PathOf::Vector(v.clone())),
            _ => Err(
                "a line or circle driver moves a free end: name its `end` (in the loop form, its `vector`)"
                    .into(),
            ),
        }
    }

    /// What an angle driver turns.
    fn angle_of(&self) -> Result<AngleOf, String> {
        if self.slider.is_some() {
            return Err("an angle driver drives a `link`, not a `slider`".into());
        }
        match (&self.link, &self.vector, &self.end) {
            (Some(link), None, None) => Ok(AngleOf::Link {
                link: link.clone(),
                about: self.about.clone(),
                toward: self.toward.clone(),
            }),
            (None, Some(v), None) => Ok(AngleOf::Vector(v.clone())),
            (None, None, Some(e)) => Ok(AngleOf::End(e.clone())),
            (None, None, None) => Err("an angle driver needs a `link` (in the loop form, a `vector`)".into()),
            _ => Err("an angle driver names one of a `link`, a `vector` or an `end`".into()),
        }
    }

    /// What a length driver stretches.
    fn length_of(&self) -> Result<LengthOf, String> {
        match (&self.slider, &self.link, &self.vector, &self.end) {
            (Some(s), None, None, None) => Ok(LengthOf::Slider(s.clone())),
            (None, Some(l), None, None) => Ok(LengthOf::Link(l.clone())),
            (None, None, Some(v), None) => Ok(LengthOf::Vector(v.clone())),
            (None, None, None, Some(e)) => Ok(LengthOf::End(e.clone())),
            (None, None, None, None) => Err(
                "a length driver needs a `slider` or an extensible `link` (in the loop form, a `vector`)"
                    .into(),
            ),
            _ => Err("a length driver names one of a `slider`, a `link`, a `vector` or an `end`".into()),
        }
    }

    /// The first mix of targets that no kind accepts.
    fn check_targets(&self) -> Result<(), String> {
        let sketch =
            self.link.is_some() || self.slider.is_some() || self.about.is_some() || self.toward.is_some();
        if self.vector.is_some() && sketch {
            return Err("a loop-form driver names a `vector`; `link`, `slider`, `about` and `toward` belong to a sketch".into());
        }
        if self.end.is_some() && (self.link.is_some() || self.slider.is_some()) {
            return Err("a driver of an end names only the `end`, not a `link` or `slider`".into());
        }
        let angle_of_link = self.kind == DriverKind::Angle && self.link.is_some();
        if (self.about.is_some() || self.toward.is_some()) && !angle_of_link {
            return Err("`about` and `toward` belong to a link's angle driver".into());
        }
        Ok(())
    }

    /// The driver these fields describe.
    fn to_spec(&self) -> Result<DriverSpec, String> {
        let law = self.law()?;
        self.check_path_fields()?;
        self.check_targets()?;
        let id = self.id.clone();
        Ok(match self.kind {
            DriverKind::Angle => DriverSpec::Angle {
                id,
                of: self.angle_of()?,
                law,
            },
            DriverKind::Length => DriverSpec::Length {
                id,
                of: self.length_of()?,
                law,
            },
            DriverKind::Line => DriverSpec::Line {
                of: self.path_of()?,
                start: self.start,
                angle_deg: self
                    .angle_deg
                    .ok_or("a line driver needs `angle_deg`, the line's direction")?,
                id,
                law,
            },
            DriverKind::Circle => DriverSpec::Circle {
                of: self.path_of()?,
                centre: self.centre.ok_or("a circle driver needs `centre`")?,
                radius: self.radius,
                id,
                law,
            },
            DriverKind::Points => DriverSpec::Points {
                of: self.path_of()?,
                points: self.points.clone().ok_or("a points driver needs its `points`")?,
                closed: self.closed,
                id,
                law,
            },
        })
    }
}

impl TryFrom<DriverFields> for DriverSpec {
    type Error = DriverFieldsError;

    fn try_from(f: DriverFields) -> Result<Self, Self::Error> {
        f.to_spec().map_err(|message| DriverFieldsError {
            driver: [&f.id, &f.link, &f.slider, &f.vector, &f.end]
                .into_iter()
                .find_map(|x| x.clone()),
            kind: f.kind,
            message,
        })
    }
}

impl From<DriverSpec> for DriverFields {
    fn from(d: DriverSpec) -> Self {
        let kind = d.kind();
        let law = *d.law();
        let mut f = DriverFields {
            id: d.id().map(String::from),
            kind,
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
        };
        if kind.is_angular() {
            (f.theta0_deg, f.omega, f.alpha) = (law.initial, law.rate, law.accel);
        } else {
            (f.s0, f.v, f.a) = (law.initial, law.rate, law.accel);
        }
        let path_of = |f: &mut DriverFields, of: PathOf| match of {
            PathOf::End(e) => f.end = Some(e),
            PathOf::Vector(v) => f.vector = Some(v),
        };
        match d {
            DriverSpec::Angle { of, .. } => match of {
                AngleOf::Link { link, about, toward } => {
                    (f.link, f.about, f.toward) = (Some(link), about, toward)
                }
                AngleOf::Vector(v) => f.vector = Some(v),
                AngleOf::End(e) => f.end = Some(e),
            },
            DriverSpec::Length { of, .. } => match of {
                LengthOf::Slider(s) => f.slider = Some(s),
                LengthOf::Link(l) => f.link = Some(l),
                LengthOf::Vector(v) => f.vector = Some(v),
                LengthOf::End(e) => f.end = Some(e),
            },
            DriverSpec::Line {
                of, start, angle_deg, ..
            } => {
                path_of(&mut f, of);
                (f.start, f.angle_deg) = (start, Some(angle_deg));
            }
            DriverSpec::Circle {
                of, centre, radius, ..
            } => {
                path_of(&mut f, of);
                (f.centre, f.radius) = (Some(centre), radius);
            }
            DriverSpec::Points {
                of, points, closed, ..
            } => {
                path_of(&mut f, of);
                (f.points, f.closed) = (Some(points), closed);
            }
        }
        f
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<DriverSpec, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }

    /// Every kind's fields read into their variant and write back to the same JSON.
    #[test]
    fn each_kind_reads_and_writes_the_same_object() {
        for text in [
            r#"{"kind":"angle","link":"L1","about":"A","toward":"B","theta0_deg":30.0,"omega":2.0,"alpha":0.5}"#,
            r#"{"id":"d","kind":"angle","vector":"r2","theta0_deg":0.0,"omega":1.0}"#,
            r#"{"kind":"angle","end":"E","omega":1.0}"#,
            r#"{"kind":"length","slider":"S","s0":1.0,"v":0.5,"a":0.0}"#,
            r#"{"kind":"length","link":"X","v":0.5}"#,
            r#"{"kind":"length","vector":"r","s0":2.0}"#,
            r#"{"kind":"length","end":"E","v":1.0}"#,
            r#"{"kind":"line","end":"E","start":[1.0,2.0],"angle_deg":45.0,"v":1.0}"#,
            r#"{"kind":"line","vector":"rv","start":[0.0,0.0],"angle_deg":0.0,"s0":0.0}"#,
            r#"{"kind":"circle","end":"E","centre":[1.0,1.0],"omega":1.0}"#,
            r#"{"kind":"circle","vector":"rv","centre":[1.0,1.0],"radius":0.5,"theta0_deg":0.0}"#,
            r#"{"kind":"points","end":"E","points":[[0.0,0.0],[1.0,0.0],[1.0,1.0]],"closed":true,"v":1.0}"#,
        ] {
            let spec = read(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(serde_json::to_string(&spec).unwrap(), text);
        }
    }

    /// Fields that do not fit together are refused at reading, naming the driver and the field.
    #[test]
    fn mixed_fields_are_refused_by_name() {
        for (text, says) in [
            (
                r#"{"kind":"angle","link":"L","s0":1}"#,
                "driver `L`: `s0` belongs to a length driver",
            ),
            (
                r#"{"kind":"length","slider":"S","omega":1}"#,
                "`omega` belongs to an angle driver",
            ),
            (
                r#"{"kind":"angle","link":"L","points":[]}"#,
                "`points` belongs to a points driver",
            ),
            (
                r#"{"kind":"angle","link":"L","slider":"S"}"#,
                "drives a `link`, not a `slider`",
            ),
            (r#"{"kind":"angle","end":"E","link":"L"}"#, "names only the `end`"),
            (
                r#"{"kind":"length","end":"E","about":"A"}"#,
                "`about` and `toward` belong",
            ),
            (
                r#"{"kind":"angle","vector":"v","link":"L"}"#,
                "belong to a sketch",
            ),
            (
                r#"{"kind":"angle"}"#,
                "a driver of kind angle that names nothing: an angle driver needs a `link`",
            ),
            (
                r#"{"kind":"length","slider":"S","link":"L"}"#,
                "names one of a `slider`",
            ),
            (r#"{"kind":"line","end":"E"}"#, "needs `angle_deg`"),
            (r#"{"kind":"circle","end":"E"}"#, "needs `centre`"),
            (r#"{"kind":"points","end":"E"}"#, "needs its `points`"),
            (r#"{"kind":"line","link":"L","angle_deg":0}"#, "name its `end`"),
            (r#"{"kind":"circle","centre":[0,0]}"#, "name its `end`"),
        ] {
            let e = read(text).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
    }
}
