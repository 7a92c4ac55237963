//! Streaming reader for MMM motion XML, both dialects, into [`MotionFile`].
//!
//! The parser walks quick-xml events over the input bytes once, parses number lists straight from
//! the borrowed text, and keeps whatever it does not understand as [`XmlElement`]s. Every problem is
//! recorded with its place; reading stops only at malformed XML, so [`validate_bytes`](super::validate_bytes)
//! can list every problem of a file.

use std::borrow::Cow;

use quick_xml::events::BytesStart;

use super::events::{Ev, Events};
use crate::element::XmlElement;
use crate::error::ProblemKind;
use crate::motion::*;

/// How a document may be cut into pieces read on their own threads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Split {
    /// One thread.
    Serial,
    /// On every core when the root's content is at least [`PARALLEL_MIN_BYTES`].
    Machine,
    /// Into (at most) this many pieces whatever the size: tests and fuzzing.
    Forced(usize),
}

/// Below this much content (about 5 ms of parsing) a read stays on one thread: a thread costs far
/// less, but small files are read by the thousand in `batch`, which has its own jobs in parallel.
const PARALLEL_MIN_BYTES: usize = 2 << 20;

impl Split {
    fn pieces(self, content_bytes: usize) -> usize {
        match self {
            Split::Serial => 1,
            Split::Machine if content_bytes < PARALLEL_MIN_BYTES => 1,
            Split::Machine => std::thread::available_parallelism().map_or(1, usize::from),
            Split::Forced(pieces) => pieces,
        }
    }
}

/// A parallel read that could not prove it read what a serial one would (a syntax error, or a
/// cut that was not between two children of the root): read the document again on one thread.
pub(crate) struct Fallback;

/// Parse a whole document. Returns what could be read and every problem found.
pub(crate) fn parse(events: &mut Events<'_>, split: Split) -> Result<MotionFile, Fallback> {
    let mut file = MotionFile::default();
    loop {
        match events.next() {
            Ev::Start(start) => {
                if start.name().as_ref() != "MMM" {
                    let name = start.name().as_ref().to_string();
                    events.problem(ProblemKind::NotMmm(name));
                    events.skip();
                    continue;
                }
                parse_root(events, &start, &mut file, split)?;
            }
            Ev::Stop => break,
            Ev::Text(t) if !t.trim().is_empty() => {
                events.problem(ProblemKind::Syntax("text outside the root element".into()));
            }
            _ => {}
        }
    }
    Ok(file)
}

fn parse_root<'a>(
    events: &mut Events<'a>,
    start: &BytesStart<'a>,
    file: &mut MotionFile,
    split: Split,
) -> Result<(), Fallback> {
    let mut version = None;
    for (k, v) in events.attributes(start) {
        if k == "version" {
            version = Some(v);
        } else {
            file.attributes.push((k, v));
        }
    }
    // The version attribute is not kept: the writer derives it from the dialect it writes.
    file.format = match version.as_deref().map(str::trim) {
        Some("2.0") => Format::V2,
        Some(other) => {
            events.problem(ProblemKind::UnknownVersion(truncate(other)));
            sniff_dialect(events.rest())
        }
        // Files written by hand or by other tools often omit it: go by the content.
        None => sniff_dialect(events.rest()),
    };
    let cuts = cut_points(events, split);
    if !cuts.is_empty() {
        return parse_root_in_pieces(events, &cuts, file);
    }
    let format = file.format;
    for_each_child(events, |events, child| {
        root_child(events, child, format, file)
    });
    Ok(())
}

/// A child of the root element: a motion in the document's dialect, or anything else kept.
fn root_child<'a>(
    events: &mut Events<'a>,
    child: BytesStart<'a>,
    format: Format,
    file: &mut MotionFile,
) {
    if child.name().as_ref() == "Motion" {
        let motion = match format {
            Format::V2 => parse_motion_v2(events, &child),
            Format::Legacy => parse_motion_legacy(events, &child),
        };
        file.motions.push(motion);
    } else {
        file.extra.push(events.capture(&child));
    }
}

// ---------------------------------------------------------------------------------------------
// The root's children on several threads
//
// Real captures store several motions per file (subject and objects), the large ones hundreds.
// The content of the root is cut before `<Motion` starts near equal byte shares; every piece but
// the last is read by a reader of its own (`Events::piece_at`) on its own thread, the last by the
// document's reader, and the results are joined in document order. The cuts are only guesses (a
// `<Motion` may sit in a comment or deeper down): a piece is good when its reader ends exactly at
// the next cut, between children of the root, without a fatal error; then every reader saw what
// the serial read sees there, and `Events::merge_pieces` makes problems and element paths
// identical to it. Anything else reads the whole document again serially.

/// Where to cut the root's content (just read: the reader is right after the root's start tag),
/// empty for a serial read.
fn cut_points(events: &Events<'_>, split: Split) -> Vec<usize> {
    let content_start = events.position();
    let content = events.rest();
    let pieces = split.pieces(content.len());
    // `<MMM/>` has no content (its reader still owes the end event).
    if pieces < 2 || events.just_opened_empty() {
        return Vec::new();
    }
    let mut cuts: Vec<usize> = Vec::with_capacity(pieces - 1);
    for k in 1..pieces {
        // A cut after the previous one (and after the content's start: an empty first piece
        // would leave the work to one thread), the first one at or after an equal share, else
        // the last one before it.
        let after = cuts.last().map_or(0, |&last| last - content_start) + 1;
        let share = (content.len() * k / pieces).max(after);
        let cut =
            next_motion_start(content, share).or_else(|| last_motion_start(content, after, share));
        match cut {
            Some(at) => cuts.push(content_start + at),
            None => break,
        }
    }
    cuts
}

const MOTION_TAG: &[u8] = b"<Motion";

/// Whether a `<Motion` found at `at` is the whole tag name (not `<MotionFrame`) with only white
/// space after the previous tag, as between children of the root (not in a comment's text).
fn is_motion_tag(content: &[u8], at: usize) -> bool {
    let ends_name = match content.get(at + MOTION_TAG.len()) {
        Some(b) => matches!(b, b'>' | b'/') || b.is_ascii_whitespace(),
        None => false,
    };
    let before = content[..at]
        .iter()
        .rev()
        .find(|b| !b.is_ascii_whitespace());
    ends_name && before == Some(&b'>')
}

/// The first `<Motion` tag in `content` at or after `from`.
fn next_motion_start(content: &[u8], mut from: usize) -> Option<usize> {
    let finder = memchr::memmem::Finder::new(MOTION_TAG);
    while let Some(found) = finder.find(content.get(from..)?) {
        let at = from + found;
        if is_motion_tag(content, at) {
            return Some(at);
        }
        from = at + MOTION_TAG.len();
    }
    None
}

/// The last `<Motion` tag in `content` starting in `from..to`.
fn last_motion_start(content: &[u8], from: usize, mut to: usize) -> Option<usize> {
    let finder = memchr::memmem::FinderRev::new(MOTION_TAG);
    loop {
        let window = content.get(from..(to + MOTION_TAG.len()).min(content.len()))?;
        let at = from + finder.rfind(window)?;
        if is_motion_tag(content, at) {
            return Some(at);
        }
        to = at.checked_sub(1)?;
    }
}

/// The root's children read in pieces: `[start, cuts[0])`, …, each on its own thread, and the
/// last one, `[cuts[last], end of the root)`, by `events` itself.
fn parse_root_in_pieces<'a>(
    events: &mut Events<'a>,
    cuts: &[usize],
    file: &mut MotionFile,
) -> Result<(), Fallback> {
    let format = file.format;
    let starts = std::iter::once(events.position()).chain(cuts.iter().copied());
    let readers: Vec<(Events<'a>, usize)> = starts
        .zip(cuts.iter().copied())
        .map(|(start, end)| (events.piece_at(start), end))
        .collect();
    let last = cuts[cuts.len() - 1];
    let mark = events.problems.len();
    if !events.skip_to(last) {
        return Err(Fallback);
    }
    let pieces = std::thread::scope(|scope| {
        // A thread the system refuses is a fallback too, not a panic.
        let handles: Vec<_> = readers
            .into_iter()
            .map(|(mut piece, end)| {
                std::thread::Builder::new().spawn_scoped(scope, move || {
                    let mut part = MotionFile::default();
                    let good = read_piece(&mut piece, end, format, &mut part);
                    good.then_some((piece, part))
                })
            })
            .collect();
        if handles.iter().all(Result::is_ok) {
            for_each_child(events, |events, child| {
                root_child(events, child, format, file)
            });
        }
        handles
            .into_iter()
            .map(|h| h.ok().and_then(|h| h.join().ok().flatten()))
            .collect::<Vec<_>>()
    });
    // A fatal error anywhere: the serial read stops there, and reports it exactly.
    if events.stopped() {
        return Err(Fallback);
    }
    let pieces: Vec<(Events<'a>, MotionFile)> =
        pieces.into_iter().collect::<Option<_>>().ok_or(Fallback)?;
    let own = (
        std::mem::take(&mut file.motions),
        std::mem::take(&mut file.extra),
    );
    let mut readers = Vec::with_capacity(pieces.len());
    for (piece, part) in pieces {
        file.motions.extend(part.motions);
        file.extra.extend(part.extra);
        readers.push(piece);
    }
    file.motions.extend(own.0);
    file.extra.extend(own.1);
    events.merge_pieces(mark, readers);
    Ok(())
}

/// Read children of the root with a piece's reader until `end`; true when it got there exactly,
/// between children of the root, without a fatal error.
fn read_piece<'a>(
    events: &mut Events<'a>,
    end: usize,
    format: Format,
    file: &mut MotionFile,
) -> bool {
    loop {
        let at = events.position();
        if at >= end {
            return at == end;
        }
        match events.next() {
            Ev::Start(child) => {
                root_child(events, child, format, file);
                if events.stopped() || events.depth() != 1 {
                    return false;
                }
            }
            // The root's end (the cut was past it) or a fatal error.
            Ev::End | Ev::Stop => return false,
            _ => {}
        }
    }
}

/// The dialect of a document without a (known) version, from its structure: a `<Motion>` with
/// `<Sensors>` is 2.0, one with `<JointOrder>` or `<MotionFrames>` is legacy. `rest` starts just
/// after the root's start tag. Without either (no motion data) legacy loses nothing.
fn sniff_dialect(rest: &[u8]) -> Format {
    let mut reader = quick_xml::Reader::from_reader(rest);
    reader.config_mut().check_end_names = false;
    // Depth below the root: 1 inside a child of the root (`in_motion` when it is a Motion).
    let mut depth = 0usize;
    let mut in_motion = false;
    loop {
        let (name, opens) = match reader.read_event() {
            Ok(quick_xml::events::Event::Start(e)) => (e.name().as_ref().to_owned(), true),
            Ok(quick_xml::events::Event::Empty(e)) => (e.name().as_ref().to_owned(), false),
            Ok(quick_xml::events::Event::End(_)) if depth == 0 => return Format::Legacy,
            Ok(quick_xml::events::Event::End(_)) => {
                depth -= 1;
                continue;
            }
            Ok(quick_xml::events::Event::Eof) | Err(_) => return Format::Legacy,
            Ok(_) => continue,
        };
        if depth == 0 {
            in_motion = name == "Motion";
        } else if depth == 1 && in_motion {
            match name.as_str() {
                "Sensors" => return Format::V2,
                "JointOrder" | "MotionFrames" => return Format::Legacy,
                _ => {}
            }
        }
        depth += usize::from(opens);
    }
}

/// Call `f` for every child element of the current element; `f` must consume the child.
fn for_each_child<'a>(events: &mut Events<'a>, mut f: impl FnMut(&mut Events<'a>, BytesStart<'a>)) {
    let depth = events.depth();
    loop {
        match events.next() {
            Ev::Start(child) => {
                f(events, child);
                if events.depth() > depth {
                    // `f` returned early (fatal error inside): nothing more to read.
                    if events.stopped() {
                        return;
                    }
                }
            }
            Ev::End if events.depth() < depth => return,
            Ev::Stop => return,
            _ => {}
        }
    }
}

/// Split attributes into the one named `key` and the rest.
fn take_attribute(attrs: &mut Vec<(String, String)>, key: &str) -> Option<String> {
    let i = attrs.iter().position(|(k, _)| k == key)?;
    Some(attrs.remove(i).1)
}

fn motion_header(events: &mut Events<'_>, start: &BytesStart<'_>) -> Motion {
    let mut attributes = events.attributes(start);
    let name = take_attribute(&mut attributes, "name").unwrap_or_else(|| {
        events.problem(ProblemKind::MissingAttribute("name"));
        String::new()
    });
    Motion {
        name,
        type_attr: take_attribute(&mut attributes, "type"),
        synchronized: take_attribute(&mut attributes, "synchronized"),
        attributes,
        ..Motion::default()
    }
}

// ---------------------------------------------------------------------------------------------
// MMM 2.0

fn parse_motion_v2<'a>(events: &mut Events<'a>, start: &BytesStart<'a>) -> Motion {
    let mut motion = motion_header(events, start);
    for_each_child(events, |events, child| match child.name().as_ref() {
        "Model" => motion.model = Some(parse_model_v2(events, &child)),
        "Sensors" => for_each_child(events, |events, sensor| {
            if sensor.name().as_ref() == "Sensor" {
                motion.sensors.push(parse_sensor(events, &sensor));
            } else {
                // Not a sensor: keep it as an opaque "sensor" so it is written back in place.
                motion.sensors.push(Sensor::Other(events.capture(&sensor)));
            }
        }),
        _ => motion.extra.push(events.capture(&child)),
    });
    motion
}

fn parse_model_v2<'a>(events: &mut Events<'a>, start: &BytesStart<'a>) -> ModelRef {
    let mut attributes = events.attributes(start);
    let path = take_attribute(&mut attributes, "path").unwrap_or_else(|| {
        events.problem(ProblemKind::MissingAttribute("path"));
        String::new()
    });
    let mut model = ModelRef {
        path,
        attributes,
        ..ModelRef::default()
    };
    for_each_child(events, |events, child| match child.name().as_ref() {
        "ModelProcessorConfig" if model.processor.is_none() => {
            model.processor = Some(parse_processor(events, &child));
        }
        _ => model.extra.push(events.capture(&child)),
    });
    model
}

fn parse_processor<'a>(events: &mut Events<'a>, start: &BytesStart<'a>) -> ModelProcessorConfig {
    let mut attributes = events.attributes(start);
    let kind = take_attribute(&mut attributes, "type").unwrap_or_default();
    let mut config = ModelProcessorConfig {
        kind,
        attributes,
        ..Default::default()
    };
    for_each_child(events, |events, child| match child.name().as_ref() {
        "Height" if config.height_m.is_none() => config.height_m = scalar(events),
        "Mass" if config.mass_kg.is_none() => config.mass_kg = scalar(events),
        _ => config.extra.push(events.capture(&child)),
    });
    config
}

fn parse_sensor<'a>(events: &mut Events<'a>, start: &BytesStart<'a>) -> Sensor {
    let mut attributes = events.attributes(start);
    let kind = match attributes.iter().find(|(k, _)| k == "type") {
        Some((_, t)) => t.clone(),
        None => {
            events.problem(ProblemKind::MissingAttribute("type"));
            String::new()
        }
    };
    let typed = matches!(kind.as_str(), "Kinematic" | "ModelPose" | "MoCapMarker");
    if !typed {
        return Sensor::Other(capture_with(events, start, attributes));
    }
    take_attribute(&mut attributes, "type");
    let mut info = SensorInfo {
        name: take_attribute(&mut attributes, "name"),
        version: take_attribute(&mut attributes, "version"),
        description: take_attribute(&mut attributes, "description"),
        attributes,
        ..SensorInfo::default()
    };
    let mut sensor = match kind.as_str() {
        "Kinematic" => Sensor::Kinematic(KinematicSensor::default()),
        "ModelPose" => Sensor::ModelPose(ModelPoseSensor::default()),
        _ => Sensor::MoCapMarker(MarkerSensor::default()),
    };
    let mut scratch = Vec::new();
    let mut markers = MarkerRows::default();
    for_each_child(events, |events, child| match child.name().as_ref() {
        "Configuration" => parse_configuration(events, &mut sensor, &mut info),
        "Data" => for_each_child(events, |events, m| {
            if m.name().as_ref() == "Measurement" {
                parse_measurement(events, &m, &mut sensor, &mut scratch, &mut markers);
            } else {
                info.data_extra.push(events.capture(&m));
            }
        }),
        _ => info.extra.push(events.capture(&child)),
    });
    if let Sensor::MoCapMarker(m) = &mut sensor {
        markers.finish(m);
    }
    finish_sensor(&mut sensor);
    match &mut sensor {
        Sensor::Kinematic(s) => s.info = info,
        Sensor::ModelPose(s) => s.info = info,
        Sensor::MoCapMarker(s) => s.info = info,
        Sensor::Other(_) => {}
    }
    sensor
}

/// Capture an element whose attributes were already read.
fn capture_with<'a>(
    events: &mut Events<'a>,
    start: &BytesStart<'a>,
    attributes: Vec<(String, String)>,
) -> XmlElement {
    let mut e = events.capture(start);
    e.attributes = attributes;
    e
}

/// A `<Joint name="…"/>` of a joint list (2.0 `Configuration`, legacy `JointOrder`).
fn read_joint<'a>(events: &mut Events<'a>, start: &BytesStart<'a>, joints: &mut Vec<String>) {
    let attrs = events.attributes(start);
    match attrs.into_iter().find(|(key, _)| key == "name") {
        Some((_, name)) => {
            if joints.contains(&name) {
                events.problem(ProblemKind::DuplicateJoint(name.clone()));
            }
            joints.push(name);
        }
        None => events.problem(ProblemKind::MissingAttribute("name")),
    }
    events.skip();
}

fn parse_configuration<'a>(events: &mut Events<'a>, sensor: &mut Sensor, info: &mut SensorInfo) {
    for_each_child(events, |events, child| {
        match (child.name().as_ref(), &mut *sensor) {
            ("Joint", Sensor::Kinematic(k)) => read_joint(events, &child, &mut k.joints),
            _ => info.configuration_extra.push(events.capture(&child)),
        }
    });
}

fn parse_measurement<'a>(
    events: &mut Events<'a>,
    start: &BytesStart<'a>,
    sensor: &mut Sensor,
    scratch: &mut Vec<f64>,
    markers: &mut MarkerRows,
) {
    let index = sensor.timesteps_s().len();
    let (time, attrs) = measurement_attributes(events, start);
    let time = match time {
        Some(t) => t,
        None => {
            events.problem(ProblemKind::MissingAttribute("timestep"));
            f64::NAN
        }
    };
    check_time_increases(events, sensor.timesteps_s().last().copied(), time);
    match sensor {
        Sensor::Kinematic(k) => measure_kinematic(events, k, index, scratch),
        Sensor::ModelPose(p) => measure_pose(events, p, index, scratch),
        Sensor::MoCapMarker(m) => measure_markers(events, m, markers, index, scratch),
        Sensor::Other(_) => events.skip(),
    }
    let extra = match sensor {
        Sensor::Kinematic(k) => &mut k.measurement_extra,
        Sensor::ModelPose(p) => &mut p.measurement_extra,
        Sensor::MoCapMarker(m) => &mut m.measurement_extra,
        Sensor::Other(_) => return,
    };
    for (key, value) in attrs {
        extra.attributes.push(ExtraAttribute {
            measurement: index,
            element: None,
            key,
            value,
        });
    }
    match sensor {
        Sensor::Kinematic(k) => k.timesteps_s.push(time),
        Sensor::ModelPose(p) => p.timesteps_s.push(time),
        Sensor::MoCapMarker(m) => m.timesteps_s.push(time),
        Sensor::Other(_) => {}
    }
}

/// The `timestep` of a `Measurement` and its other attributes, without allocating for the common
/// case of `timestep` alone.
fn measurement_attributes(
    events: &mut Events<'_>,
    start: &BytesStart<'_>,
) -> (Option<f64>, Vec<(String, String)>) {
    let mut time = None;
    let mut others: Vec<(String, String)> = Vec::new();
    for attr in start.attributes().with_checks(false) {
        let Ok(attr) = attr else {
            events.problem(ProblemKind::Syntax("malformed attribute".into()));
            break;
        };
        let key = attr.key.as_ref();
        let duplicate =
            (key == "timestep" && time.is_some()) || others.iter().any(|(k, _)| k == key);
        match attr.normalized_value(quick_xml::XmlVersion::Implicit1_0) {
            _ if duplicate => {
                events.problem(ProblemKind::Syntax(format!("duplicate attribute `{key}`")))
            }
            Ok(v) if key == "timestep" => time = Some(parse_time(events, &v, false)),
            Ok(v) => others.push((key.to_string(), v.into_owned())),
            Err(e) => events.problem(ProblemKind::Syntax(format!("attribute: {e}"))),
        }
    }
    (time, others)
}

/// A time from an attribute of the open element, or from the text of the element just closed.
fn parse_time(events: &mut Events<'_>, text: &str, in_closed: bool) -> f64 {
    match text.trim().parse::<f64>() {
        Ok(t) if t.is_finite() => t,
        _ => {
            let kind = ProblemKind::NotANumber {
                value: truncate(text),
            };
            if in_closed {
                events.problem_in_closed(kind);
            } else {
                events.problem(kind);
            }
            f64::NAN
        }
    }
}

fn check_time_increases(events: &mut Events<'_>, previous: Option<f64>, current: f64) {
    if let Some(previous) = previous {
        if current <= previous {
            events.problem(ProblemKind::TimeNotIncreasing { previous, current });
        }
    }
}

/// Read the element's text as exactly `n` numbers appended to `out` (NaN-padded on error).
fn numbers_into(events: &mut Events<'_>, n: usize, out: &mut Vec<f64>) {
    let before = out.len();
    let found = match events.value_text() {
        Some(text) => parse_numbers(events, text, out),
        None => {
            let text = events.text();
            parse_numbers(events, text.as_bytes(), out)
        }
    };
    out.truncate(before + found.min(n));
    check_count(events, n, found, out);
}

/// Report a wrong number count in the element just read, and pad `out` with NaN to the `n` values
/// expected of it.
fn check_count(events: &mut Events<'_>, n: usize, found: usize, out: &mut Vec<f64>) {
    if found != n {
        events.problem_in_closed(ProblemKind::WrongCount { expected: n, found });
    }
    let start = out.len() - found.min(n);
    out.resize(start + n, f64::NAN);
}

/// Parse whitespace-separated numbers; bad tokens are reported and read as NaN. Returns the count.
///
/// Numbers are parsed straight from the text bytes (fast-float: exact, about twice the speed of
/// `str::parse` on these short tokens); MMM has no notation for missing values, so NaN and infinities
/// are errors like garbage.
fn parse_numbers(events: &mut Events<'_>, bytes: &[u8], out: &mut Vec<f64>) -> usize {
    let mut count = 0;
    let mut i = 0;
    loop {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        if i == bytes.len() {
            return count;
        }
        // A number must end at white space or the end of the text ("1.5x" is garbage).
        let parsed = fast_float2::parse_partial::<f64, _>(&bytes[i..]);
        let ends_token = |used: usize| bytes.get(i + used).is_none_or(u8::is_ascii_whitespace);
        let value = match parsed {
            Ok((v, used)) if used > 0 && ends_token(used) && v.is_finite() => {
                i += used;
                v
            }
            _ => {
                let end = bytes[i..]
                    .iter()
                    .position(u8::is_ascii_whitespace)
                    .map_or(bytes.len(), |n| i + n);
                let token = String::from_utf8_lossy(&bytes[i..end]);
                events.problem_in_closed(ProblemKind::NotANumber {
                    value: truncate(&token),
                });
                i = end;
                f64::NAN
            }
        };
        out.push(value);
        count += 1;
    }
}

fn truncate(s: &str) -> String {
    match s.char_indices().nth(40) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

fn scalar(events: &mut Events<'_>) -> Option<f64> {
    let mut v = Vec::with_capacity(1);
    numbers_into(events, 1, &mut v);
    v.first().copied().filter(|x| !x.is_nan())
}

fn vec3(events: &mut Events<'_>, scratch: &mut Vec<f64>) -> [f64; 3] {
    scratch.clear();
    numbers_into(events, 3, scratch);
    [scratch[0], scratch[1], scratch[2]]
}

fn measure_kinematic(
    events: &mut Events<'_>,
    k: &mut KinematicSensor,
    index: usize,
    scratch: &mut Vec<f64>,
) {
    let n = k.joints.len();
    let mut seen_position = false;
    for_each_child(events, |events, child| {
        if !read_joint_element(events, &child, k, index, &mut seen_position, scratch) {
            k.measurement_extra
                .items
                .push((index, events.capture(&child)));
        }
    });
    if !seen_position {
        events.problem(ProblemKind::MissingElement("JointPosition"));
        k.positions.resize((index + 1) * n, f64::NAN);
    }
}

/// A joint value element of a measurement or a legacy frame (`JointPosition`, `JointVelocity`,
/// `JointAcceleration`), read into `k`; false when `child` is none of them or a repeated position.
fn read_joint_element<'a>(
    events: &mut Events<'a>,
    child: &BytesStart<'a>,
    k: &mut KinematicSensor,
    index: usize,
    seen_position: &mut bool,
    scratch: &mut Vec<f64>,
) -> bool {
    let n = k.joints.len();
    let rows = match child.name().as_ref() {
        "JointPosition" if !*seen_position => None,
        "JointVelocity" => Some(&mut k.velocities),
        "JointAcceleration" => Some(&mut k.accelerations),
        _ => return false,
    };
    keep_element_attributes(events, child, &mut k.measurement_extra, index);
    match rows {
        Some(rows) => optional_row(events, rows, index, n, scratch),
        None => {
            *seen_position = true;
            numbers_into(events, n, &mut k.positions);
        }
    }
    true
}

/// `RootPosition` or `RootRotation` of a measurement or a legacy frame, into `root` (position,
/// rotation); false for anything else or a repeat.
fn read_root_element<'a>(
    events: &mut Events<'a>,
    child: &BytesStart<'a>,
    extra: &mut MeasurementExtras,
    index: usize,
    root: &mut (&mut Option<[f64; 3]>, &mut Option<[f64; 3]>),
    scratch: &mut Vec<f64>,
) -> bool {
    let slot = match child.name().as_ref() {
        "RootPosition" if root.0.is_none() => &mut *root.0,
        "RootRotation" if root.1.is_none() => &mut *root.1,
        _ => return false,
    };
    keep_element_attributes(events, child, extra, index);
    *slot = Some(vec3(events, scratch));
    true
}

/// An optional per-frame row (legacy `JointVelocity`): NaN rows stand for frames that lack it.
fn optional_row(
    events: &mut Events<'_>,
    rows: &mut Option<Vec<f64>>,
    index: usize,
    n: usize,
    scratch: &mut Vec<f64>,
) {
    let rows = rows.get_or_insert_with(Vec::new);
    if rows.len() > index * n {
        events.problem(ProblemKind::Other("repeated element".into()));
        events.skip();
        return;
    }
    rows.resize(index * n, f64::NAN);
    scratch.clear();
    numbers_into(events, n, scratch);
    rows.extend_from_slice(scratch);
}

fn measure_pose(
    events: &mut Events<'_>,
    p: &mut ModelPoseSensor,
    index: usize,
    scratch: &mut Vec<f64>,
) {
    let (mut position, mut rotation) = (None, None);
    for_each_child(events, |events, child| {
        let root = &mut (&mut position, &mut rotation);
        if !read_root_element(
            events,
            &child,
            &mut p.measurement_extra,
            index,
            root,
            scratch,
        ) {
            p.measurement_extra
                .items
                .push((index, events.capture(&child)));
        }
    });
    let nan3 = [f64::NAN; 3];
    if position.is_none() {
        events.problem(ProblemKind::MissingElement("RootPosition"));
    }
    if rotation.is_none() {
        events.problem(ProblemKind::MissingElement("RootRotation"));
    }
    p.root_position_mm.push(position.unwrap_or(nan3));
    p.root_rotation_rpy_rad.push(rotation.unwrap_or(nan3));
}

fn measure_markers<'a>(
    events: &mut Events<'a>,
    m: &mut MarkerSensor,
    rows: &mut MarkerRows,
    index: usize,
    scratch: &mut Vec<f64>,
) {
    let mut slot = 0; // expected label index: files list markers in the same order every frame
                      // Hot path: `<MarkerPosition name="C7">x y z</MarkerPosition>` read straight from the bytes.
    while let Some(child) = events.simple_child(b"MarkerPosition", b"name") {
        scratch.clear();
        let found = parse_numbers(events, child.text, scratch);
        check_count(events, 3, found, scratch);
        let position = [scratch[0], scratch[1], scratch[2]];
        match child.attribute {
            Some(name) => slot = rows.store(events, m, index, slot, Cow::Borrowed(name), position),
            None => m.unlabelled.push((index, position)),
        }
    }
    for_each_child(events, |events, child| {
        if child.name().as_ref() != "MarkerPosition" {
            m.measurement_extra
                .items
                .push((index, events.capture(&child)));
            return;
        }
        let (name, others) = marker_attributes(events, &child);
        let position = vec3(events, scratch);
        let Some(name) = name else {
            m.unlabelled.push((index, position));
            keep_value_attributes(&mut m.measurement_extra, index, "MarkerPosition", others);
            return;
        };
        slot = rows.store(events, m, index, slot, name, position);
        if !others.is_empty() {
            let element = format!("MarkerPosition:{}", m.labels[slot - 1]);
            keep_value_attributes(&mut m.measurement_extra, index, &element, others);
        }
    });
}

/// The labelled samples of a marker sensor while it is read, made dense (frames × labels) once at
/// its end: widening the matrix for every label first seen in a later frame would copy it once per
/// label, quadratic for captures of many short marker fragments.
#[derive(Default)]
struct MarkerRows {
    /// Label → index into `MarkerSensor::labels`.
    index: std::collections::HashMap<String, usize>,
    /// `(frame, label, position)` in reading order.
    samples: Vec<(usize, usize, [f64; 3])>,
    /// Per label, 1 + the last frame it was seen in (0: never), to find repeats in one frame.
    seen_in: Vec<usize>,
}

impl MarkerRows {
    /// Record a labelled marker position of frame `index`; returns the next expected label slot.
    fn store(
        &mut self,
        events: &mut Events<'_>,
        m: &mut MarkerSensor,
        index: usize,
        slot: usize,
        name: Cow<'_, str>,
        position: [f64; 3],
    ) -> usize {
        let label = match m.labels.get(slot) {
            Some(l) if *l == *name => slot,
            _ => match self.index.get(name.as_ref()) {
                Some(&i) => i,
                None => {
                    let name = name.into_owned();
                    self.index.insert(name.clone(), m.labels.len());
                    m.labels.push(name);
                    self.seen_in.push(0);
                    m.labels.len() - 1
                }
            },
        };
        if self.seen_in[label] == index + 1 {
            events.problem_in_closed(ProblemKind::Other(format!(
                "marker `{}` repeated in one measurement",
                m.labels[label]
            )));
        }
        self.seen_in[label] = index + 1;
        self.samples.push((index, label, position));
        label + 1
    }

    /// Fill the dense `positions_mm` and `present` of `m` (the last sample of a repeat wins).
    fn finish(self, m: &mut MarkerSensor) {
        let width = m.labels.len();
        let cells = m.timesteps_s.len() * width;
        m.positions_mm = vec![[f64::NAN; 3]; cells];
        m.present = vec![false; cells];
        for (frame, label, position) in self.samples {
            let k = frame * width + label;
            if let (Some(p), Some(present)) = (m.positions_mm.get_mut(k), m.present.get_mut(k)) {
                *p = position;
                *present = true;
            }
        }
    }
}

/// The `name` attribute of a `MarkerPosition` (borrowed: no allocation per marker) and any others.
fn marker_attributes<'s>(
    events: &mut Events<'_>,
    start: &'s BytesStart<'_>,
) -> (Option<Cow<'s, str>>, Vec<(String, String)>) {
    let mut name = None;
    let mut others: Vec<(String, String)> = Vec::new();
    // quick-xml's duplicate check allocates per element; with one or two attributes ours is free.
    for attr in start.attributes().with_checks(false) {
        let Ok(attr) = attr else {
            events.problem(ProblemKind::Syntax("malformed attribute".into()));
            break;
        };
        let value = match attr.normalized_value(quick_xml::XmlVersion::Implicit1_0) {
            Ok(v) => v,
            Err(e) => {
                events.problem(ProblemKind::Syntax(format!("attribute: {e}")));
                continue;
            }
        };
        let key = attr.key.as_ref();
        let duplicate = (key == "name" && name.is_some()) || others.iter().any(|(k, _)| k == key);
        if duplicate {
            events.problem(ProblemKind::Syntax(format!("duplicate attribute `{key}`")));
        } else if key == "name" {
            name = Some(value);
        } else {
            others.push((key.to_string(), value.into_owned()));
        }
    }
    (name, others)
}

/// Keep the attributes of a value element (`<RootPosition unit="…">`), which the model has no
/// field for; free when there are none, as in every real file.
fn keep_element_attributes(
    events: &mut Events<'_>,
    start: &BytesStart<'_>,
    extra: &mut MeasurementExtras,
    index: usize,
) {
    if start.attributes_raw().trim().is_empty() {
        return;
    }
    let attrs = events.attributes(start);
    keep_value_attributes(extra, index, start.name().as_ref(), attrs);
}

/// Keep attributes of a value element that the model has no field for.
fn keep_value_attributes(
    extra: &mut MeasurementExtras,
    index: usize,
    element: &str,
    attrs: Vec<(String, String)>,
) {
    for (key, value) in attrs {
        let element = Some(element.to_string());
        extra.attributes.push(ExtraAttribute {
            measurement: index,
            element,
            key,
            value,
        });
    }
}

fn finish_sensor(sensor: &mut Sensor) {
    if let Sensor::Kinematic(k) = sensor {
        pad_optional_rows(k);
    }
}

/// Frames after the last `JointVelocity`/`JointAcceleration` lack it: NaN rows.
fn pad_optional_rows(k: &mut KinematicSensor) {
    let full = k.timesteps_s.len() * k.joints.len();
    for rows in [&mut k.velocities, &mut k.accelerations]
        .into_iter()
        .flatten()
    {
        rows.resize(full, f64::NAN);
    }
}

// ---------------------------------------------------------------------------------------------
// Legacy

/// A legacy motion becomes a `ModelPose` sensor (root) and a `Kinematic` sensor (`JointOrder`).
fn parse_motion_legacy<'a>(events: &mut Events<'a>, start: &BytesStart<'a>) -> Motion {
    let mut motion = motion_header(events, start);
    let mut processor = None;
    let mut kinematic: Option<KinematicSensor> = None;
    let mut pose = ModelPoseSensor::default();
    let mut frames = LegacyFrames::default();
    let mut joint_order = false;
    for_each_child(events, |events, child| match child.name().as_ref() {
        "Model" if motion.model.is_none() => {
            motion.model = Some(parse_model_legacy(events, &child))
        }
        "ModelProcessorConfig" if processor.is_none() => {
            processor = Some(parse_processor(events, &child))
        }
        "JointOrder" if !joint_order => {
            joint_order = true;
            let mut k = parse_joint_order(events);
            if let Some(read) = kinematic.take() {
                // Frames came before the joint order: their values could not be assigned.
                if !read.timesteps_s.is_empty() {
                    events.problem(ProblemKind::Other("JointOrder after MotionFrames".into()));
                }
                k.info.extra = read.info.extra;
            }
            kinematic = Some(k);
        }
        "MotionFrames" => {
            let k = kinematic.get_or_insert_with(KinematicSensor::default);
            frames.read(events, k, &mut pose);
        }
        _ => motion.extra.push(events.capture(&child)),
    });
    if let Some(p) = processor {
        motion.model.get_or_insert_with(ModelRef::default).processor = Some(p);
    }
    if frames.has_root {
        pose.root_position_mm
            .resize(pose.timesteps_s.len(), [f64::NAN; 3]);
        pose.root_rotation_rpy_rad
            .resize(pose.timesteps_s.len(), [f64::NAN; 3]);
        motion.sensors.push(Sensor::ModelPose(pose));
    }
    // A Kinematic sensor stands for JointOrder; frames with neither root nor joints keep their
    // timesteps in one (with no joints) so nothing is lost.
    if let Some(mut k) = kinematic {
        let lone_timesteps = !frames.has_root && !k.timesteps_s.is_empty();
        if joint_order || frames.has_joints || lone_timesteps {
            motion.sensors.push(Sensor::Kinematic(k));
        } else if let Some(Sensor::ModelPose(pose)) = motion.sensors.last_mut() {
            // Root-only motion: unknown frame content travels with the root pose.
            // (Its own extras are only value-element attributes, so the items stay in frame order.)
            let extra = std::mem::take(&mut k.measurement_extra);
            pose.measurement_extra.items.extend(extra.items);
            pose.measurement_extra.attributes.extend(extra.attributes);
            pose.info.extra = std::mem::take(&mut k.info.extra);
        }
    }
    motion
}

fn parse_model_legacy<'a>(events: &mut Events<'a>, start: &BytesStart<'a>) -> ModelRef {
    let mut attributes = events.attributes(start);
    let mut model = ModelRef {
        path: take_attribute(&mut attributes, "path").unwrap_or_default(),
        attributes,
        ..Default::default()
    };
    for_each_child(events, |events, child| match child.name().as_ref() {
        "File" if model.path.is_empty() => model.path = events.text().trim().to_string(),
        "ModelProcessorConfig" if model.processor.is_none() => {
            model.processor = Some(parse_processor(events, &child))
        }
        _ => model.extra.push(events.capture(&child)),
    });
    model
}

fn parse_joint_order(events: &mut Events<'_>) -> KinematicSensor {
    let mut k = KinematicSensor::default();
    for_each_child(events, |events, child| {
        if child.name().as_ref() == "Joint" {
            read_joint(events, &child, &mut k.joints);
        } else {
            k.info.configuration_extra.push(events.capture(&child));
        }
    });
    k
}

#[derive(Default)]
struct LegacyFrames {
    has_root: bool,
    has_joints: bool,
}

impl LegacyFrames {
    fn read(
        &mut self,
        events: &mut Events<'_>,
        k: &mut KinematicSensor,
        pose: &mut ModelPoseSensor,
    ) {
        let mut scratch = Vec::new();
        for_each_child(events, |events, frame| {
            if frame.name().as_ref() == "MotionFrame" {
                self.read_frame(events, k, pose, &mut scratch);
            } else {
                k.info.extra.push(events.capture(&frame));
            }
        });
    }

    fn read_frame(
        &mut self,
        events: &mut Events<'_>,
        k: &mut KinematicSensor,
        pose: &mut ModelPoseSensor,
        scratch: &mut Vec<f64>,
    ) {
        let index = k.timesteps_s.len();
        let n = k.joints.len();
        let (mut time, mut position, mut rotation, mut joints) = (None, None, None, false);
        for_each_child(events, |events, child| match child.name().as_ref() {
            "Timestep" if time.is_none() => {
                let text = events.text();
                time = Some(parse_time(events, &text, true));
            }
            _ => {
                let root = &mut (&mut position, &mut rotation);
                let known = read_root_element(
                    events,
                    &child,
                    &mut pose.measurement_extra,
                    index,
                    root,
                    scratch,
                ) || read_joint_element(events, &child, k, index, &mut joints, scratch);
                if !known {
                    k.measurement_extra
                        .items
                        .push((index, events.capture(&child)));
                }
            }
        });
        let time = time.unwrap_or_else(|| {
            events.problem(ProblemKind::MissingElement("Timestep"));
            f64::NAN
        });
        check_time_increases(events, k.timesteps_s.last().copied(), time);
        k.timesteps_s.push(time);
        if !joints && n > 0 {
            events.problem(ProblemKind::MissingElement("JointPosition"));
        }
        k.positions.resize((index + 1) * n, f64::NAN);
        self.has_joints |= joints;
        if position.is_some() || rotation.is_some() {
            if !self.has_root && index > 0 {
                events.problem(ProblemKind::Other(
                    "root pose missing in earlier frames".into(),
                ));
            }
            self.has_root = true;
        }
        if self.has_root {
            if position.is_none() {
                events.problem(ProblemKind::MissingElement("RootPosition"));
            }
            if rotation.is_none() {
                events.problem(ProblemKind::MissingElement("RootRotation"));
            }
            pose.timesteps_s.resize(index, f64::NAN);
            pose.root_position_mm.resize(index, [f64::NAN; 3]);
            pose.root_rotation_rpy_rad.resize(index, [f64::NAN; 3]);
            pose.timesteps_s.push(time);
            pose.root_position_mm
                .push(position.unwrap_or([f64::NAN; 3]));
            pose.root_rotation_rpy_rad
                .push(rotation.unwrap_or([f64::NAN; 3]));
        }
        pad_optional_rows(k);
    }
}
