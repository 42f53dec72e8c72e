//! The two themes of a picture: its background, ink, links, traces, driver marks and instant centres.

/// An sRGB colour with alpha, components in [0, 1].
pub type Rgba = [f32; 4];

/// Light or dark drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Theme {
    /// Dark lines on white.
    #[default]
    Light,
    /// Light lines on near-black.
    Dark,
}

impl Theme {
    /// Background.
    pub fn background(self) -> Rgba {
        match self {
            Theme::Light => [1.0, 1.0, 1.0, 1.0],
            Theme::Dark => [0.09, 0.10, 0.12, 1.0],
        }
    }
    /// Outlines, pins and text.
    pub fn ink(self) -> Rgba {
        match self {
            Theme::Light => [0.12, 0.13, 0.15, 1.0],
            Theme::Dark => [0.88, 0.89, 0.91, 1.0],
        }
    }
    /// Links without contour colouring.
    pub fn link(self) -> Rgba {
        match self {
            Theme::Light => [0.55, 0.68, 0.86, 1.0],
            Theme::Dark => [0.33, 0.47, 0.68, 1.0],
        }
    }
    /// Traces.
    pub fn trace(self) -> Rgba {
        match self {
            Theme::Light => [0.80, 0.25, 0.45, 1.0],
            Theme::Dark => [0.95, 0.45, 0.65, 1.0],
        }
    }
    /// A tolerance band around a trace: the trace's colour faded into the background, opaque (the
    /// band's capsules overlap without darkening).
    pub fn band(self) -> Rgba {
        let (t, b) = (self.trace(), self.background());
        let mix = |k: usize| 0.22 * t[k] + 0.78 * b[k];
        [mix(0), mix(1), mix(2), 1.0]
    }
    /// The driver's arc and arrowhead (a colour of its own, not a trace's or an arrow's).
    pub fn driver(self) -> Rgba {
        match self {
            Theme::Light => [0.0, 0.42, 0.55, 1.0],
            Theme::Dark => [0.30, 0.78, 0.88, 1.0],
        }
    }
    /// Instant centres and their centrodes.
    pub fn centre(self) -> Rgba {
        match self {
            Theme::Light => [0.42, 0.22, 0.68, 1.0],
            Theme::Dark => [0.74, 0.60, 0.98, 1.0],
        }
    }
    /// The workspace of an open chain's end: the construction colour halfway to the background
    /// (opaque, so that its segments do not bead where they meet).
    pub fn faint_construction(self) -> Rgba {
        let (c, bg) = (self.construction(), self.background());
        std::array::from_fn(|i| if i == 3 { 1.0 } else { 0.5 * (c[i] + bg[i]) })
    }
    /// Construction lines: the virtual vectors that close open chains.
    pub fn construction(self) -> Rgba {
        match self {
            Theme::Light => [0.35, 0.45, 0.55, 1.0],
            Theme::Dark => [0.62, 0.70, 0.80, 1.0],
        }
    }
}
