use std::collections::HashMap;
use std::path::Path;

use nalgebra::Vector3;

use super::*;
use crate::kinematics::ModelPose;

/// A robot document around some `RobotNode`s, with root `R`.
fn robot(nodes: &str) -> String {
    format!("<?xml version='1.0'?>\n<Robot Type='t' RootNode='R'>\n{nodes}\n</Robot>")
}

fn load(nodes: &str) -> KinematicTree {
    load_str(&robot(nodes)).expect("loads")
}

fn problem(xml: &str) -> (SimoxProblem, Location) {
    match load_str(xml) {
        Err(SimoxError::Invalid { location, problem }) => (problem, *location),
        other => panic!("expected an invalid-model error, got {other:?}"),
    }
}

fn origin_mm(tree: &KinematicTree, q: &[f64], node: &str) -> Vector3<f64> {
    let mut ws = tree.workspace();
    tree.forward(&ModelPose::IDENTITY, q, &mut ws);
    ws.node_origin_mm(tree.node_index(node).expect(node)).coords
}

#[test]
fn matrix4x4_revolute_limits_physics_and_markers() {
    let tree = load(
        "<RobotNode name='R'><Child name='A'/></RobotNode>
         <RobotNode name='A'>
           <Transform><Matrix4x4 units='m'>
             <row1 c1='1' c2='0' c3='0' c4='0.1'/><row2 c1='0' c2='1' c3='0' c4='0'/>
             <row3 c1='0' c2='0' c3='1' c4='0.2'/><row4 c1='0' c2='0' c3='0' c4='1'/>
           </Matrix4x4></Transform>
           <joint TYPE='Revolute'><Axis x='0' y='2' z='0'/><Limits lo='-90' hi='45' unit='degree'/>
             <MaxVelocity value='-1'/></joint>
           <Physics><Mass value='500' units='g'/><CoM location='Custom' x='0' y='0' z='0.01' units='m'/>
             <InertiaMatrix/></Physics>
           <Sensor type='position' name='MARKER_M1'><Transform><Translation x='1' y='2' z='3'/></Transform></Sensor>
           <Sensor type='forcetorque'/>
           <Visualization><File type='inventor'>a.wrl</File></Visualization>
         </RobotNode>",
    );
    let a = tree.node(tree.node_index("A").expect("A"));
    assert_eq!(
        a.pre_transform_mm.translation.vector,
        Vector3::new(100.0, 0.0, 200.0)
    );
    assert_eq!(a.joint.axis().map(|x| x.into_inner()), Some(Vector3::y()));
    let deg = std::f64::consts::PI / 180.0;
    assert!((a.limits.lo + 90.0 * deg).abs() < 1e-12 && (a.limits.hi - 45.0 * deg).abs() < 1e-12);
    assert_eq!(a.mass_kg, Some(0.5));
    assert_eq!(a.com_mm, Some(Vector3::new(0.0, 0.0, 10.0)));
    assert_eq!(tree.point_count(), 1);
    assert_eq!(tree.point(0).name, "M1", "MARKER_ prefix removed");
    assert_eq!(tree.point(0).offset_mm, Vector3::new(1.0, 2.0, 3.0));
    assert_eq!(
        tree.joint_names().collect::<Vec<_>>(),
        ["A"],
        "a node without <Joint> is fixed"
    );
}

#[test]
fn transform_children_multiply_in_document_order() {
    let tree = load(
        "<RobotNode name='R'><Child name='A'/></RobotNode>
         <RobotNode name='A'><Transform>
           <Translation X='10' Y='0' Z='0' units='mm'/>
           <rollpitchyaw roll='0' pitch='0' yaw='90' units='degree'/>
           <translation x='0.01' y='0' z='0' unitsLength='m'/>
         </Transform><Child name='B'/></RobotNode>
         <RobotNode name='B'><Transform><DH a='5' d='1' theta='90' alpha='0' unitsangle='degree' unitslength='mm'/></Transform></RobotNode>",
    );
    // translate 10 along x, turn 90° about z, then 10 along the new x (= world y).
    assert!((origin_mm(&tree, &[], "A") - Vector3::new(10.0, 10.0, 0.0)).amax() < 1e-12);
    // DH: Rz(θ)·Tz(d)·Tx(a): a = 5 along x turned by A's 90° and θ's 90° = world −x.
    assert!((origin_mm(&tree, &[], "B") - Vector3::new(5.0, 10.0, 1.0)).amax() < 1e-12);
}

#[test]
fn matrix3x3_quaternion_and_rpy_rotations() {
    let tree = load(
        "<RobotNode name='R'><Child name='A'/><Child name='B'/><Child name='C'/></RobotNode>
         <RobotNode name='A'><Transform><Matrix3x3><row1 c1='0' c2='-1' c3='0'/><row2 c1='1' c2='0' c3='0'/>
           <row3 c1='0' c2='0' c3='1'/></Matrix3x3><Translation x='1' y='0' z='0'/></Transform></RobotNode>
         <RobotNode name='B'><Transform><Quaternion x='0' y='0' z='0.7071067811865476' w='0.7071067811865476'/>
           <trans x='1' y='0' z='0'/></Transform></RobotNode>
         <RobotNode name='C'><Transform><rpy roll='0' pitch='0' yaw='1.5707963267948966'/>
           <Translation x='1' y='0' z='0'/></Transform></RobotNode>",
    );
    for n in ["A", "B", "C"] {
        assert!(
            (origin_mm(&tree, &[], n) - Vector3::y()).amax() < 1e-12,
            "{n}"
        );
    }
}

#[test]
fn prismatic_offset_limitless_and_defaults() {
    let tree = load(
        "<RobotNode name='R'><Child name='P'/></RobotNode>
         <RobotNode name='P'><Joint type='prismatic' offset='5'><TranslationDirection x='0' y='0' z='-3'/>
           <Limits lo='0' hi='0.5' units='m'/></Joint><Child name='Q'/></RobotNode>
         <RobotNode name='Q'><Joint type='revolute' offset='1.5707963267948966'><Limits limitless='true' unit='radian'/></Joint>
           <Child name='S'/></RobotNode>
         <RobotNode name='S'><Transform><Translation x='1' y='0' z='0'/></Transform>
           <Joint type='revolute'/></RobotNode>",
    );
    let p = tree.node(tree.node_index("P").expect("P"));
    assert_eq!((p.limits.lo, p.limits.hi), (0.0, 500.0));
    let q = tree.node(tree.node_index("Q").expect("Q"));
    assert_eq!(q.limits, Limits::UNBOUNDED);
    assert_eq!(
        q.joint.axis().map(|a| a.into_inner()),
        Some(Vector3::z()),
        "default axis z"
    );
    let s = tree.node(tree.node_index("S").expect("S"));
    assert!(
        (s.limits.hi - std::f64::consts::PI).abs() < 1e-15,
        "default limits ±π"
    );
    // q = 0 still moves by the offsets: P 5 mm down, Q turned 90° so S's x offset points along y.
    let at_zero = origin_mm(&tree, &[0.0, 0.0, 0.0], "S");
    assert!(
        (at_zero - Vector3::new(0.0, 1.0, -5.0)).amax() < 1e-12,
        "{at_zero}"
    );
    let moved = origin_mm(&tree, &[2.0, 0.0, 0.0], "S");
    assert!(
        (moved - Vector3::new(0.0, 1.0, -7.0)).amax() < 1e-12,
        "{moved}"
    );
}

#[test]
fn propagate_joint_value_makes_a_mimic_and_chains_collapse() {
    let tree = load(
        "<RobotNode name='R'><Child name='A'/></RobotNode>
         <RobotNode name='A'><Joint type='revolute'><axis x='1' y='0' z='0'/><PropagateJointValue name='B' factor='2'/></Joint>
           <Child name='B'/></RobotNode>
         <RobotNode name='B'><Joint type='revolute'><PropagateJointValue name='C' factor='0.5'/></Joint><Child name='C'/></RobotNode>
         <RobotNode name='C'><Joint type='revolute'/></RobotNode>",
    );
    assert_eq!(tree.dof_count(), 1);
    let c = tree.node(tree.node_index("C").expect("C"));
    let m = c.mimic.expect("C mimics A");
    assert_eq!(
        (tree.node(m.source).name.as_str(), m.multiplier),
        ("A", 1.0)
    );
}

#[test]
fn attachment_and_names_with_spaces() {
    let tree = load(
        "<RobotNode name='R'/><RobotNode name='Hip Pitch'><Joint type='revolute'/></RobotNode>
         <Attachment><Parent name='R'/><Child name='Hip Pitch'/></Attachment>
         <RobotNodeSet name='All'><Node name='R'/></RobotNodeSet><Endeffector name='e'/>",
    );
    assert_eq!(tree.joint_index("Hip Pitch"), Some(0));
}

#[test]
fn visualization_bbox_com_is_unknown_and_joint_com_is_origin() {
    let tree = load(
        "<RobotNode name='R'><Physics><Mass value='2' units='kg'/><CoM location='VisualizationBBoxCenter'/></Physics>
           <Child name='A'/></RobotNode>
         <RobotNode name='A'><Physics><Mass value='1' unit='kg'/><CoM location='Joint'/></Physics></RobotNode>",
    );
    assert_eq!(tree.node(0).com_mm, None);
    assert_eq!(tree.node(1).com_mm, Some(Vector3::zeros()));
    assert_eq!(tree.total_mass_kg(), 3.0);
}

#[test]
fn object_model_loads() {
    let xml = "<Robot Type='unknown type' RootNode='root_banana_1_joint'>
        <RobotNode name='root_banana_1_joint'><Joint type='revolute'><axis x='0' y='0' z='1'/>
          <limits lo='0' hi='0' units='radian'/></Joint>
          <Sensor type='position' name='MARKER_b1r_01'><Transform><Matrix4x4 units='mm'>
            <row1 c1='1' c2='0' c3='0' c4='-11.6319'/><row2 c1='0' c2='1' c3='0' c4='80.3936'/>
            <row3 c1='0' c2='0' c3='1' c4='-11.1304'/><row4 c1='0' c2='0' c3='0' c4='1'/></Matrix4x4></Transform></Sensor>
        </RobotNode></Robot>";
    let tree = load_str(xml).expect("object");
    assert_eq!(tree.point_index("b1r_01"), Some(0));
    assert_eq!(
        tree.dof_count(),
        1,
        "the locked root joint stays a (locked) DoF"
    );
}

/// Includes resolved against a map of in-memory files.
fn read_map(files: &HashMap<&str, String>, path: &Path) -> Result<RobotDescription, SimoxError> {
    let read = |p: &Path| {
        let key = normalise(p).to_string_lossy().replace('\\', "/");
        files
            .get(key.as_str())
            .cloned()
            .ok_or_else(|| std::io::Error::from(std::io::ErrorKind::NotFound))
    };
    read_with(path, &read)
}

#[test]
fn child_from_robot_includes_resolve_relative_to_the_including_file() {
    let mut files = HashMap::new();
    files.insert(
        "dir/main.xml",
        robot("<RobotNode name='R'><Transform><Translation x='0' y='0' z='100'/></Transform>
               <ChildFromRobot><File importEEF='true'> parts/arm.xml </File></ChildFromRobot></RobotNode>"),
    );
    files.insert(
        "dir/parts/arm.xml",
        "<Robot Type='arm' RootNode='Arm Base'><RobotNode name='Arm Base'><Child name='Elbow L'/>
           <ChildFromRobot><File>../hand.xml</File></ChildFromRobot></RobotNode>
         <RobotNode name='Elbow L'><Joint type='revolute'/></RobotNode></Robot>"
            .to_owned(),
    );
    files.insert(
        "dir/hand.xml",
        "<Robot Type='hand' RootNode='Palm'><RobotNode name='Palm'><Transform><Translation x='1' y='0' z='0'/></Transform></RobotNode></Robot>"
            .to_owned(),
    );
    let tree = read_map(&files, Path::new("dir/main.xml"))
        .and_then(|d| d.to_tree())
        .expect("loads");
    let names: Vec<&str> = tree.nodes().iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["R", "Arm Base", "Elbow L", "Palm"]);
    assert_eq!(tree.node(3).parent, Some(1));
    assert!((origin_mm(&tree, &[0.0], "Palm") - Vector3::new(1.0, 0.0, 100.0)).amax() < 1e-12);
}

#[test]
fn include_errors_name_the_file() {
    let mut files = HashMap::new();
    files.insert(
        "a.xml",
        robot(
            "<RobotNode name='R'><ChildFromRobot><File>b.xml</File></ChildFromRobot></RobotNode>",
        ),
    );
    files.insert(
        "b.xml",
        "<Robot RootNode='B'><RobotNode name='B'><ChildFromRobot><File>a.xml</File></ChildFromRobot></RobotNode></Robot>"
            .to_owned(),
    );
    let err = read_map(&files, Path::new("a.xml")).expect_err("cycle");
    assert!(
        matches!(err.problem(), Some(SimoxProblem::IncludeCycle(_))),
        "{err}"
    );
    assert_eq!(
        err.location().and_then(|l| l.file.clone()),
        Some("b.xml".into())
    );

    files.insert("a.xml", robot("<RobotNode name='R'><ChildFromRobot><File>missing.xml</File></ChildFromRobot></RobotNode>"));
    let err = read_map(&files, Path::new("a.xml")).expect_err("missing");
    assert!(
        matches!(err.problem(), Some(SimoxProblem::Include { .. })),
        "{err}"
    );

    files.insert(
        "a.xml",
        robot(
            "<RobotNode name='R'><ChildFromRobot><File>c.xml</File></ChildFromRobot></RobotNode>",
        ),
    );
    files.insert(
        "c.xml",
        "<Robot RootNode='C'><RobotNode name='C'><Oops/></RobotNode></Robot>".to_owned(),
    );
    let err = read_map(&files, Path::new("a.xml")).expect_err("bad include");
    let loc = err.location().expect("location");
    assert_eq!((loc.file.clone(), loc.line), (Some("c.xml".into()), 1));
    assert_eq!(loc.element_path, "Robot/RobotNode[@name='C']/Oops");

    let (p, _) = problem(&robot(
        "<RobotNode name='R'><ChildFromRobot><File>x.xml</File></ChildFromRobot></RobotNode>",
    ));
    assert_eq!(p, SimoxProblem::IncludeWithoutFile);
    let (p, _) = problem(&robot("<RobotNode name='R'><ChildFromRobot/></RobotNode>"));
    assert_eq!(p, SimoxProblem::MissingElement("File"));
}

#[test]
fn errors_carry_line_and_element_path() {
    let xml = robot("<RobotNode name='R'><Child name='J'/></RobotNode>\n<RobotNode name='J'>\n  <Joint type='revolute'><limits lo='abc' hi='1'/></Joint></RobotNode>");
    let (p, loc) = problem(&xml);
    assert_eq!(
        p,
        SimoxProblem::NotANumber {
            attribute: "lo".into(),
            value: "abc".into()
        }
    );
    assert_eq!(loc.line, 5);
    assert_eq!(loc.element_path, "Robot/RobotNode[@name='J']/Joint/limits");
    let err = load_str(&xml).expect_err("invalid");
    assert!(err.to_string().contains("`abc` is not a number"), "{err}");
}

#[test]
fn every_document_error_is_typed() {
    let cases: Vec<(String, SimoxProblem)> = vec![
        ("<Robot><RobotNode".into(), SimoxProblem::Syntax(String::new())),
        ("<Scene RootNode='R'/>".into(), SimoxProblem::NotRobot("Scene".into())),
        ("<Robot><RobotNode name='R'/></Robot>".into(), SimoxProblem::MissingAttribute("RootNode")),
        (robot("<RobotNode/>"), SimoxProblem::MissingAttribute("name")),
        (robot("<Thing/>"), SimoxProblem::UnsupportedElement("Thing".into())),
        (robot("<RobotNode name='R'><Bogus/></RobotNode>"), SimoxProblem::UnsupportedElement("Bogus".into())),
        (robot("<RobotNode name='R'><Joint type='hemisphere'/></RobotNode>"), SimoxProblem::UnsupportedJoint("hemisphere".into())),
        (robot("<RobotNode name='R'><Joint type='revolute'><DH a='1'/></Joint></RobotNode>"), SimoxProblem::UnsupportedElement("DH".into())),
        (robot("<RobotNode name='R'><Joint type='prismatic'/></RobotNode>"), SimoxProblem::MissingElement("TranslationDirection")),
        (robot("<RobotNode name='R'><Joint type='revolute'><axis x='0' y='0' z='0'/></Joint></RobotNode>"), SimoxProblem::ZeroAxis),
        (robot("<RobotNode name='R'><Joint type='revolute'><axis x='1' y='0'/></Joint></RobotNode>"), SimoxProblem::MissingAttribute("z")),
        (robot("<RobotNode name='R'><Joint type='revolute'><limits lo='1' hi='0'/></Joint></RobotNode>"), SimoxProblem::Limits { lo: 1.0, hi: 0.0 }),
        (robot("<RobotNode name='R'><Joint type='revolute'><limits lo='0' hi='1' units='furlong'/></Joint></RobotNode>"), SimoxProblem::UnknownUnit("furlong".into())),
        (robot("<RobotNode name='R'><Joint type='revolute'><limits lo='0' hi='1' units='mm'/></Joint></RobotNode>"), SimoxProblem::WrongUnitKind { unit: "mm".into(), expected: "angle" }),
        (robot("<RobotNode name='R'><Joint/><Joint/></RobotNode>"), SimoxProblem::Repeated("Joint".into())),
        (robot("<RobotNode name='R'><Transform><Skew/></Transform></RobotNode>"), SimoxProblem::UnsupportedElement("Skew".into())),
        (robot("<RobotNode name='R'><Transform><Matrix3x3><row1 c1='2' c2='0' c3='0'/></Matrix3x3></Transform></RobotNode>"), SimoxProblem::NotRigid),
        (robot("<RobotNode name='R'><Transform><Quaternion x='0' y='0' z='0' w='0'/></Transform></RobotNode>"), SimoxProblem::NotRigid),
        (robot("<RobotNode name='R'><Physics><Mass/></Physics></RobotNode>"), SimoxProblem::MissingAttribute("value")),
        (robot("<RobotNode name='R'><Physics><CoM location='Elsewhere'/></Physics></RobotNode>"), SimoxProblem::UnsupportedElement("CoM location='Elsewhere'".into())),
        (robot("<RobotNode name='R'><Sensor type='position'/></RobotNode>"), SimoxProblem::MissingAttribute("name")),
        (robot("<RobotNode name='R'/><RobotNode name='R'/>"), SimoxProblem::DuplicateNode("R".into())),
        (robot("<RobotNode name='R'><Child name='X'/></RobotNode>"), SimoxProblem::UnknownChild("X".into())),
        (robot("<RobotNode name='R'><Child name='A'/></RobotNode><RobotNode name='B'><Child name='A'/></RobotNode><RobotNode name='A'/>"), SimoxProblem::TwoParents("A".into())),
        (robot("<RobotNode name='Q'/>"), SimoxProblem::UnknownRoot("R".into())),
        (robot("<RobotNode name='R'/><RobotNode name='Lost'/>"), SimoxProblem::Unreachable("Lost".into())),
        (robot("<RobotNode name='R'/><RobotNode name='A'><Child name='B'/></RobotNode><RobotNode name='B'><Child name='A'/></RobotNode>"), SimoxProblem::Unreachable("A".into())),
        (robot("<RobotNode name='R'><Joint type='revolute'><PropagateJointValue name='Nope'/></Joint></RobotNode>"), SimoxProblem::Propagation("Nope".into())),
    ];
    for (xml, expected) in cases {
        let (got, location) = problem(&xml);
        match (&got, &expected) {
            (SimoxProblem::Syntax(_), SimoxProblem::Syntax(_)) => {}
            _ => assert_eq!(got, expected, "for {xml}"),
        }
        assert!(location.line >= 1, "{location}");
    }
}

#[test]
fn io_errors_name_the_path() {
    let err = load_file("/nonexistent/dir/robot.xml").expect_err("missing file");
    assert!(matches!(err, SimoxError::Io { .. }));
    assert!(err.to_string().contains("robot.xml"), "{err}");
}

/// Issue 19.5: 28 files each including the next twice would expand 2^28 times; the second include
/// of a file is refused at once.
#[test]
fn include_fan_out_is_refused_quickly() {
    let names: Vec<String> = (0..28).map(|i| format!("f{i}.xml")).collect();
    let mut files = HashMap::new();
    for (i, name) in names.iter().enumerate() {
        let includes = match names.get(i + 1) {
            Some(next) => format!(
                "<ChildFromRobot><File>{next}</File></ChildFromRobot><ChildFromRobot><File>{next}</File></ChildFromRobot>"
            ),
            None => String::new(),
        };
        files.insert(
            name.as_str(),
            format!("<Robot RootNode='N{i}'><RobotNode name='N{i}'>{includes}</RobotNode></Robot>"),
        );
    }
    let started = std::time::Instant::now();
    let err = read_map(&files, Path::new("f0.xml")).expect_err("fan-out");
    // A hang guard, not a speed test: quadratic or worse takes minutes.
    assert!(started.elapsed().as_secs_f64() < 30.0);
    assert!(
        matches!(err.problem(), Some(SimoxProblem::IncludedTwice(p)) if p == Path::new("f27.xml")),
        "{err}"
    );
    assert_eq!(
        err.location().and_then(|l| l.file.clone()),
        Some("f26.xml".into())
    );
}

#[test]
fn include_depth_is_capped() {
    let mut files = HashMap::new();
    let names: Vec<String> = (0..100).map(|i| format!("d{i}.xml")).collect();
    for (i, name) in names.iter().enumerate() {
        let next = &names[(i + 1).min(99)];
        files.insert(
            name.as_str(),
            format!("<Robot RootNode='N{i}'><RobotNode name='N{i}'><ChildFromRobot><File>{next}</File></ChildFromRobot></RobotNode></Robot>"),
        );
    }
    let err = read_map(&files, Path::new("d0.xml")).expect_err("too deep");
    assert_eq!(
        err.problem(),
        Some(&SimoxProblem::IncludeTooDeep(MAX_INCLUDE_DEPTH))
    );
}

#[test]
fn node_count_is_capped() {
    let nodes: String = (0..MAX_NODES + 1)
        .map(|i| format!("<RobotNode name='n{i}'/>"))
        .collect();
    let mut files = HashMap::new();
    files.insert("big.xml", format!("<Robot RootNode='n0'>{nodes}</Robot>"));
    let err = read_map(&files, Path::new("big.xml")).expect_err("too many nodes");
    assert_eq!(err.problem(), Some(&SimoxProblem::TooManyNodes(MAX_NODES)));
}

/// Issue 19.5: an include of a device (`/dev/zero`) or a directory fails at once, naming it.
#[test]
fn includes_of_devices_and_directories_are_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    for target in ["/dev/zero", "/dev/null"] {
        if !Path::new(target).exists() {
            continue;
        }
        let main = dir.path().join("main.xml");
        std::fs::write(
            &main,
            robot(&format!("<RobotNode name='R'><ChildFromRobot><File>{target}</File></ChildFromRobot></RobotNode>")),
        )
        .expect("write");
        let err = read_file(&main).expect_err("a device");
        match err.problem() {
            Some(SimoxProblem::Include { path, message }) => {
                assert_eq!(path, Path::new(target));
                assert!(message.contains("not a regular file"), "{message}");
            }
            other => panic!("{target}: {other:?}"),
        }
    }
    let err = read_file(dir.path()).expect_err("a directory");
    assert!(
        matches!(&err, SimoxError::Io { source, .. } if source.kind() == std::io::ErrorKind::InvalidInput),
        "{err}"
    );
}

/// Hostile inputs (issue 19): each finishes quickly with an error, never a panic or an abort.
#[test]
fn hostile_documents_fail_fast() {
    let deep = |n: usize| {
        format!(
            "<Robot RootNode='R'>{}{}</Robot>",
            "<x>".repeat(n),
            "</x>".repeat(n)
        )
    };
    let number = |v: &str| {
        robot(&format!(
            "<RobotNode name='R'><Transform><Translation x='{v}' y='0' z='0'/></Transform></RobotNode>"
        ))
    };
    let limit = |v: &str| {
        robot(&format!(
            "<RobotNode name='R'><Joint type='revolute'><Limits lo='{v}' hi='1'/></Joint></RobotNode>"
        ))
    };
    let cases = [
        ("deep nesting", deep(200_000)),
        (
            "deep nesting after a BOM",
            format!("\u{feff}{}", deep(200_000)),
        ),
        ("NaN translation", number("NaN")),
        ("inf translation", number("inf")),
        ("1e999 translation", number("1e999")),
        ("NaN limit", limit("NaN")),
        ("-inf limit", limit("-inf")),
        (
            "an include without a file",
            robot(
                "<RobotNode name='R'><ChildFromRobot><File>x</File></ChildFromRobot></RobotNode>",
            ),
        ),
    ];
    for (what, xml) in cases {
        let started = std::time::Instant::now();
        let result = std::panic::catch_unwind(|| load_str(&xml));
        let elapsed = started.elapsed();
        assert!(
            matches!(result, Ok(Err(_))),
            "{what}: expected an error, got {result:?}"
        );
        // A hang guard, not a speed test: quadratic or worse takes minutes.
        assert!(elapsed.as_secs_f64() < 30.0, "{what}: took {elapsed:?}");
    }
    // A BOM alone is no problem.
    load_str(&format!("\u{feff}{}", robot("<RobotNode name='R'/>"))).expect("BOM");
}

/// Found by `cargo fuzz run simox`: an error located inside a UTF-8 BOM sliced the text inside a
/// character and panicked.
#[test]
fn an_error_inside_a_bom_is_located_without_panicking() {
    let text = String::from_utf8_lossy(&[0xef, 0xbb, 0xbf, 0x1d, 0x26, 0xbf]).into_owned();
    assert!(super::load_str(&text).is_err());
}

#[test]
fn visualisation_primitives_are_read_in_mm_with_their_transforms() {
    let robot = parse_str(
        r#"<Robot RootNode="a"><RobotNode name="a"><Visualization enable="true">
             <File type="Inventor">a.wrl</File>
             <Primitives>
               <Box width="1" height="2" depth="3"><Transform><Translation x="0" y="0" z="5"/></Transform></Box>
               <Sphere radius="0.1" units="m"/>
               <Cylinder radius="4" height="6"/>
               <Cone radius="1"/>
             </Primitives></Visualization></RobotNode></Robot>"#,
    )
    .expect("parses");
    let visual = &robot.nodes[0].visualization;
    assert_eq!(visual.files, ["a.wrl"]);
    assert_eq!(visual.skipped, ["Cone"]);
    let shapes: Vec<_> = visual.primitives.iter().map(|p| p.shape).collect();
    assert_eq!(
        shapes,
        [
            PrimitiveShape::Box {
                width_mm: 1.0,
                height_mm: 2.0,
                depth_mm: 3.0
            },
            PrimitiveShape::Sphere { radius_mm: 100.0 },
            PrimitiveShape::Cylinder {
                radius_mm: 4.0,
                height_mm: 6.0
            },
        ]
    );
    assert_eq!(visual.primitives[0].transform_mm[(2, 3)], 5.0);
    let missing = parse_str(
        r#"<Robot RootNode="a"><RobotNode name="a"><Visualization><Primitives><Box width="1"/></Primitives></Visualization></RobotNode></Robot>"#,
    );
    assert!(matches!(
        missing.as_ref().err().and_then(SimoxError::problem),
        Some(SimoxProblem::MissingAttribute("height"))
    ));
}
