//! The sketch compiler's drivers stage: what each driver drives (an end, a link's angle about and
//! toward two of its joints, a slider's or extensible link's length), and each driver given its
//! variable and its numbers once that variable exists.

use super::{AngleDriven, Compiler};
use crate::error::ModelError;
use crate::format::{AngleOf, DriverSpec, LengthOf, driver_numbers};
use crate::system::{Driver, DriverTarget};

impl Compiler<'_> {
    /// What each driver drives: an end, a link's angle (its centre and reference edge), or a
    /// slider's or extensible link's length; each checked against its kind.
    pub(super) fn drivers(&mut self) -> Result<(), ModelError> {
        for (d, spec) in self.sketch.drivers.iter().enumerate() {
            let label = spec.label(d);
            let bad = |message: &str| ModelError::BadDriver {
                driver: label.clone(),
                message: message.into(),
            };
            if spec.vector().is_some() {
                return Err(bad(
                    "`vector` belongs to the loop form; in a sketch name a `link` or `slider`",
                ));
            }
            if let Some(end) = spec.end() {
                let joint = self.find_joint(end, format!("driver `{label}`"))?;
                if self.joints[joint].ground {
                    return Err(bad(&format!(
                        "`{end}` is a ground joint: it cannot be a free end"
                    )));
                }
                self.end_drivers.push((d, joint));
                continue;
            }
            match spec {
                DriverSpec::Angle {
                    of: AngleOf::Link { link, about, toward },
                    ..
                } => self.angle_driver(d, (link, about.as_deref(), toward.as_deref()), &label)?,
                DriverSpec::Length { of, .. } => self.length_driver(d, of, &label)?,
                // Ends and vectors were dealt with above; a path always moves one of them.
                _ => return Err(bad("a line or circle driver moves a free end: name its `end`")),
            }
        }
        Ok(())
    }

    /// An angle driver: its link (a moving one), and the joints its angle is measured about and
    /// toward (by default the link's first joint and the next).
    pub(super) fn angle_driver(
        &mut self,
        d: usize,
        (link_id, about, toward): (&str, Option<&str>, Option<&str>),
        label: &str,
    ) -> Result<(), ModelError> {
        let bad = |message: String| ModelError::BadDriver {
            driver: label.into(),
            message,
        };
        let Some(&li) = self.link_index.get(link_id) else {
            return Err(ModelError::UnknownId {
                kind: "link",
                id: link_id.into(),
                referrer: format!("driver `{label}`"),
            });
        };
        if self.sketch.links[li].ground {
            return Err(bad(format!(
                "link `{link_id}` is the ground and cannot be driven"
            )));
        }
        if self.ground_link[li] {
            return Err(bad(format!(
                "link `{link_id}` joins only ground joints, so it is part of the ground and cannot be driven"
            )));
        }
        let js = &self.link_joints[li];
        let joint_on_link = |id: Option<&str>, field: &str| -> Result<Option<usize>, ModelError> {
            match id {
                None => Ok(None),
                Some(id) => {
                    let k = self.find_joint(id, format!("driver `{label}`"))?;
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
        let about = joint_on_link(about, "about")?.unwrap_or(js[0]);
        let toward = joint_on_link(toward, "toward")?
            .unwrap_or_else(|| js.iter().copied().find(|&k| k != about).unwrap_or(about));
        if toward == about {
            return Err(bad("`about` and `toward` must be different joints".into()));
        }
        let driven = AngleDriven {
            driver: d,
            about,
            toward,
        };
        if self.angle_driver_of.insert(li, driven).is_some() {
            return Err(bad(format!("link `{link_id}` has two angle drivers")));
        }
        Ok(())
    }

    /// A length driver: a slider or an extensible link, driven once.
    pub(super) fn length_driver(&mut self, d: usize, of: &LengthOf, label: &str) -> Result<(), ModelError> {
        let bad = |message: String| ModelError::BadDriver {
            driver: label.into(),
            message,
        };
        let unknown = |kind: &'static str, id: &str| ModelError::UnknownId {
            kind,
            id: id.into(),
            referrer: format!("driver `{label}`"),
        };
        let target = match of {
            LengthOf::Slider(s) => {
                if !self.slider_ids.contains(s.as_str()) {
                    return Err(unknown("slider", s));
                }
                s.clone()
            }
            LengthOf::Link(l) => match self.link_index.get(l.as_str()).map(|&k| &self.sketch.links[k]) {
                None => return Err(unknown("link", l)),
                Some(x) if !x.extensible => {
                    return Err(bad(format!(
                        "link `{l}` has a fixed length; mark it `\"extensible\": true` to drive its length"
                    )));
                }
                Some(_) => l.clone(),
            },
            // Ends and vectors were dealt with by the caller.
            LengthOf::End(x) | LengthOf::Vector(x) => {
                return Err(bad(format!("`{x}` is not a slider or link of the sketch")));
            }
        };
        if self.length_driver_of.insert(target.clone(), d).is_some() {
            return Err(bad(format!("`{target}` has two length drivers")));
        }
        Ok(())
    }

    /// Gives driver `d` its variable `target`, its numbers checked and its initial value `seed`
    /// unless the file gives one.
    pub(super) fn drive(&mut self, d: usize, target: DriverTarget, seed: f64) -> Result<(), ModelError> {
        let spec = &self.sketch.drivers[d];
        let (value, rate, accel) = driver_numbers(spec, &spec.label(d), seed)?;
        self.drivers[d] = Some(Driver {
            name: spec.label(d),
            target,
            value,
            rate,
            accel,
            path: None,
        });
        Ok(())
    }
}
