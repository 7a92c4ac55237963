//! Issue 13: our C3D reading against the expectations BTK's own test suite hard-codes for the
//! c3d.org files of the shared corpus. Source of every expectation:
//! `Biomechanical-ToolKit/BTKCore` `Testing/Code/C3DFileReaderTest.h` (tests `Sample01_Eb015*`
//! and `Sample02_*`). BTK indexes frames, samples and points from 0, as we do.

use mmm_converters::c3d;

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
