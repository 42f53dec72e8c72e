//! The sketch form of a mechanism — joints, rigid links over two or more joints, sliders and drivers —
//! as the sketcher writes it, and its compilation to the loop system (the loops are found from the
//! joint graph).
//!
//! Each rigid link becomes a star of vectors from one of its joints (its centre) to the others; all share
//! the link's angle variable φ, the first with offset 0 and the k-th with the constant angle it makes with
//! the first in the sketch, so a plate keeps its shape. The ground becomes a star of fixed vectors. A
//! slider becomes a vector of variable length from a point of its carrier to the sliding joint, along the
//! carrier's line. An extensible link is one vector whose length and angle are both variables.

use std::collections::{BTreeMap, BTreeSet};

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::graph::cycle_basis;
use crate::system::{
    Angle, Driver, DriverTarget, Joint, Length, Loop, LoopSystem, Role, Term, Var, VarKind, Vector,
};

/// Coordinates and lengths must stay below this magnitude, so that squares and sums stay finite.
pub const MAX_MAGNITUDE: f64 = 1e100;
/// A link edge shorter than this fraction of the mechanism's size counts as two coincident joints.
pub const MIN_RELATIVE_LENGTH: f64 = 1e-9;
/// The most joints, links, sliders or vectors a mechanism may have.
pub const MAX_ITEMS: usize = 20_000;

/// A mechanism as sketched.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sketch {
    /// `"sketch"`; optional when reading.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub form: Option<String>,
    /// A short name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A longer description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The joints, at their sketched positions.
    pub joints: Vec<SketchJoint>,
    /// The links.
    pub links: Vec<SketchLink>,
    /// The sliders.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sliders: Vec<SketchSlider>,
    /// Points of links (a coupler point), traced and reported like joints, nothing pinned to them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<SketchPoint>,
    /// Free ends of open chains whose virtual vector's base is chosen, or that are ends though
    /// nothing needs them to be (a coupler point whose polar coordinates are wanted). Every free
    /// end of an open chain is an end without being listed (see [`crate::open`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ends: Vec<SketchEnd>,
    /// The drivers; when empty, the defaults of [`Sketch::with_default_drivers`] apply.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub drivers: Vec<DriverSpec>,
    /// Masses, gravity, loads and springs, for the forces (see [`crate::forces`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<crate::forces::Dynamics>,
}

/// A free end of an open chain (an end effector): the paper's virtual ground vector runs from a
/// ground point, its base, to this joint and closes the chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SketchEnd {
    /// The end's joint.
    pub joint: String,
    /// The base: a ground joint, or a ground point `[x, y]` (made the ground joint `<joint>.base`);
    /// by default the ground joint the chain hangs from (the nearest by links).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<LinePoint>,
}

/// The name of the ground joint made for an end's base given by coordinates.
pub fn end_base_name(end: &str) -> String {
    format!("{end}.base")
}

/// The name of an end's virtual vector.
pub fn virtual_name(end: &str) -> String {
    format!("virtual:{end}")
}

/// A joint of a sketch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SketchJoint {
    /// Unique id.
    pub id: String,
    /// x position.
    pub x: f64,
    /// y position.
    pub y: f64,
    /// Fixed to the frame.
    #[serde(default, skip_serializing_if = "is_false")]
    pub ground: bool,
}

/// A link: a rigid body over two or more joints, or a binary link of variable length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SketchLink {
    /// Unique id.
    pub id: String,
    /// Its joints (two for a binary link, three for a ternary plate, …).
    pub joints: Vec<String>,
    /// Part of the frame: all its joints are ground joints.
    #[serde(default, skip_serializing_if = "is_false")]
    pub ground: bool,
    /// A binary link whose length varies (an actuator or telescoping link).
    #[serde(default, skip_serializing_if = "is_false")]
    pub extensible: bool,
}

/// A slider: a joint that moves along a line fixed to the ground or to a link (a prismatic pair).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SketchSlider {
    /// Unique id (distinct from link ids).
    pub id: String,
    /// The joint that slides.
    pub joint: String,
    /// The carrier of the line: `"ground"` or a link id.
    pub on: String,
    /// The point of the carrier the line passes through, the origin of the slider's travel s: one of
    /// its joints, or a point of it given by its sketch coordinates `[x, y]` (a slot offset from the
    /// carrier's joints; a ground line through a point of the frame).
    pub through: LinePoint,
    /// A second joint of the carrier giving the line's direction…
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toward: Option<String>,
    /// …or the line's direction in the sketch, degrees from +x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// A prismatic pair between two bodies: this link, one of whose joints is the sliding joint,
    /// is the block, and translates along the carrier keeping the carrier's angle (it has no angle
    /// of its own). Without it, the sliding joint is a pin the block turns about freely.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block: Option<String>,
}

/// A point of a link at its sketched place, carried rigidly by the link (a coupler point, whose path
/// is the coupler curve): reported and traceable like a joint, with nothing pinned to it. It becomes
/// a joint of the link (a binary link with a point is drawn as a plate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SketchPoint {
    /// Unique id (among the joints).
    pub id: String,
    /// The link it belongs to, or `"ground"`.
    pub on: String,
    /// x position in the sketch.
    pub x: f64,
    /// y position in the sketch.
    pub y: f64,
}

/// The point a slider's line passes through (see [`SketchSlider::through`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LinePoint {
    /// A joint of the carrier, by id.
    Joint(String),
    /// A point of the carrier at these sketch coordinates: the carrier gets a point there, named
    /// `<slider id>.line`, which moves with it (a ground point for a line on the frame).
    At([f64; 2]),
}

impl LinePoint {
    /// The joint it names, if it is one.
    pub fn joint(&self) -> Option<&str> {
        match self {
            LinePoint::Joint(j) => Some(j),
            LinePoint::At(_) => None,
        }
    }
}

impl From<&str> for LinePoint {
    fn from(joint: &str) -> LinePoint {
        LinePoint::Joint(joint.to_string())
    }
}

impl From<String> for LinePoint {
    fn from(joint: String) -> LinePoint {
        LinePoint::Joint(joint)
    }
}

impl std::fmt::Display for LinePoint {
    /// The joint's id, or `(x, y)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinePoint::Joint(j) => f.write_str(j),
            LinePoint::At([x, y]) => write!(f, "({x}, {y})"),
        }
    }
}

/// The name of the point a slider's line passes through when it is given by coordinates.
pub fn line_point_name(slider: &str) -> String {
    format!("{slider}.line")
}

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

fn is_false(b: &bool) -> bool {
    !*b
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
    /// The driver spec of a driver of a system, in either file form: its kind and numbers, with the
    /// path of a line or circle driver shifted by `offset` (the virtual vector's base in a sketch,
    /// zero in the loop form, whose paths are from the vector's tail); `radius` written for a circle
    /// when asked (the loop form). What it drives is left for the caller to name.
    pub(crate) fn of_driver(d: &Driver, offset: DVec2, radius: bool) -> DriverSpec {
        let angle = d.is_angle();
        let mut spec = DriverSpec {
            id: Some(d.name.clone()),
            kind: if angle {
                DriverKind::Angle
            } else {
                DriverKind::Length
            },
            theta0_deg: angle.then(|| d.value.to_degrees()),
            omega: angle.then_some(d.rate),
            alpha: angle.then_some(d.accel),
            s0: (!angle).then_some(d.value),
            v: (!angle).then_some(d.rate),
            a: (!angle).then_some(d.accel),
            ..DriverSpec::default()
        };
        match &d.path {
            Some(crate::system::EndPath::Line { start, dir }) => {
                spec.kind = DriverKind::Line;
                let p = *start + offset;
                spec.start = Some([p.x, p.y]);
                spec.angle_deg = Some(dir.y.atan2(dir.x).to_degrees());
            }
            Some(crate::system::EndPath::Circle { centre, radius: rho }) => {
                spec.kind = DriverKind::Circle;
                let c = *centre + offset;
                spec.centre = Some([c.x, c.y]);
                spec.radius = radius.then_some(*rho);
            }
            Some(crate::system::EndPath::Points(spline)) => {
                spec.kind = DriverKind::Points;
                spec.points = Some(
                    spline
                        .points
                        .iter()
                        .map(|p| [p.x + offset.x, p.y + offset.y])
                        .collect(),
                );
                spec.closed = spline.closed;
            }
            None => {}
        }
        spec
    }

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

/// Checks that a number from a file is finite and of a safe magnitude.
pub(crate) fn check_number(item: &str, field: &'static str, value: f64) -> Result<f64, ModelError> {
    if !value.is_finite() {
        return Err(ModelError::NonFinite {
            item: item.into(),
            field,
            value,
        });
    }
    if value.abs() >= MAX_MAGNITUDE {
        return Err(ModelError::OutOfRange {
            item: item.into(),
            field,
            value,
            limit: MAX_MAGNITUDE,
        });
    }
    Ok(value)
}

/// Checks ids of one kind: non-empty, unique.
/// `ids` are (list, index, id): an empty one is named by its list and index (`joints[3]`).
pub(crate) fn check_ids<'a>(
    kind: &'static str,
    ids: impl Iterator<Item = (&'static str, usize, &'a str)>,
) -> Result<(), ModelError> {
    let mut seen = BTreeSet::new();
    for (list, index, id) in ids {
        if id.trim().is_empty() {
            return Err(ModelError::EmptyId {
                kind,
                entry: format!("{list}[{index}]"),
            });
        }
        if !seen.insert(id) {
            return Err(ModelError::DuplicateId { kind, id: id.into() });
        }
    }
    Ok(())
}

/// Makes the names nbar gives vectors (`ground:J`, `LINK:J`) unique against every id of the sketch
/// and each other: a vector named after its own link or slider keeps the name; a made-up name that
/// an id of the user's (or an earlier vector) already has gets `~2`, `~3`, … (a link the user named
/// `ground:O4` keeps that name, and the ground's vector to O4 becomes `ground:O4~2`).
fn unique_vector_names(vectors: &mut [Vector], sketch: &Sketch) {
    let mut taken: BTreeSet<String> = (sketch.links.iter().map(|l| l.id.clone()))
        .chain(sketch.sliders.iter().map(|s| s.id.clone()))
        .collect();
    for v in vectors.iter_mut() {
        let owned = match &v.role {
            Role::Link { link } | Role::Extensible { link } => *link == v.name,
            Role::Slider { slider, .. } => *slider == v.name,
            Role::Ground | Role::Virtual { .. } => false,
        };
        if owned {
            continue;
        }
        if taken.contains(&v.name) {
            let base = v.name.clone();
            let mut k = 2;
            while taken.contains(&format!("{base}~{k}")) {
                k += 1;
            }
            v.name = format!("{base}~{k}");
        }
        taken.insert(v.name.clone());
    }
}

pub(crate) fn check_count(what: &'static str, count: usize) -> Result<(), ModelError> {
    if count > MAX_ITEMS {
        return Err(ModelError::TooLarge {
            what,
            count,
            limit: MAX_ITEMS,
        });
    }
    Ok(())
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

/// The body a vector is carried by, while compiling.
#[derive(Clone)]
struct Body {
    /// Its angle: fixed (ground) or a variable, and the sketch angle of its reference edge.
    angle: Option<usize>,
    seed_angle: f64,
    joints: Vec<usize>,
}

impl Sketch {
    /// The default mechanism: a Grashof crank-rocker four-bar (ground 6, crank 2, coupler 7, rocker 9),
    /// crank driven at 1 rad/s from θ₂ = 0, open assembly.
    pub fn default_four_bar() -> Sketch {
        let j = |id: &str, x: f64, y: f64, ground: bool| SketchJoint {
            id: id.into(),
            x,
            y,
            ground,
        };
        let l = |id: &str, joints: &[&str]| SketchLink {
            id: id.into(),
            joints: joints.iter().map(|s| s.to_string()).collect(),
            ground: false,
            extensible: false,
        };
        Sketch {
            form: Some("sketch".into()),
            name: Some("four-bar crank-rocker".into()),
            description: Some(
                "Grashof crank-rocker: ground O2-O4 = 6, crank O2-A = 2, coupler A-B = 7, rocker O4-B = 9; crank at 1 rad/s, open assembly."
                    .into(),
            ),
            joints: vec![
                j("O2", 0.0, 0.0, true),
                j("O4", 6.0, 0.0, true),
                j("A", 2.0, 0.0, false),
                // B = (0, √45): |AB| = √(4 + 45) = 7, |O4 B| = √(36 + 45) = 9.
                j("B", 0.0, 45f64.sqrt(), false),
            ],
            links: vec![l("L2", &["O2", "A"]), l("L3", &["A", "B"]), l("L4", &["O4", "B"])],
            sliders: vec![],
            points: Vec::new(),
            ends: Vec::new(),
            dynamics: None,
            drivers: vec![DriverSpec::angle("L2", "O2", 1.0)],
        }
    }

    /// Compiles the sketch into a loop system, applying the paper's default drivers when it has none.
    ///
    /// # Errors
    /// When an id is repeated or unknown, a value is out of range, or the links do not make loops (the error names the item).
    pub fn compile(&self) -> Result<LoopSystem, ModelError> {
        if !self.drivers.is_empty() {
            return self.compile_as_is();
        }
        self.with_default_drivers()?.compile_as_is()
    }

    /// The sketch with the paper's default drivers (§3.1.2) when it has none: M links (M the
    /// mobility) driven at 1 rad/s from their sketched angle, about a ground joint of theirs if they
    /// have one, else their first joint. The links are chosen so that every part of the mechanism is
    /// driven, the paper's rule per independent part: the loops are taken in the solve plan's order,
    /// and wherever that order sticks (no loop with at most two unknowns, no block) the next driver
    /// goes to the first unknown angle, in loop order from the ground, of the stuck loop with the
    /// fewest unknowns (see `plan::default_driven_angles`). For a single loop of n rigid links that is
    /// all moving links but the last two; on a ladder of cells, one link of each cell. Drivers the loops do not place
    /// (links outside every loop) go to the first undriven moving links in loop order. A three-link
    /// loop of rigid links has mobility 0: its last moving link becomes the variable-length link,
    /// whose length is then unknown.
    ///
    /// # Errors
    /// When the sketch does not compile (see [`Sketch::compile`]).
    pub fn with_default_drivers(&self) -> Result<Sketch, ModelError> {
        let mut sketch = self.clone();
        if !sketch.drivers.is_empty() {
            return Ok(sketch);
        }
        let mut system = sketch.compile_as_is()?;
        let moving_links = |system: &LoopSystem| -> Vec<String> {
            let mut order: Vec<String> = Vec::new();
            let mut seen: std::collections::HashSet<&str> = std::collections::HashSet::new();
            for lp in &system.loops {
                for t in &lp.terms {
                    if let Role::Link { link } = &system.vectors[t.vector].role
                        && seen.insert(link.as_str())
                    {
                        order.push(link.clone());
                    }
                }
            }
            order
        };
        if system.mobility() == 0 && system.loops.len() == 1 && system.lengths.is_empty() {
            let order = moving_links(&system);
            if order.len() == 2 {
                if let Some(last) = order.last()
                    && let Some(link) = sketch.links.iter_mut().find(|l| &l.id == last)
                    && link.joints.len() == 2
                {
                    link.extensible = true;
                }
                system = sketch.compile_as_is()?;
            }
        }
        let mobility = system.mobility().max(0) as usize;
        // Each angle variable's link (the first vector of a link that carries it).
        let ground_joint: std::collections::HashSet<&str> = (sketch.joints.iter())
            .filter(|j| j.ground)
            .map(|j| j.id.as_str())
            .collect();
        let mut link_of_angle: Vec<Option<&str>> = vec![None; system.angles.len()];
        for v in &system.vectors {
            if let (Role::Link { link }, Angle::Var { var, .. }) = (&v.role, v.theta)
                && link_of_angle[var].is_none()
            {
                link_of_angle[var] = Some(link.as_str());
            }
        }
        let mut driven: Vec<String> = crate::plan::default_driven_angles(&system, mobility)
            .into_iter()
            .filter_map(|a| link_of_angle[a].map(str::to_owned))
            .collect();
        let mut is_driven: std::collections::HashSet<String> = driven.iter().cloned().collect();
        for link in moving_links(&system) {
            if driven.len() >= mobility {
                break;
            }
            if is_driven.insert(link.clone()) {
                driven.push(link);
            }
        }
        let link_by_id: std::collections::HashMap<&str, &SketchLink> =
            sketch.links.iter().map(|l| (l.id.as_str(), l)).collect();
        let mut drivers = Vec::with_capacity(driven.len());
        for link in driven {
            let about = link_by_id
                .get(link.as_str())
                .and_then(|l| {
                    (l.joints.iter())
                        .find(|j| ground_joint.contains(j.as_str()))
                        .or_else(|| l.joints.first())
                })
                .cloned()
                .unwrap_or_default();
            drivers.push(DriverSpec::angle(&link, &about, 1.0));
        }
        sketch.drivers = drivers;
        Ok(sketch)
    }

    /// Compiles the sketch with exactly the drivers it lists.
    /// The sketch with its points of links and every slider line given by a point (`"through": [x,
    /// y]`) made joints: each point a joint of its link (or of the ground); each line point a new
    /// joint `<slider>.line` there, on the ground or added to the carrier link (which carries it
    /// rigidly), which the slider's line then passes through. `None` when there is neither.
    fn with_points(&self) -> Result<Option<Sketch>, ModelError> {
        if self.points.is_empty()
            && !self.sliders.iter().any(|s| matches!(s.through, LinePoint::At(_)))
            && !self.ends.iter().any(|e| matches!(e.from, Some(LinePoint::At(_))))
        {
            return Ok(None);
        }
        let mut out = self.clone();
        for e in &mut out.ends {
            let Some(LinePoint::At([x, y])) = e.from else {
                continue;
            };
            let item = format!("end `{}`", e.joint);
            check_number(&item, "from", x)?;
            check_number(&item, "from", y)?;
            let id = end_base_name(&e.joint);
            out.joints.push(SketchJoint {
                id: id.clone(),
                x,
                y,
                ground: true,
            });
            e.from = Some(LinePoint::Joint(id));
        }
        for p in std::mem::take(&mut out.points) {
            let item = format!("point `{}`", p.id);
            check_number(&item, "x", p.x)?;
            check_number(&item, "y", p.y)?;
            if p.on != "ground" {
                let Some(link) = out.links.iter_mut().find(|l| l.id == p.on) else {
                    return Err(ModelError::UnknownId {
                        kind: "link",
                        id: p.on.clone(),
                        referrer: item,
                    });
                };
                if link.extensible {
                    return Err(ModelError::BadValue {
                        item,
                        field: "on",
                        message: format!("`{}` is extensible: a point needs a rigid link", p.on),
                    });
                }
                link.joints.push(p.id.clone());
            }
            out.joints.push(SketchJoint {
                id: p.id,
                x: p.x,
                y: p.y,
                ground: p.on == "ground",
            });
        }
        for s in &mut out.sliders {
            let LinePoint::At([x, y]) = s.through else {
                continue;
            };
            let item = format!("slider `{}`", s.id);
            check_number(&item, "through", x)?;
            check_number(&item, "through", y)?;
            let id = line_point_name(&s.id);
            if let Some(link) = out.links.iter_mut().find(|l| l.id == s.on) {
                if link.extensible {
                    return Err(ModelError::BadSlider {
                        slider: s.id.clone(),
                        message: format!(
                            "its line is on the extensible link `{}`: it must pass through one of that link's joints",
                            s.on
                        ),
                    });
                }
                link.joints.push(id.clone());
            }
            out.joints.push(SketchJoint {
                id: id.clone(),
                x,
                y,
                ground: s.on == "ground",
            });
            s.through = LinePoint::Joint(id);
        }
        Ok(Some(out))
    }

    fn compile_as_is(&self) -> Result<LoopSystem, ModelError> {
        if let Some(sketch) = self.with_points()? {
            return sketch.compile_as_is();
        }
        if let Some(f) = &self.form
            && f != "sketch"
        {
            return Err(ModelError::UnknownForm(f.clone()));
        }
        check_count("joints", self.joints.len())?;
        check_count("links", self.links.len())?;
        // A link over k joints makes k − 1 vectors to solve (edges for loop finding): counted before
        // anything is built, so 100 plates over the same 1 000 joints are refused at once.
        check_count(
            "vectors the links make (one per joint a link lists beyond its first)",
            self.links
                .iter()
                .map(|l| l.joints.len().saturating_sub(1).max(1))
                .sum(),
        )?;
        check_count("sliders", self.sliders.len())?;
        check_count("drivers", self.drivers.len())?;
        check_ids(
            "joint",
            self.joints
                .iter()
                .enumerate()
                .map(|(k, j)| ("joints", k, j.id.as_str())),
        )?;
        check_ids(
            "link or slider",
            (self.links.iter().enumerate())
                .map(|(k, l)| ("links", k, l.id.as_str()))
                .chain((self.sliders.iter().enumerate()).map(|(k, s)| ("sliders", k, s.id.as_str()))),
        )?;
        let link_index: std::collections::HashMap<&str, usize> = (self.links.iter().enumerate())
            .map(|(k, l)| (l.id.as_str(), k))
            .collect();
        let slider_ids: std::collections::HashSet<&str> =
            self.sliders.iter().map(|x| x.id.as_str()).collect();
        let joint_of: BTreeMap<&str, usize> = self
            .joints
            .iter()
            .enumerate()
            .map(|(k, j)| (j.id.as_str(), k))
            .collect();
        let find_joint = |id: &str, referrer: String| -> Result<usize, ModelError> {
            joint_of.get(id).copied().ok_or(ModelError::UnknownId {
                kind: "joint",
                id: id.into(),
                referrer,
            })
        };
        let mut joints = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let item = format!("joint `{}`", j.id);
            let p = DVec2::new(check_number(&item, "x", j.x)?, check_number(&item, "y", j.y)?);
            joints.push(Joint {
                name: j.id.clone(),
                ground: j.ground,
                seed: p,
            });
        }
        // Size: the span of the sketch.
        let (lo, hi) = joints.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), j| (lo.min(j.seed), hi.max(j.seed)),
        );
        let size = if joints.is_empty() {
            0.0
        } else {
            (hi - lo).max_element()
        };
        // Links: validate joints; ground links mark their joints ground.
        let mut link_joints: Vec<Vec<usize>> = Vec::with_capacity(self.links.len());
        for l in &self.links {
            let mut js = Vec::new();
            for id in &l.joints {
                let k = find_joint(id, format!("link `{}`", l.id))?;
                if js.contains(&k) {
                    return Err(ModelError::LinkJoints {
                        link: l.id.clone(),
                        count: l.joints.len() - 1,
                    });
                }
                js.push(k);
            }
            if js.len() < 2 {
                return Err(ModelError::LinkJoints {
                    link: l.id.clone(),
                    count: js.len(),
                });
            }
            if l.ground {
                if l.extensible {
                    return Err(ModelError::BadValue {
                        item: format!("link `{}`", l.id),
                        field: "extensible",
                        message: "a ground link cannot change length".into(),
                    });
                }
                for &k in &js {
                    joints[k].ground = true;
                }
            } else if l.id == "ground" {
                return Err(ModelError::BadValue {
                    item: "link `ground`".into(),
                    field: "id",
                    message: "the id `ground` is reserved for the frame; mark the link `\"ground\": true` or rename it".into(),
                });
            } else if l.extensible && js.len() != 2 {
                return Err(ModelError::BadValue {
                    item: format!("link `{}`", l.id),
                    field: "extensible",
                    message: format!("only a binary link can change length; it has {} joints", js.len()),
                });
            }
            link_joints.push(js);
        }
        // A link whose joints are all ground joints is part of the ground (the paper draws the frame
        // as link 1, and so do users): it is neither a moving link nor a candidate for a driver.
        let ground_link: Vec<bool> = self
            .links
            .iter()
            .zip(&link_joints)
            .map(|(l, js)| l.ground || (!l.extensible && js.iter().all(|&k| joints[k].ground)))
            .collect();
        let grounds: Vec<usize> = (0..joints.len()).filter(|&k| joints[k].ground).collect();
        if grounds.is_empty() {
            return Err(ModelError::NoGround);
        }
        let min_len = (size * MIN_RELATIVE_LENGTH).max(f64::MIN_POSITIVE * 1e10);
        let edge = |a: usize, b: usize, item: &str| -> Result<(f64, f64), ModelError> {
            let d = joints[b].seed - joints[a].seed;
            let r = d.length();
            if !(r > min_len) {
                return Err(ModelError::BadLength {
                    item: format!(
                        "{item}: joints `{}` and `{}` coincide",
                        joints[a].name, joints[b].name
                    ),
                    value: r,
                });
            }
            Ok((r, d.y.atan2(d.x)))
        };

        let mut system = LoopSystem {
            name: self.name.clone(),
            joints: joints.clone(),
            vectors: Vec::new(),
            angles: Vec::new(),
            lengths: Vec::new(),
            loops: Vec::new(),
            drivers: Vec::new(),
            placement: Vec::new(),
            dynamics: self.dynamics.clone(),
        };
        // Angle drivers decide each driven link's centre and reference edge.
        let mut angle_driver_of: BTreeMap<usize, (usize, usize, usize)> = BTreeMap::new(); // link → (driver, about, toward)
        let mut length_driver_of: BTreeMap<String, usize> = BTreeMap::new(); // slider or link id → driver
        let mut end_drivers: Vec<(usize, usize)> = Vec::new(); // (driver, end joint)
        for (d, spec) in self.drivers.iter().enumerate() {
            let label = spec.label(d);
            let bad = |message: String| ModelError::BadDriver {
                driver: label.clone(),
                message,
            };
            if spec.vector.is_some() {
                return Err(bad(
                    "`vector` belongs to the loop form; in a sketch name a `link` or `slider`".into(),
                ));
            }
            crate::open::check_path_fields(spec, &label)?;
            if let Some(end) = &spec.end {
                if spec.link.is_some() || spec.slider.is_some() {
                    return Err(bad(
                        "a driver of an end names only the `end`, not a `link` or `slider`".into(),
                    ));
                }
                if spec.about.is_some() || spec.toward.is_some() {
                    return Err(bad("`about` and `toward` belong to a link's angle driver".into()));
                }
                let joint = find_joint(end, format!("driver `{label}`"))?;
                if joints[joint].ground {
                    return Err(bad(format!("`{end}` is a ground joint: it cannot be a free end")));
                }
                end_drivers.push((d, joint));
                continue;
            }
            match spec.kind {
                DriverKind::Angle => {
                    let Some(link_id) = &spec.link else {
                        return Err(bad("an angle driver needs a `link`".into()));
                    };
                    let Some(&li) = link_index.get(link_id.as_str()) else {
                        return Err(ModelError::UnknownId {
                            kind: "link",
                            id: link_id.clone(),
                            referrer: format!("driver `{label}`"),
                        });
                    };
                    if self.links[li].ground {
                        return Err(bad(format!(
                            "link `{link_id}` is the ground and cannot be driven"
                        )));
                    }
                    if ground_link[li] {
                        return Err(bad(format!(
                            "link `{link_id}` joins only ground joints, so it is part of the ground and cannot be driven"
                        )));
                    }
                    let js = &link_joints[li];
                    let joint_on_link =
                        |id: &Option<String>, field: &str| -> Result<Option<usize>, ModelError> {
                            match id {
                                None => Ok(None),
                                Some(id) => {
                                    let k = find_joint(id, format!("driver `{label}`"))?;
                                    if js.contains(&k) {
                                        Ok(Some(k))
                                    } else {
                                        Err(bad(format!(
                                            "{field} joint `{id}` is not a joint of link `{link_id}`"
                                        )))
                                    }
                                }
                            }
                        };
                    let about = joint_on_link(&spec.about, "about")?.unwrap_or(js[0]);
                    let toward = joint_on_link(&spec.toward, "toward")?
                        .unwrap_or_else(|| js.iter().copied().find(|&k| k != about).unwrap_or(about));
                    if toward == about {
                        return Err(bad("`about` and `toward` must be different joints".into()));
                    }
                    if angle_driver_of.insert(li, (d, about, toward)).is_some() {
                        return Err(bad(format!("link `{link_id}` has two angle drivers")));
                    }
                    if spec.slider.is_some() {
                        return Err(bad("an angle driver drives a `link`, not a `slider`".into()));
                    }
                }
                DriverKind::Line | DriverKind::Circle | DriverKind::Points => {
                    return Err(bad(
                        "a line or circle driver moves a free end: name its `end`".into()
                    ));
                }
                DriverKind::Length => {
                    let target = match (&spec.slider, &spec.link) {
                        (Some(s), None) => {
                            if !slider_ids.contains(s.as_str()) {
                                return Err(ModelError::UnknownId {
                                    kind: "slider",
                                    id: s.clone(),
                                    referrer: format!("driver `{label}`"),
                                });
                            }
                            s.clone()
                        }
                        (None, Some(l)) => match link_index.get(l.as_str()).map(|&k| &self.links[k]) {
                            None => {
                                return Err(ModelError::UnknownId {
                                    kind: "link",
                                    id: l.clone(),
                                    referrer: format!("driver `{label}`"),
                                });
                            }
                            Some(x) if !x.extensible => {
                                return Err(bad(format!(
                                    "link `{l}` has a fixed length; mark it `\"extensible\": true` to drive its length"
                                )));
                            }
                            Some(_) => l.clone(),
                        },
                        _ => {
                            return Err(bad(
                                "a length driver needs exactly one of `slider` or `link`".into()
                            ));
                        }
                    };
                    if length_driver_of.insert(target.clone(), d).is_some() {
                        return Err(bad(format!("`{target}` has two length drivers")));
                    }
                }
            }
        }
        let mut drivers: Vec<Option<Driver>> = vec![None; self.drivers.len()];

        // Ground: a star of fixed vectors from the first ground joint.
        let g0 = grounds[0];
        for &g in &grounds[1..] {
            let (r, theta) = edge(g0, g, "ground")?;
            system.vectors.push(Vector {
                name: format!("ground:{}", joints[g].name),
                from: Some(g0),
                to: Some(g),
                r: Length::Fixed(r),
                theta: Angle::Fixed(theta),
                role: Role::Ground,
                seed_r: r,
                seed_theta: theta,
            });
        }
        // Moving links.
        let mut bodies: BTreeMap<String, Body> = BTreeMap::new();
        bodies.insert(
            "ground".into(),
            Body {
                angle: None,
                seed_angle: 0.0,
                joints: grounds.clone(),
            },
        );
        // Blocks of prismatic pairs: links that take their carrier's angle, compiled after it.
        let mut block_of: BTreeMap<&str, &SketchSlider> = BTreeMap::new();
        for sl in &self.sliders {
            let Some(b) = &sl.block else { continue };
            let bad = |message: String| ModelError::BadSlider {
                slider: sl.id.clone(),
                message,
            };
            let Some(&li) = link_index.get(b.as_str()) else {
                return Err(ModelError::UnknownId {
                    kind: "link",
                    id: b.clone(),
                    referrer: format!("slider `{}` (its block)", sl.id),
                });
            };
            let l = &self.links[li];
            if l.ground || ground_link[li] || l.extensible {
                return Err(bad(format!(
                    "its block `{b}` must be a moving rigid link (it is {})",
                    if l.extensible {
                        "extensible"
                    } else {
                        "part of the ground"
                    }
                )));
            }
            if *b == sl.on {
                return Err(bad(format!("its block `{b}` is its carrier")));
            }
            if !l.joints.contains(&sl.joint) {
                return Err(bad(format!(
                    "its joint `{}` is not a joint of its block `{b}`: the block slides on it",
                    sl.joint
                )));
            }
            if angle_driver_of.contains_key(&li) {
                return Err(bad(format!(
                    "its block `{b}` has an angle driver, but a block keeps its carrier's angle"
                )));
            }
            if block_of.insert(b.as_str(), sl).is_some() {
                return Err(bad(format!("link `{b}` is the block of two sliders")));
            }
        }
        for (li, l) in self.links.iter().enumerate() {
            let js = &link_joints[li];
            if l.ground {
                continue;
            }
            if ground_link[li] {
                // Between ground pivots: fixed, and a slider may run along it as along the ground.
                if let Some(g) = bodies.get("ground").cloned() {
                    bodies.insert(l.id.clone(), g);
                }
                continue;
            }
            if block_of.contains_key(l.id.as_str()) {
                continue;
            }
            let item = format!("link `{}`", l.id);
            let (centre, first) = match angle_driver_of.get(&li) {
                Some(&(_, about, toward)) => (about, toward),
                None => (js[0], js[1]),
            };
            let (r0, th0) = edge(centre, first, &item)?;
            let var = system.angles.len();
            let kind = match angle_driver_of.get(&li) {
                Some(&(d, _, _)) => VarKind::Driven(d),
                None => VarKind::Unknown,
            };
            system.angles.push(Var {
                name: format!("θ({})", l.id),
                kind,
                root: system.vectors.len(),
                seed: th0,
                nonnegative: false,
            });
            if let VarKind::Driven(d) = kind {
                let (v0, rate, accel) = driver_numbers(&self.drivers[d], &self.drivers[d].label(d), th0)?;
                drivers[d] = Some(Driver {
                    name: self.drivers[d].label(d),
                    target: DriverTarget::Angle(var),
                    value: v0,
                    rate,
                    accel,
                    path: None,
                });
            }
            if l.extensible {
                let lv = system.lengths.len();
                let kind = match length_driver_of.get(&l.id) {
                    Some(&d) => VarKind::Driven(d),
                    None => VarKind::Unknown,
                };
                system.lengths.push(Var {
                    name: format!("r({})", l.id),
                    kind,
                    root: system.vectors.len(),
                    seed: r0,
                    nonnegative: true,
                });
                if let VarKind::Driven(d) = kind {
                    let (v0, rate, accel) = driver_numbers(&self.drivers[d], &self.drivers[d].label(d), r0)?;
                    drivers[d] = Some(Driver {
                        name: self.drivers[d].label(d),
                        target: DriverTarget::Length(lv),
                        value: v0,
                        rate,
                        accel,
                        path: None,
                    });
                }
                system.vectors.push(Vector {
                    name: l.id.clone(),
                    from: Some(centre),
                    to: Some(first),
                    r: Length::Var(lv),
                    theta: Angle::Var { var, offset: 0.0 },
                    role: Role::Extensible { link: l.id.clone() },
                    seed_r: r0,
                    seed_theta: th0,
                });
            } else {
                system.vectors.push(Vector {
                    name: l.id.clone(),
                    from: Some(centre),
                    to: Some(first),
                    r: Length::Fixed(r0),
                    theta: Angle::Var { var, offset: 0.0 },
                    role: Role::Link { link: l.id.clone() },
                    seed_r: r0,
                    seed_theta: th0,
                });
                for &k in js {
                    if k == centre || k == first {
                        continue;
                    }
                    let (r, th) = edge(centre, k, &item)?;
                    system.vectors.push(Vector {
                        name: format!("{}:{}", l.id, joints[k].name),
                        from: Some(centre),
                        to: Some(k),
                        r: Length::Fixed(r),
                        theta: Angle::Var {
                            var,
                            offset: th - th0,
                        },
                        role: Role::Link { link: l.id.clone() },
                        seed_r: r,
                        seed_theta: th,
                    });
                }
            }
            bodies.insert(
                l.id.clone(),
                Body {
                    angle: Some(var),
                    seed_angle: th0,
                    joints: js.clone(),
                },
            );
        }
        // Blocks: each vector at its carrier's angle plus its sketched offset (fixed on the ground),
        // in an order where every carrier comes first.
        let mut pending: Vec<(usize, &SketchSlider)> = (self.links.iter().enumerate())
            .filter_map(|(li, l)| block_of.get(l.id.as_str()).map(|&sl| (li, sl)))
            .collect();
        while !pending.is_empty() {
            let before = pending.len();
            let mut k = 0;
            while k < pending.len() {
                let (li, sl) = pending[k];
                let Some(carrier) = bodies.get(&sl.on).cloned() else {
                    k += 1;
                    continue;
                };
                let (l, js) = (&self.links[li], &link_joints[li]);
                let item = format!("link `{}`", l.id);
                for &j in &js[1..] {
                    let (r, th) = edge(js[0], j, &item)?;
                    let theta = match carrier.angle {
                        None => Angle::Fixed(th),
                        Some(var) => Angle::Var {
                            var,
                            offset: th - carrier.seed_angle,
                        },
                    };
                    system.vectors.push(Vector {
                        name: if j == js[1] {
                            l.id.clone()
                        } else {
                            format!("{}:{}", l.id, joints[j].name)
                        },
                        from: Some(js[0]),
                        to: Some(j),
                        r: Length::Fixed(r),
                        theta,
                        role: Role::Link { link: l.id.clone() },
                        seed_r: r,
                        seed_theta: th,
                    });
                }
                // Sliders on the block run along lines at the carrier's angle.
                bodies.insert(
                    l.id.clone(),
                    Body {
                        angle: carrier.angle,
                        seed_angle: carrier.seed_angle,
                        joints: js.clone(),
                    },
                );
                pending.remove(k);
            }
            if pending.len() == before {
                let (_, sl) = pending[0];
                return Err(ModelError::BadSlider {
                    slider: sl.id.clone(),
                    message: format!(
                        "its carrier `{}` is not a link of the sketch, or its blocks carry each other in a ring",
                        sl.on
                    ),
                });
            }
        }
        // Sliders.
        for s in &self.sliders {
            let label = s.id.clone();
            let bad = |message: String| ModelError::BadSlider {
                slider: label.clone(),
                message,
            };
            let Some(body) = bodies.get(&s.on) else {
                if self.links.iter().any(|l| l.id == s.on && l.ground) {
                    return Err(bad(format!(
                        "link `{}` is part of the ground: use `\"on\": \"ground\"`",
                        s.on
                    )));
                }
                return Err(ModelError::UnknownId {
                    kind: "link",
                    id: s.on.clone(),
                    referrer: format!("slider `{}`", s.id),
                });
            };
            let joint = find_joint(&s.joint, format!("slider `{}`", s.id))?;
            // Points given by coordinates were made joints of their carriers above.
            let through_id = s.through.joint().unwrap_or_default();
            let through = find_joint(through_id, format!("slider `{}`", s.id))?;
            if body.joints.contains(&joint) {
                return Err(bad(format!(
                    "its joint `{}` is on its own carrier `{}`: a joint cannot slide along the link it belongs to",
                    s.joint, s.on
                )));
            }
            if !body.joints.contains(&through) {
                return Err(bad(format!(
                    "line point `{}` is not a joint of `{}` (give a joint of it, or the point's coordinates [x, y])",
                    s.through, s.on
                )));
            }
            let dir = match (&s.toward, s.angle_deg) {
                (Some(t), None) => {
                    let toward = find_joint(t, format!("slider `{}`", s.id))?;
                    if !body.joints.contains(&toward) {
                        return Err(bad(format!("direction joint `{t}` is not a joint of `{}`", s.on)));
                    }
                    edge(through, toward, &format!("slider `{}`", s.id))?.1
                }
                (None, Some(deg)) => {
                    check_number(&format!("slider `{}`", s.id), "angle_deg", deg)?.to_radians()
                }
                _ => {
                    return Err(bad(
                        "give exactly one of `toward` (a joint) or `angle_deg` for the line's direction"
                            .into(),
                    ));
                }
            };
            let u = crate::complex::unit(dir);
            let d = joints[joint].seed - joints[through].seed;
            let travel = d.dot(u);
            let off = crate::complex::cross(u, d);
            if off.abs() > 1e-6 * size.max(f64::MIN_POSITIVE) {
                return Err(bad(format!(
                    "joint `{}` lies {off:.3e} off its line; place it on the line",
                    s.joint
                )));
            }
            let lv = system.lengths.len();
            let kind = match length_driver_of.get(&s.id) {
                Some(&d) => VarKind::Driven(d),
                None => VarKind::Unknown,
            };
            system.lengths.push(Var {
                name: format!("r({})", s.id),
                kind,
                root: system.vectors.len(),
                seed: travel,
                nonnegative: false,
            });
            if let VarKind::Driven(d) = kind {
                let (v0, rate, accel) = driver_numbers(&self.drivers[d], &self.drivers[d].label(d), travel)?;
                drivers[d] = Some(Driver {
                    name: self.drivers[d].label(d),
                    target: DriverTarget::Length(lv),
                    value: v0,
                    rate,
                    accel,
                    path: None,
                });
            }
            let theta = match body.angle {
                None => Angle::Fixed(dir),
                Some(var) => Angle::Var {
                    var,
                    offset: dir - body.seed_angle,
                },
            };
            system.vectors.push(Vector {
                name: s.id.clone(),
                from: Some(through),
                to: Some(joint),
                r: Length::Var(lv),
                theta,
                role: Role::Slider {
                    slider: s.id.clone(),
                    // The ground, or a link between ground pivots, carries it as the ground; a
                    // block on the ground is a link of its own.
                    on: (body.angle.is_some() || block_of.contains_key(s.on.as_str())).then(|| s.on.clone()),
                },
                seed_r: travel,
                seed_theta: dir,
            });
        }
        // The loops found while looking for open chains, when no virtual vector changed them.
        let loops = self.close_open_chains(&mut system, &end_drivers, &mut drivers)?;
        unique_vector_names(&mut system.vectors, self);
        system.drivers = drivers.into_iter().flatten().collect();
        let unreached = system.place_joints(None);
        if let Some(&j) = unreached.first() {
            return Err(ModelError::Disconnected(joints[j].name.clone()));
        }
        system.loops = loops.unwrap_or_else(|| find_loops(&system));
        if system.loops.is_empty() {
            return Err(ModelError::NoLoops);
        }
        Ok(system)
    }
}

impl Sketch {
    /// Closes the open chains of `system` with virtual vectors (see [`crate::open`]): one for each
    /// listed end (with its base), each end a driver names, and each free end found; then gives each
    /// driver of an end its variables: the virtual vector's angle, length, or both along a path.
    /// Returns the system's loops when no virtual vector was added (they were found on the way).
    fn close_open_chains(
        &self,
        system: &mut LoopSystem,
        end_drivers: &[(usize, usize)],
        drivers: &mut [Option<Driver>],
    ) -> Result<Option<Vec<Loop>>, ModelError> {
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
        for &(_, end) in end_drivers {
            if !declared.iter().any(|d| d.0 == end) {
                declared.push((end, None));
            }
        }
        let (ends, loops) = crate::open::free_ends(system, &declared);
        let vectors = crate::open::add_virtual_vectors(system, &ends)?;
        for &(d, end) in end_drivers {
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
                var.kind = VarKind::Driven(d);
                Ok(())
            };
            let (target, path, seed) = match spec.kind {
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
                    let (path, seed) = crate::open::path_of(spec, &label, base, system.joints[end].seed)?;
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
        }
        Ok(ends.is_empty().then_some(loops))
    }
}

/// The loops of a system's joint graph, named L1, L2, … in the order found (shortest first).
pub(crate) fn find_loops(system: &LoopSystem) -> Vec<Loop> {
    let edges: Vec<(usize, usize)> = system
        .vectors
        .iter()
        .map(|v| (v.from.unwrap_or(0), v.to.unwrap_or(0)))
        .collect();
    let ground: Vec<bool> = system.joints.iter().map(|j| j.ground).collect();
    let late: Vec<bool> = system
        .vectors
        .iter()
        .map(|v| matches!(v.role, Role::Ground))
        .collect();
    cycle_basis(system.joints.len(), &edges, &ground, &late)
        .into_iter()
        .enumerate()
        .map(|(k, cycle)| Loop {
            name: format!("{}", k + 1),
            terms: cycle
                .into_iter()
                .map(|(vector, sign)| Term { sign, vector })
                .collect(),
        })
        .collect()
}
