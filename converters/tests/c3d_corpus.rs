//! Every C3D of the shared corpus against its oracle JSON (conventions: shared/oracle/README.md).
//!
//! Checked: points, frames, rate, labels, units, analog channel count and labels, per point the
//! number of valid samples and per-axis mean/min/max, frames 0 / middle / last with residuals.
//! Tolerance 1e-3 in file units (integer files: the oracle multiplied int16 × scale in float32).
//!
//! Oracle defects, and why they do not show here: the oracle never uses ezc3d's residuals (wrong
//! byte for integer files, garbage for float ones) but recomputes them from the 4th word as the
//! spec says, which is what this reader does; MIPS files and the BTS/Elite files that ezc3d
//! mis-strides (`ANALOG:USED = 0`, header word 3 = 6) were documented from py-c3d, which strides by
//! header word 3 like this reader. Files no reference could read must give a typed error or read
//! consistently; they must never panic.

use std::path::{Path, PathBuf};

use mmm_converters::c3d;
use serde_json::Value;

const TOL: f64 = 1e-3;

fn c3d_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("corpus dir")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            c3d_files(&p, out);
        } else if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("c3d")) {
            out.push(p);
        }
    }
}

fn close(a: f64, b: &Value) -> bool {
    b.as_f64()
        .is_some_and(|b| (a - b).abs() <= TOL * b.abs().max(1.0))
}

fn xyz_close(a: Option<[f64; 3]>, b: &Value) -> bool {
    match (a, b) {
        (None, Value::Null) => true,
        (Some(a), Value::Array(v)) => v.len() == 3 && (0..3).all(|i| close(a[i], &v[i])),
        _ => false,
    }
}

/// Differences between our reading and the oracle, as readable lines.
fn compare(m: &c3d::C3d, o: &Value) -> Vec<String> {
    let mut bad = Vec::new();
    let mk = &m.markers;
    let mut check = |ok: bool, what: String| {
        if !ok {
            bad.push(what)
        }
    };
    check(
        o["processor"] == m.processor.as_str(),
        format!("processor {:?} vs {}", m.processor, o["processor"]),
    );
    check(
        o["storage"] == m.storage.as_str(),
        format!("storage {:?} vs {}", m.storage, o["storage"]),
    );
    check(
        o["points"] == mk.points(),
        format!("points {} vs {}", mk.points(), o["points"]),
    );
    check(
        o["frames"] == mk.frames,
        format!("frames {} vs {}", mk.frames, o["frames"]),
    );
    let rate = o["rate"].as_f64().unwrap_or(0.0);
    check(
        (mk.rate_hz - rate).abs() <= 1e-6 * rate.abs().max(1.0),
        format!("rate {} vs {rate}", mk.rate_hz),
    );
    let units = o["units"].as_str().map(str::to_string);
    check(
        units == mk.units_stored,
        format!("units {:?} vs {units:?}", mk.units_stored),
    );
    let labels: Vec<&str> = o["labels"]
        .as_array()
        .map(|v| v.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    check(
        labels == mk.labels,
        format!("labels {:?} vs {labels:?}", mk.labels),
    );
    let a = &o["analog"];
    check(
        a["channels"] == mk.analog.channels(),
        format!(
            "analog channels {} vs {}",
            mk.analog.channels(),
            a["channels"]
        ),
    );
    // py-c3d (the oracle backend for Phoenix sample_13, whose float ANALOG:OFFSET ezc3d refuses)
    // reports no analog labels although the file has ANALOG:LABELS `Channel1`…: an oracle gap.
    let py_c3d_without_labels =
        o["backend"] == "py-c3d 0.6.0" && a["labels"].as_array().is_some_and(Vec::is_empty);
    if mk.analog.channels() > 0 && !py_c3d_without_labels {
        check(
            close(mk.analog.rate_hz, &a["rate"]),
            format!("analog rate {} vs {}", mk.analog.rate_hz, a["rate"]),
        );
        let al: Vec<&str> = a["labels"]
            .as_array()
            .map(|v| v.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        check(
            al == mk.analog.labels,
            format!("analog labels {:?} vs {al:?}", mk.analog.labels),
        );
    }
    check_events(mk, o, &mut bad);
    check_stats(mk, o, &mut bad);
    check_samples(mk, o, &mut bad);
    bad
}

fn check_events(mk: &mmm_converters::MarkerMotion, o: &Value, bad: &mut Vec<String>) {
    let header = o["events"]["header"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let group = o["events"]["group"].as_array().cloned().unwrap_or_default();
    let pair = |e: &Value| {
        (
            e["label"].as_str().unwrap_or("").to_string(),
            e["time"].as_f64().unwrap_or(f64::NAN),
        )
    };
    // Issue 13: each event once (a header event with the group event's label, or its first 4
    // characters, within half a frame is the same event), in time order.
    let mut want: Vec<(String, f64)> = group.iter().map(pair).collect();
    for (label, t) in header.iter().map(pair) {
        let same = |w: &(String, f64)| {
            (w.0 == label || (label.chars().count() == 4 && w.0.starts_with(&label)))
                && (w.1 - t).abs() <= 0.5 / mk.rate_hz
        };
        if !want.iter().any(same) {
            want.push((label, t));
        }
    }
    want.sort_by(|a, b| a.1.total_cmp(&b.1));
    let got: Vec<(String, f64)> = mk
        .events
        .iter()
        .map(|e| (e.label.clone(), e.time_s))
        .collect();
    let same = want.len() == got.len()
        && want
            .iter()
            .zip(&got)
            .all(|(w, g)| w.0 == g.0 && (w.1 - g.1).abs() < 1e-5);
    if !same {
        bad.push(format!("events {got:?} vs {want:?}"));
    }
}

fn check_stats(mk: &mmm_converters::MarkerMotion, o: &Value, bad: &mut Vec<String>) {
    let Some(stats) = o["point_stats"].as_array() else {
        return;
    };
    for (p, s) in stats.iter().enumerate().take(mk.points()) {
        let vals: Vec<[f64; 3]> = (0..mk.frames).filter_map(|f| mk.position(f, p)).collect();
        if s["valid"] != vals.len() {
            bad.push(format!(
                "point {p} {}: valid {} vs {}",
                s["label"],
                vals.len(),
                s["valid"]
            ));
            continue;
        }
        if vals.is_empty() {
            continue;
        }
        for axis in 0..3 {
            let col = vals.iter().map(|v| v[axis]);
            let mean = col.clone().sum::<f64>() / vals.len() as f64;
            let min = col.clone().fold(f64::INFINITY, f64::min);
            let max = col.fold(f64::NEG_INFINITY, f64::max);
            for (name, v) in [("mean", mean), ("min", min), ("max", max)] {
                if !close(v, &s[name][axis]) {
                    bad.push(format!(
                        "point {p} {}: {name}[{axis}] {v} vs {}",
                        s["label"], s[name][axis]
                    ));
                }
            }
        }
    }
}

fn check_samples(mk: &mmm_converters::MarkerMotion, o: &Value, bad: &mut Vec<String>) {
    let Some(frames) = o["sample_frames"].as_array() else {
        return;
    };
    let residuals = mk.residuals.as_deref().unwrap_or(&[]);
    for sf in frames {
        let f = sf["index"].as_u64().unwrap_or(0) as usize;
        if f >= mk.frames {
            bad.push(format!("sample frame {f} beyond {} frames", mk.frames));
            continue;
        }
        for (p, want) in sf["xyz"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
            .take(mk.points())
        {
            if !xyz_close(mk.position(f, p), want) {
                bad.push(format!(
                    "frame {f} point {p}: {:?} vs {want}",
                    mk.position(f, p)
                ));
            }
            let r = &sf["residual"][p];
            let got = f64::from(residuals[f * mk.points() + p]);
            if !r.is_null() && !close(got, r) {
                bad.push(format!("frame {f} point {p}: residual {got} vs {r}"));
            }
        }
    }
}

#[test]
fn every_corpus_c3d_matches_its_oracle() {
    let (Some(corpus), Some(oracle)) = (mmm_testdata::corpus("c3d"), mmm_testdata::oracle("c3d"))
    else {
        return;
    };
    let mut files = Vec::new();
    c3d_files(&corpus, &mut files);
    assert!(files.len() >= 69, "only {} C3D files", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let rel = path.strip_prefix(&corpus).expect("under corpus");
        let doc_path = oracle.join(format!("{}.json", rel.display()));
        let doc: Value =
            serde_json::from_str(&std::fs::read_to_string(&doc_path).expect("oracle json"))
                .expect("json");
        let got = c3d::read(path);
        match (doc["readable"].as_bool(), got) {
            (Some(true), Ok(m)) => {
                let bad = compare(&m, &doc);
                if !bad.is_empty() {
                    failures.push(format!(
                        "{}:\n    {}",
                        rel.display(),
                        bad[..bad.len().min(8)].join("\n    ")
                    ));
                }
            }
            (Some(true), Err(e)) => {
                failures.push(format!("{}: oracle reads it, we fail: {e}", rel.display()))
            }
            (_, Ok(m)) => eprintln!(
                "{}: unreadable for the oracle, read as {} points × {} frames",
                rel.display(),
                m.markers.points(),
                m.markers.frames
            ),
            (_, Err(e)) => eprintln!(
                "{}: unreadable for the oracle, typed error: {e}",
                rel.display()
            ),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} files differ:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}

#[test]
fn corrupt_parameter_section_is_a_typed_error() {
    let Some(p) = mmm_testdata::corpus("c3d/c3d.org/sample_18/bad_parameter_section.c3d") else {
        return;
    };
    let err = c3d::read(&p).expect_err("sample_18 must not read");
    let msg = err.to_string();
    assert!(
        matches!(err.place(), Some(mmm_converters::Place::Byte(_))),
        "{msg}"
    );
    assert!(
        msg.contains("bad_parameter_section.c3d") && msg.contains("corrupt"),
        "{msg}"
    );
}

#[test]
fn macsample_reads_with_the_header_scale() {
    // Motion Analysis MACsample (MIPS int): header scale 0.0551 ≠ POINT:SCALE 0.0215. No reference
    // reads it; with the header scale the shoulder marker moves at shoulder height (~1.45 m).
    let Some(p) = mmm_testdata::corpus("c3d/c3d.org/sample_06/MACsample.c3d") else {
        return;
    };
    let c = c3d::read(&p).expect("MACsample");
    let m = &c.markers;
    assert_eq!((m.points(), m.frames, m.analog.channels()), (33, 180, 16));
    assert_eq!(m.labels[0], "RSHO");
    let z: Vec<f64> = (0..m.frames)
        .filter_map(|f| m.position(f, 0))
        .map(|v| v[2])
        .collect();
    let mean = z.iter().sum::<f64>() / z.len() as f64;
    assert!(
        (1300.0..1600.0).contains(&mean),
        "RSHO mean height {mean} mm"
    );
    assert!(c
        .markers
        .warnings
        .iter()
        .any(|w| w.kind == mmm::WarningKind::ScaleConflict));
}

fn kinds(c: &c3d::C3d) -> Vec<mmm::WarningKind> {
    c.markers.warnings.iter().map(|w| w.kind).collect()
}

/// Issue 13: real files that declare more frames than they hold are read up to their last whole
/// frame with a `Truncated` warning; every other corpus file without one.
#[test]
fn vendor_files_that_hold_fewer_frames_than_declared_warn() {
    let Some(corpus) = mmm_testdata::corpus("c3d") else {
        return;
    };
    // Phoenix (c3d.org sample_13): POINT:FRAMES one more than the data section holds.
    let short = [
        ("Dance.c3d", 499),
        ("Dance1.c3d", 498),
        ("golfswing.c3d", 514),
        ("golfswing1.c3d", 513),
    ];
    let mut files = Vec::new();
    c3d_files(&corpus, &mut files);
    for f in files {
        let Ok(c) = c3d::read(&f) else { continue };
        let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let truncated = kinds(&c).contains(&mmm::WarningKind::Truncated);
        match short.iter().find(|(n, _)| *n == name) {
            Some(&(_, held)) => {
                assert!(truncated, "{}", f.display());
                assert_eq!(c.markers.frames, held, "{}", f.display());
            }
            None => assert!(!truncated, "{}: {:?}", f.display(), c.markers.warnings),
        }
    }
}

/// Cuts of a real file: whole frames read, a partial last frame dropped, `Truncated`.
#[test]
fn a_cut_pig_calibration_warns_truncated() {
    let Some(p) = mmm_testdata::corpus("c3d/pig/PiG_Calibration-FlatFoot-Full.c3d") else {
        return;
    };
    let bytes = std::fs::read(&p).expect("read");
    let whole = c3d::from_bytes(&bytes).expect("reads");
    let (start, stride) = (whole.layout.data_offset as usize, whole.layout.stride);
    for cut in [
        bytes.len() * 37 / 100,
        bytes.len() * 80 / 100,
        start + 10 * stride + stride / 2,
    ] {
        if cut <= start {
            continue;
        }
        let c = c3d::from_bytes(&bytes[..cut]).expect("reads");
        let held = (cut - start) / stride;
        assert_eq!(c.markers.frames, held, "cut at {cut}");
        assert!(
            kinds(&c).contains(&mmm::WarningKind::Truncated),
            "cut at {cut}"
        );
        let last = whole.markers.points() * held - 1;
        assert_eq!(
            c.markers.positions.get(last),
            whole.markers.positions.get(last)
        );
    }
}

/// Events of the PiG walk (EVENT group, Vicon) once each, in time order, with context, subject
/// and icon; the header events of c3d.org sample_01 (RIC 2.72 s, RHS 5.40 s, RTO 7.32 s); the
/// subject's height and mass from PROCESSING.
#[test]
fn corpus_events_and_subject_data() {
    if let Some(p) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") {
        let c = c3d::read(&p).expect("reads");
        let ev = &c.markers.events;
        assert_eq!(ev.len(), 12);
        assert!(ev.windows(2).all(|w| w[0].time_s <= w[1].time_s));
        assert_eq!(
            (
                ev[0].label.as_str(),
                ev[0].context.as_str(),
                ev[0].subject.as_str()
            ),
            ("Foot Strike", "Right", "BELT_C")
        );
        assert!((ev[0].time_s - 1.53).abs() < 1e-6);
        assert_eq!(ev[0].icon_id, Some(1));
        assert_eq!(ev.iter().filter(|e| e.context == "Left").count(), 5);
        assert!((c.markers.subject_height_m.expect("height") - 1.505).abs() < 1e-9);
        assert_eq!(c.markers.subject_mass_kg, Some(47.5));
    }
    if let Some(p) = mmm_testdata::corpus("c3d/c3d.org/sample_01/Eb015pi.c3d") {
        let c = c3d::read(&p).expect("reads");
        let ev: Vec<(&str, f64)> = c
            .markers
            .events
            .iter()
            .map(|e| (e.label.as_str(), (e.time_s * 100.0).round() / 100.0))
            .collect();
        assert_eq!(ev, [("RIC", 2.72), ("RHS", 5.4), ("RTO", 7.32)]);
    }
}
