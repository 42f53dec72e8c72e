//! Kinematic inversion (paper §3.1.6): any link made the ground, by expressing the motion in that
//! link's frame. Relative motion is preserved exactly: every angle becomes θ − θ_g, every angular
//! velocity ω − ω_g and acceleration α − α_g, and lengths and their rates are unchanged.
//!
//! The frame F of body g has its origin o at the tail of g's reference edge and its x axis along that
//! edge, rotated by θ_g from the original frame, R = rot(θ_g), J = rot(90°). A point p, moving with v
//! and a, is seen from F at
//!
//! * p′ = Rᵀ(p − o),
//! * v′ = Rᵀ(v − v_o) − ω_g J p′,
//! * a′ = Rᵀ(a − a_o) − α_g J p′ + ω_g² p′ − 2ω_g J v′,
//!
//! from differentiating p = o + R p′ with Ṙ = ω_g R J and J² = −1.

use glam::DVec2;

use crate::complex::{i_times, mul_conj, unit};
use crate::links::Body;
use crate::plan::State;
use crate::system::LoopSystem;

/// The frame of a body at one state: where its reference edge is and how it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inversion {
    /// Origin (the reference edge's tail) and its velocity and acceleration.
    pub origin: [DVec2; 3],
    /// θ_g, ω_g, α_g of the body.
    pub angle: [f64; 3],
}

impl Inversion {
    /// The frame of `body` in `state`; the ground's is the identity.
    pub fn of(system: &LoopSystem, body: &Body, state: &State) -> Inversion {
        let Some(reference) = body.reference else {
            return Inversion {
                origin: [DVec2::ZERO; 3],
                angle: [0.0; 3],
            };
        };
        let v = state.vectors[reference];
        let origin = system.vectors[reference]
            .from
            .map(|j| state.joints[j])
            .map_or([DVec2::ZERO; 3], |j| [j.p, j.v, j.a]);
        Inversion {
            origin,
            angle: [v.theta, v.omega, v.alpha],
        }
    }

    /// A point's position, velocity and acceleration seen from this frame.
    pub fn point(&self, p: DVec2, v: DVec2, a: DVec2) -> [DVec2; 3] {
        let [th, w, al] = self.angle;
        let r = unit(th);
        let p1 = mul_conj(p - self.origin[0], r);
        let v1 = mul_conj(v - self.origin[1], r) - w * i_times(p1);
        let a1 = mul_conj(a - self.origin[2], r) - al * i_times(p1) + w * w * p1 - 2.0 * w * i_times(v1);
        [p1, v1, a1]
    }

    /// The whole state seen from this frame: the mechanism inverted on the frame's body.
    pub fn invert(&self, state: &State) -> State {
        let mut out = state.clone();
        for j in &mut out.joints {
            let [p, v, a] = self.point(j.p, j.v, j.a);
            (j.p, j.v, j.a) = (p, v, a);
        }
        for v in &mut out.vectors {
            v.theta -= self.angle[0];
            v.omega -= self.angle[1];
            v.alpha -= self.angle[2];
        }
        out
    }
}

impl LoopSystem {
    /// The inversions of the mechanism: every body but the current ground can be made the ground.
    pub fn inversions(&self) -> Vec<Body> {
        self.bodies().into_iter().filter(|b| b.angle.is_some()).collect()
    }

    /// The body named `name` (a link id, or `ground`).
    pub fn body(&self, name: &str) -> Option<Body> {
        self.bodies().into_iter().find(|b| b.name == name)
    }
}
