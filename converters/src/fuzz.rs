//! Bodies of the fuzz targets, shared by `fuzz/fuzz_targets/{c3d,text,bvh,npz}.rs` (libFuzzer) and the
//! stable-Rust mutation smoke test (`tests/fuzz_smoke.rs`), so both exercise the same code.
//! They panic only when a reader breaks its contract (a panic, or an inconsistent result).

use std::path::Path;

use mmm::WarningKind;

use crate::marker::MarkerMotion;
use crate::{bvh, c3d, capture, npz, text, trc, unitree_csv};

/// C3D bytes: parse; when they parse, check the shape invariants, that fewer frames than
/// `POINT:FRAMES` declares come with a `Truncated` warning, convert to MMM, and check that writing
/// and re-reading keeps frames, the presence mask, the events and the first frame, with no
/// warning about our own output.
pub fn c3d_target(data: &[u8]) {
    let Ok(c) = c3d::from_bytes(data) else { return };
    check_shape(&c.markers);
    let declared = c
        .parameters
        .get("POINT", "FRAMES")
        .and_then(|f| f.count_value())
        .filter(|&f| f < 65535.0);
    if declared.is_some_and(|d| (c.markers.frames as f64) < d) {
        assert!(
            has(&c.markers.warnings, WarningKind::Truncated),
            "{} of {declared:?} frames without a Truncated warning",
            c.markers.frames
        );
    }
    let _ = c.markers.to_motion_file();
    let mut out = Vec::new();
    if c3d::write(&c.markers, &mut out).is_ok() {
        let back = c3d::from_bytes(&out).expect("re-reading our own C3D output");
        let b = &back.markers;
        assert_eq!(b.frames, c.markers.frames);
        assert_eq!(b.present, c.markers.present);
        assert_eq!(b.events.len(), c.markers.events.len().min(255), "events");
        assert_eq!(
            b.first_frame,
            c.markers.first_frame.map(|f| f.max(1)),
            "first frame"
        );
        assert_own_output_is_clean(&b.warnings);
    }
}

/// What we write reads back without a warning that data was cut, guessed or conflicting.
fn assert_own_output_is_clean(warnings: &[mmm::Warning]) {
    for kind in [
        WarningKind::Truncated,
        WarningKind::LayoutGuessed,
        WarningKind::ScaleConflict,
    ] {
        assert!(
            !has(warnings, kind),
            "our own output reads back with {kind:?}"
        );
    }
}

fn has(warnings: &[mmm::Warning], kind: WarningKind) -> bool {
    warnings.iter().any(|w| w.kind == kind)
}

/// Text bytes: every text parser directly, then detection as `.trc`, `.csv` and `.tsv`.
pub fn text_target(data: &[u8]) {
    let s = String::from_utf8_lossy(data);
    let results = [
        trc::parse(&s),
        text::qualisys_tsv::parse(&s),
        text::vicon_csv::parse(&s),
        text::motive_csv::parse(&s),
        text::kth::parse(&s),
    ];
    for m in results.iter().flatten() {
        check_shape(m);
        let _ = m.to_motion_file();
        // Our TRC of it reads back whole: the frames it declares, no warning of a cut.
        let mut out = Vec::new();
        if trc::write(m, "f.trc", Default::default(), &mut out).is_ok() {
            if let Ok(back) = trc::parse(&String::from_utf8_lossy(&out)) {
                assert_eq!(back.frames, m.frames, "frames of our own TRC");
                assert_own_output_is_clean(&back.warnings);
            }
        }
    }
    for name in ["x.trc", "x.csv", "x.tsv"] {
        if let Ok(c) = capture::from_bytes(data, Path::new(name)) {
            check_shape(&c.markers);
            let mut csv = Vec::new();
            c.write_markers_csv(&mut csv).expect("CSV into memory");
        }
    }
}

/// BVH text: parse; when it parses, run FK to joint positions, write it and check that parsing the
/// output gives the same hierarchy shape and bit-identical values; write TRC and MCAP of it too.
pub fn bvh_target(data: &[u8]) {
    let s = String::from_utf8_lossy(data);
    let Ok(b) = bvh::parse(&s) else { return };
    assert_eq!(b.values.len(), b.frames * b.channel_count(), "values");
    let (m, _) = b.to_marker_motion(Default::default());
    check_shape(&m);
    let mut out = Vec::new();
    bvh::write(&b, &mut out).expect("writing a parsed BVH");
    let again = bvh::parse(&String::from_utf8_lossy(&out)).expect("re-reading our own BVH output");
    assert_eq!(again.values, b.values);
    assert_eq!(again.frames, b.frames);
    assert_eq!(again.joints.len(), b.joints.len());
    let mut trc_out = Vec::new();
    trc::write(&m, "f.trc", Default::default(), &mut trc_out).expect("TRC into memory");
    let scene = crate::mcap::Scene::from_bvh(&b, 0.01, bvh::UpAxis::Y);
    crate::mcap::write(&scene, &mut Vec::new()).expect("MCAP into memory");
}

/// Bytes as a motion `.npz` and as a Unitree CSV: whatever reads is consistent, and what we write
/// of it reads back the same.
pub fn npz_target(data: &[u8]) {
    if let Ok(m) = npz::read(std::io::Cursor::new(data)) {
        m.check().expect("a read npz is consistent");
        let mut out = Vec::new();
        npz::write(&m, &mut out).expect("writing a read npz");
        let back = npz::read(std::io::Cursor::new(&out)).expect("re-reading our own npz");
        // NaN != NaN: compare the bits.
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.body_pos_w), bits(&m.body_pos_w));
        assert_eq!(back.joint_names, m.joint_names);
    }
    let text = String::from_utf8_lossy(data);
    if let Ok(csv) = unitree_csv::parse(&text) {
        assert_eq!(csv.joint_pos.len(), csv.frames() * csv.joints);
        let mut out = Vec::new();
        unitree_csv::write(&csv, &mut out).expect("writing a parsed Unitree CSV");
        let back = unitree_csv::parse(&String::from_utf8_lossy(&out)).expect("re-reading it");
        assert_eq!(back, csv);
    }
}

fn check_shape(m: &MarkerMotion) {
    let n = m.frames * m.points();
    assert_eq!(m.positions.len(), n, "positions");
    assert_eq!(m.present.len(), n, "presence mask");
    assert_eq!(m.kinds.len(), m.points(), "point kinds");
    let a = &m.analog;
    assert_eq!(
        a.values.len(),
        m.frames * a.samples_per_frame * a.channels(),
        "analog"
    );
}
