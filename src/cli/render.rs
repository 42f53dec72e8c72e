//! `nbar render`: a drawing of the mechanism (SVG, PNG, DXF) at one step, or an animation (GIF,
//! APNG) over turns of its driver, with contours, traces, labels, centres and forces as asked.

use std::path::Path;

use anyhow::{Context, bail};
use nbar_app::render::{AnimationFormat, Film, FrameOptions, Theme};
use nbar_solver::{DriverTarget, Mechanism};

use super::args::{ContourChoice, MapChoice, RenderArgs, ThemeChoice, parse_size};
use super::input::{Loaded, ground_link, load};
use super::output::write_all_or_nothing;
use crate::safety::{check_interrupt, check_outputs};

/// `nbar render`: the mechanism drawn at one step of a turn as SVG, PNG, DXF, or animated over
/// turns as GIF or APNG; every drawing made before any is written, all written or none.
pub(super) fn render(args: &RenderArgs) -> anyhow::Result<()> {
    use nbar_app::render::{frame, svg};
    let outputs: Vec<(&str, &Path)> = [
        ("--svg", &args.svg),
        ("--png", &args.png),
        ("--gif", &args.gif),
        ("--apng", &args.apng),
        ("--dxf", &args.dxf),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
    .collect();
    check_outputs(&[args.file.as_path()], &outputs)?;
    let Loaded {
        label, mechanism: m, ..
    } = load(Some(&args.file))?;
    let options = frame_options(args, &m, &label)?;
    check_forces(args, &m, &options, &label)?;
    let (scene, camera) = frame(&m, &options).with_context(|| label.clone())?;
    // Both drawings are made before either is written, and written before either replaces its target.
    let mut drawings: Vec<(&Path, Vec<u8>)> = Vec::new();
    if let Some(out) = &args.svg {
        drawings.push((out, svg::to_svg(&scene, &camera).into_bytes()));
    }
    if let Some(out) = &args.dxf {
        drawings.push((out, nbar_app::render::dxf::to_dxf(&scene).into_bytes()));
    }
    let animations = [
        (&args.gif, AnimationFormat::Gif),
        (&args.apng, AnimationFormat::Apng),
    ];
    if args.png.is_some() || animations.iter().any(|(p, _)| p.is_some()) {
        pixels(args, &m, &options, (&scene, &camera), &label, &mut drawings)?;
    }
    check_interrupt()?;
    write_all_or_nothing(&drawings)
}

/// The drawing's options from the arguments: its size, the frame it is seen from, the traces,
/// the step or angle, the contour, theme, labels, centres and arrows.
fn frame_options(args: &RenderArgs, m: &Mechanism, label: &str) -> anyhow::Result<FrameOptions> {
    use nbar_solver::contour::{ColourMap, Quantity, Range};
    let sys = m.system();
    let size = parse_size(&args.size)?;
    let ground = args
        .ground
        .as_deref()
        .map(|name| ground_link(sys, name))
        .transpose()?;
    let traces: Vec<usize> = args
        .trace
        .iter()
        .map(|name| {
            sys.joint_index(name).with_context(|| {
                format!(
                    "--trace {name}: no such joint; the joints are {}",
                    sys.joints
                        .iter()
                        .map(|j| j.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
        })
        .collect::<anyhow::Result<_>>()?;
    if args.angle.is_some_and(|deg| !deg.is_finite()) {
        bail!("--angle must be a number of degrees");
    }
    if let (Some(_), Some(d)) = (args.angle, sys.drivers.first())
        && matches!(d.target, DriverTarget::Length(_))
    {
        bail!(
            "--angle is in degrees, for an angle driver; {label}'s first driver {} is a length: use --step",
            d.name
        );
    }
    let contour = args.contour.map(|c| nbar_app::render::scene::ContourOptions {
        quantity: match c {
            ContourChoice::Omega => Quantity::Omega,
            ContourChoice::Alpha => Quantity::Alpha,
            ContourChoice::V => Quantity::Speed,
            ContourChoice::A => Quantity::Acceleration,
            ContourChoice::Force => Quantity::Force,
        },
        gradient: args.gradient,
        map: match args.map {
            MapChoice::Paper => ColourMap::Paper,
            MapChoice::Turbo => ColourMap::Turbo,
        },
        range: Range::Auto,
    });
    let theme = match args.theme {
        ThemeChoice::Light => Theme::Light,
        ThemeChoice::Dark => Theme::Dark,
    };
    let spec = match (&args.centres, args.centrodes) {
        (Some(spec), _) => Some(spec.as_str()),
        (None, true) => Some("secondary"),
        (None, false) => None,
    };
    let centres = spec
        .map(|spec| {
            let all = nbar_solver::Centres::new(sys);
            nbar_app::render::centres::chosen_pairs(&all, Some(spec))
        })
        .transpose()
        .with_context(|| format!("{label}: --centres"))?;
    Ok(FrameOptions {
        size,
        step: args.step,
        angle: args.angle.map(f64::to_radians),
        contour,
        all_configurations: args.all_configurations || args.ghosts.is_some(),
        ghost_limit: args.ghosts,
        labels: nbar_app::render::scene::Labels {
            joints: !args.no_joint_labels,
            links: args.link_labels,
            dimensions: args.dimensions,
            scale_bar: args.scale_bar,
        },
        ground,
        traces,
        arrows: args.arrows,
        acceleration_arrows: args.acceleration_arrows,
        theme,
        centres,
        centrodes: args.centrodes,
        forces: args.forces,
        tolerances: tolerances_of(args, m).with_context(|| format!("{label}: --tolerance"))?,
    })
}

/// The tolerances of `--tolerance [T] [--length-tolerance L]`: every hole within ±T and every
/// link length within ±L (L = T unless given), or the file's own; none without the flag.
fn tolerances_of(
    args: &RenderArgs,
    m: &Mechanism,
) -> anyhow::Result<Option<Vec<nbar_solver::tolerance::Tolerance>>> {
    match args.tolerance {
        None => Ok(None),
        Some(Some(t)) => Ok(Some(m.uniform_tolerances(t, args.length_tolerance.unwrap_or(t))?)),
        Some(None) => Ok(Some(m.file_tolerances()?.ok_or_else(|| {
            anyhow::anyhow!("the file gives no `tolerances`: give --tolerance T")
        })?)),
    }
}

/// Forces drawn (`--forces`, `--contour force`) need the file's `dynamics`, in the real ground's
/// frame for a contour, and force equations that can be planned.
fn check_forces(args: &RenderArgs, m: &Mechanism, options: &FrameOptions, label: &str) -> anyhow::Result<()> {
    let force_contour = matches!(args.contour, Some(ContourChoice::Force));
    if args.forces || force_contour {
        let what = if args.forces {
            "--forces"
        } else {
            "--contour force"
        };
        if m.dynamics().is_none() {
            bail!(
                "{label}: {what}: the file has no `dynamics` (masses, gravity, loads): there are no forces to draw"
            );
        }
        if force_contour && options.ground.is_some() {
            bail!("{label}: --contour force: the forces are the real ground's; draw them without --ground");
        }
        m.force_plan(true).with_context(|| format!("{label}: {what}"))?;
    }
    Ok(())
}

/// The drawings that need the GPU: the PNG and the animations, each pushed to `drawings`.
fn pixels<'a>(
    args: &'a RenderArgs,
    m: &Mechanism,
    options: &FrameOptions,
    (scene, camera): (&nbar_app::render::scene::Scene, &nbar_app::render::Camera),
    label: &str,
    drawings: &mut Vec<(&'a Path, Vec<u8>)>,
) -> anyhow::Result<()> {
    let animations = [
        (&args.gif, AnimationFormat::Gif),
        (&args.apng, AnimationFormat::Apng),
    ];
    use nbar_app::render::{gpu, readback};
    let device = gpu::Gpu::new()?;
    eprintln!("{label}: rendering on {}", device.describe());
    let mut renderer = gpu::Renderer::new(&device.device, &device.queue, gpu::OFFSCREEN_FORMAT);
    if let Some(out) = &args.png {
        let pixels = readback::render_offscreen(&device, &mut renderer, scene, camera)?;
        drawings.push((out, readback::encode_png(&pixels, camera.size)?));
    }
    let film = animations
        .iter()
        .any(|(p, _)| p.is_some())
        .then(|| Film::new(m, options, args.fps, args.turns))
        .transpose()
        .with_context(|| label.to_string())?;
    for (out, format) in animations {
        if let (Some(out), Some(film)) = (out, &film) {
            let bytes =
                animate(m, film, format, &device, &mut renderer).with_context(|| label.to_string())?;
            drawings.push((out, bytes));
        }
    }
    Ok(())
}

/// Draws every frame of `film` off-screen into an animation of `format`
/// ([`nbar_app::render::animation::animate`]); an interrupt stops it between frames.
fn animate(
    m: &Mechanism,
    film: &Film,
    format: AnimationFormat,
    device: &nbar_app::render::gpu::Gpu,
    renderer: &mut nbar_app::render::gpu::Renderer,
) -> anyhow::Result<Vec<u8>> {
    let mut interrupted = false;
    let result = nbar_app::render::animation::animate(m, film, format, (device, renderer), &mut || {
        interrupted = check_interrupt().is_err();
        !interrupted
    });
    check_interrupt()?;
    Ok(result?)
}
