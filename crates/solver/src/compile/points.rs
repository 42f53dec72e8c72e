//! The sketch's points made joints before it compiles: each point of a link (a coupler point) a
//! joint of its link or of the ground, each slider line given by coordinates a joint `<slider>.line`
//! on its carrier, each end's base given by coordinates a ground joint `<end>.base`.

use crate::error::ModelError;
use crate::format::GROUND;
use crate::format::{LinePoint, Sketch, SketchJoint, check_number, end_base_name, line_point_name};

impl Sketch {
    /// The sketch with its points of links and every slider line given by a point (`"through": [x,
    /// y]`) made joints: each point a joint of its link (or of the ground); each line point a new
    /// joint `<slider>.line` there, on the ground or added to the carrier link (which carries it
    /// rigidly), which the slider's line then passes through. `None` when there is neither.
    pub(super) fn with_points(&self) -> Result<Option<Sketch>, ModelError> {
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
            if p.on != GROUND {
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
                ground: p.on == GROUND,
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
                ground: s.on == GROUND,
            });
            s.through = LinePoint::Joint(id);
        }
        Ok(Some(out))
    }
}
