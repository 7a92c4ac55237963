//! MMM motions as wide CSV tables: joint angles, joint centres and virtual markers after forward
//! kinematics, and recorded markers. One row per frame, `time` (s) first; positions in mm in the
//! world frame, angles in rad; an empty field where a value is missing.
//!
//! ```
//! use mmm_converters::motion_csv::{write_angles};
//! let text = r#"<MMM version="2.0"><Motion name="m"><Model path="mmm.xml"/><Sensors>
//!   <Sensor type="Kinematic"><Configuration><Joint name="BPx_joint"/></Configuration>
//!   <Data><Measurement timestep="0"><JointPosition>0.25</JointPosition></Measurement></Data></Sensor>
//! </Sensors></Motion></MMM>"#;
//! let file = mmm::xml::from_bytes(text.as_bytes()).unwrap();
//! let mut csv = Vec::new();
//! write_angles(&file.motions[0], &mut csv).unwrap();
//! assert_eq!(String::from_utf8(csv).unwrap(),
//!     "time,root_x,root_y,root_z,root_roll,root_pitch,root_yaw,BPx_joint\n0,,,,,,,0.25\n");
//! ```

use std::io::{self, Write};

use mmm::kinematics::motion::{joints_not_in, Missing, MotionFk};
use mmm::kinematics::KinematicTree;
use mmm::xml::format_f64;
use mmm::JointTrajectory;
use mmm::Motion;

/// Which table to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvKind {
    /// `time,root_x,root_y,root_z,root_roll,root_pitch,root_yaw,<joint>…` (mm, rad).
    Angles,
    /// `time,<joint>_x,<joint>_y,<joint>_z,…`: every joint centre after FK (mm, world).
    JointPositions,
    /// `time,<marker>_x,…`: the model's virtual markers after FK (mm, world).
    VirtualMarkers,
    /// `time,<label>_x,…`: the recorded `MoCapMarker` data (mm, world).
    Markers,
}

impl CsvKind {
    /// Whether the table needs the motion's kinematic model.
    pub fn needs_model(self) -> bool {
        matches!(self, CsvKind::JointPositions | CsvKind::VirtualMarkers)
    }
}

/// Why a table could not be written.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The markers table of a motion without a `MoCapMarker` sensor.
    #[error("motion '{0}' has no MoCapMarker sensor")]
    NoMarkers(String),
    /// A table after forward kinematics was asked for without the motion's model.
    #[error("motion '{0}': this table needs the motion's kinematic model")]
    NoModel(String),
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] io::Error),
}

/// The `kind` table of `motion`; `tree` is the motion's kinematic model, which the tables after
/// forward kinematics need ([`CsvKind::needs_model`]). Returns a warning naming the motion's
/// joints the model does not have (they are left out).
pub fn write(
    motion: &Motion,
    tree: Option<&KinematicTree>,
    kind: CsvKind,
    w: &mut dyn Write,
) -> Result<Option<mmm::Warning>, CsvError> {
    match (kind, tree) {
        (CsvKind::Angles, _) => write_angles(motion, w)?,
        (CsvKind::Markers, _) if motion.markers().is_none() => {
            return Err(CsvError::NoMarkers(motion.name.clone()))
        }
        (CsvKind::Markers, _) => write_markers(motion, w)?,
        (_, None) => return Err(CsvError::NoModel(motion.name.clone())),
        (_, Some(tree)) => {
            let unknown = write_fk(motion, tree, kind, w)?;
            return Ok((!unknown.is_empty()).then(|| {
                mmm::Warning::new(
                    mmm::WarningKind::DataDropped,
                    format!("joints not in the model, ignored: {}", unknown.join(", ")),
                )
            }));
        }
    }
    Ok(None)
}

/// Row buffer: numbers in shortest round-trip form, NaN as an empty field.
struct Row(Vec<u8>);

impl Row {
    fn new() -> Self {
        Row(Vec::with_capacity(4096))
    }

    fn value(&mut self, x: f64) {
        self.0.push(b',');
        if x.is_finite() {
            format_f64(&mut self.0, x);
        }
    }

    fn start(&mut self, time_s: f64) {
        self.0.clear();
        format_f64(&mut self.0, time_s);
    }

    fn finish(&mut self, w: &mut dyn Write) -> io::Result<()> {
        self.0.push(b'\n');
        w.write_all(&self.0)
    }
}

fn header(w: &mut dyn Write, first: &str, names: impl Iterator<Item = String>) -> io::Result<()> {
    let mut line = String::from(first);
    for n in names {
        line.push(',');
        line.push_str(&csv_field(&n));
    }
    line.push('\n');
    w.write_all(line.as_bytes())
}

/// Quote a header field when it holds a comma, quote or line break (robot joint names have spaces,
/// which need no quoting).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn xyz(names: &[String]) -> impl Iterator<Item = String> + '_ {
    names
        .iter()
        .flat_map(|n| ["x", "y", "z"].map(|a| format!("{n}_{a}")))
}

/// Joint angles with the root pose (the motion's `ModelPose` and `Kinematic` sensors merged).
pub fn write_angles(motion: &Motion, w: &mut dyn Write) -> io::Result<()> {
    let t = motion.joint_trajectory();
    let root = [
        "root_x",
        "root_y",
        "root_z",
        "root_roll",
        "root_pitch",
        "root_yaw",
    ];
    let names = root
        .iter()
        .map(|s| s.to_string())
        .chain(t.joints.iter().cloned());
    header(w, "time", names)?;
    let mut row = Row::new();
    for i in 0..t.frames() {
        row.start(t.timesteps_s[i]);
        let (position, rotation) = root_at(&t, i);
        position.iter().chain(&rotation).for_each(|&v| row.value(v));
        t.frame(i).iter().for_each(|&v| row.value(v));
        row.finish(w)?;
    }
    Ok(())
}

fn root_at(t: &JointTrajectory, i: usize) -> ([f64; 3], [f64; 3]) {
    let nan = [f64::NAN; 3];
    let position = t.root_position_mm.as_ref().map_or(nan, |p| p[i]);
    let rotation = t.root_rotation_rpy_rad.as_ref().map_or(nan, |r| r[i]);
    (position, rotation)
}

/// The recorded markers, in label order.
pub fn write_markers(motion: &Motion, w: &mut dyn Write) -> io::Result<()> {
    let Some(m) = motion.markers() else {
        return header(w, "time", std::iter::empty());
    };
    header(w, "time", xyz(&m.labels))?;
    let mut row = Row::new();
    for i in 0..m.frames() {
        row.start(m.timesteps_s[i]);
        for j in 0..m.labels.len() {
            let p = m.position_mm(i, j).unwrap_or([f64::NAN; 3]);
            p.iter().for_each(|&v| row.value(v));
        }
        row.finish(w)?;
    }
    Ok(())
}

/// Positions after forward kinematics of `tree` (already scaled to the subject): joint centres of
/// the motion's joints, or the tree's attached points (virtual markers).
///
/// Joints of the tree that the motion does not drive stay at 0; a frame with a missing value (or no
/// root pose) gets empty fields. Returns the names of motion joints the tree does not have.
pub fn write_fk(
    motion: &Motion,
    tree: &KinematicTree,
    kind: CsvKind,
    w: &mut dyn Write,
) -> io::Result<Vec<String>> {
    let t = motion.joint_trajectory();
    let unknown = joints_not_in(tree, &t)
        .into_iter()
        .map(str::to_owned)
        .collect();
    let outputs: Vec<(String, Output)> = match kind {
        CsvKind::VirtualMarkers => tree
            .points()
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.clone(), Output::Point(i)))
            .collect(),
        _ => t
            .joints
            .iter()
            .filter_map(|j| tree.node_index(j).map(|n| (j.clone(), Output::Node(n))))
            .collect(),
    };
    let names: Vec<String> = outputs.iter().map(|(n, _)| n.clone()).collect();
    header(w, "time", xyz(&names))?;
    let mut fk = MotionFk::new(tree, &t, Missing::Skip);
    if kind == CsvKind::VirtualMarkers {
        fk = fk.points_only();
    }
    let mut row = Row::new();
    let mut written = Ok(());
    fk.for_each(|frame| {
        if written.is_err() {
            return;
        }
        row.start(t.timesteps_s[frame.index]);
        for (_, output) in &outputs {
            let p = match (frame.fk, output) {
                (None, _) => [f64::NAN; 3],
                (Some(ws), Output::Node(n)) => ws.node_origin_mm(*n).coords.into(),
                (Some(ws), Output::Point(k)) => ws.point_world_mm(*k).coords.into(),
            };
            p.iter().for_each(|&v| row.value(v));
        }
        written = row.finish(w);
    });
    written?;
    Ok(unknown)
}

enum Output {
    Node(usize),
    Point(usize),
}
