//! The file's `dynamics`: what the force equations are given — mass properties, gravity, loads,
//! springs and dampers — in either file form (docs/FORMAT.md, docs/FORCES.md).

use serde::{Deserialize, Serialize};

use super::check::check_number;
use crate::error::ModelError;

/// The dynamics of a mechanism file, in either form: mass properties of its links, gravity, loads,
/// springs and dampers, and the load whose ratio to the driver's effort is the mechanical
/// advantage.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dynamics {
    /// Gravity, in file units per s² (for example `[0, -9.81]` with lengths in metres).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<[f64; 2]>,
    /// The links' masses (a link not listed is massless).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub masses: Vec<MassSpec>,
    /// Forces at joints and points of links, torques on links, forces along sliders.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
    /// Linear springs between two points.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub springs: Vec<SpringSpec>,
    /// Viscous dampers: linear between two points, or rotational between two links.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dampers: Vec<DamperSpec>,
    /// The id of the load that is the mechanism's output: the mechanical advantage is its
    /// magnitude over the first driver's effort.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
}

/// A link's mass properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpec {
    /// The link (its id, or a loop-form body's name).
    pub link: String,
    /// Its mass.
    pub mass: f64,
    /// Its centre of mass where it is in the sketch (default: the centroid of its joints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com: Option<[f64; 2]>,
    /// Its moment of inertia about the centre of mass (default: a slender bar's m·L²/12 for a
    /// binary link, a uniform plate's for a plate: the polar second moment of its joints' polygon,
    /// moved to the centre of mass).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
}

/// The frame a load's force is fixed in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LoadFrame {
    /// Fixed in the ground's frame (a weight).
    #[default]
    Ground,
    /// Fixed in its link's frame: given in the sketch's pose, it turns with the link (a thrust).
    Link,
}

/// A load. One of:
/// - a force at a joint: `joint` and `force` (`[fx, fy]`);
/// - a force at a point of a link: `link`, `point` (where it is in the sketch) and `force`;
/// - a torque on a link: `link` and `torque` (counter-clockwise positive);
/// - a force along a slider's line on its block (its negative on the carrier): `slider` and
///   `along` (positive toward growing travel), or `along_table`, the force against the slider's
///   travel (a piston's gas force).
///
/// A force turns with a link when `frame` is `link` (at a joint, `link` names the link).
/// `time_table` multiplies any load by a factor against time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Optional id, for outputs and [`Dynamics::output`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// The joint a force acts at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<String>,
    /// The force, `[fx, fy]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<[f64; 2]>,
    /// The link a torque or a force at a point acts on, or whose frame a force turns with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
    /// The point of `link` a force acts at, where it is in the sketch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 2]>,
    /// The frame the force is fixed in (default the ground's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<LoadFrame>,
    /// The torque, counter-clockwise positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque: Option<f64>,
    /// The slider a force along its line acts on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slider: Option<String>,
    /// The force along the slider's line (positive toward growing travel).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub along: Option<f64>,
    /// The force along the slider's line against its travel: `[[travel, force], …]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub along_table: Option<Vec<[f64; 2]>>,
    /// A factor against time multiplying the load: `[[t, factor], …]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_table: Option<Vec<[f64; 2]>>,
}

/// Where a spring or damper is attached: a joint (its id), or a point of a link (`ground` for a
/// fixed point) where it is in the sketch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a spring's or damper's end: a joint's id, or {\"link\": id or \"ground\", \"at\": [x, y]}"
)]
pub enum Attachment {
    /// A joint.
    Joint(String),
    /// A point of a link.
    Point {
        /// The link, or `ground`.
        link: String,
        /// Where the point is in the sketch.
        at: [f64; 2],
    },
}

impl Attachment {
    /// The joint it names, if it is one.
    pub fn joint(&self) -> Option<&str> {
        match self {
            Attachment::Joint(j) => Some(j),
            Attachment::Point { .. } => None,
        }
    }
}

impl From<&str> for Attachment {
    fn from(joint: &str) -> Attachment {
        Attachment::Joint(joint.into())
    }
}

/// A linear spring between two attachments: it pulls them together with k·(l − l₀) when
/// stretched.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// Its id.
    pub id: String,
    /// One end.
    pub from: Attachment,
    /// The other end.
    pub to: Attachment,
    /// Its stiffness (force per length).
    pub stiffness: f64,
    /// Its free length (default: the distance in the sketch, so it is relaxed there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_length: Option<f64>,
}

/// A viscous damper: linear between two attachments (`from`, `to`: a force c·l̇ against the
/// change of their distance), or rotational between two links (`links`, the second may be
/// `ground`: a torque c·(ω₁ − ω₂) against their relative turning, as at the joint between them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamperSpec {
    /// Its id.
    pub id: String,
    /// One end of a linear damper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<Attachment>,
    /// The other end of a linear damper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<Attachment>,
    /// The two links of a rotational damper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<[String; 2]>,
    /// Its coefficient: force per speed (linear) or torque per angular speed (rotational).
    pub coefficient: f64,
}

/// A table of `[x, y]` rows with x strictly increasing, read by linear interpolation and held at
/// its end values beyond its first and last rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Table(Vec<[f64; 2]>);

impl Table {
    /// Checks the rows of `field` of `item`: at least one, finite, x strictly increasing.
    ///
    /// # Errors
    /// A [`ModelError`] naming the item and the field.
    pub fn new(item: &str, field: &'static str, rows: &[[f64; 2]]) -> Result<Table, ModelError> {
        if rows.is_empty() {
            return Err(ModelError::BadValue {
                item: item.into(),
                field,
                message: "needs at least one row".into(),
            });
        }
        for (k, r) in rows.iter().enumerate() {
            check_number(item, field, r[0])?;
            check_number(item, field, r[1])?;
            if k > 0 && r[0] <= rows[k - 1][0] {
                return Err(ModelError::BadValue {
                    item: item.into(),
                    field,
                    message: format!(
                        "row {k}: its first column must grow ({} after {})",
                        r[0],
                        rows[k - 1][0]
                    ),
                });
            }
        }
        Ok(Table(rows.to_vec()))
    }

    /// y at x: linear between the rows about x, the end row's y beyond the ends.
    pub fn at(&self, x: f64) -> f64 {
        let rows = &self.0;
        let k = rows.partition_point(|r| r[0] <= x);
        if k == 0 {
            return rows[0][1];
        }
        if k == rows.len() {
            return rows[k - 1][1];
        }
        let (a, b) = (rows[k - 1], rows[k]);
        a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
    }
}
