//! The data section: how it is laid out (from header and parameters) and how it is decoded.
//!
//! Decisions that real files force (see the crate docs of [`super`]):
//! - the frame stride comes from header word 3 (analog words per frame), not `ANALOG:USED`;
//! - the frame count is `POINT:FRAMES` (unsigned), or for 65535 the `TRIAL` group or
//!   `POINT:LONG_FRAMES`, or the data size; it is never more than the data holds;
//! - a sample is invalid when its 4th word, read as the spec says, is negative or a coordinate is
//!   not finite.

use std::io::Read;

use super::header::Header;
use super::parameters::Parameters;
use super::processor::{Be, Dec, Le, Num, Processor};
use super::Failure;
use crate::error::{ParseError, Place};

/// Everything needed to decode the data section.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub points: usize,
    pub float: bool,
    /// Multiplier of integer coordinates, |POINT:SCALE|; also the residual unit.
    pub scale: f32,
    /// Header word 3.
    pub analog_words: usize,
    pub channels: usize,
    pub samples_per_frame: usize,
    pub frames: usize,
    /// Byte offset of the first frame in the file.
    pub data_offset: u64,
    /// Bytes per frame.
    pub stride: usize,
    /// Per channel: `(offset, scale × gen_scale)`.
    pub analog_scaling: Vec<(f32, f32)>,
    /// `ANALOG:FORMAT = UNSIGNED`: integer samples are u16.
    pub analog_unsigned: bool,
    /// Notes on inconsistencies that were resolved (not errors).
    pub warnings: Vec<mmm::Warning>,
}

impl Layout {
    /// Work out the layout; `base` is the file offset of the header, `len` the file length.
    pub fn new(h: &Header, p: &Parameters, base: u64, len: u64) -> Result<Layout, ParseError> {
        let mut warnings = Vec::new();
        let float = h.is_float();
        let points = point_count(h, p)?;
        if points != usize::from(h.points) {
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::ScaleConflict,
                format!(
                    "header says {} points, POINT:USED {points}: using POINT:USED",
                    h.points
                ),
            ));
        }
        let scale = point_scale(h, p, &mut warnings)?;
        let analog_words = usize::from(h.analog_words_per_frame);
        let (channels, samples_per_frame) = analog_shape(h, p, analog_words, &mut warnings);
        let word = if float { 4 } else { 2 };
        let stride = (4 * points + analog_words) * word;
        if h.data_start_block == 0 {
            return Err(ParseError::new(
                Place::Byte(base + 16),
                "header word 9 (data start block) is 0",
            ));
        }
        let data_offset = base + (u64::from(h.data_start_block) - 1) * 512;
        if data_offset > len {
            let what = format!("data section starts at byte {data_offset}, after the end of the file ({len} bytes)");
            return Err(ParseError::new(Place::Byte(base + 16), what));
        }
        let fit = if stride == 0 {
            usize::MAX
        } else {
            ((len - data_offset) / stride as u64) as usize
        };
        let frames = frame_count(h, p, fit, &mut warnings);
        let (analog_scaling, analog_unsigned) = analog_scaling(p, channels);
        Ok(Layout {
            points,
            float,
            scale,
            analog_words,
            channels,
            samples_per_frame,
            frames,
            data_offset,
            stride,
            analog_scaling,
            analog_unsigned,
            warnings,
        })
    }
}

/// POINT:USED, else the header's count. Writers store it as int16, some as a float: a float is
/// fine when it is a whole number a header could state (0–65535), anything else is an error.
fn point_count(h: &Header, p: &Parameters) -> Result<usize, ParseError> {
    let Some(used) = p.get("POINT", "USED").and_then(|u| u.count_value()) else {
        return Ok(usize::from(h.points));
    };
    if used.fract() == 0.0 && (0.0..=65535.0).contains(&used) {
        return Ok(used as usize);
    }
    Err(ParseError::new(
        Place::Parameter {
            group: "POINT".into(),
            name: "USED".into(),
        },
        format!("{used} is not a point count (a whole number 0–65535)"),
    ))
}

/// |scale| of integer coordinates. The header copy wins when the two disagree: in Motion Analysis
/// MACsample (c3d.org sample_06) only the header's 0.0551 puts the shoulders at shoulder height
/// (BTK keeps the header too); POINT:SCALE is the fallback when the header holds 0. A scale of
/// NaN or infinity, or 0 for integer data (every coordinate would read 0), is an error.
fn point_scale(
    h: &Header,
    p: &Parameters,
    warnings: &mut Vec<mmm::Warning>,
) -> Result<f32, ParseError> {
    let bad = |what: String| {
        ParseError::new(
            Place::Parameter {
                group: "POINT".into(),
                name: "SCALE".into(),
            },
            what,
        )
    };
    let param = p.get("POINT", "SCALE").and_then(|s| s.number());
    if let Some(s) = param.filter(|s| !s.is_finite()) {
        return Err(bad(format!("{s} is not a finite scale")));
    }
    let param = param.map(|s| s.abs() as f32);
    let header = h.scale.abs();
    let scale = match param {
        Some(s) if header == 0.0 || !header.is_finite() => s,
        Some(s) if (s - header).abs() > 1e-6 * header => {
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::ScaleConflict,
                format!("header scale {header} ≠ POINT:SCALE {s}: using the header"),
            ));
            header
        }
        _ => header,
    };
    if !scale.is_finite() || (scale == 0.0 && !h.is_float() && points_stored(h, p)) {
        return Err(bad(format!(
            "{scale} (header {header}): integer coordinates need a finite, non-zero scale"
        )));
    }
    Ok(scale)
}

/// Whether the file stores any points (a scale matters only then).
fn points_stored(h: &Header, p: &Parameters) -> bool {
    point_count(h, p).is_ok_and(|n| n > 0)
}

/// Channels and samples per frame. `ANALOG:USED` is trusted only when it matches header word 3:
/// BTS and Elite write `USED = 0` with 6 or 18 analog words per frame.
fn analog_shape(
    h: &Header,
    p: &Parameters,
    words: usize,
    warnings: &mut Vec<mmm::Warning>,
) -> (usize, usize) {
    if words == 0 {
        return (0, 0);
    }
    let used = p
        .get("ANALOG", "USED")
        .and_then(|u| u.count_value())
        .map(|u| u as usize);
    let mut spf = usize::from(h.analog_samples_per_frame);
    if spf == 0 || words % spf != 0 {
        spf = match used {
            Some(u) if u > 0 && words % u == 0 => words / u,
            _ => 1,
        };
    }
    let channels = words / spf;
    if used.is_some_and(|u| u != channels) {
        warnings.push(mmm::Warning::new(mmm::WarningKind::LayoutGuessed, format!(
            "ANALOG:USED = {} but header word 3 gives {words} analog words per frame = {channels} channels × {spf}",
            used.unwrap_or(0)
        )));
    }
    (channels, spf)
}

/// The frame count (rules of the C3D spec's "reading the frame count"), capped by what fits.
fn frame_count(h: &Header, p: &Parameters, fit: usize, warnings: &mut Vec<mmm::Warning>) -> usize {
    let stored = match p.get("POINT", "FRAMES").and_then(|f| f.count_value()) {
        Some(f) => f as usize,
        None => usize::from(h.last_frame).saturating_sub(usize::from(h.first_frame)) + 1,
    };
    let mut frames = stored;
    if stored == 65535 {
        let trial = trial_frames(p);
        let long = p
            .get("POINT", "LONG_FRAMES")
            .and_then(|l| l.count_value())
            .map(|l| l as usize);
        frames = match (long, trial) {
            (Some(l), Some(t)) if l != t => {
                warnings.push(mmm::Warning::new(
                    mmm::WarningKind::ScaleConflict,
                    format!("POINT:LONG_FRAMES {l} ≠ TRIAL frames {t}: using LONG_FRAMES"),
                ));
                l
            }
            (Some(l), _) => l,
            (None, Some(t)) => t,
            // No other count: whatever the data section holds.
            (None, None) if fit != usize::MAX && fit > stored => fit,
            (None, None) => stored,
        };
    }
    if fit == usize::MAX {
        // No points and no analog: nothing is stored per frame, so keep the count but within the
        // range a 16-bit header can state (a float FRAMES of 1e30 must not size any buffer).
        frames = frames.min(65535);
    } else if frames > fit {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Truncated,
            format!("{frames} frames declared but the data section holds {fit}: reading {fit}"),
        ));
        frames = fit;
    }
    frames
}

/// `TRIAL:ACTUAL_END_FIELD − ACTUAL_START_FIELD + 1`, each a (low, high) pair of u16 words.
pub fn trial_frames(p: &Parameters) -> Option<usize> {
    let field = |n: &str| {
        let v = p.get("TRIAL", n)?.unsigned();
        Some(*v.first()? as u64 + 65536 * v.get(1).copied().unwrap_or(0.0) as u64)
    };
    let (start, end) = (field("ACTUAL_START_FIELD")?, field("ACTUAL_END_FIELD")?);
    (end >= start).then(|| (end - start + 1) as usize)
}

fn analog_scaling(p: &Parameters, channels: usize) -> (Vec<(f32, f32)>, bool) {
    let unsigned = p
        .get("ANALOG", "FORMAT")
        .is_some_and(|f| f.string().eq_ignore_ascii_case("UNSIGNED"));
    let scale = p.numbers_continued("ANALOG", "SCALE", false);
    let offset = p.numbers_continued("ANALOG", "OFFSET", unsigned);
    let gen = p
        .get("ANALOG", "GEN_SCALE")
        .and_then(|g| g.number())
        .unwrap_or(1.0);
    let per_channel = (0..channels)
        .map(|c| {
            let o = offset.get(c).copied().unwrap_or(0.0);
            let s = scale.get(c).copied().unwrap_or(1.0);
            (o as f32, (s * gen) as f32)
        })
        .collect();
    (per_channel, unsigned)
}

/// Decoded samples.
#[derive(Debug, Default)]
pub(crate) struct Decoded {
    pub(crate) positions: Vec<[f32; 3]>,
    pub(crate) present: Vec<bool>,
    pub(crate) residuals: Vec<f32>,
    /// Analog samples × channels.
    pub(crate) analog: Vec<f32>,
}

/// Decode `lay.frames` frames from `r`, positioned at the first frame. Reads in chunks of about
/// 1 MiB so that memory is the decoded data plus one chunk, whatever the file size.
pub(crate) fn decode<R: Read>(
    r: &mut R,
    lay: &Layout,
    proc: Processor,
) -> Result<Decoded, Failure> {
    let samples = lay.frames * lay.points;
    let mut out = Decoded {
        positions: Vec::with_capacity(samples),
        present: Vec::with_capacity(samples),
        residuals: Vec::with_capacity(samples),
        analog: Vec::with_capacity(lay.frames * lay.channels * lay.samples_per_frame),
    };
    if lay.stride == 0 {
        return Ok(out);
    }
    let chunk_frames = (1 << 20) / lay.stride + 1;
    let mut buf = vec![0u8; chunk_frames.min(lay.frames) * lay.stride];
    let mut done = 0;
    while done < lay.frames {
        let n = chunk_frames.min(lay.frames - done);
        let chunk = &mut buf[..n * lay.stride];
        r.read_exact(chunk).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => Failure::Parse(ParseError::new(
                Place::Frame(done),
                "file ends inside the data section",
            )),
            _ => Failure::Io(e),
        })?;
        match proc {
            Processor::Intel => decode_chunk::<Le>(chunk, lay, &mut out),
            Processor::Dec => decode_chunk::<Dec>(chunk, lay, &mut out),
            Processor::Mips => decode_chunk::<Be>(chunk, lay, &mut out),
        }
        done += n;
    }
    Ok(out)
}

fn decode_chunk<N: Num>(chunk: &[u8], lay: &Layout, out: &mut Decoded) {
    let word = if lay.float { 4 } else { 2 };
    let point_bytes = 16 * word / 4 * lay.points;
    for frame in chunk.chunks_exact(lay.stride) {
        let (pts, analog) = frame.split_at(point_bytes);
        if lay.float {
            float_points::<N>(pts, lay.scale, out);
            float_analog::<N>(analog, lay, out);
        } else {
            int_points::<N>(pts, lay.scale, out);
            int_analog::<N>(analog, lay, out);
        }
    }
}

#[inline(always)]
fn b2(s: &[u8], i: usize) -> [u8; 2] {
    [s[i], s[i + 1]]
}

#[inline(always)]
fn b4(s: &[u8], i: usize) -> [u8; 4] {
    [s[i], s[i + 1], s[i + 2], s[i + 3]]
}

/// Residual in file units from a valid 4th word: its low byte × |scale|; −1 when invalid.
#[inline(always)]
fn residual(word4: i16, valid: bool, scale: f32) -> f32 {
    if valid {
        f32::from(word4 as u16 as u8) * scale
    } else {
        -1.0
    }
}

fn int_points<N: Num>(pts: &[u8], scale: f32, out: &mut Decoded) {
    for s in pts.chunks_exact(8) {
        let xyz =
            [N::i16(b2(s, 0)), N::i16(b2(s, 2)), N::i16(b2(s, 4))].map(|v| f32::from(v) * scale);
        let w = N::i16(b2(s, 6));
        // A corrupt scale (inf, NaN, 1e38) must not yield "valid" non-finite coordinates.
        let valid = w >= 0 && xyz.iter().all(|c| c.is_finite());
        out.positions.push(xyz);
        out.present.push(valid);
        out.residuals.push(residual(w, valid, scale));
    }
}

/// The 4th word of a float sample as the spec's int16: the float rounded, low 16 bits signed
/// (so 65535.0 → −1 and −32768.0 stay invalid). A float that is no such integer (Biogesta's raw
/// int16 pair 0x7f00 0x7f00 reads as 1.7e38) is replaced by its first 16-bit word.
#[inline(always)]
pub(crate) fn float_word4(w: f32, first16: i16) -> i16 {
    if w.is_finite() && w == w.round() && w.abs() <= 65536.0 {
        (w as i32 & 0xffff) as u16 as i16
    } else {
        first16
    }
}

/// Motion Analysis Cortex 2.1.1 writes occluded markers as this coordinate with a valid 4th word.
const CORTEX_OCCLUDED: f32 = 9_999_999.0;

fn float_points<N: Num>(pts: &[u8], scale: f32, out: &mut Decoded) {
    for s in pts.chunks_exact(16) {
        let xyz = [N::f32(b4(s, 0)), N::f32(b4(s, 4)), N::f32(b4(s, 8))];
        let w = float_word4(N::f32(b4(s, 12)), N::i16(b2(s, 12)));
        let valid = w >= 0
            && xyz
                .iter()
                .all(|&c| c.is_finite() && c.abs() != CORTEX_OCCLUDED);
        out.positions.push(xyz);
        out.present.push(valid);
        out.residuals.push(residual(w, valid, scale));
    }
}

fn int_analog<N: Num>(analog: &[u8], lay: &Layout, out: &mut Decoded) {
    let n = lay.channels * lay.samples_per_frame;
    if n == 0 {
        return;
    }
    // One sample of every channel at a time, zipped with the per-channel scaling (no modulo).
    for sample in analog[..2 * n].chunks_exact(2 * lay.channels) {
        let values = sample
            .chunks_exact(2)
            .zip(&lay.analog_scaling)
            .map(|(s, &(o, k))| {
                let v = N::i16(b2(s, 0));
                let raw = if lay.analog_unsigned {
                    f32::from(v as u16)
                } else {
                    f32::from(v)
                };
                (raw - o) * k
            });
        out.analog.extend(values);
    }
}

fn float_analog<N: Num>(analog: &[u8], lay: &Layout, out: &mut Decoded) {
    let n = lay.channels * lay.samples_per_frame;
    if n == 0 {
        return;
    }
    for sample in analog[..4 * n].chunks_exact(4 * lay.channels) {
        let values = sample
            .chunks_exact(4)
            .zip(&lay.analog_scaling)
            .map(|(s, &(o, k))| (N::f32(b4(s, 0)) - o) * k);
        out.analog.extend(values);
    }
}

#[cfg(test)]
mod tests {
    use super::float_word4;

    #[test]
    fn every_invalid_encoding_is_negative() {
        assert!(float_word4(-1.0, 0) < 0);
        assert!(float_word4(65535.0, 0) < 0, "Vicon-era 65535.0");
        assert!(float_word4(-32768.0, 0) < 0, "Codamotion");
        assert!(float_word4(f32::NAN, -1) < 0);
        // Biogesta: raw pair 0x7f00 0x7f00 read as a float → first word 0x7f00, valid.
        let w = f32::from_le_bytes([0x00, 0x7f, 0x00, 0x7f]);
        assert_eq!(float_word4(w, 0x7f00), 0x7f00);
        assert_eq!(float_word4(1.0, 0), 1);
        assert_eq!(
            float_word4(6634.0, 0),
            6634,
            "residual byte ≥ 128 is still valid"
        );
    }
}
