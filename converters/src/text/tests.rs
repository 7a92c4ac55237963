//! Issue 19 on the text readers: cut-off last rows, declared frame counts, non-numeric cells,
//! unusable rates, times going backwards, unknown units, BOMs.

use super::*;
use crate::error::{ParseError, Place};
use crate::{trc, MarkerMotion};

const TRC: &str = "PathFileType\t4\t(X/Y/Z)\tf.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
100\t100\t3\t2\tmm\nFrame#\tTime\tA\t\t\tB\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n1\t0\t1\t2\t3\t4\t5\t6\n\
2\t0.01\t1\t2\t3\t\t\t\n3\t0.02\t1\tNaN\t3\t4\t5\t-87.5\n";
const TSV: &str = "NO_OF_FRAMES\t2\nFREQUENCY\t100\nMARKER_NAMES\tA\tB\nFrame\tTime\tA X\tA Y\tA Z\tB X\tB Y\tB Z\n\
1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t4\t5\t102.840\n";
const VICON: &str =
    "Trajectories\n100\n,,S:A,,,S:B,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n\
1,0,1,2,3,4,5,6\n2,0,1,2,3,,,\n\nDevices\n1000\n";
const MOTIVE: &str = "Format Version,1.23,Export Frame Rate,120,Length Units,Meters\n\n,Type,Marker,Marker,Marker\n\
,Name,H,H,H\n,ID,1,1,1\n,,Position,Position,Position\nFrame,Time (Seconds),X,Y,Z\n0,0,0.1,0.2,0.3\n1,0.01,,,\n";
const KTH: &str =
    "time,x_taker_RHand,y_taker_RHand,z_taker_RHand,dx_taker_RHand,dy_taker_RHand,dz_taker_RHand\n\
0,0.1,0.2,0.3,1,0,0\n0.0416666666666667,0.2,0.2,0.3,1,0,0\n0.0833333333333333,0.3,0.2,0.3,1,0,0\n";

fn cell(e: &ParseError) -> (usize, usize) {
    match e.at {
        Place::Cell { line, column } => (line, column),
        ref other => panic!("expected a cell, got {other:?}: {e}"),
    }
}

fn line(e: &ParseError) -> usize {
    match e.at {
        Place::Line(l) => l,
        ref other => panic!("expected a line, got {other:?}: {e}"),
    }
}

#[test]
fn fixtures_read_clean() {
    let m = trc::parse(TRC).expect("trc");
    assert_eq!((m.frames, m.warnings.len()), (3, 0));
    assert_eq!(m.position_mm(2, 0), None, "NaN is a missing sample");
    assert_eq!(m.position_mm(2, 1), Some([4.0, 5.0, -87.5]));
    assert_eq!(qualisys_tsv::parse(TSV).expect("tsv").frames, 2);
    assert_eq!(vicon_csv::parse(VICON).expect("vicon").frames, 2);
    assert_eq!(motive_csv::parse(MOTIVE).expect("motive").frames, 2);
    assert_eq!(kth::parse(KTH).expect("kth").frames, 3);
}

/// A file cut mid-number: the last row is dropped (not read as `-8`) and the shortfall against
/// NumFrames / NO_OF_FRAMES is a warning. (A cut that leaves as many rows as declared, each with
/// all its cells, cannot be told from a file without a final line break: such a row stays.)
#[test]
fn a_cut_off_last_row_is_dropped_with_a_warning() {
    let longer = TRC.replace("100\t100\t3\t2", "100\t100\t4\t2");
    let cut = &longer[..longer.len() - "7.5\n".len()];
    assert!(cut.ends_with("\t-8"));
    let m: MarkerMotion = trc::parse(cut).expect("trc");
    assert_eq!(m.frames, 2);
    assert_eq!(m.warnings.len(), 2, "{:?}", m.warnings);
    assert_eq!(
        m.warnings[0].kind,
        mmm::WarningKind::Truncated,
        "{:?}",
        m.warnings
    );
    assert!(
        m.warnings[1].kind == mmm::WarningKind::Truncated,
        "{:?}",
        m.warnings
    );
    let longer = TSV.replace("NO_OF_FRAMES\t2", "NO_OF_FRAMES\t3");
    let cut = &longer[..longer.len() - "2.840\n".len()];
    assert!(cut.ends_with("\t10"));
    let m = qualisys_tsv::parse(cut).expect("tsv");
    assert_eq!(m.frames, 1);
    assert!(
        m.warnings[1].kind == mmm::WarningKind::Truncated,
        "{:?}",
        m.warnings
    );
    // Cut inside a row (fewer cells than the row before): dropped whatever the count says.
    let cut = &TRC[..TRC.len() - "\t5\t-87.5\n".len()];
    let m = trc::parse(cut).expect("trc");
    assert_eq!(m.frames, 2);
    // A complete last row without a line break stays.
    let m = trc::parse(TRC.trim_end()).expect("trc");
    assert_eq!((m.frames, m.warnings.len()), (3, 0));
    // Rows missing cells at the end of Vicon, Motive and KTH files are dropped too.
    let cut = &KTH[..KTH.len() - ",0,0\n".len()];
    let m = kth::parse(cut).expect("kth");
    assert_eq!((m.frames, m.warnings.len()), (2, 1));
    let cut = "Trajectories\n100\n,,S:A,,\nFrame,Sub Frame,X,Y,Z\n,,mm,mm,mm\n1,0,1,2,3\n2,0,1,2";
    let m = vicon_csv::parse(cut).expect("vicon");
    assert_eq!((m.frames, m.warnings.len()), (1, 1));
    let cut = &MOTIVE[..MOTIVE.len() - ",,\n".len()];
    let m = motive_csv::parse(cut).expect("motive");
    assert_eq!((m.frames, m.warnings.len()), (1, 1));
}

#[test]
fn a_declared_count_above_the_rows_is_a_warning() {
    let m = trc::parse(&TRC.replace("100\t100\t3\t2", "100\t100\t9\t2")).expect("trc");
    assert_eq!(m.frames, 3);
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
}

#[test]
fn non_numeric_cells_are_errors_naming_line_and_column() {
    let e = trc::parse(&TRC.replace("\t-87.5", "\tx7.5")).expect_err("trc");
    assert_eq!(cell(&e), (9, 8));
    let e = trc::parse(&TRC.replace("1\tNaN\t3", "1\tinf\t3")).expect_err("inf");
    assert_eq!(cell(&e), (9, 4));
    let e = qualisys_tsv::parse(&TSV.replace("102.840", "1O2.840")).expect_err("tsv");
    assert_eq!(cell(&e), (6, 8));
    let e = vicon_csv::parse(&VICON.replace("1,0,1,2,3,4", "1,0,1,2,3,four")).expect_err("vicon");
    assert_eq!(cell(&e), (6, 6));
    let e = motive_csv::parse(&MOTIVE.replace("0.2,0.3", "0.2,-")).expect_err("motive");
    assert_eq!(cell(&e), (8, 5));
}

#[test]
fn kth_nan_cells_are_errors_and_a_bom_is_sniffed() {
    let e = kth::parse(&KTH.replace("0.2,0.2,0.3,1", "NaN,0.2,0.3,1")).expect_err("NaN");
    assert_eq!(cell(&e), (3, 2));
    assert!(kth::is_kth_header(&format!("\u{feff}{KTH}")));
    let with_bom = format!("\u{feff}{KTH}");
    assert_eq!(
        crate::capture::detect(with_bom.as_bytes(), std::path::Path::new("clip.csv")),
        Some(crate::capture::Format::KthCsv)
    );
    assert_eq!(
        kth::parse(&format!("\u{feff}{KTH}")).expect("BOM").frames,
        3
    );
}

#[test]
fn times_going_backwards_are_errors_naming_the_line() {
    let e = trc::parse(&TRC.replace("3\t0.02", "3\t0.005")).expect_err("trc");
    assert_eq!(line(&e), 9);
    let e = trc::parse(&TRC.replace("3\t0.02", "3\t0.01")).expect_err("standing still");
    assert_eq!(line(&e), 9);
    let e = motive_csv::parse(&MOTIVE.replace("1,0.01", "1,-0.01")).expect_err("motive");
    assert_eq!(line(&e), 9);
    let e = kth::parse(&KTH.replace("0.0833333333333333", "0.01")).expect_err("kth");
    assert_eq!(line(&e), 4);
    let e = qualisys_tsv::parse(&TSV.replace("2\t0.01", "2\t0")).expect_err("tsv");
    assert_eq!(line(&e), 6);
}

#[test]
fn rates_that_give_no_times_are_errors() {
    for bad in ["abc", "0", "-100", "NaN", ""] {
        let e =
            vicon_csv::parse(&VICON.replacen("\n100\n", &format!("\n{bad}\n"), 1)).expect_err(bad);
        assert_eq!(line(&e), 2, "{bad}");
    }
    // TRC without a time cell needs DataRate.
    let no_time = TRC
        .replace("\n2\t0.01\t", "\n2\t\t")
        .replace("100\t100\t3", "0\t100\t3");
    let e = trc::parse(&no_time).expect_err("no time, no rate");
    assert_eq!(line(&e), 3);
    let tsv = "NO_OF_FRAMES\t1\nFREQUENCY\tabc\nMARKER_NAMES\tA\n1\t2\t3\n";
    let e = qualisys_tsv::parse(tsv).expect_err("no time, no rate");
    assert_eq!(line(&e), 2);
}

#[test]
fn unknown_units_are_errors() {
    let e = trc::parse(&TRC.replace("\t2\tmm\n", "\t2\tfurlongs\n")).expect_err("trc");
    assert!(e.what.contains("`furlongs`"), "{e}");
    assert!(vicon_csv::parse(&VICON.replace(",,mm,", ",,furlongs,")).is_err());
    assert!(motive_csv::parse(&MOTIVE.replace("Meters", "Furlongs")).is_err());
}

#[test]
fn hostile_text_fails_fast_without_panicking() {
    let started = std::time::Instant::now();
    let rows: String = (0..20_000)
        .map(|i| format!("{},{},1,2\n", i + 1, i))
        .collect();
    let inputs = [
        format!("\u{feff}{TRC}"),
        TRC.replace("\t-87.5", "\t1e999"),
        TRC.replace("100\t100\t3", "NaN\tNaN\t1e308"),
        format!("Trajectories\nNaN\n,,S:A,,\nFrame,Sub Frame,X,Y,Z\n,,mm,mm,mm\n{rows}"),
        KTH.replace("0,0.1", "inf,0.1"),
        "\u{feff}".to_string(),
    ];
    for text in &inputs {
        let results = std::panic::catch_unwind(|| {
            let _ = trc::parse(text);
            let _ = vicon_csv::parse(text);
            let _ = qualisys_tsv::parse(text);
            let _ = motive_csv::parse(text);
            let _ = kth::parse(text);
        });
        assert!(results.is_ok());
    }
    // A hang guard, not a speed test: quadratic or worse takes minutes.
    assert!(started.elapsed().as_secs_f64() < 30.0);
}

mod generic {
    use super::super::generic_csv::{parse, Mapping};
    use crate::error::Place;

    const MAP: &str =
        "time_column = \"t\"\n[[marker]]\nlabel = \"Tip\"\nx = \"tx\"\ny = 3\nz = 4\n";
    const CSV: &str = "t,tx,ty,tz\n0,1,2,3\n0.5,4,5,6\n";

    #[test]
    fn a_valid_map_reads() {
        let m = parse(CSV, &Mapping::from_toml(MAP).expect("map")).expect("csv");
        assert_eq!(m.position_mm(1, 0), Some([4.0, 5.0, 6.0]));
    }

    #[test]
    fn column_numbers_past_the_file_are_errors() {
        let map = Mapping::from_toml(&MAP.replace("z = 4", "z = 5")).expect("map");
        let e = parse(CSV, &map).expect_err("past the header");
        assert_eq!(e.at, Place::Line(1));
        assert!(
            e.what.contains("marker `Tip` z") && e.what.contains("column 5"),
            "{e}"
        );
        let headerless = format!(
            "header_line = 0\n{}",
            MAP.replace("\"t\"", "1")
                .replace("\"tx\"", "2")
                .replace("z = 4", "z = 9")
        );
        let e = parse("0,1,2,3\n", &Mapping::from_toml(&headerless).expect("map"))
            .expect_err("past the row");
        assert!(e.what.contains("column 9"), "{e}");
    }

    #[test]
    fn unknown_keys_duplicate_labels_and_bad_rates_in_the_map_are_errors() {
        let e =
            Mapping::from_toml(&MAP.replace("label = \"Tip\"", "lable = \"Tip\"\nlabel = \"Tip\""))
                .expect_err("unknown key");
        assert!(e.what.contains("lable"), "{e}");
        let twice = format!("{MAP}[[marker]]\nlabel = \"Tip\"\nx = 2\ny = 3\nz = 4\n");
        let e = Mapping::from_toml(&twice).expect_err("twice");
        assert!(e.what.contains("`Tip`"), "{e}");
        for rate in ["0", "-1", "nan", "inf"] {
            let map = format!(
                "rate_hz = {rate}\n{}",
                MAP.replace("time_column = \"t\"\n", "")
            );
            assert!(Mapping::from_toml(&map).is_err(), "{rate}");
        }
    }

    #[test]
    fn non_numeric_cells_are_errors() {
        let map = Mapping::from_toml(MAP).expect("map");
        let e = parse(&CSV.replace("4,5,6", "4,five,6"), &map).expect_err("five");
        assert_eq!(e.at, Place::Cell { line: 3, column: 3 });
        let m = parse(&CSV.replace("4,5,6", "4,NaN,6"), &map).expect("NaN is missing");
        assert_eq!(m.position_mm(1, 0), None);
    }
}
