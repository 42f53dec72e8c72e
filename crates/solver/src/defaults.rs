//! The paper's default drivers (§3.1.2) for a sketch that lists none, chosen from its compiled loop
//! system and the solve plan's order.

use crate::error::ModelError;
use crate::format::{DriverSpec, Sketch, SketchLink, driver_numbers};
use crate::system::{Angle, Driver, DriverTarget, LoopSystem, Role, VarKind};

impl Sketch {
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
        if !self.drivers.is_empty() {
            return Ok(self.clone());
        }
        self.defaulted().map(|(sketch, _)| sketch)
    }

    /// The sketch with its drivers (its own, else the defaults of [`Sketch::with_default_drivers`])
    /// and its loop system, compiled once: the defaults are chosen on the system compiled without
    /// drivers, which then takes them in place — each default drives its link's angle about the
    /// link's first joint, so the link's vectors are those of the undriven system — unless a
    /// default turns about another joint of its link (a ground pivot listed later), which changes
    /// the link's centre: that sketch is compiled again. (Tested equal to compiling the sketch with
    /// its defaults on every example and on random mechanisms.)
    ///
    /// # Errors
    /// When the sketch does not compile (see [`Sketch::compile`]).
    pub(crate) fn defaulted(&self) -> Result<(Sketch, LoopSystem), ModelError> {
        let mut sketch = self.clone();
        if !sketch.drivers.is_empty() {
            let system = sketch.compile_as_is()?;
            return Ok((sketch, system));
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
        let var_of_link = |link: &str| link_of_angle.iter().position(|l| *l == Some(link));
        // Whether each default turns about its link's first joint (the undriven system's centre).
        let mut in_place = true;
        let mut driven_vars = Vec::with_capacity(driven.len());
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
            let first = link_by_id.get(link.as_str()).and_then(|l| l.joints.first());
            in_place &= first == Some(&about);
            driven_vars.push(var_of_link(&link));
            drivers.push(DriverSpec::angle(&link, &about, 1.0));
        }
        sketch.drivers = drivers;
        if !in_place || driven_vars.iter().any(Option::is_none) {
            let system = sketch.compile_as_is()?;
            return Ok((sketch, system));
        }
        drive_in_place(&mut system, &sketch.drivers, &driven_vars)?;
        Ok((sketch, system))
    }
}

/// Gives each of `drivers` (angle drivers at their defaults) its angle variable `vars[d]` in
/// `system`, as compiling the sketch with them would: the variable driven, and the driver's law
/// from its numbers with the variable's sketched angle as its start.
fn drive_in_place(
    system: &mut LoopSystem,
    drivers: &[DriverSpec],
    vars: &[Option<usize>],
) -> Result<(), ModelError> {
    for (d, (spec, var)) in drivers.iter().zip(vars).enumerate() {
        let Some(var) = *var else { continue };
        let label = spec.label(d);
        let seed = system.angles[var].seed;
        let (value, rate, accel) = driver_numbers(spec, &label, seed)?;
        system.angles[var].kind = VarKind::Driven(crate::system::DriverId(d));
        system.drivers.push(Driver {
            name: label,
            target: DriverTarget::Angle(crate::system::AngleVar(var)),
            value,
            rate,
            accel,
            path: None,
        });
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::format::{MechanismFile, Sketch};

    /// Compiling once — the defaults given to the system compiled without drivers — is compiling
    /// the sketch with its defaults, on every shipped sketch with its drivers taken away, each also
    /// with its links' joints listed the other way round (a ground pivot listed second takes the
    /// other path: compiled again).
    #[test]
    fn compiled_once_is_compiled_with_the_defaults() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/examples");
        let (mut in_place, mut again) = (0, 0);
        for entry in std::fs::read_dir(dir).unwrap() {
            let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
            let Ok(MechanismFile::Sketch(mut sketch)) = MechanismFile::from_json(&text) else {
                continue;
            };
            sketch.drivers.clear();
            let mut reversed: Sketch = sketch.clone();
            for l in &mut reversed.links {
                l.joints.reverse();
            }
            for s in [sketch, reversed] {
                let Ok((defaulted, system)) = s.defaulted() else {
                    assert!(s.with_default_drivers().and_then(|d| d.compile_as_is()).is_err());
                    continue;
                };
                let twice = s.with_default_drivers().unwrap();
                assert_eq!(defaulted, twice, "{:?}", s.name);
                assert_eq!(system, twice.compile_as_is().unwrap(), "{:?}", s.name);
                let first_joints = (defaulted.drivers.iter()).all(|d| {
                    s.links.iter().any(|l| {
                        Some(l.id.as_str()) == d.link()
                            && l.joints.first().map(String::as_str) == d.about_toward().0
                    })
                });
                if first_joints { in_place += 1 } else { again += 1 }
            }
        }
        assert!(
            in_place >= 10 && again >= 3,
            "{in_place} in place, {again} compiled again"
        );
    }
}
