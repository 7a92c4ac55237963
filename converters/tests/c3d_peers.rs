//! Issue 13: our C3D reading against the expectations BTK's and ezc3d's own test suites hard-code
//! for the c3d.org files of the shared corpus.
//!
//! - BTK: `Biomechanical-ToolKit/BTKCore` `Testing/Code/C3DFileReaderTest.h` (tests
//!   `Sample01_Eb015*` and `Sample02_*`). BTK indexes frames, samples and points from 0, as we do.
//! - ezc3d: `pyomeca/ezc3d` `test/test_ezc3d.cpp` (at commit be42b826), tests
//!   `c3dFileIO.comparedIdenticalFilesSample1` and `c3dFileIO.comparedIdenticalFilesSample2`. The
//!   other file tests there (`readViconC3D`, `readQualisysC3D`, `readOptotrakC3D`, `readBtsC3D`,
//!   and `test/python3/test_binder_python.py`) use ezc3d's own files (`Vicon.c3d`, `Qualisys.c3d`,
//!   `Optotrak.c3d`, `BTS.c3d`, `Label2.c3d`, `C3DRotationExample.c3d`), none of which is in the
//!   corpus: no corpus file has their point, frame and analog counts.

use mmm_converters::c3d;
use mmm_converters::c3d::C3d;

fn read(rel: &str) -> Option<c3d::C3d> {
    let p = mmm_testdata::corpus(rel)?;
    Some(c3d::read(&p).unwrap_or_else(|e| panic!("{rel}: {e}")))
}

fn near(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

/// c3d.org sample_01: one trial in six processor/storage variants (BTK `Sample01_Eb015pi` …
/// `Sample01_Eb015vr`: identical expectations for all six).
#[test]
fn sample01_matches_btk() {
    for name in ["pi", "pr", "si", "sr", "vi", "vr"] {
        let Some(c) = read(&format!("c3d/c3d.org/sample_01/Eb015{name}.c3d")) else {
            return;
        };
        let m = &c.markers;
        let what = |s: &str| format!("Eb015{name} {s}");
        assert_eq!(c.header.max_interpolation_gap, 10, "{}", what("gap"));
        assert_eq!(m.rate_hz, 50.0);
        assert_eq!(m.points(), 26);
        assert_eq!(m.analog.rate_hz, 200.0);
        assert_eq!(m.analog.channels(), 16);
        assert_eq!(m.labels[0], "RFT1");
        assert_eq!(m.analog.labels[15], "CH16");
        let p = |f, i| m.position(f, i).expect("valid sample");
        near(p(8, 0)[0], 250.4166, 1e-3, &what("RFT1 x, frame 8"));
        let q = p(16, 17);
        near(q[0], 285.0, 1e-3, &what("point 17 x"));
        near(q[1], 222.4166, 1e-3, &what("point 17 y"));
        near(q[2], 564.4166, 1e-3, &what("point 17 z"));
        let r = m.residuals.as_ref().expect("residuals");
        near(
            f64::from(r[0]),
            1.3333,
            1e-4,
            &what("residual RFT1 frame 0"),
        );
        near(
            f64::from(r[20 * 26 + 14]),
            1.91667,
            1e-4,
            &what("residual point 14 frame 20"),
        );
        let a = &m.analog.values;
        near(f64::from(a[0]), -26.6599, 1e-3, &what("analog 0 sample 0"));
        near(f64::from(a[16]), -25.8, 1e-3, &what("analog 0 sample 1"));
        let ev: Vec<(&str, f64)> = m
            .events
            .iter()
            .map(|e| (e.label.as_str(), e.time_s))
            .collect();
        assert_eq!(ev.len(), 3, "{}", what("events"));
        for ((label, t), (want, at)) in ev.iter().zip([("RIC", 2.72), ("RHS", 5.40), ("RTO", 7.32)])
        {
            assert_eq!(*label, want);
            near(*t, at, 1e-4, &what("event time"));
        }
        let scale = c.layout.scale;
        near(f64::from(scale), 0.08333, 1e-4, &what("point scale"));
    }
}

/// c3d.org sample_02: one trial as PC, DEC and SGI, integer and real (BTK `Sample02_*`).
#[test]
fn sample02_matches_btk() {
    for (name, y) in [
        ("dec_int", 523.8418),
        ("dec_real", 523.8417),
        // BTK `Sample02_pc_int` and `_sgi_int` hard-code y = 523.5606 (the int16 these two
        // files store × scale), DEC_INT and the real files 523.84.
        ("pc_int", 523.5606),
        ("pc_real", 523.8417),
        ("sgi_int", 523.5606),
        ("sgi_real", 523.8417),
    ] {
        let Some(c) = read(&format!("c3d/c3d.org/sample_02/{name}.c3d")) else {
            return;
        };
        let m = &c.markers;
        assert_eq!(m.rate_hz, 50.0, "{name}");
        assert_eq!(m.points(), 36, "{name}");
        assert_eq!(m.frames, 89, "{name}");
        assert_eq!(m.analog.rate_hz, 200.0, "{name}");
        assert_eq!(m.analog.channels(), 16, "{name}");
        assert_eq!(m.analog.values.len(), 89 * 4 * 16, "{name}");
        assert_eq!(m.labels[3], "RSK1", "{name}");
        let p = m.position(16, 3).expect("valid");
        near(p[0], 384.0944, 1e-3, name);
        near(p[1], y, 1e-3, name);
        near(p[2], 311.2683, 1e-3, name);
        assert_eq!(m.analog.labels[2], "FZ1", "{name}");
        near(f64::from(m.analog.values[15 * 16 + 2]), 8.928, 1e-3, name);
        near(f64::from(m.analog.values[39 * 16 + 2]), 5.952, 1e-3, name);
    }
}

/// c3d.org sample_13 (Phoenix; BTK `Sample13_Dance`, `Sample13_golfswing`): BTK reads the frames
/// the data holds, one fewer than POINT:FRAMES; so do we, with a `Truncated` warning.
#[test]
fn sample13_matches_btk() {
    for (name, rate, points, frames) in [("Dance", 65.05, 40, 499), ("golfswing", 107.53, 29, 514)]
    {
        let Some(c) = read(&format!("c3d/c3d.org/sample_13/{name}.c3d")) else {
            return;
        };
        let m = &c.markers;
        near(m.rate_hz, rate, 0.01, name);
        assert_eq!(m.points(), points, "{name}");
        assert_eq!(m.frames, frames, "{name}");
        assert_eq!(m.analog.channels(), 8, "{name}");
        near(m.analog.rate_hz, rate, 0.01, name);
        assert_eq!(m.analog.values.len(), frames * 8, "{name}");
        assert!(c
            .markers
            .warnings
            .iter()
            .any(|w| w.kind == mmm::WarningKind::Truncated));
    }
}

/// gtest's `EXPECT_FLOAT_EQ`, which ezc3d's comparisons use: both values as `f32`, at most 4 units
/// in the last place apart (NaN equals nothing).
fn float_eq(a: f64, b: f64) -> bool {
    fn biased(x: f32) -> u32 {
        let bits = x.to_bits();
        if bits & 0x8000_0000 != 0 {
            (!bits).wrapping_add(1)
        } else {
            bits | 0x8000_0000
        }
    }
    let (a, b) = (a as f32, b as f32);
    if a.is_nan() || b.is_nan() {
        return false;
    }
    biased(a).abs_diff(biased(b)) <= 4
}

fn read_all(dir: &str, names: &[&str]) -> Option<Vec<C3d>> {
    names
        .iter()
        .map(|n| read(&format!("c3d/c3d.org/{dir}/{n}.c3d")))
        .collect()
}

/// ezc3d `compareHeader`: frame count, rate, first and last frame, points, analog channels,
/// samples per frame and analog words per frame, and each header event's time and label (ezc3d
/// also compares the events' display flags, which our header does not keep). ezc3d counts frames
/// from 0 (`firstFrame` = header word 4 − 1); we keep the words as stored, so equality is the same.
/// Our decoded motion is compared alongside: frames, rates, counts, and the converted events.
fn compare_header(a: &C3d, b: &C3d, what: &str) {
    let (ha, hb) = (&a.header, &b.header);
    assert_eq!(ha.first_frame, hb.first_frame, "{what}: first frame");
    assert_eq!(ha.last_frame, hb.last_frame, "{what}: last frame");
    assert_eq!(a.markers.frames, b.markers.frames, "{what}: frames");
    assert!(
        float_eq(ha.frame_rate.into(), hb.frame_rate.into()),
        "{what}: header rate"
    );
    assert!(
        float_eq(a.markers.rate_hz, b.markers.rate_hz),
        "{what}: rate"
    );
    assert_eq!(ha.points, hb.points, "{what}: header points");
    assert_eq!(a.markers.points(), b.markers.points(), "{what}: points");
    assert_eq!(
        ha.analog_words_per_frame, hb.analog_words_per_frame,
        "{what}: analog measurements per frame"
    );
    assert_eq!(
        ha.analog_samples_per_frame, hb.analog_samples_per_frame,
        "{what}: analog samples per frame"
    );
    assert_eq!(
        a.markers.analog.channels(),
        b.markers.analog.channels(),
        "{what}: analog channels"
    );
    assert!(
        float_eq(a.markers.analog.rate_hz, b.markers.analog.rate_hz),
        "{what}: analog rate"
    );
    compare_events(&ha.events, &hb.events, &format!("{what}: header events"));
    compare_events(
        &a.markers.events,
        &b.markers.events,
        &format!("{what}: events"),
    );
}

fn compare_events(
    a: &[mmm_converters::marker::Event],
    b: &[mmm_converters::marker::Event],
    what: &str,
) {
    assert_eq!(a.len(), b.len(), "{what}: count");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.label, y.label, "{what} {i}: label");
        assert!(
            float_eq(x.time_s, y.time_s),
            "{what} {i}: time {} vs {}",
            x.time_s,
            y.time_s
        );
    }
}

/// ezc3d `compareData` with `skipResidual` (as both sample tests call it): where the first file's
/// sample is invalid the second's is too; elsewhere x, y and z are `EXPECT_FLOAT_EQ`; every
/// analog sample of every channel likewise. Returns the coordinates that differ,
/// `(frame, point, axis)` with the first file's value and the second's minus it, for the one pair
/// whose data ezc3d says differ (`compare_data` asserts none for the others).
fn data_differences(a: &C3d, b: &C3d, what: &str) -> Vec<(usize, usize, usize, f64, f64)> {
    let (ma, mb) = (&a.markers, &b.markers);
    assert_eq!(ma.frames, mb.frames, "{what}: frames");
    assert_eq!(ma.points(), mb.points(), "{what}: points");
    let mut differ = Vec::new();
    for f in 0..ma.frames {
        for p in 0..ma.points() {
            match (ma.position(f, p), mb.position(f, p)) {
                (None, None) => {}
                (Some(x), Some(y)) => {
                    for k in 0..3 {
                        if !float_eq(x[k], y[k]) {
                            differ.push((f, p, k, x[k], y[k] - x[k]));
                        }
                    }
                }
                (x, y) => panic!("{what}: frame {f} point {p}: {x:?} vs {y:?}"),
            }
        }
    }
    let (va, vb) = (&ma.analog.values, &mb.analog.values);
    assert_eq!(va.len(), vb.len(), "{what}: analog samples");
    for (i, (x, y)) in va.iter().zip(vb).enumerate() {
        assert!(
            float_eq((*x).into(), (*y).into()),
            "{what}: analog value {i}: {x} vs {y}"
        );
    }
    differ
}

fn compare_data(a: &C3d, b: &C3d, what: &str) {
    let differ = data_differences(a, b, what);
    assert!(
        differ.is_empty(),
        "{what}: {} coordinates differ, first {:?}",
        differ.len(),
        differ.first()
    );
}

/// The reference file of a comparison is not empty: what ezc3d compares is there to compare
/// (values read from the bytes with a short script, not ezc3d's).
fn assert_reference(c: &C3d, frames: usize, points: usize, events: usize, invalid: usize) {
    let m = &c.markers;
    assert_eq!(m.frames, frames);
    assert_eq!(m.points(), points);
    assert_eq!(m.analog.channels(), 16);
    assert_eq!(c.header.analog_samples_per_frame, 4);
    assert_eq!(m.analog.values.len(), frames * 4 * 16);
    assert_eq!(c.header.events.len(), events);
    assert_eq!(m.present.iter().filter(|v| !**v).count(), invalid);
}

/// ezc3d `c3dFileIO.comparedIdenticalFilesSample1`: Eb015pi, Eb015vr and Eb015vi have the header
/// and the data of Eb015pr. ezc3d also expects `Eb015dr.c3d` and `Eb015di.c3d` ("MIPS float /
/// integer format") to throw; the c3d.org sample has no files of those names (its readme lists
/// pi, pr, si, sr, vi, vr: the throw is the missing file's). Its MIPS variants are Eb015sr and
/// Eb015si: the bytes are valid big-endian C3D (processor 86) with the same header and data as
/// Eb015pr, so we compare them too.
#[test]
fn sample01_matches_ezc3d() {
    let Some(c) = read_all(
        "sample_01",
        &[
            "Eb015pr", "Eb015pi", "Eb015vr", "Eb015vi", "Eb015sr", "Eb015si",
        ],
    ) else {
        return;
    };
    let pr = &c[0];
    assert_reference(pr, 450, 26, 3, 226);
    for (other, name) in c[1..]
        .iter()
        .zip(["Eb015pi", "Eb015vr", "Eb015vi", "Eb015sr", "Eb015si"])
    {
        let what = format!("Eb015pr vs {name}");
        compare_header(pr, other, &what);
        compare_data(pr, other, &what);
    }
}

/// ezc3d `c3dFileIO.comparedIdenticalFilesSample2`: pc_int and dec_real have the header of
/// pc_real, dec_real and dec_int its data. ezc3d leaves out two pairs, which the bytes explain:
/// - pc_real vs dec_int headers ("Header is actually different"): dec_int's header lists 8
///   events, the others 9 (no `EOF` at 1.76 s); the rest of the header is the same.
/// - pc_real vs pc_int data ("Data are actually slightly different"): pc_real stores, e.g.,
///   RTH2 z in frame 2 as 2043.9999 × scale and RPV3 y in frame 5 as −245.99999 × scale;
///   dec_int rounds them to 2044 and −246, pc_int (and sgi_int) truncate them to 2043 and −245.
///   So 59 coordinates of pc_int lie one scale step (0.2812) nearer zero than pc_real's.
///
/// ezc3d expects sgi_real and sgi_int ("MIPS float / integer format") to throw: its reader then
/// had no MIPS support. The bytes are valid big-endian C3D (processor 86): sgi_real holds
/// pc_real's header and data, sgi_int pc_int's, and so we assert.
#[test]
fn sample02_matches_ezc3d() {
    let names = [
        "pc_real", "pc_int", "dec_real", "dec_int", "sgi_real", "sgi_int",
    ];
    let Some(c) = read_all("sample_02", &names) else {
        return;
    };
    let [pr, pi, vr, vi, sr, si] = [&c[0], &c[1], &c[2], &c[3], &c[4], &c[5]];
    assert_reference(pr, 89, 36, 9, 228);
    compare_header(pr, pi, "pc_real vs pc_int");
    compare_header(pr, vr, "pc_real vs dec_real");
    compare_data(pr, vr, "pc_real vs dec_real");
    compare_data(pr, vi, "pc_real vs dec_int");

    // The header ezc3d does not compare: all but the ninth event.
    let mut vi_9 = vi.clone();
    assert_eq!(vi.header.events.len(), 8);
    let eof = pr.header.events[8].clone();
    assert_eq!(eof.label, "EOF");
    near(eof.time_s, 1.76, 1e-6, "EOF time");
    vi_9.header.events.push(eof.clone());
    vi_9.markers.events.push(eof);
    compare_header(pr, &vi_9, "pc_real vs dec_int (with pc_real's EOF event)");

    // The data ezc3d does not compare: 59 coordinates one integer step nearer zero.
    let differ = data_differences(pr, pi, "pc_real vs pc_int");
    assert_eq!(differ.len(), 59, "pc_int coordinates off pc_real");
    let step = f64::from(pi.header.scale);
    near(step, 0.28118, 1e-5, "pc_int scale");
    for (f, p, k, x, d) in &differ {
        // Nearer zero by one step: the difference has the opposite sign of pc_real's value.
        near(
            *d,
            -step * x.signum(),
            1e-3,
            &format!("pc_int frame {f} point {p} axis {k}"),
        );
    }
    let (f, p, k, _, _) = differ[0];
    assert_eq!(
        (f, p, k),
        (2, 7, 2),
        "first differing coordinate: RTH2 z, frame 2"
    );
    assert_eq!(pr.markers.labels[7], "RTH2");

    // The MIPS files ezc3d expected to fail on.
    compare_header(pr, sr, "pc_real vs sgi_real");
    compare_data(pr, sr, "pc_real vs sgi_real");
    compare_header(pr, si, "pc_real vs sgi_int");
    compare_data(pi, si, "pc_int vs sgi_int");
}
