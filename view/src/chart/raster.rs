//! PNG output of a chart: its shapes drawn into an RGB buffer (anti-aliased lines by sampling
//! along each segment, 8×8 bitmap text) and encoded with the `png` crate.

use std::io;

use super::{Anchor, Chart, Shape, HEIGHT, WIDTH};

struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn new(width: u32, height: u32) -> Self {
        let (width, height) = (width as usize, height as usize);
        Canvas {
            width,
            height,
            rgb: vec![255; width * height * 3],
        }
    }

    /// Blend `colour` into pixel (x, y) with coverage `alpha` in 0..=1.
    fn blend(&mut self, x: i64, y: i64, colour: [u8; 3], alpha: f64) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let i = (y as usize * self.width + x as usize) * 3;
        for (c, &target) in colour.iter().enumerate() {
            let old = f64::from(self.rgb[i + c]);
            self.rgb[i + c] =
                (old + (f64::from(target) - old) * alpha.clamp(0.0, 1.0)).round() as u8;
        }
    }

    /// A segment about `width` pixels wide: discs stamped every half pixel, with soft edges.
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), colour: [u8; 3], width: f64) {
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let steps = (length * 2.0).ceil().max(1.0) as usize;
        let r = width / 2.0;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (cx, cy) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            let (x0, x1) = ((cx - r - 1.0).floor() as i64, (cx + r + 1.0).ceil() as i64);
            let (y0, y1) = ((cy - r - 1.0).floor() as i64, (cy + r + 1.0).ceil() as i64);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let d = (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy);
                    let coverage = (r + 0.5 - d).clamp(0.0, 1.0);
                    if coverage > 0.0 {
                        self.max_blend(x, y, colour, coverage);
                    }
                }
            }
        }
    }

    /// Like `blend`, but a pixel already closer to `colour` is left alone, so that the stamped
    /// discs of one segment do not darken each other.
    fn max_blend(&mut self, x: i64, y: i64, colour: [u8; 3], alpha: f64) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let i = (y as usize * self.width + x as usize) * 3;
        let distance = |px: &[u8]| -> f64 {
            px.iter()
                .zip(colour)
                .map(|(&p, c)| (f64::from(p) - f64::from(c)).abs())
                .sum()
        };
        let current = distance(&self.rgb[i..i + 3]);
        let mut blended = [0u8; 3];
        for c in 0..3 {
            let old = f64::from(self.rgb[i + c]);
            blended[c] = (old + (f64::from(colour[c]) - old) * alpha).round() as u8;
        }
        if distance(&blended) < current {
            self.rgb[i..i + 3].copy_from_slice(&blended);
        }
    }

    /// Text in the 8×8 font, baseline at `at.1`; characters outside ASCII as `?`.
    fn text(&mut self, at: (f64, f64), text: &str, anchor: Anchor) {
        let glyphs: Vec<usize> = text
            .chars()
            .map(|c| {
                if c.is_ascii() {
                    c as usize
                } else {
                    '?' as usize
                }
            })
            .collect();
        let width = 8.0 * glyphs.len() as f64;
        let left = match anchor {
            Anchor::Start => at.0,
            Anchor::Middle => at.0 - width / 2.0,
            Anchor::End => at.0 - width,
        };
        let (left, top) = (left.round() as i64, at.1.round() as i64 - 8);
        for (k, &g) in glyphs.iter().enumerate() {
            let rows = font8x8::legacy::BASIC_LEGACY[g];
            for (dy, row) in rows.iter().enumerate() {
                for dx in 0..8 {
                    if row & (1 << dx) != 0 {
                        let x = left + 8 * k as i64 + dx;
                        self.blend(x, top + dy as i64, super::INK, 1.0);
                    }
                }
            }
        }
    }
}

impl Chart {
    /// The chart as an 8-bit RGB PNG image, written to `w`.
    pub fn write_png(&self, w: &mut dyn io::Write) -> io::Result<()> {
        encode(&self.rasterise(), w).map_err(|e| match e {
            png::EncodingError::IoError(e) => e,
            other => io::Error::other(other),
        })
    }

    /// The chart's shapes drawn on a white canvas.
    fn rasterise(&self) -> Canvas {
        let mut canvas = Canvas::new(WIDTH, HEIGHT);
        for shape in self.shapes() {
            canvas.draw(shape);
        }
        canvas
    }
}

impl Canvas {
    fn draw(&mut self, shape: Shape) {
        match shape {
            Shape::Line { from, to, colour } => self.segment(from, to, colour, 1.0),
            Shape::Polyline { points, colour } => {
                for pair in points.windows(2) {
                    if let [Some(a), Some(b)] = pair {
                        self.segment(*a, *b, colour, 1.8);
                    }
                }
            }
            Shape::Text { at, text, anchor } => self.text(at, &text, anchor),
        }
    }
}

fn encode(canvas: &Canvas, w: &mut dyn io::Write) -> Result<(), png::EncodingError> {
    let (width, height) = (canvas.width as u32, canvas.height as u32);
    let mut encoder = png::Encoder::new(w, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(&canvas.rgb)?;
    writer.finish()
}
