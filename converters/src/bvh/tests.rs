#![allow(clippy::unwrap_used)]

use super::*;
use crate::error::Place;

fn rotation(order: [Axis; 3], angles: [f64; 3]) -> Matrix3<f64> {
    axis_rotation(order[0], angles[0])
        * axis_rotation(order[1], angles[1])
        * axis_rotation(order[2], angles[2])
}

#[test]
fn euler_angles_invert_every_order_including_gimbal_lock() {
    let orders = [
        [Axis::X, Axis::Y, Axis::Z],
        [Axis::X, Axis::Z, Axis::Y],
        [Axis::Y, Axis::X, Axis::Z],
        [Axis::Y, Axis::Z, Axis::X],
        [Axis::Z, Axis::X, Axis::Y],
        [Axis::Z, Axis::Y, Axis::X],
    ];
    let cases = [
        [0.3, -0.7, 1.9],
        [-2.5, 1.2, -0.4],
        [0.0, 0.0, 0.0],
        [0.4, std::f64::consts::FRAC_PI_2, 0.9],
        [1.1, -std::f64::consts::FRAC_PI_2, -0.3],
    ];
    for order in orders {
        for angles in cases {
            let m = rotation(order, angles);
            let back = rotation(order, euler_angles(&m, order));
            assert!((back - m).amax() < 1e-12, "{order:?} {angles:?}");
        }
    }
}

const SIMPLE: &str = "HIERARCHY\nROOT Base\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition \
Zposition Zrotation Xrotation Yrotation\n  JOINT End\n  {\n    OFFSET 0 0 15\n    CHANNELS 3 \
Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 0 30\n    }\n  }\n}\nMOTION\n\
Frames: 2\nFrame Time: 0.033333333\n0 0 0 0 0 0 0 0 0\n1 1 1 1 1 1 1 1 1\n";

#[test]
fn parses_hierarchy_channels_and_motion() {
    let bvh = parse(SIMPLE).unwrap();
    let names: Vec<&str> = bvh.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["Base", "End", "End_End"]);
    assert_eq!(bvh.joints[1].parent, Some(0));
    assert!(bvh.joints[2].end_site);
    assert_eq!(bvh.channel_count(), 9);
    assert_eq!((bvh.frames, bvh.frame_time_s), (2, 0.033333333));
    assert_eq!(bvh.frame(1), &[1.0; 9]);
    let p = bvh.joint_positions();
    assert_eq!(p[2], [0.0, 0.0, 45.0]); // frame 0: straight up the z offsets
}

#[test]
fn crlf_lone_cr_tabs_leading_dot_and_brace_on_name_line() {
    let text = "HIERARCHY\r\nROOT my hips {\r\n\tOFFSET .5 0 0\r\n\tCHANNELS 3 Xposition \
Yposition Zposition\r\n}\rMOTION\r\nFrames:\t1\r\nFrame Time: .0083333\r\n1 2 3\r\n";
    let bvh = parse(text).unwrap();
    assert_eq!(bvh.joints[0].name, "my hips");
    assert_eq!(bvh.joints[0].offset, [0.5, 0.0, 0.0]);
    assert_eq!(bvh.frame_time_s, 0.0083333);
    assert_eq!(bvh.joint_positions(), vec![[1.0, 2.0, 3.0]]);
}

#[test]
fn rotations_apply_intrinsically_in_listed_order() {
    // Zrotation 90 then Xrotation 90: the child offset (0, 0, 1) goes to R = Rz·Rx · (0, 0, 1).
    let text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n\
End Site\n{\nOFFSET 0 0 1\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n90 90 0\n";
    let p = parse(text).unwrap().joint_positions();
    let expected = [1.0, 0.0, 0.0]; // Rx(90)·z = −y, then Rz(90)·(−y) = +x
    for k in 0..3 {
        assert!((p[1][k] - expected[k]).abs() < 1e-12, "{p:?}");
    }
}

fn error_line(text: &str) -> (usize, String) {
    let e = parse(text).unwrap_err();
    match e.at {
        Place::Line(l) => (l, e.what),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_input_names_the_line() {
    let bad_channel = SIMPLE.replace(
        "Zrotation Xrotation Yrotation\n    End",
        "Zrotation Xrot Yrotation\n    End",
    );
    assert_eq!(error_line(&bad_channel).0, 9);
    let bad_number = SIMPLE.replace("OFFSET 0 0 15", "OFFSET 0 zero 15");
    assert_eq!(error_line(&bad_number).0, 8);
    let truncated = SIMPLE.trim_end().trim_end_matches(" 1 1").to_string();
    let (line, what) = error_line(&truncated);
    assert_eq!(line, 20);
    assert!(what.contains("truncated"), "{what}");
    let extra = format!("{SIMPLE}7\n");
    assert_eq!(error_line(&extra).0, 21);
    assert!(error_line("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n")
        .1
        .contains("end of file"));
    assert_eq!(error_line("MOTION\n").0, 1);
    assert!(error_line("HIERARCHY\nJOINT a\n").1.contains("outside"));
    assert!(
        error_line("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 9\n")
            .1
            .contains("0–6")
    );
}

#[test]
fn read_errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("mmm-bvh-unit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.bvh");
    std::fs::write(&path, "HIERARCHY\nROOT a\n{\nOFFSET 0 0 x\n").unwrap();
    let text = read(&path).unwrap_err().to_string();
    assert!(
        text.contains("bad.bvh") && text.contains("line 4"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_then_parse_is_identity_and_follows_blender_layout() {
    let bvh = parse(SIMPLE).unwrap();
    let mut out = Vec::new();
    write(&bvh, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert_eq!(parse(&text).unwrap(), bvh);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[1], "ROOT Base");
    assert_eq!(lines[2], "{");
    assert!(lines[3].trim_start().starts_with("OFFSET"));
    assert!(lines[4].trim_start().starts_with("CHANNELS 6"));
    assert!(text.contains("\nMOTION\nFrames: 2\nFrame Time: 0.033333333\n"));
    assert_eq!(lines.len(), 20); // hierarchy 15 + MOTION, Frames, Frame Time + 2 frame lines
}

#[test]
fn writer_rejects_inconsistent_data() {
    let mut bvh = parse(SIMPLE).unwrap();
    bvh.values.pop();
    assert!(write(&bvh, &mut Vec::new()).is_err());
    let mut bvh = parse(SIMPLE).unwrap();
    bvh.joints.swap(1, 2);
    assert!(write(&bvh, &mut Vec::new()).is_err());
}

/// The unit that makes a skeleton some 1.1–2 m tall: CMU's 1/0.45 inch for the cgspeed files'
/// 20–35 units.
#[test]
fn unit_guesses_give_human_heights() {
    for (height, unit) in [
        (1.8, LengthUnit::M),
        (24.2, LengthUnit::Cmu),
        (45.0, LengthUnit::Inch),
        (178.0, LengthUnit::Cm),
        (1750.0, LengthUnit::Mm),
    ] {
        assert_eq!(guess_unit(height), unit, "{height}");
    }
    assert!((LengthUnit::Cmu.to_mm() - 56.444).abs() < 1e-3);
    assert_eq!(LengthUnit::parse("CMU"), Some(LengthUnit::Cmu));
}

/// A file that stands along z is read z up; one along y (the convention) y up.
#[test]
fn the_rest_pose_tells_the_up_axis() {
    let z_up = parse(SIMPLE).unwrap();
    assert_eq!(UpAxis::of_rest_pose(&z_up), UpAxis::Z);
    let mut y_up = z_up.clone();
    for joint in &mut y_up.joints {
        joint.offset = [joint.offset[0], joint.offset[2], -joint.offset[1]];
    }
    assert_eq!(UpAxis::of_rest_pose(&y_up), UpAxis::Y);
}

#[test]
fn unit_guess_and_marker_motion_in_mmm_frame() {
    let bvh = parse(SIMPLE).unwrap();
    // Z-up file, 45 units tall: inch-sized (CMU) by the guess.
    let (m, warnings) = bvh.to_marker_motion(ImportOptions {
        unit: None,
        up: UpAxis::Z,
    });
    assert_eq!(warnings.len(), 1);
    assert_eq!(m.units_stored.as_deref(), Some("in"));
    assert_eq!(m.position_mm(0, 2), Some([0.0, 0.0, 45.0 * 25.4]));
    // Y up: BVH (x, y, z) → MMM (−x, z, y).
    let (m, warnings) = bvh.to_marker_motion(ImportOptions {
        unit: Some(LengthUnit::Cm),
        up: UpAxis::Y,
    });
    assert!(warnings.is_empty());
    assert_eq!(m.position_mm(0, 2), Some([-0.0, 450.0, 0.0]));
    assert_eq!(m.rate_hz, 1.0 / 0.033333333);
}

/// Issue 19.9: every time is a multiple of the frame time, so it must be a positive number.
#[test]
fn a_frame_time_that_is_not_positive_is_an_error() {
    let good = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n\
End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n1 2 3\n";
    assert!(parse(good).is_ok());
    for bad in ["0", "-0.01", "NaN", "inf", "0.0"] {
        let text = good.replace("Frame Time: 0.01", &format!("Frame Time: {bad}"));
        let e = parse(&text).expect_err(bad);
        assert_eq!(e.at, crate::error::Place::Line(13), "{bad}: {e}");
    }
}

/// A chain of `depth` joints built in code (no reader cap applies), one frame of zeros.
fn chain(depth: usize) -> Bvh {
    let joints = (0..depth)
        .map(|k| BvhJoint {
            name: format!("j{k}"),
            parent: k.checked_sub(1),
            offset: [0.0, 1.0, 0.0],
            channels: vec![Channel::Rotation(Axis::Z)],
            end_site: false,
        })
        .collect();
    Bvh {
        joints,
        frame_time_s: 0.01,
        frames: 1,
        values: vec![0.0; depth],
    }
}

#[test]
fn the_writer_indents_flatly_beyond_the_depth_cap() {
    // Within the cap: one tab per level, and the reader takes it back.
    let mut out = Vec::new();
    write(&chain(MAX_DEPTH), &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let tabs = |l: &str| l.len() - l.trim_start_matches('\t').len();
    assert_eq!(text.lines().map(tabs).max(), Some(MAX_DEPTH));
    assert_eq!(parse(&text).unwrap(), chain(MAX_DEPTH));
    // Far beyond it: the text grows linearly (it grew with depth², 8 GB for 100,000 joints), and
    // is written out every 64 KiB instead of built in memory.
    let deep = 5_000;
    let mut out = Vec::new();
    write(&chain(deep), &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert_eq!(text.lines().map(tabs).max(), Some(MAX_DEPTH + 1));
    assert!(text.len() < deep * 5 * (MAX_DEPTH + 2), "{}", text.len());
    let e = parse(&text).unwrap_err();
    assert_eq!(e.at, Place::Line(2 + 4 * MAX_DEPTH), "{e}");
    assert!(e.to_string().contains("1024 levels"), "{e}");
}
