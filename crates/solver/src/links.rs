//! The rigid bodies of a mechanism as the user sees them — the ground and each link — recovered from
//! the roles of the loop system's vectors, with the joints they carry and the variable of their angle.

use crate::format::GROUND;
use crate::system::{Angle, LoopSystem, Role};

/// One rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The link's id, or `ground`.
    pub name: String,
    /// Its joints (indices into [`LoopSystem::joints`]), centre first.
    pub joints: Vec<usize>,
    /// Its angle variable; `None` for the ground.
    pub angle: Option<usize>,
    /// The vector whose angle is the body's angle (its reference edge), if any.
    pub reference: Option<usize>,
}

impl LoopSystem {
    /// The ground and every link, ground first, links in the order of their first vector.
    pub fn bodies(&self) -> Vec<Body> {
        let mut bodies = vec![Body {
            name: GROUND.into(),
            joints: (0..self.joints.len())
                .filter(|&j| self.joints[j].ground)
                .collect(),
            angle: None,
            reference: None,
        }];
        // Bodies by name: linear in the vectors however many links there are.
        let mut index: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
        for (k, v) in self.vectors.iter().enumerate() {
            let (Role::Link { link } | Role::Extensible { link }) = &v.role else {
                continue;
            };
            let var = match v.theta {
                Angle::Var { var, .. } => Some(var),
                Angle::Fixed(_) => None,
            };
            let at = match index.get(link.as_str()) {
                Some(&at) => at,
                None => {
                    // The reference edge: the angle's root, when it is this link's (a block of a
                    // prismatic pair shares its carrier's angle: its own first vector, then).
                    let root = var.map(|a| self.angles[a].root).filter(|&r| {
                        matches!(&self.vectors[r].role, Role::Link { link: l } | Role::Extensible { link: l } if l == link)
                    });
                    bodies.push(Body {
                        name: link.clone(),
                        joints: Vec::new(),
                        angle: var.map(|a| a.0),
                        reference: root.map_or(Some(k), |r| Some(r.0)),
                    });
                    index.insert(link.as_str(), bodies.len() - 1);
                    bodies.len() - 1
                }
            };
            for j in [v.from, v.to].into_iter().flatten().map(|j| j.0) {
                if !bodies[at].joints.contains(&j) {
                    bodies[at].joints.push(j);
                }
            }
        }
        bodies
    }
}

impl LoopSystem {
    /// The block of the slider whose travel is vector `k`, when it is a prismatic pair between two
    /// bodies: the link (not its carrier) at the sliding joint whose angle is the carrier's — the
    /// same angle variable, or fixed like the ground's.
    pub fn block_of_slider(&self, k: usize) -> Option<String> {
        let v = self.vectors.get(k)?;
        let Role::Slider { on, .. } = &v.role else {
            return None;
        };
        let var = match v.theta {
            Angle::Var { var, .. } => Some(var.0),
            Angle::Fixed(_) => None,
        };
        let joint = v.to?.0;
        let carrier = on.as_deref().unwrap_or(GROUND);
        (self.bodies().into_iter())
            .find(|b| b.name != GROUND && b.name != carrier && b.angle == var && b.joints.contains(&joint))
            .map(|b| b.name)
    }
}

impl Body {
    /// The position, velocity and acceleration of a point fixed on the body at `local` coordinates of
    /// its frame (origin at the tail of its reference edge, x along that edge): p = o + R·local with
    /// R = rot(θ), v = v_o + ω J R·local, a = a_o + (α J − ω²) R·local. For the ground, `local` is the
    /// point itself.
    pub fn point(
        &self,
        system: &LoopSystem,
        state: &crate::plan::State,
        local: glam::DVec2,
    ) -> [glam::DVec2; 3] {
        let Some(reference) = self.reference else {
            return [local, glam::DVec2::ZERO, glam::DVec2::ZERO];
        };
        let v = state.vectors[reference];
        let origin = system.vectors[reference]
            .from
            .map(|j| state.joints[j])
            .unwrap_or_default();
        let d = crate::complex::mul(crate::complex::unit(v.theta), local);
        let jd = crate::complex::i_times(d);
        [
            origin.p + d,
            origin.v + v.omega * jd,
            origin.a + v.alpha * jd - v.omega * v.omega * d,
        ]
    }

    /// The local coordinates (see [`Body::point`]) of a point given in the mechanism's frame at `state`.
    pub fn local(&self, system: &LoopSystem, state: &crate::plan::State, p: glam::DVec2) -> glam::DVec2 {
        let Some(reference) = self.reference else {
            return p;
        };
        let v = state.vectors[reference];
        let origin = system.vectors[reference]
            .from
            .map(|j| state.joints[j].p)
            .unwrap_or_default();
        crate::complex::mul_conj(p - origin, crate::complex::unit(v.theta))
    }
}
