//! The sketch compiler's bodies: the moving links (a star of vectors at one angle variable, or one
//! vector of variable length), the blocks of prismatic pairs at their carriers' angles, and the
//! sliders along their carriers' lines.

use super::{Body, Compiler};
use crate::error::ModelError;
use crate::format::{SketchSlider, check_number};
use crate::system::{
    Angle, AngleVar, DriverId, DriverTarget, JointId, Length, LengthVar, Role, Var, VarKind, Vector, VectorId,
};

use crate::format::GROUND;

impl Compiler<'_> {
    /// The moving links, in file order (a link between ground pivots carries sliders as the ground
    /// does; blocks wait for their carriers).
    pub(super) fn moving_links(&mut self) -> Result<(), ModelError> {
        for (li, l) in self.sketch.links.iter().enumerate() {
            if l.ground {
                continue;
            }
            if self.ground_link[li] {
                if let Some(g) = self.bodies.get(GROUND).cloned() {
                    self.bodies.insert(l.id.clone(), g);
                }
                continue;
            }
            if self.block_of.contains_key(l.id.as_str()) {
                continue;
            }
            self.moving_link(li)?;
        }
        Ok(())
    }

    /// A moving link: its angle variable (driven or unknown) from its centre along its reference
    /// edge, then its vectors (one of variable length when extensible, else a star to its joints).
    pub(super) fn moving_link(&mut self, li: usize) -> Result<(), ModelError> {
        let sketch = self.sketch;
        let l = &sketch.links[li];
        let js = self.link_joints[li].clone();
        let item = format!("link `{}`", l.id);
        let driven = self.angle_driver_of.get(&li).copied();
        let (centre, first) = driven.map_or((js[0], js[1]), |a| (a.about, a.toward));
        let (r0, th0) = self.edge(centre, first, &item)?;
        let var = AngleVar(self.system.angles.len());
        let kind = driven.map_or(VarKind::Unknown, |a| VarKind::Driven(DriverId(a.driver)));
        self.system.angles.push(Var {
            name: format!("θ({})", l.id),
            kind,
            root: VectorId(self.system.vectors.len()),
            seed: th0,
            nonnegative: false,
        });
        if let VarKind::Driven(d) = kind {
            self.drive(d.0, DriverTarget::Angle(var), th0)?;
        }
        let theta = Angle::Var { var, offset: 0.0 };
        if l.extensible {
            let lv = self.length_var(&l.id, r0, true)?;
            self.push(
                l.id.clone(),
                centre,
                first,
                Length::Var(lv),
                theta,
                Role::Extensible { link: l.id.clone() },
                th0,
            );
        } else {
            let role = Role::Link { link: l.id.clone() };
            self.push(
                l.id.clone(),
                centre,
                first,
                Length::Fixed(r0),
                theta,
                role.clone(),
                th0,
            );
            for &k in &js {
                if k == centre || k == first {
                    continue;
                }
                let (r, th) = self.edge(centre, k, &item)?;
                let name = format!("{}:{}", l.id, self.joints[k].name);
                let theta = Angle::Var {
                    var,
                    offset: th - th0,
                };
                self.push(name, centre, k, Length::Fixed(r), theta, role.clone(), th);
            }
        }
        let body = Body {
            angle: Some(var),
            seed_angle: th0,
            joints: js,
        };
        self.bodies.insert(l.id.clone(), body);
        Ok(())
    }

    /// A new length variable of the link or slider `id` (driven when a driver names it), seeded at
    /// `seed`, its root the next vector.
    pub(super) fn length_var(
        &mut self,
        id: &str,
        seed: f64,
        nonnegative: bool,
    ) -> Result<LengthVar, ModelError> {
        let lv = LengthVar(self.system.lengths.len());
        let kind = self
            .length_driver_of
            .get(id)
            .map_or(VarKind::Unknown, |&d| VarKind::Driven(DriverId(d)));
        self.system.lengths.push(Var {
            name: format!("r({id})"),
            kind,
            root: VectorId(self.system.vectors.len()),
            seed,
            nonnegative,
        });
        if let VarKind::Driven(d) = kind {
            self.drive(d.0, DriverTarget::Length(lv), seed)?;
        }
        Ok(lv)
    }

    /// Adds a vector from joint `from` to joint `to`, seeded at its sketched length (its length
    /// variable's seed when it has one) and angle `seed_theta`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn push(
        &mut self,
        name: String,
        from: usize,
        to: usize,
        r: Length,
        theta: Angle,
        role: Role,
        seed_theta: f64,
    ) {
        let seed_r = match r {
            Length::Fixed(r) => r,
            Length::Var(lv) => self.system.lengths[lv].seed,
        };
        self.system.vectors.push(Vector {
            name,
            from: Some(JointId(from)),
            to: Some(JointId(to)),
            r,
            theta,
            role,
            seed_r,
            seed_theta,
        });
    }

    /// The blocks' vectors: each at its carrier's angle plus its sketched offset (fixed on the
    /// ground), in an order where every carrier comes first; an error when blocks carry each other
    /// in a ring or a carrier is not a link.
    pub(super) fn blocks(&mut self) -> Result<(), ModelError> {
        let sketch = self.sketch;
        let mut pending: Vec<(usize, &SketchSlider)> = (sketch.links.iter().enumerate())
            .filter_map(|(li, l)| self.block_of.get(l.id.as_str()).map(|&sl| (li, sl)))
            .collect();
        while !pending.is_empty() {
            let before = pending.len();
            let mut k = 0;
            while k < pending.len() {
                let (li, sl) = pending[k];
                let Some(carrier) = self.bodies.get(&sl.on).cloned() else {
                    k += 1;
                    continue;
                };
                self.block(li, carrier)?;
                pending.remove(k);
            }
            if pending.len() == before {
                let (_, sl) = pending[0];
                return Err(ModelError::BadSlider {
                    slider: sl.id.clone(),
                    message: format!(
                        "its carrier `{}` is not a link of the sketch, or its blocks carry each other in a ring",
                        sl.on
                    ),
                });
            }
        }
        Ok(())
    }

    /// One block's vectors, from its first joint, at the angle of its `carrier`; sliders on the
    /// block then run along lines at that angle.
    pub(super) fn block(&mut self, li: usize, carrier: Body) -> Result<(), ModelError> {
        let sketch = self.sketch;
        let l = &sketch.links[li];
        let js = self.link_joints[li].clone();
        let item = format!("link `{}`", l.id);
        for &j in &js[1..] {
            let (r, th) = self.edge(js[0], j, &item)?;
            let theta = match carrier.angle {
                None => Angle::Fixed(th),
                Some(var) => Angle::Var {
                    var,
                    offset: th - carrier.seed_angle,
                },
            };
            let name = if j == js[1] {
                l.id.clone()
            } else {
                format!("{}:{}", l.id, self.joints[j].name)
            };
            self.push(
                name,
                js[0],
                j,
                Length::Fixed(r),
                theta,
                Role::Link { link: l.id.clone() },
                th,
            );
        }
        let body = Body {
            angle: carrier.angle,
            seed_angle: carrier.seed_angle,
            joints: js,
        };
        self.bodies.insert(l.id.clone(), body);
        Ok(())
    }

    /// A slider: a vector of variable length (its travel) from its line's point to its joint, at
    /// its line's angle on its carrier.
    pub(super) fn slider(&mut self, s: &SketchSlider) -> Result<(), ModelError> {
        let bad = |message: String| ModelError::BadSlider {
            slider: s.id.clone(),
            message,
        };
        let Some(body) = self.bodies.get(&s.on).cloned() else {
            if self.sketch.links.iter().any(|l| l.id == s.on && l.ground) {
                return Err(bad(format!(
                    "link `{}` is part of the ground: use `\"on\": \"ground\"`",
                    s.on
                )));
            }
            return Err(ModelError::UnknownId {
                kind: "link",
                id: s.on.clone(),
                referrer: format!("slider `{}`", s.id),
            });
        };
        let joint = self.find_joint(&s.joint, format!("slider `{}`", s.id))?;
        // Points given by coordinates were made joints of their carriers by `with_points`.
        let through_id = s.through.joint().unwrap_or_default();
        let through = self.find_joint(through_id, format!("slider `{}`", s.id))?;
        if body.joints.contains(&joint) {
            return Err(bad(format!(
                "its joint `{}` is on its own carrier `{}`: a joint cannot slide along the link it belongs to",
                s.joint, s.on
            )));
        }
        if !body.joints.contains(&through) {
            return Err(bad(format!(
                "line point `{}` is not a joint of `{}` (give a joint of it, or the point's coordinates [x, y])",
                s.through, s.on
            )));
        }
        let dir = self.slider_direction(s, &body, through)?;
        let u = crate::complex::unit(dir);
        let d = self.joints[joint].seed - self.joints[through].seed;
        let travel = d.dot(u);
        let off = crate::complex::cross(u, d);
        if off.abs() > 1e-6 * self.size.max(f64::MIN_POSITIVE) {
            return Err(bad(format!(
                "joint `{}` lies {off:.3e} off its line; place it on the line",
                s.joint
            )));
        }
        let lv = self.length_var(&s.id, travel, false)?;
        let theta = match body.angle {
            None => Angle::Fixed(dir),
            Some(var) => Angle::Var {
                var,
                offset: dir - body.seed_angle,
            },
        };
        let role = Role::Slider {
            slider: s.id.clone(),
            // The ground, or a link between ground pivots, carries it as the ground; a block on
            // the ground is a link of its own.
            on: (body.angle.is_some() || self.block_of.contains_key(s.on.as_str())).then(|| s.on.clone()),
        };
        self.push(s.id.clone(), through, joint, Length::Var(lv), theta, role, dir);
        Ok(())
    }

    /// The direction of a slider's line (rad): toward a joint of its carrier, or at `angle_deg`.
    pub(super) fn slider_direction(
        &self,
        s: &SketchSlider,
        body: &Body,
        through: usize,
    ) -> Result<f64, ModelError> {
        match (&s.toward, s.angle_deg) {
            (Some(t), None) => {
                let toward = self.find_joint(t, format!("slider `{}`", s.id))?;
                if !body.joints.contains(&toward) {
                    return Err(ModelError::BadSlider {
                        slider: s.id.clone(),
                        message: format!("direction joint `{t}` is not a joint of `{}`", s.on),
                    });
                }
                Ok(self.edge(through, toward, &format!("slider `{}`", s.id))?.1)
            }
            (None, Some(deg)) => {
                Ok(check_number(&format!("slider `{}`", s.id), "angle_deg", deg)?.to_radians())
            }
            _ => Err(ModelError::BadSlider {
                slider: s.id.clone(),
                message: "give exactly one of `toward` (a joint) or `angle_deg` for the line's direction"
                    .into(),
            }),
        }
    }
}
