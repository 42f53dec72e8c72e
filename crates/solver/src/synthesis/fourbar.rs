//! The four-bar as a design: its nine dimensions in the literature's own variables, its pose at a
//! crank angle in closed form (no atan2), the exact derivatives of its coupler point with respect to
//! every dimension (the implicit-function theorem on the loop equation), and the sketch that nbar's
//! solver analyses like any other.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::complex::{cross, i_times, mul, unit};
use crate::format::{DriverSpec, Sketch, SketchJoint, SketchLink, SketchPoint};

/// Which of the two assemblies a four-bar is in: the side of the line from the crank pin A to the
/// rocker's pivot O4 that the coupler–rocker pin B lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// B to the left of A → O4 (counter-clockwise of it).
    Left,
    /// B to the right of A → O4.
    Right,
}

impl Side {
    /// +1 for left, −1 for right.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
}

/// The names of a four-bar design's variables, in the order of [`FourBarDesign::to_vec`]: the
/// ground r1, crank r2, coupler r3, rocker r4, the coupler point (rcx along A → B, rcy across it),
/// the frame's angle θ0 (radians; degrees in a spec) and the crank pivot O2 = (x0, y0).
pub const VARIABLES: [&str; 9] = ["r1", "r2", "r3", "r4", "rcx", "rcy", "theta0", "x0", "y0"];

/// A path-generating four-bar: frame O2 → O4 of length r1 at angle θ0 from +x, crank O2A = r2,
/// coupler AB = r3 carrying the point C = A + (rcx + i·rcy)e^{iθ3}, rocker O4B = r4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FourBarDesign {
    /// The ground link O2O4.
    pub r1: f64,
    /// The crank O2A.
    pub r2: f64,
    /// The coupler AB.
    pub r3: f64,
    /// The rocker O4B.
    pub r4: f64,
    /// The coupler point along A → B.
    pub rcx: f64,
    /// The coupler point across A → B (to its left).
    pub rcy: f64,
    /// The frame's angle from +x, radians.
    pub theta0: f64,
    /// The crank's pivot O2, x.
    pub x0: f64,
    /// The crank's pivot O2, y.
    pub y0: f64,
    /// The assembly.
    pub side: Side,
}

/// A four-bar's pose at one crank angle, in the frame's own coordinates (O2 at the origin, O4 on +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalPose {
    /// The crank pin A.
    pub a: DVec2,
    /// The coupler–rocker pin B.
    pub b: DVec2,
    /// e^{iθ3}, the coupler's direction A → B.
    pub u3: DVec2,
    /// e^{iθ4}, the rocker's direction O4 → B.
    pub u4: DVec2,
    /// The coupler point.
    pub c: DVec2,
}

impl FourBarDesign {
    /// The design from its variables in [`VARIABLES`] order.
    pub fn from_vec(x: &[f64; 9], side: Side) -> FourBarDesign {
        FourBarDesign {
            r1: x[0],
            r2: x[1],
            r3: x[2],
            r4: x[3],
            rcx: x[4],
            rcy: x[5],
            theta0: x[6],
            x0: x[7],
            y0: x[8],
            side,
        }
    }

    /// Its variables in [`VARIABLES`] order.
    pub fn to_vec(&self) -> [f64; 9] {
        [
            self.r1,
            self.r2,
            self.r3,
            self.r4,
            self.rcx,
            self.rcy,
            self.theta0,
            self.x0,
            self.y0,
        ]
    }

    /// Its Grashof class.
    pub fn grashof(&self) -> crate::Grashof {
        crate::fourbar::grashof(self.lengths())
    }

    /// The lengths [ground, crank, coupler, rocker].
    pub fn lengths(&self) -> [f64; 4] {
        [self.r1, self.r2, self.r3, self.r4]
    }

    /// The pose at crank angle θ2 (from the frame line O2 → O4), or `None` where it does not
    /// assemble.
    ///
    /// With A = r2e^{iθ2} and d = O4 − A (|d| = L), the loop r2e^{iθ2} + r3e^{iθ3} − r4e^{iθ4} − r1 = 0
    /// closes where B is on both circles |B − A| = r3, |B − O4| = r4: e^{iθ3} = (d/L)·(k + iσ√(1−k²))
    /// with k = (r3² + L² − r4²)/(2r3L) by the law of cosines, σ the side. No angle is taken: the
    /// directions are unit complex numbers throughout.
    #[inline]
    pub fn local_pose(&self, theta2: f64) -> Option<LocalPose> {
        let a = self.r2 * unit(theta2);
        let d = DVec2::new(self.r1, 0.0) - a;
        let l2 = d.length_squared();
        let l = l2.sqrt();
        let k = (self.r3 * self.r3 + l2 - self.r4 * self.r4) / (2.0 * self.r3 * l);
        if !(k.abs() <= 1.0) {
            return None;
        }
        let s = self.side.sign() * (1.0 - k * k).sqrt();
        let u3 = mul(d / l, DVec2::new(k, s));
        let b = a + self.r3 * u3;
        let u4 = (b - DVec2::new(self.r1, 0.0)) / self.r4;
        let c = a + mul(DVec2::new(self.rcx, self.rcy), u3);
        Some(LocalPose { a, b, u3, u4, c })
    }

    /// A point of the frame's coordinates in the world's: O2 + e^{iθ0}·p.
    #[inline]
    pub fn to_world(&self, p: DVec2) -> DVec2 {
        DVec2::new(self.x0, self.y0) + mul(unit(self.theta0), p)
    }

    /// The coupler point in the world at crank angle θ2, or `None` where it does not assemble.
    #[inline]
    pub fn coupler_point(&self, theta2: f64) -> Option<DVec2> {
        self.local_pose(theta2).map(|p| self.to_world(p.c))
    }

    /// The coupler point at θ2 and its exact derivatives with respect to the nine variables of
    /// [`VARIABLES`] and to θ2 itself (the tenth), or `None` where it does not assemble or the
    /// coupler and rocker are in line (a dead position, where the derivatives are unbounded).
    ///
    /// The loop G = r2e^{iθ2} + r3e^{iθ3} − r4e^{iθ4} − r1 = 0 holds for every design, so by the
    /// implicit-function theorem ∂G/∂θ3·dθ3 + ∂G/∂θ4·dθ4 = −∂G/∂p for each variable p, with
    /// ∂G/∂θ3 = i r3e^{iθ3}, ∂G/∂θ4 = −i r4e^{iθ4} and ∂G/∂r1 = −1, ∂G/∂r2 = e^{iθ2}, ∂G/∂r3 = e^{iθ3},
    /// ∂G/∂r4 = −e^{iθ4}, ∂G/∂θ2 = i r2e^{iθ2} — the same two columns as the velocity solve, solved by
    /// Cramer's rule. Then c = A + ρe^{iθ3} (ρ = rcx + i rcy) gives dc/dp = ∂A/∂p + iρe^{iθ3}dθ3
    /// (+ e^{iθ3} for rcx, + ie^{iθ3} for rcy), and C = O2 + e^{iθ0}c gives dC/dp = e^{iθ0}dc/dp,
    /// dC/dθ0 = ie^{iθ0}c, dC/dx0 = 1, dC/dy0 = i.
    pub fn coupler_derivatives(&self, theta2: f64) -> Option<(DVec2, [DVec2; 10])> {
        let p = self.local_pose(theta2)?;
        let e2 = unit(theta2);
        let col3 = self.r3 * i_times(p.u3);
        let col4 = -self.r4 * i_times(p.u4);
        let det = cross(col3, col4);
        if !(det.abs() > 1e-12 * col3.length() * col4.length()) {
            return None;
        }
        let rho_u3 = mul(DVec2::new(self.rcx, self.rcy), p.u3);
        let rot = unit(self.theta0);
        // (∂G/∂p, ∂A/∂p, ∂c/∂p other than through θ3) for r1, r2, r3, r4, rcx, rcy, θ2.
        let explicit = [
            (DVec2::new(-1.0, 0.0), DVec2::ZERO, DVec2::ZERO),
            (e2, e2, DVec2::ZERO),
            (p.u3, DVec2::ZERO, DVec2::ZERO),
            (-p.u4, DVec2::ZERO, DVec2::ZERO),
            (DVec2::ZERO, DVec2::ZERO, p.u3),
            (DVec2::ZERO, DVec2::ZERO, i_times(p.u3)),
            (self.r2 * i_times(e2), self.r2 * i_times(e2), DVec2::ZERO),
        ];
        let mut d = [DVec2::ZERO; 10];
        let slots = [0, 1, 2, 3, 4, 5, 9];
        for ((g, da, dc), slot) in explicit.into_iter().zip(slots) {
            let dtheta3 = cross(-g, col4) / det;
            d[slot] = mul(rot, da + dc + dtheta3 * i_times(rho_u3));
        }
        d[6] = i_times(mul(rot, p.c));
        d[7] = DVec2::X;
        d[8] = DVec2::Y;
        Some((self.to_world(p.c), d))
    }

    /// The transmission angle μ at θ2 (radians, in [0, π]): the angle between the coupler and the
    /// rocker, cos μ = (r3² + r4² − |O4 − A|²)/(2r3r4).
    pub fn transmission_angle(&self, theta2: f64) -> f64 {
        let a = self.r2 * unit(theta2);
        let l2 = (DVec2::new(self.r1, 0.0) - a).length_squared();
        ((self.r3 * self.r3 + self.r4 * self.r4 - l2) / (2.0 * self.r3 * self.r4))
            .clamp(-1.0, 1.0)
            .acos()
    }

    /// The extreme transmission angles over a full turn of the crank, (μ_min, μ_max): |O4 − A| runs
    /// from r1 − r2 (θ2 = 0) to r1 + r2 (θ2 = π), and μ grows with it. For a crank that does not turn
    /// fully these bound the angles it reaches.
    pub fn transmission_range(&self) -> (f64, f64) {
        let (a, b) = (
            self.transmission_angle(0.0),
            self.transmission_angle(std::f64::consts::PI),
        );
        (a.min(b), a.max(b))
    }

    /// The size of the design, for tolerances: its longest link or its distance from the origin,
    /// whichever is larger.
    pub fn size(&self) -> f64 {
        let links = self.lengths().iter().fold(0.0f64, |m, &r| m.max(r.abs()));
        links
            .max(DVec2::new(self.rcx, self.rcy).length())
            .max(DVec2::new(self.x0, self.y0).length())
    }

    /// The design as a sketch nbar analyses like any other: joints O2, O4, A, B at their places for
    /// crank angle θ2 = `start` (the assembly follows from where B is drawn), the coupler point `C`
    /// on the coupler, and the crank driven at 1 rad/s from there in `direction` (+1
    /// counter-clockwise, −1 clockwise) — so that time t on the run is the crank's turn |θ2 − start|.
    ///
    /// Returns `None` where the design does not assemble at `start`.
    pub fn to_sketch(&self, start: f64, direction: f64, name: &str) -> Option<Sketch> {
        let pose = self.local_pose(start)?;
        let w = |p: DVec2| self.to_world(p);
        let joint = |id: &str, p: DVec2, ground: bool| SketchJoint {
            id: id.into(),
            x: p.x,
            y: p.y,
            ground,
        };
        let link = |id: &str, a: &str, b: &str| SketchLink {
            id: id.into(),
            joints: vec![a.into(), b.into()],
            ground: false,
            extensible: false,
        };
        let c = w(pose.c);
        let driver = DriverSpec::angle("crank", "O2", direction);
        Some(Sketch {
            form: Some("sketch".into()),
            name: Some(name.into()),
            description: Some(format!(
                "four-bar: ground {} crank {} coupler {} rocker {}; coupler point C ({}, {}) from A along A-B; {} assembly",
                self.r1,
                self.r2,
                self.r3,
                self.r4,
                self.rcx,
                self.rcy,
                match self.side {
                    Side::Left => "left",
                    Side::Right => "right",
                }
            )),
            joints: vec![
                joint("O2", w(DVec2::ZERO), true),
                joint("O4", w(DVec2::new(self.r1, 0.0)), true),
                joint("A", w(pose.a), false),
                joint("B", w(pose.b), false),
            ],
            links: vec![
                link("crank", "O2", "A"),
                link("coupler", "A", "B"),
                link("rocker", "O4", "B"),
            ],
            sliders: Vec::new(),
            points: vec![SketchPoint {
                id: "C".into(),
                on: "coupler".into(),
                x: c.x,
                y: c.y,
            }],
            ends: Vec::new(),
            drivers: vec![driver],
            dynamics: None,
            tolerances: None,
            shapes: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design() -> FourBarDesign {
        FourBarDesign {
            r1: 6.0,
            r2: 2.0,
            r3: 7.0,
            r4: 9.0,
            rcx: 3.0,
            rcy: 1.5,
            theta0: 0.4,
            x0: 1.0,
            y0: -2.0,
            side: Side::Left,
        }
    }

    #[test]
    fn the_pose_closes_the_loop() {
        for side in Side::BOTH {
            let d = FourBarDesign { side, ..design() };
            for k in 0..36 {
                let p = d.local_pose(k as f64 * 0.1745).expect("assembles");
                assert!(((p.b - p.a).length() - 7.0).abs() < 1e-12);
                assert!(((p.b - DVec2::new(6.0, 0.0)).length() - 9.0).abs() < 1e-12);
                assert_eq!(cross(DVec2::new(6.0, 0.0) - p.a, p.b - p.a).signum(), side.sign());
            }
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        for side in Side::BOTH {
            let d = FourBarDesign { side, ..design() };
            for k in 0..12 {
                let t2 = 0.3 + k as f64 * 0.5;
                let (c, dc) = d.coupler_derivatives(t2).expect("assembles");
                assert!((c - d.coupler_point(t2).expect("assembles")).length() < 1e-15 * 10.0);
                for (j, want) in dc.iter().enumerate() {
                    let h = 1e-6;
                    let at = |s: f64| {
                        if j == 9 {
                            d.coupler_point(t2 + s).expect("assembles")
                        } else {
                            let mut x = d.to_vec();
                            x[j] += s;
                            FourBarDesign::from_vec(&x, side)
                                .coupler_point(t2)
                                .expect("assembles")
                        }
                    };
                    let fd = (at(h) - at(-h)) / (2.0 * h);
                    assert!(
                        (fd - *want).length() < 1e-7,
                        "variable {j} at {t2}: {fd} vs {want}"
                    );
                }
            }
        }
    }
}
