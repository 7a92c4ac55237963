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
    headless_url(browser, profile, &url(page, ""), budget_ms, extra)
}

/// `mmm view INPUT -o PAGE`, which must succeed: the page's HTML and the command's stderr.
fn view(input: &Path, page: &Path) -> (String, String) {
    let out = mmm(&["view", s(input), "-o", s(page)]);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    (std::fs::read_to_string(page).unwrap(), stderr)
}

/// The `file://` address of a page with a hash (`#t=0.5&hide=1`, which the page honours).
fn url(page: &Path, hash: &str) -> String {
    format!("file://{}{hash}", page.display())
}

/// Run headless Chromium on an address with a virtual-time budget.
fn headless_url(
    browser: &Path,
    profile: &Path,
    url: &str,
    budget_ms: u32,
    extra: &[&str],
) -> String {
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
        .arg(url)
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
    let (html, _) = view(&wave(), &page);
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

/// A screenshot of `url` (900 × 700), after the page has run 600 ms of virtual time.
struct Shot {
    width: usize,
    rgb: Vec<u8>,
}

/// The 3-D view's height in a 900 × 700 window without plots: the window less the 44 px bar.
const VIEW_HEIGHT: usize = 656;

impl Shot {
    fn take(browser: &Path, dir: &Path, url: &str) -> Shot {
        let shot = dir.join("shot.png");
        let _ = std::fs::remove_file(&shot);
        let screenshot = format!("--screenshot={}", shot.display());
        // A profile per shot: a browser just closed may still hold the last one.
        static SHOTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = SHOTS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let profile = dir.join(format!("profile-shot-{n}"));
        headless_url(
            browser,
            &profile,
            url,
            600,
            &[&screenshot, "--window-size=900,700"],
        );
        let (width, height, rgb) = decode_rgb(&shot);
        assert_eq!((width, height), (900, 700), "{url}");
        Shot {
            width: width as usize,
            rgb,
        }
    }

    /// Pixels of the 3-D view within 40 of `colour` in every channel.
    fn near(&self, colour: [u8; 3]) -> usize {
        self.pixels()
            .filter(|p| p.iter().zip(colour).all(|(&a, b)| a.abs_diff(b) < 40))
            .count()
    }

    /// Pixels of the 3-D view darker than 90 in every channel (labels; the overlays' text too).
    fn dark(&self) -> usize {
        self.pixels().filter(|p| p.iter().all(|&v| v < 90)).count()
    }

    fn pixels(&self) -> impl Iterator<Item = &[u8]> {
        self.rgb[..3 * self.width * VIEW_HEIGHT].chunks(3)
    }
}

const SKELETON_BLUE: [u8; 3] = [0x23, 0x58, 0xa6];
const MARKER_ORANGE: [u8; 3] = [0xe0, 0x7b, 0x00];
const SECOND_GREEN: [u8; 3] = [0x2a, 0x8a, 0x3e];

/// The page ran without a script error (`<body data-errors="0">`, counted by the page).
/// A loaded machine (the CI's 2 cores running tests in parallel) may need more virtual time
/// before the first draw, and a browser just closed may still hold its profile: each try has a
/// profile of its own and a larger budget, until the page says it is drawn.
fn assert_no_script_errors(browser: &Path, dir: &Path, url: &str) {
    let mut dom = String::new();
    for budget_ms in [300, 2_000, 8_000] {
        let profile = dir.join(format!("profile-{budget_ms}"));
        dom = headless_url(browser, &profile, url, budget_ms, &["--dump-dom"]);
        if dom.contains("data-ready=\"1\"") {
            break;
        }
    }
    assert!(dom.contains("data-errors=\"0\""), "{url}: script errors");
    assert!(dom.contains("data-ready=\"1\""), "{url}: never drawn");
}

/// Issue 18: the camera fits the whole walk, so the subject never leaves the view.
#[test]
fn the_fitted_pig_walk_stays_in_view_from_start_to_end() {
    let Some(c3d) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let Some(browser) = chromium() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let walk = dir.path().join("walk.xml");
    let out = mmm(&[
        "convert",
        s(&c3d),
        "-o",
        s(&walk),
        "--marker-set",
        "plug-in-gait",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = dir.path().join("walk.html");
    let (html, _) = view(&walk, &page);
    // Plug-in Gait's segment axes and centre of mass are model outputs (hidden by default), and
    // the capture's gait events are on the slider.
    assert!(html.contains(r#""outputs":[3"#) || html.contains(r#""outputs":["#));
    assert!(html.contains("\"Foot Strike\""));
    for at in ["0", "0.5", "1"] {
        let shot = Shot::take(&browser, dir.path(), &url(&page, &format!("#t={at}")));
        assert!(shot.near(SKELETON_BLUE) > 150, "t={at}: skeleton pixels");
        assert!(shot.near(MARKER_ORANGE) > 50, "t={at}: marker pixels");
    }
    assert_no_script_errors(&browser, dir.path(), &url(&page, "#t=0.5&follow=1"));
}

/// Issue 18: a human and its G1 motion in one page (the demo's `wave_g1.html`), each its own
/// colour; hiding one removes its colour; labels appear on toggle.
#[test]
fn a_human_and_its_robot_share_a_page_with_a_legend_and_labels() {
    let Some(browser) = chromium() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = mmm(&["demo", "-o", s(dir.path())]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = dir.path().join("wave_g1.html");
    let both = Shot::take(&browser, dir.path(), &url(&page, "#t=0.5"));
    assert!(both.near(SKELETON_BLUE) > 300, "human");
    assert!(both.near(SECOND_GREEN) > 300, "robot");
    let human = Shot::take(&browser, dir.path(), &url(&page, "#t=0.5&hide=1"));
    assert!(human.near(SKELETON_BLUE) > 300, "human still shown");
    assert_eq!(
        human.near(SECOND_GREEN),
        0,
        "the hidden robot's colour is gone"
    );
    let robot = Shot::take(&browser, dir.path(), &url(&page, "#t=0.5&hide=0"));
    assert!(robot.near(SECOND_GREEN) > 300);
    assert!(
        robot.near(SKELETON_BLUE) < 20,
        "the hidden human's colour is gone"
    );
    let labelled = Shot::take(&browser, dir.path(), &url(&page, "#t=0.5&labels=1"));
    assert!(
        labelled.dark() > both.dark() + 500,
        "labels: {} dark pixels, {} without",
        labelled.dark(),
        both.dark()
    );
    let apart = Shot::take(&browser, dir.path(), &url(&page, "#t=0.5&offset=1500"));
    assert!(
        apart.near(SKELETON_BLUE) > 300 && apart.near(SECOND_GREEN) > 300,
        "side by side"
    );
    for page in ["wave_g1.html", "wave.html"] {
        assert_no_script_errors(&browser, dir.path(), &url(&dir.path().join(page), ""));
    }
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
    assert!(html.contains("\"plots\":[{\"title\":\"wave: joint angles\""));
    let both = std::fs::read_to_string(dir.path().join("wave_g1.html")).unwrap();
    assert!(both.contains("\"kind\":\"human\"") && both.contains("\"kind\":\"robot\""));
    let svg = std::fs::read_to_string(dir.path().join("wave_angles.svg")).unwrap();
    assert_eq!(svg.matches("<polyline").count(), 6);
}

/// `mmm view A B --plot … --report …`: several files on one page, curves under the view.
#[test]
fn view_shows_several_files_with_plots() {
    let dir = tempfile::tempdir().unwrap();
    let wave = wave();
    let report = dir.path().join("r.json");
    std::fs::write(
        &report,
        r#"{"per_frame": {"time_s": [0, 1], "rmse_mm": [1, 2]}}"#,
    )
    .unwrap();
    let page = dir.path().join("two.html");
    let args = [
        "view",
        s(&wave),
        s(&wave),
        "-o",
        s(&page),
        "--plot",
        "RSx_joint",
    ];
    let out = mmm(&[&args[..], &["--report", s(&report)]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(&page).unwrap();
    assert_eq!(html.matches("\"kind\":\"human\"").count(), 2);
    assert!(html.contains("\"motion\":1,"));
    assert!(html.contains("\"name\":\"RSx_joint\"") && html.contains("\"name\":\"rmse_mm\""));
    // An output that is one of the inputs, or the report, is refused before any work.
    let copy = dir.path().join("w.xml");
    std::fs::copy(&wave, &copy).unwrap();
    for args in [
        vec!["view", s(&wave), s(&copy), "-o", s(&copy)],
        vec!["view", s(&wave), "-o", s(&report), "--report", s(&report)],
    ] {
        assert_eq!(mmm(&args).status.code(), Some(2), "{args:?}");
    }
    assert_eq!(std::fs::read(&copy).unwrap(), std::fs::read(&wave).unwrap());
    let bad = mmm(&["view", s(&wave), "-o", s(&page), "--plot", "Nope_joint"]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("Nope_joint"));
}

/// A binary STL (written by the test) of the viewer's own box of `size_mm`, in metres.
fn stl_box(size_mm: [f64; 3]) -> Vec<u8> {
    let mesh = mmm_view::geometry::box_mesh(size_mm);
    let mut out = vec![0u8; 80];
    out.extend((mesh.triangles.len() as u32).to_le_bytes());
    for t in &mesh.triangles {
        out.extend([0u8; 12]);
        for &v in t {
            for c in mesh.vertices_mm[v as usize] {
                out.extend(((c / 1000.0) as f32).to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

/// A two-link robot: a torso as an STL mesh beside the URDF, an arm as a cylinder; and a
/// 1-second robot motion of it swinging the arm.
fn mesh_robot(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(dir.join("meshes/torso.stl"), stl_box([300.0, 200.0, 600.0])).unwrap();
    std::fs::write(
        dir.join("boxbot.urdf"),
        r#"<robot name="boxbot">
  <link name="torso"><visual><origin xyz="0 0 0.3"/><geometry><mesh filename="package://boxbot/meshes/torso.stl"/></geometry></visual></link>
  <link name="arm"><visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.04" length="0.5"/></geometry></visual></link>
  <joint name="shoulder" type="revolute"><parent link="torso"/><child link="arm"/>
    <origin xyz="0 0.15 0.55"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="10"/></joint>
</robot>"#,
    )
    .unwrap();
    boxbot_motion(dir, "boxbot.urdf")
}

/// A 1-second motion of the boxbot (model file `model`) swinging its `shoulder`.
fn boxbot_motion(dir: &Path, model: &str) -> PathBuf {
    let (mut pose, mut joints) = (String::new(), String::new());
    for k in 0..=50 {
        let t = k as f64 / 50.0;
        pose.push_str(&format!(
            "<Measurement timestep=\"{t}\"><RootPosition>{} 0 400</RootPosition><RootRotation>0 0 0</RootRotation></Measurement>\n",
            200.0 * t
        ));
        joints.push_str(&format!(
            "<Measurement timestep=\"{t}\"><JointPosition>{}</JointPosition></Measurement>\n",
            t * 1.5
        ));
    }
    let motion = dir.join("boxbot_motion.xml");
    std::fs::write(
        &motion,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<MMM version="2.0"><Motion name="boxbot" type="robot"><Model path="{model}"/><Sensors>
<Sensor type="ModelPose" name="ModelPose" version="1.0"><Configuration/><Data>{pose}</Data></Sensor>
<Sensor type="Kinematic" name="Kinematic" version="1.0"><Configuration><Joint name="shoulder"/></Configuration><Data>{joints}</Data></Sensor>
</Sensors></Motion></MMM>"#
        ),
    )
    .unwrap();
    motion
}

/// Issue 18: a robot's URDF shapes are drawn — the STL mesh beside the model and the cylinder —
/// instead of sticks; without the mesh file the torso is a stick again (with a note).
#[test]
fn a_mesh_robot_page_draws_its_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let motion = mesh_robot(dir.path());
    let page = dir.path().join("boxbot.html");
    let (html, _) = view(&motion, &page);
    assert!(
        html.contains("\"shapes\":[{\"point\":"),
        "shapes on the page"
    );
    assert_eq!(
        html.matches("\"point\":").count(),
        2,
        "torso mesh and arm cylinder"
    );
    let Some(browser) = chromium() else {
        return;
    };
    // The robot is the page's first motion (blue), flat-shaded: blue well above red and green.
    let shaded = |shot: &Shot| {
        shot.pixels()
            .filter(|p| {
                p[2] > 60 && p[2] as i32 > p[0] as i32 + 40 && p[2] as i32 > p[1] as i32 + 20
            })
            .count()
    };
    let meshes = Shot::take(&browser, dir.path(), &url(&page, "#t=0.5&view=front"));
    assert_no_script_errors(&browser, dir.path(), &url(&page, "#t=0.5"));
    std::fs::remove_file(dir.path().join("meshes/torso.stl")).unwrap();
    let out = mmm(&["view", s(&motion), "-o", s(&page)]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("torso.stl"));
    let sticks = Shot::take(&browser, dir.path(), &url(&page, "#t=0.5&view=front"));
    assert!(
        shaded(&meshes) > 3 * shaded(&sticks) + 2000,
        "mesh pixels: {} with the mesh, {} without",
        shaded(&meshes),
        shaded(&sticks)
    );
}

/// Issue 18: a shipped MJCF robot draws the primitive geoms of its compiled-in file (the G1's
/// foot spheres and cylinders; its meshes are not shipped, so those links stay sticks, silently).
#[test]
fn a_shipped_mjcf_robot_page_draws_its_primitive_geoms() {
    let dir = tempfile::tempdir().unwrap();
    let robot_motion = dir.path().join("g1.xml");
    let out = mmm(&[
        "retarget",
        s(&wave()),
        "--robot",
        "g1_mjcf",
        "-o",
        s(&robot_motion),
    ]);
    assert!(out.status.code() == Some(0) || out.status.code() == Some(3));
    let page = dir.path().join("g1.html");
    let (html, _) = view(&robot_motion, &page);
    assert!(
        html.matches("\"point\":").count() >= 4,
        "the G1's primitive geoms on the page"
    );
}

/// Issue 18: a Simox robot's `<Visualization><Primitives>` are drawn (a box in mm, a cylinder in
/// m); a node with only an Inventor file stays a stick, with a note naming the file.
#[test]
fn a_simox_robot_page_draws_its_primitives() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("boxbot.xml"),
        r#"<Robot Type="boxbot" RootNode="torso">
  <RobotNode name="torso">
    <Visualization><Primitives>
      <Box width="300" height="200" depth="600"><Transform><Translation x="0" y="0" z="300"/></Transform></Box>
    </Primitives></Visualization>
    <Child name="shoulder"/>
  </RobotNode>
  <RobotNode name="shoulder">
    <Transform><Translation x="0" y="150" z="550"/></Transform>
    <Joint type="revolute"><Axis x="0" y="1" z="0"/><Limits lo="-3" hi="3" units="radian"/></Joint>
    <Visualization><Primitives><Cylinder radius="0.04" height="0.5" units="m"/></Primitives></Visualization>
    <Child name="hand"/>
  </RobotNode>
  <RobotNode name="hand">
    <Visualization><File type="Inventor">hand.wrl</File></Visualization>
  </RobotNode>
</Robot>"#,
    )
    .unwrap();
    let motion = boxbot_motion(dir.path(), "boxbot.xml");
    let page = dir.path().join("boxbot.html");
    let (html, stderr) = view(&motion, &page);
    assert!(stderr.contains("hand.wrl"));
    assert_eq!(html.matches("\"point\":").count(), 2, "box and cylinder");
}
