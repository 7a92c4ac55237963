//! The 512-byte C3D header block.

use super::processor::Processor;
use crate::error::{ParseError, Place};
use crate::marker::Event;

/// Header word 150 holds this key when event labels are 4 characters long.
pub const EVENT_LABEL_KEY: u16 = 0x3039;

/// The header block, decoded with the file's processor type. Word numbers are the spec's (1-based).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Header {
    /// Byte 1: the block (1-based) where the parameter section starts.
    pub parameter_block: u8,
    /// Word 2: 3D points per frame.
    pub points: u16,
    /// Word 3: analog words per frame (channels × samples per frame); sets the frame stride.
    pub analog_words_per_frame: u16,
    /// Words 4, 5: first and last frame, 1-based as stored.
    pub first_frame: u16,
    /// Word 5: the last frame, 1-based as stored.
    pub last_frame: u16,
    /// Word 6.
    pub max_interpolation_gap: u16,
    /// Words 7–8: POINT:SCALE; negative means float storage.
    pub scale: f32,
    /// Word 9: the block (1-based) where the data section starts.
    pub data_start_block: u16,
    /// Word 10: analog samples per channel per point frame.
    pub analog_samples_per_frame: u16,
    /// Words 11–12: point frame rate, Hz.
    pub frame_rate: f32,
    /// Words 150–234: up to 18 events (time in s, label, display flag in `context` as "on"/"off" is
    /// not kept: the spec pages contradict each other).
    pub events: Vec<Event>,
}

impl Header {
    /// Decode a header block (`b` must hold at least 512 bytes).
    pub fn parse(b: &[u8], proc: Processor) -> Result<Header, ParseError> {
        if b.len() < 512 {
            return Err(ParseError::new(
                Place::File,
                format!("{} bytes: too short for the C3D header", b.len()),
            ));
        }
        let w = |n: usize| proc.u16([b[2 * (n - 1)], b[2 * (n - 1) + 1]]);
        let f = |n: usize| {
            let i = 2 * (n - 1);
            proc.f32([b[i], b[i + 1], b[i + 2], b[i + 3]])
        };
        Ok(Header {
            parameter_block: b[0],
            points: w(2),
            analog_words_per_frame: w(3),
            first_frame: w(4),
            last_frame: w(5),
            max_interpolation_gap: w(6),
            scale: f(7),
            data_start_block: w(9),
            analog_samples_per_frame: w(10),
            frame_rate: f(11),
            events: header_events(b, proc),
        })
    }

    /// True when points are stored as floats (negative scale).
    pub fn is_float(&self) -> bool {
        self.scale < 0.0
    }
}

/// The header's event block: count at word 151, times from word 153, labels from word 199.
fn header_events(b: &[u8], proc: Processor) -> Vec<Event> {
    let count = usize::from(proc.u16([b[300], b[301]])).min(18);
    let long_labels = proc.u16([b[298], b[299]]) == EVENT_LABEL_KEY;
    let width = if long_labels { 4 } else { 2 };
    (0..count)
        .map(|i| {
            let t = 304 + 4 * i;
            let l = 396 + 4 * i;
            Event {
                label: String::from_utf8_lossy(&b[l..l + width])
                    .trim_end_matches([' ', '\0'])
                    .to_string(),
                context: String::new(),
                time_s: f64::from(proc.f32([b[t], b[t + 1], b[t + 2], b[t + 3]])),
                ..Event::default()
            }
        })
        .collect()
}
