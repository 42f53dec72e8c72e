//! Building a plan: the scale checks, the loop order (a step at a time, the loop with the fewest
//! unknowns, preferring one that shares a variable with the last), the blocks of loops that close
//! only together, the folded constants of each step and of the state check; and refitting a plan to
//! new geometry of the same structure.

use super::mobility::{known_variables, mobility_culprits};
use super::order::Picker;
use super::*;

/// Refuses a system whose scale doubles cannot carry: below [`MIN_SIZE`] the squares the closed forms
/// take (|A|², |K|²) leave the normal range of doubles; speeds |ω|·size and accelerations ω²·size,
/// |α|·size (angle drivers), |v|, |a| (lengths) must stay below the format's 1e100 so that no rate
/// of the solve overflows.
pub(super) fn check_scales(system: &LoopSystem) -> Result<(), PlanError> {
    if system.size() < MIN_SIZE {
        return Err(PlanError::TooSmall {
            size: system.size(),
            min: MIN_SIZE,
        });
    }
    let size = system.size();
    for d in &system.drivers {
        let (scale, names) = if d.is_angle() {
            (size, ("ω", "α"))
        } else {
            (1.0, ("v", "a"))
        };
        let speed = d.rate.abs() * scale;
        let accel = (d.accel.abs() * scale).max(d.rate * d.rate * size);
        let too_large = |reached: f64| !(reached < crate::format::MAX_MAGNITUDE);
        let (what, value, reached) = if too_large(speed) {
            (names.0, d.rate, speed)
        } else if too_large(accel) {
            if d.accel.abs() * scale >= d.rate * d.rate * size {
                (names.1, d.accel, accel)
            } else {
                (names.0, d.rate, accel)
            }
        } else {
            continue;
        };
        return Err(PlanError::RatesTooLarge {
            driver: d.name.clone(),
            what,
            value,
            size,
            reached,
            limit: crate::format::MAX_MAGNITUDE,
        });
    }
    Ok(())
}
/// The constants a step folds from the geometry: K₀, the sum of its constant known terms; the
/// groups A₀, A₁ of its unknown-angle terms when they all have fixed lengths; and, for case 4 with
/// constant groups, the prepared pair (none when a group has zero length).
pub(super) fn fold_step(
    system: &LoopSystem,
    terms: &[PlanTerm],
    case: PositionCase,
) -> (DVec2, Option<[DVec2; 2]>, Option<cases::Prepared4>) {
    let mut k_const = DVec2::ZERO;
    let mut a_sum = [DVec2::ZERO; 2];
    let mut a_fixed = true;
    for t in terms {
        let v = &system.vectors[t.vector as usize];
        match (t.class, v.r, v.theta) {
            (Class::Known, Length::Fixed(r), Angle::Fixed(th)) => k_const += t.sign * r * unit(th),
            (Class::Angle(g), Length::Fixed(r), Angle::Var { offset, .. }) => {
                a_sum[g as usize] += t.sign * r * unit(offset)
            }
            (Class::Angle(_), _, _) => a_fixed = false,
            _ => {}
        }
    }
    let a_const = a_fixed.then_some(a_sum);
    let prepared4 = match (case, a_const) {
        (PositionCase::Case4, Some(a)) => cases::Prepared4::new(a[0], a[1]).ok(),
        _ => None,
    };
    (k_const, a_const, prepared4)
}
/// Where each vector's length and angle come from, with its constant factors.
pub(super) fn sources_of(system: &LoopSystem) -> Vec<Source> {
    system
        .vectors
        .iter()
        .map(|v| {
            let (lslot, scale) = match v.r {
                Length::Fixed(r) => (0, r),
                Length::Var(l) => (l + 1, 1.0),
            };
            let (aslot, offset) = match v.theta {
                Angle::Fixed(t) => (0, t),
                Angle::Var { var, offset } => (var + 1, offset),
            };
            Source {
                lslot,
                scale,
                aslot,
                offset,
                unit: unit(offset),
            }
        })
        .collect()
}
/// The state check's terms and loops (see [`SolvePlan::verify`]): each loop's moving terms, those of
/// fixed length first, with their constant factors folded, and its constant terms summed.
pub(super) fn check_of(
    system: &LoopSystem,
    sources: &[Source],
    constant: &dyn Fn(usize) -> bool,
) -> (Vec<CheckTerm>, Vec<CheckLoop>) {
    let mut terms = Vec::new();
    let mut loops = Vec::with_capacity(system.loops.len());
    for l in &system.loops {
        let from = terms.len() as u32;
        let (mut sum, mut magnitude) = (DVec2::ZERO, 0.0f64);
        for t in l.terms.iter().filter(|t| constant(t.vector.0)) {
            let v = &system.vectors[t.vector];
            if let (Length::Fixed(r), Angle::Fixed(th)) = (v.r, v.theta) {
                sum += t.sign * r * unit(th);
                magnitude += r.abs();
            }
        }
        let term = |t: &crate::system::Term| {
            let s = &sources[t.vector];
            CheckTerm {
                w: t.sign * s.scale * s.unit,
                scale: s.scale.abs(),
                lslot: s.lslot as u32,
                aslot: s.aslot as u32,
            }
        };
        let moving = || l.terms.iter().filter(|t| !constant(t.vector.0));
        for t in moving().filter(|t| sources[t.vector].lslot == 0) {
            terms.push(term(t));
            magnitude += sources[t.vector].scale.abs();
        }
        let split = terms.len() as u32;
        terms.extend(moving().filter(|t| sources[t.vector].lslot != 0).map(term));
        loops.push(CheckLoop {
            terms: (from, split, terms.len() as u32),
            sum,
            magnitude,
        });
    }
    (terms, loops)
}
impl SolvePlan {
    /// The plan for `system`, a loop system of the same structure as the one this plan was built
    /// from ([`LoopSystem::same_structure`]: the same loops, vectors, variables, drivers and joints,
    /// with other lengths, angles and positions — a sketch whose joints moved), without planning
    /// again: the loop order, the cases, the blocks and the configuration slots are kept, and only
    /// what the plan folded from the geometry is computed anew (each step's constant sums and
    /// prepared case-4 pairs, the sources, the fixed joints, the size, the state check's
    /// constants). `None` when the new geometry changes a choice the plan made from it (a case-4
    /// pair whose length became zero): the caller then plans afresh with [`SolvePlan::new`].
    ///
    /// # Errors
    /// As [`SolvePlan::new`] for a system whose size or rates doubles cannot carry.
    pub fn refit(&self, system: &LoopSystem) -> Result<Option<SolvePlan>, PlanError> {
        check_scales(system)?;
        let mut plan = self.clone();
        for step in &mut plan.steps {
            if step.block.is_some() {
                // A block's terms are structural; its Newton solve reads the geometry as it runs.
                continue;
            }
            let terms = &self.terms[step.terms.0 as usize..step.terms.1 as usize];
            let (k_const, a_const, prepared4) = fold_step(system, terms, step.case);
            if prepared4.is_some() != step.prepared4.is_some() {
                return Ok(None);
            }
            (step.k_const, step.a_const, step.prepared4) = (k_const, a_const, prepared4);
        }
        plan.sources = sources_of(system);
        plan.paths = system.drivers.iter().map(|d| d.path.clone()).collect();
        plan.placement.clone_from(&system.placement);
        plan.size = system.size();
        let constant = |k: usize| {
            let v = &system.vectors[k];
            matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)))
        };
        (plan.check_terms, plan.check_loops) = check_of(system, &plan.sources, &constant);
        plan.compile();
        Ok(Some(plan))
    }

    /// Builds the plan: checks mobility against the drivers, then orders the loops.
    ///
    /// # Errors
    /// When the system is too small or its rates too large for doubles, its mobility differs from its drivers, or its loops cannot be solved in sequence (the error names the loops and unknowns).
    pub fn new(system: &LoopSystem) -> Result<SolvePlan, PlanError> {
        SolvePlan::with_options(system, SolveOptions::default())
    }

    /// As [`SolvePlan::new`], solving with the tolerances of `options`.
    ///
    /// # Errors
    /// As [`SolvePlan::new`].
    pub fn with_options(system: &LoopSystem, options: SolveOptions) -> Result<SolvePlan, PlanError> {
        check_scales(system)?;
        let mobility = system.mobility();
        if mobility != system.driven_scalars() as i64 {
            return Err(PlanError::Mobility {
                mobility,
                variables: system.free_variables(),
                loops: system.loops.len(),
                drivers: system.driven_scalars(),
                culprits: mobility_culprits(system),
            });
        }
        let mut p = Planner::new(system);
        while !p.remaining.is_empty() {
            let pick = p.picker.pick(&p.last).map(|l| (l, p.unknowns_of(l)));
            if pick.is_none()
                && let Some((loops, unknowns)) = p.picker.block(system, &p.known_angle, &p.known_length)
            {
                p.block_step(loops, unknowns);
                continue;
            }
            let Some((l, unknowns)) = pick else {
                return Err(p.stuck());
            };
            p.loop_step(l, unknowns);
        }
        Ok(p.finish(options))
    }
}

/// The loops ordered into steps: the variables known so far, the loops not yet solved, the steps
/// and their terms, the two-root steps counted (each a configuration slot) and the blocks.
struct Planner<'s> {
    system: &'s LoopSystem,
    known_angle: Vec<bool>,
    known_length: Vec<bool>,
    picker: Picker,
    remaining: Vec<usize>,
    steps: Vec<Step>,
    terms: Vec<PlanTerm>,
    /// The unknowns of the last step (the picker prefers a loop that uses them).
    last: Vec<Unknown>,
    branches: usize,
    blocks: Vec<LoopBlock>,
}

impl<'s> Planner<'s> {
    fn new(system: &'s LoopSystem) -> Planner<'s> {
        let (known_angle, known_length) = known_variables(system);
        Planner {
            system,
            picker: Picker::new(system, &known_angle, &known_length),
            known_angle,
            known_length,
            remaining: (0..system.loops.len()).collect(),
            steps: Vec::new(),
            terms: Vec::new(),
            last: Vec::new(),
            branches: 0,
            blocks: Vec::new(),
        }
    }

    /// Loop `l`'s unknowns now, angles first, then lengths.
    fn unknowns_of(&self, l: usize) -> Vec<Unknown> {
        let mut u = unknowns_of_loops(self.system, &[l], &self.known_angle, &self.known_length);
        u.sort_by_key(|x| matches!(x, Unknown::Length(_)));
        u
    }

    /// The unknowns made known by a step.
    fn learn(&mut self, unknowns: &[Unknown]) {
        for u in unknowns {
            match *u {
                Unknown::Angle(a) => self.known_angle[a] = true,
                Unknown::Length(a) => self.known_length[a] = true,
            }
            self.picker.now_known(*u);
        }
    }

    /// The error when no loop can be solved next: every remaining loop with its unknowns.
    fn stuck(&self) -> PlanError {
        let (system, remaining) = (self.system, &self.remaining);
        let unknowns_of = |l: usize| self.unknowns_of(l);
        PlanError::NotSequential(
            remaining
                .iter()
                .map(|&l| (l, unknowns_of(l)))
                .map(|(l, u)| StuckLoop {
                    name: system.loops[l].name.clone(),
                    unknowns: u
                        .iter()
                        .map(|x| match *x {
                            Unknown::Angle(a) => system.angles[a].name.clone(),
                            Unknown::Length(a) => system.lengths[a].name.clone(),
                        })
                        .collect(),
                })
                .collect(),
        )
    }

    /// A block of loops solved together for `unknowns`: one step.
    fn block_step(&mut self, loops: Vec<usize>, unknowns: Vec<Unknown>) {
        self.learn(&unknowns);
        for &l in &loops {
            self.picker.remove(l);
        }
        self.remaining.retain(|x| !loops.contains(x));
        self.last = unknowns.clone();
        self.blocks
            .push(LoopBlock::new(self.system, loops.clone(), unknowns.clone()));
        self.steps.push(Step {
            loop_index: loops[0],
            case: PositionCase::LoopBlock,
            unknowns,
            branch: None,
            block_loops: loops,
            block: Some(self.blocks.len() - 1),
            angles: [usize::MAX; 2],
            lengths: [usize::MAX; 2],
            n_angles: 0,
            n_lengths: 0,
            nonnegative: false,
            terms: (0, 0),
            k_const: DVec2::ZERO,
            a_const: None,
            prepared4: None,
            fast: None,
        });
    }

    /// Loop `l` solved for `unknowns` in closed form: its terms classed by the unknowns they carry,
    /// its case, its configuration slot when it has two roots, its constants folded.
    fn loop_step(&mut self, l: usize, unknowns: Vec<Unknown>) {
        self.remaining.retain(|&x| x != l);
        self.picker.remove(l);
        let mut angles = [AngleVar(usize::MAX); 2];
        let mut lengths = [LengthVar(usize::MAX); 2];
        let (mut na, mut nl) = (0u8, 0u8);
        for u in &unknowns {
            match *u {
                Unknown::Angle(a) => {
                    angles[na as usize] = a;
                    na += 1;
                }
                Unknown::Length(a) => {
                    lengths[nl as usize] = a;
                    nl += 1;
                }
            }
        }
        let start = self.terms.len() as u32;
        let mut length_in_group = false;
        for t in &self.system.loops[l].terms {
            let v = &self.system.vectors[t.vector];
            let a_slot = match v.theta {
                Angle::Var { var, .. } => angles.iter().position(|&x| x == var).map(|p| p as u8),
                Angle::Fixed(_) => None,
            };
            let l_slot = match v.r {
                Length::Var(var) => lengths.iter().position(|&x| x == var).map(|p| p as u8),
                Length::Fixed(_) => None,
            };
            let class = match (a_slot, l_slot) {
                (None, None) => Class::Known,
                (Some(a), None) => Class::Angle(a),
                (None, Some(b)) => Class::Length(b),
                (Some(a), Some(b)) => {
                    length_in_group = true;
                    Class::Both(a, b)
                }
            };
            let constant = matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)));
            self.terms.push(PlanTerm {
                sign: t.sign,
                vector: t.vector.0 as u32,
                class,
                constant,
            });
        }
        let end = self.terms.len() as u32;
        let nonnegative = nl == 1 && self.system.lengths[lengths[0]].nonnegative;
        let case = match (na, nl) {
            (2, 0) => PositionCase::Case4,
            (0, 2) => PositionCase::Case3,
            (1, 1) if length_in_group => PositionCase::Case1,
            (1, 1) => PositionCase::Case2,
            (1, 0) => PositionCase::OneAngle,
            (0, 1) => PositionCase::OneLength,
            _ => PositionCase::Closure,
        };
        let group_has_fixed_length = self.terms[start as usize..end as usize]
            .iter()
            .any(|t| matches!(t.class, Class::Angle(_)));
        let two_roots = match case {
            PositionCase::Case2 | PositionCase::Case4 => true,
            PositionCase::Case1 => group_has_fixed_length || !nonnegative,
            _ => false,
        };
        let branch = two_roots.then(|| {
            self.branches += 1;
            self.branches - 1
        });
        self.learn(&unknowns);
        self.last = unknowns.clone();
        let (k_const, a_const, prepared4) =
            fold_step(self.system, &self.terms[start as usize..end as usize], case);
        self.steps.push(Step {
            loop_index: l,
            case,
            unknowns,
            branch,
            block_loops: Vec::new(),
            block: None,
            angles: angles.map(|a| a.0),
            lengths: lengths.map(|l| l.0),
            n_angles: na,
            n_lengths: nl,
            nonnegative,
            terms: (start, end),
            k_const,
            a_const,
            prepared4,
            fast: None,
        });
    }

    /// The plan of the steps made, with the sources, joints, state check and dyad kernels built.
    fn finish(self, options: SolveOptions) -> SolvePlan {
        let system = self.system;
        let sources = sources_of(system);
        let constant = |k: usize| {
            let v = &system.vectors[k];
            matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)))
        };
        let (check_terms, check_loops) = check_of(system, &sources, &constant);
        let mut plan = SolvePlan {
            steps: self.steps,
            terms: self.terms,
            sources,
            placement: system.placement.clone(),
            moving_joints: system
                .placement
                .iter()
                .filter_map(|&(j, p)| match p {
                    JointPlacement::Along { parent, vector, sign } => Some((j.0, parent.0, vector.0, sign)),
                    JointPlacement::Fixed(_) => None,
                })
                .collect(),
            all_vectors: (0..system.vectors.len() as u32).collect(),
            moving_vectors: (0..system.vectors.len() as u32)
                .filter(|&k| {
                    let v = &system.vectors[k as usize];
                    !matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)))
                })
                .collect(),
            drivers: system.drivers.iter().map(|d| d.target).collect(),
            paths: system.drivers.iter().map(|d| d.path.clone()).collect(),
            ends: plan_ends(system),
            loop_names: system.loops.iter().map(|l| l.name.clone()).collect(),
            size: system.size(),
            branches: self.branches,
            options,
            blocks: self.blocks,
            known: Vec::new(),
            joint_terms: Vec::new(),
            check_terms,
            check_loops,
        };
        plan.compile();
        plan
    }
}
