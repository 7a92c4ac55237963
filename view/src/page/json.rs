//! The page's data as compact JSON text, streamed into the template: scene metadata as plain
//! JSON, each track's positions in the compact form of [`super::encode`].

use std::io::{self, Write};

use super::{encode, MotionEntry, PageEvent, PagePlot, Scene, Track};

const TEMPLATE: &str = include_str!("viewer.html");
const DATA_SLOT: &str = "/*MMM_VIEW_DATA*/null";
const TITLE_SLOT: &str = "<title>mmm view</title>";

/// Flushed to the writer whenever the buffer holds more than this.
const CHUNK: usize = 1 << 16;

impl Scene {
    /// The page in memory (tests; [`Scene::write_html`] streams it).
    #[cfg(test)]
    pub fn to_html(&self) -> String {
        let mut page = Vec::new();
        self.write_html(&mut page)
            .expect("writing to memory cannot fail");
        String::from_utf8(page).expect("the page is UTF-8")
    }

    /// Write the page to `w`: the template with the scene's JSON in place (`</` escaped in every
    /// string, so no name can end the script element), passed on in 64 KiB pieces.
    pub fn write_html(&self, w: &mut dyn Write) -> io::Result<()> {
        let (before, after) = TEMPLATE
            .split_once(DATA_SLOT)
            .expect("the template has a data slot");
        // The title slot is before the data (the data cannot contain `</title>`: `</` is escaped).
        w.write_all(
            before
                .replacen(TITLE_SLOT, &title_element(&self.title), 1)
                .as_bytes(),
        )?;
        let mut out = Vec::with_capacity(CHUNK * 2);
        out.extend_from_slice(b"{\"title\":");
        json_string(&mut out, &self.title);
        for (key, tracks) in [
            ("skeletons", &self.skeletons),
            ("markers", &self.markers),
            ("robots", &self.robots),
        ] {
            out.extend_from_slice(format!(",\"{key}\":[").as_bytes());
            for (k, track) in tracks.iter().enumerate() {
                if k > 0 {
                    out.push(b',');
                }
                track.write_json(&mut out, w)?;
            }
            out.push(b']');
        }
        out.extend_from_slice(b",\"motions\":");
        list(&mut out, &self.motions, motion_json);
        out.extend_from_slice(b",\"events\":");
        list(&mut out, &self.events, event_json);
        out.extend_from_slice(b",\"plots\":");
        list(&mut out, &self.plots, plot_json);
        out.push(b'}');
        w.write_all(&out)?;
        w.write_all(after.as_bytes())
    }
}

fn list<T>(out: &mut Vec<u8>, items: &[T], item: fn(&mut Vec<u8>, &T)) {
    out.push(b'[');
    for (k, x) in items.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        item(out, x);
    }
    out.push(b']');
}

fn motion_json(out: &mut Vec<u8>, m: &MotionEntry) {
    out.extend_from_slice(b"{\"name\":");
    json_string(out, &m.name);
    out.extend_from_slice(b",\"kind\":");
    json_string(out, &m.kind);
    out.push(b'}');
}

fn event_json(out: &mut Vec<u8>, e: &PageEvent) {
    out.extend_from_slice(b"{\"t\":");
    json_f64(out, round(e.time_s, 1e6));
    out.extend_from_slice(b",\"label\":");
    json_string(out, &e.label);
    out.extend_from_slice(b",\"context\":");
    json_string(out, &e.context);
    out.push(b'}');
}

fn plot_json(out: &mut Vec<u8>, p: &PagePlot) {
    let c = &p.chart;
    out.extend_from_slice(b"{\"title\":");
    json_string(out, &c.title);
    out.extend_from_slice(b",\"x_label\":");
    json_string(out, &c.x_label);
    out.extend_from_slice(b",\"y_label\":");
    json_string(out, &c.y_label);
    out.extend_from_slice(format!(",\"x_is_time\":{},\"series\":[", p.x_is_time).as_bytes());
    for (k, s) in c.series.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        out.extend_from_slice(b"{\"name\":");
        json_string(out, &s.name);
        out.extend_from_slice(b",\"x\":");
        numbers(out, &s.x, 1e6);
        out.extend_from_slice(b",\"y\":");
        numbers(out, &s.y, 1e3);
        out.push(b'}');
    }
    out.extend_from_slice(b"]}");
}

fn numbers(out: &mut Vec<u8>, values: &[f64], scale: f64) {
    out.push(b'[');
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        json_f64(out, round(*v, scale));
    }
    out.push(b']');
}

fn round(v: f64, scale: f64) -> f64 {
    (v * scale).round() / scale
}

/// `s` as a JSON string, `</` written `<\/` (only strings can hold a `<`).
fn json_string(out: &mut Vec<u8>, s: &str) {
    let start = out.len();
    serde_json::to_writer(&mut *out, s).expect("writing to memory cannot fail");
    if out[start..].windows(2).any(|p| p == b"</") {
        let escaped = String::from_utf8_lossy(&out[start..]).replace("</", "<\\/");
        out.truncate(start);
        out.extend_from_slice(escaped.as_bytes());
    }
}

/// A number as serde_json writes an `f64` (shortest round trip; `null` when not finite).
fn json_f64(out: &mut Vec<u8>, v: f64) {
    serde_json::to_writer(&mut *out, &v).expect("writing to memory cannot fail");
}

/// `(t0, dt)` when the times are `t0 + k·dt` within 1 µs (a page then holds two numbers, not
/// one per frame).
fn uniform(times_s: &[f64]) -> Option<(f64, f64)> {
    let (&t0, &last) = (times_s.first()?, times_s.last()?);
    let dt = if times_s.len() > 1 {
        (last - t0) / (times_s.len() - 1) as f64
    } else {
        0.0
    };
    let even = times_s
        .iter()
        .enumerate()
        .all(|(k, t)| (t - (t0 + k as f64 * dt)).abs() < 1e-6);
    (even && dt.is_finite() && t0.is_finite()).then_some((t0, dt))
}

impl Track {
    /// `{"name", "motion", "points", "parents", "outputs", "t0"+"dt"+"n" | "times", "data"}`
    /// into `out`, passed on to `w` every 64 KiB; `outputs` lists the indices of model outputs,
    /// `data` the positions ([`encode`]).
    fn write_json(&self, out: &mut Vec<u8>, w: &mut dyn Write) -> io::Result<()> {
        out.extend_from_slice(b"{\"name\":");
        json_string(out, &self.name);
        out.extend_from_slice(format!(",\"motion\":{},\"points\":[", self.motion).as_bytes());
        for (k, p) in self.points.iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            json_string(out, p);
        }
        let parents: Vec<String> = self
            .parents
            .iter()
            .map(|p| p.map_or("-1".to_string(), |p| p.to_string()))
            .collect();
        let outputs: Vec<String> = (0..self.outputs.len())
            .filter(|&k| self.outputs[k])
            .map(|k| k.to_string())
            .collect();
        out.extend_from_slice(
            format!(
                "],\"parents\":[{}],\"outputs\":[{}]",
                parents.join(","),
                outputs.join(",")
            )
            .as_bytes(),
        );
        match uniform(&self.times_s) {
            Some((t0, dt)) => {
                out.extend_from_slice(b",\"t0\":");
                json_f64(out, round(t0, 1e6));
                out.extend_from_slice(b",\"dt\":");
                json_f64(out, dt);
                out.extend_from_slice(format!(",\"n\":{}", self.times_s.len()).as_bytes());
            }
            None => {
                out.extend_from_slice(b",\"times\":");
                numbers(out, &self.times_s, 1e6);
            }
        }
        out.extend_from_slice(b",\"data\":\"");
        let bytes = encode::positions(&self.positions_mm, self.points.len());
        // Whole groups of 3 bytes per piece, so the pieces' base64 concatenates unpadded.
        for piece in bytes.chunks(3 * CHUNK) {
            out.extend_from_slice(&encode::base64(piece));
            if out.len() > CHUNK {
                w.write_all(out)?;
                out.clear();
            }
        }
        out.push(b'"');
        if !self.shapes.is_empty() {
            self.write_shapes(out, w)?;
        }
        out.push(b'}');
        Ok(())
    }

    /// `,"shapes": [{"point", "v": [x, y, z, …] (whole mm, point frame), "f": [a, b, c, …]}],
    /// "axes": "…"` ([`Track::axes_mm`], encoded like the positions).
    fn write_shapes(&self, out: &mut Vec<u8>, w: &mut dyn Write) -> io::Result<()> {
        out.extend_from_slice(b",\"shapes\":[");
        for (k, (point, mesh)) in self.shapes.iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            let v: Vec<String> = mesh
                .vertices_mm
                .iter()
                .flatten()
                .map(|v| {
                    if v.is_finite() {
                        format!("{}", v.round() as i64)
                    } else {
                        "0".into()
                    }
                })
                .collect();
            let f: Vec<String> = mesh
                .triangles
                .iter()
                .flatten()
                .map(u32::to_string)
                .collect();
            out.extend_from_slice(
                format!(
                    "{{\"point\":{point},\"v\":[{}],\"f\":[{}]}}",
                    v.join(","),
                    f.join(",")
                )
                .as_bytes(),
            );
            if out.len() > CHUNK {
                w.write_all(out)?;
                out.clear();
            }
        }
        out.extend_from_slice(b"],\"axes\":\"");
        let axes = 2 * self.shaped_points().len();
        out.extend_from_slice(&encode::base64(&encode::positions(&self.axes_mm, axes)));
        out.push(b'"');
        Ok(())
    }
}

fn title_element(title: &str) -> String {
    let escaped = title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    format!("<title>mmm view: {escaped}</title>")
}

/// The page's data read back (tests): the JSON after `const DATA = `.
#[cfg(test)]
pub fn data_of(html: &str) -> serde_json::Value {
    let at = html.find("const DATA = ").expect("the data") + "const DATA = ".len();
    let mut values = serde_json::Deserializer::from_str(&html[at..]).into_iter();
    values.next().expect("a value").expect("the page's JSON")
}

/// Standard base64 decoded (tests).
#[cfg(test)]
pub fn unbase64(text: &str) -> Vec<u8> {
    let value = |c: u8| {
        ALPHABET_FOR_TESTS
            .iter()
            .position(|&a| a == c)
            .expect("base64") as u32
    };
    let text: Vec<u8> = text.bytes().filter(|&c| c != b'=').collect();
    let mut out = Vec::new();
    for chunk in text.chunks(4) {
        let n = chunk
            .iter()
            .enumerate()
            .fold(0u32, |n, (k, &c)| n | value(c) << (18 - 6 * k));
        out.extend_from_slice(&n.to_be_bytes()[1..chunk.len()]);
    }
    out
}

#[cfg(test)]
const ALPHABET_FOR_TESTS: &[u8; 64] =
    b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
