//! Playback: a run of the mechanism computed ahead (every state of the schedule, as `nbar simulate`
//! would step it), which the player then moves through. Recomputed only when the mechanism or the
//! run's settings change, so playing, scrubbing and plotting never solve.

use nbar_solver::{
    AtChangePoint, DriverValue, Event, Mechanism, Schedule, Simulation, SimulationOptions, SolveError, State,
};

/// The most states one run holds.
pub const MAX_RUN_STEPS: usize = 100_000;

pub use nbar_solver::RunSettings;

/// A computed run.
#[derive(Debug, Clone)]
pub struct Run {
    /// The states, step 0 first.
    pub states: Vec<State>,
    /// The time of each state.
    pub times: Vec<f64>,
    /// The drivers' values at each state.
    pub inputs: Vec<Vec<DriverValue>>,
    /// Limits, reversals and branch switches.
    pub events: Vec<Event>,
    /// The time step used.
    pub dt: f64,
}

impl Run {
    /// Computes the run of `m` under `settings`, starting at time `t0` in the assembly of `start`
    /// (default: the one nearest the sketch). Starting at t₀ shifts every driver law θ(t) = θ₀ + ωt + ½αt² to
    /// θ'(s) = θ(t₀) + (ω + αt₀)s + ½αs², s = t − t₀, which is the same motion.
    ///
    /// # Errors
    /// When the mechanism does not solve at the start of the run (a failure later ends the run
    /// there: the states so far stay playable).
    pub fn compute(
        m: &Mechanism,
        settings: &RunSettings,
        t0: f64,
        start: Option<&State>,
    ) -> Result<Run, SolveError> {
        let mut run = Run {
            states: Vec::new(),
            times: Vec::new(),
            inputs: Vec::new(),
            events: Vec::new(),
            dt: 0.0,
        };
        run.recompute(m, settings, t0, start)?;
        Ok(run)
    }

    /// As [`Run::compute`], into this run's buffers: a run recomputed while a joint is dragged (the
    /// same number of states of the same size) allocates nothing per step. On error the run is left
    /// as it was.
    ///
    /// # Errors
    /// As [`Run::compute`].
    pub fn recompute(
        &mut self,
        m: &Mechanism,
        settings: &RunSettings,
        t0: f64,
        start: Option<&State>,
    ) -> Result<(), SolveError> {
        let options = SimulationOptions {
            start: start.cloned(),
            start_time: t0,
            ..settings.options(m, MAX_RUN_STEPS)?
        };
        let dt = match options.schedule {
            Schedule::Time { dt, .. } => dt,
            _ => settings.time_step(m).unwrap_or(0.0),
        };
        let mut sim = Simulation::new(m, options)?;
        // From here on the run succeeds (a failure that is not a limit ends it where it is; the
        // states so far stay playable), so the old states can be overwritten.
        self.times.clear();
        self.dt = dt;
        let mut k = 0;
        loop {
            let keep = |buf: &mut Vec<State>, s: &State| match buf.get_mut(k) {
                Some(old) => old.clone_from(s),
                None => buf.push(s.clone()),
            };
            keep(&mut self.states, sim.state());
            match self.inputs.get_mut(k) {
                Some(old) => {
                    old.clear();
                    old.extend_from_slice(sim.input());
                }
                None => self.inputs.push(sim.input().to_vec()),
            }
            self.times.push(t0 + sim.time());
            k += 1;
            if !matches!(sim.advance(), Ok(true)) {
                break;
            }
        }
        self.states.truncate(k);
        self.inputs.truncate(k);
        self.events.clear();
        self.events.extend(sim.events().iter().cloned());
        Ok(())
    }

    /// Writes the whole run to `rec` (as `nbar simulate` records it) and finishes the recording.
    ///
    /// # Errors
    /// When the recorder cannot write.
    pub fn record(&self, mut rec: Box<dyn crate::record::Recorder + '_>) -> std::io::Result<()> {
        for (k, st) in self.states.iter().enumerate() {
            rec.record(k, self.times[k], &self.inputs[k], st)?;
        }
        rec.finish(&self.events)
    }

    /// The first driver's value at step k (rad or length; 0 without drivers).
    pub fn input(&self, k: usize) -> f64 {
        self.inputs
            .get(k)
            .and_then(|i| i.first())
            .map_or(0.0, |d| d.value)
    }

    /// The last step.
    pub fn last(&self) -> usize {
        self.states.len().saturating_sub(1)
    }

    /// The limit reached at or before `step`, if any: (step, driver value).
    pub fn limit_before(&self, step: usize) -> Option<(usize, f64)> {
        self.limit_event_before(step).map(|(s, v, _)| (s, v))
    }

    /// As [`Run::limit_before`], with why the drivers cannot go on there.
    pub fn limit_event_before(&self, step: usize) -> Option<(usize, f64, &nbar_solver::SolveError)> {
        self.events.iter().rev().find_map(|e| match e {
            Event::Limit {
                step: s,
                value,
                reason,
                ..
            } if *s <= step => Some((*s, *value, reason)),
            _ => None,
        })
    }

    /// The last change point the run passed by `step`: the step reached after it, the first driver's
    /// value there and the branch taken.
    pub fn change_point_before(&self, step: usize) -> Option<(usize, f64, AtChangePoint)> {
        self.events.iter().rev().find_map(|e| match e {
            Event::ChangePoint {
                step: s,
                value,
                taken,
                ..
            } if *s <= step => Some((*s, *value, *taken)),
            _ => None,
        })
    }
}

/// The assemblies of the mechanism at one step of a run, each fully solved (the others are drawn as
/// ghosts): the configurations of its two-root loops and, for a mechanism with blocks, the blocks'
/// other solutions ([`Mechanism::assemblies_at`]); solved once, when first asked for, and kept with
/// the run.
#[derive(Debug)]
pub struct Listing {
    /// The assemblies' states, or why they cannot be listed.
    pub list: Result<Vec<State>, nbar_solver::PlanError>,
    /// The distance (length units) within which two poses are one assembly.
    pub tolerance: f64,
}

/// Seeds tried for the other solutions of a mechanism's blocks at each step.
pub const BLOCK_SEEDS: usize = 32;

impl Listing {
    /// Whether `a` is the assembly `b` (every joint within the tolerance).
    pub fn same(&self, a: &State, b: &State) -> bool {
        a.joints
            .iter()
            .zip(&b.joints)
            .all(|(p, q)| (p.p - q.p).length() <= self.tolerance)
    }

    /// Which listed assembly `state` is, if any.
    pub fn index_of(&self, state: &State) -> Option<usize> {
        self.list
            .as_deref()
            .ok()?
            .iter()
            .position(|s| self.same(s, state))
    }

    /// The states of the assemblies other than `current`'s.
    pub fn others<'a>(&'a self, current: &'a State) -> impl Iterator<Item = &'a State> + 'a {
        let list = self.list.as_deref().unwrap_or(&[]);
        list.iter().filter(move |s| !self.same(s, current))
    }
}

/// The most configurations solved ahead at every step of a run (see [`Listings::prepare_all`]).
pub const MAX_PREPARED_CONFIGURATIONS: usize = 64;

/// The [`Listing`] of each step of a run, solved on first sight, so that a frame that shows a step
/// again — the configurations panel, the ghosts — solves nothing; `prepare_all` solves every step
/// ahead before playback with ghosts. Counts its solves into a shared counter (the app's, which a
/// test reads to check that frames during playback solve nothing).
#[derive(Debug)]
pub struct Listings {
    steps: std::cell::RefCell<Vec<Option<std::rc::Rc<Listing>>>>,
    solves: std::rc::Rc<std::cell::Cell<u64>>,
}

impl Listings {
    /// Empty listings for a run of `steps` states, counting solves into `solves`.
    pub fn new(steps: usize, solves: std::rc::Rc<std::cell::Cell<u64>>) -> Listings {
        Listings {
            steps: std::cell::RefCell::new(vec![None; steps]),
            solves,
        }
    }

    /// Step k's listing if it was solved already.
    pub fn cached(&self, k: usize) -> Option<std::rc::Rc<Listing>> {
        self.steps.borrow().get(k).cloned().flatten()
    }

    /// Step k's listing, solved now if it was not yet (2ⁿ position solves for n two-root loops, and
    /// one full solve per configuration found).
    pub fn at(&self, m: &Mechanism, run: &Run, k: usize) -> Option<std::rc::Rc<Listing>> {
        if let Some(l) = self.cached(k) {
            return Some(l);
        }
        let input = run.inputs.get(k)?;
        let list = m.assemblies_at(input, BLOCK_SEEDS);
        let tried = match &list {
            Ok(found) => {
                let seeds = if m.plan().blocks() > 0 { BLOCK_SEEDS } else { 0 };
                (1u64 << m.plan().branches()) + (seeds + found.len()) as u64
            }
            Err(_) => 0,
        };
        self.solves.set(self.solves.get() + tried);
        let listing = std::rc::Rc::new(Listing {
            list,
            tolerance: 1e-9 * m.system().size(),
        });
        if let Some(slot) = self.steps.borrow_mut().get_mut(k) {
            *slot = Some(listing.clone());
        }
        Some(listing)
    }

    /// Solves every step's listing ahead (once), when there are at most
    /// [`MAX_PREPARED_CONFIGURATIONS`] configurations to try at each; returns whether every step is
    /// listed.
    pub fn prepare_all(&self, m: &Mechanism, run: &Run) -> bool {
        if 1usize
            .checked_shl(m.plan().branches() as u32)
            .is_none_or(|n| n > MAX_PREPARED_CONFIGURATIONS)
        {
            return false;
        }
        for k in 0..run.states.len() {
            self.at(m, run, k);
        }
        true
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn jansen_sweep_turns_the_crank_once() {
        let x = crate::bench_hooks::jansen_sweeps(2);
        let m = Mechanism::from_json(crate::bench_hooks::JANSEN).unwrap();
        let s = m.initial_state().unwrap();
        let h = m.system().joints.iter().position(|j| j.name == "H").unwrap();
        // Whole turns of the crank bring the foot back to where it started.
        let x0 = s.joints[h].p.x;
        assert!((x - x0).abs() < 1e-9, "{x} vs {x0}");
    }

    #[test]
    fn default_run_is_one_turn_of_the_crank() {
        let m = Mechanism::default_four_bar();
        let run = Run::compute(&m, &RunSettings::default(), 0.0, None).unwrap();
        assert_eq!(run.states.len(), 361);
        let turn = run.input(360) - run.input(0);
        assert!((turn - std::f64::consts::TAU).abs() < 1e-12, "{turn}");
    }

    #[test]
    fn shifted_start_is_the_same_motion() {
        let m = Mechanism::default_four_bar();
        let s = RunSettings::default();
        let a = Run::compute(&m, &s, 0.0, None).unwrap();
        let b = Run::compute(&m, &s, a.times[90], None).unwrap();
        for k in 0..100 {
            let (pa, pb) = (a.states[90 + k].joints[3].p, b.states[k].joints[3].p);
            assert!((pa - pb).length() < 1e-12, "step {k}: {pa} vs {pb}");
        }
    }
}
