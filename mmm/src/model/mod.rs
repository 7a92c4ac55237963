//! The MMM reference model, built in, with Winter scaling; and the Simox model loader.
//!
//! [`reference_model`] is the normalised KIT MMM reference model (body height 1000 mm, masses
//! summing to 1): 125 nodes, 50 body and 44 finger revolute joints (the degrees of freedom), 53
//! virtual markers named by their label (`"LTOE"`, the model's sensor `MARKER_LTOE`). The 30
//! prismatic `*segment_joint` nodes of the model file are fixed links carrying the segment
//! translation; `root_joint` is the (fixed) root, placed by the [`ModelPose`].
//!
//! Winter scaling multiplies every length by the subject's height in metres and every mass by the
//! subject's mass in kg: [`KinematicTree::scaled`] or [`scaled_reference_model`].
//!
//! The numbers are compiled in from a table generated from HumanPoseMatching `data/MMM/mmm.xml`
//! (the KIT reference model, GPL-2.0); a test checks the table against that file and regenerates
//! it with `cargo test -p mmm --test model_reference_data -- --ignored regenerate_reference_data`.
//! The hand-edited variant of the model found in language2pose (pelvis, torso, neck and shoulder
//! segments changed, no longer summing to the body height) is not this model; a test guards the
//! segment sums.
//!
//! [`simox`] loads any Simox robot or object model file into the same tree type.
//!
//! [`for_motion`] picks the model a motion uses: the reference model scaled to its subject (height
//! given, stated in the file, or [`DEFAULT_HEIGHT_M`]: see [`HeightSource`]), or the model file it
//! names.
//!
//! ```
//! use mmm::kinematics::ModelPose;
//! use mmm::model::scaled_reference_model;
//!
//! let model = scaled_reference_model(1.75, 70.0);
//! let mut ws = model.workspace();
//! let mut q = vec![0.0; model.dof_count()];
//! q[model.joint_index("LHx_joint").expect("joint")] = 0.4; // left hip flexion
//! q[model.joint_index("LKx_joint").expect("joint")] = -0.8; // left knee
//! let hip_height_mm = 0.530 * 1750.0;
//! let pose = ModelPose::new([0.0, 0.0, hip_height_mm], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
//! model.forward(&pose, &q, &mut ws);
//! let ltoe_mm = ws.point_world_mm(model.point_index("LTOE").expect("marker"));
//! println!("LTOE at {:.1} {:.1} {:.1} mm", ltoe_mm.x, ltoe_mm.y, ltoe_mm.z);
//! assert!(ltoe_mm.z > 20.0); // the lifted foot is off the floor
//! ```

mod for_motion;
pub mod limits;
#[rustfmt::skip]
mod reference_data;
pub mod simox;

pub use for_motion::{
    default_height_warning, find_model_file, for_motion, human_model, subject_height_m,
    HeightSource, ModelError, DEFAULT_HEIGHT_M, DEFAULT_MASS_KG,
};

use std::collections::HashMap;
use std::sync::OnceLock;

use nalgebra::{Matrix4, Unit, Vector3};

#[cfg(doc)]
use crate::kinematics::ModelPose;
use crate::kinematics::{rigid_from_matrix, AttachedPoint, JointKind, KinematicTree, Limits, Node};

/// Body height of the normalised model, mm (the model is "1000 mm = 1 m of body height").
pub const NORMALISED_HEIGHT_MM: f64 = 1000.0;

/// Height of the hip joints above the floor in the zero pose, normalised mm (0.530 · L).
pub const NORMALISED_HIP_HEIGHT_MM: f64 = 530.0;

/// Name of the root node of the reference model.
pub const ROOT_NODE: &str = "root_joint";

/// The 44 body joints of the KIT Whole-Body Human Motion Database, in the order of its files'
/// body `Kinematic` sensor (`JointOrder`): what KIT's converter writes and tools reading KIT
/// motions expect first.
pub const KIT_BODY_JOINTS: [&str; 44] = [
    "BLNx_joint",
    "BLNy_joint",
    "BLNz_joint",
    "BPx_joint",
    "BPy_joint",
    "BPz_joint",
    "BTx_joint",
    "BTy_joint",
    "BTz_joint",
    "BUNx_joint",
    "BUNy_joint",
    "BUNz_joint",
    "LAx_joint",
    "LAy_joint",
    "LAz_joint",
    "LEx_joint",
    "LEz_joint",
    "LHx_joint",
    "LHy_joint",
    "LHz_joint",
    "LKx_joint",
    "LSx_joint",
    "LSy_joint",
    "LSz_joint",
    "LWx_joint",
    "LWy_joint",
    "LFx_joint",
    "LMrot_joint",
    "RAx_joint",
    "RAy_joint",
    "RAz_joint",
    "REx_joint",
    "REz_joint",
    "RHx_joint",
    "RHy_joint",
    "RHz_joint",
    "RKx_joint",
    "RSx_joint",
    "RSy_joint",
    "RSz_joint",
    "RWx_joint",
    "RWy_joint",
    "RFx_joint",
    "RMrot_joint",
];

/// A joint of the model file, as written there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TableJoint {
    /// No `<Joint>`: no node of `mmm.xml` has this, but the generator can express it.
    #[allow(dead_code)]
    Fixed,
    /// A prismatic "segment" pseudo-joint; its translation is in the node transform.
    Segment { length_mm: f64 },
    Revolute {
        axis: [f64; 3],
        lo_rad: f64,
        hi_rad: f64,
    },
}

/// One `RobotNode` of the model file, in depth-first order from the root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TableNode {
    pub name: &'static str,
    pub parent: Option<&'static str>,
    /// Rows 1–3 of the `Matrix4x4` (row 4 is 0 0 0 1), translation in normalised mm.
    pub rows: [[f64; 4]; 3],
    pub joint: TableJoint,
    pub mass: Option<f64>,
    pub com_mm: Option<[f64; 3]>,
}

/// One marker sensor: label without `MARKER_`, node, offset in the node frame (normalised mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TableMarker {
    pub label: &'static str,
    pub node: &'static str,
    pub offset_mm: [f64; 3],
}

/// The normalised MMM reference model (height 1000 mm, total mass 1).
///
/// Built once from the compiled-in table; each call returns a copy.
pub fn reference_model() -> KinematicTree {
    static MODEL: OnceLock<KinematicTree> = OnceLock::new();
    MODEL.get_or_init(build_reference_model).clone()
}

/// The reference model scaled to a subject (Winter): lengths × `height_m`, masses × `mass_kg`.
pub fn scaled_reference_model(height_m: f64, mass_kg: f64) -> KinematicTree {
    reference_model().scaled(height_m, mass_kg)
}

/// Labels of the 53 markers of the reference model, in point order.
pub fn reference_marker_labels() -> impl ExactSizeIterator<Item = &'static str> {
    reference_data::MARKERS.iter().map(|m| m.label)
}

fn build_reference_model() -> KinematicTree {
    let index: HashMap<&str, usize> = reference_data::NODES
        .iter()
        .enumerate()
        .map(|(i, n)| (n.name, i))
        .collect();
    let nodes = reference_data::NODES
        .iter()
        .map(|row| table_node(row, &index))
        .collect();
    let points = reference_data::MARKERS
        .iter()
        .map(|m| AttachedPoint {
            name: m.label.to_owned(),
            node: index[m.node],
            offset_mm: Vector3::from(m.offset_mm),
        })
        .collect();
    // The table is generated and checked by tests: a failure here is a build defect, not input.
    #[allow(clippy::expect_used)]
    KinematicTree::new(nodes, points).expect("the compiled-in reference model is a valid tree")
}

fn table_node(row: &TableNode, index: &HashMap<&str, usize>) -> Node {
    let mut m = Matrix4::identity();
    for (r, values) in row.rows.iter().enumerate() {
        for (c, v) in values.iter().enumerate() {
            m[(r, c)] = *v;
        }
    }
    #[allow(clippy::expect_used)]
    let pre_transform_mm =
        rigid_from_matrix(&m, 1e-4).expect("reference model transforms are rigid");
    let (joint, limits) = match row.joint {
        // The root is placed by the model pose; its locked revolute joint adds nothing.
        _ if row.parent.is_none() => (JointKind::Fixed, Limits::LOCKED),
        TableJoint::Fixed | TableJoint::Segment { .. } => (JointKind::Fixed, Limits::LOCKED),
        TableJoint::Revolute {
            axis,
            lo_rad,
            hi_rad,
        } => (
            JointKind::Revolute {
                axis: Unit::new_normalize(Vector3::from(axis)),
            },
            Limits {
                lo: lo_rad,
                hi: hi_rad,
            },
        ),
    };
    Node {
        name: row.name.to_owned(),
        parent: row.parent.map(|p| index[p]),
        pre_transform_mm,
        joint,
        limits,
        mimic: None,
        mass_kg: row.mass,
        com_mm: row.com_mm.map(Vector3::from),
    }
}

#[cfg(test)]
mod tests;
