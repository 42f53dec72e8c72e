//! A loop system written back to a file: the loop form of any system (`LoopSystem::to_loop_file`),
//! and the driver spec of a system's driver, which both file forms write.

use glam::DVec2;
use serde_json::json;

use crate::format::GROUND;
use crate::format::{DriverKind, DriverSpec, LoopFile, LoopSpec, LoopVector, Origin};
use crate::system::{Angle, Driver, DriverTarget, Length, LoopSystem, Role, VarKind};

impl DriverSpec {
    /// The driver spec of a driver of a system, in either file form: its kind and numbers, with the
    /// path of a line or circle driver shifted by `offset` (the virtual vector's base in a sketch,
    /// zero in the loop form, whose paths are from the vector's tail); `radius` written for a circle
    /// when asked (the loop form). What it drives is left for the caller to name.
    pub(crate) fn of_driver(d: &Driver, offset: DVec2, radius: bool) -> DriverSpec {
        let angle = d.is_angle();
        let mut spec = DriverSpec {
            id: Some(d.name.clone()),
            kind: if angle {
                DriverKind::Angle
            } else {
                DriverKind::Length
            },
            theta0_deg: angle.then(|| d.value.to_degrees()),
            omega: angle.then_some(d.rate),
            alpha: angle.then_some(d.accel),
            s0: (!angle).then_some(d.value),
            v: (!angle).then_some(d.rate),
            a: (!angle).then_some(d.accel),
            ..DriverSpec::default()
        };
        match &d.path {
            Some(crate::system::EndPath::Line { start, dir }) => {
                spec.kind = DriverKind::Line;
                let p = *start + offset;
                spec.start = Some([p.x, p.y]);
                spec.angle_deg = Some(dir.y.atan2(dir.x).to_degrees());
            }
            Some(crate::system::EndPath::Circle { centre, radius: rho }) => {
                spec.kind = DriverKind::Circle;
                let c = *centre + offset;
                spec.centre = Some([c.x, c.y]);
                spec.radius = radius.then_some(*rho);
            }
            Some(crate::system::EndPath::Points(spline)) => {
                spec.kind = DriverKind::Points;
                spec.points = Some(
                    spline
                        .points
                        .iter()
                        .map(|p| [p.x + offset.x, p.y + offset.y])
                        .collect(),
                );
                spec.closed = spline.closed;
            }
            None => {}
        }
        spec
    }
}

impl LoopSystem {
    /// Writes the system in loop form. Unknowns carry their seed as a guess, so that the same
    /// configuration is chosen when the file is read back.
    pub(crate) fn to_loop_file(&self) -> LoopFile {
        let deg = |x: f64| x.to_degrees();
        let joint_name = |j: Option<usize>| j.and_then(|j| self.joints.get(j)).map(|j| j.name.clone());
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
                        if a.root == k {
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
                DriverSpec {
                    vector: Some(self.vectors[var.root].name.clone()),
                    ..DriverSpec::of_driver(d, DVec2::ZERO, true)
                }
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
