#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::*;
use crate::scratch::Scratch;
use crate::LinkPose;

fn model(xml: &str) -> MjcfModel {
    read_str(xml, MimicMode::Enforce).unwrap_or_else(|e| panic!("{e}"))
}

/// `<mujoco>` around a `<worldbody>` holding `bodies`, after `head`.
fn doc(head: &str, bodies: &str) -> String {
    format!("<mujoco model=\"t\">{head}<worldbody>{bodies}</worldbody></mujoco>")
}

fn poses(m: &MjcfModel, q: &[f64]) -> Vec<(String, LinkPose)> {
    let mut ws = m.robot.tree().workspace();
    let base = m
        .robot
        .floating_base()
        .map_or_else(RigidTransform::identity, |b| b.rest_mm);
    m.robot.link_poses_from(&base, q, &mut ws)
}

fn pose(m: &MjcfModel, q: &[f64], link: &str) -> LinkPose {
    poses(m, q)
        .into_iter()
        .find(|(n, _)| n == link)
        .unwrap_or_else(|| panic!("no link {link}"))
        .1
}

fn close(a: &Matrix3<f64>, b: &Matrix3<f64>) -> bool {
    (a - b).amax() < 1e-12
}

fn err(xml: &str) -> MjcfError {
    read_str(xml, MimicMode::Enforce).expect_err("an error")
}

#[test]
fn angles_are_degrees_unless_the_compiler_says_radian() {
    let body = r#"<body name="b"><joint name="j" range="-90 90" ref="90"/><geom size="1"/></body>"#;
    let m = model(&doc("", body));
    assert!((m.robot.tree().upper_limits()[0] - FRAC_PI_2).abs() < 1e-15);
    assert!((m.joints[0].reference - FRAC_PI_2).abs() < 1e-15);
    assert_eq!(m.joints[0].range, Some([-FRAC_PI_2, FRAC_PI_2]));
    let m = model(&doc(r#"<compiler angle="radian"/>"#, body));
    assert_eq!(m.robot.tree().upper_limits(), [90.0]);
    // autolimits: a range limits the joint unless limited="false"; autolimits="false" needs
    // limited="true".
    let free = body.replace("range=", "limited=\"false\" range=");
    assert_eq!(model(&doc("", &free)).joints[0].range, None);
    let off = r#"<compiler autolimits="false"/>"#;
    assert_eq!(model(&doc(off, body)).joints[0].range, None);
    let on = body.replace("range=", "limited=\"true\" range=");
    assert!(model(&doc(off, &on)).joints[0].range.is_some());
}

#[test]
fn defaults_classes_and_childclass_are_inherited_in_mujocos_order() {
    let head = r#"<default>
        <joint axis="1 0 0" range="-1 1"/>
        <default class="a"><joint axis="0 1 0"/>
          <default class="b"><joint range="-2 2"/></default>
        </default>
        <default class="c"><joint type="slide"/><site pos="0 0 1"/></default>
      </default><compiler angle="radian"/>"#;
    let bodies = r#"<body name="p" childclass="b">
        <joint name="j1"/>
        <joint name="j2" class="c"/>
        <joint name="j3" axis="0 0 1" range="-3 3"/>
        <site name="s" class="c"/>
        <body name="q"><joint name="j4"/></body>
      </body>
      <body name="r"><joint name="j5"/></body>"#;
    let m = model(&doc(head, bodies));
    let tree = m.robot.tree();
    let axis = |j: &str| tree.node(tree.node_index(j).unwrap()).joint.axis().unwrap();
    // j1: class b (childclass) → axis from a, range from b.
    assert_eq!(axis("j1").into_inner(), Vector3::y());
    assert_eq!(m.joints[0].range, Some([-2.0, 2.0]));
    // j2: its own class c: a slide along main's axis with main's range.
    assert_eq!(m.joints[1].kind, MjcfJointKind::Slide);
    assert_eq!(axis("j2").into_inner(), Vector3::x());
    assert_eq!(m.joints[1].range, Some([-1.0, 1.0]));
    // j3: the element's attributes win.
    assert_eq!(axis("j3").into_inner(), Vector3::z());
    assert_eq!(m.joints[2].range, Some([-3.0, 3.0]));
    // j4: childclass reaches nested bodies; j5 outside it has main's defaults.
    assert_eq!(axis("j4").into_inner(), Vector3::y());
    assert_eq!(axis("j5").into_inner(), Vector3::x());
    assert_eq!(m.joints[4].range, Some([-1.0, 1.0]));
    // The site takes its pos from class c.
    assert_eq!(
        m.sites[0].local_mm.translation.vector,
        Vector3::new(0.0, 0.0, 1000.0)
    );
}

#[test]
fn every_orientation_form_gives_the_same_rotation() {
    let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2).matrix();
    for orientation in [
        r#"quat="1 0 0 1""#,
        r#"axisangle="0 0 2 90""#,
        r#"euler="0 0 90""#,
        r#"xyaxes="0 2 0 -1 0.5 0""#,
    ] {
        let m = model(&doc(
            "",
            &format!(r#"<body name="b" pos="1 2 3" {orientation}/>"#),
        ));
        let b = pose(&m, &[], "b");
        assert!(close(&b.rotation, &rz), "{orientation}: {}", b.rotation);
        assert!((b.position_m - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-15);
    }
    // zaxis: the smallest rotation taking z to the given axis; opposite: π about x.
    let m = model(&doc("", r#"<body name="b" zaxis="1 0 0"/>"#));
    let ry = *Rotation3::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2).matrix();
    assert!(close(&pose(&m, &[], "b").rotation, &ry));
    let m = model(&doc("", r#"<body name="b" zaxis="0 0 -1"/>"#));
    let rx = *Rotation3::from_axis_angle(&Vector3::x_axis(), PI).matrix();
    assert!(close(&pose(&m, &[], "b").rotation, &rx));
    // eulerseq: lower case rotates about the moving axes (Rx·Ry), upper case about fixed ones
    // (Ry·Rx).
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
    for (seq, expected) in [("xyz", rx * ry), ("XYZ", ry * rx)] {
        let head = format!(r#"<compiler eulerseq="{seq}"/>"#);
        let m = model(&doc(&head, r#"<body name="b" euler="90 90 0"/>"#));
        assert!(
            close(&pose(&m, &[], "b").rotation, expected.matrix()),
            "{seq}"
        );
    }
    // Two forms on one element are an error naming the second.
    let e = err(&doc("", r#"<body name="b" quat="1 0 0 0" euler="0 0 1"/>"#));
    assert!(
        matches!(&e, MjcfError::Attribute { attribute, .. } if attribute == "euler"),
        "{e}"
    );
}

#[test]
fn frames_compose_into_their_children() {
    let bodies = r#"<frame pos="1 0 0" euler="0 0 90"><frame pos="0 1 0">
        <body name="b" pos="0 0 1"><site name="s" pos="1 0 0"/></body></frame></frame>"#;
    let m = model(&doc("", bodies));
    let b = pose(&m, &[], "b");
    // (1,0,0) + Rz(90°)·((0,1,0) + (0,0,1)) = (0, 0, 1)
    assert!(
        (b.position_m - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-12,
        "{}",
        b.position_m
    );
    let s = pose(&m, &[], "s");
    assert!((s.position_m - Vector3::new(0.0, 1.0, 1.0)).norm() < 1e-12);
}

#[test]
fn hinge_anchor_and_ref_slide_and_several_joints_in_one_body() {
    let bodies = r#"<body name="b">
        <joint name="h" pos="1 0 0" axis="0 0 1" ref="0.5"/>
        <joint name="s" type="slide" axis="0 0 1" range="0 0.1" ref="0.02"/>
        <site name="tip"/></body>"#;
    let m = model(&doc(r#"<compiler angle="radian"/>"#, bodies));
    assert_eq!(m.robot.joint_names().collect::<Vec<_>>(), ["h", "s"]);
    assert_eq!(m.robot.tree().upper_limits(), [f64::INFINITY, 100.0]);
    assert_eq!((m.joints[1].qposadr, m.nq), (1, 2));
    // At q = ref the body is where the file puts it.
    assert!(pose(&m, &[0.5, 20.0], "b").position_m.norm() < 1e-12);
    // A quarter turn about the anchor (1, 0, 0) moves the origin to (1, -1, 0); the slide lifts it.
    let b = pose(&m, &[0.5 + FRAC_PI_2, 70.0], "b");
    assert!(
        (b.position_m - Vector3::new(1.0, -1.0, 0.05)).norm() < 1e-12,
        "{}",
        b.position_m
    );
    // The body frame (not the anchor frame) is the link; its site coincides with it.
    assert_eq!(pose(&m, &[0.5 + FRAC_PI_2, 70.0], "tip"), b);
}

#[test]
fn a_free_joint_is_the_floating_base() {
    let bodies = r#"<body name="pelvis" pos="0 0 1" quat="0 0 0 1"><freejoint/>
        <body name="leg" pos="0 0 -0.5"><joint/></body></body>"#;
    let m = model(&doc("", bodies));
    let base = m.robot.floating_base().unwrap();
    assert_eq!(base.joint, "#0");
    assert_eq!(
        base.rest_mm.translation.vector,
        Vector3::new(0.0, 0.0, 1000.0)
    );
    assert_eq!(m.robot.joint_names().collect::<Vec<_>>(), ["#1"]);
    assert_eq!((m.joints[1].qposadr, m.nq), (7, 8));
    assert_eq!(m.bodies, ["world", "pelvis", "leg"]);
    assert!(!m.robot.links().iter().any(|(n, _)| n == "world"));
    let leg = pose(&m, &[0.0], "leg");
    assert!((leg.position_m - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
    let values = [(
        "#0",
        crate::JointValue::Numbers(vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
    )];
    let config = crate::Configuration::new(&m.robot, values).unwrap();
    let mut ws = m.robot.tree().workspace();
    let at = m.robot.link_poses_from(&config.base_mm, &config.q, &mut ws);
    let leg = at.iter().find(|(n, _)| n == "leg").unwrap().1;
    assert!((leg.position_m - Vector3::new(1.0, 0.0, -0.5)).norm() < 1e-12);
    // Refused: a free joint below the top level, two of them, a body beside it.
    let nested = doc(
        "",
        r#"<body name="a"><body name="b"><freejoint/></body></body>"#,
    );
    assert!(matches!(err(&nested), MjcfError::Unsupported { .. }));
    let beside = doc("", &format!(r#"{bodies}<body name="table"/>"#));
    let e = err(&beside);
    assert!(e.to_string().contains("body[table]"), "{e}");
}

#[test]
fn joint_equalities_become_mimics() {
    let xml = r#"<mujoco><compiler angle="radian"/><worldbody><body name="b">
        <joint name="a" range="-1 1"/><joint name="m" axis="0 1 0" ref="0.25"/>
        <joint name="s" type="slide"/></body></worldbody>
        <equality><joint joint1="m" joint2="a" polycoef="0.1 2 0 0 0"/>
        <joint joint1="s" joint2="a" polycoef="0 0.5"/></equality></mujoco>"#;
    let m = model(xml);
    let tree = m.robot.tree();
    assert_eq!(m.robot.joint_names().collect::<Vec<_>>(), ["a"]);
    let mimic = tree.node(tree.node_index("m").unwrap()).mimic.unwrap();
    // m − 0.25 = 0.1 + 2 a
    assert!(
        mimic.multiplier == 2.0 && (mimic.offset - 0.35).abs() < 1e-15,
        "{mimic:?}"
    );
    assert_eq!(tree.node(mimic.source).name, "a");
    // A slide coupled to a hinge: 0.5 m per rad = 500 mm per rad.
    let slide = tree.node(tree.node_index("s").unwrap()).mimic.unwrap();
    assert_eq!(slide.multiplier, 500.0);
    let independent = read_str(xml, MimicMode::Independent).unwrap();
    assert_eq!(independent.robot.dof_count(), 3);
    let nonlinear = xml.replace("0.1 2 0 0 0", "0 1 0.5 0 0");
    let e = err(&nonlinear);
    assert!(
        matches!(e, MjcfError::Unsupported { .. }) && e.to_string().contains("nonlinear"),
        "{e}"
    );
    let e = err(&xml.replace(
        r#"joint2="a" polycoef="0.1"#,
        r#"joint2="zz" polycoef="0.1"#,
    ));
    assert!(e.to_string().contains("zz"), "{e}");
}

#[test]
fn unnamed_elements_get_mujoco_ids_and_names_never_collide() {
    let bodies =
        r#"<body><joint/><site/><body name="x"><joint name="x"/><site name="x"/></body></body>"#;
    let m = model(&doc("", bodies));
    assert_eq!(m.bodies, ["world", "#1", "x"]);
    assert_eq!(
        m.joints.iter().map(|j| j.key.as_str()).collect::<Vec<_>>(),
        ["#0", "x"]
    );
    assert_eq!(
        m.sites.iter().map(|s| s.key.as_str()).collect::<Vec<_>>(),
        ["#0", "x"]
    );
    let links: Vec<&str> = m.robot.links().iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(links, ["world", "#1", "x", "site:#0", "site:x"]);
    assert_eq!(m.robot.joint_names().collect::<Vec<_>>(), ["#0", "x"]);
}

#[test]
fn geoms_are_kept_for_drawing_with_their_mesh_files() {
    let head = r#"<asset><mesh file="parts/Thigh.STL"/><mesh name="shin" file="s.obj"/></asset>
        <default><default class="v"><geom type="mesh"/></default></default>"#;
    let bodies = r#"<geom type="plane" size="1 1 0.1"/><body name="b" childclass="v">
        <geom mesh="Thigh"/><geom class="v" mesh="shin" pos="0 0 1"/>
        <geom type="capsule" size="0.1" fromto="0 0 0 0 0 -1"/></body>"#;
    let m = model(&doc(head, bodies));
    let g = &m.geoms;
    assert_eq!(g.len(), 4);
    assert_eq!((g[0].body.as_str(), g[0].kind.as_str()), ("world", "plane"));
    assert_eq!(g[1].mesh_file.as_deref(), Some("parts/Thigh.STL"));
    assert_eq!(
        (g[2].kind.as_str(), g[2].mesh_file.as_deref()),
        ("mesh", Some("s.obj"))
    );
    assert_eq!(g[3].size, [0.1, 0.5]);
    assert!((g[3].local_mm.translation.vector - Vector3::new(0.0, 0.0, -500.0)).norm() < 1e-9);
}

#[test]
fn includes_are_spliced_relative_to_the_model() {
    let dir = Scratch::new("mjcf-include");
    std::fs::create_dir_all(dir.0.join("parts")).unwrap();
    std::fs::write(
        dir.0.join("main.xml"),
        r#"<mujoco model="m"><include file="parts/defaults.xml"/><worldbody>
           <body name="b"><include file="parts/joint.xml"/></body></worldbody></mujoco>"#,
    )
    .unwrap();
    std::fs::write(
        dir.0.join("parts/defaults.xml"),
        r#"<mujoco><compiler angle="radian"/><default><joint range="-2 2"/></default></mujoco>"#,
    )
    .unwrap();
    std::fs::write(
        dir.0.join("parts/joint.xml"),
        r#"<mujoco><joint name="j"/></mujoco>"#,
    )
    .unwrap();
    let m = read_file(dir.0.join("main.xml"), MimicMode::Enforce).unwrap();
    assert_eq!(m.robot.tree().upper_limits(), [2.0]);
    assert!(matches!(m.robot.source(), RobotSource::File(_)));
    // A missing include, an include cycle and an include in a string are typed errors.
    std::fs::write(
        dir.0.join("parts/joint.xml"),
        r#"<mujoco><include file="gone.xml"/></mujoco>"#,
    )
    .unwrap();
    let e = read_file(dir.0.join("main.xml"), MimicMode::Enforce).unwrap_err();
    assert!(
        matches!(e, MjcfError::Include { .. }) && e.to_string().contains("gone.xml"),
        "{e}"
    );
    std::fs::write(
        dir.0.join("loop.xml"),
        r#"<mujoco><include file="loop.xml"/></mujoco>"#,
    )
    .unwrap();
    let e = read_file(dir.0.join("loop.xml"), MimicMode::Enforce).unwrap_err();
    assert!(e.to_string().contains("deeper than 8"), "{e}");
    let e = err(r#"<mujoco><include file="x.xml"/></mujoco>"#);
    assert!(matches!(e, MjcfError::Include { .. }), "{e}");
}

#[test]
fn errors_name_the_file_the_place_and_the_problem() {
    let e = err(&doc(
        "",
        r#"<body name="pelvis"><joint/><joint/><joint axis="0 x 1"/></body>"#,
    ));
    let text = e.to_string();
    assert!(
        text.starts_with(
            "<string>: mujoco/worldbody/body[pelvis]/joint[2]: attribute `axis=\"0 x 1\"`"
        ),
        "{text}"
    );
    let e = err(&doc(
        "",
        r#"<body name="b"><joint name="neck" type="ball"/></body>"#,
    ));
    assert!(
        matches!(e, MjcfError::Unsupported { .. }) && e.to_string().contains("`neck`"),
        "{e}"
    );
    let e = err(&doc("", r#"<body name="b"><joint class="nope"/></body>"#));
    assert!(
        matches!(&e, MjcfError::UnknownClass { class, .. } if class == "nope"),
        "{e}"
    );
    let e = err(&doc("", r#"<body name="b" childclass="nope"/>"#));
    assert!(matches!(e, MjcfError::UnknownClass { .. }), "{e}");
    let e = err(&doc("", r#"<body name="b" pos="0 0"/>"#));
    assert!(e.to_string().contains("expected 3 finite numbers"), "{e}");
    let e = err(&doc("", r#"<body name="b"><joint range="1 -1"/></body>"#));
    assert!(e.to_string().contains("range"), "{e}");
    assert!(matches!(
        err("<robot name='r'/>"),
        MjcfError::File(crate::FileError::WrongRoot { .. })
    ));
    assert!(matches!(
        err("<mujoco><worldbody>"),
        MjcfError::File(crate::FileError::Xml { .. })
    ));
    let e = err(&doc("", r#"<body name="b"/><body name="b"/>"#));
    assert!(e.to_string().contains("used twice"), "{e}");
    let e = err(&doc("", r#"<replicate count="2"><body/></replicate>"#));
    assert!(matches!(e, MjcfError::Unsupported { .. }), "{e}");
}

/// The fuzz target's seed: a small model with most features.
const SEED: &str = include_str!("../../../fuzz/seeds/mjcf/arm.xml");

#[test]
fn the_fuzz_seed_loads() {
    let m = model(SEED);
    assert_eq!(m.robot.name(), "seed_arm");
    assert_eq!(
        m.robot.joint_names().collect::<Vec<_>>(),
        ["shoulder", "wrist", "finger_a"]
    );
    assert_eq!(
        m.robot.floating_base().map(|b| b.joint.as_str()),
        Some("root")
    );
    assert_eq!((m.nq, m.sites.len(), m.geoms.len()), (11, 2, 3));
}

/// What the fuzz target does, on every truncation and a byte flip at every offset of the seed.
#[test]
fn every_truncation_and_byte_flip_is_an_error_or_a_model_never_a_panic() {
    let xml = SEED;
    let bytes = xml.as_bytes();
    for cut in 0..bytes.len() {
        let _ = read_str(&String::from_utf8_lossy(&bytes[..cut]), MimicMode::Enforce);
    }
    const NASTY: [u8; 9] = [b'<', b'>', b'"', b'/', b' ', b'0', b'-', b'e', b'.'];
    for at in 0..bytes.len() {
        let mut flipped = bytes.to_vec();
        flipped[at] = NASTY[at % NASTY.len()];
        let _ = read_str(&String::from_utf8_lossy(&flipped), MimicMode::Independent);
    }
}

#[test]
fn deep_nesting_is_an_error() {
    let n = 100_000;
    let xml = format!(
        "<mujoco><worldbody>{}{}</worldbody></mujoco>",
        "<body>".repeat(n),
        "</body>".repeat(n)
    );
    assert!(matches!(
        err(&xml),
        MjcfError::File(crate::FileError::Xml { .. })
    ));
}

/// Hostile width: many distinct elements, classes and equalities finish quickly.
#[test]
fn wide_documents_finish_fast() {
    let n = 50_000;
    let started = std::time::Instant::now();
    let elements: String = (0..n).map(|i| format!("<x{i}/>")).collect();
    let bodies: String = (0..n)
        .map(|i| format!("<body name=\"b{i}\"><joint name=\"j{i}\"/></body>"))
        .collect();
    let equalities: String = (1..n)
        .map(|i| format!("<joint joint1=\"j{i}\" joint2=\"j0\"/>"))
        .collect();
    let xml = format!(
        "<mujoco><worldbody>{elements}{bodies}</worldbody><equality>{equalities}</equality></mujoco>"
    );
    let m = model(&xml);
    assert_eq!(m.robot.dof_count(), 1);
    assert!(
        started.elapsed().as_secs_f64() < 30.0,
        "{:?}",
        started.elapsed()
    );
}
