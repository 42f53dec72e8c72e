//! The force equations assembled at a state: each body's three Newton–Euler rows, each pin's and
//! slider's unknowns' columns, the loads, springs and dampers on the right-hand side; their sparse
//! pattern; and the solved unknowns read out into [`Forces`].

use glam::DVec2;

use super::*;

/// Writes forces into the bodies' rows: three per body (x, y, and the moment about its centre of
/// mass divided by the mechanism's size).
struct Rows<'a> {
    n: usize,
    scale: f64,
    kin: &'a [([DVec2; 3], f64, f64)],
}

impl Rows<'_> {
    /// Adds an unknown force of column `col`, of direction `dir`, acting at `p` on body `e`.
    fn force(&self, a: &mut [f64], e: usize, p: DVec2, col: usize, dir: DVec2) {
        let (n, g) = (self.n, self.kin[e].0[0]);
        a[(3 * e) * n + col] += dir.x;
        a[(3 * e + 1) * n + col] += dir.y;
        a[(3 * e + 2) * n + col] += cross(p - g, dir) / self.scale;
    }

    /// Moves a known force `f` at `p` on body `e` to the right-hand side.
    fn known(&self, rhs: &mut [f64], e: usize, p: DVec2, f: DVec2) {
        let g = self.kin[e].0[0];
        rhs[3 * e] -= f.x;
        rhs[3 * e + 1] -= f.y;
        rhs[3 * e + 2] -= cross(p - g, f) / self.scale;
    }
}

impl ForcePlan {
    /// The system at `state` and `time` into `work` (its matrix, right-hand side, the bodies'
    /// kinematics and the joints' loads), and the springs' and dampers' forces into `out`.
    pub(super) fn assemble(
        &self,
        system: &LoopSystem,
        state: &State,
        time: f64,
        work: &mut Work,
        out: &mut Forces,
    ) {
        let n = self.n;
        let Work {
            a,
            rhs,
            piv,
            kin,
            at_joint,
            x,
            inv,
        } = work;
        a.clear();
        a.resize(n * n, 0.0);
        rhs.clear();
        rhs.resize(n, 0.0);
        piv.resize(n, 0);
        x.resize(n, 0.0);
        inv.resize(n, 0.0);
        kin.clear();
        kin.extend((0..self.bodies.len()).map(|e| self.kinematics(system, state, e)));
        at_joint.clear();
        at_joint.resize(system.joints.len(), DVec2::ZERO);
        let scale = self.scale;
        let kin = &*kin;
        let rows = Rows { n, scale, kin };
        let add_known = |rhs: &mut [f64], e: usize, p: DVec2, f: DVec2| rows.known(rhs, e, p, f);
        // A known force at a place: on the pin at a joint, on a body at a point.
        let apply = |rhs: &mut [f64], at_joint: &mut [DVec2], place: Place, f: DVec2| match place {
            Place::Joint(j) => at_joint[j] += f,
            Place::Body(e, _) => add_known(rhs, e, self.place(system, state, place).0, f),
            Place::Ground(_) => {}
        };
        self.inertia_and_gravity(kin, rhs);
        for l in &self.loads {
            let (f, t) = self.load_value(system, state, time, l);
            match l.kind {
                LoadKind::Force { .. } => apply(rhs, at_joint, l.place, f),
                LoadKind::Torque(e, _) => rhs[3 * e + 2] -= t / scale,
                LoadKind::Along { slider, .. } => {
                    let s = &self.sliders[slider];
                    let u = unit(state.vectors[s.vector].theta);
                    let p = state.joints[s.joint].p;
                    add_known(rhs, s.block, p, t * u);
                    if let Some(c) = s.carrier {
                        add_known(rhs, c, p, -t * u);
                    }
                }
            }
        }
        out.springs.clear();
        out.dampers.clear();
        for el in &self.elements {
            match *el {
                Element::Spring {
                    ends,
                    stiffness,
                    free,
                } => {
                    let (u, l, _) = self.stretch(system, state, ends);
                    let tension = stiffness * (l - free);
                    apply(rhs, at_joint, ends[0], tension * u);
                    apply(rhs, at_joint, ends[1], -tension * u);
                    out.springs.push(tension);
                }
                Element::Linear { ends, c } => {
                    let (u, _, rate) = self.stretch(system, state, ends);
                    let force = c * rate;
                    apply(rhs, at_joint, ends[0], force * u);
                    apply(rhs, at_joint, ends[1], -force * u);
                    out.dampers.push(force);
                }
                Element::Rotational { bodies, c } => {
                    let torque = -c * self.relative_omega(system, state, bodies);
                    for (b, sign) in bodies.into_iter().zip([1.0, -1.0]) {
                        if let Some(e) = b {
                            rhs[3 * e + 2] -= sign * torque / scale;
                        }
                    }
                    out.dampers.push(torque);
                }
            }
        }
        self.assemble_joints(state, &rows, a, rhs, at_joint);
    }

    /// Each body's inertia (kinetostatics only) and weight on its rows' right-hand side:
    /// m a_G − m g and I_G α (scaled by the mechanism's size, as the moment rows are).
    fn inertia_and_gravity(&self, kin: &[([DVec2; 3], f64, f64)], rhs: &mut [f64]) {
        let scale = self.scale;
        for (e, b) in self.bodies.iter().enumerate() {
            let ([_, _, acc], _, alpha) = kin[e];
            let (ma, ia) = if self.inertial {
                (b.mass * acc, b.inertia * alpha)
            } else {
                (DVec2::ZERO, 0.0)
            };
            rhs[3 * e] += ma.x - b.mass * self.gravity.x;
            rhs[3 * e + 1] += ma.y - b.mass * self.gravity.y;
            rhs[3 * e + 2] += ia / scale;
        }
    }

    /// The system's structure: for each row, the columns that can be non-zero at some pose (each
    /// unknown's columns in all three rows of every body it acts on, the strut pins' own rows in
    /// their struts' columns), whatever the values at one pose.
    pub(super) fn pattern(&self) -> Vec<Vec<usize>> {
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); self.n];
        let mut on_body = |e: usize, col: usize| (0..3).for_each(|i| rows[3 * e + i].push(col));
        for pin in &self.pins {
            for &(e, col) in &pin.bodies {
                if let Some(c) = col {
                    for cc in [c, c + 1] {
                        on_body(e, cc);
                        if let Some(r) = pin.reference {
                            on_body(r, cc);
                        }
                    }
                }
            }
            for &(s, _) in &pin.struts {
                if let (Some(c), Some(r)) = (self.struts[s].driven, pin.reference) {
                    on_body(r, c);
                }
            }
        }
        for s in &self.sliders {
            for col in [Some(s.normal), Some(s.moment), s.driven].into_iter().flatten() {
                on_body(s.block, col);
                if let Some(c) = s.carrier {
                    on_body(c, col);
                }
            }
        }
        for &(_, e, col) in &self.torques {
            on_body(e, col);
        }
        for pin in &self.pins {
            if let Some(row) = pin.own_rows {
                for &(s, _) in &pin.struts {
                    if let Some(c) = self.struts[s].driven {
                        rows[row].push(c);
                        rows[row + 1].push(c);
                    }
                }
            }
        }
        for r in &mut rows {
            r.sort_unstable();
            r.dedup();
        }
        rows
    }

    /// The unknowns' coefficients and the pins' loads: at each pin, the reference side takes the
    /// load at the pin, the struts' pulls and minus the others; at each slider, N along the normal
    /// and M on the block, their negatives on the carrier, and a driven slider's force along its
    /// line; each angle driver's torque on its link.
    fn assemble_joints(
        &self,
        state: &State,
        rows: &Rows,
        a: &mut [f64],
        rhs: &mut [f64],
        at_joint: &[DVec2],
    ) {
        let (n, scale) = (self.n, self.scale);
        let add_force =
            |a: &mut [f64], e: usize, p: DVec2, col: usize, dir: DVec2| rows.force(a, e, p, col, dir);
        let add_known = |rhs: &mut [f64], e: usize, p: DVec2, f: DVec2| rows.known(rhs, e, p, f);
        for pin in &self.pins {
            let p = state.joints[pin.joint].p;
            for &(e, col) in &pin.bodies {
                if let Some(c) = col {
                    add_force(a, e, p, c, DVec2::X);
                    add_force(a, e, p, c + 1, DVec2::Y);
                }
            }
            let strut_pull = |s: usize, sign: f64| sign * unit(state.vectors[self.struts[s].vector].theta);
            match (pin.reference, pin.own_rows) {
                (Some(r), _) => {
                    add_known(rhs, r, p, at_joint[pin.joint]);
                    for &(e, col) in &pin.bodies {
                        if let (Some(c), true) = (col, e != r) {
                            add_force(a, r, p, c, -DVec2::X);
                            add_force(a, r, p, c + 1, -DVec2::Y);
                        }
                    }
                    for &(s, sign) in &pin.struts {
                        if let Some(c) = self.struts[s].driven {
                            add_force(a, r, p, c, strut_pull(s, sign));
                        }
                    }
                }
                (None, Some(row)) => {
                    // Σ strut pulls + load = 0 at a pin between extensible links only.
                    for &(s, sign) in &pin.struts {
                        if let Some(c) = self.struts[s].driven {
                            let u = strut_pull(s, sign);
                            a[row * n + c] += u.x;
                            a[(row + 1) * n + c] += u.y;
                        }
                    }
                    rhs[row] -= at_joint[pin.joint].x;
                    rhs[row + 1] -= at_joint[pin.joint].y;
                }
                (None, None) => {}
            }
        }
        for s in &self.sliders {
            let u = unit(state.vectors[s.vector].theta);
            let nrm = i_times(u);
            let p = state.joints[s.joint].p;
            add_force(a, s.block, p, s.normal, nrm);
            a[(3 * s.block + 2) * n + s.moment] += 1.0 / scale;
            if let Some(c) = s.carrier {
                add_force(a, c, p, s.normal, -nrm);
                a[(3 * c + 2) * n + s.moment] -= 1.0 / scale;
            }
            if let Some(col) = s.driven {
                add_force(a, s.block, p, col, u);
                if let Some(c) = s.carrier {
                    add_force(a, c, p, col, -u);
                }
            }
        }
        for &(_, e, col) in &self.torques {
            a[(3 * e + 2) * n + col] += 1.0 / scale;
        }
    }

    /// The results from the solution `x`: efforts, each pin's forces with each reference side's
    /// share, the sliders' pair forces, the mechanical advantage, the power in and the kinetic
    /// energy.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn read_out(
        &self,
        system: &LoopSystem,
        state: &State,
        time: f64,
        x: &[f64],
        at_joint: &[DVec2],
        kin: &[([DVec2; 3], f64, f64)],
        out: &mut Forces,
    ) {
        out.efforts.clear();
        out.efforts.extend(self.effort_column.iter().map(|&c| x[c]));
        out.reactions.clear();
        for pin in &self.pins {
            let mut rest = at_joint[pin.joint];
            for &(s, sign) in &pin.struts {
                if let Some(c) = self.struts[s].driven {
                    rest += x[c] * sign * unit(state.vectors[self.struts[s].vector].theta);
                }
            }
            for &(e, col) in &pin.bodies {
                if let Some(c) = col {
                    let f = DVec2::new(x[c], x[c + 1]);
                    rest -= f;
                    out.reactions.push(Reaction {
                        joint: pin.joint,
                        body: Some(e),
                        force: f,
                    });
                }
            }
            if pin.own_rows.is_none() && !pin.bodies.is_empty() {
                out.reactions.push(Reaction {
                    joint: pin.joint,
                    body: pin.reference,
                    force: rest,
                });
            }
        }
        out.sliders.clear();
        out.sliders.extend(self.sliders.iter().map(|s| SliderForce {
            vector: s.vector,
            normal: x[s.normal],
            moment: x[s.moment],
        }));
        out.mechanical_advantage = self.output.and_then(|k| {
            let (f, t) = self.load_value(system, state, time, &self.loads[k]);
            let load = if matches!(self.loads[k].kind, LoadKind::Force { .. }) {
                f.length()
            } else {
                t.abs()
            };
            let effort = out.efforts.first()?.abs();
            (effort > 0.0).then(|| load / effort)
        });
        out.input_power = 0.0;
        for (d, driver) in system.drivers.iter().enumerate() {
            let rate = match driver.target {
                DriverTarget::Angle(a) => state.angles[a + 1].rate,
                DriverTarget::Length(l) => state.lengths[l + 1].rate,
                DriverTarget::Path { .. } => 0.0,
            };
            out.input_power += out.efforts[d] * rate;
        }
        out.kinetic_energy = (self.bodies.iter().zip(kin))
            .map(|(b, ([_, v, _], w, _))| 0.5 * b.mass * v.length_squared() + 0.5 * b.inertia * w * w)
            .sum();
    }
}
