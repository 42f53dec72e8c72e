//! One picture of a mechanism: which state (a step of a turn of the first driver, or a driver angle),
//! seen from which link, with which ghosts and traces, framed so that the whole turn fits. Used by
//! `nbar render` and by the snapshot tests, so both draw the same thing.

use nbar_solver::{
    Body, Branching, DriverValue, Inversion, Mechanism, OnLimit, Schedule, Simulation, SimulationOptions,
    SolveError, State,
};

use std::sync::Arc;

use nbar_solver::forces::ForcePlan;

use super::camera::{Camera, fit_camera, motion_bounds};
use super::scene::{
    ContourOptions, DEFAULT_GHOSTS, Labels, Scene, SceneOptions, SolvedForces, Theme, build_scene,
    nearest_ghosts,
};

/// What to draw.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameOptions {
    /// Image size in pixels.
    pub size: [u32; 2],
    /// Draw this step of the turn (0: the initial state)…
    pub step: Option<usize>,
    /// …or the first driver at this angle (rad).
    pub angle: Option<f64>,
    /// Contour colouring.
    pub contour: Option<ContourOptions>,
    /// Draw the other configurations as ghosts.
    pub all_configurations: bool,
    /// How many ghosts at most (the nearest); `None`: [`DEFAULT_GHOSTS`].
    pub ghost_limit: Option<usize>,
    /// Which labels to draw.
    pub labels: Labels,
    /// The link drawn as the ground (an inversion).
    pub ground: Option<Body>,
    /// Joints whose paths over the turn are drawn.
    pub traces: Vec<usize>,
    /// Velocity arrows.
    pub arrows: bool,
    /// Acceleration arrows.
    pub acceleration_arrows: bool,
    /// Theme.
    pub theme: Theme,
    /// Mark the instant centres of these pairs (indices into [`nbar_solver::Centres::pairs`]).
    pub centres: Option<Vec<usize>>,
    /// Draw the fixed and moving centrodes of those pairs over the turn.
    pub centrodes: bool,
    /// Draw each pin's force from the file's `dynamics` (kinetostatics).
    pub forces: bool,
    /// Draw each traced joint's tolerance band (the worst case, first order) for these
    /// tolerances around its path; only with the real ground.
    pub tolerances: Option<Vec<nbar_solver::tolerance::Tolerance>>,
}

/// The force equations a picture needs: for `--forces` or a force contour, and only from the real
/// ground (the forces are its).
fn force_plan_for(
    m: &Mechanism,
    options: &FrameOptions,
    contour: Option<ContourOptions>,
) -> Option<Arc<ForcePlan>> {
    let force_contour = contour.is_some_and(|c| c.quantity == nbar_solver::contour::Quantity::Force);
    ((options.forces || force_contour) && options.ground.is_none())
        .then(|| m.force_plan(true).ok().map(Arc::new))
        .flatten()
}

/// The scene options of `options` over the run `run` (contour, traces, arrows, theme, ground, labels,
/// centres), with the centrodes drawn at `now` when asked for, and the forces at `now` (at `time`)
/// solved once from `plan`.
fn scene_options(
    m: &Mechanism,
    options: &FrameOptions,
    contour: Option<ContourOptions>,
    run: &[State],
    (now, time): (&State, f64),
    plan: Option<&Arc<ForcePlan>>,
) -> SceneOptions {
    let mut out = SceneOptions {
        contour,
        traces: options
            .traces
            .iter()
            .map(|&j| run.iter().map(|s| s.joints[j].p).collect())
            .collect(),
        arrows: options.arrows,
        acceleration_arrows: options.acceleration_arrows,
        theme: options.theme,
        ground: options.ground.as_ref().map(|g| g.name.clone()),
        labels: options.labels,
        // The bodies and their pairs found once, for every frame drawn with these options.
        centres: (options.centres.clone())
            .map(|pairs| (std::sync::Arc::new(nbar_solver::Centres::new(m.system())), pairs)),
        centrodes: Default::default(),
        forces: plan.and_then(|p| SolvedForces::solve(p.clone(), m.system(), now, time)),
        force_arrows: options.forces,
        trace_bands: Vec::new(),
    };
    if options.centrodes {
        out.centrodes = centrodes_at(m, &out, run, now);
    }
    out
}

/// The centrodes of the pairs `options` marks, over `run`, drawn at `now` (none without a layer).
fn centrodes_at(
    m: &Mechanism,
    options: &SceneOptions,
    run: &[State],
    now: &State,
) -> [Vec<Vec<glam::DVec2>>; 2] {
    match &options.centres {
        Some((centres, pairs)) => super::centres::centrode_paths(m, centres, pairs, run, now),
        None => Default::default(),
    }
}

/// Why a frame cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    /// Occurs when the mechanism does not solve at the requested input.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// Occurs when the requested step is beyond the turn (which a limit may cut short).
    #[error("step {0}: the turn has steps 0 to {1}")]
    Step(usize, usize),
    /// Occurs when the configurations cannot be listed.
    #[error(transparent)]
    Plan(#[from] nbar_solver::PlanError),
    /// Occurs when an animation's rate or length is not a positive number.
    #[error("{0} must be a positive number")]
    Rate(&'static str),
    /// Occurs when tolerance bands are asked of an inversion (they are the real ground's).
    #[error("tolerance bands are drawn with the mechanism's own ground only, not with --ground")]
    BandsInverted,
    /// Occurs when the tolerance bands cannot be found at a step of the run (a singular pose).
    #[error("the tolerance bands at step {step}: {message}")]
    Bands {
        /// The step.
        step: usize,
        /// Why.
        message: String,
    },
    /// Occurs when an animation would have more frames than an animation may.
    #[error("the animation would have {0} frames; at most {max} are made (fewer --fps or --turns)", max = MAX_FRAMES)]
    TooManyFrames(f64),
}

/// The most frames an animation may have (two minutes at 30 frames a second).
pub const MAX_FRAMES: usize = 3600;

/// The other configurations than `state`'s at `input`, each as seen by `seen` (the ghosts).
fn ghosts_at(
    m: &Mechanism,
    input: &[DriverValue],
    state: &State,
    seen: &dyn Fn(&State) -> State,
) -> Result<Vec<State>, FrameError> {
    let sys = m.system();
    Ok(m.configurations(input)?
        .iter()
        .filter(|c| **c != state.configuration)
        .filter_map(|c| {
            let mut s = m.plan().seed_state(sys);
            s.configuration = c.clone();
            m.plan()
                .solve_position(input, Branching::Keep, &mut s)
                .ok()
                .map(|()| seen(&s))
        })
        .collect())
}

/// `s` as seen from `ground` (a copy of it for the real ground).
fn seen_from(m: &Mechanism, ground: Option<&Body>, s: &State) -> State {
    match ground {
        Some(g) => Inversion::of(m.system(), g, s).invert(s),
        None => s.clone(),
    }
}

/// The worst-case tolerance band of each traced joint at each state of `run`, when `options` asks
/// for bands (else none).
fn trace_bands(m: &Mechanism, options: &FrameOptions, run: &[State]) -> Result<Vec<Vec<f64>>, FrameError> {
    let Some(tolerances) = &options.tolerances else {
        return Ok(Vec::new());
    };
    if options.ground.is_some() {
        return Err(FrameError::BandsInverted);
    }
    let mut out = vec![Vec::with_capacity(run.len()); options.traces.len()];
    let plan = m.band_plan(tolerances).map_err(|e| FrameError::Bands {
        step: 0,
        message: e.to_string(),
    })?;
    for (step, s) in run.iter().enumerate() {
        let bands = plan.bands(s).map_err(|e| FrameError::Bands {
            step,
            message: e.to_string(),
        })?;
        for (radii, &j) in out.iter_mut().zip(&options.traces) {
            radii.push(bands.worst[j]);
        }
    }
    Ok(out)
}

/// Builds the scene and the camera of one picture.
///
/// # Errors
/// When the mechanism does not solve at a step of the run, or the options name a link, joint or configuration it does not have.
pub fn frame(m: &Mechanism, options: &FrameOptions) -> Result<(Scene, Camera), FrameError> {
    let dt = m.turn_dt();
    let run_options = SimulationOptions {
        schedule: Schedule::Time { dt, steps: 360 },
        on_limit: OnLimit::Stop,
        configuration: None,
        ..Default::default()
    };
    let mut sim = Simulation::new(m, run_options)?;
    let mut run = vec![sim.state().clone()];
    while sim.advance()? {
        run.push(sim.state().clone());
    }
    let seen = |s: &State| seen_from(m, options.ground.as_ref(), s);
    let run: Vec<State> = run.iter().map(seen).collect();
    let (state, input, time) = match (options.step, options.angle) {
        (Some(k), _) => match run.get(k) {
            Some(s) => (s.clone(), m.input_at(k as f64 * dt), k as f64 * dt),
            None => return Err(FrameError::Step(k, run.len() - 1)),
        },
        (None, Some(angle)) => {
            let mut input: Vec<DriverValue> = m.initial_input();
            if let Some(first) = input.first_mut() {
                first.value = angle;
            }
            let mut s = m.initial_state()?;
            m.plan().solve(&input, Branching::Nearest, &mut s)?;
            (seen(&s), input, 0.0)
        }
        (None, None) => (run[0].clone(), m.initial_input(), 0.0),
    };
    let ghosts = if options.all_configurations {
        let all = ghosts_at(m, &input, &state, &seen)?;
        nearest_ghosts(&state, all, options.ghost_limit.unwrap_or(DEFAULT_GHOSTS))
    } else {
        Vec::new()
    };
    let ground = options.ground.as_ref().map(|g| g.name.clone());
    let plan = force_plan_for(m, options, options.contour);
    let mut scene_options = scene_options(m, options, options.contour, &run, (&state, time), plan.as_ref());
    scene_options.trace_bands = trace_bands(m, options, &run)?;
    let scene = build_scene(m, &state, &ghosts, &scene_options);
    // The camera holds the whole turn: the union of every step's scene.
    let (lo, hi) = motion_bounds(m, &scene, &run, ground);
    let reserve = if scene.colour_bar.is_some() {
        super::scene::ColourBar::reserve(options.size)
    } else {
        0.0
    };
    let camera = fit_camera((lo, hi), options.size, 0.05, reserve);
    Ok((scene, camera))
}

/// A run drawn frame by frame, for an animation: `turns` turns of the first driver (or, when it does
/// not turn, 360 steps of the default time step a turn) at `fps` frames a second of the run's own
/// time (rounded to whole frames a turn), the last frame one step short of where the first is again, so that a looping animation of
/// a crank closes seamlessly. A driver that reaches a limit turns back there. The colour range of a
/// contour and the camera are the whole run's, so that a colour and a place mean one thing in every
/// frame; traces are the whole run's paths.
#[derive(Debug, Clone)]
pub struct Film {
    states: Vec<State>,
    inputs: Vec<Vec<DriverValue>>,
    scene_options: SceneOptions,
    /// The most ghosts a frame shows, when it shows them.
    ghosts: Option<usize>,
    camera: Camera,
    delay: f64,
    /// The centrodes move with their bodies: drawn anew for every frame.
    centrodes: bool,
    /// The force equations, solved anew for every frame's state (none in an inversion).
    force_plan: Option<Arc<ForcePlan>>,
}

impl Film {
    /// Plans the frames of `options` (its `step` and `angle` are not used: every frame is drawn).
    ///
    /// # Errors
    /// When `fps` or `turns` is not positive, the animation would have more than [`MAX_FRAMES`]
    /// frames, or the mechanism does not solve along the run.
    pub fn new(m: &Mechanism, options: &FrameOptions, fps: f64, turns: f64) -> Result<Film, FrameError> {
        if !(fps > 0.0) || !fps.is_finite() {
            return Err(FrameError::Rate("--fps"));
        }
        if !(turns > 0.0) || !turns.is_finite() {
            return Err(FrameError::Rate("--turns"));
        }
        let period = 360.0 * m.turn_dt();
        // Whole frames a turn, so that every whole turn starts on a frame.
        let per_turn = (period * fps).round().max(2.0);
        let wanted = (per_turn * turns).round();
        if !(wanted <= MAX_FRAMES as f64) {
            return Err(FrameError::TooManyFrames(wanted));
        }
        let frames = (wanted as usize).max(2);
        let dt = period / per_turn;
        let run_options = SimulationOptions {
            schedule: Schedule::Time {
                dt,
                steps: frames - 1,
            },
            on_limit: OnLimit::Reverse,
            configuration: None,
            ..Default::default()
        };
        let mut sim = Simulation::new(m, run_options)?;
        let seen = |s: &State| seen_from(m, options.ground.as_ref(), s);
        let mut states = vec![seen(sim.state())];
        let mut inputs = vec![sim.input().to_vec()];
        while sim.advance()? {
            states.push(seen(sim.state()));
            inputs.push(sim.input().to_vec());
        }
        let ground = options.ground.as_ref().map(|g| g.name.clone());
        let mut contour = options.contour;
        if let Some(c) = &mut contour
            && c.range == nbar_solver::contour::Range::Auto
        {
            let bodies = m.system().bodies();
            let (min, max) = match (c.quantity, m.force_plan(true)) {
                (nbar_solver::contour::Quantity::Force, Ok(plan)) => {
                    let times = (0..states.len()).map(|k| k as f64 * dt);
                    nbar_solver::contour::force_run_range(
                        &bodies,
                        m.system(),
                        &plan,
                        states.iter().zip(times),
                    )
                }
                _ => nbar_solver::contour::run_range(&bodies, &states, c.quantity),
            };
            c.range = nbar_solver::contour::Range::Fixed { min, max };
        }
        let force_plan = force_plan_for(m, options, contour);
        let mut scene_options = scene_options(
            m,
            options,
            contour,
            &states,
            (&states[0], 0.0),
            force_plan.as_ref(),
        );
        scene_options.trace_bands = trace_bands(m, options, &states)?;
        let first = build_scene(m, &states[0], &[], &scene_options);
        let (lo, hi) = motion_bounds(m, &first, &states, ground);
        let reserve = if first.colour_bar.is_some() {
            super::scene::ColourBar::reserve(options.size)
        } else {
            0.0
        };
        Ok(Film {
            camera: fit_camera((lo, hi), options.size, 0.05, reserve),
            centrodes: options.centrodes && options.centres.is_some(),
            states,
            inputs,
            scene_options,
            force_plan,
            ghosts: options
                .all_configurations
                .then(|| options.ghost_limit.unwrap_or(DEFAULT_GHOSTS)),
            delay: dt,
        })
    }

    /// How many frames.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether there are no frames (never: a film has at least two).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The camera every frame is drawn with.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// How long each frame shows, in seconds of the run.
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// The states drawn, seen from the chosen ground.
    pub fn states(&self) -> &[State] {
        &self.states
    }

    /// The scene of frame `k` (`k < len()`).
    ///
    /// # Errors
    /// When the other configurations (the ghosts) cannot be listed at that frame.
    pub fn scene(&self, m: &Mechanism, k: usize) -> Result<Scene, FrameError> {
        let state = &self.states[k];
        let ghosts = if let Some(n) = self.ghosts {
            let ground = self
                .scene_options
                .ground
                .as_deref()
                .and_then(|g| m.system().body(g));
            // The ghosts are solved in the real ground's frame, then seen like the frame itself.
            let all = ghosts_at(m, &self.inputs[k], state, &|s| seen_from(m, ground.as_ref(), s))?;
            nearest_ghosts(state, all, n)
        } else {
            Vec::new()
        };
        if self.centrodes || self.force_plan.is_some() {
            let mut options = self.scene_options.clone();
            options.forces = (self.force_plan.clone())
                .and_then(|p| SolvedForces::solve(p, m.system(), state, k as f64 * self.delay));
            if self.centrodes {
                options.centrodes = centrodes_at(m, &options, &self.states, state);
            }
            return Ok(build_scene(m, state, &ghosts, &options));
        }
        Ok(build_scene(m, state, &ghosts, &self.scene_options))
    }
}
