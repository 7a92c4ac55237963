//! End-to-end tests of the capture side of `mmm`: info and convert on C3D and text captures, and
//! motions written as C3D.

use std::path::{Path, PathBuf};

mod common;
use common::{json, mmm, s};

const PIG: &str = "c3d/pig/PiG_Motion-FlatFoot-Full.c3d";

#[test]
fn info_json_of_a_c3d() {
    let Some(path) = mmm_testdata::corpus(PIG) else {
        return;
    };
    let info = json(&mmm(&["info", s(&path), "--json"]));
    assert_eq!(info["format"], "c3d");
    assert_eq!(info["points"], 193);
    assert_eq!(info["frames"], 315);
    assert_eq!(info["rate_hz"], 100.0);
    assert_eq!(info["units"], "mm");
    assert_eq!(info["labels"].as_array().map(Vec::len), Some(193));
    assert_eq!(info["processor"], "intel");
    assert!(info["storage"] == "int" || info["storage"] == "float");
}

#[test]
fn capture_to_markers_csv_and_to_mmm() {
    let Some(path) = mmm_testdata::corpus(PIG) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("m.csv");
    assert!(
        mmm(&["convert", s(&path), "-o", s(&csv), "--csv", "markers"])
            .status
            .success()
    );
    let body = std::fs::read_to_string(&csv).expect("csv");
    let mut lines = body.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(
        &header[..5],
        ["frame", "time", "RFHD_x", "RFHD_y", "RFHD_z"]
    );
    assert_eq!(header.len(), 2 + 3 * 193);
    assert_eq!(lines.count(), 315);
    let xml = dir.path().join("m.xml");
    assert!(mmm(&["convert", s(&path), "-o", s(&xml), "--markers-only"])
        .status
        .success());
    let file = mmm::xml::read(&xml).expect("valid MMM");
    let markers = file.motions[0].markers().expect("MoCapMarker");
    assert_eq!(markers.frames(), 315);
}

fn read_back_c3d(path: &Path) -> serde_json::Value {
    json(&mmm(&["info", s(path), "--json"]))
}

#[test]
fn motion_with_markers_to_c3d() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("wave.c3d");
    let wave = mmm_testdata::fixture("wave.xml");
    assert!(mmm(&["convert", s(&wave), "-o", s(&out)]).status.success());
    let info = read_back_c3d(&out);
    assert_eq!(info["points"], 53);
    assert_eq!(info["frames"], 101);
    assert_eq!(info["rate_hz"], 50.0);
    let csv = dir.path().join("wave.csv");
    assert!(
        mmm(&["convert", s(&out), "-o", s(&csv), "--csv", "markers"])
            .status
            .success()
    );
    let body = std::fs::read_to_string(&csv).expect("csv");
    let first: Vec<f64> = body
        .lines()
        .nth(1)
        .expect("row")
        .split(',')
        .skip(2)
        .map(|x| x.parse().expect("number"))
        .collect();
    let motion = mmm::xml::read(&wave).expect("fixture");
    let recorded = motion.motions[0].markers().expect("markers");
    let expected: Vec<f64> = (0..recorded.labels.len())
        .flat_map(|j| recorded.position_mm(0, j).expect("present"))
        .collect();
    for (a, b) in first.iter().zip(&expected) {
        assert!((a - b).abs() < 1e-3, "{a} vs {b} (C3D stores f32)");
    }
}

#[test]
fn motion_without_markers_writes_virtual_markers() {
    let Some(path) = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("walk.c3d");
    let result = mmm(&["convert", s(&path), "-o", s(&out)]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    assert!(String::from_utf8_lossy(&result.stderr).contains("virtual markers"));
    let info = read_back_c3d(&out);
    assert_eq!(info["points"], 53);
    assert_eq!(info["frames"], 378);
    assert_eq!(info["rate_hz"], 100.0);
}

#[test]
fn kth_handover_csv_becomes_giver_and_taker() {
    let Some(dir) = mmm_testdata::corpus("handover") else {
        return;
    };
    let file = find_csv(&dir).expect("a KTH CSV");
    let info = json(&mmm(&["info", s(&file), "--json"]));
    assert_eq!(info["format"], "kth_csv");
    let out_dir = tempfile::tempdir().expect("tmp");
    let xml = out_dir.path().join("h.xml");
    assert!(mmm(&["convert", s(&file), "-o", s(&xml), "--markers-only"])
        .status
        .success());
    let motions = mmm::xml::read(&xml).expect("valid");
    let mut names: Vec<&str> = motions.motions.iter().map(|m| m.name.as_str()).collect();
    names.sort_unstable();
    assert_eq!(names, ["giver", "taker"]);
    assert!(motions
        .motions
        .iter()
        .all(|m| m.markers().is_some_and(|s| s.labels == ["RHand"])));
}

fn find_csv(dir: &Path) -> Option<PathBuf> {
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(&d)
            .ok()?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() && !p.ends_with("raw_120hz") {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "csv") {
                return Some(p);
            }
        }
    }
    None
}

#[test]
fn broken_capture_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let bad = dir.path().join("bad.c3d");
    let mut bytes = vec![0u8; 512];
    bytes[0] = 2;
    bytes[1] = 0x50;
    std::fs::write(&bad, &bytes).expect("write");
    let out_csv = dir.path().join("out.csv");
    let out = mmm(&["convert", s(&bad), "-o", s(&out_csv), "--csv", "markers"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("bad.c3d"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!out_csv.exists());
}

#[test]
fn generic_csv_through_a_column_map() {
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("export.csv");
    let map = dir.path().join("map.toml");
    std::fs::write(&csv, "t,ax,ay,az\n0,1,2,3\n0.1,1.5,2.5,3.5\n").expect("write");
    std::fs::write(&map, "units = \"m\"\ntime_column = \"t\"\n[[marker]]\nlabel = \"A\"\nx = \"ax\"\ny = \"ay\"\nz = \"az\"\n").expect("write");
    let info = json(&mmm(&["info", s(&csv), "--mapping", s(&map), "--json"]));
    assert_eq!(info["format"], "csv");
    assert_eq!(info["frames"], 2);
    let out = dir.path().join("markers.csv");
    assert!(mmm(&[
        "convert",
        s(&csv),
        "--mapping",
        s(&map),
        "-o",
        s(&out),
        "--csv",
        "markers"
    ])
    .status
    .success());
    assert_eq!(
        std::fs::read_to_string(&out).expect("csv"),
        "frame,time,A_x,A_y,A_z\n0,0,1000,2000,3000\n1,0.1,1500,2500,3500\n"
    );
}

/// Issue 13, point 5: the PiG walk (`TRIAL:ACTUAL_START_FIELD` 148, 12 gait events) keeps its
/// events and start through C3D → MMM → C3D, in the motion's time base in MMM (the first Foot
/// Strike at 1.53 s in the capture is 0.06 s into the motion) and the capture's in C3D.
#[test]
fn events_and_the_trial_start_survive_c3d_to_mmm_and_back() {
    let Some(path) = mmm_testdata::corpus(PIG) else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let (xml, back) = (dir.path().join("walk.xml"), dir.path().join("back.c3d"));
    let capture = json(&mmm(&["info", s(&path), "--json"]));
    assert_eq!(capture["first_frame"], 148);
    let events = capture["events"].as_array().expect("events").clone();
    assert_eq!(events.len(), 12);
    let out = mmm(&["convert", s(&path), "-o", s(&xml), "--markers-only"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "analog channels alone are a note"
    );
    let motion = json(&mmm(&["info", s(&xml), "--json"]));
    let sensors = motion["motions"][0]["sensors"].as_array().expect("sensors");
    let sensor = sensors
        .iter()
        .find(|s| s["type"] == "Events")
        .expect("Events");
    assert_eq!(sensor["first_frame"], 148);
    assert_eq!(sensor["time_offset_s"], 1.47);
    assert_eq!(sensor["events"][0]["time_s"], 0.06);
    assert_eq!(sensor["events"][0]["context"], "Right");
    let out = mmm(&["convert", s(&xml), "-o", s(&back)]);
    assert_eq!(out.status.code(), Some(0));
    let again = read_back_c3d(&back);
    assert_eq!(again["first_frame"], 148);
    assert_eq!(again["events"].as_array().map(Vec::len), Some(12));
    for (a, b) in events
        .iter()
        .zip(again["events"].as_array().expect("events"))
    {
        assert_eq!((&a["label"], &a["context"]), (&b["label"], &b["context"]));
        let (ta, tb) = (a["time_s"].as_f64(), b["time_s"].as_f64());
        let (ta, tb) = (ta.expect("time"), tb.expect("time"));
        assert!((ta - tb).abs() < 1e-6, "{ta} vs {tb}");
    }
}

/// A motion with more events than a C3D holds (255): the C3D keeps 255 and the rest are a
/// `data_dropped` warning, exit 3 — never dropped in silence.
#[test]
fn events_beyond_what_a_c3d_holds_are_a_warning() {
    let dir = tempfile::tempdir().expect("temp dir");
    let events: String = (0..300)
        .map(|i| {
            format!(
                "<Event timestep=\"{}\" label=\"E{i}\"/>",
                f64::from(i) * 0.001
            )
        })
        .collect();
    let frames: String = (0..3)
        .map(|f| {
            format!(
                "<Measurement timestep=\"{}\"><MarkerPosition name=\"A\">1 2 {f}</MarkerPosition></Measurement>",
                f64::from(f) * 0.01
            )
        })
        .collect();
    let xml = format!(
        "<MMM version=\"2.0\"><Motion name=\"m\"><Sensors>\
         <Sensor type=\"MoCapMarker\" version=\"1.0\"><Configuration/><Data>{frames}</Data></Sensor>\
         <Sensor type=\"Events\" version=\"1.0\"><Configuration><TimeOffset unit=\"s\">0</TimeOffset>\
         </Configuration><Data>{events}</Data></Sensor></Sensors></Motion></MMM>"
    );
    let (input, output) = (dir.path().join("m.xml"), dir.path().join("m.c3d"));
    std::fs::write(&input, xml).expect("write");
    let out = mmm(&["convert", s(&input), "-o", s(&output)]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("warning[data_dropped]"));
    assert_eq!(
        read_back_c3d(&output)["events"].as_array().map(Vec::len),
        Some(255)
    );
}
