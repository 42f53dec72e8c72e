//! The commands' arguments as clap parses them, and the parsers of the values that are more than a
//! number (`--size WxH`, `--sweep FROM:TO`, `--times`, `--ghosts N|all`).

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::ValueEnum;

#[derive(Clone, Copy, ValueEnum)]
pub(super) enum ContourChoice {
    /// Angular velocity.
    Omega,
    /// Angular acceleration.
    Alpha,
    /// Speed |v|.
    V,
    /// Acceleration magnitude |a|.
    A,
    /// The largest pin force on each link (kinetostatics from the file's `dynamics`).
    Force,
}

#[derive(Clone, Copy, ValueEnum)]
pub(super) enum MapChoice {
    /// The paper's scale: blue (low), green, orange, red (high).
    Paper,
    /// Turbo, a perceptual rainbow.
    Turbo,
}

#[derive(Clone, Copy, ValueEnum)]
pub(super) enum EncodingChoice {
    /// Binary protobuf: Foxglove's own `foxglove.SceneUpdate` and nbar's `nbar.State`.
    Protobuf,
    /// JSON text, with JSON Schemas.
    Json,
}

#[derive(Clone, Copy, ValueEnum)]
pub(super) enum ThemeChoice {
    /// Dark on white.
    Light,
    /// Light on near-black.
    Dark,
}

#[derive(clap::Args)]
pub(super) struct RenderArgs {
    /// The mechanism file.
    pub(super) file: PathBuf,
    /// Write the drawing here as SVG (no GPU needed; `-`: standard output).
    #[arg(long, value_name = "OUT", required_unless_present_any = ["png", "gif", "apng", "dxf"])]
    pub(super) svg: Option<PathBuf>,
    /// Write the drawing here as PNG, rendered off-screen on the GPU (or Mesa's lavapipe).
    #[arg(long, value_name = "OUT")]
    pub(super) png: Option<PathBuf>,
    /// Write the drawing here as DXF for fabrication (R12: link outlines, pin holes, ground, rails,
    /// traces and labels on layers of their own, in the file's units; no GPU needed).
    #[arg(long, value_name = "OUT")]
    pub(super) dxf: Option<PathBuf>,
    /// Write an animation of the run here as an animated GIF, looping forever (every drawing flag
    /// applies; the colour range and the view are the whole run's).
    #[arg(long, value_name = "OUT")]
    pub(super) gif: Option<PathBuf>,
    /// Write the same animation here as an animated PNG (lossless).
    #[arg(long, value_name = "OUT")]
    pub(super) apng: Option<PathBuf>,
    /// Frames a second of the run's time, for --gif and --apng.
    #[arg(long, default_value_t = 30.0, value_name = "N")]
    pub(super) fps: f64,
    /// Turns of the first driver an animation shows (the last frame is one step before the first
    /// comes round again, so a crank's animation loops seamlessly).
    #[arg(long, default_value_t = 1.0, value_name = "N")]
    pub(super) turns: f64,
    /// Image size in pixels, WxH.
    #[arg(long, default_value = "800x600", value_name = "WxH")]
    pub(super) size: String,
    /// Draw step K of a turn of the first driver in 360 steps (0 is the initial state).
    #[arg(long, value_name = "K", conflicts_with = "angle")]
    pub(super) step: Option<usize>,
    /// Draw the mechanism with its first driver at this angle (degrees).
    #[arg(long, value_name = "DEG")]
    pub(super) angle: Option<f64>,
    /// Colour the links by a quantity.
    #[arg(long, value_enum)]
    pub(super) contour: Option<ContourChoice>,
    /// One colour per link (the default with --contour).
    #[arg(long, conflicts_with = "gradient")]
    pub(super) per_link: bool,
    /// A gradient along each link from its joints' values (|v| and |a|).
    #[arg(long)]
    pub(super) gradient: bool,
    /// The colour map.
    #[arg(long, value_enum, default_value = "paper")]
    pub(super) map: MapChoice,
    /// Draw the other configurations at the same input as faint ghosts: the nearest two (see
    /// --ghosts).
    #[arg(long)]
    pub(super) all_configurations: bool,
    /// How many ghosts --all-configurations draws, the nearest first: a number, or `all`
    /// (implies --all-configurations).
    #[arg(long, value_name = "N|all", value_parser = parse_ghosts)]
    pub(super) ghosts: Option<usize>,
    /// Leave the joints' names off.
    #[arg(long)]
    pub(super) no_joint_labels: bool,
    /// Name the links.
    #[arg(long)]
    pub(super) link_labels: bool,
    /// Write each binary link's length beside it, like a drawing's dimensions.
    #[arg(long)]
    pub(super) dimensions: bool,
    /// A scale bar of a round length (in the file's units) at the foot of the picture.
    #[arg(long)]
    pub(super) scale_bar: bool,
    /// Draw with this link as the ground (kinematic inversion).
    #[arg(long, value_name = "LINK")]
    pub(super) ground: Option<String>,
    /// Trace these joints over the turn.
    #[arg(long, value_name = "JOINT", num_args = 1..)]
    pub(super) trace: Vec<String>,
    /// Velocity arrows at the joints (green), the fastest a quarter of the mechanism's size.
    #[arg(long)]
    pub(super) arrows: bool,
    /// Acceleration arrows at the joints (orange), scaled the same way.
    #[arg(long)]
    pub(super) acceleration_arrows: bool,
    /// Light or dark.
    #[arg(long, value_enum, default_value = "light")]
    pub(super) theme: ThemeChoice,
    /// Mark the instant centres of these pairs of bodies (`1:3,2:4`, by number — the ground is 1, as
    /// `nbar check` lists them — or name; `all`), labelled I₁₃…; without a value, every pair that is not
    /// a pin or a slide. Centres at infinity or beyond four sizes of the mechanism are not drawn.
    #[arg(long, value_name = "PAIRS", num_args = 0..=1, default_missing_value = "secondary")]
    pub(super) centres: Option<String>,
    /// Draw the fixed and moving centrodes of those pairs over the turn (the fixed one solid, the
    /// moving one, carried by the second body, lighter).
    #[arg(long)]
    pub(super) centrodes: bool,
    /// Draw each pin's force (kinetostatics from the file's `dynamics`) as a red arrow: the bearing
    /// load at a ground pivot, the force on the first body at a moving pin; the largest a quarter
    /// of the mechanism's size.
    #[arg(long)]
    pub(super) forces: bool,
    /// Draw each traced joint's tolerance band around its path: the worst case, to first order,
    /// with every hole within ±T and every link length within ±T (--length-tolerance apart); without
    /// T, the file's own `tolerances`. Needs --trace.
    #[arg(long, value_name = "T", num_args = 0..=1, requires = "trace")]
    pub(super) tolerance: Option<Option<f64>>,
    /// The link lengths' tolerance of the bands, when it is not --tolerance's (0: holes only).
    #[arg(long, value_name = "T", requires = "tolerance")]
    pub(super) length_tolerance: Option<f64>,
}

#[derive(Clone, Copy, ValueEnum)]
pub(super) enum Form {
    /// Joints, links, sliders, drivers.
    Sketch,
    /// Vectors and loops.
    Loop,
}

#[derive(Clone, Copy, ValueEnum)]
pub(super) enum LimitChoice {
    /// End the run at the limit with a message (exit status 2).
    Stop,
    /// Rock the driver back.
    Reverse,
}

#[derive(Clone, Copy, ValueEnum)]
pub(super) enum ChangePointChoice {
    /// Follow the branch on which the velocities are continuous (a parallelogram stays one).
    Continue,
    /// Take the other branch (a parallelogram turns into an anti-parallelogram).
    Switch,
}

#[derive(clap::Args)]
pub(super) struct SimulateArgs {
    /// The mechanism file (sketch or loop form).
    pub(super) file: PathBuf,
    /// Steps after the initial state (default 360).
    #[arg(long)]
    pub(super) steps: Option<usize>,
    /// Time step in seconds (default: 1/360 of a turn of the first driver, or 0.01 s).
    #[arg(long, conflicts_with = "sweep")]
    pub(super) dt: Option<f64>,
    /// Sweep the first driver from FROM to TO (degrees, or length for a length driver) in the steps.
    #[arg(long, value_name = "FROM:TO", allow_hyphen_values = true)]
    pub(super) sweep: Option<String>,
    /// Start in the K-th configuration listed by `nbar check` (0-based).
    #[arg(long, value_name = "K")]
    pub(super) configuration: Option<usize>,
    /// Report the motion with this link as the ground (kinematic inversion).
    #[arg(long, value_name = "LINK")]
    pub(super) ground: Option<String>,
    /// Solve at these times only (seconds, comma-separated, increasing): step k is at the k-th. The
    /// run starts from the sketch at t = 0 and follows the branch to the first time.
    #[arg(long, value_name = "T1,T2,…", conflicts_with_all = ["dt", "sweep", "steps", "times_file"])]
    pub(super) times: Option<String>,
    /// As --times, the times read from a file (separated by commas, spaces or new lines; `#` starts a
    /// comment that runs to the end of its line).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["dt", "sweep", "steps"])]
    pub(super) times_file: Option<PathBuf>,
    /// What to do when the driver reaches a limit (toggle) position.
    #[arg(long, value_enum, default_value = "stop")]
    pub(super) on_limit: LimitChoice,
    /// Which branch to take where two branches meet (a change point: a parallelogram or kite with
    /// all its links in line).
    #[arg(long, value_enum, default_value = "continue")]
    pub(super) at_change_point: ChangePointChoice,
    /// Write CSV here (`-`: standard output): one header row, one row per step (RFC 4180).
    #[arg(long, value_name = "OUT")]
    pub(super) csv: Option<PathBuf>,
    /// Start the CSV with `#` comment lines naming the mechanism, each vector (its joints, body,
    /// slider and kind), each centre pair and the forces' columns; readers must skip them (pandas:
    /// `comment="#"`). The JSON and MCAP outputs carry the same always.
    #[arg(long, requires = "csv")]
    pub(super) csv_metadata: bool,
    /// Write JSON here (`-`: standard output).
    #[arg(long, value_name = "OUT")]
    pub(super) json: Option<PathBuf>,
    /// Write an MCAP recording here (`-`: standard output); its chunks compressed with zstd.
    #[arg(long, value_name = "OUT")]
    pub(super) mcap: Option<PathBuf>,
    /// Leave the MCAP recording's chunks uncompressed (larger, for readers without zstd).
    #[arg(long, requires = "mcap")]
    pub(super) mcap_uncompressed: bool,
    /// How the MCAP recording's messages are encoded: `protobuf` (Foxglove's own
    /// `foxglove.SceneUpdate` and nbar's `nbar.State`, their schemas in the file) or `json` (JSON
    /// text with JSON Schemas, for readers that want text).
    #[arg(
        long,
        value_enum,
        value_name = "ENCODING",
        requires = "mcap",
        default_value = "protobuf"
    )]
    pub(super) mcap_encoding: EncodingChoice,
    /// Add the instant centres of these pairs of bodies to every output: `1:3,2:4` (bodies by number,
    /// the ground 1, as `nbar check` lists them) or by name (`ground:coupler`); every pair when given
    /// without a value.
    #[arg(long, value_name = "PAIRS", num_args = 0..=1, default_missing_value = "all")]
    pub(super) centres: Option<String>,
    /// Add the forces to the CSV, JSON and MCAP outputs: each driver's effort, every pin's force on every
    /// body at it, slider normal forces and moments, spring tensions, damper forces, the mechanical
    /// advantage, the drivers' power and the kinetic energy (kinetostatics, from the file's
    /// `dynamics`); each step's power balance checked. MCAP's scene draws the pins' forces as arrows.
    #[arg(long)]
    pub(super) forces: bool,
    /// With `--forces`: statics (the inertia terms off).
    #[arg(long, requires = "forces")]
    pub(super) statics: bool,
    /// Serve the run live over the Foxglove WebSocket protocol at HOST:PORT (default
    /// 127.0.0.1:8765; a port alone is on 127.0.0.1): the state (without centres or forces) and
    /// scene messages of an MCAP recording, as the run computes them. The run waits for a client to subscribe, then goes at
    /// its own pace (a second of t a second); open it in Foxglove with Open connection → Foxglove
    /// WebSocket → ws://127.0.0.1:8765.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    pub(super) live: Option<String>,
    /// With `--live`: serve on an address that is not this machine's loopback (the live view has no
    /// authentication: whoever reaches the port can watch the run).
    #[arg(long, requires = "live")]
    pub(super) live_any: bool,
    /// With `--live`: as fast as the run goes instead of a second of t a second (a client that
    /// reads slower drops messages, and is told; the run never waits for it).
    #[arg(long, requires = "live")]
    pub(super) live_fast: bool,
    /// After the run, print the interference over it to standard error: the least clearance of
    /// every pair of links on one layer and of every pin against the links it passes, the first
    /// contact, and layers that would remove contacts (the file's `shapes`, or as drawn). Keeps
    /// every state until the run ends: at most 100 000 steps.
    #[arg(long)]
    pub(super) interference: bool,
}

/// `--live`'s address: `HOST:PORT` with an IP or `localhost`, or a port alone (on 127.0.0.1);
/// anything but a loopback address refused unless `any`.
pub(super) fn parse_live(text: &str, any: bool) -> anyhow::Result<std::net::SocketAddr> {
    use std::net::{IpAddr, Ipv4Addr, SocketAddr};
    let addr = if let Ok(port) = text.parse::<u16>() {
        SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port)
    } else if let Some(port) = text.strip_prefix("localhost:") {
        let port = port
            .parse::<u16>()
            .with_context(|| format!("--live {text}: the port"))?;
        SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port)
    } else {
        text.parse::<SocketAddr>().with_context(|| {
            format!("--live {text}: expected HOST:PORT (an IP address or localhost) or a port")
        })?
    };
    if !addr.ip().is_loopback() && !any {
        bail!(
            "--live {text}: {} is not a loopback address; the live view has no authentication (whoever reaches the port can watch the run): add --live-any to serve it there anyway",
            addr.ip()
        );
    }
    Ok(addr)
}

/// `--ghosts`: a count, or `all`.
pub(super) fn parse_ghosts(s: &str) -> Result<usize, String> {
    match s {
        "all" => Ok(usize::MAX),
        n => n
            .parse()
            .map_err(|_| format!("`{n}` is not a number of ghosts or `all`")),
    }
}

pub(super) fn parse_size(s: &str) -> anyhow::Result<[u32; 2]> {
    let Some((w, h)) = s.split_once(['x', 'X']) else {
        bail!("--size wants WxH, got `{s}`");
    };
    let parse = |x: &str| -> anyhow::Result<u32> {
        let v: u32 = x
            .trim()
            .parse()
            .with_context(|| format!("--size: `{x}` is not a whole number"))?;
        if !(16..=16384).contains(&v) {
            bail!("--size: {v} is outside 16 to 16384 pixels");
        }
        Ok(v)
    };
    Ok([parse(w)?, parse(h)?])
}

/// Parses `FROM:TO`.
pub(super) fn parse_sweep(s: &str) -> anyhow::Result<(f64, f64)> {
    let Some((a, b)) = s.split_once(':') else {
        bail!("--sweep wants FROM:TO, got `{s}`");
    };
    let parse = |x: &str| -> anyhow::Result<f64> {
        let v: f64 = x
            .trim()
            .parse()
            .with_context(|| format!("--sweep: `{x}` is not a number"))?;
        if !v.is_finite() {
            bail!("--sweep: `{x}` is not finite");
        }
        Ok(v)
    };
    Ok((parse(a)?, parse(b)?))
}

/// The times of `--times` or `--times-file`: numbers separated by commas, spaces or new lines, `#`
/// to the end of a line a comment; they must increase (see [`nbar_solver::simulate::check_times`]).
pub(super) fn parse_times(text: &str) -> anyhow::Result<Vec<f64>> {
    let mut times = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        for word in line.split(|c: char| c == ',' || c.is_whitespace()) {
            if word.is_empty() {
                continue;
            }
            let t: f64 = word
                .parse()
                .map_err(|_| anyhow::anyhow!("line {}: `{word}` is not a number of seconds", n + 1))?;
            times.push(t);
        }
    }
    nbar_solver::simulate::check_times(&times).map_err(anyhow::Error::msg)?;
    Ok(times)
}
