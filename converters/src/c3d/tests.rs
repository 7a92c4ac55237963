//! Issue 19: parameters that would turn into wrong data (rate, scale, point count, units, labels)
//! on files written by our writer and then patched in memory.

use super::*;
use crate::marker::Positions;

/// Two points, three frames, written by our writer (float storage, POINT group id 1).
fn file() -> Vec<u8> {
    let m = MarkerMotion {
        labels: vec!["A".into(), "B".into()],
        kinds: vec![PointKind::Marker; 2],
        rate_hz: 100.0,
        units_stored: Some("mm".into()),
        frames: 3,
        positions: Positions::F32(vec![[1.0, 2.0, 3.0]; 6]),
        present: vec![true; 6],
        ..MarkerMotion::default()
    };
    let mut bytes = Vec::new();
    write::write(&m, &mut bytes).expect("write");
    bytes
}

/// Byte offset of the data of POINT parameter `name` (after type and dimension bytes).
fn data_of(bytes: &[u8], name: &str) -> usize {
    let key: Vec<u8> = [&[name.len() as u8, 1], name.as_bytes()].concat();
    let at = bytes
        .windows(key.len())
        .position(|w| w == key.as_slice())
        .expect(name);
    let dims = bytes[at + key.len() + 3] as usize;
    at + key.len() + 4 + dims
}

fn set_f32(bytes: &mut [u8], name: &str, v: f32) {
    let at = data_of(bytes, name);
    bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// The header's frame rate (word 11).
fn set_header_rate(bytes: &mut [u8], v: f32) {
    bytes[20..24].copy_from_slice(&v.to_le_bytes());
}

fn parameter_error(bytes: &[u8], name: &str) -> ParseError {
    let err = from_bytes(bytes).expect_err(name);
    assert_eq!(
        err.at,
        Place::Parameter {
            group: "POINT".into(),
            name: name.into()
        },
        "{err}"
    );
    err
}

#[test]
fn a_bad_point_rate_falls_back_to_the_header_or_is_an_error() {
    for bad in [0.0, -50.0, f32::NAN, f32::INFINITY] {
        let mut bytes = file();
        set_f32(&mut bytes, "RATE", bad);
        let c = from_bytes(&bytes).expect("header rate stands in");
        assert_eq!(c.markers.rate_hz, 100.0);
        assert_eq!(c.markers.warnings.len(), 1, "{:?}", c.markers.warnings);
        set_header_rate(&mut bytes, 0.0);
        parameter_error(&bytes, "RATE");
    }
}

#[test]
fn a_scale_that_is_not_finite_is_an_error() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut bytes = file();
        set_f32(&mut bytes, "SCALE", bad);
        parameter_error(&bytes, "SCALE");
    }
}

#[test]
fn a_zero_scale_for_integer_data_is_an_error() {
    let mut bytes = file();
    set_f32(&mut bytes, "SCALE", 0.0);
    // Header word 7 (scale) 0 and positive storage would be integers: every coordinate 0.
    bytes[12..16].copy_from_slice(&0.0f32.to_le_bytes());
    parameter_error(&bytes, "SCALE");
}

/// Replace the int16 POINT:USED by a float one (two bytes longer; the section has room).
fn float_used(v: f32) -> Vec<u8> {
    let mut bytes = file();
    let at = data_of(&bytes, "USED");
    bytes[at - 2] = 4; // data type: float
    bytes[at - 4..at - 2].copy_from_slice(&9i16.to_le_bytes()); // offset to the next record
    bytes.splice(at..at + 2, v.to_le_bytes());
    let data_start = usize::from(u16::from_le_bytes([bytes[16], bytes[17]]));
    bytes.drain((data_start - 1) * 512 - 2..(data_start - 1) * 512);
    bytes
}

#[test]
fn point_used_stored_as_a_float_is_read_or_refused() {
    let c = from_bytes(&float_used(2.0)).expect("a whole float");
    assert_eq!(c.markers.points(), 2);
    assert_eq!(c.markers.position_mm(2, 1), Some([1.0, 2.0, 3.0]));
    for bad in [2.5, -1.0, f32::NAN, 1e30] {
        let err = parameter_error(&float_used(bad), "USED");
        assert!(err.what.contains("point count"), "{err}");
    }
}

#[test]
fn an_unknown_unit_is_an_error_naming_it() {
    let mut bytes = file();
    let at = data_of(&bytes, "UNITS");
    // The writer stores "mm" as a 2-character string: make it "ft" (not a unit we read as such).
    bytes[at..at + 2].copy_from_slice(b"fu");
    let err = parameter_error(&bytes, "UNITS");
    assert!(
        err.what.contains("`fu`") && err.what.contains("mm, cm, m, in"),
        "{err}"
    );
}

#[test]
fn missing_labels_get_position_names_and_a_warning() {
    let mut bytes = file();
    let at = data_of(&bytes, "LABELS");
    bytes[at] = b' '; // "A" → blank
    let c = from_bytes(&bytes).expect("reads");
    assert_eq!(c.markers.labels, ["M001", "B"]);
    assert_eq!(c.markers.warnings.len(), 1);
    let mut labels = vec!["".to_string(), "M001".into(), "".into()];
    let mut warnings = Vec::new();
    name_unlabelled(&mut labels, &mut warnings);
    assert_eq!(labels, ["M001#2", "M001", "M003"]);
}

/// A zero-length char parameter with huge dimensions (found by the fuzz smoke run: the product
/// of its dimensions overflowed) stands for a bounded number of blank strings.
#[test]
fn blank_strings_of_huge_dimensions_are_bounded() {
    let mut p = label_parameter();
    p.dims = vec![0, 255, 255, 255, 255, 255, 255];
    assert_eq!(p.strings().len(), 65535);
    p.dims = vec![0, 3];
    assert_eq!(p.strings(), ["", "", ""]);
}

fn label_parameter() -> parameters::Parameter {
    let bytes = file();
    let c = from_bytes(&bytes).expect("reads");
    c.parameters.get("POINT", "LABELS").expect("labels").clone()
}
