//! The data section: how it is laid out (from header and parameters) and how it is decoded.
//!
//! Decisions that real files force (see the crate docs of [`super`]):
//! - the frame stride comes from header word 3 (analog words per frame), not `ANALOG:USED`,
//!   unless the data section's size contradicts it and confirms `ANALOG:USED × rate ratio`;
//! - the frame count is `POINT:FRAMES` (unsigned), or for 65535 the `TRIAL` group or
//!   `POINT:LONG_FRAMES`, or the data size without the last block's zero padding; it is never
//!   more than the data holds;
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
    /// 3D points per frame (`POINT:USED`).
    pub points: usize,
    /// Samples are 32-bit floats (`POINT:SCALE` < 0), else 16-bit integers.
    pub float: bool,
    /// Multiplier of integer coordinates, |POINT:SCALE|; also the residual unit.
    pub scale: f32,
    /// Header word 3.
    pub analog_words: usize,
    /// Analog channels.
    pub channels: usize,
    /// Analog samples per channel in one point frame.
    pub samples_per_frame: usize,
    /// Point frames to decode, never more than the data section holds.
    pub frames: usize,
    /// Byte offset of the first frame in the file.
    pub data_offset: u64,
    /// Bytes per frame.
    pub stride: usize,
    /// Per channel: `(offset, scale × gen_scale)`.
    pub analog_scaling: Vec<(f32, f32)>,
    /// `ANALOG:FORMAT = UNSIGNED`: integer samples are u16.
    pub analog_unsigned: bool,
    /// The frame count came from the data section's size (POINT:FRAMES 65535, no TRIAL or
    /// POINT:LONG_FRAMES); [`Layout::trim_padding`] then drops the last block's zero padding.
    pub counted_from_size: bool,
    /// Inconsistencies that were resolved (not errors); [`super::read`] moves them to the
    /// front of `MarkerMotion::warnings`, so a read `C3d` has them there.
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
        let data_bytes = len - data_offset;
        let word = if float { 4 } else { 2 };
        let (declared, counted) = declared_frames(h, p, &mut warnings);
        let shape = frame_shape(h, p, points, word, declared, counted, data_bytes, base)?;
        let Shape {
            words: analog_words,
            channels,
            samples_per_frame,
            ..
        } = shape;
        match &shape.guessed {
            Some(why) => warnings.push(
                mmm::Warning::new(mmm::WarningKind::LayoutGuessed, why.clone()).at("header word 3"),
            ),
            None => analog_used_check(p, analog_words, channels, samples_per_frame, &mut warnings),
        }
        let stride = (4 * points + analog_words) * word;
        let fit = if stride == 0 {
            usize::MAX
        } else {
            (data_bytes / stride as u64) as usize
        };
        let frames = cap_frames(declared, counted, fit, &mut warnings);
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
            counted_from_size: counted && fit != usize::MAX && frames > declared,
            warnings,
        })
    }

    /// Drop trailing frames that are the zero padding of the last 512-byte block, when the frame
    /// count came from the data size. `tail` holds the bytes of the last `tail.len() / stride`
    /// frames; `len` is the file length.
    pub fn trim_padding(&mut self, tail: &[u8], len: u64) {
        if !self.counted_from_size || self.stride == 0 {
            return;
        }
        let end = self.data_offset + (self.frames * self.stride) as u64;
        let mut trimmed = 0;
        for frame in tail.rchunks_exact(self.stride) {
            let start = end - ((trimmed + 1) * self.stride) as u64;
            // Padding starts after the last data byte, within the file's last block.
            if start + 512 <= len || frame.iter().any(|&b| b != 0) || trimmed == self.frames {
                break;
            }
            trimmed += 1;
        }
        self.frames -= trimmed;
        if self.frames > 65535 {
            let padding = if trimmed > 0 {
                format!(" ({trimmed} trailing all-zero frames of block padding not counted)")
            } else {
                String::new()
            };
            self.warnings.push(
                mmm::Warning::new(
                    mmm::WarningKind::Guessed,
                    format!(
                        "POINT:FRAMES says 65535 and there is no TRIAL group or POINT:LONG_FRAMES: {} frames counted from the data section's size{padding}",
                        self.frames
                    ),
                )
                .at("POINT:FRAMES"),
            );
        }
    }

    /// How many frames' bytes [`Layout::trim_padding`] needs (the frames in the last block).
    pub fn padding_frames(&self) -> usize {
        if !self.counted_from_size || self.stride == 0 {
            return 0;
        }
        (511 / self.stride + 1).min(self.frames)
    }
}

/// Analog words per frame and their shape.
#[derive(Debug)]
struct Shape {
    words: usize,
    channels: usize,
    samples_per_frame: usize,
    /// Why the header's word 3 was not used, when it was not.
    guessed: Option<String>,
}

/// The analog part of a frame. Header word 3 sets it (BTS and Elite write `ANALOG:USED = 0`
/// with 6 or 18 analog words per frame), unless the data section's size contradicts it and
/// confirms `ANALOG:USED × ANALOG:RATE / POINT:RATE` instead (a vendor file with word 3 = 16 for
/// 16 channels at 7 samples per frame: read with word 3, analog samples become marker
/// coordinates). A layout "fits" when the declared frames fill the data section up to the last
/// block's padding. When the header's layout does not even hold the declared frames and another
/// candidate exists that does not fit either, the layout is unknown: an error naming both.
#[allow(clippy::too_many_arguments)]
fn frame_shape(
    h: &Header,
    p: &Parameters,
    points: usize,
    word: usize,
    declared: usize,
    counted: bool,
    data_bytes: u64,
    base: u64,
) -> Result<Shape, ParseError> {
    let header_words = usize::from(h.analog_words_per_frame);
    let (channels, samples_per_frame) = analog_shape(h, p, header_words);
    let header = Shape {
        words: header_words,
        channels,
        samples_per_frame,
        guessed: None,
    };
    let Some((used, ratio)) = rate_shape(h, p).filter(|&(u, r)| u * r != header_words) else {
        return Ok(header);
    };
    if counted {
        // No independent frame count to check a layout against.
        return Ok(header);
    }
    let need = |words: usize| declared as u128 * ((4 * points + words) * word) as u128;
    let fits = |words: usize| {
        let n = need(words);
        n <= u128::from(data_bytes) && u128::from(data_bytes) - n < 512
    };
    if fits(header_words) {
        return Ok(header);
    }
    let alt = used * ratio;
    let describe = |words: usize| {
        format!(
            "{points} points + {words} analog words ({} bytes a frame)",
            (4 * points + words) * word
        )
    };
    if fits(alt) {
        let why = format!(
            "header word 3 says {header_words} analog words per frame, but the data section ({data_bytes} bytes) holds exactly the {declared} declared frames of {} (ANALOG:USED {used} × ANALOG:RATE/POINT:RATE {ratio}): using that",
            describe(alt)
        );
        return Ok(Shape {
            words: alt,
            channels: used,
            samples_per_frame: ratio,
            guessed: Some(why),
        });
    }
    if need(header_words) <= u128::from(data_bytes) {
        // Holds the declared frames and more (other sections may follow the data).
        return Ok(header);
    }
    Err(ParseError::new(
        Place::Byte(base + 4),
        format!(
            "the data section ({data_bytes} bytes) fits neither frame layout for the {declared} declared frames: {} (header word 3) or {} (ANALOG:USED {used} × ANALOG:RATE/POINT:RATE {ratio}); the file may be truncated or its analog layout is inconsistent",
            describe(header_words),
            describe(alt)
        ),
    ))
}

/// `(ANALOG:USED, ANALOG:RATE / POINT:RATE)` when both are set, USED > 0 and the ratio is a
/// whole number (1000 Hz over 60 Hz is not: such files store 17 samples per frame, word 3 rules).
fn rate_shape(h: &Header, p: &Parameters) -> Option<(usize, usize)> {
    let used = p.get("ANALOG", "USED")?.count_value()?;
    let analog = p.get("ANALOG", "RATE")?.number()?;
    let point = p
        .get("POINT", "RATE")
        .and_then(|r| r.number())
        .filter(|r| r.is_finite() && *r > 0.0)
        .unwrap_or(f64::from(h.frame_rate));
    let whole_used = (1.0..=65535.0).contains(&used) && used.fract() == 0.0;
    if !whole_used || point.is_nan() || point <= 0.0 {
        return None;
    }
    let ratio = analog / point;
    let whole = ratio.round();
    if !(1.0..=65535.0).contains(&whole) || (ratio - whole).abs() > 1e-6 * whole {
        return None;
    }
    let (used, whole) = (used as usize, whole as usize);
    (used * whole <= 65535).then_some((used, whole))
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

/// Channels and samples per frame for `words` analog words (header word 3).
fn analog_shape(h: &Header, p: &Parameters, words: usize) -> (usize, usize) {
    if words == 0 {
        return (0, 0);
    }
    let used = analog_used(p);
    let mut spf = usize::from(h.analog_samples_per_frame);
    if spf == 0 || words % spf != 0 {
        spf = match used {
            Some(u) if u > 0 && words % u == 0 => words / u,
            _ => 1,
        };
    }
    (words / spf, spf)
}

fn analog_used(p: &Parameters) -> Option<usize> {
    p.get("ANALOG", "USED")
        .and_then(|u| u.count_value())
        .map(|u| u as usize)
}

/// `ANALOG:USED` is trusted only when it matches header word 3.
fn analog_used_check(
    p: &Parameters,
    words: usize,
    channels: usize,
    spf: usize,
    warnings: &mut Vec<mmm::Warning>,
) {
    if words == 0 {
        return;
    }
    if let Some(used) = analog_used(p).filter(|&u| u != channels) {
        warnings.push(mmm::Warning::new(mmm::WarningKind::LayoutGuessed, format!(
            "ANALOG:USED = {used} but header word 3 gives {words} analog words per frame = {channels} channels × {spf}"
        )));
    }
}

/// The declared frame count (rules of the C3D spec's "reading the frame count") and whether it
/// is only 65535 with nothing else to go by, so that the data size decides ([`cap_frames`]).
fn declared_frames(h: &Header, p: &Parameters, warnings: &mut Vec<mmm::Warning>) -> (usize, bool) {
    let stored = match p.get("POINT", "FRAMES").and_then(|f| f.count_value()) {
        Some(f) => f as usize,
        None => usize::from(h.last_frame).saturating_sub(usize::from(h.first_frame)) + 1,
    };
    if stored != 65535 {
        return (stored, false);
    }
    let trial = trial_frames(p);
    let long = p
        .get("POINT", "LONG_FRAMES")
        .and_then(|l| l.count_value())
        .map(|l| l as usize);
    match (long, trial) {
        (Some(l), Some(t)) if l != t => {
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::ScaleConflict,
                format!("POINT:LONG_FRAMES {l} ≠ TRIAL frames {t}: using LONG_FRAMES"),
            ));
            (l, false)
        }
        (Some(l), _) => (l, false),
        (None, Some(t)) => (t, false),
        (None, None) => (stored, true),
    }
}

/// The frame count capped by what fits (`fit` frames; `usize::MAX` when a frame has no bytes).
fn cap_frames(
    declared: usize,
    counted: bool,
    fit: usize,
    warnings: &mut Vec<mmm::Warning>,
) -> usize {
    if fit == usize::MAX {
        // No points and no analog: nothing is stored per frame, so keep the count but within the
        // range a 16-bit header can state (a float FRAMES of 1e30 must not size any buffer).
        return declared.min(65535);
    }
    if counted && fit > declared {
        // 65535 and nothing else: whatever the data section holds ([`Layout::trim_padding`]).
        return fit;
    }
    if declared > fit {
        warnings.push(
            mmm::Warning::new(
                mmm::WarningKind::Truncated,
                format!(
                    "holds {fit} of the {declared} frames its header declares; the file may be truncated"
                ),
            )
            .at("POINT:FRAMES"),
        );
        return fit;
    }
    declared
}

/// `TRIAL:ACTUAL_END_FIELD − ACTUAL_START_FIELD + 1`.
pub fn trial_frames(p: &Parameters) -> Option<usize> {
    let (start, end) = (
        trial_field(p, "ACTUAL_START_FIELD")?,
        trial_field(p, "ACTUAL_END_FIELD")?,
    );
    (end >= start).then(|| (end - start + 1) as usize)
}

/// `TRIAL:ACTUAL_START_FIELD`: the capture's number of the first stored frame (Vicon writes it
/// for trials cut from a longer capture; header word 4 holds the same below 65536).
pub fn trial_start_frame(p: &Parameters) -> Option<u64> {
    trial_field(p, "ACTUAL_START_FIELD").filter(|&f| f >= 1)
}

/// A `TRIAL` frame number: a (low, high) pair of u16 words.
fn trial_field(p: &Parameters, name: &str) -> Option<u64> {
    let v = p.get("TRIAL", name)?.unsigned();
    let word = |x: f64| {
        if x.is_finite() {
            x.clamp(0.0, 65535.0) as u64
        } else {
            0
        }
    };
    Some(word(*v.first()?) + 65536 * word(v.get(1).copied().unwrap_or(0.0)))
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
