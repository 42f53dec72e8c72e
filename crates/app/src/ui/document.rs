//! The document: the sketch being edited, where it lives on disk, and its undo history. Every change
//! goes through [`Document::edit`] with one of the edits of this module, so each is one undoable step
//! (consecutive edits with the same merge key — a drag — are one step).

use glam::DVec2;
use nbar_solver::{
    DriverSpec, Sketch, format::AngleOf, format::LengthOf, format::SketchJoint, format::SketchLink,
    format::SketchSlider,
};
use serde::{Deserialize, Serialize};

/// Why an edit was refused; the sketch is left as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EditError {
    /// Occurs when an edit names an item the sketch does not have.
    #[error("the sketch has no {kind} `{id}`")]
    Missing {
        /// "joint", "link", "slider".
        kind: &'static str,
        /// The id.
        id: String,
    },
    /// Occurs when an edit does not make sense for the items it names.
    #[error("{0}")]
    Invalid(String),
}

/// Something that can be selected or deleted.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Item {
    /// A joint, by id.
    Joint(String),
    /// A link, by id.
    Link(String),
    /// A slider, by id.
    Slider(String),
}

/// The sketch and its history.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// The sketch as it is now.
    pub sketch: Sketch,
    /// The file it was opened from or last saved to.
    pub path: Option<String>,
    /// Changed since it was opened or saved.
    pub dirty: bool,
    undo: Vec<(Sketch, String)>,
    redo: Vec<(Sketch, String)>,
    merge: Option<String>,
}

/// The most undo steps kept.
pub const MAX_UNDO: usize = 500;

impl Default for Document {
    fn default() -> Self {
        Document::new(Sketch::default_four_bar(), None)
    }
}

impl Document {
    /// A document holding `sketch`, with no history.
    pub fn new(sketch: Sketch, path: Option<String>) -> Document {
        Document {
            sketch,
            path,
            dirty: false,
            undo: Vec::new(),
            redo: Vec::new(),
            merge: None,
        }
    }

    /// An empty sketch.
    pub fn empty() -> Document {
        Document::new(
            Sketch {
                form: Some("sketch".into()),
                ..Sketch::default()
            },
            None,
        )
    }

    /// Applies `edit` as one undoable step named `label`. With `merge` set, an edit with the same merge
    /// key as the previous one joins its step (a drag is many moves and one step). On error nothing
    /// changes. Returns what `edit` returned.
    ///
    /// # Errors
    /// When `edit` refuses (the sketch and the history are then unchanged).
    pub fn edit<T>(
        &mut self,
        label: &str,
        merge: Option<&str>,
        edit: impl FnOnce(&mut Sketch) -> Result<T, EditError>,
    ) -> Result<T, EditError> {
        let mut next = self.sketch.clone();
        let made = edit(&mut next)?;
        if next == self.sketch {
            return Ok(made);
        }
        let joins = merge.is_some() && self.merge.as_deref() == merge;
        if !joins {
            let before = std::mem::replace(&mut self.sketch, next);
            self.undo.push((before, label.to_string()));
            if self.undo.len() > MAX_UNDO {
                self.undo.remove(0);
            }
        } else {
            self.sketch = next;
        }
        self.merge = merge.map(str::to_string);
        self.redo.clear();
        self.dirty = true;
        Ok(made)
    }

    /// Ends a run of merged edits (the end of a drag), so the next edit is a step of its own.
    pub fn end_merge(&mut self) {
        self.merge = None;
    }

    /// Replaces the sketch (open, new, example) as one undoable step.
    pub fn replace(&mut self, sketch: Sketch, path: Option<String>, label: &str) {
        let before = std::mem::replace(&mut self.sketch, sketch);
        self.undo.push((before, label.to_string()));
        self.redo.clear();
        self.merge = None;
        self.path = path;
        self.dirty = false;
    }

    /// Whether the sketch has `item`.
    pub fn has(&self, item: &Item) -> bool {
        let s = &self.sketch;
        match item {
            Item::Joint(id) => s.joints.iter().any(|j| &j.id == id),
            Item::Link(id) => s.links.iter().any(|l| &l.id == id),
            Item::Slider(id) => s.sliders.iter().any(|x| &x.id == id),
        }
    }

    /// The label of the step undo would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|(_, l)| l.as_str())
    }

    /// The label of the step redo would repeat.
    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|(_, l)| l.as_str())
    }

    /// Reverts the last step; false when there is none.
    pub fn undo(&mut self) -> bool {
        let Some((before, label)) = self.undo.pop() else {
            return false;
        };
        let now = std::mem::replace(&mut self.sketch, before);
        self.redo.push((now, label));
        self.merge = None;
        self.dirty = true;
        true
    }

    /// Repeats the last undone step; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some((after, label)) = self.redo.pop() else {
            return false;
        };
        let now = std::mem::replace(&mut self.sketch, after);
        self.undo.push((now, label));
        self.merge = None;
        self.dirty = true;
        true
    }
}

/// The first id `prefix1`, `prefix2`, … that `taken` does not hold.
fn fresh_id<'a>(prefix: &str, taken: impl Iterator<Item = &'a str> + Clone) -> String {
    (1..)
        .map(|k| format!("{prefix}{k}"))
        .find(|id| !taken.clone().any(|t| t == id))
        .unwrap_or_else(|| prefix.to_string())
}

fn joint_mut<'a>(s: &'a mut Sketch, id: &str) -> Result<&'a mut SketchJoint, EditError> {
    s.joints
        .iter_mut()
        .find(|j| j.id == id)
        .ok_or_else(|| EditError::Missing {
            kind: "joint",
            id: id.into(),
        })
}

fn link_mut<'a>(s: &'a mut Sketch, id: &str) -> Result<&'a mut SketchLink, EditError> {
    s.links
        .iter_mut()
        .find(|l| l.id == id)
        .ok_or_else(|| EditError::Missing {
            kind: "link",
            id: id.into(),
        })
}

/// The two joints of binary link `id`; a plate is refused with `why` ("only a binary link can …").
fn binary_joints(s: &Sketch, id: &str, why: &str) -> Result<(String, String), EditError> {
    let link = s
        .links
        .iter()
        .find(|l| l.id == id)
        .ok_or_else(|| EditError::Missing {
            kind: "link",
            id: id.into(),
        })?;
    match link.joints.as_slice() {
        [p, q] => Ok((p.clone(), q.clone())),
        joints => Err(EditError::Invalid(format!(
            "link `{id}` has {} joints; {why}",
            joints.len()
        ))),
    }
}

fn joint_at(s: &Sketch, id: &str) -> Result<DVec2, EditError> {
    s.joints
        .iter()
        .find(|j| j.id == id)
        .map(|j| DVec2::new(j.x, j.y))
        .ok_or_else(|| EditError::Missing {
            kind: "joint",
            id: id.into(),
        })
}

/// Adds a joint at `at`; returns its id.
pub fn add_joint(s: &mut Sketch, at: DVec2) -> String {
    let id = fresh_id("J", s.joints.iter().map(|j| j.id.as_str()));
    s.joints.push(SketchJoint {
        id: id.clone(),
        x: at.x,
        y: at.y,
        ground: false,
    });
    id
}

/// Moves joint `id` to `to`.
///
/// # Errors
/// When the sketch has no joint `id` or `to` is not finite.
pub fn move_joint(s: &mut Sketch, id: &str, to: DVec2) -> Result<(), EditError> {
    if !to.is_finite() {
        return Err(EditError::Invalid(format!(
            "joint `{id}`: position must be finite"
        )));
    }
    if super::points::move_point(s, id, to) {
        return Ok(());
    }
    let j = joint_mut(s, id)?;
    (j.x, j.y) = (to.x, to.y);
    Ok(())
}

/// Adds a binary link between joints `a` and `b`; returns its id. Refused for a joint with itself or
/// when the two are already linked.
///
/// # Errors
/// When a joint is missing, `a` and `b` are the same joint, or they are already on one link.
pub fn add_link(s: &mut Sketch, a: &str, b: &str) -> Result<String, EditError> {
    joint_at(s, a)?;
    joint_at(s, b)?;
    if a == b {
        return Err(EditError::Invalid(format!(
            "a link needs two different joints (both are `{a}`)"
        )));
    }
    if s.links
        .iter()
        .any(|l| l.joints.iter().any(|j| j == a) && l.joints.iter().any(|j| j == b))
    {
        return Err(EditError::Invalid(format!(
            "`{a}` and `{b}` are already on one link"
        )));
    }
    let id = fresh_id(
        "L",
        s.links
            .iter()
            .map(|l| l.id.as_str())
            .chain(s.sliders.iter().map(|x| x.id.as_str())),
    );
    s.links.push(SketchLink {
        id: id.clone(),
        joints: vec![a.into(), b.into()],
        ground: false,
        extensible: false,
    });
    Ok(id)
}

/// Makes joint `id` a ground pivot, or frees it.
///
/// # Errors
/// When the sketch has no joint `id`.
pub fn set_ground(s: &mut Sketch, id: &str, ground: bool) -> Result<(), EditError> {
    joint_mut(s, id)?.ground = ground;
    Ok(())
}

/// Turns binary link `id`, from joint P to joint Q, into a slider: Q slides along the line PQ, on what
/// P belongs to (the ground when P is a ground pivot, else another link at P). Drivers of the link
/// are dropped.
///
/// # Errors
/// When the sketch has no link `id` or it is not a binary link.
pub fn make_slider(s: &mut Sketch, id: &str) -> Result<String, EditError> {
    let (p, q) = &binary_joints(s, id, "only a binary link can become a slider")?;
    let (pp, qp) = (joint_at(s, p)?, joint_at(s, q)?);
    let p_ground = s.joints.iter().any(|j| &j.id == p && j.ground);
    let carrier = if p_ground {
        nbar_solver::format::GROUND.to_string()
    } else {
        s.links
            .iter()
            .find(|l| l.id != *id && l.joints.contains(p))
            .map(|l| l.id.clone())
            .ok_or_else(|| {
                EditError::Invalid(format!(
                    "joint `{p}` of link `{id}` is neither ground nor on another link, so the slider would have no line to run on"
                ))
            })?
    };
    let d = qp - pp;
    let slider_id = fresh_id(
        "S",
        s.links
            .iter()
            .map(|l| l.id.as_str())
            .chain(s.sliders.iter().map(|x| x.id.as_str())),
    );
    s.links.retain(|l| l.id != *id);
    s.drivers.retain(|d| d.link() != Some(id));
    s.sliders.push(SketchSlider {
        id: slider_id.clone(),
        joint: q.clone(),
        on: carrier,
        through: nbar_solver::format::LinePoint::Joint(p.clone()),
        toward: None,
        angle_deg: Some(d.y.atan2(d.x).to_degrees()),
        block: None,
    });
    Ok(slider_id)
}

/// Merges three joints into one rigid plate: a link over all three, replacing the links between
/// any two of them. Returns the plate's id.
///
/// # Errors
/// When a joint is missing, two are the same, or the three are on one line.
pub fn make_plate(s: &mut Sketch, joints: [&str; 3]) -> Result<String, EditError> {
    for j in joints {
        joint_at(s, j)?;
    }
    if joints[0] == joints[1] || joints[1] == joints[2] || joints[0] == joints[2] {
        return Err(EditError::Invalid("a plate needs three different joints".into()));
    }
    let (a, b, c) = (
        joint_at(s, joints[0])?,
        joint_at(s, joints[1])?,
        joint_at(s, joints[2])?,
    );
    if (b - a).perp_dot(c - a).abs() <= 1e-12 * (b - a).length_squared().max((c - a).length_squared()) {
        return Err(EditError::Invalid(format!(
            "joints `{}`, `{}` and `{}` are on one line; a plate needs a triangle",
            joints[0], joints[1], joints[2]
        )));
    }
    let inside = |l: &SketchLink| l.joints.iter().all(|j| joints.contains(&j.as_str()));
    let removed: Vec<String> = s
        .links
        .iter()
        .filter(|l| inside(l))
        .map(|l| l.id.clone())
        .collect();
    s.links.retain(|l| !inside(l));
    s.drivers
        .retain(|d| !d.link().is_some_and(|l| removed.iter().any(|r| r == l)));
    let id = fresh_id(
        "P",
        s.links
            .iter()
            .map(|l| l.id.as_str())
            .chain(s.sliders.iter().map(|x| x.id.as_str())),
    );
    s.links.push(SketchLink {
        id: id.clone(),
        joints: joints.iter().map(|j| j.to_string()).collect(),
        ground: false,
        extensible: false,
    });
    Ok(id)
}

/// Deletes an item and what depends on it: a joint takes its binary links, its sliders and their
/// drivers with it (plates lose the joint, and become binary links or vanish).
///
/// # Errors
/// When the sketch has no such item.
pub fn delete(s: &mut Sketch, item: &Item) -> Result<(), EditError> {
    match item {
        Item::Joint(id) => {
            joint_at(s, id)?;
            s.joints.retain(|j| j.id != *id);
            for l in &mut s.links {
                l.joints.retain(|j| j != id);
            }
            s.links.retain(|l| l.joints.len() >= 2);
            s.sliders.retain(|x| {
                x.joint != *id && x.through.joint() != Some(id.as_str()) && x.toward.as_ref() != Some(id)
            });
            prune_drivers(s);
        }
        Item::Link(id) => {
            link_mut(s, id)?;
            s.links.retain(|l| l.id != *id);
            s.sliders.retain(|x| x.on != *id);
            prune_drivers(s);
        }
        Item::Slider(id) => {
            if !s.sliders.iter().any(|x| x.id == *id) {
                return Err(EditError::Missing {
                    kind: "slider",
                    id: id.clone(),
                });
            }
            s.sliders.retain(|x| x.id != *id);
            prune_drivers(s);
        }
    }
    Ok(())
}

/// Drops drivers whose link, slider or joints are gone, and points whose link is.
fn prune_drivers(s: &mut Sketch) {
    // Points of links that are gone go with them.
    let kept: Vec<String> = s.links.iter().map(|l| l.id.clone()).collect();
    s.points
        .retain(|p| p.on == nbar_solver::format::GROUND || kept.contains(&p.on));
    let links: Vec<(String, Vec<String>)> =
        s.links.iter().map(|l| (l.id.clone(), l.joints.clone())).collect();
    let sliders: Vec<String> = s.sliders.iter().map(|x| x.id.clone()).collect();
    let joints: Vec<String> = s.joints.iter().map(|j| j.id.clone()).collect();
    s.ends.retain(|e| joints.contains(&e.joint));
    let links_now: Vec<String> = s.links.iter().map(|l| l.id.clone()).collect();
    (s.sliders.iter_mut()).for_each(|x| x.block = x.block.take().filter(|b| links_now.contains(b)));
    let has = |list: &[String], id: &str| list.iter().any(|x| x == id);
    s.drivers.retain(|d| match d {
        _ if d.end().is_some() => d.end().is_some_and(|j| has(&joints, j)),
        DriverSpec::Angle {
            of: AngleOf::Link { link, about, toward },
            ..
        } => links.iter().any(|(l, js)| {
            l == link
                && about.as_ref().is_none_or(|a| js.contains(a))
                && toward.as_ref().is_none_or(|t| js.contains(t))
        }),
        DriverSpec::Length {
            of: LengthOf::Slider(id),
            ..
        } => has(&sliders, id),
        DriverSpec::Length {
            of: LengthOf::Link(id),
            ..
        } => has(&links_now, id),
        _ => false,
    });
}

/// The ends of binary link `id` as (fixed joint, moving joint, fixed position, moving position):
/// the second joint moves, or the first when the second is a ground pivot.
fn link_ends(s: &Sketch, id: &str) -> Result<(String, String, DVec2, DVec2), EditError> {
    let (a, b) = binary_joints(s, id, "move the joints of a plate to change its shape")?;
    let b_ground = s.joints.iter().any(|j| j.id == b && j.ground);
    let (fixed, moving) = if b_ground { (b, a) } else { (a, b) };
    let (pf, pm) = (joint_at(s, &fixed)?, joint_at(s, &moving)?);
    Ok((fixed, moving, pf, pm))
}

/// Sets the length of binary link `id` by moving its second joint (its first when the second is a
/// ground pivot) along the link's line; the other links at that joint change length with it.
///
/// # Errors
/// When the sketch has no binary link `id`, or the length is not positive and finite.
pub fn set_link_length(s: &mut Sketch, id: &str, length: f64) -> Result<(), EditError> {
    if !(length.is_finite() && length > 0.0) {
        return Err(EditError::Invalid(format!(
            "link `{id}`: length must be a positive number, not {length}"
        )));
    }
    let (_, moving, pf, pm) = link_ends(s, id)?;
    let dir = (pm - pf).try_normalize().unwrap_or(DVec2::X);
    move_joint(s, &moving, pf + dir * length)
}

/// The sketched angle of binary link `id` in degrees, from its fixed end to its moving end (as
/// [`set_link_angle`] turns it), in (−180°, 180°].
///
/// # Errors
/// When the sketch has no binary link `id`.
pub fn link_angle(s: &Sketch, id: &str) -> Result<f64, EditError> {
    let (_, _, pf, pm) = link_ends(s, id)?;
    let d = pm - pf;
    Ok(d.y.atan2(d.x).to_degrees())
}

/// Sets the angle of binary link `id` (degrees from +x, counter-clockwise) by turning its moving
/// end (the one [`set_link_length`] moves) about the fixed end, keeping the length.
///
/// # Errors
/// When the sketch has no binary link `id`, or the angle is not finite.
pub fn set_link_angle(s: &mut Sketch, id: &str, degrees: f64) -> Result<(), EditError> {
    if !degrees.is_finite() {
        return Err(EditError::Invalid(format!(
            "link `{id}`: the angle must be a number, not {degrees}"
        )));
    }
    let (_, moving, pf, pm) = link_ends(s, id)?;
    let r = (pm - pf).length();
    let (sin, cos) = degrees.to_radians().sin_cos();
    move_joint(s, &moving, pf + DVec2::new(cos, sin) * r)
}

/// The drivers in effect: the sketch's own, or the paper's defaults when it lists none.
pub fn effective_drivers(s: &Sketch) -> Vec<DriverSpec> {
    if !s.drivers.is_empty() {
        return s.drivers.clone();
    }
    s.with_default_drivers().map(|d| d.drivers).unwrap_or_default()
}

/// What a driver of the sketch acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Driven<'a> {
    /// A link's angle, by link id.
    Link(&'a str),
    /// A slider's travel, by slider id.
    Slider(&'a str),
}

/// Sets the driver of a link or slider (or stops driving it, with `None`): the driver list becomes
/// explicit, starting from the drivers in effect.
///
/// # Errors
/// When the sketch has no such link or slider.
pub fn set_driver(s: &mut Sketch, driven: Driven<'_>, driver: Option<DriverSpec>) -> Result<(), EditError> {
    let (kind, id, exists) = match driven {
        Driven::Link(id) => ("link", id, s.links.iter().any(|l| l.id == id)),
        Driven::Slider(id) => ("slider", id, s.sliders.iter().any(|x| x.id == id)),
    };
    if !exists {
        return Err(EditError::Missing { kind, id: id.into() });
    }
    let mut drivers = effective_drivers(s);
    drivers.retain(|d| match driven {
        Driven::Link(id) => d.link() != Some(id),
        Driven::Slider(id) => d.slider() != Some(id),
    });
    if let Some(d) = driver {
        drivers.push(d);
    }
    s.drivers = drivers;
    Ok(())
}

/// Makes binary link `id` extensible (its length unknown) or rigid.
///
/// # Errors
/// When the sketch has no link `id`, or a plate is made extensible.
pub fn set_extensible(s: &mut Sketch, id: &str, extensible: bool) -> Result<(), EditError> {
    if extensible {
        binary_joints(s, id, "only a binary link can be extensible")?;
    }
    link_mut(s, id)?.extensible = extensible;
    Ok(())
}

/// A slider's length driver: s = s₀ + v t.
pub fn slider_driver(id: &str, v: f64) -> DriverSpec {
    DriverSpec::slider_travel(id, v)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use nbar_solver::Mechanism;

    fn four_bar_by_edits() -> Sketch {
        let mut s = Document::empty().sketch;
        let o2 = add_joint(&mut s, DVec2::new(0.0, 0.0));
        let a = add_joint(&mut s, DVec2::new(2.0, 0.0));
        let b = add_joint(&mut s, DVec2::new(0.0, 45f64.sqrt()));
        let o4 = add_joint(&mut s, DVec2::new(6.0, 0.0));
        add_link(&mut s, &o2, &a).unwrap();
        add_link(&mut s, &a, &b).unwrap();
        add_link(&mut s, &b, &o4).unwrap();
        set_ground(&mut s, &o2, true).unwrap();
        set_ground(&mut s, &o4, true).unwrap();
        s
    }

    #[test]
    fn edits_build_a_four_bar_that_solves_with_the_default_driver() {
        let s = four_bar_by_edits();
        let m = Mechanism::from_sketch(&s).unwrap();
        assert_eq!(m.system().drivers.len(), 1);
        let d = &effective_drivers(&s)[0];
        assert_eq!((d.link(), d.about_toward().0), (Some("L1"), Some("J1")));
        let st = m.initial_state().unwrap();
        let [p, v, a] = m.plan().residuals(m.system(), &st);
        assert!(p < 1e-12 && v < 1e-12 && a < 1e-12);
    }

    #[test]
    fn undo_redo_and_merged_drags() {
        let mut doc = Document::new(four_bar_by_edits(), None);
        let start = doc.sketch.clone();
        for k in 0..10 {
            doc.edit("move J2", Some("drag J2"), |s| {
                move_joint(s, "J2", DVec2::new(2.0 + 0.01 * k as f64, 0.1))
            })
            .unwrap();
        }
        doc.end_merge();
        assert_eq!(doc.undo_label(), Some("move J2"));
        assert!(doc.undo());
        assert_eq!(doc.sketch, start, "a drag undoes in one step");
        assert!(!doc.undo(), "nothing before the first edit");
        assert!(doc.redo());
        assert_eq!(doc.sketch.joints[1].x, 2.09);
        // A refused edit changes nothing and records nothing.
        let before = doc.sketch.clone();
        assert!(
            doc.edit("link", None, |s| add_link(s, "J1", "J1").map(|_| ()))
                .is_err()
        );
        assert_eq!(doc.sketch, before);
        assert_eq!(doc.redo_label(), None);
    }

    #[test]
    fn slider_from_a_link_at_a_ground_pivot() {
        let mut s = Document::empty().sketch;
        let o = add_joint(&mut s, DVec2::ZERO);
        let a = add_joint(&mut s, DVec2::new(2.0, 0.0));
        let b = add_joint(&mut s, DVec2::new(8.0, 1.0));
        let p = add_joint(&mut s, DVec2::new(0.0, 1.0));
        set_ground(&mut s, &o, true).unwrap();
        set_ground(&mut s, &p, true).unwrap();
        add_link(&mut s, &o, &a).unwrap();
        add_link(&mut s, &a, &b).unwrap();
        let rail = add_link(&mut s, &p, &b).unwrap();
        let id = make_slider(&mut s, &rail).unwrap();
        let x = &s.sliders[0];
        assert_eq!(
            (x.id.as_str(), x.on.as_str(), x.joint.as_str()),
            (id.as_str(), "ground", "J3")
        );
        assert!(x.angle_deg.unwrap().abs() < 1e-12);
        let m = Mechanism::from_sketch(&s).unwrap();
        m.initial_state().unwrap();
    }

    #[test]
    fn plate_replaces_links_inside_and_delete_cascades() {
        let mut s = four_bar_by_edits();
        let c = add_joint(&mut s, DVec2::new(3.0, 5.0));
        add_link(&mut s, "J2", &c).unwrap();
        add_link(&mut s, "J3", &c).unwrap();
        let p = make_plate(&mut s, ["J2", "J3", &c]).unwrap();
        assert!(s.links.iter().all(|l| l.id == p || l.joints.len() == 2));
        assert_eq!(s.links.iter().filter(|l| l.joints.contains(&c)).count(), 1);
        Mechanism::from_sketch(&s).unwrap().initial_state().unwrap();
        assert!(make_plate(&mut s, ["J1", "J2", "J1"]).is_err());
        delete(&mut s, &Item::Joint("J2".into())).unwrap();
        assert!(s.links.iter().all(|l| !l.joints.contains(&"J2".to_string())));
        assert!(s.drivers.is_empty());
        assert_eq!(
            delete(&mut s, &Item::Link("nope".into())),
            Err(EditError::Missing {
                kind: "link",
                id: "nope".into()
            })
        );
    }

    #[test]
    fn link_length_moves_the_free_end() {
        let mut s = four_bar_by_edits();
        set_link_length(&mut s, "L1", 2.5).unwrap();
        let j = &s.joints[1];
        assert!((j.x - 2.5).abs() < 1e-15 && j.y.abs() < 1e-15);
        assert!(set_link_length(&mut s, "L1", f64::NAN).is_err());
        assert!(set_link_length(&mut s, "L1", -1.0).is_err());
    }

    #[test]
    fn link_angle_turns_the_free_end_and_keeps_the_length() {
        let mut s = four_bar_by_edits();
        let before = |s: &Sketch| {
            let (a, b) = (&s.joints[0], &s.joints[1]);
            (b.x - a.x).hypot(b.y - a.y)
        };
        let r = before(&s);
        assert!(link_angle(&s, "L1").unwrap().abs() < 1e-12);
        set_link_angle(&mut s, "L1", 90.0).unwrap();
        let (a, b) = (&s.joints[0], &s.joints[1]);
        assert!((b.x - a.x).abs() < 1e-12 && (b.y - a.y - r).abs() < 1e-12);
        assert!((link_angle(&s, "L1").unwrap() - 90.0).abs() < 1e-12);
        assert!((before(&s) - r).abs() < 1e-12);
        assert!(set_link_angle(&mut s, "L1", f64::INFINITY).is_err());
        assert!(matches!(
            set_link_angle(&mut s, "nope", 10.0),
            Err(EditError::Missing { kind: "link", .. })
        ));
    }

    #[test]
    fn explicit_drivers_start_from_the_defaults() {
        let mut s = four_bar_by_edits();
        set_driver(
            &mut s,
            Driven::Link("L1"),
            Some(DriverSpec::angle("L1", "J1", 2.0)),
        )
        .unwrap();
        assert_eq!(s.drivers.len(), 1);
        assert_eq!(s.drivers[0].law().rate, Some(2.0));
        set_driver(&mut s, Driven::Link("L1"), None).unwrap();
        assert!(s.drivers.is_empty());
    }
}
