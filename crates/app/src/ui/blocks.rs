//! Prismatic pairs between two bodies in a sketch: making a link at a slider's joint the slider's
//! block (it then translates along the carrier, keeping the carrier's angle) or a free pin again.

use nbar_solver::Sketch;

use super::document::{EditError, effective_drivers};

/// The links that could be slider `id`'s block: those at its joint other than its carrier.
pub fn candidates(s: &Sketch, id: &str) -> Vec<String> {
    let Some(sl) = s.sliders.iter().find(|x| x.id == id) else {
        return Vec::new();
    };
    (s.links.iter())
        .filter(|l| !l.ground && !l.extensible && l.id != sl.on && l.joints.contains(&sl.joint))
        .map(|l| l.id.clone())
        .collect()
}

/// Makes link `block` slider `id`'s block, or (with `None`) leaves the slider's joint a free pin; a
/// block's angle driver goes (its angle is its carrier's).
///
/// # Errors
/// When the sketch has no slider `id`, or `block` is not one of its [`candidates`].
pub fn set_block(s: &mut Sketch, id: &str, block: Option<&str>) -> Result<(), EditError> {
    if !s.sliders.iter().any(|x| x.id == id) {
        return Err(EditError::Missing {
            kind: "slider",
            id: id.into(),
        });
    }
    if let Some(b) = block {
        if !candidates(s, id).iter().any(|c| c == b) {
            return Err(EditError::Missing {
                kind: "link at the slider's joint",
                id: b.into(),
            });
        }
        let mut drivers = effective_drivers(s);
        drivers.retain(|d| d.link() != Some(b) || d.kind() != nbar_solver::format::DriverKind::Angle);
        s.drivers = drivers;
    }
    for sl in s.sliders.iter_mut() {
        if sl.id == id {
            sl.block = block.map(str::to_string);
        } else if block.is_some() && sl.block.as_deref() == block {
            sl.block = None;
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_link_at_the_sliders_joint_becomes_its_block_and_back() {
        let mut s: Sketch =
            serde_json::from_str(include_str!("../../../../assets/examples/scotch-yoke.json")).unwrap();
        assert_eq!(candidates(&s, "guide"), ["yoke"]);
        set_block(&mut s, "guide", None).unwrap();
        assert_eq!(s.sliders[0].block, None);
        assert!(set_block(&mut s, "guide", Some("crank")).is_err());
        set_block(&mut s, "guide", Some("yoke")).unwrap();
        assert_eq!(s.sliders[0].block.as_deref(), Some("yoke"));
        assert!(nbar_solver::Mechanism::from_sketch(&s).is_ok());
    }
}
