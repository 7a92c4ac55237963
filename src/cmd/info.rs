//! `mmm info FILE [--json]`.

use std::path::{Path, PathBuf};

use serde_json::{json, Map, Value};

use super::input::{self, InputKind};
use crate::exit::{self, Outcome};
use mmm::{Motion, MotionFile, Sensor};

#[derive(clap::Args)]
pub struct Args {
    /// An MMM motion (legacy or 2.0), a capture file or a model.
    pub file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// For a CSV export no preset recognises: a TOML column map (see the README).
    #[arg(long, value_name = "MAP.toml")]
    pub mapping: Option<PathBuf>,
    /// A capture's up axis (default: the format's convention; C3D: found in the markers).
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub up: Option<mmm_converters::axes::Up>,
    /// A BVH file's length unit (default: guessed from its rest height, with a warning).
    #[arg(long, value_enum, value_name = "UNIT")]
    pub bvh_unit: Option<super::export::UnitArg>,
}

pub fn run(args: Args) -> exit::Result {
    let mut warnings = Vec::new();
    let info = match input::kind(&args.file)? {
        InputKind::Motion => motion_file_json(&input::read_motions(&args.file)?),
        InputKind::Model => model_json(&args.file)?,
        InputKind::HandoverDb => {
            serde_json::to_value(mmm_handover::Database::load(&args.file)?.summary())?
        }
        InputKind::Capture => {
            let options = mmm_converters::capture::ReadOptions {
                up: args.up,
                bvh_unit: args.bvh_unit.map(Into::into),
            };
            let capture = super::capture::read_with(&args.file, args.mapping.as_deref(), options)?;
            warnings = capture.warnings.clone();
            capture_json(&capture)
        }
    };
    if args.json {
        exit::print(&format!("{}\n", serde_json::to_string_pretty(&info)?));
    } else {
        exit::print(&describe(&args.file, &info));
    }
    // What the reader found missing or guessed: on stderr, exit 3 (also listed in --json).
    Ok(Outcome::Warnings(warnings))
}

/// The `--json` document of a motion file.
pub fn motion_file_json(file: &MotionFile) -> Value {
    json!({
        "format": file.format.as_str(),
        "motions": file.motions.iter().map(motion_json).collect::<Vec<_>>(),
    })
}

fn motion_json(m: &Motion) -> Value {
    let mut o = Map::new();
    o.insert("name".into(), json!(m.name));
    o.insert("kind".into(), json!(m.kind().as_str()));
    if let Some(model) = &m.model {
        o.insert("model".into(), json!(model.path));
    }
    if let Some(h) = m.height_m() {
        o.insert("height_m".into(), json!(h));
    }
    if let Some(kg) = m.mass_kg() {
        o.insert("mass_kg".into(), json!(kg));
    }
    o.insert(
        "sensors".into(),
        m.sensors.iter().map(sensor_json).collect(),
    );
    Value::Object(o)
}

fn sensor_json(s: &Sensor) -> Value {
    let times = s.timesteps_s();
    let mut o = Map::new();
    o.insert("type".into(), json!(s.type_name()));
    o.insert("frames".into(), json!(s.frame_count()));
    if let (Some(first), Some(last)) = (times.first(), times.last()) {
        o.insert("duration_s".into(), json!(round(last - first, 9)));
    }
    if let Some(rate) = rate_hz(times) {
        o.insert("rate_hz".into(), json!(round(rate, 6)));
    }
    match s {
        Sensor::Kinematic(k) => {
            o.insert("joints".into(), json!(k.joints));
        }
        Sensor::MoCapMarker(m) => {
            o.insert("markers".into(), json!(m.labels));
        }
        _ => {}
    }
    if let Some(events) = mmm::events::EventSensor::from_sensor(s) {
        o.insert("frames".into(), json!(events.events.len()));
        if let Some(frame) = events.first_frame {
            o.insert("first_frame".into(), json!(frame));
        }
        o.insert("time_offset_s".into(), json!(events.time_offset_s));
        o.insert("events".into(), events_json(&events.events));
    }
    Value::Object(o)
}

/// Sampling rate from the median time step (robust to a dropped frame).
pub fn rate_hz(times: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    Some(1.0 / steps[steps.len() / 2])
}

/// Round to `decimals` places, so that 99.99999999999991 Hz reads 100 and 10.6000000001 s 10.6
/// (dividing by the power of ten gives the double nearest the decimal).
fn round(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (x * scale).round() / scale
}

fn model_json(path: &Path) -> anyhow::Result<Value> {
    let tree = mmm::model::simox::load_file(path)?;
    Ok(json!({
        "format": "simox-model",
        "nodes": tree.node_count(),
        "dofs": tree.dof_count(),
        "joints": tree.joint_names().collect::<Vec<_>>(),
        "markers": tree.points().iter().map(|p| p.name.as_str()).collect::<Vec<_>>(),
    }))
}

/// A human-readable rendering of an info document.
fn describe(path: &Path, info: &Value) -> String {
    let mut s = format!(
        "{}: {}\n",
        path.display(),
        info["format"].as_str().unwrap_or("?")
    );
    if let Some(motions) = info["motions"].as_array() {
        for m in motions {
            s += &describe_motion(m);
        }
        return s;
    }
    if let Some(o) = info.as_object() {
        for (k, v) in o.iter().filter(|(k, _)| *k != "format") {
            s += &format!("  {k}: {}\n", short(v));
        }
    }
    s
}

fn describe_motion(m: &Value) -> String {
    let mut s = format!(
        "  motion '{}' ({})",
        m["name"].as_str().unwrap_or(""),
        m["kind"].as_str().unwrap_or("")
    );
    if let Some(model) = m["model"].as_str() {
        s += &format!(", model {model}");
    }
    if let Some(h) = m["height_m"].as_f64() {
        s += &format!(", height {h} m");
    }
    if let Some(kg) = m["mass_kg"].as_f64() {
        s += &format!(", mass {kg} kg");
    }
    s.push('\n');
    for sensor in m["sensors"].as_array().into_iter().flatten() {
        if let Some(events) = sensor["events"].as_array() {
            s += &describe_events(sensor, events);
            continue;
        }
        s += &format!(
            "    {}: {} frames",
            sensor["type"].as_str().unwrap_or(""),
            sensor["frames"]
        );
        if let Some(d) = sensor["duration_s"].as_f64() {
            s += &format!(", {d} s");
        }
        if let Some(r) = sensor["rate_hz"].as_f64() {
            s += &format!(", {r} Hz");
        }
        for key in ["joints", "markers"] {
            if let Some(names) = sensor[key].as_array() {
                s += &format!(", {} {key}: {}", names.len(), short(&sensor[key]));
            }
        }
        s.push('\n');
    }
    s
}

/// `Events: 12 events (Foot Strike, …), from capture frame 148 (1.47 s)`.
fn describe_events(sensor: &Value, events: &[Value]) -> String {
    let labels: Vec<Value> = events.iter().map(|e| e["label"].clone()).collect();
    let mut s = format!("    Events: {} events", events.len());
    if !labels.is_empty() {
        s += &format!(" ({})", short(&Value::Array(labels)));
    }
    if let Some(frame) = sensor["first_frame"].as_u64() {
        s += &format!(
            ", from capture frame {frame} ({} s)",
            sensor["time_offset_s"].as_f64().unwrap_or(0.0)
        );
    }
    s + "\n"
}

/// Lists shortened to their first few items.
fn short(v: &Value) -> String {
    match v.as_array() {
        Some(items) if items.len() > 6 => {
            let head: Vec<String> = items[..5].iter().map(plain).collect();
            format!("{}, … ({} more)", head.join(", "), items.len() - 5)
        }
        Some(items) => items.iter().map(plain).collect::<Vec<_>>().join(", "),
        None => plain(v),
    }
}

fn plain(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The `mmm info CAPTURE --json` object: format, points, frames, rates, units, labels, point
/// kinds, analog channels, C3D processor/storage, events. Fields that do not apply are omitted.
fn capture_json(capture: &mmm_converters::Capture) -> Value {
    let m = &capture.markers;
    let mut o = Map::new();
    o.insert("format".into(), json!(capture.format.as_str()));
    o.insert("points".into(), json!(m.points()));
    o.insert("frames".into(), json!(m.frames));
    o.insert("rate_hz".into(), json!(m.rate_hz));
    o.insert("units".into(), json!(m.units.as_str()));
    o.insert("labels".into(), json!(m.labels));
    o.insert(
        "point_kinds".into(),
        json!(m.kinds.iter().map(|k| k.as_str()).collect::<Vec<_>>()),
    );
    if capture.format == mmm_converters::capture::Format::C3d || m.analog.channels() > 0 {
        o.insert("analog_channels".into(), json!(m.analog.channels()));
    }
    if m.analog.channels() > 0 {
        o.insert("analog_rate_hz".into(), json!(m.analog.rate_hz));
        o.insert("analog_labels".into(), json!(m.analog.labels));
    }
    if let Some((p, s)) = capture.c3d {
        o.insert("processor".into(), json!(p.as_str()));
        o.insert("storage".into(), json!(s.as_str()));
    }
    if !capture.warnings.is_empty() {
        let warnings: Vec<Value> = capture
            .warnings
            .iter()
            .map(|w| json!({"kind": w.kind.as_str(), "message": w.message, "place": w.place}))
            .collect();
        o.insert("warnings".into(), Value::Array(warnings));
    }
    if let Some(h) = m.subject_height_m {
        o.insert("subject_height_m".into(), json!(h));
    }
    if let Some(kg) = m.subject_mass_kg {
        o.insert("subject_mass_kg".into(), json!(kg));
    }
    o.insert("up".into(), json!(capture.up.up.to_string()));
    o.insert("up_source".into(), json!(capture.up.source.as_str()));
    if !m.events.is_empty() {
        o.insert("events".into(), events_json(&m.events));
    }
    if let Some(frame) = m.first_frame.filter(|&f| f > 1) {
        o.insert("first_frame".into(), json!(frame));
        o.insert("time_offset_s".into(), json!(m.time_offset_s()));
    }
    Value::Object(o)
}

/// Events as JSON objects `{label, time_s, context, subject, icon_id}`, empty fields left out.
fn events_json(events: &[mmm::events::Event]) -> Value {
    events
        .iter()
        .map(|e| {
            let mut o = Map::new();
            o.insert("label".into(), json!(e.label));
            o.insert("time_s".into(), json!(e.time_s));
            for (key, value) in [("context", &e.context), ("subject", &e.subject)] {
                if !value.is_empty() {
                    o.insert(key.into(), json!(value));
                }
            }
            if let Some(icon) = e.icon_id {
                o.insert("icon_id".into(), json!(icon));
            }
            Value::Object(o)
        })
        .collect()
}
