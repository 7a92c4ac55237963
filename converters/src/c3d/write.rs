//! An Intel float C3D writer, so that recorded or fitted virtual markers open in common viewers.
//!
//! Layout: header block, parameter section (`POINT`, `ANALOG`, `TRIAL` when needed, `EVENT`),
//! data section. Invalid samples are written as xyz = 0 with 4th word −1.0 (Vicon/Qualisys
//! practice); valid ones with 4th word 0.0 (residual 0: filtered or modelled). Frame counts of
//! 65535 and above are stored as POINT:FRAMES float plus a `TRIAL` group, header words 4–5 say
//! 1…65535 for old readers.

use std::io::{self, Write};
use std::path::Path;

use super::header::EVENT_LABEL_KEY;
use crate::marker::MarkerMotion;

/// Write `m` as an Intel float C3D file at `path`.
pub fn write_path(m: &MarkerMotion, path: &Path) -> io::Result<()> {
    let mut w = io::BufWriter::new(std::fs::File::create(path)?);
    write(m, &mut w)?;
    w.flush()
}

/// Write `m` (points in its own unit, analog channels, events) as Intel float C3D.
///
/// # Examples
/// ```
/// let mut m = mmm_converters::MarkerMotion::default();
/// m.labels = vec!["A".into()];
/// m.rate_hz = 60.0;
/// m.frames = 1;
/// m.positions = mmm_converters::Positions::F64(vec![[1.5, 2.5, 3.5]]);
/// m.present = vec![true];
/// let mut bytes = Vec::new();
/// mmm_converters::c3d::write(&m, &mut bytes).unwrap();
/// let back = mmm_converters::c3d::from_bytes(&bytes).unwrap();
/// assert_eq!(back.markers.position(0, 0), Some([1.5, 2.5, 3.5]));
/// ```
pub fn write(m: &MarkerMotion, w: &mut impl Write) -> io::Result<()> {
    check(m)?;
    let params = parameter_section(m, 0)?;
    let pblocks = params.len() / 512;
    let data_start = 2 + pblocks;
    // DATA_START is written into the parameters too: rebuild now that its value is known.
    let params = parameter_section(m, data_start)?;
    w.write_all(&header_block(m, data_start)?)?;
    w.write_all(&params)?;
    data_section(m, w)
}

fn invalid(what: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, what)
}

fn check(m: &MarkerMotion) -> io::Result<()> {
    let samples = m.frames * m.points();
    if m.positions.len() != samples || m.present.len() != samples {
        return Err(invalid(format!(
            "{} frames × {} points but {} samples",
            m.frames,
            m.points(),
            m.positions.len()
        )));
    }
    if m.points() > 65535 || analog_words(m) > 65535 {
        return Err(invalid(format!(
            "{} points / {} analog words per frame: C3D allows 65535",
            m.points(),
            analog_words(m)
        )));
    }
    let a = &m.analog;
    if a.channels() > 0 && a.values.len() != m.frames * a.samples_per_frame * a.channels() {
        return Err(invalid(
            "analog values do not fill frames × samples per frame × channels".into(),
        ));
    }
    Ok(())
}

fn analog_words(m: &MarkerMotion) -> usize {
    m.analog.channels() * m.analog.samples_per_frame
}

fn u16_le(b: &mut [u8], word: usize, v: u16) {
    b[2 * (word - 1)..2 * word].copy_from_slice(&v.to_le_bytes());
}

fn f32_le(b: &mut [u8], word: usize, v: f32) {
    b[2 * (word - 1)..2 * word + 2].copy_from_slice(&v.to_le_bytes());
}

fn header_block(m: &MarkerMotion, data_start: usize) -> io::Result<Vec<u8>> {
    let mut b = vec![0u8; 512];
    b[0] = 2;
    b[1] = 0x50;
    u16_le(&mut b, 2, m.points() as u16);
    u16_le(&mut b, 3, analog_words(m) as u16);
    let (first, last) = frame_span(m);
    u16_le(&mut b, 4, first.min(65535) as u16);
    u16_le(&mut b, 5, last.clamp(1, 65535) as u16);
    f32_le(&mut b, 7, -1.0);
    u16_le(
        &mut b,
        9,
        u16::try_from(data_start).map_err(|_| invalid("parameter section too large".into()))?,
    );
    u16_le(&mut b, 10, m.analog.samples_per_frame as u16);
    f32_le(&mut b, 11, m.rate_hz as f32);
    u16_le(&mut b, 150, EVENT_LABEL_KEY);
    Ok(b)
}

/// The capture's numbers of the first and last frame: from `m.first_frame` (a trial cut from a
/// longer capture keeps its place in it), else from 1.
fn frame_span(m: &MarkerMotion) -> (u64, u64) {
    let first = m.first_frame.unwrap_or(1).clamp(1, u32::MAX as u64 / 2);
    (first, first + (m.frames as u64).max(1) - 1)
}

/// A parameter value.
enum Value {
    Int(Vec<i16>, Vec<u8>),
    Float(Vec<f32>, Vec<u8>),
    /// Strings padded to a common length: dims `[len, n]` (or `[len]` for a single string).
    Chars(Vec<String>, bool),
}

fn ints(v: &[i16]) -> Value {
    Value::Int(v.to_vec(), vec![])
}

fn float(v: f32) -> Value {
    Value::Float(vec![v], vec![])
}

fn floats(v: Vec<f32>) -> Value {
    let n = v.len() as u8;
    Value::Float(v, vec![n])
}

fn string(s: &str) -> Value {
    Value::Chars(vec![s.to_string()], false)
}

/// Serialises groups and parameters; ids are 1… in the order groups are added.
struct Section {
    bytes: Vec<u8>,
}

impl Section {
    fn record(&mut self, name: &str, id: i8, body: &[u8]) {
        self.bytes.push(name.len() as u8);
        self.bytes.push(id as u8);
        self.bytes.extend_from_slice(name.as_bytes());
        // Offset to the next record, from the first byte of this field.
        self.bytes
            .extend_from_slice(&((body.len() + 2) as i16).to_le_bytes());
        self.bytes.extend_from_slice(body);
    }

    fn group(&mut self, id: i8, name: &str) {
        self.record(name, -id, &[0]);
    }

    fn param(&mut self, id: i8, name: &str, v: Value) -> io::Result<()> {
        let mut body = Vec::new();
        match v {
            Value::Int(v, dims) => {
                push_dims(&mut body, 2, &dims, v.len());
                v.iter()
                    .for_each(|x| body.extend_from_slice(&x.to_le_bytes()));
            }
            Value::Float(v, dims) => {
                push_dims(&mut body, 4, &dims, v.len());
                v.iter()
                    .for_each(|x| body.extend_from_slice(&x.to_le_bytes()));
            }
            Value::Chars(s, array) => {
                let len = s.iter().map(|s| s.len()).max().unwrap_or(0).max(1);
                if len > 255 || s.len() > 255 {
                    return Err(invalid(format!(
                        "parameter {name}: {} strings of {len} bytes do not fit",
                        s.len()
                    )));
                }
                body.push(0xff); // char
                if array {
                    body.extend_from_slice(&[2, len as u8, s.len() as u8]);
                } else {
                    body.extend_from_slice(&[1, len as u8]);
                }
                for x in &s {
                    body.extend_from_slice(x.as_bytes());
                    body.extend(std::iter::repeat_n(b' ', len - x.len()));
                }
            }
        }
        body.push(0); // no description
        self.record(name, id, &body);
        Ok(())
    }

    /// A string list split into `NAME`, `NAME2`, … of at most 255 entries.
    fn strings(&mut self, id: i8, name: &str, list: &[String]) -> io::Result<()> {
        if list.is_empty() {
            return self.param(id, name, Value::Chars(vec![], true));
        }
        for (i, chunk) in list.chunks(255).enumerate() {
            let n = if i == 0 {
                name.to_string()
            } else {
                format!("{name}{}", i + 1)
            };
            self.param(id, &n, Value::Chars(chunk.to_vec(), true))?;
        }
        Ok(())
    }
}

fn push_dims(body: &mut Vec<u8>, size: u8, dims: &[u8], n: usize) {
    body.push(size);
    if dims.is_empty() && n == 1 {
        body.push(0);
    } else if dims.is_empty() {
        body.extend_from_slice(&[1, n as u8]);
    } else {
        body.push(dims.len() as u8);
        body.extend_from_slice(dims);
    }
}

/// Labels written to the file: C3D labels are ASCII without blanks at the ends.
fn ascii(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii() && !c.is_ascii_control() {
                c
            } else {
                '_'
            }
        })
        .collect::<String>()
        .trim()
        .to_string()
}

fn parameter_section(m: &MarkerMotion, data_start: usize) -> io::Result<Vec<u8>> {
    let mut s = Section {
        bytes: vec![1, 0x50, 0, 84],
    };
    point_group(&mut s, m, data_start)?;
    analog_group(&mut s, m)?;
    let (first, last) = frame_span(m);
    // The header's 16-bit words cannot hold the span (or a trial cut from a longer capture):
    // TRIAL holds it as (low, high) word pairs, as Vicon writes it.
    if last >= 65535 || first > 1 {
        let words = |f: u64| ints(&[(f & 0xffff) as u16 as i16, (f >> 16) as u16 as i16]);
        s.group(3, "TRIAL");
        s.param(3, "ACTUAL_START_FIELD", words(first))?;
        s.param(3, "ACTUAL_END_FIELD", words(last))?;
    }
    if !m.events.is_empty() {
        event_group(&mut s, m)?;
    }
    // Terminate: the last record's offset must be 0.
    terminate(&mut s.bytes);
    let blocks = s.bytes.len().div_ceil(512);
    if blocks > 255 {
        return Err(invalid(format!(
            "parameter section needs {blocks} blocks, C3D allows 255"
        )));
    }
    s.bytes[2] = blocks as u8;
    s.bytes.resize(blocks * 512, 0);
    Ok(s.bytes)
}

fn point_group(s: &mut Section, m: &MarkerMotion, data_start: usize) -> io::Result<()> {
    s.group(1, "POINT");
    s.param(1, "USED", ints(&[m.points() as u16 as i16]))?;
    s.param(1, "SCALE", float(-1.0))?;
    s.param(1, "RATE", float(m.rate_hz as f32))?;
    s.param(1, "DATA_START", ints(&[data_start as u16 as i16]))?;
    if m.frames >= 65535 {
        s.param(1, "FRAMES", float(m.frames as f32))?;
    } else {
        s.param(1, "FRAMES", ints(&[m.frames as u16 as i16]))?;
    }
    s.param(1, "UNITS", string(m.units.as_str()))?;
    let labels: Vec<String> = m.labels.iter().map(|l| ascii(l)).collect();
    s.strings(1, "LABELS", &labels)?;
    s.strings(1, "DESCRIPTIONS", &vec![String::new(); labels.len()])?;
    Ok(())
}

fn analog_group(s: &mut Section, m: &MarkerMotion) -> io::Result<()> {
    let a = &m.analog;
    let n = a.channels();
    s.group(2, "ANALOG");
    s.param(2, "USED", ints(&[n as u16 as i16]))?;
    let rate = if n > 0 { a.rate_hz } else { m.rate_hz };
    s.param(2, "RATE", float(rate as f32))?;
    s.param(2, "GEN_SCALE", float(1.0))?;
    if n == 0 {
        return Ok(());
    }
    // Values are stored already scaled: SCALE 1, OFFSET 0 reproduce them exactly.
    let labels: Vec<String> = a.labels.iter().map(|l| ascii(l)).collect();
    s.strings(2, "LABELS", &labels)?;
    let units: Vec<String> = (0..n)
        .map(|c| ascii(a.units.get(c).map_or("", |u| u)))
        .collect();
    s.strings(2, "UNITS", &units)?;
    for (i, chunk) in (0..n).collect::<Vec<_>>().chunks(255).enumerate() {
        let suffix = if i == 0 {
            String::new()
        } else {
            (i + 1).to_string()
        };
        s.param(2, &format!("SCALE{suffix}"), floats(vec![1.0; chunk.len()]))?;
        s.param(
            2,
            &format!("OFFSET{suffix}"),
            Value::Int(vec![0; chunk.len()], vec![chunk.len() as u8]),
        )?;
    }
    Ok(())
}

/// The events a C3D holds: `EVENT` parameters are one-byte dimensioned, so 255 (the rest are not
/// written; callers warn).
pub const MAX_EVENTS: usize = 255;

fn event_group(s: &mut Section, m: &MarkerMotion) -> io::Result<()> {
    let ev = &m.events[..m.events.len().min(MAX_EVENTS)];
    s.group(4, "EVENT");
    s.param(4, "USED", ints(&[ev.len() as i16]))?;
    s.strings(
        4,
        "LABELS",
        &ev.iter().map(|e| ascii(&e.label)).collect::<Vec<_>>(),
    )?;
    s.strings(
        4,
        "CONTEXTS",
        &ev.iter().map(|e| ascii(&e.context)).collect::<Vec<_>>(),
    )?;
    if ev.iter().any(|e| !e.subject.is_empty()) {
        let subjects: Vec<String> = ev.iter().map(|e| ascii(&e.subject)).collect();
        s.strings(4, "SUBJECTS", &subjects)?;
    }
    if ev.iter().any(|e| e.icon_id.is_some()) {
        let icons = ev
            .iter()
            .map(|e| e.icon_id.unwrap_or(0).clamp(-32768, 32767) as i16);
        s.param(
            4,
            "ICON_IDS",
            Value::Int(icons.collect(), vec![ev.len() as u8]),
        )?;
    }
    // TIMES as [minutes, seconds] pairs; minutes 0 keeps the seconds exact.
    let times: Vec<f32> = ev.iter().flat_map(|e| [0.0, e.time_s as f32]).collect();
    s.param(4, "TIMES", Value::Float(times, vec![2, ev.len() as u8]))
}

/// Set the last record's link to 0 so that readers stop there.
fn terminate(bytes: &mut [u8]) {
    let mut pos = 4;
    let mut last_link = None;
    while pos + 2 <= bytes.len() && bytes[pos] != 0 {
        let link = pos + 2 + usize::from(bytes[pos]);
        last_link = Some(link);
        pos = link + i16::from_le_bytes([bytes[link], bytes[link + 1]]) as usize;
    }
    if let Some(l) = last_link {
        bytes[l..l + 2].copy_from_slice(&[0, 0]);
    }
}

fn data_section(m: &MarkerMotion, w: &mut impl Write) -> io::Result<()> {
    let points = m.points();
    let words = analog_words(m);
    let mut frame = Vec::with_capacity(16 * points + 4 * words);
    let mut written = 0usize;
    for f in 0..m.frames {
        frame.clear();
        for p in 0..points {
            let k = f * points + p;
            let (xyz, w4) = if m.present[k] {
                (m.positions.get(k), 0.0f32)
            } else {
                ([0.0; 3], -1.0)
            };
            for c in xyz {
                frame.extend_from_slice(&(c as f32).to_le_bytes());
            }
            frame.extend_from_slice(&w4.to_le_bytes());
        }
        for v in &m.analog.values[f * words..(f + 1) * words] {
            frame.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&frame)?;
        written += frame.len();
    }
    // The last block is zero-padded.
    let pad = (512 - written % 512) % 512;
    w.write_all(&vec![0u8; pad])
}
