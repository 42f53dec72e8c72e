//! The hand-written baselines the solver is measured against (criterion's `solve` bench and the
//! interleaved `ratios` bench): a closed-form four-bar, the same with every output nbar writes, and
//! Jansen's leg as a chain of its dyads. Each is checked against nbar before it is timed.
#![allow(dead_code)]

use glam::DVec2;
use nbar_solver::{Branching, Mechanism};

/// A hand-written closed-form four-bar (ground 6, crank 2, coupler 7, rocker 9), positions, velocities
/// and accelerations of θ₃, θ₄ and joint B only: the floor to compare the general solver with.
#[inline(never)]
pub fn hand_written_four_bar(theta2: f64, omega2: f64, alpha2: f64) -> [f64; 12] {
    four_bar_core(theta2.sin_cos(), omega2, alpha2)
}

/// The closed form of [`hand_written_four_bar`] from sin θ₂ and cos θ₂.
#[inline(always)]
pub fn four_bar_core((s2, c2): (f64, f64), omega2: f64, alpha2: f64) -> [f64; 12] {
    let (r1, r2, r3, r4) = (6.0f64, 2.0f64, 7.0f64, 9.0f64);
    let (ax, ay) = (r2 * c2, r2 * s2);
    let (dx, dy) = (r1 - ax, -ay);
    let d2 = dx * dx + dy * dy;
    let d = d2.sqrt();
    let x = (d2 + r3 * r3 - r4 * r4) / (2.0 * d);
    let h = (r3 * r3 - x * x).sqrt();
    let (ex, ey) = (dx / d, dy / d);
    let (bx, by) = (ax + ex * x - ey * h, ay + ey * x + ex * h);
    let (c3, s3) = ((bx - ax) / r3, (by - ay) / r3);
    let (c4, s4) = ((bx - r1) / r4, by / r4);
    let t3 = s3.atan2(c3);
    let t4 = s4.atan2(c4);
    // i r2 ω2 e2 + i r3 ω3 e3 = i r4 ω4 e4, by Cramer.
    let det = r3 * r4 * (s3 * c4 - c3 * s4);
    let (vx, vy) = (-r2 * omega2 * s2, r2 * omega2 * c2);
    let w3 = (vx * r4 * c4 + vy * r4 * s4) / det;
    let w4 = (vx * r3 * c3 + vy * r3 * s3) / det;
    let (rx, ry) = (
        -r2 * alpha2 * s2 - r2 * omega2 * omega2 * c2 - r3 * w3 * w3 * c3 + r4 * w4 * w4 * c4,
        r2 * alpha2 * c2 - r2 * omega2 * omega2 * s2 - r3 * w3 * w3 * s3 + r4 * w4 * w4 * s4,
    );
    let a3 = (rx * r4 * c4 + ry * r4 * s4) / det;
    let a4 = (rx * r3 * c3 + ry * r3 * s3) / det;
    let bvx = vx - r3 * w3 * s3;
    let bvy = vy + r3 * w3 * c3;
    [t3, t4, w3, w4, a3, a4, bx, by, bvx, bvy, rx, ry]
}

/// The same four-bar hand-written with everything nbar's step writes: every vector's r, θ, ṙ, ω, r̈,
/// α (ground, crank, coupler, rocker) and every joint's position, velocity and acceleration (the
/// like-for-like floor; the state check nbar adds is not in it).
#[inline(never)]
pub fn hand_written_four_bar_complete(theta2: f64, omega2: f64, alpha2: f64, out: &mut [f64; 48]) {
    let (r1, r2, r3, r4) = (6.0f64, 2.0f64, 7.0f64, 9.0f64);
    let (s2, c2) = theta2.sin_cos();
    let [t3, t4, w3, w4, a3, a4, bx, by, bvx, bvy, _, _] = four_bar_core((s2, c2), omega2, alpha2);
    let (ax, ay) = (r2 * c2, r2 * s2);
    let (avx, avy) = (-omega2 * ay, omega2 * ax);
    let (aax, aay) = (
        -alpha2 * ay - omega2 * omega2 * ax,
        alpha2 * ax - omega2 * omega2 * ay,
    );
    // B's acceleration along the coupler from A: (iα₃ − ω₃²)(B − A).
    let (ux, uy) = (bx - ax, by - ay);
    let (bax, bay) = (aax - a3 * uy - w3 * w3 * ux, aay + a3 * ux - w3 * w3 * uy);
    *out = [
        r1, 0.0, 0.0, 0.0, 0.0, 0.0, // ground
        r2, theta2, 0.0, omega2, 0.0, alpha2, // crank
        r3, t3, 0.0, w3, 0.0, a3, // coupler
        r4, t4, 0.0, w4, 0.0, a4, // rocker
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, // O2
        r1, 0.0, 0.0, 0.0, 0.0, 0.0, // O4
        ax, ay, avx, avy, aax, aay, // A
        bx, by, bvx, bvy, bax, bay, // B
    ];
}

/// A point's position, velocity and acceleration.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pva {
    /// Position.
    pub p: DVec2,
    /// Velocity.
    pub v: DVec2,
    /// Acceleration.
    pub a: DVec2,
}

/// i·z.
#[inline(always)]
pub fn perp(z: DVec2) -> DVec2 {
    DVec2::new(-z.y, z.x)
}

/// z × w.
#[inline(always)]
pub fn cross(z: DVec2, w: DVec2) -> f64 {
    z.x * w.y - z.y * w.x
}

/// A hand-written dyad: the joint X with |X − P| = l₁ and |X − Q| = l₂ on the side σ of P→Q, its
/// velocity and acceleration, and the angles, rates and accelerations of its two links (P→X, Q→X):
/// X = P + e(x + iσh) with e = (Q − P)/d; then iω₁(X − P) − iω₂(X − Q) = v_Q − v_P and the same with
/// α and the centripetal terms, by Cramer's rule.
#[inline(always)]
pub fn dyad(p: &Pva, q: &Pva, l1: f64, l2: f64, sigma: f64, angles: &mut [f64]) -> Pva {
    let d = q.p - p.p;
    let d2 = d.length_squared();
    let dl = d2.sqrt();
    let x = (d2 + l1 * l1 - l2 * l2) / (2.0 * dl);
    let h = sigma * (l1 * l1 - x * x).sqrt();
    let e = d / dl;
    let xp = p.p + e * x + perp(e) * h;
    let (r1, r2) = (xp - p.p, xp - q.p);
    let (c0, c1) = (perp(r1), -perp(r2));
    let inv = 1.0 / cross(c0, c1);
    let rhs = q.v - p.v;
    let (w1, w2) = (cross(rhs, c1) * inv, cross(c0, rhs) * inv);
    let rhs = q.a - p.a - w2 * w2 * r2 + w1 * w1 * r1;
    let (a1, a2) = (cross(rhs, c1) * inv, cross(c0, rhs) * inv);
    angles[0] = r1.y.atan2(r1.x);
    angles[1] = w1;
    angles[2] = a1;
    angles[3] = r2.y.atan2(r2.x);
    angles[4] = w2;
    angles[5] = a2;
    Pva {
        p: xp,
        v: p.v + w1 * perp(r1),
        a: p.a + a1 * perp(r1) - w1 * w1 * r1,
    }
}

/// Jansen's leg as a hand-written chain of its dyads (the shipped `jansen.json`): crank A, then C
/// and F from A and B, E on the ternary link B-C-E, G from E and F, the foot H on F-G-H.
pub struct HandJansen {
    crank: f64,
    b: DVec2,
    /// (l₁, l₂, σ) of the dyads C, F and G.
    dyads: [(f64, f64, f64); 3],
    /// (E − B)/(C − B) and (H − F)/(G − F) as complex ratios: the ternary links' shapes.
    rho: [DVec2; 2],
}

/// z·w.
#[inline(always)]
pub fn cmul(z: DVec2, w: DVec2) -> DVec2 {
    DVec2::new(z.x * w.x - z.y * w.y, z.x * w.y + z.y * w.x)
}

impl HandJansen {
    /// The leg's dimensions and assembly, read from the shipped mechanism's sketch.
    pub fn new(m: &Mechanism) -> HandJansen {
        let at = |id: &str| {
            let j = m.system().joints.iter().find(|j| j.name == id);
            j.map_or(DVec2::ZERO, |j| j.seed)
        };
        let (a, b, c, e, f, g, h) = (at("A"), at("B"), at("C"), at("E"), at("F"), at("G"), at("H"));
        let dyad = |p: DVec2, q: DVec2, x: DVec2| {
            let sigma = if cross(q - p, x - p) >= 0.0 { 1.0 } else { -1.0 };
            ((x - p).length(), (x - q).length(), sigma)
        };
        let ratio = |z: DVec2, w: DVec2| DVec2::new(z.dot(w), cross(w, z)) / w.length_squared();
        HandJansen {
            crank: a.length(),
            b,
            dyads: [dyad(a, b, c), dyad(a, b, f), dyad(e, f, g)],
            rho: [ratio(e - b, c - b), ratio(h - f, g - f)],
        }
    }

    /// [`HandJansen::new`], checked first: its foot agrees with nbar's (position, velocity and
    /// acceleration to 10⁻⁹) at every degree of a turn, or this panics.
    pub fn checked(m: &Mechanism) -> HandJansen {
        let hand = HandJansen::new(m);
        let (mut joints, mut angles) = ([Pva::default(); 6], [0.0; 18]);
        let Ok(mut state) = m.initial_state() else {
            panic!("jansen does not solve");
        };
        let foot = m.system().joints.iter().position(|j| j.name == "H");
        for step in 0..360 {
            let theta = step as f64 * std::f64::consts::TAU / 360.0;
            let ok = m.plan().solve(&m.input_at(theta), Branching::Nearest, &mut state);
            hand.step(theta, 1.0, 0.0, &mut joints, &mut angles);
            let h = foot.map(|f| state.joints[f]);
            let agree = h.is_some_and(|h| {
                (h.p - joints[5].p).length() < 1e-9
                    && (h.v - joints[5].v).length() < 1e-9
                    && (h.a - joints[5].a).length() < 1e-9
            });
            assert!(ok.is_ok() && agree, "the hand-written leg differs at {theta}");
        }
        hand
    }

    /// Every moving joint (C, F, E, G, H) and every link angle with its rate and acceleration.
    #[inline(never)]
    pub fn step(&self, theta: f64, omega: f64, alpha: f64, joints: &mut [Pva; 6], angles: &mut [f64; 18]) {
        let (s, c) = theta.sin_cos();
        let a = DVec2::new(c, s) * self.crank;
        let pa = Pva {
            p: a,
            v: omega * perp(a),
            a: alpha * perp(a) - omega * omega * a,
        };
        let pb = Pva {
            p: self.b,
            ..Default::default()
        };
        let [(j, b, sc), (k, cc, sf), (fl, g, sg)] = self.dyads;
        let pc = dyad(&pa, &pb, j, b, sc, &mut angles[0..6]);
        let pf = dyad(&pa, &pb, k, cc, sf, &mut angles[6..12]);
        let rigid = |base: &Pva, tip: &Pva, rho: DVec2| Pva {
            p: base.p + cmul(tip.p - base.p, rho),
            v: base.v + cmul(tip.v - base.v, rho),
            a: base.a + cmul(tip.a - base.a, rho),
        };
        let pe = rigid(&pb, &pc, self.rho[0]);
        let pg = dyad(&pe, &pf, fl, g, sg, &mut angles[12..18]);
        let ph = rigid(&pf, &pg, self.rho[1]);
        *joints = [pa, pc, pf, pe, pg, ph];
    }
}
