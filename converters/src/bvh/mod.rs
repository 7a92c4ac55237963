//! BVH (Biovision Hierarchy): read any BVH (Blender, Mixamo, CMU/cgspeed) and write the MMM
//! skeleton so that Blender's importer takes it.
//!
//! - [`read`] / [`parse`] give a [`Bvh`]: the joint hierarchy (depth-first, end sites as joints
//!   without channels), offsets in file units, channels per joint in file order, and the motion
//!   values (frames × channels; positions in file units, rotations in degrees).
//! - [`Bvh::joint_positions`] runs BVH forward kinematics (rotation channels applied intrinsically
//!   in listed order, position channels replacing the offset); [`Bvh::to_marker_motion`] turns the
//!   joint positions into a [`MarkerMotion`] in mm and in the MMM world frame (z up), which the
//!   marker fitting consumes like any capture.
//! - [`write`](fn@write) writes a [`Bvh`] as Blender's importer expects it: `{` on its own line, `OFFSET`
//!   before `CHANNELS`, all three rotation channels, one frame per line, shortest round-trip
//!   numbers (full `f64` precision).
//! - [`from_motion`] builds the [`Bvh`] of an MMM motion from its kinematic tree (the reference
//!   model or a robot): one BVH joint per chain of co-located joints, channels in the model's
//!   chain order, metres, Y up for Blender.
//!
//! ```
//! let text = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition \
//! Zrotation Xrotation Yrotation\nJOINT Spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation \
//! Yrotation\nEnd Site\n{\nOFFSET 0 5 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n\
//! 0 100 0 0 0 0 90 0 0\n";
//! let bvh = mmm_converters::bvh::parse(text).unwrap();
//! assert_eq!(bvh.joints.len(), 3); // Hips, Spine, Spine_End
//! let p = bvh.joint_positions();
//! // Spine is 10 units above the root; the end site 5 units along the rotated (z 90°) Spine.
//! let end = p[2];
//! assert!((end[0] + 5.0).abs() < 1e-12 && (end[1] - 110.0).abs() < 1e-12);
//! let mut out = Vec::new();
//! mmm_converters::bvh::write(&bvh, &mut out).unwrap();
//! assert_eq!(mmm_converters::bvh::parse(std::str::from_utf8(&out).unwrap()).unwrap(), bvh);
//! ```

mod from_model;
mod read;
mod write;

use nalgebra::{Matrix3, Rotation3, Vector3};

pub use from_model::{from_motion, BvhExport, ExportOptions, Source};
pub use read::{parse, read, sniff};
pub use write::write;

use crate::marker::{LengthUnit, MarkerMotion, PointKind, Positions};

/// The deepest joint nesting the reader accepts (`ROOT` is level 1): far beyond any skeleton
/// (Mixamo and CMU files are < 20 deep, the MMM model ~15), and it bounds the writer's
/// indentation, which grows with depth.
pub const MAX_DEPTH: usize = 1024;

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    /// 0, 1, 2 for x, y, z.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The axis of index 0, 1 or 2; `None` for any other index.
    pub fn from_index(i: usize) -> Option<Axis> {
        [Axis::X, Axis::Y, Axis::Z].get(i).copied()
    }

    fn letter(self) -> char {
        ['X', 'Y', 'Z'][self.index()]
    }

    fn unit(self) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        v[self.index()] = 1.0;
        v
    }
}

/// One BVH channel: a position (file units) or a rotation (degrees) about a parent-frame axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Translation along the axis (`Xposition`), file units.
    Position(Axis),
    /// Rotation about the axis (`Xrotation`), degrees.
    Rotation(Axis),
}

impl Channel {
    /// The channel as BVH spells it (`Xposition`, `Zrotation`, …).
    pub fn name(self) -> String {
        match self {
            Channel::Position(a) => format!("{}position", a.letter()),
            Channel::Rotation(a) => format!("{}rotation", a.letter()),
        }
    }

    /// Parse a channel name, case-insensitively.
    pub fn parse(s: &str) -> Option<Channel> {
        let lower = s.to_ascii_lowercase();
        let (axis, kind) = lower.split_at_checked(1)?;
        let axis = match axis {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            _ => return None,
        };
        match kind {
            "position" => Some(Channel::Position(axis)),
            "rotation" => Some(Channel::Rotation(axis)),
            _ => None,
        }
    }
}

/// A joint of the hierarchy. End sites are joints with `end_site` set and no channels.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    /// The name as written (an end site: `<parent>_End`).
    pub name: String,
    /// Index of the parent joint (earlier in the list); `None` for a root.
    pub parent: Option<usize>,
    /// Rest offset from the parent, file units, parent frame.
    pub offset: [f64; 3],
    /// Channels in file order.
    pub channels: Vec<Channel>,
    /// An `End Site`: a leaf with an offset and no channels.
    pub end_site: bool,
}

/// A BVH file in memory.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Bvh {
    /// Joints depth-first, as the file lists them.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame (`Frame Time:`).
    pub frame_time_s: f64,
    /// Number of frames (`Frames:`).
    pub frames: usize,
    /// frames × channels, in hierarchy order; positions in file units, rotations in degrees.
    pub values: Vec<f64>,
}

/// Which way is up in a BVH file: Y (the de-facto convention, facing +Z) or Z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpAxis {
    /// Y up, facing +Z, +X to the character's left.
    #[default]
    Y,
    /// Z up: the MMM world's axes.
    Z,
}

impl UpAxis {
    /// The rotation from BVH coordinates to the MMM world frame (z up, +y forward, +x the subject's
    /// right). Y-up BVH faces +Z with +X to the character's left: MMM `(x, y, z) = (−X, Z, Y)`,
    /// which is its own inverse.
    pub fn bvh_to_mmm(self) -> Matrix3<f64> {
        match self {
            UpAxis::Y => Matrix3::new(-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0),
            UpAxis::Z => Matrix3::identity(),
        }
    }
}

/// How to turn a BVH into joint positions for MMM.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImportOptions {
    /// The file's length unit; `None` guesses it from the rest-pose height (see [`guess_unit`]).
    pub unit: Option<LengthUnit>,
    /// The file's up axis (default Y).
    pub up: UpAxis,
}

impl Bvh {
    /// Number of channels (values per frame).
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// The values of frame `f`.
    pub fn frame(&self, f: usize) -> &[f64] {
        let n = self.channel_count();
        &self.values[f * n..(f + 1) * n]
    }

    /// Frame rate in Hz (0 when the frame time is not positive).
    pub fn rate_hz(&self) -> f64 {
        if self.frame_time_s > 0.0 {
            1.0 / self.frame_time_s
        } else {
            0.0
        }
    }

    /// The local transform of every joint in frame `f` (file units and axes): translation from
    /// the parent (the offset, with position channels replacing its components) and rotation (the
    /// rotation channels applied intrinsically in listed order).
    pub fn local_transforms(&self, f: usize) -> Vec<(Vector3<f64>, Matrix3<f64>)> {
        let mut values = self.frame(f).iter();
        self.joints
            .iter()
            .map(|joint| {
                let mut t = Vector3::from(joint.offset);
                let mut r = Matrix3::identity();
                for (&channel, &v) in joint.channels.iter().zip(values.by_ref()) {
                    match channel {
                        Channel::Position(a) => t[a.index()] = v,
                        Channel::Rotation(a) => r *= axis_rotation(a, v.to_radians()),
                    }
                }
                (t, r)
            })
            .collect()
    }

    /// World positions of every joint (end sites included) per frame, file units and axes,
    /// frames × joints.
    pub fn joint_positions(&self) -> Vec<[f64; 3]> {
        let n = self.joints.len();
        let mut out = Vec::with_capacity(self.frames * n);
        let mut rotations: Vec<Matrix3<f64>> = vec![Matrix3::identity(); n];
        let mut positions: Vec<Vector3<f64>> = vec![Vector3::zeros(); n];
        for f in 0..self.frames {
            for (j, (local_t, local_r)) in self.local_transforms(f).into_iter().enumerate() {
                let (parent_r, parent_p) = match self.joints[j].parent {
                    Some(p) => (rotations[p], positions[p]),
                    None => (Matrix3::identity(), Vector3::zeros()),
                };
                positions[j] = parent_p + parent_r * local_t;
                rotations[j] = parent_r * local_r;
                out.push(positions[j].into());
            }
        }
        out
    }

    /// The height of the rest pose along `up`, file units (0 for an empty hierarchy).
    pub fn rest_height(&self, up: UpAxis) -> f64 {
        let axis = match up {
            UpAxis::Y => 1,
            UpAxis::Z => 2,
        };
        let mut heights = vec![0.0; self.joints.len()];
        for (j, joint) in self.joints.iter().enumerate() {
            heights[j] = joint.parent.map_or(0.0, |p| heights[p]) + joint.offset[axis];
        }
        let max = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = heights.iter().copied().fold(f64::INFINITY, f64::min);
        if max.is_finite() && min.is_finite() {
            max - min
        } else {
            0.0
        }
    }

    /// Joint positions as a marker-like motion: one point per joint (end sites included), labelled
    /// with the joint name, in mm and in the MMM world frame. Returns the motion and warnings (a
    /// guessed unit).
    pub fn to_marker_motion(&self, options: ImportOptions) -> (MarkerMotion, Vec<mmm::Warning>) {
        let mut warnings = Vec::new();
        let unit = options.unit.unwrap_or_else(|| {
            let height = self.rest_height(options.up);
            let unit = guess_unit(height);
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::Guessed,
                format!(
                    "BVH length unit not given: rest pose is {height:.4} units tall, assuming {} \
                 (give the unit to override)",
                    unit.as_str()
                ),
            ));
            unit
        });
        let scale = unit.to_mm();
        let to_mmm = options.up.bvh_to_mmm();
        let positions = self
            .joint_positions()
            .into_iter()
            .map(|p| (to_mmm * Vector3::from(p) * scale).into())
            .collect::<Vec<[f64; 3]>>();
        let n = self.joints.len();
        let motion = MarkerMotion {
            labels: self.joints.iter().map(|j| j.name.clone()).collect(),
            kinds: vec![PointKind::Marker; n],
            rate_hz: self.rate_hz(),
            units: LengthUnit::Mm,
            units_stored: Some(unit.as_str().to_string()),
            frames: self.frames,
            present: positions
                .iter()
                .map(|p| p.iter().all(|c| c.is_finite()))
                .collect(),
            positions: Positions::F64(positions),
            times_s: Some(
                (0..self.frames)
                    .map(|f| f as f64 * self.frame_time_s)
                    .collect(),
            ),
            ..MarkerMotion::default()
        };
        (motion, warnings)
    }
}

/// Read a BVH file as joint positions (see [`Bvh::to_marker_motion`]).
pub fn read_markers(
    path: &std::path::Path,
    options: ImportOptions,
) -> Result<(MarkerMotion, Vec<mmm::Warning>), crate::CaptureError> {
    Ok(read(path)?.to_marker_motion(options))
}

/// A length unit from a rest-pose height in file units: under 3 → m, under 40 → CMU's 1/0.45 inch
/// (the cgspeed CMU files are 20–35 units tall: 1.1–2.0 m), under 60 → inch, under 400 → cm
/// (Mixamo, LAFAN1, MocapBank: 160–180), else mm. A guess: callers report it.
pub fn guess_unit(height: f64) -> LengthUnit {
    if height < 3.0 {
        LengthUnit::M
    } else if height < 40.0 {
        LengthUnit::Cmu
    } else if height < 60.0 {
        LengthUnit::Inch
    } else if height < 400.0 {
        LengthUnit::Cm
    } else {
        LengthUnit::Mm
    }
}

impl UpAxis {
    /// The up axis of a file that names none: Y (the convention), unless the rest pose stands
    /// along Z (twice as tall along Z as along Y: along the other axis lie only the feet's and
    /// the head's depth).
    pub fn of_rest_pose(bvh: &Bvh) -> UpAxis {
        if bvh.rest_height(UpAxis::Z) > 2.0 * bvh.rest_height(UpAxis::Y) {
            UpAxis::Z
        } else {
            UpAxis::Y
        }
    }

    /// How the file's axes become MMM's, for a note: `y up, facing +z`.
    pub fn describe(self) -> &'static str {
        match self {
            UpAxis::Y => "y up, facing +z, +x to the left",
            UpAxis::Z => "z up, facing +y, +x to the right",
        }
    }
}

/// The rotation by `angle_rad` about a coordinate axis.
pub(crate) fn axis_rotation(axis: Axis, angle_rad: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis.unit()), angle_rad).into_inner()
}

/// Angles (rad) `[a, b, c]` with `m = R_order[0](a) · R_order[1](b) · R_order[2](c)`, for three
/// distinct axes (intrinsic Tait–Bryan). Near gimbal lock the first angle takes the whole twist.
pub(crate) fn euler_angles(m: &Matrix3<f64>, order: [Axis; 3]) -> [f64; 3] {
    let [i, j, k] = order.map(Axis::index);
    // +1 for cyclic orders (XYZ, YZX, ZXY), −1 for the others.
    let sign = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    let sb = (sign * m[(i, k)]).clamp(-1.0, 1.0);
    let b = sb.asin();
    let cb = (m[(i, i)].powi(2) + m[(i, j)].powi(2)).sqrt();
    if cb > 1e-12 {
        let a = (-sign * m[(j, k)]).atan2(m[(k, k)]);
        let c = (-sign * m[(i, j)]).atan2(m[(i, i)]);
        [a, b, c]
    } else {
        // b = ±90°: only a ± c is determined; put it all in a.
        let a = (sign * m[(k, j)]).atan2(m[(j, j)]);
        [a, b, 0.0]
    }
}

#[cfg(test)]
mod tests;
