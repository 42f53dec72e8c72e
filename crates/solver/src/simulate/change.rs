//! Change points (where two branches meet): located between steps, passed through by continuity
//! from neighbouring poses, and the configuration taken there recorded.

use super::*;

impl Simulation<'_> {
    /// Spacing, as a fraction of the step, of the neighbours that give a pose near a change point its
    /// values by continuity: [`CONTINUITY_SPACING`] in the first driver's units (rad, or lengths of the
    /// mechanism's size).
    pub(super) fn continuity_spacing(&self, next: usize) -> f64 {
        let (a, b) = (self.value_at(next, 0.0), self.value_at(next, 1.0));
        let span = match (a.first(), b.first(), self.mechanism.system.drivers.first()) {
            (Some(a), Some(b), Some(d)) => {
                let unit = if d.is_angle() {
                    1.0
                } else {
                    self.mechanism.system.size()
                };
                (b.value - a.value).abs() / unit
            }
            _ => 0.0,
        };
        if span > 0.0 {
            CONTINUITY_SPACING / span
        } else {
            0.05
        }
    }

    /// The state at fraction `f` of the step, a pose at or next to a change point that the branch
    /// passes through, into `self.trial`: every variable's value, rate and acceleration from the
    /// states at f ± h, f ± 2h, f ± 3h on the branch, by the sixth-order central combination
    /// x(f) = 1.5·S₁ − 0.6·S₂ + 0.1·S₃ with Sₖ = (x(f + kh) + x(f − kh))/2 (truncation O(h⁶)), which
    /// the loops' own check then verifies. The neighbours lie far enough out that their own solves
    /// are well conditioned; the ones before are solved from the base going back, the ones after by
    /// continuing across the pose from f − h.
    ///
    /// The branches near a change point bend on a scale of their own — a kite whose crank nearly
    /// reaches the rocker's pivot whips its coupler round within a few milliradians — so the spacing
    /// starts at [`CONTINUITY_SPACING`] and is quartered, down to [`MIN_CONTINUITY_SPACING`], until the
    /// stencil is one smooth motion and accurate:
    /// - from the base to f − h, from each neighbour to the next and across the pose from f − h to
    ///   f + h, every step continues the one before ([`consistent`]) — a stencil wider than the bend
    ///   could otherwise pass on the other branch, the one whose velocities jump;
    /// - the fourth-order combination of the same neighbours, x(f) = (4·S₁ − S₂)/3, agrees with the
    ///   sixth-order one to [`STENCIL_AGREEMENT`] (positions to the mechanism's size, velocities and
    ///   accelerations to the fastest joint's): its error, O(h⁴), bounds the sixth-order one's. Where
    ///   quartering the spacing no longer shrinks that difference eightfold, rounding in the
    ///   neighbours dominates it, and the best spacing found stands;
    /// - the combination passes the loops' check.
    ///
    /// Where the branches cross between f − h and f + h, the crossing is placed by the rate systems'
    /// determinants, which pass through zero linearly: at f + h·(d₋ − d₊)/(d₋ + d₊), d∓ their
    /// relative sizes at f ∓ h. A crossing at or before f is a change point (the pose at f is on the
    /// branch beyond it), one after f is left to the next stretch. With [`AtChangePoint::Switch`] the
    /// run takes the other branch past the crossing: the pose at f + 2h solved with the assembly
    /// before it kept (when f + 2h lies beyond the step, in the next step). Returns the fraction of
    /// the step reached.
    ///
    /// `direct` is the estimated error of the pose's own solve, in the same units as the stencil's
    /// ([`direct_error`]; infinite when it failed). Where no spacing meets the agreement, the best
    /// stencil stands only if it beats that: a few milliradians from a crossing the branch can bend
    /// so sharply that no stencil resolves it while the pose's own solve is still good to ~1e-13 of
    /// the size. The pose's own solve then stands (an error is returned).
    pub(super) fn through_singular(
        &mut self,
        next: usize,
        f0: f64,
        f: f64,
        direct: f64,
    ) -> Result<f64, SolveError> {
        let mut h = self.continuity_spacing(next);
        let floor = h * MIN_CONTINUITY_SPACING / CONTINUITY_SPACING;
        let mut best: Option<(f64, f64)> = None;
        loop {
            match self.stencil(next, f0, f, h) {
                Ok(Some(error)) if error <= 1.0 => return self.keep_stencil(next, f, h),
                // Rounding, not truncation, now dominates: the wider spacing was the better one.
                Ok(Some(error)) if best.is_some_and(|(_, e)| error > e / 8.0) => break,
                Ok(Some(error)) => best = Some((h, error)),
                Ok(None) | Err(_) if h > floor => {}
                Ok(None) => break,
                Err(e) => return Err(e),
            }
            if h <= floor {
                break;
            }
            h *= 0.25;
        }
        match best {
            Some((h, error)) if error < direct && matches!(self.stencil(next, f0, f, h), Ok(Some(_))) => {
                self.keep_stencil(next, f, h)
            }
            _ => Err(self.fold_reason()),
        }
    }

    /// Records the change point, if the stencil just kept in `self.trial` crossed one, and with
    /// [`AtChangePoint::Switch`] takes the other branch beyond it (see [`Self::through_singular`]).
    pub(super) fn keep_stencil(&mut self, next: usize, f: f64, h: f64) -> Result<f64, SolveError> {
        if self.trial.configuration == self.base.configuration {
            return Ok(f);
        }
        let at = f + self.crossing_offset(h);
        let before = self.base.configuration.clone();
        if self.options.at_change_point == AtChangePoint::Continue {
            self.record_change_point(next, at, before, AtChangePoint::Continue);
            return Ok(f);
        }
        let beyond = f + 2.0 * h;
        if beyond > 1.0 {
            // Too near the step's end to leave the crossing behind within it: the pose keeps the
            // assembly before the crossing, and the next step takes the other branch beyond it
            // (the crossing is then found again, bracketed, and switched by `change_point`).
            self.trial.configuration = before;
            return Ok(f);
        }
        let input = self.value_at(next, beyond);
        self.trial.clone_from(&self.near[0]);
        self.trial.step_time = Some(self.span(next, f - h, beyond));
        self.mechanism
            .plan
            .solve(&input, Branching::Keep, &mut self.trial)?;
        // Kept through the crossing: the trial's configuration is the one before it.
        self.record_change_point(next, at, before, AtChangePoint::Switch);
        Ok(beyond)
    }

    /// Where the branches cross, as an offset from the middle of the stencil of spacing `h` whose
    /// neighbours at ∓h are `near[0]` and `near[3]`: the rate systems' relative determinants (the
    /// square roots of [`State::conditioning`]) shrink linearly towards the crossing.
    pub(super) fn crossing_offset(&self, h: f64) -> f64 {
        let (dm, dp) = (self.near[0].conditioning.sqrt(), self.near[3].conditioning.sqrt());
        if dm + dp > 0.0 {
            (h * (dm - dp) / (dm + dp)).clamp(-h, h)
        } else {
            0.0
        }
    }

    /// One try of [`Self::through_singular`] at spacing `h`, into `self.trial`: `None` when the stencil
    /// is not one smooth motion or its combination fails the loops' check, else its estimated error
    /// as a multiple of [`STENCIL_AGREEMENT`].
    pub(super) fn stencil(
        &mut self,
        next: usize,
        f0: f64,
        f: f64,
        h: f64,
    ) -> Result<Option<f64>, SolveError> {
        let plan = &self.mechanism.plan;
        let size = plan.size();
        // near[0..3] at f − h, f − 2h, f − 3h, each from the one before (the first from the base);
        // near[3..6] at f + h, f + 2h, f + 3h, the first continuing across the pose from f − h.
        let offsets = [-1.0, -2.0, -3.0, 1.0, 2.0, 3.0];
        for k in 0..6 {
            let at = f + offsets[k] * h;
            let (from_f, from) = match k {
                0 => (f0, None),
                3 => (f - h, Some(0)),
                _ => (f + offsets[k - 1] * h, Some(k - 1)),
            };
            let input = self.value_at(next, at);
            let tau = self.span(next, from_f, at);
            let (done, rest) = self.near.split_at_mut(k);
            let target = &mut rest[0];
            let from = from.map_or(&self.base, |j| &done[j]);
            target.clone_from(from);
            target.step_time = Some(tau);
            plan.solve(&input, Branching::Nearest, target)?;
            if !consistent(plan, from, target, tau) {
                return Ok(None);
            }
        }
        // The pose at f takes the assembly of the side of the crossing it lies on.
        let input = self.value_at(next, f);
        let side = if self.crossing_offset(h) > 0.0 { 0 } else { 3 };
        self.trial.clone_from(&self.near[side]);
        plan.solve_position(&input, Branching::Keep, &mut self.trial)?;
        self.lower.clone_from(&self.trial);
        let [m1, m2, m3, p1, p2, p3] = &self.near;
        let sixth = [
            (0.75, m1),
            (0.75, p1),
            (-0.3, m2),
            (-0.3, p2),
            (0.05, m3),
            (0.05, p3),
        ];
        let fourth = [
            (2.0 / 3.0, m1),
            (2.0 / 3.0, p1),
            (-1.0 / 6.0, m2),
            (-1.0 / 6.0, p2),
        ];
        if plan.blend_rates(&mut self.trial, &sixth).is_err() {
            return Ok(None);
        }
        // The pose's own conditioning, from the neighbours' by the same linear law.
        let (dm, dp) = (self.near[0].conditioning.sqrt(), self.near[3].conditioning.sqrt());
        let d = 0.5 * (dm + dp) * (self.crossing_offset(h) / h).abs();
        self.trial.conditioning = d * d;
        plan.blend_unchecked(&mut self.lower, &fourth);
        let (a, b) = (&self.trial.joints, &self.lower.joints);
        let most = |pick: &dyn Fn(&crate::plan::JointState) -> DVec2| {
            a.iter()
                .map(|j| pick(j).length())
                .fold(f64::MIN_POSITIVE, f64::max)
        };
        let (vmax, amax) = (most(&|j| j.v), most(&|j| j.a));
        let error = a.iter().zip(b).fold(0.0f64, |e, (x, y)| {
            e.max((x.p - y.p).length() / (STENCIL_AGREEMENT[0] * size))
                .max((x.v - y.v).length() / (STENCIL_AGREEMENT[1] * vmax))
                .max((x.a - y.a).length() / (STENCIL_AGREEMENT[2] * amax))
        });
        Ok(Some(error))
    }

    /// Narrows the interval (lo, hi] in which the configuration changes from the base's, probing from
    /// `self.base` each time, until it is [`CHANGE_BRACKET`] wide, or a probe comes so near the
    /// crossing that it is nearly singular (there the roots cannot be told apart). `self.trial` holds
    /// the changed state at `hi` on entry and on return. Returns the bracket's ends, the crossing
    /// placed in it by the rate systems' relative determinants (which pass through zero linearly
    /// there), and whether the branches really cross: the assembly changes only through a singular
    /// pose, so a change across a narrow bracket whose ends are well conditioned and do not continue
    /// one another is a jump to the other root where the branches come close without meeting.
    pub(super) fn bracket_crossing(&mut self, next: usize, lo: f64, hi: f64) -> (f64, f64, f64, bool) {
        let from = lo;
        let (mut lo, mut hi) = (lo, hi);
        // The rate systems' relative determinants at the bracket's ends.
        let mut d_lo = self.base.conditioning.sqrt();
        // Whether near[1] holds the state at `lo` (else the base does).
        let mut lo_probed = false;
        let mut singular = false;
        for _ in 0..64 {
            if hi - lo <= CHANGE_BRACKET {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let input = self.value_at(next, mid);
            let tau = self.span(next, from, mid);
            let probe = &mut self.near[0];
            probe.clone_from(&self.base);
            probe.step_time = Some(tau);
            let ok = self
                .mechanism
                .plan
                .solve(&input, Branching::Nearest, probe)
                .is_ok();
            if ok && probe.conditioning < NEAR_SINGULAR {
                // Next to the crossing the roots cannot be told apart: the bracket stops here, its
                // end clear of it.
                singular = true;
                break;
            }
            if ok && probe.configuration != self.base.configuration {
                hi = mid;
                std::mem::swap(&mut self.trial, &mut self.near[0]);
            } else {
                if ok {
                    d_lo = probe.conditioning.sqrt();
                    self.near.swap(0, 1);
                    lo_probed = true;
                }
                lo = mid;
            }
        }
        let d_hi = self.trial.conditioning.sqrt();
        let at = if d_lo + d_hi > 0.0 {
            lo + (hi - lo) * d_lo / (d_lo + d_hi)
        } else {
            0.5 * (lo + hi)
        };
        let low = if lo_probed { &self.near[1] } else { &self.base };
        let crosses = singular || consistent(&self.mechanism.plan, low, &self.trial, self.span(next, lo, hi));
        (lo, hi, at, crosses)
    }

    /// Records the change point found between `self.base` and `self.trial`, at fraction `at` of the
    /// step, and with [`AtChangePoint::Switch`] re-solves at `f` on the other branch (the base's roots
    /// kept).
    pub(super) fn change_point(&mut self, next: usize, at: f64, f: f64) -> Result<(), SolveError> {
        let taken = self.options.at_change_point;
        if taken == AtChangePoint::Switch {
            let input = self.value_at(next, f);
            self.trial.clone_from(&self.base);
            self.mechanism
                .plan
                .solve(&input, Branching::Keep, &mut self.trial)?;
        }
        self.record_change_point(next, at, self.base.configuration.clone(), taken);
        Ok(())
    }

    /// Records a change point at fraction `at` of the step, from configuration `from` to the
    /// trial's.
    pub(super) fn record_change_point(
        &mut self,
        next: usize,
        at: f64,
        from: Configuration,
        taken: AtChangePoint,
    ) {
        self.events.push(Event::ChangePoint {
            step: next,
            t: self.time_at(next, at),
            value: self.value_at(next, at).first().map_or(0.0, |d| d.value),
            from,
            to: self.trial.configuration.clone(),
            taken,
        });
    }
}
