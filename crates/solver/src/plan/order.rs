//! The order loops are solved in: the picker that chooses the next loop (two unknowns first, near
//! the last step's), and the angles default drivers take so that every part of a mechanism moves.

use super::mobility::known_variables;
use super::*;

/// Chooses the next loop to solve as the plan is built: one with two unknowns not yet known, else
/// one, else none (a check) — among those, the first (by index) that shares a variable the last step
/// solved, else the first. The loops' counts of unknowns are kept up to date as variables become
/// known (each variable lists its loops), so building a plan is near-linear in the mechanism's size
/// rather than quadratic in its loops.
pub(super) struct Picker {
    /// Each remaining loop's number of distinct variables not yet known; `None` once it is solved.
    count: Vec<Option<usize>>,
    /// The remaining loops with 0, 1, 2 and 3 unknowns, by index (3: where a default driver goes
    /// when the order sticks).
    with: [BTreeSet<usize>; 4],
    /// The loops each angle variable, and each length variable, appears in (each loop once).
    angle_loops: Vec<Vec<usize>>,
    length_loops: Vec<Vec<usize>>,
    /// The remaining loops whose unknowns changed since the last block search that found none, and
    /// whether that search must look everywhere (at the start, and after one found a block).
    changed: Vec<usize>,
    search_all: bool,
}
impl Picker {
    pub(super) fn new(system: &LoopSystem, known_angle: &[bool], known_length: &[bool]) -> Picker {
        let mut angle_loops = vec![Vec::new(); system.angles.len()];
        let mut length_loops = vec![Vec::new(); system.lengths.len()];
        let mut picker = Picker {
            count: vec![Some(0); system.loops.len()],
            with: Default::default(),
            angle_loops: Vec::new(),
            length_loops: Vec::new(),
            changed: Vec::new(),
            search_all: true,
        };
        for (l, lp) in system.loops.iter().enumerate() {
            let mut n = 0;
            for t in &lp.terms {
                let v = &system.vectors[t.vector];
                if let Angle::Var { var, .. } = v.theta
                    && angle_loops[var].last() != Some(&l)
                {
                    angle_loops[var].push(l);
                    n += usize::from(!known_angle[var]);
                }
                if let Length::Var(var) = v.r
                    && length_loops[var].last() != Some(&l)
                {
                    length_loops[var].push(l);
                    n += usize::from(!known_length[var]);
                }
            }
            picker.count[l] = Some(n);
            if n <= 3 {
                picker.with[n].insert(l);
            }
        }
        picker.angle_loops = angle_loops;
        picker.length_loops = length_loops;
        picker
    }

    pub(super) fn loops_of(&self, u: Unknown) -> &[usize] {
        match u {
            Unknown::Angle(a) => &self.angle_loops[a],
            Unknown::Length(a) => &self.length_loops[a],
        }
    }

    /// The next loop to solve, given the unknowns the last step solved.
    pub(super) fn pick(&self, last: &[Unknown]) -> Option<usize> {
        for n in [2usize, 1, 0] {
            if n > 0 {
                let sharing = last
                    .iter()
                    .flat_map(|&u| self.loops_of(u).iter().copied())
                    .filter(|l| self.with[n].contains(l))
                    .min();
                if sharing.is_some() {
                    return sharing;
                }
            }
            if let Some(&l) = self.with[n].first() {
                return Some(l);
            }
        }
        None
    }

    /// A block of the remaining loops ([`find_block`]), searched only where one can have appeared:
    /// a block that none of the loops changed since the last search that found none belongs to
    /// was not there then either, and a block of at most [`crate::block::MAX_BLOCK_LOOPS`] loops
    /// that holds a changed loop lies within that many steps of it (through shared unknowns). So a
    /// chain or ladder that sticks at every cell costs a search near that cell, not one over all its
    /// loops.
    pub(super) fn block(
        &mut self,
        system: &LoopSystem,
        known_angle: &[bool],
        known_length: &[bool],
    ) -> Option<(Vec<usize>, Vec<Unknown>)> {
        let candidates = if self.search_all {
            self.remaining()
        } else {
            let mut seen: BTreeSet<usize> = BTreeSet::new();
            let mut frontier: Vec<usize> = std::mem::take(&mut self.changed)
                .into_iter()
                .filter(|&l| self.count[l].is_some() && seen.insert(l))
                .collect();
            for _ in 1..crate::block::MAX_BLOCK_LOOPS {
                let mut next = Vec::new();
                for &l in &frontier {
                    for u in unknowns_of_loops(system, &[l], known_angle, known_length) {
                        for &m in self.loops_of(u) {
                            if self.count[m].is_some() && seen.insert(m) {
                                next.push(m);
                            }
                        }
                    }
                }
                frontier = next;
            }
            seen.into_iter().collect()
        };
        self.changed.clear();
        let found = find_block(system, &candidates, known_angle, known_length);
        self.search_all = found.is_some();
        found
    }

    /// The loops not yet solved, by index.
    pub(super) fn remaining(&self) -> Vec<usize> {
        (0..self.count.len())
            .filter(|&l| self.count[l].is_some())
            .collect()
    }

    /// The remaining loop with the fewest unknowns (the lowest index among them).
    pub(super) fn fewest_unknowns(&self) -> Option<usize> {
        if let Some(l) = self.with.iter().find_map(|w| w.first()) {
            return Some(*l);
        }
        (0..self.count.len())
            .filter_map(|l| self.count[l].map(|n| (n, l)))
            .min()
            .map(|(_, l)| l)
    }

    /// Takes loop `l` out (solved).
    pub(super) fn remove(&mut self, l: usize) {
        if let Some(n) = self.count[l].take()
            && n <= 3
        {
            self.with[n].remove(&l);
        }
    }

    /// Variable `u` is now known: each remaining loop it appears in has one unknown fewer.
    pub(super) fn now_known(&mut self, u: Unknown) {
        let loops = match u {
            Unknown::Angle(a) => std::mem::take(&mut self.angle_loops[a]),
            Unknown::Length(a) => std::mem::take(&mut self.length_loops[a]),
        };
        for &l in &loops {
            if let Some(n) = self.count[l] {
                if n <= 3 {
                    self.with[n].remove(&l);
                }
                let n = n.saturating_sub(1);
                self.count[l] = Some(n);
                self.changed.push(l);
                if n <= 3 {
                    self.with[n].insert(l);
                }
            }
        }
        match u {
            Unknown::Angle(a) => self.angle_loops[a] = loops,
            Unknown::Length(a) => self.length_loops[a] = loops,
        }
    }
}
/// The angle variables that `count` default drivers should drive so that every part of the
/// mechanism is driven: the loops are taken in the plan's order (a loop with at most two unknowns,
/// else a block of loops with two unknowns a loop), and wherever that order sticks, the next driver
/// goes to the remaining loop with the fewest unknowns, to its first unknown angle in the loop's
/// order (loops are walked from the ground, so that is a crank where the loop has one). A single
/// loop of n links gets its first n − 3 moving links, the paper's rule; a ladder of cells, one link
/// of each cell, instead of every driver landing in the first cell.
///
/// Returns at most `count` variables, fewer where the loops are all solved first (a part outside
/// every loop) or a stuck loop has no unknown angle.
pub(crate) fn default_driven_angles(system: &LoopSystem, count: usize) -> Vec<usize> {
    let (mut known_angle, mut known_length) = known_variables(system);
    let mut picker = Picker::new(system, &known_angle, &known_length);
    let mut solved = vec![false; system.loops.len()];
    let mut left = system.loops.len();
    let mut chosen = Vec::new();
    let mut last: Vec<Unknown> = Vec::new();
    let learn = |u: &[Unknown], picker: &mut Picker, ka: &mut [bool], kl: &mut [bool]| {
        for &x in u {
            match x {
                Unknown::Angle(a) => ka[a] = true,
                Unknown::Length(a) => kl[a] = true,
            }
            picker.now_known(x);
        }
    };
    while left > 0 {
        if let Some(l) = picker.pick(&last) {
            let u = unknowns_of_loops(system, &[l], &known_angle, &known_length);
            learn(&u, &mut picker, &mut known_angle, &mut known_length);
            picker.remove(l);
            solved[l] = true;
            left -= 1;
            last = u;
            continue;
        }
        if let Some((loops, u)) = picker.block(system, &known_angle, &known_length) {
            learn(&u, &mut picker, &mut known_angle, &mut known_length);
            for &l in &loops {
                picker.remove(l);
                solved[l] = true;
                left -= 1;
            }
            last = u;
            continue;
        }
        if chosen.len() == count {
            break;
        }
        let angle = picker.fewest_unknowns().and_then(|l| {
            let u = unknowns_of_loops(system, &[l], &known_angle, &known_length);
            // Never a virtual vector's angle: a chain's joints are what a user drives.
            u.iter().find_map(|x| match *x {
                Unknown::Angle(a)
                    if !matches!(
                        system.vectors[system.angles[a].root].role,
                        crate::system::Role::Virtual { .. }
                    ) =>
                {
                    Some(a)
                }
                _ => None,
            })
        });
        let Some(a) = angle else { break };
        chosen.push(a.0);
        learn(
            &[Unknown::Angle(a)],
            &mut picker,
            &mut known_angle,
            &mut known_length,
        );
        last = vec![Unknown::Angle(a)];
    }
    chosen
}
