//! `mmm view` (checked in headless Chromium when installed), `mmm plot` and the demo's page.
//!
//! Chromium: the test uses `$MMM_CHROMIUM`, else `chromium` or `chromium-browser` on PATH. Without
//! one it is skipped, unless `MMM_REQUIRE_CHROMIUM` is set (`.ci/run` installs Debian's
//! `chromium` and sets it), in which case a missing browser fails the test.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{mmm, s};

fn wave() -> PathBuf {
    mmm_testdata::fixture("wave.xml")
}

fn chromium() -> Option<PathBuf> {
    let candidates = std::env::var_os("MMM_CHROMIUM")
        .map(PathBuf::from)
        .into_iter()
        .chain(["chromium", "chromium-browser"].map(PathBuf::from));
    for candidate in candidates {
        let found = Command::new(&candidate).arg("--version").output();
        if found.is_ok_and(|o| o.status.success()) {
            return Some(candidate);
        }
    }
    if std::env::var_os("MMM_REQUIRE_CHROMIUM").is_some() {
        panic!("MMM_REQUIRE_CHROMIUM is set but no chromium was found");
    }
    eprintln!("skipping: no chromium (install Debian's chromium, or set MMM_CHROMIUM)");
    None
}

/// Run headless Chromium on a local page with a virtual-time budget.
fn headless(browser: &Path, profile: &Path, page: &Path, budget_ms: u32, extra: &[&str]) -> String {
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--virtual-time-budget={budget_ms}"))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("run chromium");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The frame the page shows (`<body data-frame="N" …>` in the dumped DOM).
fn shown_frame(dom: &str) -> usize {
    let at = dom.find("data-frame=\"").expect("data-frame in the DOM") + "data-frame=\"".len();
    dom[at..]
        .split('"')
        .next()
        .unwrap()
        .parse()
        .expect("frame number")
}

#[test]
fn view_writes_one_self_contained_page() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("wave.html");
    let out = mmm(&["view", s(&wave()), "-o", s(&page)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("\"skeletons\":[{\"name\":\"wave\""));
    assert!(html.contains("MARKER_") || html.contains("\"markers\":[{"));
    for remote in ["http:", "https:", "src=", "<link", "import("] {
        assert!(!html.contains(remote), "the page must not load {remote}");
    }
}

#[test]
fn view_plays_in_headless_chromium() {
    let Some(browser) = chromium() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("wave.html");
    assert!(mmm(&["view", s(&wave()), "-o", s(&page)]).status.success());
    let profile = dir.path().join("profile");
    let early = shown_frame(&headless(&browser, &profile, &page, 200, &["--dump-dom"]));
    let later = shown_frame(&headless(&browser, &profile, &page, 1200, &["--dump-dom"]));
    // wave.xml: 50 Hz, 101 frames; 1.2 s of play is about frame 60.
    assert!(
        later > early && later >= 30,
        "frames advance: {early} then {later}"
    );

    let shot = dir.path().join("wave.png");
    let screenshot = format!("--screenshot={}", shot.display());
    headless(
        &browser,
        &profile,
        &page,
        600,
        &[&screenshot, "--window-size=900,700"],
    );
    let (width, height, rgb) = decode_rgb(&shot);
    assert_eq!((width, height), (900, 700));
    // The skeleton is drawn in #2358a6 and the markers in #e07b00: both must be on screen.
    let near = |c: [u8; 3]| {
        rgb.chunks(3)
            .filter(|p| p.iter().zip(c).all(|(&a, b)| a.abs_diff(b) < 40))
            .count()
    };
    assert!(near([0x23, 0x58, 0xa6]) > 500, "skeleton pixels");
    assert!(near([0xe0, 0x7b, 0x00]) > 100, "marker pixels");
}

fn decode_rgb(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let rgb = buf[..info.buffer_size()]
        .chunks(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, rgb)
}

#[test]
fn view_shows_a_capture_and_a_real_legacy_motion() {
    let Some(trc) = mmm_testdata::corpus(
        "text/opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc",
    ) else {
        return;
    };
    let legacy = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (input, want) in [(&trc, "\"markers\":[{"), (&legacy, "\"skeletons\":[{")] {
        let page = dir.path().join("p.html");
        let out = mmm(&["view", s(input), "-o", s(&page)]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            std::fs::read_to_string(&page).unwrap().contains(want),
            "{input:?}"
        );
    }
    let broken = mmm_testdata::corpus("text/btkdata/Input/TRCSamples/Truncated.trc").unwrap();
    let page = dir.path().join("broken.html");
    let out = mmm(&["view", s(&broken), "-o", s(&page)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!page.exists());
}

#[test]
fn plot_draws_joint_angles_as_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("angles.svg");
    let out = mmm(&[
        "plot",
        s(&wave()),
        "--joints",
        "RSx_joint,REx_joint",
        "-o",
        s(&svg),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("RSx_joint") && text.contains("REx_joint"));
    assert_eq!(text.matches("<polyline").count(), 2);

    let png = dir.path().join("angles.png");
    assert!(mmm(&["plot", s(&wave()), "-o", s(&png)]).status.success());
    let (width, height, rgb) = decode_rgb(&png);
    assert_eq!((width, height), (960, 540));
    assert!(rgb.iter().any(|&v| v < 100), "curves drawn");

    let bad = mmm(&["plot", s(&wave()), "--joints", "Nope_joint", "-o", s(&svg)]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("Nope_joint"));
}

#[test]
fn plot_draws_the_per_frame_errors_of_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report.json");
    std::fs::write(
        &report,
        r#"{"frames": 3, "per_frame": {"time_s": [0, 0.01, 0.02], "rmse_mm": [1.5, 2, 1], "max_mm": [3, 4, 2]}}"#,
    )
    .unwrap();
    let svg = dir.path().join("err.svg");
    let out = mmm(&["plot", s(&report), "-o", s(&svg)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("rmse_mm") && text.contains("error (mm)") && text.contains("time (s)"));
    std::fs::write(&report, r#"{"rmse_mm": 2}"#).unwrap();
    let out = mmm(&["plot", s(&report), "-o", s(&svg)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("per_frame"));
}

#[test]
fn demo_writes_the_html_view() {
    let dir = tempfile::tempdir().unwrap();
    let out = mmm(&["demo", "-o", s(dir.path())]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("wave.html"));
    let html = std::fs::read_to_string(dir.path().join("wave.html")).unwrap();
    assert!(html.contains("\"skeletons\":[{"));
}
