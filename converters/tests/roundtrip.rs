//! Fixture-only tests (no shared corpus needed): C3D write → read is exact, format detection,
//! `info --json`, the markers CSV, MMM conversion and error reporting.

use mmm_converters::{c3d, capture, Analog, Event, LengthUnit, MarkerMotion, PointKind, Positions};

/// A small synthetic motion: 3 points (two subjects), 5 frames, gaps, 2 analog channels × 2
/// samples per frame, two events.
fn fixture(frames: usize) -> MarkerMotion {
    let labels = vec!["Ann:LASI".to_string(), "Ann:RASI".into(), "Bob:HEAD".into()];
    let mut positions = Vec::new();
    let mut present = Vec::new();
    for f in 0..frames {
        for p in 0..3 {
            positions.push([
                f as f32 * 1.25 + p as f32,
                -(p as f32) * 1000.5,
                1e-3 * f as f32,
            ]);
            present.push((f + p) % 4 != 3);
        }
    }
    MarkerMotion {
        labels,
        kinds: vec![PointKind::Marker; 3],
        rate_hz: 120.0,
        units: LengthUnit::Mm,
        units_stored: Some("mm".into()),
        frames,
        positions: Positions::F32(positions),
        present,
        analog: Analog {
            labels: vec!["Fz".into(), "EMG1".into()],
            units: vec!["N".into(), "V".into()],
            rate_hz: 240.0,
            samples_per_frame: 2,
            values: (0..frames * 4).map(|i| i as f32 * 0.5 - 3.0).collect(),
        },
        events: vec![
            Event {
                label: "Foot Strike".into(),
                context: "Left".into(),
                time_s: 0.5,
                ..Event::default()
            },
            Event {
                label: "Foot Off".into(),
                context: "Right".into(),
                time_s: 1.25,
                ..Event::default()
            },
        ],
        ..MarkerMotion::default()
    }
}

fn round_trip(m: &MarkerMotion) -> c3d::C3d {
    let mut bytes = Vec::new();
    c3d::write(m, &mut bytes).expect("write");
    assert_eq!(bytes.len() % 512, 0);
    c3d::from_bytes(&bytes).expect("read back")
}

#[test]
fn c3d_write_read_is_exact() {
    let m = fixture(5);
    let back = round_trip(&m).markers;
    assert_eq!(back.labels, m.labels);
    assert_eq!(back.frames, m.frames);
    assert_eq!(back.rate_hz, m.rate_hz);
    assert_eq!(back.present, m.present);
    for k in 0..m.present.len() {
        if m.present[k] {
            assert_eq!(back.positions.get(k), m.positions.get(k), "sample {k}");
        }
    }
    assert_eq!(back.analog.labels, m.analog.labels);
    assert_eq!(back.analog.units, m.analog.units);
    assert_eq!(back.analog.values, m.analog.values);
    assert_eq!(back.analog.rate_hz, 240.0);
    assert_eq!(back.events, m.events);
    assert_eq!(back.units_stored.as_deref(), Some("mm"));
}

#[test]
fn c3d_round_trip_beyond_65535_frames_and_255_labels() {
    // > 65535 frames go through POINT:FRAMES float + TRIAL; > 255 labels through LABELS2.
    let mut m = fixture(70_000);
    m.analog = Analog::default();
    let c = round_trip(&m);
    assert_eq!(c.markers.frames, 70_000);
    assert_eq!(c.header.last_frame, 65535);
    assert_eq!(
        mmm_converters::c3d::data::trial_frames(&c.parameters),
        Some(70_000)
    );
    assert_eq!(c.markers.present, m.present);

    let n = 300;
    let wide = MarkerMotion {
        labels: (0..n).map(|i| format!("M{i}")).collect(),
        kinds: vec![PointKind::Marker; n],
        rate_hz: 100.0,
        frames: 2,
        positions: Positions::F32((0..2 * n).map(|i| [i as f32; 3]).collect()),
        present: vec![true; 2 * n],
        ..MarkerMotion::default()
    };
    let back = round_trip(&wide).markers;
    assert_eq!(back.labels, wide.labels);
    assert_eq!(back.positions, wide.positions);
}

#[test]
fn c3d_from_mmm_marker_sensor() {
    let mmm = fixture(4).to_motion_file();
    let names: Vec<_> = mmm.motions.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["Ann", "Bob"]);
    let sensor = mmm
        .motion("Ann")
        .and_then(|m| m.markers())
        .expect("Ann's markers");
    assert_eq!(sensor.labels, ["LASI", "RASI"]);
    let m = MarkerMotion::from_marker_sensor(sensor, Some("Ann"));
    assert_eq!(m.rate_hz, 120.0);
    let back = round_trip(&m).markers;
    assert_eq!(back.labels, ["Ann:LASI", "Ann:RASI"]);
    for f in 0..4 {
        for p in 0..2 {
            assert_eq!(back.position_mm(f, p), sensor.position_mm(f, p));
        }
    }
}

#[test]
fn capture_read_info_csv_and_mmm() {
    let dir = tempdir();
    let path = dir.join("fixture.c3d");
    c3d::write_path(&fixture(3), &path).expect("write");
    let cap = capture::read(&path).expect("read");
    let m = &cap.markers;
    assert_eq!(cap.format, capture::Format::C3d);
    assert_eq!((m.points(), m.frames, m.rate_hz), (3, 3, 120.0));
    assert_eq!(m.units, mmm_converters::LengthUnit::Mm);
    assert_eq!(m.labels[2], "Bob:HEAD");
    assert_eq!(m.kinds[0], mmm_converters::PointKind::Marker);
    assert_eq!((m.analog.channels(), m.analog.rate_hz), (2, 240.0));
    assert_eq!(cap.c3d, Some((c3d::Processor::Intel, c3d::Storage::Float)));
    assert_eq!(m.events[1].label, "Foot Off");
    let mut csv = Vec::new();
    cap.write_markers_csv(&mut csv).expect("csv");
    let csv = String::from_utf8(csv).expect("utf8");
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "frame,time,Ann:LASI_x,Ann:LASI_y,Ann:LASI_z,Ann:RASI_x,Ann:RASI_y,Ann:RASI_z,Bob:HEAD_x,Bob:HEAD_y,Bob:HEAD_z");
    assert_eq!(rows[1], "0,0,0,-0,0,1,-1000.5,0,2,-2001,0");
    // Frame 1: point 2 is missing ((1 + 2) % 4 == 3).
    assert!(rows[2].ends_with(",,,"), "{}", rows[2]);
    assert_eq!(cap.to_motion_file().motions.len(), 2);
    std::fs::remove_dir_all(dir).expect("cleanup");
}

#[test]
fn unknown_and_broken_files_give_typed_errors() {
    let dir = tempdir();
    let unknown = dir.join("markers_without_header.csv");
    std::fs::write(&unknown, "1,2,3\n4,5,6\n").expect("write");
    let e = capture::read(&unknown).expect_err("unknown");
    assert!(
        matches!(e, mmm_converters::CaptureError::UnknownFormat { .. }),
        "{e}"
    );

    let mut bytes = Vec::new();
    c3d::write(&fixture(3), &mut bytes).expect("write");
    let short = dir.join("short.c3d");
    std::fs::write(&short, &bytes[..600]).expect("write");
    let e = capture::read(&short).expect_err("truncated C3D");
    assert!(e.to_string().contains("short.c3d"), "{e}");

    let missing = dir.join("absent.c3d");
    assert!(matches!(
        capture::read(&missing),
        Err(mmm_converters::CaptureError::Io { .. })
    ));
    std::fs::remove_dir_all(dir).expect("cleanup");
}

#[test]
fn leading_zero_bytes_before_the_header_are_skipped() {
    let mut bytes = vec![0u8; 512];
    c3d::write(&fixture(2), &mut bytes).expect("write");
    let c = c3d::from_bytes(&bytes).expect("read");
    assert_eq!(c.leading_zeros, 512);
    assert_eq!(c.markers.labels.len(), 3);
}

fn tempdir() -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "mmm-conv-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::create_dir_all(&d).expect("tempdir");
    d
}

#[test]
fn generic_csv_with_a_column_map() {
    let dir = tempdir();
    let csv = dir.join("wide.csv");
    let map = dir.join("wide.toml");
    std::fs::write(
        &csv,
        "frame;time;hx;hy;hz\n;s;m;m;m\n0;0;1;2;3\n1;0.01;1;;3\n",
    )
    .expect("write");
    std::fs::write(&map, "delimiter = \";\"\nskip_lines = 1\nunits = \"m\"\ntime_column = \"time\"\n[[marker]]\nlabel = \"Head\"\nx = \"hx\"\ny = \"hy\"\nz = 5\n")
        .expect("write");
    let cap = capture::read_with_mapping(&csv, &map, Default::default()).expect("read");
    assert_eq!(cap.format, capture::Format::GenericCsv);
    assert_eq!(
        cap.markers.position_mm(0, 0),
        Some([1000.0, 2000.0, 3000.0])
    );
    assert_eq!(cap.markers.position(1, 0), None);
    assert_eq!(cap.markers.rate_hz, 100.0);
    std::fs::write(
        &map,
        "[[marker]]\nlabel = \"Head\"\nx = \"nope\"\ny = 2\nz = 3\n",
    )
    .expect("write");
    let e = capture::read_with_mapping(&csv, &map, Default::default()).expect_err("unknown column");
    assert!(
        e.to_string().contains("\"nope\" is not in the header"),
        "{e}"
    );
    std::fs::remove_dir_all(dir).expect("cleanup");
}

#[test]
fn integer_file_with_a_nan_scale_has_no_valid_non_finite_samples() {
    // Found by `cargo fuzz run c3d`: header scale NaN (so integer storage) and no POINT:SCALE.
    let mut bytes = Vec::new();
    c3d::write(&fixture(2), &mut bytes).expect("write");
    bytes[12..16].copy_from_slice(&f32::NAN.to_le_bytes()); // header words 7–8
    let Ok(c) = c3d::from_bytes(&bytes) else {
        return;
    };
    let m = &c.markers;
    for f in 0..m.frames {
        for p in 0..m.points() {
            if let Some(v) = m.position(f, p) {
                assert!(
                    v.iter().all(|x| x.is_finite()),
                    "frame {f} point {p}: {v:?}"
                );
            }
        }
    }
    mmm_converters::fuzz::c3d_target(&bytes);
}
