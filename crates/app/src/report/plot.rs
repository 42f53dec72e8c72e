//! The report's plots: line charts drawn as SVG by `plotters` (its SVG backend, no fonts needed:
//! the text is left to the browser), one series or several against a shared x axis.

use plotters::prelude::*;

/// One line of a chart.
pub struct Series<'a> {
    /// Its name in the legend.
    pub name: &'a str,
    /// Its points (x, y), in order.
    pub points: Vec<(f64, f64)>,
}

/// A chart's words.
pub struct Axes<'a> {
    /// The caption.
    pub title: &'a str,
    /// The x axis' label.
    pub x: &'a str,
    /// The y axis' label.
    pub y: &'a str,
}

/// The colours of the lines, in turn.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// A line chart of `series`, `size` pixels, as an SVG document; `None` when no series has a finite
/// point (nothing to draw).
pub fn line_chart(axes: &Axes<'_>, series: &[Series<'_>], size: (u32, u32)) -> Option<String> {
    let finite = || {
        (series.iter())
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in finite() {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if !x0.is_finite() {
        return None;
    }
    // A flat line or a single x still gets a visible range.
    let pad = |a: f64, b: f64| {
        let d = (b - a)
            .abs()
            .max(1e-12 * a.abs().max(b.abs()))
            .max(f64::MIN_POSITIVE);
        if b > a {
            (a - 0.05 * d, b + 0.05 * d)
        } else {
            (a - d, a + d)
        }
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).ok()?;
        let mut chart = ChartBuilder::on(&root)
            .caption(axes.title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .ok()?;
        chart
            .configure_mesh()
            .x_desc(axes.x)
            .y_desc(axes.y)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .ok()?;
        for (k, s) in series.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            let mut labelled = false;
            // A non-finite value (a dead centre) breaks the line there.
            for piece in s.points.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
                if piece.is_empty() {
                    continue;
                }
                let line = chart
                    .draw_series(LineSeries::new(piece.iter().copied(), colour.stroke_width(2)))
                    .ok()?;
                if !labelled {
                    labelled = true;
                    line.label(s.name).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
                }
            }
        }
        if series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .ok()?;
        }
        root.present().ok()?;
    }
    Some(svg)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A chart is an SVG document with a line per series and the axes' words; an empty one is none.
    #[test]
    fn a_chart_draws_its_series_and_words() {
        let axes = Axes {
            title: "effort",
            x: "θ (°)",
            y: "T",
        };
        let sine: Vec<(f64, f64)> = (0..=36)
            .map(|k| (10.0 * k as f64, (k as f64 / 6.0).sin()))
            .collect();
        let svg = line_chart(
            &axes,
            &[
                Series {
                    name: "a",
                    points: sine.clone(),
                },
                Series {
                    name: "b",
                    points: sine.iter().map(|&(x, y)| (x, 2.0 * y)).collect(),
                },
            ],
            (480, 320),
        )
        .unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("effort") && svg.contains("θ (°)"));
        assert!(svg.matches("<polyline").count() >= 2, "{svg}");
        let none = line_chart(
            &axes,
            &[Series {
                name: "x",
                points: vec![(f64::NAN, 1.0)],
            }],
            (100, 100),
        );
        assert!(none.is_none());
    }
}
