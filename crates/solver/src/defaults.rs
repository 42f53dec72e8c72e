//! The paper's default drivers (§3.1.2) for a sketch that lists none, chosen from its compiled loop
//! system and the solve plan's order.

use crate::error::ModelError;
use crate::format::{DriverSpec, Sketch, SketchLink};
use crate::system::{Angle, LoopSystem, Role};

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
}
