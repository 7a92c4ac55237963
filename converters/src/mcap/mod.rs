//! MCAP for Foxglove (and Rerun): a human skeleton, captured markers, joint angles and, for
//! robot motions, the URDF and link transforms, so that Foxglove's 3D panel shows them moving.
//!
//! | topic | schema (encoding) | content |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` (protobuf) | one transform per joint or link per frame; roots hang from `world` |
//! | `/skeleton` | `foxglove.SceneUpdate` (protobuf) | entity `skeleton` in `world`: bones as a `LINE_LIST`, joints as spheres |
//! | `/markers` | `foxglove.SceneUpdate` (protobuf) | entity `markers`: one sphere per present marker |
//! | `/joint_states` | `sensor_msgs/msg/JointState` (ROS 2 CDR) | joint angles (rad) or positions (m) |
//! | `/robot_description` | `std_msgs/msg/String` (ROS 2 CDR) | the URDF, once at t = 0 (also as an attachment) |
//!
//! Units and frame: metres, radians, the MMM world frame (z up), which is also ROS's and
//! Foxglove's. Times start at 0 (the first sample); log, publish and message times are equal.
//! Output is deterministic: no wall clock, fixed library string, uncompressed chunks, so the same
//! input gives byte-identical files (tested). Robot motions plug in through plain data
//! ([`TransformTrack`], [`JointStates`], [`RobotDescription`]; [`Scene::from_world_frames`] for
//! links given as world poses), without depending on a robot crate.

mod cdr;
mod proto;

use std::collections::BTreeMap;
use std::io::Write;

use mmm::kinematics::RigidTransform;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::bvh::{Bvh, UpAxis};
use crate::marker::MarkerMotion;
use proto::Pb;

const FRAME_TRANSFORMS: &[u8] = include_bytes!("schemas/FrameTransforms.bin");
const SCENE_UPDATE: &[u8] = include_bytes!("schemas/SceneUpdate.bin");

/// The MCAP header's library string: the suite, not the `mcap` crate version, so that golden
/// files survive crate updates.
pub const LIBRARY: &str = concat!("mmm-suite/", env!("CARGO_PKG_VERSION"));

/// Why an MCAP could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum McapExportError {
    /// The `mcap` crate's writer failed.
    #[error(transparent)]
    Mcap(#[from] ::mcap::McapError),
    /// Writing to the output failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The scene's tracks are inconsistent (lengths, parents).
    #[error("invalid scene: {0}")]
    Invalid(String),
}

/// A rigid transform from a parent frame to a child frame: translation in metres, rotation as a
/// unit quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalTransform {
    /// The child frame's origin in the parent frame, m.
    pub translation_m: [f64; 3],
    /// The child frame's orientation in the parent frame, unit quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
}

impl LocalTransform {
    /// From a translation (m) and a rotation matrix.
    pub fn new(translation_m: Vector3<f64>, rotation: &Matrix3<f64>) -> Self {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation));
        LocalTransform {
            translation_m: translation_m.into(),
            rotation_xyzw: [q.i, q.j, q.k, q.w],
        }
    }
}

/// A tree of frames moving over time (a skeleton's joints or a robot's links), for `/tf`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TransformTrack {
    /// Child frame ids.
    pub frames: Vec<String>,
    /// Parent of each frame (an index into `frames`), `None` for `world`.
    pub parents: Vec<Option<usize>>,
    /// Sample times, seconds from 0, increasing.
    pub times_s: Vec<f64>,
    /// times × frames, parent → child.
    pub local: Vec<LocalTransform>,
}

/// A skeleton drawn in `world`: bones between joint positions, for `/skeleton`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Skeleton3d {
    /// Joint names.
    pub joints: Vec<String>,
    /// Bones as (parent joint, child joint) index pairs.
    pub bones: Vec<(usize, usize)>,
    /// Sample times, seconds from 0, increasing.
    pub times_s: Vec<f64>,
    /// times × joints, metres, world.
    pub positions_m: Vec<[f64; 3]>,
}

/// Points such as captured markers, for `/markers`; `None` where a sample is missing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointsTrack {
    /// Point labels.
    pub labels: Vec<String>,
    /// Sample times, seconds from 0, increasing.
    pub times_s: Vec<f64>,
    /// times × labels, metres, world.
    pub positions_m: Vec<Option<[f64; 3]>>,
}

/// Joint values over time, for `/joint_states`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointStates {
    /// Joint names, as in the URDF.
    pub names: Vec<String>,
    /// Sample times, seconds from 0, increasing.
    pub times_s: Vec<f64>,
    /// times × names: rad (revolute) or m (prismatic); NaN is written as NaN.
    pub positions: Vec<f64>,
}

/// A robot's URDF, published on `/robot_description` at t = 0 and attached as `<name>.urdf`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RobotDescription {
    /// The robot's name; the attachment is `<name>.urdf`.
    pub name: String,
    /// The URDF text.
    pub urdf: String,
}

/// Everything an MCAP file holds; absent tracks are not written.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Frame transforms, on `/tf`.
    pub transforms: Option<TransformTrack>,
    /// A skeleton, on `/skeleton`.
    pub skeleton: Option<Skeleton3d>,
    /// Points, on `/markers`.
    pub markers: Option<PointsTrack>,
    /// Joint values, on `/joint_states`.
    pub joint_states: Option<JointStates>,
    /// A URDF, on `/robot_description` and as an attachment.
    pub robot: Option<RobotDescription>,
    /// Written as the metadata record `mmm` (e.g. the source motion's name).
    pub metadata: BTreeMap<String, String>,
}

/// What [`write`](fn@write) wrote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct McapSummary {
    /// Messages written, over all topics.
    pub messages: u64,
    /// The most frames of any track.
    pub frames: usize,
}

impl Scene {
    /// The frames of a BVH as `/tf` transforms and a `/skeleton`, converted to metres and z up.
    /// `to_m` is metres per file unit; `up` the file's up axis.
    pub fn from_bvh(bvh: &Bvh, to_m: f64, up: UpAxis) -> Scene {
        let c = up.bvh_to_mmm();
        let times_s: Vec<f64> = (0..bvh.frames)
            .map(|f| f as f64 * bvh.frame_time_s)
            .collect();
        let mut local = Vec::with_capacity(bvh.frames * bvh.joints.len());
        for f in 0..bvh.frames {
            for (t, r) in bvh.local_transforms(f) {
                local.push(LocalTransform::new(c * t * to_m, &(c * r * c.transpose())));
            }
        }
        let positions_m = bvh
            .joint_positions()
            .into_iter()
            .map(|p| (c * Vector3::from(p) * to_m).into())
            .collect();
        let names: Vec<String> = bvh.joints.iter().map(|j| j.name.clone()).collect();
        let parents: Vec<Option<usize>> = bvh.joints.iter().map(|j| j.parent).collect();
        Scene {
            transforms: Some(TransformTrack {
                frames: names.clone(),
                parents: parents.clone(),
                times_s: times_s.clone(),
                local,
            }),
            skeleton: Some(Skeleton3d {
                joints: names,
                bones: parents
                    .iter()
                    .enumerate()
                    .filter_map(|(j, p)| p.map(|p| (p, j)))
                    .collect(),
                times_s,
                positions_m,
            }),
            ..Scene::default()
        }
    }

    /// An MMM motion on its kinematic tree (reference model scaled to the subject, or a robot's
    /// model): the skeleton of [`crate::bvh::from_motion`] on `/tf` and `/skeleton` at the motion's
    /// own timesteps, its joint values on `/joint_states`, its recorded markers on `/markers`.
    /// Returns the scene and warnings (missing samples).
    pub fn from_motion(
        motion: &mmm::Motion,
        tree: &mmm::kinematics::KinematicTree,
    ) -> (Scene, Vec<mmm::Warning>) {
        let options = crate::bvh::ExportOptions {
            up: UpAxis::Z,
            unit: crate::LengthUnit::M,
        };
        let export = crate::bvh::from_motion(motion, tree, options);
        let mut scene = Scene::from_bvh(&export.bvh, 1.0, UpAxis::Z);
        let trajectory = motion.joint_trajectory();
        if let Some(t) = scene.transforms.as_mut() {
            t.times_s.clone_from(&trajectory.timesteps_s);
        }
        if let Some(s) = scene.skeleton.as_mut() {
            s.times_s.clone_from(&trajectory.timesteps_s);
        }
        if !trajectory.joints.is_empty() {
            scene.joint_states = Some(JointStates {
                names: trajectory.joints.clone(),
                times_s: trajectory.timesteps_s.clone(),
                positions: trajectory.values.clone(),
            });
        }
        if let Some(sensor) = motion.markers().filter(|m| m.frames() > 0) {
            scene.markers = Some(sensor_track(sensor));
        }
        scene.metadata.insert("motion".into(), motion.name.clone());
        scene.metadata.insert(
            "frame".into(),
            "MMM world: z up, +y forward; metres, radians".into(),
        );
        (scene, export.warnings)
    }

    /// Named frames moving in the world (a robot's links): on `/tf` each frame relative to its
    /// parent (roots under `world`), on `/skeleton` their origins with a bone to each parent.
    /// `world_mm` holds times × frames poses in the world frame, translations in mm; a parent
    /// index out of range leaves the scene invalid, as [`write`](fn@write) reports.
    pub fn from_world_frames(
        frames: &[String],
        parents: &[Option<usize>],
        times_s: &[f64],
        world_mm: &[RigidTransform],
    ) -> Scene {
        let mut local = Vec::with_capacity(world_mm.len());
        let mut positions_m = Vec::with_capacity(world_mm.len());
        for frame in world_mm.chunks(frames.len().max(1)) {
            for (world, parent) in frame.iter().zip(parents) {
                let relative = match parent.and_then(|p| frame.get(p)) {
                    Some(parent) => parent.inverse() * world,
                    None => *world,
                };
                let translation_m = relative.translation.vector / 1000.0;
                local.push(LocalTransform::new(
                    translation_m,
                    relative.rotation.matrix(),
                ));
                positions_m.push((world.translation.vector / 1000.0).into());
            }
        }
        let bones = parents
            .iter()
            .enumerate()
            .filter_map(|(child, parent)| parent.map(|p| (p, child)))
            .collect();
        Scene {
            transforms: Some(TransformTrack {
                frames: frames.to_vec(),
                parents: parents.to_vec(),
                times_s: times_s.to_vec(),
                local,
            }),
            skeleton: Some(Skeleton3d {
                joints: frames.to_vec(),
                bones,
                times_s: times_s.to_vec(),
                positions_m,
            }),
            ..Scene::default()
        }
    }

    /// Markers (any unit) as a `/markers` track in metres.
    pub fn markers_track(m: &MarkerMotion) -> PointsTrack {
        let mut positions_m = Vec::with_capacity(m.frames * m.points());
        for f in 0..m.frames {
            for p in 0..m.points() {
                positions_m.push(m.position_mm(f, p).map(|v| v.map(|x| x / 1000.0)));
            }
        }
        PointsTrack {
            labels: m.labels.clone(),
            times_s: (0..m.frames).map(|f| m.time_s(f)).collect(),
            positions_m,
        }
    }

    fn check(&self) -> Result<(), McapExportError> {
        let bad = |what: &str| Err(McapExportError::Invalid(what.to_string()));
        if let Some(t) = &self.transforms {
            if t.parents.len() != t.frames.len()
                || t.local.len() != t.times_s.len() * t.frames.len()
            {
                return bad("transform track sizes");
            }
            if t.parents.iter().flatten().any(|&p| p >= t.frames.len()) {
                return bad("transform parent out of range");
            }
        }
        if let Some(s) = &self.skeleton {
            let n = s.joints.len();
            if s.positions_m.len() != s.times_s.len() * n
                || s.bones.iter().any(|&(a, b)| a >= n || b >= n)
            {
                return bad("skeleton track sizes");
            }
        }
        if let Some(m) = &self.markers {
            if m.positions_m.len() != m.times_s.len() * m.labels.len() {
                return bad("marker track sizes");
            }
        }
        if let Some(j) = &self.joint_states {
            if j.positions.len() != j.times_s.len() * j.names.len() {
                return bad("joint state track sizes");
            }
        }
        Ok(())
    }

    /// The earliest time of any track (the file's t = 0).
    fn start_s(&self) -> f64 {
        [
            self.transforms.as_ref().map(|t| &t.times_s),
            self.skeleton.as_ref().map(|t| &t.times_s),
            self.markers.as_ref().map(|t| &t.times_s),
            self.joint_states.as_ref().map(|t| &t.times_s),
        ]
        .into_iter()
        .flatten()
        .flat_map(|t| t.iter().copied())
        .filter(|t| t.is_finite())
        .fold(f64::INFINITY, f64::min)
    }
}

/// [`Scene::markers_track`] of the sensor's marker motion, without making that copy first.
fn sensor_track(sensor: &mmm::MarkerSensor) -> PointsTrack {
    let n = sensor.labels.len();
    let frames = sensor.frames();
    let positions_m = (0..frames * n)
        .map(|k| {
            let present = sensor.present.get(k).copied().unwrap_or(false);
            present.then(|| sensor.positions_mm[k].map(|x| x / 1000.0))
        })
        .collect();
    PointsTrack {
        labels: sensor.labels.clone(),
        times_s: sensor.timesteps_s.clone(),
        positions_m,
    }
}

/// Message times in ns from the file's start (non-finite or earlier times clamp to 0).
fn nanos(t: f64, start: f64) -> u64 {
    let ns = ((t - start) * 1e9).round();
    if ns.is_finite() && ns > 0.0 {
        ns as u64
    } else {
        0
    }
}

/// Topics in the order their messages are written within one instant.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Topic {
    RobotDescription,
    Tf,
    Skeleton,
    Markers,
    JointStates,
}

/// Write `scene` as MCAP into `w`, as it is made: only the chunk being filled is held in memory
/// (the whole file was, 1.3 GB for a 150 MB capture). `w` need not seek.
pub fn write(scene: &Scene, w: &mut dyn Write) -> Result<McapSummary, McapExportError> {
    scene.check()?;
    let options = write_options().disable_seeking(true);
    let mut out = options.create(::mcap::write::NoSeek::new(w))?;
    write_into(scene, &mut out)
}

fn write_options() -> ::mcap::WriteOptions {
    ::mcap::WriteOptions::new()
        .library(LIBRARY)
        .profile("")
        .compression(None)
}

/// The records of `scene` through the MCAP writer `out` (seeking or not: the same bytes).
fn write_into<W: Write + std::io::Seek>(
    scene: &Scene,
    out: &mut ::mcap::Writer<W>,
) -> Result<McapSummary, McapExportError> {
    let start = scene.start_s();
    let start = if start.is_finite() { start } else { 0.0 };
    let none = BTreeMap::new();
    let channel = |out: &mut ::mcap::Writer<_>, topic: Topic| -> Result<u16, McapExportError> {
        let (name, schema, encoding, data, message_encoding) = match topic {
            Topic::Tf => (
                "/tf",
                "foxglove.FrameTransforms",
                "protobuf",
                FRAME_TRANSFORMS,
                "protobuf",
            ),
            Topic::Skeleton => (
                "/skeleton",
                "foxglove.SceneUpdate",
                "protobuf",
                SCENE_UPDATE,
                "protobuf",
            ),
            Topic::Markers => (
                "/markers",
                "foxglove.SceneUpdate",
                "protobuf",
                SCENE_UPDATE,
                "protobuf",
            ),
            Topic::JointStates => (
                "/joint_states",
                "sensor_msgs/msg/JointState",
                "ros2msg",
                cdr::JOINT_STATE_SCHEMA.as_bytes(),
                "cdr",
            ),
            Topic::RobotDescription => (
                "/robot_description",
                "std_msgs/msg/String",
                "ros2msg",
                cdr::STRING_SCHEMA.as_bytes(),
                "cdr",
            ),
        };
        let schema_id = out.add_schema(schema, encoding, data)?;
        Ok(out.add_channel(schema_id, name, message_encoding, &none)?)
    };
    // (time, topic, frame): every message, sorted by time then topic, so log times never decrease.
    let mut events: Vec<(u64, Topic, usize)> = Vec::new();
    let mut push = |times: &[f64], topic: Topic| {
        events.extend(
            times
                .iter()
                .enumerate()
                .map(|(f, &t)| (nanos(t, start), topic, f)),
        );
    };
    if let Some(t) = &scene.transforms {
        push(&t.times_s, Topic::Tf);
    }
    if let Some(t) = &scene.skeleton {
        push(&t.times_s, Topic::Skeleton);
    }
    if let Some(t) = &scene.markers {
        push(&t.times_s, Topic::Markers);
    }
    if let Some(t) = &scene.joint_states {
        push(&t.times_s, Topic::JointStates);
    }
    if scene.robot.is_some() {
        events.push((0, Topic::RobotDescription, 0));
    }
    events.sort();
    let mut ids: BTreeMap<Topic, u16> = BTreeMap::new();
    let mut sequence = 0u32;
    let mut frames = 0usize;
    for &(log_time, topic, f) in &events {
        let id = match ids.get(&topic) {
            Some(&id) => id,
            None => {
                let id = channel(out, topic)?;
                ids.insert(topic, id);
                id
            }
        };
        let data = match topic {
            Topic::Tf => scene
                .transforms
                .as_ref()
                .map(|t| frame_transforms(t, f, log_time)),
            Topic::Skeleton => scene
                .skeleton
                .as_ref()
                .map(|s| skeleton_update(s, f, log_time)),
            Topic::Markers => scene
                .markers
                .as_ref()
                .map(|m| markers_update(m, f, log_time)),
            Topic::JointStates => scene.joint_states.as_ref().map(|j| {
                let n = j.names.len();
                cdr::joint_state(log_time, &j.names, &j.positions[f * n..(f + 1) * n])
            }),
            Topic::RobotDescription => scene.robot.as_ref().map(|r| cdr::string_message(&r.urdf)),
        }
        .unwrap_or_default();
        sequence += 1;
        frames = frames.max(f + 1);
        out.write_to_known_channel(
            &::mcap::records::MessageHeader {
                channel_id: id,
                sequence,
                log_time,
                publish_time: log_time,
            },
            &data,
        )?;
    }
    if let Some(robot) = &scene.robot {
        out.attach(&::mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: format!("{}.urdf", robot.name),
            media_type: "application/xml".into(),
            data: std::borrow::Cow::Borrowed(robot.urdf.as_bytes()),
        })?;
    }
    if !scene.metadata.is_empty() {
        out.write_metadata(&::mcap::records::Metadata {
            name: "mmm".into(),
            metadata: scene.metadata.clone(),
        })?;
    }
    out.finish()?;
    Ok(McapSummary {
        messages: u64::from(sequence),
        frames,
    })
}

/// `foxglove.FrameTransforms` of frame `f`.
fn frame_transforms(t: &TransformTrack, f: usize, nanos: u64) -> Vec<u8> {
    let n = t.frames.len();
    let mut pb = Pb::with_capacity(160 * n);
    for (k, tf) in t.local[f * n..(f + 1) * n].iter().enumerate() {
        pb.message(1, |m| {
            m.time(1, nanos);
            m.string(2, t.parents[k].map_or("world", |p| t.frames[p].as_str()));
            m.string(3, &t.frames[k]);
            m.vec3(4, tf.translation_m);
            m.quat(5, tf.rotation_xyzw);
        });
    }
    pb.buf
}

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

/// `SceneEntity` header fields: timestamp, frame `world`, id, lifetime 0 (until replaced),
/// not frame-locked.
fn entity_header(m: &mut Pb, nanos: u64, id: &str) {
    m.time(1, nanos);
    m.string(2, "world");
    m.string(3, id);
    m.time(4, 0);
    m.int(5, 0);
}

/// `SpherePrimitive` {pose = 1, size = 2, color = 3}.
fn sphere(m: &mut Pb, at: [f64; 3], diameter_m: f64, rgba: [f64; 4]) {
    m.message(9, |s| {
        s.pose(1, at, IDENTITY);
        s.vec3(2, [diameter_m; 3]);
        s.color(3, rgba);
    });
}

/// `foxglove.SceneUpdate` with the `skeleton` entity of frame `f`: a `LINE_LIST` of bones and a
/// sphere per joint.
fn skeleton_update(s: &Skeleton3d, f: usize, nanos: u64) -> Vec<u8> {
    let n = s.joints.len();
    let p = &s.positions_m[f * n..(f + 1) * n];
    let mut pb = Pb::with_capacity(180 * n + 64 * s.bones.len());
    pb.message(2, |e| {
        entity_header(e, nanos, "skeleton");
        for &at in p {
            sphere(e, at, 0.03, [0.2, 0.6, 1.0, 1.0]);
        }
        e.message(11, |l| {
            l.int(1, 2); // LINE_LIST
            l.pose(2, [0.0; 3], IDENTITY);
            l.double(3, 0.01);
            l.int(4, 0);
            for &(a, b) in &s.bones {
                l.vec3(5, p[a]);
                l.vec3(5, p[b]);
            }
            l.color(6, [1.0, 1.0, 1.0, 1.0]);
        });
    });
    pb.buf
}

/// `foxglove.SceneUpdate` with the `markers` entity of frame `f`: a sphere per present marker.
fn markers_update(m: &PointsTrack, f: usize, nanos: u64) -> Vec<u8> {
    let n = m.labels.len();
    let mut pb = Pb::with_capacity(180 * n + 64);
    pb.message(2, |e| {
        entity_header(e, nanos, "markers");
        for at in m.positions_m[f * n..(f + 1) * n].iter().flatten() {
            sphere(e, *at, 0.02, [1.0, 0.5, 0.1, 1.0]);
        }
    });
    pb.buf
}

#[cfg(test)]
mod streaming_tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Issue 19: the file is streamed (no seeking, one chunk in memory) and is byte for byte the
    /// file the seeking writer made in memory before.
    #[test]
    fn streamed_mcap_is_byte_identical_to_the_seeking_writer() {
        let frames = 3000;
        let labels: Vec<String> = (0..40).map(|k| format!("M{k}")).collect();
        let scene = Scene {
            markers: Some(PointsTrack {
                times_s: (0..frames).map(|f| f as f64 / 100.0).collect(),
                positions_m: (0..frames * labels.len())
                    .map(|k| (k % 7 != 0).then_some([k as f64 * 1e-3, 0.5, 1.0]))
                    .collect(),
                labels,
            }),
            joint_states: Some(JointStates {
                names: vec!["a".into(), "b".into()],
                times_s: (0..frames).map(|f| f as f64 / 100.0).collect(),
                positions: (0..2 * frames).map(|k| k as f64 * 1e-4).collect(),
            }),
            ..Scene::default()
        };
        let mut streamed = Vec::new();
        let summary = write(&scene, &mut streamed).unwrap();
        assert_eq!(summary.frames, frames);
        let mut seeking = write_options()
            .create(std::io::Cursor::new(Vec::new()))
            .unwrap();
        write_into(&scene, &mut seeking).unwrap();
        let reference = seeking.into_inner().into_inner();
        assert!(streamed.len() > 2 * 1024 * 1024, "several chunks");
        assert!(streamed == reference, "same bytes");
    }
}

#[cfg(test)]
mod world_frame_tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// A child's transform on `/tf` is relative to its parent; `/skeleton` keeps world positions.
    #[test]
    fn world_frames_become_parent_relative_transforms_in_metres() {
        let turn = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let root = RigidTransform::from_parts(
            Translation3::new(1000.0, 0.0, 0.0),
            turn.to_rotation_matrix(),
        );
        let child = RigidTransform::from_parts(
            Translation3::new(1000.0, 500.0, 0.0),
            turn.to_rotation_matrix(),
        );
        let names = ["root".to_string(), "child".to_string()];
        let scene = Scene::from_world_frames(&names, &[None, Some(0)], &[0.0], &[root, child]);
        let tf = scene.transforms.as_ref().unwrap();
        let local = tf.local[1].translation_m;
        assert!(
            (local[0] - 0.5).abs() < 1e-12 && local[1].abs() < 1e-12,
            "{local:?}"
        );
        let skeleton = scene.skeleton.as_ref().unwrap();
        assert_eq!(skeleton.bones, [(0, 1)]);
        assert_eq!(skeleton.positions_m[1], [1.0, 0.5, 0.0]);
        assert!(scene.check().is_ok());
        let orphan = Scene::from_world_frames(&names, &[None, Some(5)], &[0.0], &[root, child]);
        assert!(
            orphan.check().is_err(),
            "a parent out of range is reported, not a panic"
        );
    }
}
