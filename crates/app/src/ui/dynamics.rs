//! The sketch's dynamics as the sketcher edits it: a link's mass, centre of mass and inertia, a
//! force at a joint, a torque on a link, springs between joints, gravity. Each is an edit of the
//! file's `dynamics` (created when first needed, dropped when it holds nothing).

use nbar_solver::Sketch;
use nbar_solver::forces::{Attachment, Dynamics, LoadSpec, MassSpec, SpringSpec};

use super::document::EditError;

/// Standard gravity, straight down, in m/s² (the sketch's lengths taken as metres).
pub const GRAVITY: [f64; 2] = [0.0, -9.81];

fn dynamics(s: &mut Sketch) -> &mut Dynamics {
    s.dynamics.get_or_insert_with(Dynamics::default)
}

/// Drops the dynamics when it holds nothing.
fn tidy(s: &mut Sketch) {
    if s.dynamics.as_ref().is_some_and(|d| *d == Dynamics::default()) {
        s.dynamics = None;
    }
}

/// Link `link`'s mass in the sketch (0 when massless).
pub fn mass_of(s: &Sketch, link: &str) -> f64 {
    (s.dynamics.iter().flat_map(|d| &d.masses))
        .find(|m| m.link == link)
        .map_or(0.0, |m| m.mass)
}

/// The force at joint `joint` (zero when none).
pub fn load_at(s: &Sketch, joint: &str) -> [f64; 2] {
    (s.dynamics.iter().flat_map(|d| &d.loads))
        .find(|l| l.joint.as_deref() == Some(joint) && l.torque.is_none())
        .and_then(|l| l.force)
        .unwrap_or([0.0, 0.0])
}

/// Link `link`'s mass properties in the sketch, if it has a mass.
pub fn mass_spec<'a>(s: &'a Sketch, link: &str) -> Option<&'a MassSpec> {
    (s.dynamics.iter().flat_map(|d| &d.masses)).find(|m| m.link == link)
}

/// The torque on link `link` (zero when none).
pub fn torque_on(s: &Sketch, link: &str) -> f64 {
    (s.dynamics.iter().flat_map(|d| &d.loads))
        .find(|l| l.link.as_deref() == Some(link) && l.torque.is_some())
        .and_then(|l| l.torque)
        .unwrap_or(0.0)
}

/// The springs with an end at joint `joint`.
pub fn springs_at<'a>(s: &'a Sketch, joint: &'a str) -> impl Iterator<Item = &'a SpringSpec> + 'a {
    (s.dynamics.iter().flat_map(|d| &d.springs))
        .filter(move |sp| sp.from.joint() == Some(joint) || sp.to.joint() == Some(joint))
}

/// Sets link `link`'s mass (0: massless), keeping its centre of mass and inertia if given.
///
/// # Errors
/// When the sketch has no such rigid link, or the mass is negative or not finite.
pub fn set_mass(s: &mut Sketch, link: &str, mass: f64) -> Result<(), EditError> {
    if !s.links.iter().any(|l| l.id == link && !l.ground && !l.extensible) {
        return Err(EditError::Missing {
            kind: "rigid link",
            id: link.into(),
        });
    }
    if !(mass >= 0.0 && mass.is_finite()) {
        return Err(EditError::Invalid(format!(
            "link `{link}`: a mass must be a number ≥ 0"
        )));
    }
    let d = dynamics(s);
    let (com, inertia) = (d.masses.iter())
        .find(|m| m.link == link)
        .map_or((None, None), |m| (m.com, m.inertia));
    d.masses.retain(|m| m.link != link);
    if mass > 0.0 {
        d.masses.push(MassSpec {
            link: link.into(),
            mass,
            com,
            inertia,
        });
    }
    tidy(s);
    Ok(())
}

/// Sets link `link`'s centre of mass (where it is in the sketch) and moment of inertia about it
/// (`None`: the default, the joints' centroid and a bar's or plate's).
///
/// # Errors
/// When the link has no mass yet, or a value is not finite (an inertia negative).
pub fn set_mass_properties(
    s: &mut Sketch,
    link: &str,
    com: Option<[f64; 2]>,
    inertia: Option<f64>,
) -> Result<(), EditError> {
    let bad = com.is_some_and(|c| !c.iter().all(|x| x.is_finite()))
        || inertia.is_some_and(|i| !(i >= 0.0 && i.is_finite()));
    if bad {
        return Err(EditError::Invalid(format!(
            "link `{link}`: a centre of mass must be finite and an inertia a number ≥ 0"
        )));
    }
    let m = (s.dynamics.iter_mut().flat_map(|d| &mut d.masses))
        .find(|m| m.link == link)
        .ok_or_else(|| EditError::Invalid(format!("link `{link}` has no mass: give it one first")))?;
    m.com = com;
    m.inertia = inertia;
    Ok(())
}

/// Sets the torque on link `link` (zero: none).
///
/// # Errors
/// When the sketch has no such rigid link, or the torque is not finite.
pub fn set_torque(s: &mut Sketch, link: &str, torque: f64) -> Result<(), EditError> {
    if !s.links.iter().any(|l| l.id == link && !l.ground && !l.extensible) {
        return Err(EditError::Missing {
            kind: "rigid link",
            id: link.into(),
        });
    }
    if !torque.is_finite() {
        return Err(EditError::Invalid(format!(
            "link `{link}`: a torque must be finite"
        )));
    }
    let d = dynamics(s);
    d.loads
        .retain(|l| !(l.link.as_deref() == Some(link) && l.torque.is_some()));
    if torque != 0.0 {
        d.loads.push(LoadSpec {
            link: Some(link.into()),
            torque: Some(torque),
            ..LoadSpec::default()
        });
    }
    tidy(s);
    Ok(())
}

/// Adds a spring between joints `from` and `to`, relaxed where they are (its free length their
/// distance in the sketch), of stiffness 1; returns its id (`k1`, `k2`, …).
///
/// # Errors
/// When either joint is not in the sketch, or they are one joint.
pub fn add_spring(s: &mut Sketch, from: &str, to: &str) -> Result<String, EditError> {
    let at = |id: &str| {
        s.joints
            .iter()
            .find(|j| j.id == id)
            .map(|j| glam::DVec2::new(j.x, j.y))
    };
    let (Some(a), Some(b)) = (at(from), at(to)) else {
        let id = if at(from).is_none() { from } else { to };
        return Err(EditError::Missing {
            kind: "joint",
            id: id.into(),
        });
    };
    if from == to {
        return Err(EditError::Invalid(format!("a spring from `{from}` to itself")));
    }
    let d = dynamics(s);
    let id = (1..)
        .map(|k| format!("k{k}"))
        .find(|id| !d.springs.iter().any(|sp| &sp.id == id))
        .unwrap_or_default();
    d.springs.push(SpringSpec {
        id: id.clone(),
        from: from.into(),
        to: to.into(),
        stiffness: 1.0,
        free_length: Some((b - a).length()),
    });
    Ok(id)
}

/// Sets spring `id`'s stiffness and free length, or removes it (`None`).
///
/// # Errors
/// When there is no such spring, or a value is bad (not finite; a free length negative).
pub fn set_spring(s: &mut Sketch, id: &str, values: Option<(f64, f64)>) -> Result<(), EditError> {
    let d = dynamics(s);
    let Some(k) = d.springs.iter().position(|sp| sp.id == id) else {
        return Err(EditError::Missing {
            kind: "spring",
            id: id.into(),
        });
    };
    match values {
        None => {
            d.springs.remove(k);
        }
        Some((stiffness, free)) if stiffness.is_finite() && free.is_finite() && free >= 0.0 => {
            d.springs[k].stiffness = stiffness;
            d.springs[k].free_length = Some(free);
        }
        Some(_) => {
            return Err(EditError::Invalid(format!(
                "spring `{id}`: a stiffness must be finite and a free length a number ≥ 0"
            )));
        }
    }
    tidy(s);
    Ok(())
}

/// Sets the force at joint `joint` (zero: none).
///
/// # Errors
/// When the sketch has no such joint, or a component is not finite.
pub fn set_load(s: &mut Sketch, joint: &str, force: [f64; 2]) -> Result<(), EditError> {
    if !s.joints.iter().any(|j| j.id == joint) {
        return Err(EditError::Missing {
            kind: "joint",
            id: joint.into(),
        });
    }
    if !force.iter().all(|x| x.is_finite()) {
        return Err(EditError::Invalid(format!(
            "joint `{joint}`: a force must be finite"
        )));
    }
    let d = dynamics(s);
    d.loads
        .retain(|l| !(l.joint.as_deref() == Some(joint) && l.torque.is_none()));
    if force != [0.0, 0.0] {
        d.loads.push(LoadSpec {
            id: None,
            joint: Some(joint.into()),
            force: Some(force),
            ..LoadSpec::default()
        });
    }
    tidy(s);
    Ok(())
}

/// Sets gravity (`None`: none).
pub fn set_gravity(s: &mut Sketch, gravity: Option<[f64; 2]>) {
    dynamics(s).gravity = gravity;
    tidy(s);
}

/// Drops the masses of links, and the loads, springs and dampers at joints, links and sliders,
/// that are gone.
pub fn prune(s: &mut Sketch) {
    let links: Vec<String> = s.links.iter().map(|l| l.id.clone()).collect();
    let joints: Vec<String> = s.joints.iter().map(|j| j.id.clone()).collect();
    let sliders: Vec<String> = s.sliders.iter().map(|k| k.id.clone()).collect();
    if let Some(d) = &mut s.dynamics {
        d.masses.retain(|m| links.contains(&m.link));
        d.loads.retain(|l| {
            l.joint.as_ref().is_none_or(|j| joints.contains(j))
                && l.link.as_ref().is_none_or(|k| links.contains(k))
        });
        let keeps = |a: &Attachment| match a {
            Attachment::Joint(j) => joints.contains(j),
            Attachment::Point { link, .. } => link == nbar_solver::format::GROUND || links.contains(link),
        };
        d.springs.retain(|sp| keeps(&sp.from) && keeps(&sp.to));
        d.dampers.retain(|dp| {
            dp.from.iter().chain(&dp.to).all(keeps)
                && (dp.links.iter().flatten()).all(|l| l == nbar_solver::format::GROUND || links.contains(l))
        });
        d.loads
            .retain(|l| l.slider.as_ref().is_none_or(|k| sliders.contains(k)));
    }
    tidy(s);
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn masses_loads_and_gravity_edit_the_dynamics_and_tidy_it() {
        let mut s = Sketch::default_four_bar();
        set_mass(&mut s, "L3", 2.0).unwrap();
        set_load(&mut s, "B", [0.0, -5.0]).unwrap();
        set_gravity(&mut s, Some(GRAVITY));
        assert_eq!(mass_of(&s, "L3"), 2.0);
        assert_eq!(load_at(&s, "B"), [0.0, -5.0]);
        let m = nbar_solver::Mechanism::from_sketch(&s).unwrap();
        assert!(m.force_plan(true).is_ok());
        assert!(set_mass(&mut s, "nope", 1.0).is_err() && set_mass(&mut s, "L3", -1.0).is_err());
        // A centre of mass and inertia typed are kept when the mass changes.
        set_mass_properties(&mut s, "L3", Some([1.0, 2.0]), Some(0.5)).unwrap();
        set_mass(&mut s, "L3", 3.0).unwrap();
        let spec = mass_spec(&s, "L3").unwrap();
        assert_eq!(
            (spec.mass, spec.com, spec.inertia),
            (3.0, Some([1.0, 2.0]), Some(0.5))
        );
        assert!(
            set_mass_properties(&mut s, "L2", None, Some(1.0)).is_err(),
            "no mass yet"
        );
        assert!(set_mass_properties(&mut s, "L3", None, Some(-1.0)).is_err());
        set_torque(&mut s, "L4", -2.0).unwrap();
        assert_eq!(torque_on(&s, "L4"), -2.0);
        let k = add_spring(&mut s, "O2", "B").unwrap();
        assert_eq!(k, "k1");
        assert_eq!(springs_at(&s, "B").count(), 1);
        set_spring(&mut s, &k, Some((40.0, 2.0))).unwrap();
        assert!(set_spring(&mut s, &k, Some((40.0, -2.0))).is_err());
        assert!(add_spring(&mut s, "B", "B").is_err() && add_spring(&mut s, "B", "Q").is_err());
        let m = nbar_solver::Mechanism::from_sketch(&s).unwrap();
        assert!(m.force_plan(true).is_ok());
        set_mass(&mut s, "L3", 0.0).unwrap();
        set_load(&mut s, "B", [0.0, 0.0]).unwrap();
        set_torque(&mut s, "L4", 0.0).unwrap();
        set_spring(&mut s, &k, None).unwrap();
        set_gravity(&mut s, None);
        assert_eq!(s.dynamics, None, "nothing left: no dynamics");
    }
}
