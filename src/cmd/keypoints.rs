//! `mmm keypoints DEMO.xml... -o GENERALISED.xml [--states N] [--joints LIST | --markers LIST]
//! [--report R.json]`: the HMM common key points of several demonstrations of one action and the
//! generalised motion through them (`mmm_primitives::keypoints`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use mmm::{Motion, Warning, WarningKind};
use mmm_primitives::hmm::{GaussianHmm, TrainOptions, MIN_COVARIANCE};
use mmm_primitives::keypoints::{
    self, CommonKeyPoints, Demonstration, KeyPointError, LearnOptions,
};
use serde_json::{json, Value};

use super::input;
use crate::exit::{self, Outcome};
use crate::output::write_atomically;

/// The version of the report's layout; a change that renames or removes a field raises it.
pub const REPORT_VERSION: u32 = 1;

#[derive(clap::Args)]
pub struct Args {
    /// The demonstrations: MMM motion files, one demonstration each.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The generalised motion (.xml): joint angles, or the markers of `--markers`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// HMM states (default: half the fewest key points of any demonstration, at least 2).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=200))]
    pub states: Option<u16>,
    /// Joints to use, comma-separated (default: the joints every demonstration has).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "LIST",
        conflicts_with = "markers"
    )]
    pub joints: Vec<String>,
    /// Work on these recorded markers (mm) instead of joint angles, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub markers: Vec<String>,
    /// At most this many Baum–Welch iterations.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub iterations: u32,
    /// The motion to use in files with several motions (default: the only one, else the first human).
    #[arg(long)]
    pub motion: Option<String>,
    /// The model, every demonstration's observations and likelihood, and the common key points
    /// as JSON (`-`: stdout).
    #[arg(long)]
    pub report: Option<PathBuf>,
}

/// What the demonstrations are compared on.
enum Channels {
    Joints(Vec<String>),
    Markers(Vec<String>),
}

impl Channels {
    /// One name per channel: the joint, or `<marker>_x|_y|_z`.
    fn names(&self) -> Vec<String> {
        match self {
            Channels::Joints(joints) => joints.clone(),
            Channels::Markers(markers) => markers
                .iter()
                .flat_map(|m| ["x", "y", "z"].map(|a| format!("{m}_{a}")))
                .collect(),
        }
    }

    fn unit(&self) -> &'static str {
        match self {
            Channels::Joints(_) => "rad",
            Channels::Markers(_) => "mm",
        }
    }
}

/// One loaded demonstration.
struct Demo {
    path: PathBuf,
    motion: Motion,
    data: Demonstration,
}

pub fn run(args: Args) -> exit::Result {
    if mmm::io::extension(&args.output).as_deref() != Some("xml") {
        return Err(exit::usage(format!(
            "{}: keypoints writes the generalised motion as an MMM motion (.xml)",
            args.output.display()
        )));
    }
    let motions = load(&args)?;
    let mut warnings = Vec::new();
    let channels = choose_channels(&args, &motions, &mut warnings)?;
    let demos = sample(&motions, &channels, &mut warnings)?;
    let options = LearnOptions {
        states: args.states.map(usize::from),
        train: TrainOptions {
            max_iterations: args.iterations as usize,
            ..TrainOptions::default()
        },
        ..LearnOptions::default()
    };
    let data: Vec<Demonstration> = demos.iter().map(|d| d.data.clone()).collect();
    let learnt = keypoints::learn(&data, channels.names().len(), &options)
        .map_err(|e| name_demo(e, &demos))?;
    let generalised = generalised_motion(&learnt, &channels, &demos[0].motion);
    write_atomically(&args.output, |w| {
        Ok(mmm::xml::write(&generalised, w, mmm::Format::V2)?)
    })?;
    if let Some(path) = &args.report {
        let doc = report(&learnt, &channels, &demos, options.train, &warnings);
        let text = serde_json::to_string_pretty(&doc)? + "\n";
        write_atomically(path, |w| Ok(w.write_all(text.as_bytes())?))?;
    }
    Ok(Outcome::Warnings(warnings))
}

fn load(args: &Args) -> anyhow::Result<Vec<(PathBuf, Motion)>> {
    args.files
        .iter()
        .map(|path| {
            let file = input::read_motions(path)?;
            let motion = input::select(&file, args.motion.as_deref(), path)?.clone();
            Ok((path.clone(), motion))
        })
        .collect()
}

/// The channels of `--joints` / `--markers`, or the joints every demonstration has (a
/// `data_dropped` warning lists the joints some demonstrations have and others lack).
fn choose_channels(
    args: &Args,
    motions: &[(PathBuf, Motion)],
    warnings: &mut Vec<Warning>,
) -> anyhow::Result<Channels> {
    if !args.markers.is_empty() {
        return Ok(Channels::Markers(args.markers.clone()));
    }
    if !args.joints.is_empty() {
        return Ok(Channels::Joints(args.joints.clone()));
    }
    let joint_sets: Vec<Vec<String>> = motions
        .iter()
        .map(|(_, m)| m.joint_trajectory().joints)
        .collect();
    let shared: Vec<String> = joint_sets[0]
        .iter()
        .filter(|j| joint_sets.iter().all(|set| set.contains(j)))
        .cloned()
        .collect();
    if shared.is_empty() {
        let (path, _) = &motions[0];
        bail!(
            "the demonstrations share no joint ({} has {}); for marker-only motions give --markers",
            path.display(),
            if joint_sets[0].is_empty() {
                "none"
            } else {
                "others"
            }
        );
    }
    let mut dropped: Vec<&String> = joint_sets
        .iter()
        .flatten()
        .filter(|j| !shared.contains(j))
        .collect();
    dropped.sort();
    dropped.dedup();
    if !dropped.is_empty() {
        let names: Vec<&str> = dropped.iter().map(|s| s.as_str()).collect();
        warnings.push(Warning::new(
            WarningKind::DataDropped,
            format!(
                "the demonstrations have different joint sets; {} joint(s) not in every one left out: {}",
                names.len(),
                names.join(", ")
            ),
        ));
    }
    Ok(Channels::Joints(shared))
}

/// Every demonstration's channels on its frames; frames with a missing value (NaN joint, absent
/// marker) are left out with a `data_dropped` warning.
fn sample(
    motions: &[(PathBuf, Motion)],
    channels: &Channels,
    warnings: &mut Vec<Warning>,
) -> anyhow::Result<Vec<Demo>> {
    let mut demos = Vec::with_capacity(motions.len());
    for (path, motion) in motions {
        let (times, rows) = match channels {
            Channels::Joints(joints) => joint_rows(path, motion, joints)?,
            Channels::Markers(markers) => marker_rows(path, motion, markers)?,
        };
        let mut data = Demonstration {
            times_s: Vec::with_capacity(times.len()),
            values: Vec::new(),
        };
        let mut missing = 0;
        for (t, row) in times.iter().zip(rows) {
            if row.iter().all(|v| v.is_finite()) {
                data.times_s.push(*t);
                data.values.extend(row);
            } else {
                missing += 1;
            }
        }
        if missing > 0 {
            warnings.push(
                Warning::new(
                    WarningKind::DataDropped,
                    format!(
                        "{missing} of {} frames with a missing or non-finite value left out",
                        times.len()
                    ),
                )
                .at(path.display().to_string()),
            );
        }
        demos.push(Demo {
            path: path.clone(),
            motion: motion.clone(),
            data,
        });
    }
    Ok(demos)
}

/// Times and per-frame joint values (rad, NaN where missing).
fn joint_rows(
    path: &Path,
    motion: &Motion,
    joints: &[String],
) -> anyhow::Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let trajectory = motion.joint_trajectory();
    let columns = columns(path, motion, ("joint", joints), &trajectory.joints, |j| {
        trajectory.joint_index(j)
    })?;
    let rows = (0..trajectory.frames())
        .map(|f| columns.iter().map(|&c| trajectory.frame(f)[c]).collect())
        .collect();
    Ok((trajectory.timesteps_s, rows))
}

/// Times and per-frame marker coordinates (mm, NaN where the marker is absent).
fn marker_rows(
    path: &Path,
    motion: &Motion,
    markers: &[String],
) -> anyhow::Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let sensor = motion.markers().with_context(|| {
        format!(
            "{}: motion '{}' has no recorded markers (MoCapMarker sensor)",
            path.display(),
            motion.name
        )
    })?;
    let columns = columns(path, motion, ("marker", markers), &sensor.labels, |m| {
        mmm_fit::marker_set::label_column(&sensor.labels, m)
    })?;
    let rows = (0..sensor.frames())
        .map(|f| {
            columns
                .iter()
                .flat_map(|&c| sensor.position_mm(f, c).unwrap_or([f64::NAN; 3]))
                .collect()
        })
        .collect();
    Ok((sensor.timesteps_s.clone(), rows))
}

/// The column of each `wanted` name (`what`: joint or marker) by `find`; an error naming the file,
/// the motion and the names it has when one is missing.
fn columns(
    path: &Path,
    motion: &Motion,
    (what, wanted): (&str, &[String]),
    available: &[String],
    find: impl Fn(&str) -> Option<usize>,
) -> anyhow::Result<Vec<usize>> {
    wanted
        .iter()
        .map(|name| {
            find(name).with_context(|| {
                format!(
                    "{}: motion '{}' has no {what} {name} ({what}s: {})",
                    path.display(),
                    motion.name,
                    available.join(", ")
                )
            })
        })
        .collect()
}

/// A library error with the demonstration's file instead of its index.
fn name_demo(e: KeyPointError, demos: &[Demo]) -> anyhow::Error {
    let demo = match &e {
        KeyPointError::TooFewFrames { demo, .. }
        | KeyPointError::Shape { demo, .. }
        | KeyPointError::NotFinite { demo, .. }
        | KeyPointError::Times { demo, .. } => Some(*demo),
        _ => None,
    };
    match demo.and_then(|d| demos.get(d)) {
        Some(d) => anyhow::Error::new(e).context(d.path.display().to_string()),
        None => e.into(),
    }
}

/// The generalised motion as an MMM 2.0 file: a `Kinematic` sensor (with the first
/// demonstration's model) or a `MoCapMarker` sensor.
fn generalised_motion(
    learnt: &CommonKeyPoints,
    channels: &Channels,
    first: &Motion,
) -> mmm::MotionFile {
    let (times, values) = learnt.reproduce();
    let info = mmm::SensorInfo {
        version: Some("1.0".into()),
        ..mmm::SensorInfo::default()
    };
    let sensor = match channels {
        Channels::Joints(joints) => mmm::Sensor::Kinematic(mmm::KinematicSensor {
            info,
            joints: joints.clone(),
            timesteps_s: times,
            positions: values,
            ..mmm::KinematicSensor::default()
        }),
        Channels::Markers(markers) => {
            let positions_mm: Vec<[f64; 3]> =
                values.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
            mmm::Sensor::MoCapMarker(mmm::MarkerSensor {
                info,
                labels: markers.clone(),
                timesteps_s: times,
                present: vec![true; positions_mm.len()],
                positions_mm,
                ..mmm::MarkerSensor::default()
            })
        }
    };
    let motion = Motion {
        name: format!("{}_generalised", first.name),
        model: match channels {
            Channels::Joints(_) => first.model.clone(),
            Channels::Markers(_) => None,
        },
        sensors: vec![sensor],
        ..Motion::default()
    };
    mmm::MotionFile {
        format: mmm::Format::V2,
        motions: vec![motion],
        ..mmm::MotionFile::default()
    }
}

fn rows(values: &[f64], width: usize) -> Vec<&[f64]> {
    values.chunks(width).collect()
}

/// Start probabilities, transitions, means and diagonal covariances of `model`.
fn parameters(model: &GaussianHmm) -> Value {
    json!({
        "start_prob": model.start_prob,
        "transitions": rows(&model.transitions, model.states),
        "means": rows(&model.means, model.features),
        "covariances": rows(&model.variances, model.features),
    })
}

/// The report (documented in the README, `mmm keypoints`).
fn report(
    learnt: &CommonKeyPoints,
    channels: &Channels,
    demos: &[Demo],
    train: TrainOptions,
    warnings: &[Warning],
) -> Value {
    let names = channels.names();
    let mut features = names.clone();
    features.push("time".into());
    let model = &learnt.model;
    let demonstrations: Vec<Value> = demos
        .iter()
        .zip(&learnt.demonstrations)
        .map(|(d, a)| {
            json!({
                "file": d.path.display().to_string(),
                "motion": d.motion.name,
                "frames": d.data.times_s.len(),
                "key_frames": a.key_frames,
                "key_times_s": a.key_frames.iter().map(|&k| d.data.times_s[k]).collect::<Vec<_>>(),
                "observations": rows(&a.observations, model.features),
                "log_likelihood": a.log_likelihood,
                "viterbi": a.states,
            })
        })
        .collect();
    let common: Vec<Value> = learnt
        .common
        .iter()
        .map(|p| json!({"state": p.state, "time_s": p.time_s, "values": p.values, "velocities": p.velocities}))
        .collect();
    let mut doc = json!({
        "version": REPORT_VERSION,
        "unit": channels.unit(),
        "channels": names,
        "features": features,
        "time_weight": learnt.time_weight,
        "states": model.states,
        "initial": parameters(&learnt.initial),
        "iterations": learnt.training.iterations,
        "converged": learnt.training.converged,
        "tolerance": train.tolerance,
        "min_covariance": MIN_COVARIANCE,
        "covariance_prior": mmm_primitives::hmm::train::COVARIANCE_PRIOR,
        "log_likelihood_history": learnt.training.log_likelihoods,
        "log_likelihood": learnt.demonstrations.iter().map(|a| a.log_likelihood).sum::<f64>(),
        "demonstrations": demonstrations,
        "common_key_points": common,
        "generalised": {
            "duration_s": learnt.duration_s,
            "frame_interval_s": learnt.frame_interval_s,
        },
        "warnings": crate::batch::by_kind(warnings),
    });
    for (key, value) in parameters(model).as_object().into_iter().flatten() {
        doc[key] = value.clone();
    }
    doc
}
