//! Reader and writer on small in-memory documents: every branch, every error, no panics.

use super::*;
use crate::error::ProblemKind;
use crate::motion::*;

const V2: &str = r#"<?xml version="1.0"?>
<MMM version="2.0" name="seq">
	<Motion name="a" type="object" synchronized="true" extra="kept">
		<Model path="/far/away/mmm.xml">
			<ModelProcessorConfig type="Winter">
				<Height>1.79</Height>
				<Mass>78</Mass>
				<HandLength>18.9</HandLength>
			</ModelProcessorConfig>
		</Model>
		<Sensors>
			<Sensor type="ModelPose" version="1.0">
				<Configuration/>
				<Data>
					<Measurement timestep="0"><RootPosition>1 2 3</RootPosition><RootRotation>0.1 0.2 0.3</RootRotation></Measurement>
					<Measurement timestep="0.1"><RootPosition>4 5 6</RootPosition><RootRotation>0 0 0</RootRotation></Measurement>
				</Data>
			</Sensor>
			<Sensor type="Kinematic" version="1.0" name="body">
				<Configuration><Joint name="BPx_joint"/><Joint name="Shoulder 1 L"/></Configuration>
				<Data>
					<Measurement timestep="0"><JointPosition>0.5 -0.25 </JointPosition></Measurement>
					<Measurement timestep="0.1"><JointPosition>1e-7 2.5E3</JointPosition><Note>hi</Note></Measurement>
				</Data>
			</Sensor>
			<Sensor type="MoCapMarker" version="1.0">
				<Configuration/>
				<Data>
					<Measurement timestep="0"><MarkerPosition name="C7">1 2 3</MarkerPosition><MarkerPosition>7 8 9</MarkerPosition></Measurement>
					<Measurement timestep="0.1"><MarkerPosition name="LTOE">4 5 6</MarkerPosition><MarkerPosition name="C7">1 1 1</MarkerPosition></Measurement>
				</Data>
			</Sensor>
			<Sensor type="Force" version="1.0"><Configuration><Unit>N</Unit></Configuration><Data><Measurement timestep="0"><F>1 2 3</F></Measurement></Data></Sensor>
		</Sensors>
		<Comments><Text>walk &amp; turn</Text></Comments>
	</Motion>
</MMM>
"#;

fn problems(text: &str) -> Vec<crate::Problem> {
    validate_bytes(text.as_bytes(), None).1
}

fn first_kind(text: &str) -> ProblemKind {
    problems(text).into_iter().next().expect("a problem").kind
}

#[test]
fn reads_every_typed_and_unknown_part() {
    let file = from_bytes(V2.as_bytes()).expect("valid");
    assert_eq!(file.attributes, [("name".to_string(), "seq".to_string())]);
    let m = &file.motions[0];
    assert_eq!(m.attributes, [("extra".to_string(), "kept".to_string())]);
    assert_eq!(m.model.as_ref().map(|m| m.basename()), Some("mmm.xml"));
    assert_eq!(m.height_m(), Some(1.79));
    assert_eq!(
        m.model
            .as_ref()
            .and_then(|m| m.processor.as_ref())
            .map(|p| p.extra.len()),
        Some(1)
    );
    let k = m.kinematic_sensors().next().expect("kinematic");
    assert_eq!(k.joints, ["BPx_joint", "Shoulder 1 L"]);
    assert_eq!(k.positions, [0.5, -0.25, 1e-7, 2500.0]);
    assert_eq!(k.measurement_extra.items.len(), 1);
    let markers = m.markers().expect("markers");
    assert_eq!(markers.labels, ["C7", "LTOE"]);
    assert_eq!(markers.position_mm(0, 1), None);
    assert_eq!(markers.position_mm(1, 0), Some([1.0, 1.0, 1.0]));
    assert_eq!(markers.unlabelled, [(0, [7.0, 8.0, 9.0])]);
    assert!(matches!(&m.sensors[3], Sensor::Other(e) if e.attribute("type") == Some("Force")));
    assert_eq!(
        m.extra[0].child("Text").map(|t| t.text()),
        Some("walk & turn".to_string())
    );
}

#[test]
fn writes_back_what_it_read() {
    let file = from_bytes(V2.as_bytes()).expect("valid");
    let mut out = Vec::new();
    write(&file, &mut out, Format::V2).expect("write");
    assert_eq!(from_bytes(&out).expect("re-read"), file);
}

#[test]
fn numbers_keep_every_bit() {
    let values = [
        0.1,
        1.0 / 3.0,
        -0.0476239,
        1e-300,
        123456789.123,
        f64::MIN_POSITIVE,
        0.0,
    ];
    for v in values {
        let mut text = Vec::new();
        format_f64(&mut text, v);
        let back: f64 = std::str::from_utf8(&text)
            .expect("ascii")
            .parse()
            .expect("number");
        assert_eq!(back.to_bits(), v.to_bits(), "{v}");
    }
    let mut text = Vec::new();
    format_f64(&mut text, 1.0);
    assert_eq!(text, b"1");
}

#[test]
fn legacy_frames_become_pose_and_kinematic_sensors() {
    let text = "<MMM><Motion name='s'><Model><File>mmm.xml</File></Model>\
        <ModelProcessorConfig type='Winter'><Height>1.82</Height><Mass>100</Mass></ModelProcessorConfig>\
        <JointOrder><Joint name='BLNx_joint'/><Joint name='BLNy_joint'/></JointOrder><MotionFrames>\
        <MotionFrame><Timestep>0</Timestep><RootPosition>1 2 3</RootPosition><RootRotation>0 0 1.5</RootRotation>\
        <JointPosition>0.1 0.2 </JointPosition><JointVelocity>0 0</JointVelocity></MotionFrame>\
        <MotionFrame><Timestep>0.01</Timestep><RootPosition>1 2 4</RootPosition><RootRotation>0 0 1.5</RootRotation>\
        <JointPosition>0.3 0.4</JointPosition></MotionFrame></MotionFrames></Motion></MMM>";
    let file = from_bytes(text.as_bytes()).expect("valid");
    assert_eq!(file.format, Format::Legacy);
    let m = &file.motions[0];
    assert_eq!(m.mass_kg(), Some(100.0));
    assert_eq!(
        m.model_pose().expect("pose").root_position_mm[1],
        [1.0, 2.0, 4.0]
    );
    let k = m.kinematic_sensors().next().expect("kinematic");
    assert_eq!(k.positions, [0.1, 0.2, 0.3, 0.4]);
    let velocities = k.velocities.as_ref().expect("velocities");
    assert_eq!(&velocities[..2], &[0.0, 0.0]);
    assert!(velocities[2].is_nan());
    let mut out = Vec::new();
    write(&file, &mut out, Format::Legacy).expect("write");
    let again = from_bytes(&out).expect("re-read");
    assert_eq!(again.motions[0].model_pose(), m.model_pose());
    let k2 = again.motions[0]
        .kinematic_sensors()
        .next()
        .expect("kinematic");
    assert_eq!(k2.positions, k.positions);
}

#[test]
fn wrong_count_names_the_element_path() {
    let text = V2.replace(
        "<JointPosition>1e-7 2.5E3</JointPosition>",
        "<JointPosition>1e-7</JointPosition>",
    );
    let p = &problems(&text)[0];
    assert_eq!(
        p.kind,
        ProblemKind::WrongCount {
            expected: 2,
            found: 1
        }
    );
    assert_eq!(
        p.location.element_path,
        "MMM/Motion[1]/Sensors/Sensor[2]/Data/Measurement[2]/JointPosition"
    );
    assert_eq!(p.location.line, 23);
    assert!(p.location.column > 1);
}

#[test]
fn garbage_numbers_and_nan_are_reported() {
    let text = V2.replace("4 5 6</RootPosition>", "4 x5 NaN</RootPosition>");
    let found = problems(&text);
    assert_eq!(found.len(), 2);
    assert_eq!(
        found[0].kind,
        ProblemKind::NotANumber { value: "x5".into() }
    );
    assert!(found[0]
        .location
        .element_path
        .ends_with("Measurement[2]/RootPosition"));
}

#[test]
fn validate_lists_every_problem() {
    let text = V2
        .replace(
            "<RootPosition>1 2 3</RootPosition>",
            "<RootPosition>1 2</RootPosition>",
        )
        .replace(
            "timestep=\"0.1\"><JointPosition>",
            "timestep=\"0\"><JointPosition>",
        )
        .replace("<Joint name=\"BPx_joint\"/>", "<Joint/>");
    let kinds: Vec<ProblemKind> = problems(&text).into_iter().map(|p| p.kind).collect();
    assert!(kinds.contains(&ProblemKind::WrongCount {
        expected: 3,
        found: 2
    }));
    assert!(kinds.contains(&ProblemKind::TimeNotIncreasing {
        previous: 0.0,
        current: 0.0
    }));
    assert!(kinds.contains(&ProblemKind::MissingAttribute("name")));
    let err = from_bytes(text.as_bytes()).expect_err("invalid");
    assert!(err.to_string().contains("more problems"), "{err}");
}

#[test]
fn malformed_xml_is_an_error_with_a_place() {
    for (text, line) in [
        ("<MMM version=\"2.0\">\n<Motion name=\"a\">\n</Mot>", 3),
        ("<MMM>\n<Motion name='a'", 2),
    ] {
        let p = &problems(text)[0];
        assert!(
            matches!(p.kind, ProblemKind::Syntax(_) | ProblemKind::UnexpectedEof),
            "{p}"
        );
        assert_eq!(p.location.line, line, "{p}");
    }
}

#[test]
fn truncated_files_never_panic() {
    for end in 0..V2.len() {
        if V2.is_char_boundary(end) {
            let _ = validate_bytes(&V2.as_bytes()[..end], None);
        }
    }
    assert!(from_bytes(&V2.as_bytes()[..V2.len() / 2]).is_err());
    assert!(from_bytes(b"").is_err());
}

#[test]
fn deep_nesting_is_refused_not_recursed() {
    let depth = 100_000;
    let text = format!(
        "<MMM version=\"2.0\">{}{}</MMM>",
        "<x>".repeat(depth),
        "</x>".repeat(depth)
    );
    assert_eq!(first_kind(&text), ProblemKind::TooDeep(events::MAX_DEPTH));
}

#[test]
fn huge_attribute_is_kept() {
    let value = "v".repeat(5_000_000);
    let text = format!("<MMM version=\"2.0\"><Motion name=\"{value}\"/></MMM>");
    let file = from_bytes(text.as_bytes()).expect("valid");
    assert_eq!(file.motions[0].name.len(), value.len());
}

#[test]
fn other_roots_and_missing_parts_are_reported() {
    assert_eq!(first_kind("<Robot/>"), ProblemKind::NotMmm("Robot".into()));
    assert_eq!(
        first_kind("<MMM version=\"2.0\"><Motion/></MMM>"),
        ProblemKind::MissingAttribute("name")
    );
    let no_time = "<MMM version=\"2.0\"><Motion name=\"a\"><Sensors><Sensor type=\"ModelPose\"><Data><Measurement>\
        <RootPosition>1 2 3</RootPosition></Measurement></Data></Sensor></Sensors></Motion></MMM>";
    let kinds: Vec<ProblemKind> = problems(no_time).into_iter().map(|p| p.kind).collect();
    assert_eq!(
        kinds,
        [
            ProblemKind::MissingAttribute("timestep"),
            ProblemKind::MissingElement("RootRotation")
        ]
    );
}

#[test]
fn unknown_entities_and_bad_utf8_are_errors() {
    assert!(from_bytes(b"<MMM version=\"2.0\"><Motion name=\"&bogus;\"/></MMM>").is_err());
    assert!(from_bytes(b"<MMM version=\"2.0\"><Motion name=\"\xff\xfe\"/></MMM>").is_err());
}

#[test]
fn escaped_text_round_trips() {
    let text = "<MMM version=\"2.0\"><Motion name=\"a &lt;b&gt; &quot;c&quot;\"><Note k=\"line&#10;two\">x &amp; y<![CDATA[ <raw> ]]></Note></Motion></MMM>";
    let file = from_bytes(text.as_bytes()).expect("valid");
    assert_eq!(file.motions[0].name, "a <b> \"c\"");
    let mut out = Vec::new();
    write(&file, &mut out, Format::V2).expect("write");
    assert_eq!(from_bytes(&out).expect("re-read"), file);
}

#[test]
fn value_elements_of_every_shape_read_the_same() {
    let doc = |value: &str| {
        format!(
            "<MMM version=\"2.0\"><Motion name=\"a\"><Sensors><Sensor type=\"Kinematic\"><Configuration>\
             <Joint name=\"j1\"/><Joint name=\"j2\"/></Configuration><Data><Measurement timestep=\"0\">{value}</Measurement>\
             </Data></Sensor></Sensors></Motion></MMM>\n<!-- after -->"
        )
    };
    let plain = from_bytes(doc("<JointPosition>1.5 -2</JointPosition>").as_bytes()).expect("plain");
    for shape in [
        "<JointPosition >1.5 -2</JointPosition >",
        "<JointPosition>1.5&#32;-2</JointPosition>",
        "<JointPosition>1.5 <!-- c --> -2</JointPosition>",
        "<JointPosition><![CDATA[1.5 -2]]></JointPosition>",
        "<JointPosition>\n\t1.5\n\t-2\n</JointPosition>",
    ] {
        assert_eq!(
            from_bytes(doc(shape).as_bytes()).expect(shape),
            plain,
            "{shape}"
        );
    }
    let empty = validate_bytes(doc("<JointPosition/>").as_bytes(), None).1;
    assert_eq!(
        empty[0].kind,
        ProblemKind::WrongCount {
            expected: 2,
            found: 0
        }
    );
    let mismatched = validate_bytes(doc("<JointPosition>1 2</JointPositio>").as_bytes(), None).1;
    assert!(
        matches!(&mismatched[0].kind, ProblemKind::Syntax(m) if m.contains("expected </JointPosition>")),
        "{mismatched:?}"
    );
    let stray_end = validate_bytes(b"<MMM version=\"2.0\"></Motion></MMM>", None).1;
    assert!(matches!(stray_end[0].kind, ProblemKind::Syntax(_)));
}

#[test]
fn places_stay_right_after_fast_value_elements() {
    let text = V2.replace("<Note>hi</Note>", "<Note>hi</Nope>");
    let p = &problems(&text)[0];
    assert_eq!(p.location.line, 23, "{p}");
    let line = text.lines().nth(22).expect("line 23");
    assert_eq!(&line[p.location.column - 1..][..6], "</Nope", "{p}");
}

#[test]
fn markers_of_every_shape_read_the_same() {
    let doc = |markers: &str| {
        format!(
            "<MMM version=\"2.0\"><Motion name=\"a\"><Sensors><Sensor type=\"MoCapMarker\"><Data>\
             <Measurement timestep=\"0\">{markers}</Measurement></Data></Sensor></Sensors></Motion></MMM>"
        )
    };
    let plain = from_bytes(doc("<MarkerPosition name=\"C7\">1 2 3</MarkerPosition>\n\t<MarkerPosition name=\"T10\">4 5 6</MarkerPosition>").as_bytes()).expect("plain");
    for shape in [
        "<MarkerPosition name='C7'>1 2 3</MarkerPosition><MarkerPosition name=\"T10\">4 5 6</MarkerPosition>",
        "<MarkerPosition name=\"C&#55;\">1 2 3</MarkerPosition><MarkerPosition  name=\"T10\" >4 5 6</MarkerPosition >",
        "<MarkerPosition name=\"C7\"> 1\n2 3 </MarkerPosition><!-- x --><MarkerPosition name=\"T10\">4 5 6</MarkerPosition>",
    ] {
        assert_eq!(from_bytes(doc(shape).as_bytes()).expect(shape), plain, "{shape}");
    }
    let short = validate_bytes(doc("<MarkerPosition name=\"C7\">1 2 3</MarkerPosition><MarkerPosition name=\"T10\">4 5</MarkerPosition>").as_bytes(), None).1;
    assert_eq!(
        short[0].kind,
        ProblemKind::WrongCount {
            expected: 3,
            found: 2
        }
    );
    assert!(
        short[0]
            .location
            .element_path
            .ends_with("Measurement[1]/MarkerPosition[2]"),
        "{}",
        short[0]
    );
    let twice = validate_bytes(doc("<MarkerPosition name=\"C7\">1 2 3</MarkerPosition><MarkerPosition name=\"C7\">1 2 3</MarkerPosition>").as_bytes(), None).1;
    assert_eq!(twice.len(), 1);
    let unlabelled =
        from_bytes(doc("<MarkerPosition>7 8 9</MarkerPosition>").as_bytes()).expect("unlabelled");
    assert_eq!(
        unlabelled.motions[0].markers().expect("markers").unlabelled,
        [(0, [7.0, 8.0, 9.0])]
    );
}

#[test]
fn attributes_of_value_elements_round_trip() {
    let text = V2
        .replace(
            "<RootPosition>1 2 3</RootPosition>",
            "<RootPosition unit=\"mm\">1 2 3</RootPosition>",
        )
        .replace(
            "<JointPosition>0.5 -0.25 </JointPosition>",
            "<JointPosition q=\"x\">0.5 -0.25 </JointPosition>",
        );
    let file = from_bytes(text.as_bytes()).expect("valid");
    let pose = file.motions[0].model_pose().expect("pose");
    assert_eq!(
        pose.measurement_extra.attributes[0].element.as_deref(),
        Some("RootPosition")
    );
    let mut out = Vec::new();
    write(&file, &mut out, Format::V2).expect("write");
    assert_eq!(from_bytes(&out).expect("re-read"), file);
    let legacy = "<MMM><Motion name='s'><JointOrder><Joint name='j'/></JointOrder><MotionFrames><MotionFrame>\
        <Timestep>0</Timestep><RootPosition a='1'>1 2 3</RootPosition><RootRotation>0 0 0</RootRotation>\
        <JointPosition b='2'>0.5</JointPosition></MotionFrame></MotionFrames></Motion></MMM>";
    let file = from_bytes(legacy.as_bytes()).expect("valid legacy");
    let mut out = Vec::new();
    write(&file, &mut out, Format::Legacy).expect("write");
    assert_eq!(from_bytes(&out).expect("re-read"), file);
}

/// Issue 19.11: a UTF-8 byte order mark before the declaration is not content.
#[test]
fn a_utf8_bom_is_accepted() {
    let with_bom = [b"\xEF\xBB\xBF".as_slice(), V2.as_bytes()].concat();
    assert_eq!(
        from_bytes(&with_bom).expect("BOM + 2.0"),
        from_bytes(V2.as_bytes()).expect("2.0")
    );
    // Places stay byte offsets into the input as given, BOM included.
    let bad = b"\xEF\xBB\xBF<MMM version=\"2.0\"><Motion/></MMM>";
    let problem = validate_bytes(bad, None).1.remove(0);
    assert_eq!(problem.kind, ProblemKind::MissingAttribute("name"));
    assert_eq!(
        problem.location.byte_offset,
        3 + "<MMM version=\"2.0\">".len()
    );
}

/// Issue 19.10: without a version attribute the dialect comes from the structure, so a 2.0 file
/// keeps its sensors.
#[test]
fn a_missing_version_is_detected_by_structure() {
    let unversioned = V2.replace(r#"<MMM version="2.0" name="seq">"#, r#"<MMM name="seq">"#);
    let file = from_bytes(unversioned.as_bytes()).expect("2.0 without version");
    assert_eq!(file.format, Format::V2);
    assert_eq!(file, from_bytes(V2.as_bytes()).expect("2.0"));
    let legacy =
        "<MMM><Motion name=\"m\"><JointOrder><Joint name=\"a\"/></JointOrder><MotionFrames>\
        <MotionFrame><Timestep>0</Timestep><JointPosition>1</JointPosition></MotionFrame>\
        </MotionFrames></Motion></MMM>";
    let file = from_bytes(legacy.as_bytes()).expect("legacy");
    assert_eq!(file.format, Format::Legacy);
    assert_eq!(file.motions[0].kinematic_sensors().count(), 1);
    // A `Sensors` element outside a Motion decides nothing.
    let odd = "<MMM><Note><Sensors/></Note><Motion name=\"m\"><MotionFrames/></Motion></MMM>";
    assert_eq!(
        from_bytes(odd.as_bytes()).expect("legacy").format,
        Format::Legacy
    );
}

/// Issue 19.10: an unknown version is an error naming it; reading goes on by structure.
#[test]
fn an_unknown_version_is_an_error() {
    let v3 = V2.replace(r#"version="2.0" name="seq""#, r#"version="3.0" name="seq""#);
    let (file, problems) = validate_bytes(v3.as_bytes(), None);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].kind, ProblemKind::UnknownVersion("3.0".into()));
    assert!(problems[0].kind.to_string().contains("2.0"));
    assert_eq!(file.format, Format::V2);
    assert_eq!(file.motions[0].sensors.len(), 4);
}

/// Issue 19.9: an attribute is written once even when the model holds it twice.
#[test]
fn the_writer_never_duplicates_attributes() {
    let mut file = from_bytes(V2.as_bytes()).expect("valid");
    file.attributes.push(("version".into(), "3.0".into()));
    file.attributes.push(("name".into(), "again".into()));
    file.motions[0]
        .attributes
        .push(("name".into(), "twice".into()));
    for format in [Format::V2, Format::Legacy] {
        let mut out = Vec::new();
        let mut shaped = file.clone();
        if format == Format::Legacy {
            shaped = crate::convert::to_legacy(&shaped).file;
        }
        write(&shaped, &mut out, format).expect("write");
        let text = String::from_utf8(out).expect("utf-8");
        let root = text.lines().nth(1).expect("root line");
        assert_eq!(root.matches("name=").count(), 1, "{root}");
        assert!(root.matches("version=").count() <= 1, "{root}");
        let back = from_bytes(text.as_bytes()).expect("well-formed and valid");
        assert_eq!(back.motions[0].name, "a");
    }
}

/// A capture of 2,000 marker fragments (four new labels per frame): the reader is linear in the
/// data (it used to widen the dense matrix once per new label, minutes for this input).
fn fragment_markers(frames: usize, per_frame: usize) -> String {
    let mut text = String::from(
        "<MMM version=\"2.0\"><Motion name=\"m\"><Sensors><Sensor type=\"MoCapMarker\"><Data>",
    );
    for f in 0..frames {
        text.push_str(&format!("<Measurement timestep=\"{}\">", f as f64 * 0.01));
        for k in 0..per_frame {
            let id = f * per_frame + k;
            text.push_str(&format!(
                "<MarkerPosition name=\"M{id}\">{id} 0 1</MarkerPosition>"
            ));
        }
        text.push_str("</Measurement>");
    }
    text.push_str("</Data></Sensor></Sensors></Motion></MMM>");
    text
}

#[test]
fn many_distinct_markers_read_in_linear_time() {
    let text = fragment_markers(500, 4);
    let started = std::time::Instant::now();
    let file = from_bytes(text.as_bytes()).expect("valid");
    let elapsed = started.elapsed();
    let m = file.motions[0].markers().expect("markers");
    assert_eq!((m.frames(), m.labels.len()), (500, 2000));
    assert_eq!(m.present.iter().filter(|&&p| p).count(), 2000);
    assert_eq!(m.position_mm(499, 1999), Some([1999.0, 0.0, 1.0]));
    assert_eq!(m.position_mm(0, 1999), None);
    assert_eq!(m.label_index("M1234"), Some(1234));
    // A hang guard, not a speed test: quadratic or worse takes minutes.
    assert!(elapsed.as_secs_f64() < 30.0, "took {elapsed:?}");
}

#[test]
fn a_marker_repeated_in_one_measurement_is_reported() {
    let text =
        "<MMM version=\"2.0\"><Motion name=\"m\"><Sensors><Sensor type=\"MoCapMarker\"><Data>\
        <Measurement timestep=\"0\"><MarkerPosition name=\"A\">1 2 3</MarkerPosition>\
        <MarkerPosition name=\"A\">4 5 6</MarkerPosition></Measurement>\
        <Measurement timestep=\"1\"><MarkerPosition name=\"A\">7 8 9</MarkerPosition></Measurement>\
        </Data></Sensor></Sensors></Motion></MMM>";
    let (file, problems) = validate_bytes(text.as_bytes(), None);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(matches!(problems[0].kind, ProblemKind::Other(_)));
    let m = file.motions[0].markers().expect("markers");
    assert_eq!(m.position_mm(0, 0), Some([4.0, 5.0, 6.0]));
    assert_eq!(m.position_mm(1, 0), Some([7.0, 8.0, 9.0]));
}

/// Hostile inputs (issue 19): each finishes quickly with an error, never a panic or an abort.
#[test]
fn hostile_documents_fail_fast() {
    let deep = |n: usize| {
        format!(
            "<MMM version=\"2.0\">{}{}</MMM>",
            "<x>".repeat(n),
            "</x>".repeat(n)
        )
    };
    let nan_in = |field: &str| {
        V2.replacen("1.79", field, 1)
            .replacen("0.5 -0.25", field, 1)
    };
    let cases: Vec<(String, Vec<u8>)> = vec![
        ("deep nesting".into(), deep(200_000).into_bytes()),
        (
            "deep nesting after a BOM".into(),
            [b"\xEF\xBB\xBF".as_slice(), deep(50_000).as_bytes()].concat(),
        ),
        (
            "a BOM twice".into(),
            [b"\xEF\xBB\xBF\xEF\xBB\xBF".as_slice(), V2.as_bytes()].concat(),
        ),
        ("NaN".into(), nan_in("NaN").into_bytes()),
        ("inf".into(), nan_in("inf").into_bytes()),
        ("1e999".into(), nan_in("1e999").into_bytes()),
        (
            "NaN timestep".into(),
            V2.replace("timestep=\"0.1\"", "timestep=\"NaN\"")
                .into_bytes(),
        ),
        (
            "unknown version".into(),
            V2.replace("\"2.0\" name", "\"9\" name").into_bytes(),
        ),
        (
            "UTF-16".into(),
            V2.encode_utf16().flat_map(u16::to_le_bytes).collect(),
        ),
    ];
    for (what, bytes) in cases {
        let started = std::time::Instant::now();
        let result = std::panic::catch_unwind(|| from_bytes(&bytes));
        let elapsed = started.elapsed();
        assert!(matches!(result, Ok(Err(_))), "{what}: expected an error");
        // A hang guard, not a speed test: quadratic or worse takes minutes.
        assert!(elapsed.as_secs_f64() < 30.0, "{what}: took {elapsed:?}");
    }
}

#[test]
fn a_reader_reads_as_its_bytes() {
    let from_reader = from_reader(V2.as_bytes()).expect("valid");
    assert_eq!(from_reader, from_bytes(V2.as_bytes()).expect("valid"));
}

// ---------------------------------------------------------------------------------------------
// The root's children read in pieces on several threads: always exactly the serial read.

use reader::Split;

/// Equal, NaN samples (which `==` never finds equal) included.
fn same<T: PartialEq + std::fmt::Debug>(a: &T, b: &T) -> bool {
    a == b || format!("{a:?}") == format!("{b:?}")
}

/// The read in (at most) `pieces` pieces equals the serial one: the file, every problem with its
/// place, the count. Returns whether it was read in pieces (false: serially after a failed cut).
fn pieces_agree(what: &str, bytes: &[u8], pieces: usize) -> bool {
    let path = Some(std::path::Path::new("doc.xml"));
    let serial = parse_with(bytes, path, Split::Serial);
    let cut = parse_with(bytes, path, Split::Forced(pieces));
    assert!(!serial.in_pieces, "{what}");
    assert!(
        same(&serial.file, &cut.file),
        "{what}: files differ ({pieces} pieces)"
    );
    assert!(
        same(&serial.problems, &cut.problems),
        "{what}: problems differ ({pieces} pieces)\nserial: {:#?}\npieces: {:#?}",
        serial.problems,
        cut.problems
    );
    assert_eq!(serial.count, cut.count, "{what}: problem counts differ");
    cut.in_pieces
}

/// Where the content of the root element is: after `<MMM …>`, before the last `</MMM`.
fn content_range(bytes: &[u8]) -> Option<std::ops::Range<usize>> {
    let root = memchr::memmem::find(bytes, b"<MMM")?;
    let end = memchr::memmem::rfind(bytes, b"</MMM")?;
    let open_end = root + memchr::memchr(b'>', &bytes[root..])? + 1;
    Some(open_end.min(end)..end)
}

fn root_content(bytes: &[u8]) -> Vec<u8> {
    content_range(bytes).map_or_else(Vec::new, |r| bytes[r].to_vec())
}

/// `bytes` with the content of its root element repeated until it holds at least `min_len` bytes.
fn repeat_content(bytes: &[u8], min_len: usize) -> Vec<u8> {
    let Some(range) = content_range(bytes) else {
        return bytes.to_vec();
    };
    let content = &bytes[range.clone()];
    let copies = min_len.div_ceil(content.len().max(1)).max(2);
    let mut out = bytes[..range.start].to_vec();
    for _ in 0..copies {
        out.extend_from_slice(content);
    }
    out.extend_from_slice(&bytes[range.end..]);
    out
}

/// A 2.0 motion with a pose, a kinematic and a marker sensor; `inject` goes into its second
/// measurement of joint angles.
fn motion_v2(name: &str, frames: usize, inject: &str) -> String {
    let mut pose = String::new();
    let mut joints = String::new();
    let mut markers = String::new();
    for f in 0..frames {
        let t = f as f64 * 0.01;
        pose.push_str(&format!(
            "<Measurement timestep=\"{t}\"><RootPosition>{f} 2 3</RootPosition><RootRotation>0 0 0.5</RootRotation></Measurement>\n"
        ));
        let extra = if f == 1 { inject } else { "" };
        joints.push_str(&format!(
            "<Measurement timestep=\"{t}\"><JointPosition>0.{f} -1.5</JointPosition>{extra}</Measurement>\n"
        ));
        markers.push_str(&format!(
            "<Measurement timestep=\"{t}\"><MarkerPosition name=\"C7\">1 {f} 3</MarkerPosition><MarkerPosition name=\"LTOE\">4 5 6</MarkerPosition></Measurement>\n"
        ));
    }
    format!(
        "\t<Motion name=\"{name}\" type=\"object\">\n\t\t<Model path=\"{name}.xml\"/>\n\t\t<Sensors>\n\
         <Sensor type=\"ModelPose\" version=\"1.0\"><Configuration/><Data>\n{pose}</Data></Sensor>\n\
         <Sensor type=\"Kinematic\" version=\"1.0\"><Configuration><Joint name=\"a\"/><Joint name=\"b\"/></Configuration><Data>\n{joints}</Data></Sensor>\n\
         <Sensor type=\"MoCapMarker\" version=\"1.0\"><Configuration/><Data>\n{markers}</Data></Sensor>\n\
         \t\t</Sensors>\n\t</Motion>\n"
    )
}

/// A legacy motion of `frames` frames; `inject` goes into its second frame.
fn motion_legacy(name: &str, frames: usize, inject: &str) -> String {
    let mut text = format!(
        "<Motion name='{name}'><Model><File>mmm.xml</File></Model>\n\
         <JointOrder><Joint name='a'/><Joint name='b'/></JointOrder><MotionFrames>\n"
    );
    for f in 0..frames {
        let extra = if f == 1 { inject } else { "" };
        text.push_str(&format!(
            "<MotionFrame><Timestep>{}</Timestep><RootPosition>{f} 2 3</RootPosition>\
             <RootRotation>0 0 1</RootRotation><JointPosition>0.{f} 1 </JointPosition>{extra}</MotionFrame>\n",
            f as f64 * 0.01
        ));
    }
    text + "</MotionFrames></Motion>\n"
}

/// A document of `motions` motions; `between(i)` is written before the i-th (0-based) and, for
/// `i == motions`, before the root's end; `inject(i)` goes into the i-th motion.
fn multi_motion(
    legacy: bool,
    motions: usize,
    between: impl Fn(usize) -> String,
    inject: impl Fn(usize) -> String,
) -> String {
    let mut text = String::from("<?xml version=\"1.0\"?>\n");
    text.push_str(if legacy {
        "<MMM>\n"
    } else {
        "<MMM version=\"2.0\">\n"
    });
    for i in 0..motions {
        text.push_str(&between(i));
        let name = format!("m{i}");
        text.push_str(&if legacy {
            motion_legacy(&name, 6, &inject(i))
        } else {
            motion_v2(&name, 6, &inject(i))
        });
    }
    text.push_str(&between(motions));
    text + "</MMM>\n"
}

/// The piece counts every check runs with: two (a 2-core machine) up to one cut per motion.
const PIECE_COUNTS: [usize; 6] = [2, 3, 4, 7, 16, 64];

#[test]
fn pieces_read_clean_documents_exactly() {
    for legacy in [false, true] {
        let text = multi_motion(legacy, 20, |_| String::new(), |_| String::new());
        let (file, problems) = validate_bytes(text.as_bytes(), None);
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(file.motions.len(), 20);
        for pieces in PIECE_COUNTS {
            assert!(
                pieces_agree("clean", text.as_bytes(), pieces),
                "{pieces} pieces"
            );
        }
    }
}

/// Problems in the first, a middle and the last motion keep their order, places and element
/// paths (`MMM/Motion[13]/…`, `MMM/Comments[2]`) when the motions are read on several threads.
#[test]
fn pieces_keep_every_problem_in_place() {
    let inject_v2 = |i: usize| match i {
        0 => "<JointVelocity>1 x</JointVelocity>".to_string(), // not a number
        12 => "<Note a=\"&nope;\">kept</Note>".to_string(),    // bad attribute in an extra
        19 => "<Note>kept as extra</Note>".to_string(),
        _ => String::new(),
    };
    let inject_legacy = |i: usize| match i {
        0 => "<JointVelocity>1 x</JointVelocity>".to_string(),
        12 => "<JointAcceleration>1</JointAcceleration>".to_string(),
        19 => "<Note>kept as extra</Note>".to_string(),
        _ => String::new(),
    };
    // Root-level extras of the same name in different pieces, one with a problem; a motion
    // without a name; text and comments between motions, one holding a `<Motion` tag.
    let between = |i: usize| match i {
        3 => "<Comments><Text>one</Text></Comments>\n".to_string(),
        8 => "<!-- <Motion name=\"in a comment\"> -->\n loose text \n".to_string(),
        10 => "<Comments b=\"&nope;\"/>\n".to_string(),
        15 => "<Motion/>\n".to_string(),
        20 => "<Comments><Text>last</Text></Comments>\n".to_string(),
        _ => String::new(),
    };
    for (legacy, inject) in [
        (false, &inject_v2 as &dyn Fn(usize) -> String),
        (true, &inject_legacy),
    ] {
        let text = multi_motion(legacy, 20, between, inject);
        let found = problems(&text);
        assert!(found.len() >= 4, "{found:?}");
        let paths: Vec<&str> = found
            .iter()
            .map(|p| p.location.element_path.as_str())
            .collect();
        assert!(
            paths.iter().any(|p| p.starts_with("MMM/Motion[1]/")),
            "{paths:?}"
        );
        assert!(
            paths.iter().any(|p| p.starts_with("MMM/Motion[16]")),
            "{paths:?}"
        );
        assert!(paths.contains(&"MMM/Comments[2]"), "{paths:?}");
        let mut read_in_pieces = false;
        for pieces in PIECE_COUNTS {
            read_in_pieces |= pieces_agree("problems", text.as_bytes(), pieces);
        }
        assert!(read_in_pieces, "never read in pieces");
    }
}

/// A syntax error stops the serial read where it is; in pieces it is found and the document
/// read again serially, so the result and the one problem are the serial ones.
#[test]
fn a_syntax_error_falls_back_to_the_serial_read() {
    let errors = [
        "<Broken></Mismatch>",
        "<!-- never closed",
        "&unknown;",
        "</Sensors>",
    ];
    for error in errors {
        let text = multi_motion(
            false,
            12,
            |_| String::new(),
            |i| {
                if i == 6 {
                    error.to_string()
                } else {
                    String::new()
                }
            },
        );
        assert_eq!(problems(&text).len(), 1, "{error}");
        for pieces in PIECE_COUNTS {
            assert!(!pieces_agree(error, text.as_bytes(), pieces), "{error}");
        }
        // Truncated anywhere: never a panic, always the serial result.
        for cut in (0..text.len()).step_by(997) {
            pieces_agree("truncated", &text.as_bytes()[..cut], 3);
        }
    }
}

/// Cuts at `<Motion` tags that are not children of the root (in a comment, CDATA, a processing
/// instruction, an attribute, a nested element) are found out, whatever the piece count.
#[test]
fn false_cuts_are_found_out() {
    let between = |i: usize| match i % 5 {
        1 => "<![CDATA[ <Motion name=\"x\"> ]]>".to_string(),
        2 => "<?note <Motion ?>".to_string(),
        3 => "<Group note=\"<Motion \"><Motion name=\"nested\"><Sensors/></Motion></Group>"
            .to_string(),
        4 => "<!-- <Motion> -->".to_string(),
        _ => String::new(),
    };
    let text = multi_motion(false, 15, between, |_| String::new());
    for pieces in PIECE_COUNTS {
        pieces_agree("false cuts", text.as_bytes(), pieces);
    }
}

#[test]
fn pieces_after_a_bom_and_around_odd_roots() {
    let text = multi_motion(
        false,
        8,
        |_| String::new(),
        |i| {
            if i == 7 {
                "<JointPosition>2</JointPosition>".into()
            } else {
                String::new()
            }
        },
    );
    let with_bom = [b"\xEF\xBB\xBF".as_slice(), text.as_bytes()].concat();
    assert!(pieces_agree("BOM", &with_bom, 3));
    let motion = motion_v2("m", 3, "");
    let odd = [
        format!("<MMM version=\"2.0\"/>{motion}"),
        format!("<MMM version=\"2.0\"/> text {motion}"),
        format!("<MMM>{motion}{motion}</MMM><MMM>{motion}</MMM>"),
        format!("<MMM>{motion}{motion}</MMM> trailing text <!-- {motion} -->"),
        format!("<Other>{motion}{motion}</Other>"),
        format!("<MMM version=\"2.0\">{motion}{motion}"),
        format!("<MMM version=\"2.0\"><Motion name=\"m\">{motion}</Motion>{motion}</MMM>"),
    ];
    for text in odd {
        for pieces in PIECE_COUNTS {
            pieces_agree(&text[..40], text.as_bytes(), pieces);
        }
    }
}

/// The problem cap: problems past `MAX_PROBLEMS` are counted, not kept, in pieces as serially.
#[test]
fn pieces_keep_the_problem_cap() {
    let bad = "<JointVelocity>x</JointVelocity>".repeat(600);
    let text = multi_motion(false, 40, |_| String::new(), |_| bad.clone());
    let (serial_count, kept) = {
        let parsed = parse_with(text.as_bytes(), None, Split::Serial);
        (parsed.count, parsed.problems.len())
    };
    assert!(serial_count > kept, "{serial_count} problems, {kept} kept");
    for pieces in [2, 5] {
        assert!(pieces_agree("cap", text.as_bytes(), pieces));
    }
}

/// Every MMM file of the shared corpus, its root's content repeated past the size at which a
/// machine with several cores reads it in pieces.
#[test]
fn corpus_files_read_the_same_in_pieces() {
    let Some(dir) = mmm_testdata::corpus("mmm") else {
        return;
    };
    let mut paths = Vec::new();
    let mut dirs = vec![dir];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).expect("corpus folder").flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "xml") {
                paths.push(path);
            }
        }
    }
    assert!(paths.len() >= 3, "{paths:?}");
    let mut read_in_pieces = 0;
    for path in &paths {
        let what = path.display().to_string();
        let large = repeat_content(&std::fs::read(path).expect("corpus file"), 600_000);
        for pieces in [2, 3, 8] {
            read_in_pieces += usize::from(pieces_agree(&what, &large, pieces));
        }
    }
    assert!(read_in_pieces >= 9, "{read_in_pieces} reads in pieces");
    // Above the size threshold the machine's cores are used without asking.
    let cut = mmm_testdata::corpus(
        "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml",
    )
    .expect("the Cut file");
    let large = repeat_content(&std::fs::read(cut).expect("Cut file"), 3 << 20);
    let machine = parse_with(&large, None, Split::Machine);
    let serial = parse_with(&large, None, Split::Serial);
    assert!(same(&machine.file, &serial.file));
    assert!(same(&machine.problems, &serial.problems));
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    assert_eq!(machine.in_pieces, cores > 1);
}

fn fuzz_seeds() -> Vec<Vec<u8>> {
    let dir = mmm_testdata::workspace_root().join("fuzz/seeds/mmm_xml");
    let seeds: Vec<Vec<u8>> = std::fs::read_dir(&dir)
        .expect("fuzz/seeds/mmm_xml")
        .flatten()
        .filter_map(|e| std::fs::read(e.path()).ok())
        .collect();
    assert!(seeds.len() >= 3, "{}", dir.display());
    seeds
}

/// The xml fuzz target's seeds, made large, and mutations of them (what the fuzz target checks
/// on every input, here on stable Rust).
#[test]
fn fuzz_seeds_read_the_same_in_pieces() {
    let seeds = fuzz_seeds();
    let mut read_in_pieces = 0;
    for seed in &seeds {
        let large = repeat_content(seed, 200_000);
        for pieces in PIECE_COUNTS {
            read_in_pieces += usize::from(pieces_agree("seed", &large, pieces));
        }
    }
    // Cuts after the processing instruction of a seed fail (the reader steps over it unseen).
    assert!(read_in_pieces >= 2 * PIECE_COUNTS.len(), "{read_in_pieces}");
    // Mutations: one mutated copy among clean ones, or the mutated seed repeated.
    let mut rng = mmm_testdata::fuzz::Rng(0x5eed);
    let mut mutants_in_pieces = 0;
    for round in 0..4000 {
        let seed = &seeds[rng.below(seeds.len())];
        let mutant = mmm_testdata::fuzz::mutate(&mut rng, seed);
        let input = if round % 2 == 0 {
            // Before a motion of the clean document, the mutant's root content.
            let clean = repeat_content(seed, 3000);
            let starts: Vec<usize> = memchr::memmem::find_iter(&clean, b"<Motion ").collect();
            let at = starts.get(rng.below(starts.len())).copied().unwrap_or(0);
            [&clean[..at], &root_content(&mutant), &clean[at..]].concat()
        } else {
            repeat_content(&mutant, 3000)
        };
        let pieces = 2 + rng.below(6);
        mutants_in_pieces += usize::from(pieces_agree("mutated seed", &input, pieces));
    }
    assert!(
        mutants_in_pieces > 400,
        "{mutants_in_pieces} mutants read in pieces"
    );
}

/// Problems of every kind the reader reports without stopping, at random motions and between
/// them, in random piece counts: always the serial result, and read in pieces.
#[test]
fn random_problems_read_the_same_in_pieces() {
    const IN_MEASUREMENT: [&str; 7] = [
        "<JointVelocity>1 nan</JointVelocity>",
        "<JointAcceleration>1</JointAcceleration>",
        "<Note a=\"&nope;\">x</Note>",
        "<JointVelocity>1 2</JointVelocity><JointVelocity>1 2</JointVelocity>",
        "<Note><Motion name=\"deep\"/></Note>",
        "<!-- <Motion> -->",
        "<JointPosition>3 4</JointPosition>",
    ];
    const BETWEEN: [&str; 6] = [
        "<Comments c=\"&nope;\"/>",
        "<Motion/>",
        "<Motion name=\"empty\"></Motion>",
        " text &amp; more ",
        "<!-- a comment -->",
        "<Comments><Motion name=\"nested\"/></Comments>",
    ];
    let mut rng = mmm_testdata::fuzz::Rng(0xdec0de);
    let mut read_in_pieces = 0;
    for round in 0..150 {
        let legacy = round % 3 == 0;
        let motions = 2 + rng.below(30);
        let picks: Vec<(usize, usize, usize)> = (0..=motions)
            .map(|_| {
                (
                    rng.below(4),
                    rng.below(IN_MEASUREMENT.len()),
                    rng.below(BETWEEN.len()),
                )
            })
            .collect();
        let text = multi_motion(
            legacy,
            motions,
            |i| match picks[i] {
                (0, _, b) => BETWEEN[b].to_string(),
                _ => String::new(),
            },
            |i| match picks[i] {
                (1, m, _) => IN_MEASUREMENT[m].to_string(),
                _ => String::new(),
            },
        );
        let pieces = 2 + rng.below(8);
        read_in_pieces += usize::from(pieces_agree("random problems", text.as_bytes(), pieces));
    }
    assert!(
        read_in_pieces > 50,
        "{read_in_pieces} of 150 read in pieces"
    );
}
