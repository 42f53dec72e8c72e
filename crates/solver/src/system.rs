//! The internal loop system both file forms compile to: link vectors r·e^{iθ}, their scalar variables,
//! the closed loops Σ sᵢ rᵢ e^{iθᵢ} = 0 (sᵢ = ±1), the drivers, and the joints the vectors connect.
//!
//! A vector's length is fixed or a length variable; its angle is fixed or an angle variable plus a
//! constant offset (θ = φ + c), which is how every vector of one rigid body shares one unknown angle.
//! Angles are counter-clockwise from +x, in radians.

use glam::DVec2;

pub use crate::index::{AngleVar, DriverId, JointId, LengthVar, VectorId};

/// Where a vector's length comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Length {
    /// A constant length.
    Fixed(f64),
    /// A length variable (a slider's travel, an extensible link).
    Var(LengthVar),
}

/// Where a vector's angle comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Angle {
    /// A constant angle (rad).
    Fixed(f64),
    /// θ = φ + offset, with φ the angle variable `var` (index into [`LoopSystem::angles`]).
    Var {
        /// The angle variable.
        var: AngleVar,
        /// The constant offset (rad).
        offset: f64,
    },
}

/// What a vector stands for in the sketch; used to convert between the two file forms.
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// A fixed vector between two ground joints.
    Ground,
    /// An edge of a rigid link.
    Link {
        /// The link's id.
        link: String,
    },
    /// The travel of a slider: from a point of its carrier (ground or a link) to the sliding joint.
    Slider {
        /// The slider's id.
        slider: String,
        /// The carrier's link id, or `None` for the ground.
        on: Option<String>,
    },
    /// A link of variable length (an actuator or telescoping link).
    Extensible {
        /// The link's id.
        link: String,
    },
    /// The paper's virtual ground vector that closes an open chain: from a ground point (its base)
    /// to the chain's free end, its length and angle both unknown (position case 1) or driven
    /// (inverse kinematics). No body carries it.
    Virtual {
        /// The free end's joint id.
        end: String,
    },
}

/// One link vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Vector {
    /// Its name (unique).
    pub name: String,
    /// The joint at its tail, when known.
    pub from: Option<JointId>,
    /// The joint at its head, when known.
    pub to: Option<JointId>,
    /// Its length.
    pub r: Length,
    /// Its angle.
    pub theta: Angle,
    /// What it stands for.
    pub role: Role,
    /// Its length and angle in the sketch (the seed that picks a configuration).
    pub seed_r: f64,
    /// See `seed_r`.
    pub seed_theta: f64,
}

/// How a scalar variable is determined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarKind {
    /// Solved from the loops.
    Unknown,
    /// Set by this driver.
    Driven(DriverId),
}

/// A scalar variable: an angle φ shared by the vectors of one body, or one vector's length.
#[derive(Debug, Clone, PartialEq)]
pub struct Var {
    /// For messages: `θ(L3)`, `r(slider_B)`.
    pub name: String,
    /// Unknown or driven.
    pub kind: VarKind,
    /// The vector whose angle (or length) this variable is, with offset 0.
    pub root: VectorId,
    /// Its value in the sketch, used to pick the nearest root.
    pub seed: f64,
    /// For length variables: only non-negative values are physical (an extensible link).
    pub nonnegative: bool,
}

/// One term of a loop: sign · vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    /// +1 or −1.
    pub sign: f64,
    /// The vector.
    pub vector: VectorId,
}

/// A closed loop: Σ sign·r·e^{iθ} = 0 over its terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Loop {
    /// Its name.
    pub name: String,
    /// Its signed vectors, in order around the loop.
    pub terms: Vec<Term>,
}

/// What a driver sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriverTarget {
    /// An angle variable.
    Angle(AngleVar),
    /// A length variable.
    Length(LengthVar),
    /// A virtual vector's length and angle together, from a point moving along a path
    /// ([`Driver::path`]) by the driver's parameter.
    Path {
        /// The length variable.
        length: LengthVar,
        /// The angle variable.
        angle: AngleVar,
    },
}

/// A path the free end of an open chain follows: the virtual vector z = r·e^{iθ} from its base as a
/// function of the path parameter s (a travel for a line or a table of points, an angle for a
/// circle).
#[derive(Debug, Clone, PartialEq)]
pub enum EndPath {
    /// z = start + s·dir, `dir` a unit vector: a straight line.
    Line {
        /// z at s = 0.
        start: DVec2,
        /// The line's unit direction.
        dir: DVec2,
    },
    /// z = centre + radius·e^{is}: a circle.
    Circle {
        /// The circle's centre, from the base.
        centre: DVec2,
        /// Its radius.
        radius: f64,
    },
    /// The smooth curve through a table of points (from the base), s its chord-length parameter
    /// (see [`crate::spline`]).
    Points(Box<crate::spline::Spline>),
}

/// Why a path gives no virtual vector at a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathStop {
    /// The point is at the vector's base, where its angle is undefined.
    AtBase,
    /// The parameter is past an open table's first or last point.
    PastEnd,
}

impl EndPath {
    /// The point and its first two time derivatives at parameter s, ṡ, s̈:
    /// line: z = z₀ + s·u, ż = ṡ·u, z̈ = s̈·u;
    /// circle: z = c + ρe^{is}, ż = iρṡe^{is}, z̈ = ρ(is̈ − ṡ²)e^{is};
    /// points: z = P(s), ż = P′(s)ṡ, z̈ = P″(s)ṡ² + P′(s)s̈. `None` past an open table's ends.
    pub fn at(&self, s: f64, rate: f64, accel: f64) -> Option<[DVec2; 3]> {
        match self {
            EndPath::Line { start, dir } => Some([*start + s * *dir, rate * *dir, accel * *dir]),
            EndPath::Circle { centre, radius } => {
                let e = crate::complex::unit(s);
                let ie = crate::complex::i_times(e);
                Some([
                    *centre + *radius * e,
                    *radius * rate * ie,
                    *radius * (accel * ie - rate * rate * e),
                ])
            }
            EndPath::Points(spline) => {
                let [p, d1, d2] = spline.eval(s)?;
                Some([p, rate * d1, rate * rate * d2 + accel * d1])
            }
        }
    }

    /// Whether its parameter is an angle (a circle) rather than a length (a line, a table).
    pub fn is_angle(&self) -> bool {
        matches!(self, EndPath::Circle { .. })
    }

    /// The polar form of the path's point at s, ṡ, s̈: (r, ṙ, r̈) and (θ, θ̇, θ̈), θ the angle nearest
    /// `near`. From z = r e^{iθ}: ż = (ṙ + i r θ̇) e^{iθ} and z̈ = ((r̈ − r θ̇²) + i(2ṙθ̇ + r θ̈)) e^{iθ},
    /// so with w = ż e^{−iθ} and q = z̈ e^{−iθ}: ṙ = Re w, θ̇ = Im w / r, r̈ = Re q + r θ̇²,
    /// θ̈ = (Im q − 2ṙθ̇) / r.
    ///
    /// # Errors
    /// Where the point is at the base (r = 0: θ undefined), or s is past an open table's ends.
    pub fn polar(&self, s: f64, rate: f64, accel: f64, near: f64) -> Result<([f64; 3], [f64; 3]), PathStop> {
        let [z, dz, ddz] = self.at(s, rate, accel).ok_or(PathStop::PastEnd)?;
        let r = z.length();
        if !(r > 0.0) || !r.is_finite() {
            return Err(PathStop::AtBase);
        }
        let raw = z.y.atan2(z.x);
        // The principal angle plus the whole turns nearest `near`: exact however long the run.
        let theta = raw + std::f64::consts::TAU * ((near - raw) / std::f64::consts::TAU).round();
        let e = z / r;
        let w = crate::complex::mul_conj(dz, e);
        let q = crate::complex::mul_conj(ddz, e);
        let (rdot, omega) = (w.x, w.y / r);
        Ok((
            [r, rdot, q.x + r * omega * omega],
            [theta, omega, (q.y - 2.0 * rdot * omega) / r],
        ))
    }
}

/// A driver: a variable given as a function of time by its initial value, rate and acceleration.
#[derive(Debug, Clone, PartialEq)]
pub struct Driver {
    /// Its name.
    pub name: String,
    /// What it drives.
    pub target: DriverTarget,
    /// θ₀ (rad) or s₀ (length).
    pub value: f64,
    /// ω (rad/s) or v (length/s).
    pub rate: f64,
    /// α (rad/s²) or a (length/s²).
    pub accel: f64,
    /// For a [`DriverTarget::Path`]: the path its parameter moves the free end along.
    pub path: Option<EndPath>,
}

/// A joint: a point where vectors meet.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its id.
    pub name: String,
    /// Fixed in the frame.
    pub ground: bool,
    /// Its position in the sketch (for ground joints, its position for good).
    pub seed: DVec2,
}

/// How a joint's position follows from the vectors: from a parent joint along one vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointPlacement {
    /// A ground joint at this position.
    Fixed(DVec2),
    /// p = p(parent) + sign · r·e^{iθ} of `vector`.
    Along {
        /// The joint placed before this one.
        parent: JointId,
        /// The vector joining them.
        vector: VectorId,
        /// +1 if the vector points from the parent to this joint.
        sign: f64,
    },
}

/// The loop system: vectors, variables, loops, drivers and joints (empty by default: a compiler's
/// start).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoopSystem {
    /// A name for messages and file headers.
    pub name: Option<String>,
    /// The joints.
    pub joints: Vec<Joint>,
    /// The vectors.
    pub vectors: Vec<Vector>,
    /// The angle variables.
    pub angles: Vec<Var>,
    /// The length variables.
    pub lengths: Vec<Var>,
    /// The loops.
    pub loops: Vec<Loop>,
    /// The drivers.
    pub drivers: Vec<Driver>,
    /// Joint placements in an order where each parent comes first.
    pub placement: Vec<(JointId, JointPlacement)>,
}

impl LoopSystem {
    /// Whether `other` has the same structure: the same joints (names, ground or not), vectors
    /// (names, joints, roles, which lengths and angles are variables, and which), variables (kinds,
    /// roots, sign constraints), loops, drivers (names, targets) and joint placements (which joint
    /// hangs from which along which vector). Only numbers may differ: lengths, angles, offsets,
    /// positions, seeds and the drivers' laws. A plan made for one is refitted to the other
    /// ([`crate::SolvePlan::refit`]).
    pub fn same_structure(&self, other: &LoopSystem) -> bool {
        let length = |l: &Length| match l {
            Length::Fixed(_) => None,
            Length::Var(v) => Some(*v),
        };
        let angle = |a: &Angle| match a {
            Angle::Fixed(_) => None,
            Angle::Var { var, .. } => Some(*var),
        };
        let vectors = self.vectors.len() == other.vectors.len()
            && self.vectors.iter().zip(&other.vectors).all(|(a, b)| {
                (&a.name, a.from, a.to, &a.role, length(&a.r), angle(&a.theta))
                    == (&b.name, b.from, b.to, &b.role, length(&b.r), angle(&b.theta))
            });
        let vars = |a: &[Var], b: &[Var]| {
            a.len() == b.len()
                && a.iter().zip(b).all(|(a, b)| {
                    (&a.name, a.kind, a.root, a.nonnegative) == (&b.name, b.kind, b.root, b.nonnegative)
                })
        };
        let placement = |p: &JointPlacement| match *p {
            JointPlacement::Fixed(_) => None,
            JointPlacement::Along { parent, vector, sign } => Some((parent, vector, sign)),
        };
        vectors
            && vars(&self.angles, &other.angles)
            && vars(&self.lengths, &other.lengths)
            && self.loops == other.loops
            && self.joints.len() == other.joints.len()
            && self
                .joints
                .iter()
                .zip(&other.joints)
                .all(|(a, b)| (&a.name, a.ground) == (&b.name, b.ground))
            && self.drivers.len() == other.drivers.len()
            && self
                .drivers
                .iter()
                .zip(&other.drivers)
                .all(|(a, b)| (&a.name, a.target) == (&b.name, b.target))
            && self.placement.len() == other.placement.len()
            && self
                .placement
                .iter()
                .zip(&other.placement)
                .all(|(a, b)| a.0 == b.0 && placement(&a.1) == placement(&b.1))
    }

    /// The characteristic size of the mechanism: the largest vector length in the sketch (at least the
    /// smallest positive double, so relative tolerances stay meaningful).
    pub fn size(&self) -> f64 {
        self.vectors
            .iter()
            .map(|v| v.seed_r.abs())
            .fold(f64::MIN_POSITIVE, f64::max)
    }

    /// Degrees of freedom: free scalars (unknown or driven) minus two per loop equation.
    pub fn mobility(&self) -> i64 {
        self.free_variables() as i64 - 2 * self.loops.len() as i64
    }

    /// The scalars the drivers set: one per driver, two for a path driver (a virtual vector's length
    /// and angle).
    pub fn driven_scalars(&self) -> usize {
        (self.drivers.iter())
            .map(|d| {
                if matches!(d.target, DriverTarget::Path { .. }) {
                    2
                } else {
                    1
                }
            })
            .sum()
    }

    /// Scalars that are not constants: every angle and length variable.
    pub fn free_variables(&self) -> usize {
        self.angles.len() + self.lengths.len()
    }

    /// The index of a joint by id.
    pub fn joint_index(&self, id: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == id)
    }

    /// The index of a vector by name.
    pub fn vector_index(&self, name: &str) -> Option<usize> {
        self.vectors.iter().position(|v| v.name == name)
    }

    /// Computes the joint placement order by a breadth-first walk over the vectors from the ground
    /// joints (or, with no ground joint, from `origin`). Joints not reached are returned.
    pub(crate) fn place_joints(&mut self, origin: Option<usize>) -> Vec<usize> {
        let n = self.joints.len();
        let mut placed = vec![false; n];
        let mut order = Vec::with_capacity(n);
        let mut queue = std::collections::VecDeque::new();
        for (j, joint) in self.joints.iter().enumerate() {
            if joint.ground {
                placed[j] = true;
                order.push((j, JointPlacement::Fixed(joint.seed)));
                queue.push_back(j);
            }
        }
        if order.is_empty()
            && let Some(o) = origin.filter(|&o| o < n)
        {
            placed[o] = true;
            order.push((o, JointPlacement::Fixed(self.joints[o].seed)));
            queue.push_back(o);
        }
        // Adjacency: for each joint, the vectors touching it.
        let mut adjacent: Vec<Vec<(usize, usize, f64)>> = vec![Vec::new(); n];
        for (k, v) in self.vectors.iter().enumerate() {
            if let (Some(JointId(a)), Some(JointId(b))) = (v.from, v.to)
                && a < n
                && b < n
            {
                adjacent[a].push((b, k, 1.0));
                adjacent[b].push((a, k, -1.0));
            }
        }
        // Links first: a free end is placed along its chain, and its virtual vector only places
        // what nothing else reaches (a loop-form chain written without joints).
        let is_virtual: Vec<bool> = (self.vectors.iter())
            .map(|v| matches!(v.role, Role::Virtual { .. }))
            .collect();
        for pass in 0..2 {
            if pass == 1 {
                if !is_virtual.iter().any(|&v| v) {
                    break;
                }
                queue.extend(order.iter().map(|&(j, _)| j));
            }
            self.place_from(&mut queue, &adjacent, &mut placed, &mut order, |k| {
                pass == 1 || !is_virtual[k]
            });
        }
        self.placement = (order.into_iter()).map(|(j, p)| (JointId(j), p)).collect();
        (0..n).filter(|&j| !placed[j]).collect()
    }

    /// The breadth-first walk of [`LoopSystem::place_joints`] from the joints in `queue`, along the
    /// vectors `usable` allows.
    fn place_from(
        &self,
        queue: &mut std::collections::VecDeque<usize>,
        adjacent: &[Vec<(usize, usize, f64)>],
        placed: &mut [bool],
        order: &mut Vec<(usize, JointPlacement)>,
        usable: impl Fn(usize) -> bool,
    ) {
        while let Some(j) = queue.pop_front() {
            for &(other, vector, sign) in &adjacent[j] {
                if !placed[other] && usable(vector) {
                    placed[other] = true;
                    order.push((
                        other,
                        JointPlacement::Along {
                            parent: JointId(j),
                            vector: VectorId(vector),
                            sign,
                        },
                    ));
                    queue.push_back(other);
                }
            }
        }
    }
}
