//! `mmm primitives learn|reproduce|segment`: dynamic movement primitives over MMM motions (the
//! library is `mmm_primitives::dmp`; its docs give the equations and the JSON files).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use mmm::{Motion, Warning, WarningKind};
use mmm_primitives::dmp::{
    self, BasisCount, Channel, Demonstration, Formulation, Parameters, Primitive, Reproduction,
    Trajectory, Unit,
};
use serde_json::{json, Value};

use super::input;
use crate::exit::{self, Outcome};
use crate::output::write_atomically;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(clap::Subcommand)]
pub enum Command {
    /// Learn one DMP per joint (or marker coordinate) from one or several demonstrations.
    Learn(LearnArgs),
    /// Integrate a primitive file into an MMM motion (.xml) or a CSV, towards a new start, goal
    /// or duration.
    Reproduce(ReproduceArgs),
    /// Split a motion at its velocity minima into point-to-point segments, one DMP each.
    Segment(SegmentArgs),
}

/// What a demonstration is made of, shared by `learn` and `segment`.
#[derive(clap::Args)]
pub struct ChannelArgs {
    /// Which motion of each file (default: the only one, or the first human motion).
    #[arg(long)]
    pub motion: Option<String>,
    /// Joints to learn, comma-separated, or `all` (default: all, unless --markers is given).
    /// With joints, the root pose (ModelPose) is learned too, as channels root_x, root_y, root_z
    /// (mm) and root_roll, root_pitch, root_yaw (rad, unwrapped).
    #[arg(long, value_name = "LIST|all")]
    pub joints: Option<String>,
    /// Markers to learn as Cartesian DMPs (x, y, z in mm, world frame), comma-separated.
    #[arg(long, value_name = "LIST")]
    pub markers: Option<String>,
    /// Bases per channel (default: 20 per second of the mean demonstration duration, at least
    /// 10).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=10_000))]
    pub basis: Option<u32>,
    /// 2013 (default: Ijspeert et al. 2013 / Pastor et al. 2009, a new goal keeps the shape) or
    /// 2002 (Ijspeert, Nakanishi & Schaal 2002, the forcing term scaled by the goal offset).
    #[arg(long, default_value = "2013", value_parser = parse_formulation)]
    pub formulation: Formulation,
}

#[derive(clap::Args)]
pub struct LearnArgs {
    /// MMM motion files, one demonstration each (several: time-normalised, weights averaged,
    /// their spread kept).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The primitive file (JSON, format mmm-primitives version 1).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    #[command(flatten)]
    pub channels: ChannelArgs,
}

#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// A primitive file written by `mmm primitives learn`.
    pub file: PathBuf,
    /// .xml (an MMM 2.0 motion) or .csv (`time`, then one column per channel).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Start values: a JSON object {"<joint or marker_axis>": value} (rad, mm); channels it does
    /// not name keep the demonstrations' start.
    #[arg(long, value_name = "J.json")]
    pub start: Option<PathBuf>,
    /// Goal values, like --start. A joint goal outside the reference model's limits is clamped
    /// (warning, exit 3).
    #[arg(long, value_name = "J.json")]
    pub goal: Option<PathBuf>,
    /// Duration, s (default: the demonstrations' mean).
    #[arg(long, value_name = "S", value_parser = duration_s)]
    pub duration: Option<f64>,
    /// Output samples per second (default 100). Integration is semi-implicit Euler at the
    /// primitive's fixed step (1 ms), whatever the rate.
    #[arg(long, value_name = "HZ", value_parser = rate_hz)]
    pub rate: Option<f64>,
    /// Integrate this long past the duration, s, with the forcing term off, so that a new goal
    /// is reached (a third to a half of the duration is enough); default 0.
    #[arg(long, value_name = "S", value_parser = settle_s)]
    pub settle: Option<f64>,
    /// Write a robot motion instead, through the retargeter (a shipped robot name or a robot
    /// file, as `mmm retarget --robot`); .xml output only.
    #[arg(long)]
    pub robot: Option<String>,
}

#[derive(clap::Args)]
pub struct SegmentArgs {
    /// An MMM motion file.
    pub input: PathBuf,
    /// The segments file (JSON, format mmm-segments version 1).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    #[command(flatten)]
    pub channels: ChannelArgs,
}

pub fn run(args: Args) -> exit::Result {
    match args.command {
        Command::Learn(a) => learn(&a),
        Command::Reproduce(a) => reproduce(&a),
        Command::Segment(a) => segment(&a),
    }
}

fn parse_formulation(text: &str) -> Result<Formulation, String> {
    Formulation::from_name(text).ok_or_else(|| format!("{text:?}: 2002 or 2013"))
}

fn duration_s(text: &str) -> Result<f64, String> {
    super::positive_number(text, 3600.0, "s")
}

fn rate_hz(text: &str) -> Result<f64, String> {
    super::positive_number(text, 10_000.0, "Hz")
}

fn settle_s(text: &str) -> Result<f64, String> {
    if text.trim() == "0" {
        return Ok(0.0);
    }
    super::positive_number(text, 3600.0, "s")
}

/// The channel names of the root pose, in the order they are learned.
const ROOT_CHANNELS: [(&str, Unit); 6] = [
    ("root_x", Unit::Mm),
    ("root_y", Unit::Mm),
    ("root_z", Unit::Mm),
    ("root_roll", Unit::Rad),
    ("root_pitch", Unit::Rad),
    ("root_yaw", Unit::Rad),
];

fn learn(args: &LearnArgs) -> exit::Result {
    let mut demos = Vec::new();
    let mut names = Vec::new();
    let mut subject = None;
    for path in &args.files {
        let file = input::read_motions(path)?;
        let motion = input::select(&file, args.channels.motion.as_deref(), path)?;
        demos.push(demonstration(motion, &args.channels, path)?);
        names.push(motion.name.clone());
        subject = subject.or_else(|| subject_of(motion));
    }
    let learned = dmp::learn(&demos, &parameters(&args.channels)).map_err(|e| {
        anyhow::Error::new(e).context(format!("learning from {}", list(&args.files)))
    })?;
    let source = json!({
        "files": args.files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "motions": names,
        "subject": subject,
    });
    write_json(&args.output, &learned.primitive.to_json(Some(&source)))?;
    Ok(Outcome::Warnings(learned.warnings))
}

fn list(paths: &[PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(", ")
}

fn parameters(args: &ChannelArgs) -> Parameters {
    let mut p = Parameters {
        formulation: args.formulation,
        ..Parameters::default()
    };
    if let Some(n) = args.basis {
        p.basis_count = BasisCount::Fixed(n as usize);
    }
    p
}

/// Height and mass of a human motion's subject, for the reproduced motion.
fn subject_of(motion: &Motion) -> Option<Value> {
    let height = motion.height_m()?;
    Some(json!({ "height_m": height, "mass_kg": motion.mass_kg() }))
}

/// The demonstration of one motion: the joints (and root pose) and markers asked for.
fn demonstration(
    motion: &Motion,
    args: &ChannelArgs,
    path: &Path,
) -> anyhow::Result<Demonstration> {
    let in_file = |e: dmp::SourceError| anyhow::Error::new(e).context(path.display().to_string());
    let markers: Option<Vec<String>> = args.markers.as_deref().map(split_list);
    let joints = match (args.joints.as_deref(), &markers) {
        (Some("all"), _) | (None, None) => Some(None),
        (Some(list), _) => Some(Some(split_list(list))),
        (None, Some(_)) => None,
    };
    let mut parts = Vec::new();
    if let Some(joints) = joints {
        let demo = dmp::joint_demonstration(motion, joints.as_deref()).map_err(in_file)?;
        parts.push(with_root(motion, demo));
    }
    if let Some(labels) = &markers {
        parts.push(dmp::marker_demonstration(motion, labels).map_err(in_file)?);
    }
    join(parts).with_context(|| format!("{}: motion {}", path.display(), motion.name))
}

fn split_list(list: &str) -> Vec<String> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_owned)
        .collect()
}

/// The joint demonstration with the root pose appended (when the motion has one): position in
/// mm, roll/pitch/yaw in rad unwrapped so that a turn through ±π stays continuous.
fn with_root(motion: &Motion, mut demo: Demonstration) -> Demonstration {
    let trajectory = motion.joint_trajectory();
    let (Some(position), Some(rotation)) = (
        trajectory.root_position_mm.as_ref(),
        trajectory.root_rotation_rpy_rad.as_ref(),
    ) else {
        return demo;
    };
    let width = demo.channels.len();
    let frames = demo.frames();
    let mut rpy: Vec<[f64; 3]> = rotation.clone();
    for axis in 0..3 {
        for f in 1..rpy.len() {
            let step = rpy[f][axis] - rpy[f - 1][axis];
            let turns = (step / std::f64::consts::TAU).round();
            rpy[f][axis] -= turns * std::f64::consts::TAU;
        }
    }
    let mut values = Vec::with_capacity(frames * (width + 6));
    for f in 0..frames {
        values.extend_from_slice(&demo.values[f * width..(f + 1) * width]);
        values.extend_from_slice(&position[f]);
        values.extend_from_slice(&rpy[f]);
    }
    demo.channels
        .extend(ROOT_CHANNELS.iter().map(|(name, unit)| Channel {
            name: (*name).to_owned(),
            unit: *unit,
        }));
    demo.values = values;
    demo
}

/// Joint and marker demonstrations side by side; they must share their time stamps.
fn join(parts: Vec<Demonstration>) -> anyhow::Result<Demonstration> {
    let mut parts = parts.into_iter();
    let Some(mut all) = parts.next() else {
        bail!("nothing to learn: no joints and no markers");
    };
    for part in parts {
        let same = part.times_s.len() == all.times_s.len()
            && part
                .times_s
                .iter()
                .zip(&all.times_s)
                .all(|(a, b)| (a - b).abs() <= mmm::motion::SAME_TIME_S);
        if !same {
            bail!("the joints and the markers have different time stamps: learn them apart");
        }
        let (wa, wb) = (all.channels.len(), part.channels.len());
        let mut values = Vec::with_capacity(all.values.len() + part.values.len());
        for f in 0..all.frames() {
            values.extend_from_slice(&all.values[f * wa..(f + 1) * wa]);
            values.extend_from_slice(&part.values[f * wb..(f + 1) * wb]);
        }
        all.channels.extend(part.channels);
        all.values = values;
    }
    Ok(all)
}

fn write_json(path: &Path, value: &Value) -> anyhow::Result<()> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        Ok(writeln!(w)?)
    })
}

fn reproduce(args: &ReproduceArgs) -> exit::Result {
    let extension = mmm::io::extension(&args.output).unwrap_or_default();
    if args.robot.is_some() && extension != "xml" {
        return Err(exit::usage(format!(
            "{}: --robot writes an MMM robot motion: give an .xml output",
            args.output.display()
        )));
    }
    let bytes = std::fs::read(&args.file).with_context(|| args.file.display().to_string())?;
    let (primitive, source) = dmp::read_primitive(&bytes)
        .map_err(|e| anyhow::Error::new(e).context(args.file.display().to_string()))?;
    let mut warnings = Vec::new();
    let start = overrides(
        &primitive,
        args.start.as_deref(),
        Which::Start,
        &mut warnings,
    )?;
    let goal = overrides(&primitive, args.goal.as_deref(), Which::Goal, &mut warnings)?;
    let how = Reproduction {
        start,
        goal,
        duration_s: args.duration,
        rate_hz: args.rate,
        settle_s: args.settle,
    };
    let mut trajectory = primitive
        .reproduce(&how)
        .with_context(|| format!("reproducing {}", args.file.display()))?;
    warnings.extend(clamp_to_limits(&mut trajectory));
    let subject = source.as_ref().and_then(|s| s.get("subject")).cloned();
    let motion = to_motion(&trajectory, subject.as_ref());
    if let Some(robot) = &args.robot {
        if motion.kinematic_sensors().next().is_none() {
            bail!(
                "{}: the primitive has no joint channels: a robot motion is retargeted from joint \
                 angles (learn with --joints)",
                args.file.display()
            );
        }
        warnings.extend(super::retarget::retarget_to_xml(
            &motion,
            &args.file,
            &args.output,
            robot,
        )?);
    } else if extension == "xml" {
        let file = mmm::MotionFile {
            format: mmm::Format::V2,
            motions: vec![motion],
            ..mmm::MotionFile::default()
        };
        write_atomically(&args.output, |w| {
            Ok(mmm::xml::write(&file, w, mmm::Format::V2)?)
        })?;
    } else {
        write_atomically(&args.output, |w| write_csv(&trajectory, w))?;
    }
    Ok(Outcome::Warnings(warnings))
}

/// The values of a `J.json` map in the primitive's channel order (the primitive's own where the
/// map names none); joint values outside the reference model's limits are clamped.
/// Which end of the motion a `J.json` gives.
#[derive(Clone, Copy, PartialEq)]
enum Which {
    Start,
    Goal,
}

fn overrides(
    primitive: &Primitive,
    path: Option<&Path>,
    which: Which,
    warnings: &mut Vec<Warning>,
) -> anyhow::Result<Option<Vec<f64>>> {
    let Some(path) = path else { return Ok(None) };
    let text = std::fs::read(path).with_context(|| path.display().to_string())?;
    let map: BTreeMap<String, f64> = serde_json::from_slice(&text).with_context(|| {
        format!(
            "{}: expected a JSON object of numbers {{\"<joint or marker_axis>\": value}}",
            path.display()
        )
    })?;
    let mut values: Vec<f64> = primitive
        .channels
        .iter()
        .map(|c| match which {
            Which::Start => c.start,
            Which::Goal => c.goal,
        })
        .collect();
    let limits = Limits::reference();
    for (name, &value) in &map {
        let Some(c) = primitive.channel_index(name) else {
            let names: Vec<&str> = primitive
                .channels
                .iter()
                .map(|c| c.channel.name.as_str())
                .collect();
            bail!(
                "{}: {name} is no channel of the primitive (channels: {})",
                path.display(),
                names.join(", ")
            );
        };
        if !value.is_finite() {
            bail!("{}: {name}: not a finite number", path.display());
        }
        values[c] = match limits.clamp(name, value) {
            Some(clamped) => {
                warnings.push(
                    Warning::new(
                        WarningKind::ValueClamped,
                        format!(
                            "{name} = {value} rad is outside the reference model's limits; \
                             clamped to {clamped}"
                        ),
                    )
                    .at(path.display().to_string()),
                );
                clamped
            }
            None => value,
        };
    }
    Ok(Some(values))
}

/// The joint limits of the MMM reference model.
struct Limits {
    tree: mmm::KinematicTree,
}

impl Limits {
    fn reference() -> Limits {
        Limits {
            tree: mmm::model::reference_model(),
        }
    }

    /// `Some(clamped)` when `value` of joint `name` is outside its limits.
    fn clamp(&self, name: &str, value: f64) -> Option<f64> {
        let j = self.tree.joint_index(name)?;
        let (lo, hi) = (self.tree.lower_limits()[j], self.tree.upper_limits()[j]);
        (value < lo || value > hi).then(|| value.clamp(lo, hi))
    }
}

/// Reproduced joint values outside the reference model's limits, clamped: one warning per
/// joint, with how many samples and how far.
fn clamp_to_limits(trajectory: &mut Trajectory) -> Vec<Warning> {
    let limits = Limits::reference();
    let width = trajectory.channels.len();
    let mut warnings = Vec::new();
    for (c, channel) in trajectory.channels.iter().enumerate() {
        let (mut count, mut worst) = (0, 0.0_f64);
        for f in 0..trajectory.frames() {
            let v = &mut trajectory.values[f * width + c];
            if let Some(clamped) = limits.clamp(&channel.name, *v) {
                count += 1;
                worst = worst.max((*v - clamped).abs());
                *v = clamped;
            }
        }
        if count > 0 {
            warnings.push(
                Warning::new(
                    WarningKind::ValueClamped,
                    format!(
                        "{count} samples outside the reference model's limits (up to {worst:.4} \
                         rad), clamped"
                    ),
                )
                .at(channel.name.clone()),
            );
        }
    }
    warnings
}

/// `time`, then one column per channel.
fn write_csv(trajectory: &Trajectory, w: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let mut line = String::from("time");
    for c in &trajectory.channels {
        line.push(',');
        line.push_str(&c.name);
    }
    writeln!(w, "{line}")?;
    for f in 0..trajectory.frames() {
        line.clear();
        line.push_str(&trajectory.times_s[f].to_string());
        for v in trajectory.frame(f) {
            line.push(',');
            line.push_str(&v.to_string());
        }
        writeln!(w, "{line}")?;
    }
    Ok(())
}

/// The reproduced motion: joints as a Kinematic sensor, the root channels as a ModelPose,
/// marker coordinates as a MoCapMarker sensor; on the reference model, scaled to the subject
/// the primitive was learned from.
fn to_motion(trajectory: &Trajectory, subject: Option<&Value>) -> Motion {
    let width = trajectory.channels.len();
    let frames = trajectory.frames();
    let column = |c: usize| (0..frames).map(move |f| trajectory.values[f * width + c]);
    let root: Vec<Option<usize>> = ROOT_CHANNELS
        .iter()
        .map(|(name, _)| trajectory.channels.iter().position(|c| c.name == *name))
        .collect();
    let is_root = |name: &str| ROOT_CHANNELS.iter().any(|(n, _)| *n == name);
    let joints: Vec<usize> = (0..width)
        .filter(|&c| {
            trajectory.channels[c].unit == Unit::Rad && !is_root(&trajectory.channels[c].name)
        })
        .collect();
    let mut sensors = Vec::new();
    if !joints.is_empty() {
        let mut positions = Vec::with_capacity(frames * joints.len());
        for f in 0..frames {
            positions.extend(joints.iter().map(|&c| trajectory.values[f * width + c]));
        }
        sensors.push(mmm::Sensor::Kinematic(mmm::KinematicSensor {
            joints: joints
                .iter()
                .map(|&c| trajectory.channels[c].name.clone())
                .collect(),
            timesteps_s: trajectory.times_s.clone(),
            positions,
            ..mmm::KinematicSensor::default()
        }));
    }
    if root.iter().all(Option::is_some) {
        let values: Vec<Vec<f64>> = root
            .iter()
            .flatten()
            .map(|&c| column(c).collect())
            .collect();
        sensors.push(mmm::Sensor::ModelPose(mmm::ModelPoseSensor {
            timesteps_s: trajectory.times_s.clone(),
            root_position_mm: (0..frames)
                .map(|f| [values[0][f], values[1][f], values[2][f]])
                .collect(),
            root_rotation_rpy_rad: (0..frames)
                .map(|f| [values[3][f], values[4][f], values[5][f]])
                .collect(),
            ..mmm::ModelPoseSensor::default()
        }));
    }
    if let Some(markers) = marker_sensor(trajectory) {
        sensors.push(mmm::Sensor::MoCapMarker(markers));
    }
    let processor = subject.and_then(|s| {
        Some(mmm::ModelProcessorConfig {
            kind: "Winter".to_owned(),
            height_m: Some(s.get("height_m")?.as_f64()?),
            mass_kg: s.get("mass_kg").and_then(Value::as_f64),
            ..mmm::ModelProcessorConfig::default()
        })
    });
    Motion {
        name: "primitive".to_owned(),
        model: Some(mmm::ModelRef {
            path: "mmm.xml".to_owned(),
            processor,
            ..mmm::ModelRef::default()
        }),
        sensors,
        ..Motion::default()
    }
}

/// Marker coordinates (`<label>_x`, `_y`, `_z`, mm) as a MoCapMarker sensor.
fn marker_sensor(trajectory: &Trajectory) -> Option<mmm::MarkerSensor> {
    let width = trajectory.channels.len();
    let mut labels: Vec<(String, [usize; 3])> = Vec::new();
    for (c, channel) in trajectory.channels.iter().enumerate() {
        let Some(label) = channel.name.strip_suffix("_x") else {
            continue;
        };
        if channel.unit != Unit::Mm || label == "root" {
            continue;
        }
        let find = |axis: &str| {
            trajectory
                .channels
                .iter()
                .position(|x| x.name == format!("{label}_{axis}"))
        };
        if let (Some(y), Some(z)) = (find("y"), find("z")) {
            labels.push((label.to_owned(), [c, y, z]));
        }
    }
    if labels.is_empty() {
        return None;
    }
    let frames = trajectory.frames();
    let mut positions_mm = Vec::with_capacity(frames * labels.len());
    for f in 0..frames {
        let row = &trajectory.values[f * width..(f + 1) * width];
        positions_mm.extend(
            labels
                .iter()
                .map(|(_, [x, y, z])| [row[*x], row[*y], row[*z]]),
        );
    }
    Some(mmm::MarkerSensor {
        labels: labels.into_iter().map(|(l, _)| l).collect(),
        timesteps_s: trajectory.times_s.clone(),
        present: vec![true; positions_mm.len()],
        positions_mm,
        ..mmm::MarkerSensor::default()
    })
}

fn segment(args: &SegmentArgs) -> exit::Result {
    let file = input::read_motions(&args.input)?;
    let motion = input::select(&file, args.channels.motion.as_deref(), &args.input)?;
    let demo = demonstration(motion, &args.channels, &args.input)?;
    let (mut segmentation, warnings) = dmp::segment(
        &demo,
        &parameters(&args.channels),
        &dmp::SegmentOptions::default(),
    )
    .map_err(|e| anyhow::Error::new(e).context(args.input.display().to_string()))?;
    segmentation.source = Some(json!({
        "file": args.input.display().to_string(),
        "motion": motion.name,
        "subject": subject_of(motion),
    }));
    write_json(&args.output, &segmentation.to_json())?;
    crate::log::note(format!(
        "{} segments: {}",
        segmentation.segments.len(),
        segmentation
            .segments
            .iter()
            .map(|s| format!("{:.2}–{:.2} s", s.start_s, s.end_s))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(Outcome::Warnings(warnings))
}
