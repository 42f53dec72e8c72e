//! The sketch form of a mechanism — joints, rigid links over two or more joints, sliders, points of
//! links, free ends and drivers — as the sketcher writes it and the file holds it (serde types only;
//! `compile` turns a sketch into a loop system).

use serde::{Deserialize, Serialize};

use super::check::is_false;
use super::driver::DriverSpec;

/// A mechanism as sketched.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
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
    pub dynamics: Option<super::dynamics::Dynamics>,
    /// How exactly it will be built: the tolerances of its holes and links (see
    /// [`crate::tolerance`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerances: Option<Tolerances>,
    /// How it will be built, for the interference check: the bars' widths, the pins' radii and the
    /// links' layers (see [`crate::interference`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shapes: Option<Box<Shapes>>,
}

/// A sketch's shapes as built: every bar's width and every pin's radius (defaults: as drawn), and
/// particular links' widths and layers by id.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shapes {
    /// Every link's width: a bar is a capsule of this width, a plate its outline rounded by half
    /// of it (default: as drawn, 0.044 of the mechanism's size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Every pin's boss radius (default: as drawn, 0.0121 of the mechanism's size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pin_radius: Option<f64>,
    /// Every slider block's length along its rail (default: as drawn, 0.12 of the mechanism's
    /// size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block_length: Option<f64>,
    /// Every slider block's width across its rail (default: as drawn, 0.07 of the size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block_width: Option<f64>,
    /// Particular links, by id.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub links: std::collections::BTreeMap<String, LinkShape>,
}

/// One link's shape as built.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkShape {
    /// Its width.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Its layer: a whole number, 1 nearest the frame (the ground is layer 0). By default links
    /// that share a pin are on different layers (the fewest layers a greedy assignment finds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer: Option<f64>,
}

/// A sketch's tolerances: defaults for every hole (joint and point coordinate) and every link
/// edge's length, and values for some by name; half-widths (±), or standard deviations when
/// `sigma` (then ± = 3σ).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// Every hole's tolerance, in x and in y (default 0: exact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holes: Option<f64>,
    /// Every link edge's length's tolerance (default 0: exact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lengths: Option<f64>,
    /// Tolerances of particular joints and points (their holes), by id.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub joints: std::collections::BTreeMap<String, f64>,
    /// Tolerances of particular link edges' lengths: a binary link by its id, a plate's edge from
    /// its first joint as `LINK:JOINT`.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub links: std::collections::BTreeMap<String, f64>,
    /// Whether the values are standard deviations (± = 3σ) rather than half-widths.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub sigma: bool,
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

/// The frame's name, as a carrier (`"on": "ground"`), a body (`"body": "ground"`), a load's link
/// and in every output: the one body that never moves.
pub const GROUND: &str = "ground";

/// The name of the point a slider's line passes through when it is given by coordinates.
pub fn line_point_name(slider: &str) -> String {
    format!("{slider}.line")
}

impl Sketch {
    /// The sketch coordinate of joint or point `id` (its x when `x`, else its y).
    pub fn coordinate(&self, id: &str, x: bool) -> Option<f64> {
        let (px, py) = if let Some(j) = self.joints.iter().find(|j| j.id == id) {
            (j.x, j.y)
        } else {
            let p = self.points.iter().find(|p| p.id == id)?;
            (p.x, p.y)
        };
        Some(if x { px } else { py })
    }

    /// The sketch coordinate of joint or point `id` (its x when `x`, else its y), to read or set:
    /// a design variable of synthesis, a dimension of a sensitivity, a variant of a sweep. `None`
    /// when the sketch has no joint or point of that id.
    pub fn coordinate_mut(&mut self, id: &str, x: bool) -> Option<&mut f64> {
        let (px, py) = if let Some(j) = self.joints.iter_mut().find(|j| j.id == id) {
            (&mut j.x, &mut j.y)
        } else {
            let p = self.points.iter_mut().find(|p| p.id == id)?;
            (&mut p.x, &mut p.y)
        };
        Some(if x { px } else { py })
    }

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
            tolerances: None, shapes: None,
            drivers: vec![DriverSpec::angle("L2", "O2", 1.0)],
        }
    }
}
