//! Writer for MMM motion XML (2.0 and legacy) with shortest round-trip number formatting.
//!
//! Numbers are written with the fewest digits that read back to the same `f64` (`0.1` stays `0.1`,
//! `1142.97` stays `1142.97`), so reading and writing a file keeps every value bit-exact.

use std::io::{self, Write};

use crate::element::{XmlElement, XmlNode};
use crate::motion::*;

/// Appends the shortest decimal text that parses back to exactly `x` (`1.0` → `1`, NaN → `NaN`).
pub fn format_f64(out: &mut Vec<u8>, x: f64) {
    if x.is_nan() {
        out.extend_from_slice(b"NaN");
        return;
    }
    if x.is_infinite() {
        out.extend_from_slice(if x > 0.0 { b"inf" } else { b"-inf" });
        return;
    }
    let mut buf = ryu::Buffer::new();
    let s = buf.format_finite(x);
    let s = s.strip_suffix(".0").unwrap_or(s);
    out.extend_from_slice(s.as_bytes());
}

/// Output buffer with indentation and escaping; flushed to the sink in large chunks.
struct Out<W: Write> {
    sink: W,
    buf: Vec<u8>,
    /// Where in `buf` the attribute keys of the tag being written are: a key given twice (a
    /// `version` kept among a file's attributes, say) is written once, or the output would not be
    /// well-formed XML.
    tag_keys: Vec<(usize, usize)>,
}

const FLUSH_AT: usize = 1 << 16;

impl<W: Write> Out<W> {
    fn new(sink: W) -> Self {
        Out {
            sink,
            buf: Vec::with_capacity(FLUSH_AT * 2),
            tag_keys: Vec::new(),
        }
    }

    fn maybe_flush(&mut self) -> io::Result<()> {
        if self.buf.len() >= FLUSH_AT {
            self.sink.write_all(&self.buf)?;
            self.buf.clear();
            self.tag_keys.clear();
        }
        Ok(())
    }

    fn finish(mut self) -> io::Result<()> {
        self.sink.write_all(&self.buf)?;
        self.sink.flush()
    }

    fn indent(&mut self, depth: usize) {
        self.buf.extend(std::iter::repeat_n(b'\t', depth));
    }

    fn raw(&mut self, s: &str) {
        self.buf.extend_from_slice(s.as_bytes());
    }

    /// `<name a="v" …` (not closed).
    fn open_tag(&mut self, depth: usize, name: &str, attrs: &[(&str, &str)]) {
        self.indent(depth);
        self.buf.push(b'<');
        self.raw(name);
        self.tag_keys.clear();
        for (k, v) in attrs {
            self.attr(k, v);
        }
    }

    /// ` key="value"`, unless the open tag already has `key` (the first one given wins).
    fn attr(&mut self, key: &str, value: &str) {
        let key = key.as_bytes();
        if self
            .tag_keys
            .iter()
            .any(|&(a, b)| self.buf.get(a..b) == Some(key))
        {
            return;
        }
        self.buf.push(b' ');
        let start = self.buf.len();
        self.buf.extend_from_slice(key);
        self.tag_keys.push((start, self.buf.len()));
        self.raw("=\"");
        escape(&mut self.buf, value, true);
        self.buf.push(b'"');
    }

    fn attrs(&mut self, attrs: &[(String, String)]) {
        for (k, v) in attrs {
            self.attr(k, v);
        }
    }

    fn close_line(&mut self, s: &str) {
        self.raw(s);
        self.buf.push(b'\n');
    }

    fn end(&mut self, depth: usize, name: &str) {
        self.indent(depth);
        self.raw("</");
        self.raw(name);
        self.close_line(">");
    }

    /// `<name>v1 v2 …</name>` on one line.
    fn numbers(&mut self, depth: usize, name: &str, values: &[f64], attrs: &[(String, String)]) {
        self.open_tag(depth, name, &[]);
        self.attrs(attrs);
        self.buf.push(b'>');
        for (i, &v) in values.iter().enumerate() {
            if i > 0 {
                self.buf.push(b' ');
            }
            format_f64(&mut self.buf, v);
        }
        self.raw("</");
        self.raw(name);
        self.close_line(">");
    }

    fn text_element(&mut self, depth: usize, name: &str, text: &str) {
        self.open_tag(depth, name, &[]);
        self.buf.push(b'>');
        escape(&mut self.buf, text, false);
        self.raw("</");
        self.raw(name);
        self.close_line(">");
    }

    fn number_text(&mut self, x: f64) -> String {
        let mut b = Vec::new();
        format_f64(&mut b, x);
        String::from_utf8(b).unwrap_or_default()
    }

    /// An unknown element, verbatim. Elements holding text are written on one line so that the
    /// text is unchanged; others are indented.
    fn element(&mut self, depth: usize, e: &XmlElement) {
        self.open_tag(depth, &e.name, &[]);
        self.attrs(&e.attributes);
        if e.children.is_empty() {
            self.close_line("/>");
            return;
        }
        let inline = e.children.iter().any(|c| !matches!(c, XmlNode::Element(_)));
        if inline {
            self.buf.push(b'>');
            self.inline_children(&e.children);
            self.raw("</");
            self.raw(&e.name);
            self.close_line(">");
        } else {
            self.close_line(">");
            for c in e.elements() {
                self.element(depth + 1, c);
            }
            self.end(depth, &e.name);
        }
    }

    fn inline_children(&mut self, children: &[XmlNode]) {
        for c in children {
            match c {
                XmlNode::Text(t) => escape(&mut self.buf, t, false),
                XmlNode::CData(t) => {
                    // `]]>` cannot appear inside CDATA: split it across two sections.
                    self.raw("<![CDATA[");
                    self.raw(&t.replace("]]>", "]]]]><![CDATA[>"));
                    self.raw("]]>");
                }
                XmlNode::Comment(t) => {
                    self.raw("<!--");
                    self.raw(&t.replace("--", "- -"));
                    self.raw("-->");
                }
                XmlNode::Element(e) => {
                    let mut inner = Out::new(Vec::new());
                    inner.element(0, e);
                    let text = inner.buf.strip_suffix(b"\n").unwrap_or(&inner.buf).to_vec();
                    self.buf.extend_from_slice(&text);
                }
            }
        }
    }
}

/// XML-escape `s` into `out`; in attributes also quotes and the whitespace that attribute-value
/// normalisation would otherwise turn into spaces.
fn escape(out: &mut Vec<u8>, s: &str, attribute: bool) {
    for b in s.bytes() {
        match b {
            b'<' => out.extend_from_slice(b"&lt;"),
            b'>' => out.extend_from_slice(b"&gt;"),
            b'&' => out.extend_from_slice(b"&amp;"),
            b'"' if attribute => out.extend_from_slice(b"&quot;"),
            b'\n' if attribute => out.extend_from_slice(b"&#10;"),
            b'\r' => out.extend_from_slice(b"&#13;"),
            b'\t' if attribute => out.extend_from_slice(b"&#9;"),
            _ => out.push(b),
        }
    }
}

/// Extras of measurement `i`: elements and attributes, both in file order. `items` are sorted by
/// measurement, so a cursor walks them once over the whole sensor.
struct ExtrasCursor<'e> {
    extras: &'e MeasurementExtras,
    item: usize,
}

impl<'e> ExtrasCursor<'e> {
    fn new(extras: &'e MeasurementExtras) -> Self {
        ExtrasCursor { extras, item: 0 }
    }

    fn items(&mut self, i: usize) -> &'e [(usize, XmlElement)] {
        let items = &self.extras.items;
        while self.item < items.len() && items[self.item].0 < i {
            self.item += 1;
        }
        let start = self.item;
        while self.item < items.len() && items[self.item].0 == i {
            self.item += 1;
        }
        &items[start..self.item]
    }

    /// Attributes of measurement `i` on `element` (`None` = the measurement itself).
    fn attributes(&self, i: usize, element: Option<&str>) -> Vec<(String, String)> {
        if self.extras.attributes.is_empty() {
            return Vec::new();
        }
        self.extras
            .attributes
            .iter()
            .filter(|a| a.measurement == i && a.element.as_deref() == element)
            .map(|a| (a.key.clone(), a.value.clone()))
            .collect()
    }
}

// ---------------------------------------------------------------------------------------------
// 2.0

/// Write a document in the 2.0 dialect. Legacy-read motions are written with their root pose as a
/// `ModelPose` sensor and their joints as a `Kinematic` sensor.
pub fn write_v2<W: Write>(file: &MotionFile, sink: W) -> io::Result<()> {
    let mut out = Out::new(sink);
    out.close_line("<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    out.open_tag(0, "MMM", &[("version", "2.0")]);
    out.attrs(&file.attributes);
    out.close_line(">");
    for motion in &file.motions {
        write_motion_v2(&mut out, motion)?;
    }
    for e in &file.extra {
        out.element(1, e);
    }
    out.end(0, "MMM");
    out.finish()
}

fn motion_attributes(motion: &Motion) -> Vec<(&str, &str)> {
    let mut attrs = vec![("name", motion.name.as_str())];
    if let Some(t) = &motion.type_attr {
        attrs.push(("type", t));
    }
    if let Some(s) = &motion.synchronized {
        attrs.push(("synchronized", s));
    }
    attrs
}

fn write_motion_v2<W: Write>(out: &mut Out<W>, motion: &Motion) -> io::Result<()> {
    out.open_tag(1, "Motion", &motion_attributes(motion));
    out.attrs(&motion.attributes);
    out.close_line(">");
    if let Some(model) = &motion.model {
        write_model_v2(out, model);
    }
    out.indent(2);
    out.close_line("<Sensors>");
    for sensor in &motion.sensors {
        write_sensor(out, sensor)?;
    }
    out.end(2, "Sensors");
    for e in &motion.extra {
        out.element(2, e);
    }
    out.end(1, "Motion");
    Ok(())
}

fn write_model_v2<W: Write>(out: &mut Out<W>, model: &ModelRef) {
    out.open_tag(2, "Model", &[("path", &model.path)]);
    out.attrs(&model.attributes);
    if model.processor.is_none() && model.extra.is_empty() {
        out.close_line("/>");
        return;
    }
    out.close_line(">");
    if let Some(p) = &model.processor {
        write_processor(out, 3, p);
    }
    for e in &model.extra {
        out.element(3, e);
    }
    out.end(2, "Model");
}

fn write_processor<W: Write>(out: &mut Out<W>, depth: usize, p: &ModelProcessorConfig) {
    out.open_tag(depth, "ModelProcessorConfig", &[("type", &p.kind)]);
    out.attrs(&p.attributes);
    out.close_line(">");
    if let Some(h) = p.height_m {
        let text = out.number_text(h);
        out.text_element(depth + 1, "Height", &text);
    }
    if let Some(m) = p.mass_kg {
        let text = out.number_text(m);
        out.text_element(depth + 1, "Mass", &text);
    }
    for e in &p.extra {
        out.element(depth + 1, e);
    }
    out.end(depth, "ModelProcessorConfig");
}

fn sensor_open<W: Write>(out: &mut Out<W>, kind: &str, info: &SensorInfo) {
    out.open_tag(3, "Sensor", &[("type", kind)]);
    for (key, value) in [
        ("name", &info.name),
        ("version", &info.version),
        ("description", &info.description),
    ] {
        if let Some(v) = value {
            out.attr(key, v);
        }
    }
    out.attrs(&info.attributes);
    out.close_line(">");
}

fn write_sensor<W: Write>(out: &mut Out<W>, sensor: &Sensor) -> io::Result<()> {
    let (info, kind) = match sensor {
        Sensor::Kinematic(k) => (&k.info, "Kinematic"),
        Sensor::ModelPose(p) => (&p.info, "ModelPose"),
        Sensor::MoCapMarker(m) => (&m.info, "MoCapMarker"),
        Sensor::Other(e) => {
            out.element(3, e);
            return Ok(());
        }
    };
    sensor_open(out, kind, info);
    write_configuration(out, sensor, info);
    out.indent(4);
    out.close_line("<Data>");
    match sensor {
        Sensor::Kinematic(k) => write_kinematic_data(out, k)?,
        Sensor::ModelPose(p) => write_pose_data(out, p)?,
        Sensor::MoCapMarker(m) => write_marker_data(out, m)?,
        Sensor::Other(_) => {}
    }
    for e in &info.data_extra {
        out.element(5, e);
    }
    out.end(4, "Data");
    for e in &info.extra {
        out.element(4, e);
    }
    out.end(3, "Sensor");
    Ok(())
}

fn write_configuration<W: Write>(out: &mut Out<W>, sensor: &Sensor, info: &SensorInfo) {
    let joints: &[String] = match sensor {
        Sensor::Kinematic(k) => &k.joints,
        _ => &[],
    };
    out.indent(4);
    if joints.is_empty() && info.configuration_extra.is_empty() {
        out.close_line("<Configuration/>");
        return;
    }
    out.close_line("<Configuration>");
    for j in joints {
        out.open_tag(5, "Joint", &[("name", j)]);
        out.close_line("/>");
    }
    for e in &info.configuration_extra {
        out.element(5, e);
    }
    out.end(4, "Configuration");
}

fn measurement_open<W: Write>(out: &mut Out<W>, t: f64, attrs: &[(String, String)]) {
    out.indent(5);
    out.raw("<Measurement timestep=\"");
    format_f64(&mut out.buf, t);
    out.buf.push(b'"');
    out.attrs(attrs);
    out.close_line(">");
}

/// A NaN row stands for a frame without that optional element.
fn present_row(rows: &Option<Vec<f64>>, i: usize, n: usize) -> Option<&[f64]> {
    let row = rows.as_ref()?.get(i * n..(i + 1) * n)?;
    (n == 0 || !row.iter().all(|v| v.is_nan())).then_some(row)
}

fn write_kinematic_data<W: Write>(out: &mut Out<W>, k: &KinematicSensor) -> io::Result<()> {
    let n = k.joints.len();
    let mut extras = ExtrasCursor::new(&k.measurement_extra);
    for (i, &t) in k.timesteps_s.iter().enumerate() {
        measurement_open(out, t, &extras.attributes(i, None));
        let attrs = extras.attributes(i, Some("JointPosition"));
        out.numbers(
            6,
            "JointPosition",
            k.positions.get(i * n..(i + 1) * n).unwrap_or(&[]),
            &attrs,
        );
        write_optional_rows(out, 6, k, i, &extras);
        for (_, e) in extras.items(i) {
            out.element(6, e);
        }
        out.end(5, "Measurement");
        out.maybe_flush()?;
    }
    Ok(())
}

fn write_optional_rows<W: Write>(
    out: &mut Out<W>,
    depth: usize,
    k: &KinematicSensor,
    i: usize,
    extras: &ExtrasCursor<'_>,
) {
    let n = k.joints.len();
    for (name, rows) in [
        ("JointVelocity", &k.velocities),
        ("JointAcceleration", &k.accelerations),
    ] {
        if let Some(row) = present_row(rows, i, n) {
            out.numbers(depth, name, row, &extras.attributes(i, Some(name)));
        }
    }
}

fn write_pose_data<W: Write>(out: &mut Out<W>, p: &ModelPoseSensor) -> io::Result<()> {
    let mut extras = ExtrasCursor::new(&p.measurement_extra);
    for (i, &t) in p.timesteps_s.iter().enumerate() {
        measurement_open(out, t, &extras.attributes(i, None));
        write_root(out, 6, p, i, &extras);
        for (_, e) in extras.items(i) {
            out.element(6, e);
        }
        out.end(5, "Measurement");
        out.maybe_flush()?;
    }
    Ok(())
}

fn write_root<W: Write>(
    out: &mut Out<W>,
    depth: usize,
    p: &ModelPoseSensor,
    i: usize,
    extras: &ExtrasCursor<'_>,
) {
    let nan = [f64::NAN; 3];
    let position = p.root_position_mm.get(i).unwrap_or(&nan);
    let rotation = p.root_rotation_rpy_rad.get(i).unwrap_or(&nan);
    out.numbers(
        depth,
        "RootPosition",
        position,
        &extras.attributes(i, Some("RootPosition")),
    );
    out.numbers(
        depth,
        "RootRotation",
        rotation,
        &extras.attributes(i, Some("RootRotation")),
    );
}

fn write_marker_data<W: Write>(out: &mut Out<W>, m: &MarkerSensor) -> io::Result<()> {
    let n = m.labels.len();
    let mut extras = ExtrasCursor::new(&m.measurement_extra);
    let mut unlabelled = m.unlabelled.iter().peekable();
    for (i, &t) in m.timesteps_s.iter().enumerate() {
        measurement_open(out, t, &extras.attributes(i, None));
        for (j, label) in m.labels.iter().enumerate() {
            if !m.present.get(i * n + j).copied().unwrap_or(false) {
                continue;
            }
            let mut attrs = vec![("name".to_string(), label.clone())];
            attrs.extend(extras.attributes(i, Some(&format!("MarkerPosition:{label}"))));
            out.numbers(6, "MarkerPosition", &m.positions_mm[i * n + j], &attrs);
        }
        let unlabelled_attrs = extras.attributes(i, Some("MarkerPosition"));
        while let Some((_, p)) = unlabelled.next_if(|(f, _)| *f == i) {
            out.numbers(6, "MarkerPosition", p, &unlabelled_attrs);
        }
        for (_, e) in extras.items(i) {
            out.element(6, e);
        }
        out.end(5, "Measurement");
        out.maybe_flush()?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Legacy

/// Write a document in the legacy dialect. Each motion must be legacy-shaped (at most one
/// `ModelPose` and one `Kinematic` sensor on the same timesteps, nothing else): convert with
/// [`crate::convert::to_legacy`] first, which merges and reports what legacy cannot hold.
pub fn write_legacy<W: Write>(file: &MotionFile, sink: W) -> io::Result<()> {
    let mut out = Out::new(sink);
    out.close_line("<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    out.open_tag(0, "MMM", &[]);
    // Legacy is the dialect without a version: a kept `version` would make it read as another.
    for (k, v) in file.attributes.iter().filter(|(k, _)| k != "version") {
        out.attr(k, v);
    }
    out.close_line(">");
    for motion in &file.motions {
        write_motion_legacy(&mut out, motion)?;
    }
    for e in &file.extra {
        out.element(1, e);
    }
    out.end(0, "MMM");
    out.finish()
}

fn write_motion_legacy<W: Write>(out: &mut Out<W>, motion: &Motion) -> io::Result<()> {
    out.open_tag(1, "Motion", &motion_attributes(motion));
    out.attrs(&motion.attributes);
    out.close_line(">");
    if let Some(model) = &motion.model {
        out.open_tag(2, "Model", &[]);
        out.attrs(&model.attributes);
        out.close_line(">");
        out.text_element(3, "File", &model.path);
        for e in &model.extra {
            out.element(3, e);
        }
        out.end(2, "Model");
        if let Some(p) = &model.processor {
            write_processor(out, 2, p);
        }
    }
    let kinematic = motion.kinematic_sensors().next();
    let pose = motion.model_pose();
    if let Some(k) = kinematic {
        out.indent(2);
        out.close_line("<JointOrder>");
        for j in &k.joints {
            out.open_tag(3, "Joint", &[("name", j)]);
            out.close_line("/>");
        }
        for e in &k.info.configuration_extra {
            out.element(3, e);
        }
        out.end(2, "JointOrder");
    }
    if kinematic.is_some() || pose.is_some() {
        write_frames_legacy(out, kinematic, pose)?;
    }
    for e in &motion.extra {
        out.element(2, e);
    }
    out.end(1, "Motion");
    Ok(())
}

fn write_frames_legacy<W: Write>(
    out: &mut Out<W>,
    k: Option<&KinematicSensor>,
    p: Option<&ModelPoseSensor>,
) -> io::Result<()> {
    let times = k
        .map(|k| &k.timesteps_s)
        .or(p.map(|p| &p.timesteps_s))
        .map_or(&[][..], |t| t.as_slice());
    let empty = MeasurementExtras::default();
    let mut k_extras = ExtrasCursor::new(k.map_or(&empty, |k| &k.measurement_extra));
    let mut p_extras = ExtrasCursor::new(p.map_or(&empty, |p| &p.measurement_extra));
    out.indent(2);
    out.close_line("<MotionFrames>");
    for (i, &t) in times.iter().enumerate() {
        out.indent(3);
        out.close_line("<MotionFrame>");
        let text = out.number_text(t);
        out.text_element(4, "Timestep", &text);
        if let Some(p) = p {
            write_root(out, 4, p, i, &p_extras);
        }
        if let Some(k) = k {
            let n = k.joints.len();
            if n > 0 {
                let row = k.positions.get(i * n..(i + 1) * n).unwrap_or(&[]);
                out.numbers(
                    4,
                    "JointPosition",
                    row,
                    &k_extras.attributes(i, Some("JointPosition")),
                );
            }
            write_optional_rows(out, 4, k, i, &k_extras);
        }
        for (_, e) in p_extras.items(i).iter().chain(k_extras.items(i)) {
            out.element(4, e);
        }
        out.end(3, "MotionFrame");
        out.maybe_flush()?;
    }
    for e in k.map_or(&[][..], |k| &k.info.extra) {
        out.element(3, e);
    }
    out.end(2, "MotionFrames");
    Ok(())
}
