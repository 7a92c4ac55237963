//! Line charts (`mmm plot`): a [`Chart`] of named series drawn once as a list of primitives
//! (lines, polylines, text), which one writer turns into SVG ([`Chart::write_svg`]) and another
//! rasterises into PNG ([`Chart::write_png`]: own line drawing, the `font8x8` bitmap font for
//! labels, the `png` crate for encoding). [`joint_angles`] and [`per_frame_report`] make the
//! charts of a motion and of a fitting or retargeting report.

mod of;
mod raster;

use std::fmt::Write as _;
use std::io;

pub use of::{joint_angles, per_frame_report, ChartError, DEFAULT_JOINTS};

/// One curve: `y` over `x`; NaN values break the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend's name of the curve.
    pub name: String,
    /// Abscissae, in the x axis's unit.
    pub x: Vec<f64>,
    /// Ordinates, one per abscissa, in the y axis's unit.
    pub y: Vec<f64>,
}

/// A line chart: curves over a shared pair of axes, ranges widened to round ticks.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Drawn centred above the plot.
    pub title: String,
    /// Below the x axis, e.g. `time (s)`.
    pub x_label: String,
    /// Above the y axis, e.g. `angle (deg)`.
    pub y_label: String,
    /// The curves, coloured in turn from a colour-blind-safe palette and named in the legend.
    pub series: Vec<Series>,
}

/// The image's width in pixels (SVG and PNG).
pub const WIDTH: u32 = 960;
/// The image's height in pixels (SVG and PNG).
pub const HEIGHT: u32 = 540;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 190.0; // room for the legend
const TOP: f64 = 40.0;
const BOTTOM: f64 = 50.0;

/// Colour-blind-safe palette (Okabe–Ito), cycled.
const COLOURS: [[u8; 3]; 8] = [
    [0, 114, 178],
    [230, 159, 0],
    [0, 158, 115],
    [204, 121, 167],
    [86, 180, 233],
    [213, 94, 0],
    [240, 228, 66],
    [0, 0, 0],
];
const GREY: [u8; 3] = [200, 200, 200];
const INK: [u8; 3] = [40, 40, 40];

/// What both writers draw, in pixels (y down).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A straight line: grid, frame, legend swatch.
    Line {
        /// One end, px.
        from: (f64, f64),
        /// The other end, px.
        to: (f64, f64),
        /// RGB.
        colour: [u8; 3],
    },
    /// Connected points; a `None` breaks the line.
    Polyline {
        /// The points, px; `None` where the data is not finite.
        points: Vec<Option<(f64, f64)>>,
        /// RGB.
        colour: [u8; 3],
    },
    /// A label.
    Text {
        /// The baseline's anchor point, px.
        at: (f64, f64),
        /// The label.
        text: String,
        /// Which part of the text is at `at`.
        anchor: Anchor,
    },
}

/// Where a text stands relative to its anchor point, horizontally.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts at the point.
    Start,
    /// The text is centred on the point.
    Middle,
    /// The text ends at the point.
    End,
}

impl Chart {
    /// The chart as shapes: frame, grid and tick labels, curves, legend, title and axis labels.
    pub fn shapes(&self) -> Vec<Shape> {
        let finite = |v: &&f64| v.is_finite();
        let xs = self.series.iter().flat_map(|s| s.x.iter()).filter(finite);
        let ys = self.series.iter().flat_map(|s| s.y.iter()).filter(finite);
        let (x0, x1) = ticks_range(xs.copied());
        let (y0, y1) = ticks_range(ys.copied());
        let (w, h) = (f64::from(WIDTH), f64::from(HEIGHT));
        let plot = (LEFT, TOP, w - RIGHT, h - BOTTOM);
        let px = |x: f64| plot.0 + (x - x0) / (x1 - x0) * (plot.2 - plot.0);
        let py = |y: f64| plot.3 - (y - y0) / (y1 - y0) * (plot.3 - plot.1);
        let mut shapes = Vec::new();
        for x in ticks(x0, x1) {
            shapes.push(line((px(x), plot.1), (px(x), plot.3), GREY));
            shapes.push(text((px(x), plot.3 + 16.0), label(x), Anchor::Middle));
        }
        for y in ticks(y0, y1) {
            shapes.push(line((plot.0, py(y)), (plot.2, py(y)), GREY));
            shapes.push(text((plot.0 - 6.0, py(y) + 4.0), label(y), Anchor::End));
        }
        let corners = [
            (plot.0, plot.1),
            (plot.2, plot.1),
            (plot.2, plot.3),
            (plot.0, plot.3),
        ];
        for i in 0..4 {
            shapes.push(line(corners[i], corners[(i + 1) % 4], INK));
        }
        for (i, s) in self.series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let points =
                s.x.iter()
                    .zip(&s.y)
                    .map(|(&x, &y)| (x.is_finite() && y.is_finite()).then(|| (px(x), py(y))))
                    .collect();
            shapes.push(Shape::Polyline { points, colour });
            let ly = plot.1 + 8.0 + 18.0 * i as f64;
            shapes.push(line((plot.2 + 12.0, ly), (plot.2 + 32.0, ly), colour));
            shapes.push(text(
                (plot.2 + 38.0, ly + 4.0),
                s.name.clone(),
                Anchor::Start,
            ));
        }
        shapes.push(text((w / 2.0, 24.0), self.title.clone(), Anchor::Middle));
        shapes.push(text(
            ((plot.0 + plot.2) / 2.0, h - 12.0),
            self.x_label.clone(),
            Anchor::Middle,
        ));
        shapes.push(text((8.0, TOP - 12.0), self.y_label.clone(), Anchor::Start));
        shapes
    }

    /// The chart as an SVG document, written to `w`.
    pub fn write_svg(&self, w: &mut dyn io::Write) -> io::Result<()> {
        w.write_all(self.to_svg().as_bytes())
    }

    /// The chart as an SVG document.
    pub fn to_svg(&self) -> String {
        let mut svg = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" \
             viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"sans-serif\" font-size=\"12\">\n\
             <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        );
        for shape in self.shapes() {
            // Writing to a String cannot fail.
            let _ = match shape {
                Shape::Line { from, to, colour } => writeln!(
                    svg,
                    "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\"/>",
                    from.0,
                    from.1,
                    to.0,
                    to.1,
                    hex(colour)
                ),
                Shape::Polyline { points, colour } => {
                    for run in points.split(Option::is_none) {
                        let coords: Vec<String> = run
                            .iter()
                            .flatten()
                            .map(|(x, y)| format!("{x:.1},{y:.1}"))
                            .collect();
                        if coords.len() > 1 {
                            let _ = writeln!(
                                svg,
                                "<polyline fill=\"none\" stroke-width=\"1.5\" stroke=\"{}\" points=\"{}\"/>",
                                hex(colour),
                                coords.join(" ")
                            );
                        }
                    }
                    Ok(())
                }
                Shape::Text { at, text, anchor } => writeln!(
                    svg,
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"{}\">{}</text>",
                    at.0,
                    at.1,
                    match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    },
                    escape(&text)
                ),
            };
        }
        svg.push_str("</svg>\n");
        svg
    }
}

fn line(from: (f64, f64), to: (f64, f64), colour: [u8; 3]) -> Shape {
    Shape::Line { from, to, colour }
}

fn text(at: (f64, f64), text: String, anchor: Anchor) -> Shape {
    Shape::Text { at, text, anchor }
}

fn hex([r, g, b]: [u8; 3]) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A tick spacing of 1, 2 or 5 × 10^k giving about 6 ticks over `span`.
fn tick_step(span: f64) -> f64 {
    let raw = span / 6.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .find(|m| m * magnitude >= raw)
        .unwrap_or(10.0);
    step * magnitude
}

/// The data range widened to whole ticks (a flat or empty range gets a unit span).
fn ticks_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let (lo, hi) = match (lo.is_finite(), hi > lo) {
        (false, _) => (0.0, 1.0),
        (true, false) => (lo - 0.5, lo + 0.5),
        (true, true) => (lo, hi),
    };
    let step = tick_step(hi - lo);
    ((lo / step).floor() * step, (hi / step).ceil() * step)
}

fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let step = tick_step(hi - lo);
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(|i| lo + i as f64 * step).collect()
}

/// A tick value without float noise (`0.30000000000000004` → `0.3`).
fn label(v: f64) -> String {
    let rounded = (v * 1e6).round() / 1e6;
    if rounded == 0.0 {
        "0".into()
    } else {
        format!("{rounded}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart() -> Chart {
        Chart {
            title: "a & b".into(),
            x_label: "time (s)".into(),
            y_label: "angle (deg)".into(),
            series: vec![Series {
                name: "BPx_joint".into(),
                x: vec![0.0, 0.5, 1.0, 1.5],
                y: vec![0.0, 10.0, f64::NAN, 5.0],
            }],
        }
    }

    #[test]
    fn ticks_are_round_numbers_covering_the_data() {
        assert_eq!(ticks_range([0.13, 9.7].into_iter()), (0.0, 10.0));
        assert_eq!(ticks(0.0, 10.0), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let (lo, hi) = ticks_range([3.0].into_iter());
        assert!(lo <= 2.5 && hi >= 3.5, "{lo}..{hi}");
        assert_eq!(label(0.1 + 0.2), "0.3");
    }

    #[test]
    fn svg_has_one_polyline_per_unbroken_run_and_escapes_text() {
        let svg = chart().to_svg();
        assert_eq!(svg.matches("<polyline").count(), 1, "{svg}");
        assert!(svg.contains("a &amp; b") && svg.contains("BPx_joint"));
    }
}
