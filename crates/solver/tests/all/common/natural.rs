//! An independent solver for the differential tests: natural coordinates. It shares nothing with
//! nbar's loop method but the sketch it reads.
//!
//! The unknowns q are the (x, y) of every joint. Each part of the sketch is a constraint Φᵢ(q, t) = 0:
//! - a ground joint: p − p₀ = 0;
//! - a rigid link over joints j₀, j₁, …: |p₁ − p₀|² − L² = 0, and every further joint a fixed
//!   combination of the first two, pₖ − p₀ − aₖ(p₁ − p₀) − bₖ·i(p₁ − p₀) = 0 (no mirror image);
//! - a slider: the joint on its carrier's line, (Q − P) × d = 0, with d fixed on the carrier; with
//!   a block (a prismatic pair between two bodies), the block's first edge e kept at its sketched
//!   angle to the carrier, e × d_e = 0 with d_e that edge's direction fixed on the carrier;
//! - an angle driver: the driven edge e = p_toward − p_about along e^{iθ(t)}: e^{iθ} × e = 0 (and the
//!   root with e·e^{iθ} > 0 is kept by continuation);
//! - a length driver: (Q − P)·d/|d| − s(t) = 0 for a slider, |p₁ − p₀|² − s(t)² = 0 for a link;
//! - a driver of an open chain's free end E from its base B: its angle, e^{iθ(t)} × (E − B) = 0; its
//!   length, |E − B|² − s(t)² = 0; a line, E − (P₀ + s(t)·u) = 0; a circle, E − (C + ρe^{iψ(t)}) = 0
//!   (nothing of the virtual vector: the chain's joints are the unknowns, as for any other driver).
//!
//! Positions by Newton–Raphson on Φ(q, t) = 0 from the previous solution; velocities from
//! Φ_q q̇ = −Φ_t, accelerations from Φ_q q̈ = −d²/ds² Φ(q + s q̇, t + s)|ₛ₌₀. Every derivative is exact:
//! the constraints are evaluated on second-order jets (truncated Taylor numbers), and the linear
//! systems are solved by Gaussian elimination with full pivoting.
#![allow(dead_code, clippy::unwrap_used)]

use std::ops::{Add, Mul, Neg, Sub};

use glam::DVec2;
use nbar_solver::{DriverValue, Sketch, format::DriverFields, format::DriverKind};

/// A second-order jet: f, f′ and f″ along one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet {
    f: f64,
    d: f64,
    dd: f64,
}

impl Jet {
    fn c(f: f64) -> Jet {
        Jet { f, d: 0.0, dd: 0.0 }
    }
    fn sin(self) -> Jet {
        let (s, c) = self.f.sin_cos();
        Jet {
            f: s,
            d: c * self.d,
            dd: -s * self.d * self.d + c * self.dd,
        }
    }
    fn cos(self) -> Jet {
        let (s, c) = self.f.sin_cos();
        Jet {
            f: c,
            d: -s * self.d,
            dd: -c * self.d * self.d - s * self.dd,
        }
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet {
            f: self.f + o.f,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}
impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        Jet {
            f: self.f - o.f,
            d: self.d - o.d,
            dd: self.dd - o.dd,
        }
    }
}
impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        Jet {
            f: self.f * o.f,
            d: self.d * o.f + self.f * o.d,
            dd: self.dd * o.f + 2.0 * self.d * o.d + self.f * o.dd,
        }
    }
}
impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        Jet {
            f: -self.f,
            d: -self.d,
            dd: -self.dd,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct P {
    x: Jet,
    y: Jet,
}
impl P {
    fn sub(self, o: P) -> P {
        P {
            x: self.x - o.x,
            y: self.y - o.y,
        }
    }
    fn dot(self, o: P) -> Jet {
        self.x * o.x + self.y * o.y
    }
    fn cross(self, o: P) -> Jet {
        self.x * o.y - self.y * o.x
    }
    /// a·self + b·i·self.
    fn combo(self, a: f64, b: f64) -> P {
        P {
            x: Jet::c(a) * self.x - Jet::c(b) * self.y,
            y: Jet::c(a) * self.y + Jet::c(b) * self.x,
        }
    }
    fn add(self, o: P) -> P {
        P {
            x: self.x + o.x,
            y: self.y + o.y,
        }
    }
}

/// A point fixed on a body: the ground (a constant) or p₀ + a(p₁ − p₀) + b·i(p₁ − p₀) of a link's
/// first two joints.
#[derive(Debug, Clone, Copy)]
enum Fixed {
    Ground(DVec2),
    On { j0: usize, j1: usize, a: f64, b: f64 },
}

/// A direction fixed on a body: constant, or a(p₁ − p₀) + b·i(p₁ − p₀).
#[derive(Debug, Clone, Copy)]
enum Direction {
    Ground(DVec2),
    On { j0: usize, j1: usize, a: f64, b: f64 },
}

#[derive(Debug, Clone)]
enum Constraint {
    Fix(usize, DVec2),
    Distance(usize, usize, f64),
    Plate {
        j0: usize,
        j1: usize,
        k: usize,
        a: f64,
        b: f64,
    },
    OnLine {
        joint: usize,
        point: Fixed,
        dir: Direction,
    },
    Angle {
        about: usize,
        toward: usize,
        driver: usize,
    },
    SliderTravel {
        joint: usize,
        point: Fixed,
        dir: Direction,
        norm: f64,
        driver: usize,
    },
    LinkLength {
        a: usize,
        b: usize,
        driver: usize,
    },
    /// The edge j0 → j1 along a direction fixed on a body: (p₁ − p₀) × d = 0.
    Parallel {
        j0: usize,
        j1: usize,
        dir: Direction,
    },
    EndAngle {
        joint: usize,
        base: DVec2,
        driver: usize,
    },
    EndLength {
        joint: usize,
        base: DVec2,
        driver: usize,
    },
    /// E on the smooth curve through a table of points, at its parameter s (the curve nbar's
    /// `Spline` makes: the table's interpolation is shared, the chain's kinematics not).
    EndCurve {
        joint: usize,
        curve: Box<nbar_solver::spline::Spline>,
        driver: usize,
    },
    /// E = start + s·dir (`circle` false) or E = start + radius·e^{is} (`circle` true: `start` the
    /// centre).
    EndPath {
        joint: usize,
        start: DVec2,
        dir: DVec2,
        radius: f64,
        circle: bool,
        driver: usize,
    },
}

/// The natural-coordinate model of a sketch.
#[derive(Debug, Clone)]
pub struct Natural {
    /// Joint ids, in sketch order (the order of `q`).
    pub ids: Vec<String>,
    constraints: Vec<Constraint>,
    rows: usize,
}

/// The solution at one input: per joint position, velocity, acceleration.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Positions.
    pub p: Vec<DVec2>,
    /// Velocities.
    pub v: Vec<DVec2>,
    /// Accelerations.
    pub a: Vec<DVec2>,
    /// Φ_q there (row-major), for [`Solution::cond`].
    jac: Vec<f64>,
    /// The sign of det Φ_q: constant along a branch, it changes only where the branch passes a
    /// singular pose, so a step that changes it has jumped branches or crossed a change point.
    pub det_sign: f64,
}

fn local(p0: DVec2, p1: DVec2, q: DVec2) -> (f64, f64) {
    // q − p0 = a e + b i e with e = p1 − p0.
    let e = p1 - p0;
    let d = q - p0;
    let e2 = e.length_squared();
    ((d.dot(e)) / e2, (e.x * d.y - e.y * d.x) / e2)
}

impl Natural {
    /// Builds the model; the sketch must list its drivers (see `Sketch::with_default_drivers`).
    pub fn new(sketch: &Sketch) -> Natural {
        let ids: Vec<String> = sketch.joints.iter().map(|j| j.id.clone()).collect();
        let ix = |id: &str| {
            ids.iter()
                .position(|x| x == id)
                .unwrap_or_else(|| panic!("joint {id}"))
        };
        let seed: Vec<DVec2> = sketch.joints.iter().map(|j| DVec2::new(j.x, j.y)).collect();
        let mut ground: Vec<bool> = sketch.joints.iter().map(|j| j.ground).collect();
        for l in &sketch.links {
            if l.ground {
                for j in &l.joints {
                    ground[ix(j)] = true;
                }
            }
        }
        let mut c = Vec::new();
        for (k, g) in ground.iter().enumerate() {
            if *g {
                c.push(Constraint::Fix(k, seed[k]));
            }
        }
        // Bodies: each link's first two joints (ground links: fixed).
        let mut frame: Vec<(String, Option<(usize, usize)>)> = vec![("ground".into(), None)];
        for l in &sketch.links {
            let js: Vec<usize> = l.joints.iter().map(|j| ix(j)).collect();
            let all_ground = js.iter().all(|&j| ground[j]);
            if l.ground || (all_ground && !l.extensible) {
                frame.push((l.id.clone(), None));
                continue;
            }
            frame.push((l.id.clone(), Some((js[0], js[1]))));
            if !l.extensible {
                c.push(Constraint::Distance(
                    js[0],
                    js[1],
                    (seed[js[1]] - seed[js[0]]).length(),
                ));
            }
            for &k in &js[2..] {
                let (a, b) = local(seed[js[0]], seed[js[1]], seed[k]);
                c.push(Constraint::Plate {
                    j0: js[0],
                    j1: js[1],
                    k,
                    a,
                    b,
                });
            }
        }
        let body = |id: &str| {
            frame
                .iter()
                .find(|(f, _)| f == id)
                .unwrap_or_else(|| panic!("body {id}"))
                .1
        };
        let mut sliders = Vec::new();
        for s in &sketch.sliders {
            let joint = ix(&s.joint);
            // The line's point: a joint's sketch position, or the point itself (a slot offset from
            // the carrier's joints), fixed in the carrier's frame either way.
            let through = match &s.through {
                nbar_solver::format::LinePoint::Joint(j) => seed[ix(j)],
                nbar_solver::format::LinePoint::At([x, y]) => DVec2::new(*x, *y),
            };
            let dir_world = match (&s.toward, s.angle_deg) {
                (Some(t), _) => (seed[ix(t)] - through).normalize(),
                (None, Some(deg)) => DVec2::from_angle(deg.to_radians()),
                (None, None) => panic!("slider {} without a direction", s.id),
            };
            let (point, dir) = match body(&s.on) {
                None => (Fixed::Ground(through), Direction::Ground(dir_world)),
                Some((j0, j1)) => {
                    let (a, b) = local(seed[j0], seed[j1], through);
                    // Direction d = α e + β i e with e = p1 − p0 in the sketch.
                    let e = seed[j1] - seed[j0];
                    let e2 = e.length_squared();
                    let (da, db) = (
                        dir_world.dot(e) / e2,
                        (e.x * dir_world.y - e.y * dir_world.x) / e2,
                    );
                    (Fixed::On { j0, j1, a, b }, Direction::On { j0, j1, a: da, b: db })
                }
            };
            sliders.push((s.id.clone(), joint, point, dir));
            c.push(Constraint::OnLine { joint, point, dir });
            if let Some(block) = &s.block {
                let l = sketch.links.iter().find(|l| &l.id == block).unwrap();
                let (j0, j1) = (ix(&l.joints[0]), ix(&l.joints[1]));
                let e = seed[j1] - seed[j0];
                let dir = match body(&s.on) {
                    None => Direction::Ground(e),
                    Some((c0, c1)) => {
                        let f = seed[c1] - seed[c0];
                        let f2 = f.length_squared();
                        Direction::On {
                            j0: c0,
                            j1: c1,
                            a: e.dot(f) / f2,
                            b: (f.x * e.y - f.y * e.x) / f2,
                        }
                    }
                };
                c.push(Constraint::Parallel { j0, j1, dir });
            }
        }
        for (d, spec) in sketch.drivers.iter().enumerate() {
            // The file's own fields, as the file gives them.
            let spec = &DriverFields::from(spec.clone());
            if let Some(end) = &spec.end {
                let joint = ix(end);
                let e = sketch
                    .ends
                    .iter()
                    .find(|e| &e.joint == end)
                    .expect("the end's base is listed");
                let base = match e.from.as_ref().expect("the end's base is given") {
                    nbar_solver::format::LinePoint::Joint(j) => seed[ix(j)],
                    nbar_solver::format::LinePoint::At([x, y]) => DVec2::new(*x, *y),
                };
                let at = |p: [f64; 2]| DVec2::new(p[0], p[1]);
                c.push(match spec.kind {
                    DriverKind::Angle => Constraint::EndAngle {
                        joint,
                        base,
                        driver: d,
                    },
                    DriverKind::Length => Constraint::EndLength {
                        joint,
                        base,
                        driver: d,
                    },
                    DriverKind::Line => Constraint::EndPath {
                        joint,
                        start: spec.start.map_or(seed[joint], at),
                        dir: DVec2::from_angle(spec.angle_deg.unwrap().to_radians()),
                        radius: 0.0,
                        circle: false,
                        driver: d,
                    },
                    DriverKind::Points => {
                        let points = spec.points.as_ref().unwrap().iter().map(|&p| at(p)).collect();
                        let curve = nbar_solver::spline::Spline::new(points, spec.closed).unwrap();
                        Constraint::EndCurve {
                            joint,
                            curve: Box::new(curve),
                            driver: d,
                        }
                    }
                    DriverKind::Circle => {
                        let centre = at(spec.centre.unwrap());
                        Constraint::EndPath {
                            joint,
                            start: centre,
                            dir: DVec2::ZERO,
                            radius: spec.radius.unwrap_or_else(|| (seed[joint] - centre).length()),
                            circle: true,
                            driver: d,
                        }
                    }
                });
                continue;
            }
            match spec.kind {
                DriverKind::Line | DriverKind::Circle | DriverKind::Points => {
                    panic!("a path driver names its end")
                }
                DriverKind::Angle => {
                    let link = spec.link.as_ref().unwrap();
                    let l = sketch.links.iter().find(|l| &l.id == link).unwrap();
                    let about = spec.about.clone().unwrap_or_else(|| l.joints[0].clone());
                    let toward = spec.toward.clone().unwrap_or_else(|| {
                        let i = l.joints.iter().position(|j| *j == about).unwrap();
                        l.joints[(i + 1) % l.joints.len()].clone()
                    });
                    c.push(Constraint::Angle {
                        about: ix(&about),
                        toward: ix(&toward),
                        driver: d,
                    });
                }
                DriverKind::Length => {
                    if let Some(sid) = &spec.slider {
                        let (_, joint, point, dir) = *sliders.iter().find(|s| &s.0 == sid).unwrap();
                        let norm = match dir {
                            Direction::Ground(d) => d.length(),
                            Direction::On { j0, j1, a, b } => {
                                (seed[j1] - seed[j0]).length() * (a * a + b * b).sqrt()
                            }
                        };
                        c.push(Constraint::SliderTravel {
                            joint,
                            point,
                            dir,
                            norm,
                            driver: d,
                        });
                    } else {
                        let link = spec.link.as_ref().unwrap();
                        let l = sketch.links.iter().find(|l| &l.id == link).unwrap();
                        c.push(Constraint::LinkLength {
                            a: ix(&l.joints[0]),
                            b: ix(&l.joints[1]),
                            driver: d,
                        });
                    }
                }
            }
        }
        let rows = c
            .iter()
            .map(|c| match c {
                Constraint::Fix(..)
                | Constraint::Plate { .. }
                | Constraint::EndPath { .. }
                | Constraint::EndCurve { .. } => 2,
                _ => 1,
            })
            .sum();
        Natural {
            ids,
            constraints: c,
            rows,
        }
    }

    /// Φ at jets of the coordinates `q` and the drivers `d`, into `out`.
    fn eval(&self, q: &[Jet], d: &[Jet], out: &mut Vec<Jet>) {
        out.clear();
        let p = |k: usize| P {
            x: q[2 * k],
            y: q[2 * k + 1],
        };
        let fixed = |f: Fixed| match f {
            Fixed::Ground(g) => P {
                x: Jet::c(g.x),
                y: Jet::c(g.y),
            },
            Fixed::On { j0, j1, a, b } => p(j0).add(p(j1).sub(p(j0)).combo(a, b)),
        };
        let direction = |f: Direction| match f {
            Direction::Ground(g) => P {
                x: Jet::c(g.x),
                y: Jet::c(g.y),
            },
            Direction::On { j0, j1, a, b } => p(j1).sub(p(j0)).combo(a, b),
        };
        for c in &self.constraints {
            match *c {
                Constraint::Fix(k, at) => {
                    out.push(p(k).x - Jet::c(at.x));
                    out.push(p(k).y - Jet::c(at.y));
                }
                Constraint::Distance(a, b, l) => {
                    let e = p(b).sub(p(a));
                    out.push(e.dot(e) - Jet::c(l * l));
                }
                Constraint::Plate { j0, j1, k, a, b } => {
                    let want = p(j0).add(p(j1).sub(p(j0)).combo(a, b));
                    out.push(p(k).x - want.x);
                    out.push(p(k).y - want.y);
                }
                Constraint::OnLine { joint, point, dir } => {
                    out.push(p(joint).sub(fixed(point)).cross(direction(dir)));
                }
                Constraint::Angle {
                    about,
                    toward,
                    driver,
                } => {
                    let e = p(toward).sub(p(about));
                    let u = P {
                        x: d[driver].cos(),
                        y: d[driver].sin(),
                    };
                    out.push(u.cross(e));
                }
                Constraint::SliderTravel {
                    joint,
                    point,
                    dir,
                    norm,
                    driver,
                } => {
                    let s = p(joint).sub(fixed(point)).dot(direction(dir));
                    out.push(s * Jet::c(1.0 / norm) - d[driver]);
                }
                Constraint::LinkLength { a, b, driver } => {
                    let e = p(b).sub(p(a));
                    out.push(e.dot(e) - d[driver] * d[driver]);
                }
                Constraint::EndCurve {
                    joint,
                    ref curve,
                    driver,
                } => {
                    let s = d[driver];
                    // E(s(t)): E′·ṡ and E″·ṡ² + E′·s̈ along the jet.
                    let Some([e, e1, e2]) = curve.eval(s.f) else {
                        out.push(Jet::c(f64::NAN));
                        out.push(Jet::c(f64::NAN));
                        continue;
                    };
                    let jet = |v: f64, v1: f64, v2: f64| Jet {
                        f: v,
                        d: v1 * s.d,
                        dd: v2 * s.d * s.d + v1 * s.dd,
                    };
                    out.push(p(joint).x - jet(e.x, e1.x, e2.x));
                    out.push(p(joint).y - jet(e.y, e1.y, e2.y));
                }
                Constraint::Parallel { j0, j1, dir } => {
                    out.push(p(j1).sub(p(j0)).cross(direction(dir)));
                }
                Constraint::EndAngle { joint, base, driver } => {
                    let e = p(joint).sub(fixed(Fixed::Ground(base)));
                    let u = P {
                        x: d[driver].cos(),
                        y: d[driver].sin(),
                    };
                    out.push(u.cross(e));
                }
                Constraint::EndLength { joint, base, driver } => {
                    let e = p(joint).sub(fixed(Fixed::Ground(base)));
                    out.push(e.dot(e) - d[driver] * d[driver]);
                }
                Constraint::EndPath {
                    joint,
                    start,
                    dir,
                    radius,
                    circle,
                    driver,
                } => {
                    let s = d[driver];
                    let (x, y) = if circle {
                        (
                            Jet::c(start.x) + Jet::c(radius) * s.cos(),
                            Jet::c(start.y) + Jet::c(radius) * s.sin(),
                        )
                    } else {
                        (
                            Jet::c(start.x) + Jet::c(dir.x) * s,
                            Jet::c(start.y) + Jet::c(dir.y) * s,
                        )
                    };
                    out.push(p(joint).x - x);
                    out.push(p(joint).y - y);
                }
            }
        }
    }

    /// Solves at the drivers' values, rates and accelerations `input`, by Newton from `guess` (joint
    /// positions). `None` when Newton does not converge (no assembly near the guess) or the
    /// constraints are singular there.
    pub fn solve(&self, input: &[DriverValue], guess: &[DVec2]) -> Option<Solution> {
        self.solve_within(input, guess, f64::INFINITY)
    }

    /// [`Natural::solve`], with each Newton step cut to at most `radius` (largest coordinate
    /// change): near a singular pose Φ_q is nearly singular at the guess, and a full step can throw
    /// the iterate onto another branch however good the guess; a capped step keeps it on the branch
    /// nearest the guess.
    pub fn solve_within(&self, input: &[DriverValue], guess: &[DVec2], radius: f64) -> Option<Solution> {
        let n = 2 * guess.len();
        assert_eq!(self.rows, n, "the natural model must be square");
        let scale = guess.iter().fold(1e-300f64, |m, p| m.max(p.abs().max_element()));
        let mut q: Vec<f64> = guess.iter().flat_map(|p| [p.x, p.y]).collect();
        let dvals: Vec<Jet> = input.iter().map(|d| Jet::c(d.value)).collect();
        let mut out = Vec::with_capacity(n);
        let mut jac = vec![0.0; n * n];
        let mut f = vec![0.0; n];
        let mut converged = false;
        let mut polish = 0;
        for _ in 0..100 {
            self.jacobian(&q, &dvals, &mut jac, &mut f, &mut out);
            let norm = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let mut dq: Vec<f64> = f.iter().map(|x| -x).collect();
            if !gauss(n, &mut jac.clone(), &mut dq) {
                return None;
            }
            let mut step = dq.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let cut = if step > radius { radius / step } else { 1.0 };
            step *= cut;
            for (x, d) in q.iter_mut().zip(&dq) {
                *x += cut * d;
            }
            // Converged once a step is at rounding level; two more steps polish it.
            if step <= 1e-12 * scale || norm <= 1e-300 {
                converged = true;
                polish += 1;
                if polish > 2 {
                    break;
                }
            }
            if step > 1e3 * scale {
                return None;
            }
        }
        // One more Newton step at rounding level is harmless; check the residual.
        self.jacobian(&q, &dvals, &mut jac, &mut f, &mut out);
        let norm = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if !converged && norm > 1e-12 * scale * scale {
            return None;
        }
        // Keep the driven edges pointing along e^{iθ}, not against it.
        for c in &self.constraints {
            if let Constraint::Angle {
                about,
                toward,
                driver,
            } = *c
            {
                let e = DVec2::new(q[2 * toward] - q[2 * about], q[2 * toward + 1] - q[2 * about + 1]);
                if e.dot(DVec2::from_angle(input[driver].value)) < 0.0 {
                    return None;
                }
            }
            if let Constraint::EndAngle { joint, base, driver } = *c {
                let e = DVec2::new(q[2 * joint], q[2 * joint + 1]) - base;
                if e.dot(DVec2::from_angle(input[driver].value)) < 0.0 {
                    return None;
                }
            }
        }
        // Velocities: Φ_q q̇ = −Φ_t.
        let qj: Vec<Jet> = q.iter().map(|&x| Jet::c(x)).collect();
        let dt: Vec<Jet> = input
            .iter()
            .map(|d| Jet {
                f: d.value,
                d: d.rate,
                dd: d.accel,
            })
            .collect();
        self.eval(&qj, &dt, &mut out);
        let mut qd: Vec<f64> = out.iter().map(|j| -j.d).collect();
        if !gauss(n, &mut jac.clone(), &mut qd) {
            return None;
        }
        // Accelerations: Φ_q q̈ = −d²/ds² Φ(q + s q̇, t + s).
        let qs: Vec<Jet> = q
            .iter()
            .zip(&qd)
            .map(|(&x, &v)| Jet { f: x, d: v, dd: 0.0 })
            .collect();
        self.eval(&qs, &dt, &mut out);
        let mut qdd: Vec<f64> = out.iter().map(|j| -j.dd).collect();
        if !gauss(n, &mut jac.clone(), &mut qdd) {
            return None;
        }
        let pts = |x: &[f64]| (0..n / 2).map(|k| DVec2::new(x[2 * k], x[2 * k + 1])).collect();
        Some(Solution {
            p: pts(&q),
            v: pts(&qd),
            a: pts(&qdd),
            det_sign: det_sign(n, &jac),
            jac,
        })
    }

    fn jacobian(&self, q: &[f64], d: &[Jet], jac: &mut [f64], f: &mut [f64], out: &mut Vec<Jet>) {
        let n = q.len();
        let mut qj: Vec<Jet> = q.iter().map(|&x| Jet::c(x)).collect();
        for col in 0..n {
            qj[col].d = 1.0;
            self.eval(&qj, d, out);
            for (row, j) in out.iter().enumerate() {
                jac[row * n + col] = j.d;
                f[row] = j.f;
            }
            qj[col].d = 0.0;
        }
    }
}

/// The sign of det A (row-major n×n), by elimination with partial pivoting: the product of the
/// pivots' signs and of one −1 per row swap.
pub fn det_sign(n: usize, a: &[f64]) -> f64 {
    let mut m = a.to_vec();
    let mut sign = 1.0;
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))
            .unwrap_or(k);
        if m[p * n + k] == 0.0 {
            return 0.0;
        }
        if p != k {
            for c in 0..n {
                m.swap(k * n + c, p * n + c);
            }
            sign = -sign;
        }
        if m[k * n + k] < 0.0 {
            sign = -sign;
        }
        for r in k + 1..n {
            let f = m[r * n + k] / m[k * n + k];
            for c in k..n {
                m[r * n + c] -= f * m[k * n + c];
            }
        }
    }
    sign
}

/// Solves A x = b (row-major n×n) by Gaussian elimination with full pivoting; `b` becomes x. False if
/// singular.
pub fn gauss(n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    let big = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut col: Vec<usize> = (0..n).collect();
    for k in 0..n {
        let (mut pr, mut pc, mut best) = (k, k, -1.0);
        for r in k..n {
            for c in k..n {
                let v = a[r * n + c].abs();
                if v > best {
                    (pr, pc, best) = (r, c, v);
                }
            }
        }
        // Only an exactly singular matrix is refused: the march steps close to singular poses (within
        // 1e-9 of a change point), where a solution of condition 1e9 is still a good continuation.
        if !(best > 1e-300 * big) {
            return false;
        }
        if pr != k {
            for c in 0..n {
                a.swap(k * n + c, pr * n + c);
            }
            b.swap(k, pr);
        }
        if pc != k {
            for r in 0..n {
                a.swap(r * n + k, r * n + pc);
            }
            col.swap(k, pc);
        }
        for r in k + 1..n {
            let m = a[r * n + k] / a[k * n + k];
            if m != 0.0 {
                for c in k..n {
                    a[r * n + c] -= m * a[k * n + c];
                }
                b[r] -= m * b[k];
            }
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let mut s = b[k];
        for c in k + 1..n {
            s -= a[k * n + c] * x[c];
        }
        x[k] = s / a[k * n + k];
    }
    for k in 0..n {
        b[col[k]] = x[k];
    }
    true
}

impl Solution {
    /// The condition number ‖Φ_q‖∞·‖Φ_q⁻¹‖∞ of the constraints there: the solution's accuracy is
    /// about ε times it. (Computed on demand: n solves.)
    pub fn cond(&self) -> f64 {
        let n = 2 * self.p.len();
        // Rows equilibrated (each scaled to a largest entry of 1), so that the number does not depend
        // on the mechanism's scale: fixed-joint rows have entries 1, distance rows 2L.
        let mut jac = self.jac.clone();
        for r in 0..n {
            let big = jac[r * n..r * n + n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if big > 0.0 {
                for x in &mut jac[r * n..r * n + n] {
                    *x /= big;
                }
            }
        }
        let norm = |m: &[f64]| {
            (0..n)
                .map(|r| m[r * n..r * n + n].iter().map(|x| x.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let mut inv = vec![0.0; n * n];
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            if !gauss(n, &mut jac.clone(), &mut e) {
                return f64::INFINITY;
            }
            for r in 0..n {
                inv[r * n + c] = e[r];
            }
        }
        norm(&jac) * norm(&inv)
    }
}

/// Marches the natural solution from `from` at time `t0` to time `t1` (`input_at` gives the drivers),
/// in steps that halve until each continues the motion: the sign of det Φ_q unchanged (the same
/// branch; a change is accepted only once the step is below 1e-7 of the original, a change point),
/// the end within 5 % of the step's largest joint displacement of the second-order prediction from
/// the start, and the start within it of the prediction back from the end. `None` when no step, however small, reaches an assembly that continues the motion (a limit).
pub fn march(
    natural: &Natural,
    input_at: &dyn Fn(f64) -> Vec<DriverValue>,
    from: &Solution,
    t0: f64,
    t1: f64,
    size: f64,
) -> Option<Solution> {
    fn go(
        n: &Natural,
        input_at: &dyn Fn(f64) -> Vec<DriverValue>,
        from: &Solution,
        t0: f64,
        t1: f64,
        size: f64,
        depth: u32,
    ) -> Option<Solution> {
        let h = t1 - t0;
        let guess: Vec<DVec2> = (0..from.p.len())
            .map(|k| from.p[k] + from.v[k] * h + 0.5 * from.a[k] * h * h)
            .collect();
        if let Some(sol) = n.solve(&input_at(t1), &guess) {
            let (mut moved, mut miss) = (0.0f64, 0.0f64);
            for k in 0..sol.p.len() {
                let ahead = from.p[k] + h * (from.v[k] + 0.5 * h * from.a[k]);
                let back = sol.p[k] - h * (sol.v[k] - 0.5 * h * sol.a[k]);
                moved = moved.max((sol.p[k] - from.p[k]).length());
                miss = miss
                    .max((ahead - sol.p[k]).length())
                    .max((back - from.p[k]).length());
            }
            let same_branch = sol.det_sign == from.det_sign;
            let fits = miss <= 0.05 * moved + 1e-12 * size;
            // A change of branch is taken only across a change point, in one step short enough for the
            // prediction to tell the branch whose velocity is continuous (it misses by O(h²), the other
            // by O(1)) and long enough to clear the poses next to it, where the constraints are too
            // ill-conditioned to tell the branches apart.
            let vmax = from.v.iter().fold(1e-300f64, |m, v| m.max(v.length()));
            let velocity_fits =
                (0..sol.v.len()).all(|k| (sol.v[k] - from.v[k] - h * from.a[k]).length() <= 0.02 * vmax);
            let crossing = depth <= 18 && fits && velocity_fits;
            if (same_branch && fits) || crossing {
                return Some(sol);
            }
        }
        if depth == 0 {
            return None;
        }
        // Split the step at its middle, unless that lands next to a singular pose (κ > 1e5, and a
        // hundred times the start's) and a split at 0.3 or 0.7 of the step lands a hundred times
        // better conditioned: next to a
        // change point the accelerations are good only to ε·κ³, and the next half's predictions
        // would miss.
        let mid = 0.5 * (t0 + t1);
        let half = go(n, input_at, from, t0, mid, size, depth - 1)?;
        let kappa = half.cond();
        if kappa > 1e5 && kappa > 100.0 * from.cond() {
            for frac in [0.3, 0.7] {
                let other_mid = t0 + frac * h;
                if let Some(other) = go(n, input_at, from, t0, other_mid, size, depth - 1)
                    && other.cond() < 1e-2 * kappa
                    && let Some(end) = go(n, input_at, &other, other_mid, t1, size, depth - 1)
                {
                    return Some(end);
                }
            }
        }
        go(n, input_at, &half, mid, t1, size, depth - 1)
    }
    go(natural, input_at, from, t0, t1, size, 24)
}
