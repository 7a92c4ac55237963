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

// Issue 13: frame layouts the data section's size confirms, block padding, truncation.

/// `points` markers over `frames` frames at `rate` Hz, `channels` analog channels at
/// `spf` samples per frame; every coordinate and sample distinct.
fn motion_with_analog(
    points: usize,
    frames: usize,
    rate: f64,
    channels: usize,
    spf: usize,
) -> MarkerMotion {
    let positions = (0..frames * points)
        .map(|k| [k as f32, 1000.0 + k as f32, -(k as f32)])
        .collect();
    MarkerMotion {
        labels: (0..points).map(|i| format!("P{i}")).collect(),
        kinds: vec![PointKind::Marker; points],
        rate_hz: rate,
        units_stored: Some("mm".into()),
        frames,
        positions: Positions::F32(positions),
        present: vec![true; frames * points],
        analog: Analog {
            labels: (0..channels).map(|c| format!("A{c}")).collect(),
            units: vec!["V".into(); channels],
            rate_hz: rate * spf as f64,
            samples_per_frame: spf,
            values: (0..frames * channels * spf)
                .map(|i| 5000.0 + i as f32)
                .collect(),
        },
        ..MarkerMotion::default()
    }
}

fn bytes_of(m: &MarkerMotion) -> Vec<u8> {
    let mut bytes = Vec::new();
    write::write(m, &mut bytes).expect("write");
    bytes
}

fn set_word(bytes: &mut [u8], word: usize, v: u16) {
    bytes[2 * (word - 1)..2 * word].copy_from_slice(&v.to_le_bytes());
}

fn kinds(w: &[mmm::Warning]) -> Vec<mmm::WarningKind> {
    w.iter().map(|w| w.kind).collect()
}

fn all_warnings(c: &C3d) -> Vec<mmm::Warning> {
    c.markers.warnings.clone()
}

/// The vendor file of issue 13: float, 8 points, 140 Hz, 16 channels at 980 Hz, header word 3 =
/// 16 although each frame holds 16 × 7 = 112 analog words.
fn vendor_file(frames: usize) -> (MarkerMotion, Vec<u8>) {
    let m = motion_with_analog(8, frames, 140.0, 16, 7);
    let mut bytes = bytes_of(&m);
    assert_eq!(u16::from_le_bytes([bytes[4], bytes[5]]), 112);
    set_word(&mut bytes, 3, 16);
    set_word(&mut bytes, 10, 1);
    (m, bytes)
}

#[test]
fn a_header_analog_count_the_data_contradicts_is_replaced_by_the_one_it_confirms() {
    let (m, bytes) = vendor_file(840);
    let c = from_bytes(&bytes).expect("reads");
    assert_eq!(c.markers.frames, 840);
    assert_eq!(c.layout.analog_words, 112);
    assert_eq!(c.layout.channels, 16);
    assert_eq!(c.layout.samples_per_frame, 7);
    assert_eq!(
        c.markers.positions, m.positions,
        "the markers the bytes hold"
    );
    assert_eq!(c.markers.analog.values, m.analog.values);
    assert_eq!(
        kinds(&all_warnings(&c)),
        [mmm::WarningKind::LayoutGuessed],
        "{:?}",
        all_warnings(&c)
    );
}

#[test]
fn header_word_3_stays_where_the_data_confirms_it() {
    // 1000 Hz analog over 60 Hz points: 17 samples per frame (not a whole ratio).
    let mut m = motion_with_analog(3, 50, 60.0, 2, 17);
    m.analog.rate_hz = 1000.0;
    let c = from_bytes(&bytes_of(&m)).expect("reads");
    assert_eq!(
        (c.layout.analog_words, c.layout.samples_per_frame),
        (34, 17)
    );
    assert_eq!(c.markers.positions, m.positions);
    assert!(all_warnings(&c).is_empty(), "{:?}", all_warnings(&c));
    // A whole ratio that agrees with word 3: nothing to say either.
    let m = motion_with_analog(3, 50, 100.0, 4, 10);
    let c = from_bytes(&bytes_of(&m)).expect("reads");
    assert_eq!(c.markers.positions, m.positions);
    assert!(all_warnings(&c).is_empty(), "{:?}", all_warnings(&c));
}

#[test]
fn a_layout_no_candidate_fits_is_an_error_naming_the_candidates() {
    let (_, mut bytes) = vendor_file(40);
    let data_start = usize::from(u16::from_le_bytes([bytes[16], bytes[17]]));
    // Neither 40 frames of 192 bytes (word 3) nor of 576 bytes (USED × ratio).
    bytes.truncate((data_start - 1) * 512 + 40 * 192 - 100);
    let err = from_bytes(&bytes).expect_err("no layout fits");
    assert_eq!(err.at, Place::Byte(4), "{err}");
    assert!(
        err.what.contains("16 analog words") && err.what.contains("112 analog words"),
        "{err}"
    );
}

#[test]
fn frames_counted_from_the_data_size_leave_out_the_block_padding() {
    let m = motion_with_analog(1, 70_000, 100.0, 0, 0);
    let mut bytes = bytes_of(&m);
    // POINT:FRAMES 65535 and no TRIAL group (renamed): only the data size gives the count.
    set_f32(&mut bytes, "FRAMES", 65535.0);
    let at = bytes
        .windows(5)
        .position(|w| w == b"TRIAL")
        .expect("TRIAL group");
    bytes[at + 4] = b'X';
    // 70000 × 16 bytes end 256 bytes into a block: 16 frames of zero padding follow.
    assert_eq!((70_000 * 16) % 512, 256);
    let c = from_bytes(&bytes).expect("reads");
    assert_eq!(c.markers.frames, 70_000);
    assert_eq!(c.markers.position(69_999, 0), m.position(69_999, 0));
    assert_eq!(
        kinds(&all_warnings(&c)),
        [mmm::WarningKind::Guessed],
        "{:?}",
        all_warnings(&c)
    );
    // With the TRIAL group the count is TRIAL's, without a warning.
    let c = from_bytes(&bytes_of(&m)).expect("reads");
    assert_eq!(c.markers.frames, 70_000);
    assert!(all_warnings(&c).is_empty(), "{:?}", all_warnings(&c));
}

#[test]
fn a_cut_file_reads_its_whole_frames_with_a_truncated_warning() {
    let m = motion_with_analog(2, 300, 100.0, 3, 2);
    let bytes = bytes_of(&m);
    let data = (usize::from(u16::from_le_bytes([bytes[16], bytes[17]])) - 1) * 512;
    let stride = (2 * 4 + 6) * 4;
    let cuts = [
        bytes.len() * 37 / 100,
        data + 107 * stride,      // on a frame boundary
        data + 107 * stride + 5,  // inside frame 107: dropped, not read
        data + 1,                 // one byte of data: no frame
        data + 299 * stride + 55, // inside the last frame
    ];
    for cut in cuts {
        let c = from_bytes(&bytes[..cut]).expect("reads");
        let held = (cut - data) / stride;
        assert_eq!(c.markers.frames, held, "cut at {cut}");
        if held > 0 {
            assert_eq!(c.markers.position(held - 1, 1), m.position(held - 1, 1));
        }
        assert_eq!(
            kinds(&all_warnings(&c)),
            [mmm::WarningKind::Truncated],
            "cut at {cut}: {:?}",
            all_warnings(&c)
        );
    }
    // Cut inside the parameter section: an error at a byte offset.
    let err = from_bytes(&bytes[..700]).expect_err("no parameters");
    assert!(matches!(err.at, Place::Byte(_)), "{err}");
}

/// Two events in the `EVENT` group (Left 0.5 s, Right 0.25 s).
fn events_file() -> C3d {
    let mut m = motion_with_analog(1, 100, 100.0, 0, 0);
    m.events = vec![
        Event {
            label: "Foot Strike".into(),
            context: "Left".into(),
            time_s: 0.5,
            ..Event::default()
        },
        Event {
            label: "Foot Off".into(),
            context: "Right".into(),
            time_s: 0.25,
            ..Event::default()
        },
    ];
    let mut bytes = bytes_of(&m);
    // The same events in the header (4-character labels), 0.004 s off (< half a frame), and
    // one only the header has.
    set_word(&mut bytes, 151, 3);
    for (i, (t, label)) in [(0.504f32, b"Foot"), (0.25, b"Foot"), (0.9, b"Stop")]
        .iter()
        .enumerate()
    {
        bytes[304 + 4 * i..308 + 4 * i].copy_from_slice(&t.to_le_bytes());
        bytes[396 + 4 * i..400 + 4 * i].copy_from_slice(*label);
    }
    from_bytes(&bytes).expect("reads")
}

#[test]
fn header_and_group_events_are_listed_once_in_time_order_with_their_context() {
    let c = events_file();
    let ev: Vec<(&str, &str, f64)> = c
        .markers
        .events
        .iter()
        .map(|e| (e.label.as_str(), e.context.as_str(), e.time_s))
        .collect();
    assert_eq!(
        ev,
        [
            ("Foot Off", "Right", 0.25),
            ("Foot Strike", "Left", 0.5),
            // The decimal the f32 was written as, not 0.8999999761581421.
            ("Stop", "", 0.9)
        ]
    );
}

#[test]
fn a_non_standard_events_group_is_read_when_there_is_no_event_group() {
    let mut c = events_file();
    for g in &mut c.parameters.groups {
        if g.name == "EVENT" {
            g.name = "EVENTS".into();
        }
    }
    let mut h = c.header.clone();
    h.events.clear();
    let ev = events(&h, &c.parameters, 100.0);
    let labels: Vec<&str> = ev.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(labels, ["Foot Off", "Foot Strike"]);
    assert_eq!(ev[1].time_s, 0.5);
}

#[test]
fn subject_height_and_mass_come_from_the_parameters() {
    let c = from_bytes(&file()).expect("reads");
    assert_eq!(
        (c.markers.subject_height_m, c.markers.subject_mass_kg),
        (None, None)
    );
    let with = |group: &str, values: &[(&str, f32)]| {
        let mut p = c.parameters.clone();
        p.groups.push(Group {
            id: 50,
            name: group.into(),
            description: String::new(),
            locked: false,
        });
        for &(name, v) in values {
            let mut q = p.params[0].clone();
            q.group_id = 50;
            q.name = name.into();
            q.data_type = DataType::Float;
            q.dims = vec![];
            q.data = v.to_le_bytes().to_vec();
            p.params.push(q);
        }
        (subject_height_m(&p), subject_mass_kg(&p))
    };
    // Vicon: PROCESSING:Height in mm (the PiG walk: 1505 mm, 47.5 kg).
    let (h, kg) = with("PROCESSING", &[("HEIGHT", 1505.0), ("BODYMASS", 47.5)]);
    assert!((h.expect("height") - 1.505).abs() < 1e-9, "{h:?}");
    assert_eq!(kg, Some(47.5));
    let (h, kg) = with("SUBJECTS", &[("HEIGHT", 1.8), ("MASS", 80.0)]);
    assert!((h.expect("height") - 1.8).abs() < 1e-6, "{h:?}");
    assert_eq!(kg, Some(80.0));
    // Blank (0) or implausible values are not the subject's.
    assert_eq!(
        with("PROCESSING", &[("HEIGHT", 0.0), ("BODYMASS", 0.0)]),
        (None, None)
    );
}

/// A trial cut from a longer capture (Vicon's `TRIAL:ACTUAL_START_FIELD` 148): its first frame
/// and its events (subject, icon) survive our writer, and the MMM motion made of it carries them
/// in its time base with the capture's start stated.
#[test]
fn a_trial_keeps_its_start_frame_and_events_through_c3d_and_mmm() {
    let mut m = motion_with_analog(1, 10, 100.0, 0, 0);
    m.first_frame = Some(148);
    m.events = vec![Event {
        label: "Foot Strike".into(),
        context: "Right".into(),
        time_s: 1.53,
        subject: "BELT_C".into(),
        icon_id: Some(1),
    }];
    let c = from_bytes(&bytes_of(&m)).expect("reads");
    assert_eq!(c.markers.first_frame, Some(148));
    assert_eq!(c.markers.events, m.events);
    assert!(c.markers.warnings.is_empty(), "{:?}", c.markers.warnings);
    assert_eq!(c.markers.time_offset_s(), 1.47);

    let file = c.markers.to_motion_file();
    let events = file.motions[0].events().expect("an Events sensor");
    assert_eq!(
        (events.first_frame, events.time_offset_s),
        (Some(148), 1.47)
    );
    assert_eq!(events.events[0].time_s, 0.06);
    assert_eq!(events.events[0].subject, "BELT_C");
    let mut xml = Vec::new();
    mmm::xml::write(&file, &mut xml, mmm::Format::V2).expect("writes");
    let again = mmm::xml::from_bytes(&xml).expect("reads back");
    assert_eq!(again.motions[0].events(), Some(events));
}

/// A trial of more than 65535 frames that starts late: the header words cannot hold its span,
/// TRIAL does, and the frames and the start read back.
#[test]
fn a_long_trial_that_starts_late_reads_back_whole() {
    let mut m = motion_with_analog(1, 70_000, 100.0, 0, 0);
    m.first_frame = Some(2000);
    let c = from_bytes(&bytes_of(&m)).expect("reads");
    assert_eq!(
        (c.markers.frames, c.markers.first_frame),
        (70_000, Some(2000))
    );
    assert!(c.markers.warnings.is_empty(), "{:?}", c.markers.warnings);
}
