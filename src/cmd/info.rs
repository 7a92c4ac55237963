//! `mmm info FILE [--json]`.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::input::{self, InputKind};
use crate::exit::{self, Outcome};
use mmm::MotionFile;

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
        InputKind::Motion => motion_file_json(&input::read_motions(&args.file)?)?,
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
            serde_json::to_value(capture.summary())?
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
pub fn motion_file_json(file: &MotionFile) -> anyhow::Result<Value> {
    Ok(serde_json::to_value(mmm::summary::FileSummary::of(file))?)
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
