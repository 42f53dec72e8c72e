//! An independent force solver for the force tests: body coordinates and Lagrange multipliers. It
//! shares nothing with nbar's force equations but the sketch and the dynamics it reads, and takes
//! its kinematics from the natural-coordinate solver (`natural.rs`), not from nbar's loops.
//!
//! Every moving link, and a massless block at every slider without a block link, is a body with
//! coordinates q = (x_G, y_G, φ): its centre of mass and its angle. The joints are constraints
//! Φ(q, t) = 0:
//! - a pin at joint J between sides S₀ (the ground when J is fixed) and S₁…: Q_{Sₘ} − Q_{S₀} = 0,
//!   with Q the side's material point at J (∂Q/∂(x, y) = I, ∂Q/∂φ = i(Q − G));
//! - a slider (block b on carrier C along the line with normal n, turning with C): (P − Q_C)·n = 0
//!   and φ_b − φ_C = const;
//! - an angle driver of link L: φ_L − θ(t) = const.
//!
//! The equations of motion M q̈ + Φ_qᵀ λ = Q_applied (M = diag(m, m, I_G) per body) give the
//! multipliers from the known accelerations: Φ_qᵀ λ = Q_applied − M q̈, a square system when the
//! mechanism is exactly constrained. The constraint force on a body is −Φ_qᵀ λ: a pin's force on
//! Sₘ is −λₘ, a slider's normal force on its block −λ n and its moment −λ_φ, a driver's torque −λ.
#![allow(dead_code, clippy::unwrap_used)]

use glam::DVec2;
use nbar_solver::forces::{Attachment, Dynamics, LoadFrame};
use nbar_solver::{Sketch, format::DriverFields, format::DriverKind, format::LinePoint};

use super::natural::{Solution, gauss};

/// A body: its frame joints (a link's first two, as in the natural model) or a block's joint and
/// carrier, and its mass properties in the frame's basis (G = p₀ + a e + b i e, e = p₁ − p₀).
#[derive(Debug, Clone)]
struct Body {
    name: String,
    frame: Frame2,
    mass: f64,
    inertia: f64,
    com: (f64, f64),
}

#[derive(Debug, Clone, Copy)]
enum Frame2 {
    Link(usize, usize),
    /// A massless block at a joint, turning with its carrier (`None`: the ground).
    Block(usize, Option<usize>),
}

/// A side of a constraint: a body, or the ground.
type Side = Option<usize>;

#[derive(Debug, Clone)]
enum Constraint {
    Pin {
        joint: usize,
        sides: [Side; 2],
    },
    /// The block's point at `joint` on the carrier's line; `normal` the line's normal in the
    /// sketch, turning with the carrier.
    Line {
        joint: usize,
        block: usize,
        carrier: Side,
        normal: DVec2,
    },
    Parallel {
        block: usize,
        carrier: Side,
    },
    Drive {
        body: usize,
    },
}

/// Where a load acts, resolved: a point of a body (local basis), a joint (on its first side).
#[derive(Debug, Clone, Copy)]
enum At {
    Joint(usize),
    Point(usize, (f64, f64)),
    Fixed(DVec2),
}

/// The model of a sketch with its dynamics.
#[derive(Debug, Clone)]
pub struct Lagrange {
    bodies: Vec<Body>,
    constraints: Vec<Constraint>,
    /// Each joint's sides, S₀ first.
    sides: Vec<Vec<Side>>,
    seed: Vec<DVec2>,
    sketch: Sketch,
    dynamics: Dynamics,
}

/// The multipliers' meaning, per step.
#[derive(Debug, Clone, Default)]
pub struct Reactions {
    /// The force the pin at a joint (with the loads at it) exerts on each side: (joint, side name,
    /// force).
    pub pins: Vec<(usize, String, DVec2)>,
    /// Each slider's normal force on its block (a vector) and moment, by slider id.
    pub sliders: Vec<(String, DVec2, f64)>,
    /// Each driver's torque on its link.
    pub efforts: Vec<f64>,
}

fn local(p0: DVec2, p1: DVec2, q: DVec2) -> (f64, f64) {
    let e = p1 - p0;
    let d = q - p0;
    let e2 = e.length_squared();
    (d.dot(e) / e2, (e.x * d.y - e.y * d.x) / e2)
}

fn perp(v: DVec2) -> DVec2 {
    DVec2::new(-v.y, v.x)
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// y at x of a table, linear between rows and held beyond its ends.
fn table_at(rows: &[[f64; 2]], x: f64) -> f64 {
    if x <= rows[0][0] {
        return rows[0][1];
    }
    for w in rows.windows(2) {
        if x <= w[1][0] {
            return w[0][1] + (w[1][1] - w[0][1]) * (x - w[0][0]) / (w[1][0] - w[0][0]);
        }
    }
    rows[rows.len() - 1][1]
}

/// A body's kinematics at a solution: position, velocity and acceleration of its point with local
/// coordinates (a, b), its angle, angular velocity and acceleration.
struct Kin {
    p0: [DVec2; 3],
    e: [DVec2; 3],
    angle: f64,
    omega: f64,
    alpha: f64,
}

impl Kin {
    fn at(&self, (a, b): (f64, f64)) -> [DVec2; 3] {
        let f = |k: usize| self.p0[k] + a * self.e[k] + b * perp(self.e[k]);
        [f(0), f(1), f(2)]
    }
}

impl Lagrange {
    /// The model of `sketch` (with its drivers listed) loaded with `dynamics`.
    pub fn new(sketch: &Sketch, dynamics: &Dynamics) -> Lagrange {
        let ix = |id: &str| sketch.joints.iter().position(|j| j.id == id).unwrap();
        let seed: Vec<DVec2> = sketch.joints.iter().map(|j| DVec2::new(j.x, j.y)).collect();
        let mut ground: Vec<bool> = sketch.joints.iter().map(|j| j.ground).collect();
        for l in sketch.links.iter().filter(|l| l.ground) {
            l.joints.iter().for_each(|j| ground[ix(j)] = true);
        }
        let mut bodies = Vec::new();
        let mut sides: Vec<Vec<Side>> = (0..seed.len())
            .map(|k| if ground[k] { vec![None] } else { vec![] })
            .collect();
        for l in &sketch.links {
            let js: Vec<usize> = l.joints.iter().map(|j| ix(j)).collect();
            assert!(!l.extensible, "extensible links are not modelled here");
            if l.ground || js.iter().all(|&j| ground[j]) {
                continue;
            }
            let (j0, j1) = (js[0], js[1]);
            let spec = dynamics.masses.iter().find(|m| m.link == l.id);
            let mass = spec.map_or(0.0, |m| m.mass);
            let com = spec
                .and_then(|m| m.com)
                .map(|[x, y]| DVec2::new(x, y))
                .unwrap_or_else(|| js.iter().map(|&j| seed[j]).sum::<DVec2>() / js.len() as f64);
            let inertia = match spec.and_then(|m| m.inertia) {
                Some(i) => i,
                None if js.len() == 2 => mass * (seed[j1] - seed[j0]).length_squared() / 12.0,
                None => {
                    assert!(mass == 0.0, "a plate's inertia is given in these tests");
                    0.0
                }
            };
            let b = bodies.len();
            bodies.push(Body {
                name: l.id.clone(),
                frame: Frame2::Link(j0, j1),
                mass,
                inertia,
                com: local(seed[j0], seed[j1], com),
            });
            js.iter().for_each(|&j| sides[j].push(Some(b)));
        }
        let body_of = |bodies: &[Body], id: &str| bodies.iter().position(|b| b.name == id);
        let mut constraints = Vec::new();
        for s in &sketch.sliders {
            let joint = ix(&s.joint);
            let carrier = body_of(&bodies, &s.on);
            let block = match &s.block {
                Some(link) => body_of(&bodies, link).unwrap(),
                None => {
                    bodies.push(Body {
                        name: format!("{} block", s.id),
                        frame: Frame2::Block(joint, carrier),
                        mass: 0.0,
                        inertia: 0.0,
                        com: (0.0, 0.0),
                    });
                    sides[joint].push(Some(bodies.len() - 1));
                    bodies.len() - 1
                }
            };
            let through = match &s.through {
                LinePoint::Joint(j) => seed[ix(j)],
                LinePoint::At([x, y]) => DVec2::new(*x, *y),
            };
            let dir = match (&s.toward, s.angle_deg) {
                (Some(t), _) => (seed[ix(t)] - through).normalize(),
                (None, Some(deg)) => DVec2::from_angle(deg.to_radians()),
                _ => unreachable!(),
            };
            constraints.push(Constraint::Line {
                joint,
                block,
                carrier,
                normal: perp(dir),
            });
            constraints.push(Constraint::Parallel { block, carrier });
        }
        for (j, s) in sides.iter().enumerate() {
            for &other in &s[1..] {
                constraints.push(Constraint::Pin {
                    joint: j,
                    sides: [s[0], other],
                });
            }
        }
        for d in &sketch.drivers {
            let d = &DriverFields::from(d.clone());
            assert!(
                d.kind == DriverKind::Angle && d.end.is_none(),
                "angle drivers of links only"
            );
            constraints.push(Constraint::Drive {
                body: body_of(&bodies, d.link.as_ref().unwrap()).unwrap(),
            });
        }
        Lagrange {
            bodies,
            constraints,
            sides,
            seed,
            sketch: sketch.clone(),
            dynamics: dynamics.clone(),
        }
    }

    /// A body's kinematics at `sol` (joint p, v, a in sketch order).
    fn kin(&self, sol: &Solution, b: usize) -> Kin {
        let angle_of = |j0: usize, j1: usize| {
            let e = [
                sol.p[j1] - sol.p[j0],
                sol.v[j1] - sol.v[j0],
                sol.a[j1] - sol.a[j0],
            ];
            let e2 = e[0].length_squared();
            // Rigid: |e| constant, so ė = ω i e and ë = α i e − ω² e.
            (e, e[0].to_angle(), cross(e[0], e[1]) / e2, cross(e[0], e[2]) / e2)
        };
        match self.bodies[b].frame {
            Frame2::Link(j0, j1) => {
                let (e, angle, omega, alpha) = angle_of(j0, j1);
                Kin {
                    p0: [sol.p[j0], sol.v[j0], sol.a[j0]],
                    e,
                    angle,
                    omega,
                    alpha,
                }
            }
            Frame2::Block(j, carrier) => {
                let (angle, omega, alpha) = match carrier.map(|c| self.kin(sol, c)) {
                    Some(k) => (k.angle, k.omega, k.alpha),
                    None => (0.0, 0.0, 0.0),
                };
                Kin {
                    p0: [sol.p[j], sol.v[j], sol.a[j]],
                    e: [DVec2::ZERO; 3],
                    angle,
                    omega,
                    alpha,
                }
            }
        }
    }

    /// The sketch angle of a body's frame.
    fn seed_angle(&self, b: usize) -> f64 {
        match self.bodies[b].frame {
            Frame2::Link(j0, j1) => (self.seed[j1] - self.seed[j0]).to_angle(),
            Frame2::Block(_, c) => c.map_or(0.0, |c| self.seed_angle(c)),
        }
    }

    fn resolve(&self, a: &Attachment) -> At {
        match a {
            Attachment::Joint(j) => At::Joint(self.joint(j)),
            Attachment::Point { link, at } => self.point(link, DVec2::new(at[0], at[1])),
        }
    }

    fn joint(&self, id: &str) -> usize {
        self.sketch.joints.iter().position(|j| j.id == id).unwrap()
    }

    fn point(&self, link: &str, p: DVec2) -> At {
        match self.bodies.iter().position(|b| b.name == link) {
            Some(b) => match self.bodies[b].frame {
                Frame2::Link(j0, j1) => At::Point(b, local(self.seed[j0], self.seed[j1], p)),
                Frame2::Block(..) => unreachable!(),
            },
            None => At::Fixed(p),
        }
    }

    /// Position and velocity of a place.
    fn place(&self, sol: &Solution, at: At) -> (DVec2, DVec2) {
        match at {
            At::Joint(j) => (sol.p[j], sol.v[j]),
            At::Point(b, ab) => {
                let [p, v, _] = self.kin(sol, b).at(ab);
                (p, v)
            }
            At::Fixed(p) => (p, DVec2::ZERO),
        }
    }

    /// The multipliers at `sol` and `time`, read as pin forces, slider forces and driver torques.
    pub fn solve(&self, sol: &Solution, time: f64, inertial: bool) -> Option<Reactions> {
        let nb = self.bodies.len();
        let n = 3 * nb;
        let kins: Vec<Kin> = (0..nb).map(|b| self.kin(sol, b)).collect();
        let g_of = |b: usize| kins[b].at(self.bodies[b].com)[0];
        // A vector of the sketch turned as body `b` (the ground: not at all) has turned since.
        let turned = |b: Side, v: DVec2| match b {
            Some(b) => DVec2::from_angle(kins[b].angle - self.seed_angle(b)).rotate(v),
            None => v,
        };
        // Rows of Φ_q: per constraint, its rows as (body, [∂/∂x, ∂/∂y, ∂/∂φ]) entries.
        let mut rows: Vec<Vec<(usize, [f64; 3])>> = Vec::new();
        let point_row = |b: usize, q: DVec2, dir: DVec2, sign: f64| {
            (b, [sign * dir.x, sign * dir.y, sign * dir.dot(perp(q - g_of(b)))])
        };
        for c in &self.constraints {
            match *c {
                Constraint::Pin { joint, sides } => {
                    let q = sol.p[joint];
                    for dir in [DVec2::X, DVec2::Y] {
                        let mut r = Vec::new();
                        if let Some(b) = sides[1] {
                            r.push(point_row(b, q, dir, 1.0));
                        }
                        if let Some(b) = sides[0] {
                            r.push(point_row(b, q, dir, -1.0));
                        }
                        rows.push(r);
                    }
                }
                Constraint::Line {
                    joint,
                    block,
                    carrier,
                    normal,
                } => {
                    let nrm = turned(carrier, normal);
                    let q = sol.p[joint];
                    let mut r = vec![point_row(block, q, nrm, 1.0)];
                    if let Some(c) = carrier {
                        r.push(point_row(c, q, nrm, -1.0));
                    }
                    rows.push(r);
                }
                Constraint::Parallel { block, carrier } => {
                    let mut r = vec![(block, [0.0, 0.0, 1.0])];
                    if let Some(c) = carrier {
                        r.push((c, [0.0, 0.0, -1.0]));
                    }
                    rows.push(r);
                }
                Constraint::Drive { body } => rows.push(vec![(body, [0.0, 0.0, 1.0])]),
            }
        }
        if rows.len() != n {
            return None;
        }
        // Φ_qᵀ (n × n), and the applied forces less M q̈.
        let mut a = vec![0.0; n * n];
        for (k, r) in rows.iter().enumerate() {
            for &(b, d) in r {
                for i in 0..3 {
                    a[(3 * b + i) * n + k] += d[i];
                }
            }
        }
        let mut rhs = vec![0.0; n];
        let grav = self
            .dynamics
            .gravity
            .map_or(DVec2::ZERO, |g| DVec2::new(g[0], g[1]));
        for (b, body) in self.bodies.iter().enumerate() {
            let acc = kins[b].at(body.com)[2];
            let (ma, ia) = if inertial {
                (body.mass * acc, body.inertia * kins[b].alpha)
            } else {
                (DVec2::ZERO, 0.0)
            };
            let f = body.mass * grav - ma;
            rhs[3 * b] += f.x;
            rhs[3 * b + 1] += f.y;
            rhs[3 * b + 2] -= ia;
        }
        // Known forces: at a point of a body, or at a joint (on its first side).
        let mut at_joint = vec![DVec2::ZERO; self.seed.len()];
        let force = |rhs: &mut [f64], at: At, f: DVec2, at_joint: &mut [DVec2]| {
            let (b, p) = match at {
                At::Joint(j) => {
                    at_joint[j] += f;
                    match self.sides[j][0] {
                        Some(b) => (b, sol.p[j]),
                        None => return,
                    }
                }
                At::Point(b, ab) => (b, kins[b].at(ab)[0]),
                At::Fixed(_) => return,
            };
            rhs[3 * b] += f.x;
            rhs[3 * b + 1] += f.y;
            rhs[3 * b + 2] += cross(p - g_of(b), f);
        };
        let body_of = |id: &str| self.bodies.iter().position(|b| b.name == id);
        for l in &self.dynamics.loads {
            let k = l.time_table.as_ref().map_or(1.0, |t| table_at(t, time));
            if let (Some(f), Some(j)) = (l.force, &l.joint) {
                let f = k * DVec2::new(f[0], f[1]);
                let f = match (l.frame, &l.link) {
                    (Some(LoadFrame::Link), Some(link)) => {
                        let b = body_of(link).unwrap();
                        turned(Some(b), f)
                    }
                    _ => f,
                };
                force(&mut rhs, At::Joint(self.joint(j)), f, &mut at_joint);
            } else if let (Some(f), Some(p), Some(link)) = (l.force, l.point, &l.link) {
                let b = body_of(link).unwrap();
                let mut f = k * DVec2::new(f[0], f[1]);
                if l.frame == Some(LoadFrame::Link) {
                    f = turned(Some(b), f);
                }
                force(
                    &mut rhs,
                    self.point(link, DVec2::new(p[0], p[1])),
                    f,
                    &mut at_joint,
                );
            } else if let (Some(t), Some(link)) = (l.torque, &l.link) {
                rhs[3 * body_of(link).unwrap() + 2] += k * t;
            } else if let Some(id) = &l.slider {
                let s = self.sketch.sliders.iter().find(|s| &s.id == id).unwrap();
                let (j, carrier) = (self.joint(&s.joint), body_of(&s.on));
                let block = match &s.block {
                    Some(link) => body_of(link).unwrap(),
                    None => body_of(&format!("{id} block")).unwrap(),
                };
                let through = match &s.through {
                    LinePoint::Joint(t) => self.seed[self.joint(t)],
                    LinePoint::At([x, y]) => DVec2::new(*x, *y),
                };
                let dir = match (&s.toward, s.angle_deg) {
                    (Some(t), _) => (self.seed[self.joint(t)] - through).normalize(),
                    (None, Some(deg)) => DVec2::from_angle(deg.to_radians()),
                    _ => unreachable!(),
                };
                // The line's point and direction now: fixed, or carried by the carrier.
                let (through, u) = match carrier {
                    Some(c) => {
                        let Frame2::Link(j0, j1) = self.bodies[c].frame else {
                            unreachable!()
                        };
                        let turn = DVec2::from_angle(kins[c].angle - self.seed_angle(c));
                        (
                            kins[c].at(local(self.seed[j0], self.seed[j1], through))[0],
                            turn.rotate(dir),
                        )
                    }
                    None => (through, dir),
                };
                let travel = (sol.p[j] - through).dot(u);
                let f = k
                    * l.along
                        .unwrap_or_else(|| table_at(l.along_table.as_ref().unwrap(), travel))
                    * u;
                let p = sol.p[j];
                for (b, sign) in [(Some(block), 1.0), (carrier, -1.0)] {
                    if let Some(b) = b {
                        rhs[3 * b] += sign * f.x;
                        rhs[3 * b + 1] += sign * f.y;
                        rhs[3 * b + 2] += cross(p - g_of(b), sign * f);
                    }
                }
            } else {
                panic!("load {l:?}");
            }
        }
        for s in &self.dynamics.springs {
            let ends = [self.resolve(&s.from), self.resolve(&s.to)];
            let (p0, _) = self.place(sol, ends[0]);
            let (p1, _) = self.place(sol, ends[1]);
            let free = s.free_length.unwrap_or_else(|| {
                let at = |a: &Attachment| match a {
                    Attachment::Joint(j) => self.seed[self.joint(j)],
                    Attachment::Point { at, .. } => DVec2::new(at[0], at[1]),
                };
                (at(&s.to) - at(&s.from)).length()
            });
            let d = p1 - p0;
            let t = s.stiffness * (d.length() - free) * d.normalize_or_zero();
            force(&mut rhs, ends[0], t, &mut at_joint);
            force(&mut rhs, ends[1], -t, &mut at_joint);
        }
        for d in &self.dynamics.dampers {
            if let (Some(from), Some(to)) = (&d.from, &d.to) {
                let ends = [self.resolve(from), self.resolve(to)];
                let (p0, v0) = self.place(sol, ends[0]);
                let (p1, v1) = self.place(sol, ends[1]);
                let u = (p1 - p0).normalize_or_zero();
                let f = d.coefficient * u.dot(v1 - v0) * u;
                force(&mut rhs, ends[0], f, &mut at_joint);
                force(&mut rhs, ends[1], -f, &mut at_joint);
            } else {
                let [a, b] = d.links.as_ref().unwrap();
                let w = |id: &str| body_of(id).map_or(0.0, |k| kins[k].omega);
                let t = -d.coefficient * (w(a) - w(b));
                if let Some(k) = body_of(a) {
                    rhs[3 * k + 2] += t;
                }
                if let Some(k) = body_of(b) {
                    rhs[3 * k + 2] -= t;
                }
            }
        }
        if !gauss(n, &mut a, &mut rhs) {
            return None;
        }
        let lambda = rhs;
        let name = |s: Side| s.map_or("ground".to_string(), |b| self.bodies[b].name.clone());
        let mut out = Reactions::default();
        let mut k = 0;
        for c in &self.constraints {
            match *c {
                Constraint::Pin { joint, sides } => {
                    // −λ on the second side, +λ on the first; the first also takes the loads at J.
                    let l = DVec2::new(lambda[k], lambda[k + 1]);
                    k += 2;
                    out.pins.push((joint, name(sides[1]), -l));
                    match out
                        .pins
                        .iter_mut()
                        .find(|(j, s, _)| *j == joint && *s == name(sides[0]))
                    {
                        Some(entry) => entry.2 += l,
                        None => out.pins.push((joint, name(sides[0]), l + at_joint[joint])),
                    }
                }
                Constraint::Line {
                    joint: _,
                    block,
                    carrier,
                    normal,
                } => {
                    let nrm = turned(carrier, normal);
                    let id = self.sketch_slider_of(block);
                    out.sliders.push((id, -lambda[k] * nrm, 0.0));
                    k += 1;
                }
                Constraint::Parallel { .. } => {
                    out.sliders.last_mut().unwrap().2 = -lambda[k];
                    k += 1;
                }
                Constraint::Drive { .. } => {
                    out.efforts.push(-lambda[k]);
                    k += 1;
                }
            }
        }
        // A joint of one body only passes its loads on to it.
        for (j, s) in self.sides.iter().enumerate() {
            if let [Some(b)] = s[..] {
                out.pins.push((j, name(Some(b)), at_joint[j]));
            }
        }
        Some(out)
    }

    fn sketch_slider_of(&self, block: usize) -> String {
        let name = &self.bodies[block].name;
        (self.sketch.sliders.iter())
            .find(|s| s.block.as_ref() == Some(name) || format!("{} block", s.id) == *name)
            .unwrap()
            .id
            .clone()
    }
}
