//! One picture of a mechanism: which state (a step of a turn of the first driver, or a driver angle),
//! seen from which link, with which ghosts and traces, framed so that the whole turn fits. Used by
//! `nbar render` and by the snapshot tests, so both draw the same thing.

use nbar_solver::{
    Body, Branching, DriverValue, Frame, Mechanism, OnLimit, Schedule, Simulation, SimulationOptions,
    SolveError, State,
};

use super::camera::{Camera, fit_camera, motion_bounds};
use super::scene::{ContourOptions, Scene, SceneOptions, Theme, build_scene};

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
}

/// Builds the scene and the camera of one picture.
///
/// # Errors
/// When the mechanism does not solve at a step of the run, or the options name a link, joint or configuration it does not have.
pub fn frame(m: &Mechanism, options: &FrameOptions) -> Result<(Scene, Camera), FrameError> {
    let sys = &m.system;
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
    let seen = |s: &State| -> State {
        match &options.ground {
            Some(g) => Frame::of(sys, g, s).invert(s),
            None => s.clone(),
        }
    };
    let run: Vec<State> = run.iter().map(seen).collect();
    let (state, input) = match (options.step, options.angle) {
        (Some(k), _) => match run.get(k) {
            Some(s) => (s.clone(), m.input_at(k as f64 * dt)),
            None => return Err(FrameError::Step(k, run.len() - 1)),
        },
        (None, Some(angle)) => {
            let mut input: Vec<DriverValue> = m.initial_input();
            if let Some(first) = input.first_mut() {
                first.value = angle;
            }
            let mut s = m.initial_state()?;
            m.plan.solve(&input, Branching::Nearest, &mut s)?;
            (seen(&s), input)
        }
        (None, None) => (run[0].clone(), m.initial_input()),
    };
    let ghosts: Vec<State> = if options.all_configurations {
        m.configurations(&input)?
            .iter()
            .filter(|c| **c != state.configuration)
            .filter_map(|c| {
                let mut s = m.plan.seed_state(sys);
                s.configuration = c.clone();
                m.plan
                    .solve_position(&input, Branching::Keep, &mut s)
                    .ok()
                    .map(|()| seen(&s))
            })
            .collect()
    } else {
        Vec::new()
    };
    let ground = options.ground.as_ref().map(|g| g.name.clone());
    let traces = options
        .traces
        .iter()
        .map(|&j| run.iter().map(|s| s.joints[j].p).collect())
        .collect();
    let scene_options = SceneOptions {
        contour: options.contour,
        traces,
        arrows: options.arrows,
        acceleration_arrows: options.acceleration_arrows,
        theme: options.theme,
        ground: ground.clone(),
    };
    let scene = build_scene(m, &state, &ghosts, &scene_options);
    // The camera holds the whole turn: the union of every step's scene.
    let (lo, hi) = motion_bounds(m, &scene, &run, ground);
    let reserve = if scene.colour_bar.is_some() {
        super::scene::ColourBar::WIDTH
    } else {
        0.0
    };
    let camera = fit_camera((lo, hi), options.size, 0.05, reserve);
    Ok((scene, camera))
}
