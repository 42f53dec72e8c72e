//! A loop system written back to a file: the loop form of any system (`LoopSystem::to_loop_file`),
//! and the driver spec of a system's driver, which both file forms write.

use glam::DVec2;
use serde_json::json;

use crate::format::GROUND;
use crate::format::{AngleOf, DriverSpec, Law, LengthOf, LoopFile, LoopSpec, LoopVector, Origin, PathOf};
use crate::system::{Angle, Driver, DriverTarget, JointId, Length, LoopSystem, Role, VarKind};

impl DriverSpec {
    /// The driver spec of a driver of a system, in either file form: its kind and numbers, with the
    /// path of a line or circle driver shifted by `offset` (the virtual vector's base in a sketch,
    /// zero in the loop form, whose paths are from the vector's tail); `radius` written for a circle
    /// when asked (the loop form). It drives `of`: a vector in the loop form, an end or link in a
    /// sketch (a path driver always moves an end or a vector).
    pub(crate) fn of_driver(d: &Driver, offset: DVec2, radius: bool, of: Target) -> DriverSpec {
        let angle = d.is_angle();
        let id = Some(d.name.clone());
        let law = Law {
            initial: Some(if angle { d.value.to_degrees() } else { d.value }),
            rate: Some(d.rate),
            accel: Some(d.accel),
        };
        let path_of = || match &of {
            Target::Vector(v) => PathOf::Vector(v.clone()),
            Target::End(e) | Target::Link(e) | Target::Slider(e) => PathOf::End(e.clone()),
        };
        match &d.path {
            Some(crate::system::EndPath::Line { start, dir }) => {
                let p = *start + offset;
                DriverSpec::Line {
                    id,
                    of: path_of(),
                    start: Some([p.x, p.y]),
                    angle_deg: dir.y.atan2(dir.x).to_degrees(),
                    law,
                }
            }
            Some(crate::system::EndPath::Circle { centre, radius: rho }) => {
                let c = *centre + offset;
                DriverSpec::Circle {
                    id,
                    of: path_of(),
                    centre: [c.x, c.y],
                    radius: radius.then_some(*rho),
                    law,
                }
            }
            Some(crate::system::EndPath::Points(spline)) => DriverSpec::Points {
                id,
                of: path_of(),
                points: (spline.points.iter())
                    .map(|p| [p.x + offset.x, p.y + offset.y])
                    .collect(),
                closed: spline.closed,
                law,
            },
            None if angle => DriverSpec::Angle {
                id,
                of: match of {
                    Target::Vector(v) => AngleOf::Vector(v),
                    Target::End(e) => AngleOf::End(e),
                    Target::Link(l) | Target::Slider(l) => AngleOf::Link {
                        link: l,
                        about: None,
                        toward: None,
                    },
                },
                law,
            },
            None => DriverSpec::Length {
                id,
                of: match of {
                    Target::Vector(v) => LengthOf::Vector(v),
                    Target::End(e) => LengthOf::End(e),
                    Target::Link(l) => LengthOf::Link(l),
                    Target::Slider(s) => LengthOf::Slider(s),
                },
                law,
            },
        }
    }
}

/// What a driver written back drives, by name: the caller knows which the system's driver is.
#[derive(Debug, Clone)]
pub(crate) enum Target {
    /// A loop-form vector.
    Vector(String),
    /// A sketch's free end.
    End(String),
    /// A sketch link (its angle, or an extensible link's length).
    Link(String),
    /// A sketch slider.
    Slider(String),
}

impl LoopSystem {
    /// Writes the system in loop form. Unknowns carry their seed as a guess, so that the same
    /// configuration is chosen when the file is read back.
    pub(crate) fn to_loop_file(&self) -> LoopFile {
        let deg = |x: f64| x.to_degrees();
        let joint_name = |j: Option<JointId>| j.and_then(|j| self.joints.get(j.0)).map(|j| j.name.clone());
        let vectors = self
            .vectors
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let r = match v.r {
                    Length::Fixed(r) => json!(r),
                    Length::Var(l) => match self.lengths[l].kind {
                        VarKind::Driven(_) => json!("driven"),
                        VarKind::Unknown => json!({ "unknown": self.lengths[l].seed }),
                    },
                };
                let theta_deg = match v.theta {
                    Angle::Fixed(t) => json!(deg(t)),
                    Angle::Var { var, offset } => {
                        let a = &self.angles[var];
                        if a.root.0 == k {
                            match a.kind {
                                VarKind::Driven(_) => json!("driven"),
                                VarKind::Unknown => json!({ "unknown": deg(a.seed) }),
                            }
                        } else {
                            json!({ "tie": self.vectors[a.root].name, "plus_deg": deg(offset) })
                        }
                    }
                };
                let (body, slider) = match &v.role {
                    Role::Ground => (Some(GROUND.to_string()), None),
                    Role::Link { link } | Role::Extensible { link } => (Some(link.clone()), None),
                    Role::Slider { slider, on } => (on.clone(), Some(slider.clone())),
                    Role::Virtual { .. } => (None, None),
                };
                LoopVector {
                    id: v.name.clone(),
                    from: joint_name(v.from),
                    to: joint_name(v.to),
                    body,
                    slider,
                    r,
                    theta_deg,
                    r#virtual: matches!(v.role, Role::Virtual { .. }),
                }
            })
            .collect();
        let loops = self
            .loops
            .iter()
            .map(|l| LoopSpec {
                id: l.name.clone(),
                terms: l
                    .terms
                    .iter()
                    .map(|t| {
                        format!(
                            "{}{}",
                            if t.sign < 0.0 { "-" } else { "+" },
                            self.vectors[t.vector].name
                        )
                    })
                    .collect(),
            })
            .collect();
        let drivers = self
            .drivers
            .iter()
            .map(|d| {
                let var = match d.target {
                    DriverTarget::Angle(a) => &self.angles[a],
                    DriverTarget::Length(l) | DriverTarget::Path { length: l, .. } => &self.lengths[l],
                };
                let vector = self.vectors[var.root].name.clone();
                DriverSpec::of_driver(d, DVec2::ZERO, true, Target::Vector(vector))
            })
            .collect();
        let origin = self.placement.iter().find_map(|(j, p)| match p {
            crate::system::JointPlacement::Fixed(at) => Some(Origin {
                joint: self.joints[*j].name.clone(),
                x: at.x,
                y: at.y,
            }),
            _ => None,
        });
        LoopFile {
            form: Some("loops".into()),
            name: self.name.clone(),
            description: None,
            origin,
            vectors,
            loops,
            drivers,
            dynamics: None,
        }
    }
}
