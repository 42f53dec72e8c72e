//! The compiled step of a dyad: a case-4 loop whose two unknown-angle bodies have fixed lengths
//! (every step of a four-bar, a Watt II six-bar, Jansen's leg). When the plan is built its constants
//! are folded — the constant terms' sum K₀, the groups A₀ and A₁ with |A|², 1/|A|² and 1/(|A₀||A₁|),
//! and each known moving term's sign · scale · e^{i·offset} — so that a step at run time is one
//! pass over the known moving terms for the position, velocity and acceleration sums, the two
//! circles' meeting point, a root choice by one cross product, two `atan2` for the continuous
//! angles, and two 2×2 solves sharing one determinant: what a hand-written dyad solver does.
//!
//! With K = K₀ + Σ zₖ, the known terms zₖ = wₖ rₖ e^{iθₖ} (wₖ = sₖ·scaleₖ·e^{i·offsetₖ}), the loop is
//! K + P₀ + P₁ = 0 with Pg = e^{iφg}Ag. The known terms' velocity and acceleration sums are
//! Σ (ṙₖ + i rₖωₖ) zₖ/rₖ and Σ ((r̈ₖ − rₖωₖ²) + i(2ṙₖωₖ + rₖαₖ)) zₖ/rₖ; the unknowns' columns are i·Pg, so
//! the velocity is ω₀ iP₀ + ω₁ iP₁ = −V and the acceleration α₀ iP₀ + α₁ iP₁ = −(A − ω₀²P₀ − ω₁²P₁),
//! each solved by Cramer's rule with the determinant iP₀ × iP₁ = P₀ × P₁.

use super::*;

/// The largest turn (rad; for lengths, this fraction of the size) a root choice predicts over.
pub(super) const MAX_PREDICTED_TURN: f64 = 0.5;
/// e^{iδ}, by its Taylor series for the small turns of one step (a prediction needs no more than
/// that) and by `sin_cos` beyond.
#[inline]
pub(super) fn turn(delta: f64) -> DVec2 {
    if delta.abs() < 0.25 {
        let d2 = delta * delta;
        DVec2::new(
            1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 / 720.0)),
            delta * (1.0 - d2 * (1.0 / 6.0 - d2 / 120.0)),
        )
    } else {
        unit(delta)
    }
}

impl SolvePlan {
    /// Compiles the dyad steps: each case-4 step whose groups are constant (`prepared4`) gets the
    /// range of its known moving terms in `known`, folded from the current sources. Run when the
    /// plan is built and when it is refitted to new geometry.
    pub(super) fn compile(&mut self) {
        self.joint_terms = (self.moving_joints.iter())
            .map(|&(joint, parent, vector, sign)| JointTerm {
                joint: joint as u32,
                parent: parent as u32,
                term: KnownTerm::of(sign, &self.sources[vector]),
            })
            .collect();
        self.known.clear();
        for step in &mut self.steps {
            step.fast = None;
            if step.block.is_some() || step.prepared4.is_none() || step.n_angles != 2 {
                continue;
            }
            let from = self.known.len() as u32;
            for t in &self.terms[step.terms.0 as usize..step.terms.1 as usize] {
                if t.class != Class::Known || t.constant {
                    continue;
                }
                self.known
                    .push(KnownTerm::of(t.sign, &self.sources[t.vector as usize]));
            }
            step.fast = Some((from, self.known.len() as u32));
        }
    }

    /// Solves one compiled dyad step (see the module): positions, and with `rates` velocities and
    /// accelerations, of its two unknown angles.
    ///
    /// The root: of the two tips X_σ = e(x + iσh), the one nearest the motion's prediction (as
    /// [`SolvePlan::distance`] measures it: Σ_g |e^{iφg} − p̂g|² over both angles, p̂g the predicted
    /// unit vectors). With e^{iφ₀} = X Ā₀/|A₀|² and e^{iφ₁} = (D − X) Ā₁/|A₁|², the distance is a
    /// constant minus 2 X·(p̂₀A₀/|A₀|² − p̂₁A₁/|A₁|²) = 2 X·q, and X₊·q − X₋·q = 2h (e × q): the root
    /// σ = +1 is the nearer unless e × q < 0. One cross product instead of two roots' distances.
    ///
    /// # Errors
    /// When the loop cannot close (the circles do not meet), or its rate equations are singular.
    #[inline]
    pub(super) fn dyad_step(
        &self,
        step: &Step,
        (from, to): (u32, u32),
        p: &cases::Prepared4,
        branching: Branching,
        state: &mut State,
        rates: bool,
    ) -> Result<(), SolveError> {
        let (angles, lengths) = (&state.angles, &state.lengths);
        let [k, v, a] = self.known_sums(step, (from, to), |s| angles[s], |s| lengths[s], rates);
        let f = cases::case4_frame(k, p).map_err(|e| self.fail(step, e))?;
        let slots = [step.angles[0] + 1, step.angles[1] + 1];
        let second = match step.branch {
            None => false,
            Some(slot) => {
                let second = match branching {
                    Branching::Keep => state.configuration.0[slot] != 0,
                    Branching::Nearest => {
                        let prev = [&state.angles[slots[0]], &state.angles[slots[1]]];
                        self.second_root(&f, p, prev, state.step_hint)
                    }
                };
                state.configuration.0[slot] = u8::from(second);
                second
            }
        };
        let tip = f.tip(if second { -1.0 } else { 1.0 });
        let units = f.units(tip, p);
        set_angle(&mut state.angles[slots[0]], units[0]);
        set_angle(&mut state.angles[slots[1]], units[1]);
        if !rates {
            return Ok(());
        }
        let ([w0, w1], [a0, a1], rel2) = self.dyad_rates(step, &f, tip, v, a, p)?;
        state.conditioning = state.conditioning.min(rel2);
        let x0 = &mut state.angles[slots[0]];
        (x0.rate, x0.accel) = (w0, a0);
        let x1 = &mut state.angles[slots[1]];
        (x1.rate, x1.accel) = (w1, a1);
        Ok(())
    }

    /// A dyad step's known position, velocity and acceleration sums K, V, A (V and A zero without
    /// `rates`), from the variables `angle(slot)` and `length(slot)` give.
    #[inline]
    pub(super) fn known_sums(
        &self,
        step: &Step,
        (from, to): (u32, u32),
        angle: impl Fn(usize) -> VarState,
        length: impl Fn(usize) -> VarState,
        rates: bool,
    ) -> [DVec2; 3] {
        let (mut k, mut v, mut a) = (step.k_const, DVec2::ZERO, DVec2::ZERO);
        let known = &self.known[from as usize..to as usize];
        if rates {
            for t in known {
                let [z, dz, ddz] = t.eval_of(&angle(t.aslot as usize), &length(t.lslot as usize));
                (k, v, a) = (k + z, v + dz, a + ddz);
            }
        } else {
            for t in known {
                k += t.position_of(&angle(t.aslot as usize), &length(t.lslot as usize));
            }
        }
        [k, v, a]
    }

    /// Whether the second root (σ = −1) is the one nearer the motion's prediction from the step's
    /// two angles as they were (`prev`), τ later (see [`SolvePlan::dyad_step`]).
    #[inline]
    pub(super) fn second_root(
        &self,
        f: &cases::Frame4,
        p: &cases::Prepared4,
        prev: [&VarState; 2],
        tau: f64,
    ) -> bool {
        let q = mul(self.predicted(prev[0], tau), p.a0) * p.inv_a2
            - mul(self.predicted(prev[1], tau), p.a1) * p.inv_b2;
        cross(f.e, q) < 0.0
    }

    /// The rates and accelerations of a dyad step's two angles at the root with tip X (P₀ = X,
    /// P₁ = D − X), from the known sums V and A, and the conditioning (det/(|A₀||A₁|))².
    ///
    /// # Errors
    /// [`SolveError::Singular`] at a toggle, where P₀ × P₁ vanishes.
    #[inline]
    pub(super) fn dyad_rates(
        &self,
        step: &Step,
        f: &cases::Frame4,
        tip: DVec2,
        v: DVec2,
        mut a: DVec2,
        p: &cases::Prepared4,
    ) -> Result<([f64; 2], [f64; 2], f64), SolveError> {
        let (p0, p1) = (tip, f.d - tip);
        let det = cross(p0, p1);
        let rel = det * p.inv_ab;
        if !(rel.abs() > self.options.singular) {
            return Err(SolveError::Singular {
                loop_name: self.loop_names[step.loop_index].clone(),
            });
        }
        let inv = 1.0 / det;
        let (c0, c1) = (i_times(p0), i_times(p1));
        let (w0, w1) = (cross(c1, v) * inv, cross(v, c0) * inv);
        a -= w0 * w0 * p0 + w1 * w1 * p1;
        Ok(([w0, w1], [cross(c1, a) * inv, cross(a, c0) * inv], rel * rel))
    }

    /// Fills every moving joint's position, velocity and acceleration from the solved variables, in
    /// placement order (each from its parent along a vector: p = p_parent + s·r e^{iθ}, and its two
    /// derivatives): what [`SolvePlan::solve`] does after the vectors, and a caller of
    /// [`SolvePlan::solve_vectors`] asks for when it wants the joints after all.
    #[inline]
    pub fn write_joints(&self, state: &mut State) {
        for j in &self.joint_terms {
            let [z, dz, ddz] = j.term.eval(state);
            let base = state.joints[j.parent as usize];
            state.joints[j.joint as usize] = JointState {
                p: base.p + z,
                v: base.v + dz,
                a: base.a + ddz,
            };
        }
    }

    /// The joints a solve moves (every other joint stands still, the same in every state of the
    /// mechanism), in placement order.
    #[inline]
    pub(crate) fn moving_joints(&self) -> impl Iterator<Item = usize> + Clone + '_ {
        self.joint_terms.iter().map(|j| j.joint as usize)
    }

    /// The unit vector where the motion so far predicts an angle τ later: e^{i(φ + ωτ + ½ατ²)}, or
    /// e^{iφ} itself when τ = 0 or the predicted turn is more than [`MAX_PREDICTED_TURN`] (the input
    /// jumped).
    #[inline]
    pub(super) fn predicted(&self, v: &VarState, tau: f64) -> DVec2 {
        let delta = tau * (v.rate + 0.5 * tau * v.accel);
        if tau == 0.0 || !(delta.abs() < MAX_PREDICTED_TURN) {
            v.unit
        } else {
            mul(v.unit, turn(delta))
        }
    }
}

/// Sets an angle variable to the unit vector `u`: its continuous value is the principal angle of u
/// plus the whole turns that put it nearest the previous value — continuous for steps below half a
/// turn, and exact however long the run (no increments accumulate).
#[inline]
pub(super) fn set_angle(v: &mut VarState, u: DVec2) {
    let principal = u.y.atan2(u.x);
    let d = v.value - principal;
    let turns = if d.abs() < std::f64::consts::PI {
        0.0
    } else {
        (d / std::f64::consts::TAU).round()
    };
    v.value = principal + std::f64::consts::TAU * turns;
    v.unit = u;
}
