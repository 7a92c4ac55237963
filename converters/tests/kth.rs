//! The KTH handover preset on the shared corpus: two subjects, metres → mm, padded tail trimmed.

use mmm_converters::text::kth;

#[test]
fn every_kth_file_reads_as_giver_and_taker() {
    let Some(root) = mmm_testdata::corpus("handover/kth_stl_handovers") else {
        return;
    };
    let mut n = 0;
    for dir in ["learning_data", "validation_data"] {
        for entry in std::fs::read_dir(root.join(dir)).expect("corpus folder") {
            let path = entry.expect("entry").path();
            if path.extension().is_none_or(|e| e != "csv") {
                continue;
            }
            let mmm = kth::read(&path).unwrap_or_else(|e| panic!("{e}"));
            let names: Vec<_> = mmm.motions.iter().map(|m| m.name.as_str()).collect();
            assert_eq!(names, ["taker", "giver"], "{}", path.display());
            for m in &mmm.motions {
                let s = m.markers().expect("marker sensor");
                assert_eq!(s.labels, ["RHand"]);
                assert!(s.frames() > 1, "{}", path.display());
                // 24 Hz: timesteps i/24 as written (to 15 digits).
                for (i, t) in s.timesteps_s.iter().enumerate() {
                    assert!(
                        (t - i as f64 / 24.0).abs() < 1e-9,
                        "{}: frame {i} at {t}",
                        path.display()
                    );
                }
                // mm: hands move within a couple of metres of the origin, not within millimetres.
                assert!(s.positions_mm.iter().any(|p| p[0].abs() > 10.0));
            }
            n += 1;
        }
    }
    assert!(n > 500, "only {n} KTH files");
}

#[test]
fn kth_tail_is_trimmed_to_the_last_moving_row() {
    let Some(p) =
        mmm_testdata::corpus("handover/kth_stl_handovers/learning_data/P1_S1_handover_10.csv")
    else {
        return;
    };
    let m = kth::read_markers(&p).expect("read");
    // Rows 2..=26 of the file (frames 0..=24) move; row 26 reaches the final position with non-zero
    // velocity; the 54 rows after it repeat it at rest.
    assert_eq!(m.frames, 25);
    assert_eq!(m.rate_hz, 24.0);
    let taker = m.position_mm(24, 0).expect("present");
    assert!((taker[0] - 150.278808381358).abs() < 1e-9);
}
