//! Marker sets: which capture label stands for which point of the MMM reference model.
//!
//! Built in: `kit` (the 53 markers of the model, labels equal the model's), `plug-in-gait` (Vicon
//! Plug-in Gait full body, 35 markers), `plug-in-gait-lower` (its 16 lower-body markers), `cmu`
//! (the 41 markers of the CMU motion-capture database), the joint centres of three BVH skeletons
//! (`cmu-bvh`, `mixamo`, `lafan1`; see the notes on `JointCentre`) and OpenSim's `opensim-gait2392`,
//! `opensim-gait10dof18musc` and `opensim-rajagopal` (the TOML files of `fit/marker_sets/`).
//! Anything else is described in a TOML file:
//!
//! ```toml
//! name = "my lab"            # optional, defaults to the file name
//!
//! [[marker]]
//! label = "R.ASIS"           # the capture label (matched without `Subject:` prefix, any case)
//! model = "RASI"             # ... is the model's marker RASI
//! weight = 2.0               # optional, default 1
//!
//! [[marker]]
//! label = "L.MT2"
//! between = ["LMT1", "LMT5"] # ... midway between two model markers (in the zero pose)
//!
//! [[marker]]
//! label = "R.Thigh.Lat"
//! segment = "RKsegment_joint"  # ... a point on a model node,
//! offset_mm = [40.0, 0.0, 120.0] # in that node's frame, normalised mm (1 m body height)
//! slide = "z"                # optional: anywhere on the line through that point along the
//!                            # node's z axis (its height on the segment is unknown)
//! weight = 0.0               # weight 0: known, but not fitted (listed as such in the report)
//! ```
//!
//! A marker with `slide` (any target kind; `"x"`, `"y"` or `"z"`, an axis of the node's frame: z is
//! the long axis of the limb segments) constrains only the two directions perpendicular to that
//! line: its error, in the fit and in the report, is its observation's distance from the line.
//! Plug-in Gait's thigh and tibia wand markers (THI, TIB) slide along z: Plug-in Gait uses them
//! only to fix the segment's rotation about its long axis and does not standardise their height on
//! the segment. Its RBAK has weight 0: an asymmetry marker (to tell left from right when
//! labelling), in no segment definition.
//!
//! Offsets are normalised like the model (1000 mm = body height) and are scaled with the subject.
//! Plug-in Gait's lower-body markers sit at offsets calibrated on another lab's Plug-in Gait
//! subject, its head and torso ones at KIT markers of the same landmarks calibrated on KIT
//! subjects (see the notes on `PIG_LOWER` and `PIG_UPPER`). CMU markers that have no KIT counterpart are
//! placed between KIT markers (the 2nd-metatarsal `TOE`) or on the nearest KIT marker of the same
//! landmark (`ELB` = lateral epicondyle `AEL`, `WRA`/`WRB` = wrist thumb/pinkie side, `FIN` = 2nd
//! knuckle `HTS`, `SHN` = `TIP`, `FWT`/`BWT` = `ASI`/`PSI`); `--calibrate` then adapts every
//! offset to the subject.

use std::path::Path;

use mmm::kinematics::{AttachedPoint, KinematicTree, ModelPose};
use nalgebra::{Point3, Vector3};
use serde::Deserialize;

use super::FitError;

/// Where on the model a capture marker sits.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A virtual marker of the reference model, by label (`"LASI"`).
    ModelMarker(String),
    /// Midway between two model markers in the zero pose, attached to the first one's node.
    Between(String, String),
    /// A point on a model node at an offset in that node's frame, normalised mm (1 m body height).
    Segment {
        /// Name of the model node (joint segment), e.g. `"RKsegment_joint"`.
        node: String,
        /// Offset from the node's origin in the node's local frame, normalised mm (1000 mm = body
        /// height; scaled with the subject).
        offset_mm: [f64; 3],
    },
}

/// One marker of a set.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerDef {
    /// The capture label, without subject prefix.
    pub label: String,
    /// Where on the model the marker sits.
    pub target: Target,
    /// Weight of the marker's squared error (≥ 0; 0 = known but not fitted).
    pub weight: f64,
    /// The axis of its node's frame along which the marker may slide (`None`: a fixed point).
    pub slide: Option<SlideAxis>,
}

/// An axis of a node's frame (`slide = "x" | "y" | "z"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlideAxis {
    /// The node frame's x axis.
    X,
    /// The node frame's y axis.
    Y,
    /// The node frame's z axis (the long axis of the limb segments).
    Z,
}

impl SlideAxis {
    /// The unit direction in the node's frame.
    pub fn direction(self) -> Vector3<f64> {
        match self {
            SlideAxis::X => Vector3::x(),
            SlideAxis::Y => Vector3::y(),
            SlideAxis::Z => Vector3::z(),
        }
    }

    /// `"x"`, `"y"` or `"z"` (any case).
    pub fn parse(s: &str) -> Option<SlideAxis> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" => Some(SlideAxis::X),
            "y" => Some(SlideAxis::Y),
            "z" => Some(SlideAxis::Z),
            _ => None,
        }
    }
}

/// A named list of marker definitions.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerSet {
    /// The set's name: the built-in name, a file's `name` (default its file name without
    /// extension), or with ` (calibrated)` appended by [`super::calibrate_on`]; shown in the report.
    pub name: String,
    /// The definitions, in set order (the order of the report's `markers_used`).
    pub markers: Vec<MarkerDef>,
}

/// Names accepted by [`MarkerSet::builtin`], in the order [`MarkerSet::best_builtin`] breaks ties.
pub const BUILTIN_SETS: [&str; 10] = [
    "kit",
    "plug-in-gait",
    "plug-in-gait-lower",
    "cmu",
    "cmu-bvh",
    "mixamo",
    "lafan1",
    "opensim-gait2392",
    "opensim-gait10dof18musc",
    "opensim-rajagopal",
];

/// The OpenSim sets shipped as TOML in `fit/marker_sets/`, built in so that a TRC of these
/// pipelines is fitted without `--marker-set` (the file's `name` is the built-in name).
const OPENSIM_SETS: [(&str, &str); 3] = [
    (
        "opensim-gait2392",
        include_str!("../marker_sets/opensim-gait2392.toml"),
    ),
    (
        "opensim-gait10dof18musc",
        include_str!("../marker_sets/opensim-gait10dof18musc.toml"),
    ),
    (
        "opensim-rajagopal",
        include_str!("../marker_sets/opensim-rajagopal.toml"),
    ),
];

/// Largest marker offset from its node accepted, normalised mm: ten body heights. Larger (1e300)
/// or non-finite offsets overflow the residuals ("RMS mean inf mm") and the poses fitted to them.
const MAX_OFFSET_MM: f64 = 10_000.0;

/// Largest marker weight: weights are relative (1 by default), and squared residuals times 1e308
/// overflow.
const MAX_WEIGHT: f64 = 1e6;

/// Plug-in Gait lower body: label → model target (`A+B` = midway between A and B, `@NODE:x,y,z` a
/// point on a node, normalised mm).
///
/// How the offsets were derived: THI, KNE, TIB, ANK, TOE and the ASI's lateral offset are the
/// means of calibrated offsets (`--calibrate`) on another lab's Plug-in Gait subject, the two
/// c3d.org sample_03 trials `gait-pig.c3d` and `gait-pig-nz.c3d` (Vicon 370, lower-body markers
/// only), left and mirrored right sides pooled, rounded to 1 mm of a 1 m body; reproduce with
/// `cargo run --release -p mmm-fit --example pig_offsets -- gait-pig.c3d`. They are never
/// taken from the Plug-in Gait walk the tests check (`PiG_Motion-FlatFoot-Full.c3d`). The PSI's
/// lateral offset is the KIT model's PSI, the HEE the KIT model's heel marker lowered to the toe
/// marker's height in the zero pose (z −20.2 instead of −15.5 on the ankle node): Plug-in Gait puts
/// the heel marker "at the same height above the plantar surface of the foot as the toe marker".
///
/// The pelvis markers sit where Plug-in Gait's own hip-joint-centre model puts them relative to the
/// hip joints (Davis et al. 1991, as in the Plug-in Gait reference guide: the HJC in the pelvis
/// frame from leg length LL, C = 0.115·LL − 15.3, θ = 0.5 rad, β = 0.314 rad, ASIS–trochanter
/// distance 0.1288·LL − 48.56, marker radius 7 mm), evaluated for a nominal 1.70 m adult whose leg
/// length (ASIS to medial malleolus) is the model's own: hip height 0.530 + the HJC depth below
/// the ASIS − ankle height 0.039 (a fixed point: LL = 936 mm). That puts the ASIS 29 forward and 60
/// up from the HJC (normalised; the test `pig_pelvis_follows_the_davis_hip_centre` recomputes it).
/// Plug-in Gait's pelvis plane holds both ASIS and the PSIS (or SACR, their midpoint), so the PSI
/// and SACR are at the same height, 106 behind the ASIS (the depth of the ASI–PSI offsets above).
/// The KIT-calibrated pelvis this replaces had the HJC 39 below the ASIS: 34 mm RMS on the four
/// pelvis markers of the Plug-in Gait walk, 7–17 mm with these.
///
/// The wand markers (THI, TIB) slide along the segment's long axis (see the module docs): their
/// height on the segment is not standardised.
const PIG_LOWER: [(&str, &str); 16] = [
    ("LASI", "@LHsegment_joint:-15,29,60"),
    ("RASI", "@RHsegment_joint:15,29,60"),
    ("LPSI", "@LHsegment_joint:24.5,-77,60"),
    ("RPSI", "@RHsegment_joint:-24.5,-77,60"),
    ("LTHI", "@LKsegment_joint:-64,12,70"),
    ("LKNE", "@LKsegment_joint:-18,-16,-8"),
    ("LTIB", "@LAsegment_joint:-54,-10,83"),
    ("LANK", "@LAy_joint:-14,10,-6"),
    ("LHEE", "@LAy_joint:0.46,-33.26,-20.2"),
    ("LTOE", "@LMrot_joint:-14,54,-16"),
    ("RTHI", "@RKsegment_joint:64,12,70"),
    ("RKNE", "@RKsegment_joint:18,-16,-8"),
    ("RTIB", "@RAsegment_joint:54,-10,83"),
    ("RANK", "@RAy_joint:14,10,-6"),
    ("RHEE", "@RAy_joint:-0.46,-33.26,-20.2"),
    ("RTOE", "@RMrot_joint:14,54,-16"),
];

/// Plug-in Gait upper body (with [`PIG_LOWER`]: the 35-marker full-body set incl. SACR alternative).
/// No other subject's full-body Plug-in Gait data is at hand, but the KIT marker protocol puts its
/// head and torso markers on the same anatomical landmarks (head band front/back, C7, T10,
/// clavicular notch, sternum, acromion). So those are the means of calibrated KIT offsets
/// (`--calibrate` with set `kit`) of the two `true_*` subjects of
/// ../shared/corpus/mmm/mmm2_bimanual (1.68 m and 1.79 m; left and mirrored right pooled, midline
/// markers at x = 0), reproduced with `cargo run --release -p mmm-fit --example pig_offsets
/// -- FILE.xml kit`; the KIT model's own nominal offsets of these markers are 30–75 mm off on
/// those subjects. The arm markers stay the KIT model's (`ELB` = `AEL`, `WRA`/`WRB` = `WTS`/`WPS`,
/// `FIN` = `HTS`, `UPA`, `FRM` = `FRA`): Plug-in Gait's ELB is on the lateral epicondyle, i.e. on
/// the flexion axis, where the nominal `AEL` is, while KIT's subjects wear theirs about 20 mm
/// distal of it (calibrated), which does not carry over. RBAK, the asymmetric scapula marker with
/// no standard place, is the KIT model's too; SACR is derived like [`PIG_LOWER`].
const PIG_UPPER: [(&str, &str); 20] = [
    ("LFHD", "@HeadSegment_joint:-37,44,-14"),
    ("RFHD", "@HeadSegment_joint:37,44,-14"),
    ("LBHD", "@HeadSegment_joint:-41,-36,-37"),
    ("RBHD", "@HeadSegment_joint:41,-36,-37"),
    ("C7", "@BLNsegment_joint:0,-48,-4"),
    ("T10", "@collarSegment_joint:0,-72,-130"),
    ("CLAV", "@BLNsegment_joint:0,50,-32"),
    ("STRN", "@collarSegment_joint:0,80,-106"),
    ("RBAK", "RBAK"),
    ("LSHO", "@LSsegment_joint:14,1,12"),
    ("LELB", "LAEL"),
    ("LWRA", "LWTS"),
    ("LWRB", "LWPS"),
    ("LFIN", "LHTS"),
    ("RSHO", "@RSsegment_joint:-14,1,12"),
    ("RELB", "RAEL"),
    ("RWRA", "RWTS"),
    ("RWRB", "RWPS"),
    ("RFIN", "RHTS"),
    ("SACR", "@LHsegment_joint:52,-77,60"),
];

/// Optional Plug-in Gait upper-arm and forearm markers (some labs use them).
const PIG_OPTIONAL: [(&str, &str); 4] = [
    ("LUPA", "LUPA"),
    ("RUPA", "RUPA"),
    ("LFRM", "LFRA"),
    ("RFRM", "RFRA"),
];

/// The CMU database's 41 markers.
const CMU: [(&str, &str); 41] = [
    ("LFHD", "LFHD"),
    ("RFHD", "RFHD"),
    ("LBHD", "LBHD"),
    ("RBHD", "RBHD"),
    ("C7", "C7"),
    ("T10", "T10"),
    ("CLAV", "CLAV"),
    ("STRN", "STRN"),
    ("RBAC", "RBAK"),
    ("LSHO", "LSHO"),
    ("LUPA", "LUPA"),
    ("LELB", "LAEL"),
    ("LFRM", "LFRA"),
    ("LWRA", "LWTS"),
    ("LWRB", "LWPS"),
    ("LFIN", "LHTS"),
    ("RSHO", "RSHO"),
    ("RUPA", "RUPA"),
    ("RELB", "RAEL"),
    ("RFRM", "RFRA"),
    ("RWRA", "RWTS"),
    ("RWRB", "RWPS"),
    ("RFIN", "RHTS"),
    ("LFWT", "LASI"),
    ("RFWT", "RASI"),
    ("LBWT", "LPSI"),
    ("RBWT", "RPSI"),
    ("LTHI", "LTHI"),
    ("LKNE", "LKNE"),
    ("LSHN", "LTIP"),
    ("LANK", "LANK"),
    ("LHEE", "LHEE"),
    ("LTOE", "LMT1+LMT5"),
    ("LMT5", "LMT5"),
    ("RTHI", "RTHI"),
    ("RKNE", "RKNE"),
    ("RSHN", "RTIP"),
    ("RANK", "RANK"),
    ("RHEE", "RHEE"),
    ("RTOE", "RMT1+RMT5"),
    ("RMT5", "RMT5"),
];

/// Joint centres of a BVH skeleton (its joints' positions after BVH forward kinematics, which
/// the BVH reader gives as points labelled with the joint names): label, model target (the
/// `@NODE:x,y,z` of [`parse_target`]: a joint node's origin, or a point above one on the spine,
/// normalised mm) and weight.
///
/// The limb joints are centres in every rig and map onto the reference model's joint of the same
/// name (hip `LHx`, knee `LKx`, ankle `LAx`, shoulder `LSx`, elbow `LEx`, wrist `LWx`; the ball
/// of the foot `LFx`) with weight 1, the toe with 0.5 (its height in the rig is an animator's
/// choice). Rigs place the pelvis and spine joints differently and none matches the model's
/// vertebrae, so they only steer the torso (0.2–0.3): the root `Hips` onto the pelvis joint `BPx`
/// (40 above the hips' line), the spine joints at their share of the model's chain BPx → BTx (+60)
/// → BLNx (+270) → BUNx (+300) → head top (+430, normalised), measured on each rig's rest pose.
/// Joints at the same place as another (CMU's `LHipJoint`, `LowerBack`, `Neck`, `LeftShoulder`,
/// `LeftFingerBase`) and the finger joints are known with weight 0, so that the rig is recognised
/// by its names but nothing is counted twice.
type JointCentre = (&'static str, &'static str, f64);

/// The limb joints every rig below shares (Mixamo's and LAFAN1's names, CMU's too); CMU's ankles
/// are its own ([`CMU_BVH`]).
const BVH_LIMBS: [JointCentre; 12] = [
    ("LeftUpLeg", "@LHx_joint:0,0,0", 1.0),
    ("LeftLeg", "@LKx_joint:0,0,0", 1.0),
    ("RightUpLeg", "@RHx_joint:0,0,0", 1.0),
    ("RightLeg", "@RKx_joint:0,0,0", 1.0),
    ("LeftArm", "@LSx_joint:0,0,0", 1.0),
    ("LeftForeArm", "@LEx_joint:0,0,0", 1.0),
    ("LeftHand", "@LWx_joint:0,0,0", 1.0),
    ("RightArm", "@RSx_joint:0,0,0", 1.0),
    ("RightForeArm", "@REx_joint:0,0,0", 1.0),
    ("RightHand", "@RWx_joint:0,0,0", 1.0),
    ("Hips", "@BPx_joint:0,0,0", 0.3),
    ("Head", "@BUNx_joint:0,0,0", 0.3),
];

/// The CMU database as cgspeed converted it to BVH (joint names as in
/// `../shared/corpus/bvh/pybvh__cmu_12_01_walk.bvh`, and e.g. `yuki-koyama/bvh11`
/// `resources/README.md`, "3dsmax-friendly release of cmu motion database"): `LHipJoint`,
/// `LowerBack`, `Neck` and the clavicles `LeftShoulder` start where their parent is; `Spine1` is
/// the mid-thorax (the clavicles branch there), `Neck1` the lower and `Head` the upper neck.
/// Its ankle joints stand higher above the floor than the model's: in the one CMU walk at hand
/// (`pybvh__cmu_12_01_walk.bvh`, which the tests also check) the stance ankles are some 85 mm above
/// the floor its toe tips touch, the model's 59 mm at the fitted 1.51 m. The ankles sit 20
/// normalised mm above the model's ankle centre, which brings the fitted feet onto the floor (the
/// lower foot's median 36 → 22 mm above it, RMS 44 → 46 mm).
const CMU_BVH: [JointCentre; 20] = [
    ("LeftFoot", "@LAx_joint:0,0,20", 1.0),
    ("RightFoot", "@RAx_joint:0,0,20", 1.0),
    ("LHipJoint", "@BPx_joint:0,0,0", 0.0),
    ("RHipJoint", "@BPx_joint:0,0,0", 0.0),
    ("LowerBack", "@BPx_joint:0,0,0", 0.0),
    ("Spine", "@BTx_joint:0,0,0", 0.3),
    ("Spine1", "@BTx_joint:0,0,120", 0.2),
    ("Neck", "@BTx_joint:0,0,120", 0.0),
    ("Neck1", "@BLNx_joint:0,0,0", 0.2),
    ("Head_End", "@BUNx_joint:0,0,100", 0.2),
    ("LeftToeBase", "@LFx_joint:0,0,0", 0.5),
    ("RightToeBase", "@RFx_joint:0,0,0", 0.5),
    ("LeftShoulder", "@BTx_joint:0,0,120", 0.0),
    ("RightShoulder", "@BTx_joint:0,0,120", 0.0),
    ("LeftFingerBase", "@LWx_joint:0,0,0", 0.0),
    ("RightFingerBase", "@RWx_joint:0,0,0", 0.0),
    ("LeftHandIndex1", "@LWx_joint:0,0,-40", 0.0),
    ("RightHandIndex1", "@RWx_joint:0,0,-40", 0.0),
    ("LThumb", "@LWx_joint:0,0,0", 0.0),
    ("RThumb", "@RWx_joint:0,0,0", 0.0),
];

/// Mixamo rigs (`mixamorig:Hips`, `mixamorig:LeftUpLeg`, …; the `mixamorig:` prefix is dropped
/// like a subject prefix, so names with and without it match; names as in e.g.
/// `jkbell-git/playAIdes` `incarnation/src/mixamoVRMRigMap.js`): `Spine`, `Spine1`, `Spine2`
/// lumbar to upper chest, `Neck` its base, `HeadTop_End` the top of the head, `LeftShoulder` the
/// clavicle.
const MIXAMO: [JointCentre; 7] = [
    ("Spine", "@BTx_joint:0,0,0", 0.3),
    ("Spine1", "@BTx_joint:0,0,60", 0.2),
    ("Spine2", "@BTx_joint:0,0,130", 0.2),
    ("HeadTop_End", "@HeadSegment_joint:0,0,0", 0.2),
    ("LeftToeBase", "@LFx_joint:0,0,0", 0.5),
    ("RightToeBase", "@RFx_joint:0,0,0", 0.5),
    ("LeftToe_End", "@LFx_joint:0,50,0", 0.0),
];

/// Ubisoft La Forge's LAFAN1 (22 joints; names as GMR's `bvh_lafan1_to_h1.json` and the LAFAN1
/// loaders list them: `Hips`, `LeftUpLeg`, `LeftLeg`, `LeftFoot`, `LeftToe`, …, `Spine`,
/// `Spine1`, `Spine2`, `Neck`, `Head`, `LeftShoulder`, `LeftArm`, `LeftForeArm`, `LeftHand`):
/// `Spine` sits just above the hips, `Spine2` is the upper chest, `Head` the upper neck.
const LAFAN1: [JointCentre; 5] = [
    ("Spine", "@BPx_joint:0,0,40", 0.2),
    ("Spine1", "@BTx_joint:0,0,40", 0.2),
    ("Spine2", "@BTx_joint:0,0,105", 0.2),
    ("LeftToe", "@LFx_joint:0,0,0", 0.5),
    ("RightToe", "@RFx_joint:0,0,0", 0.5),
];

/// What Mixamo and LAFAN1 share besides [`BVH_LIMBS`]: the ankles, the neck's base, the
/// clavicles.
const MIXAMO_AND_LAFAN1: [JointCentre; 5] = [
    ("LeftFoot", "@LAx_joint:0,0,0", 1.0),
    ("RightFoot", "@RAx_joint:0,0,0", 1.0),
    ("Neck", "@BLNx_joint:0,0,0", 0.3),
    ("LeftShoulder", "@LSCx_joint:0,0,0", 0.2),
    ("RightShoulder", "@RSCx_joint:0,0,0", 0.2),
];

/// The joint-centre set `name` of a BVH rig (see [`JointCentre`]).
fn bvh_set(name: &str) -> Option<MarkerSet> {
    let (rig, shared): (&[JointCentre], &[JointCentre]) = match name {
        "cmu-bvh" => (&CMU_BVH, &[]),
        "mixamo" => (&MIXAMO, &MIXAMO_AND_LAFAN1),
        "lafan1" => (&LAFAN1, &MIXAMO_AND_LAFAN1),
        _ => return None,
    };
    let markers = BVH_LIMBS
        .iter()
        .chain(shared)
        .chain(rig)
        .map(|&(label, target, weight)| MarkerDef {
            label: label.to_owned(),
            target: parse_target(target),
            weight,
            slide: None,
        })
        .collect();
    Some(MarkerSet {
        name: name.to_owned(),
        markers,
    })
}

impl MarkerSet {
    /// A built-in set by name (see [`BUILTIN_SETS`]).
    ///
    /// ```
    /// use mmm_fit::MarkerSet;
    /// assert_eq!(MarkerSet::builtin("kit").expect("kit").markers.len(), 53);
    /// assert_eq!(MarkerSet::builtin("cmu").expect("cmu").markers.len(), 41);
    /// assert!(MarkerSet::builtin("unknown").is_none());
    /// ```
    pub fn builtin(name: &str) -> Option<MarkerSet> {
        let table: Vec<(&str, &str)> = match name {
            "kit" => {
                let labels = mmm::model::reference_marker_labels();
                return Some(MarkerSet {
                    name: "kit".into(),
                    markers: labels
                        .map(|l| MarkerDef {
                            label: l.to_owned(),
                            target: Target::ModelMarker(l.to_owned()),
                            weight: 1.0,
                            slide: None,
                        })
                        .collect(),
                });
            }
            "plug-in-gait" => PIG_UPPER
                .iter()
                .chain(&PIG_LOWER)
                .chain(&PIG_OPTIONAL)
                .copied()
                .collect(),
            "plug-in-gait-lower" => PIG_LOWER.iter().chain(&PIG_UPPER[19..]).copied().collect(),
            "cmu" => CMU.to_vec(),
            _ => return bvh_set(name).or_else(|| opensim_set(name)),
        };
        let plug_in_gait = name.starts_with("plug-in-gait");
        Some(MarkerSet {
            name: name.to_owned(),
            markers: table
                .into_iter()
                .map(|(label, target)| {
                    let (weight, slide) = match label {
                        _ if !plug_in_gait => (1.0, None),
                        "LTHI" | "RTHI" | "LTIB" | "RTIB" => (1.0, Some(SlideAxis::Z)),
                        "RBAK" => (0.0, None),
                        _ => (1.0, None),
                    };
                    MarkerDef {
                        label: label.to_owned(),
                        target: parse_target(target),
                        weight,
                        slide,
                    }
                })
                .collect(),
        })
    }

    /// A built-in set by name (`kit`, `plug-in-gait`, `cmu`), else a TOML file at that path.
    pub fn by_name_or_file(arg: &str) -> Result<MarkerSet, FitError> {
        if let Some(set) = MarkerSet::builtin(arg) {
            return Ok(set);
        }
        let path = Path::new(arg);
        if mmm::io::extension(path).as_deref() == Some("toml") || path.is_file() {
            return MarkerSet::from_file(path);
        }
        Err(FitError::UnknownMarkerSet(arg.to_owned()))
    }

    /// Read a TOML marker-set file (format in the module docs).
    pub fn from_file(path: &Path) -> Result<MarkerSet, FitError> {
        let text = std::fs::read_to_string(path).map_err(|e| FitError::MarkerSetFile {
            path: path.to_path_buf(),
            what: e.to_string(),
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        MarkerSet::from_toml(&text, &stem).map_err(|what| FitError::MarkerSetFile {
            path: path.to_path_buf(),
            what,
        })
    }

    /// Parse the TOML text of a marker set; `default_name` when it names none. Errors name the
    /// line (TOML syntax) or the marker.
    ///
    /// ```
    /// use mmm_fit::{MarkerSet, Target};
    /// let set = MarkerSet::from_toml("[[marker]]\nlabel = 'R.ASIS'\nmodel = 'RASI'\n", "lab")?;
    /// assert_eq!(set.name, "lab");
    /// assert_eq!(set.markers[0].target, Target::ModelMarker("RASI".into()));
    /// # Ok::<(), String>(())
    /// ```
    pub fn from_toml(text: &str, default_name: &str) -> Result<MarkerSet, String> {
        let file: TomlSet = toml::from_str(text).map_err(|e| e.to_string())?;
        let mut markers = Vec::with_capacity(file.marker.len());
        for (i, m) in file.marker.into_iter().enumerate() {
            let place = format!("marker {} (`{}`)", i + 1, m.label);
            let target = match (m.model, m.between, m.segment, m.offset_mm) {
                (Some(model), None, None, None) => Target::ModelMarker(model),
                (None, Some([a, b]), None, None) => Target::Between(a, b),
                (None, None, Some(node), offset) => Target::Segment {
                    node,
                    offset_mm: offset.unwrap_or([0.0; 3]),
                },
                _ => {
                    return Err(format!(
                    "{place}: give exactly one of `model`, `between` or `segment` (+ `offset_mm`)"
                ))
                }
            };
            if let Target::Segment { offset_mm, .. } = &target {
                if !offset_mm
                    .iter()
                    .all(|v| (-MAX_OFFSET_MM..=MAX_OFFSET_MM).contains(v))
                {
                    return Err(format!(
                        "{place}: offset_mm {offset_mm:?} must be finite numbers within ±{MAX_OFFSET_MM} mm"
                    ));
                }
            }
            let weight = m.weight.unwrap_or(1.0);
            if !(0.0..=MAX_WEIGHT).contains(&weight) {
                return Err(format!(
                    "{place}: weight {weight} must be a number from 0 to {MAX_WEIGHT}"
                ));
            }
            let slide = match m.slide.as_deref() {
                None => None,
                Some(axis) => Some(SlideAxis::parse(axis).ok_or_else(|| {
                    format!("{place}: slide `{axis}` must be \"x\", \"y\" or \"z\"")
                })?),
            };
            if markers
                .iter()
                .any(|d: &MarkerDef| same_label(&d.label, &m.label))
            {
                return Err(format!("{place}: label defined twice"));
            }
            markers.push(MarkerDef {
                label: m.label,
                target,
                weight,
                slide,
            });
        }
        if markers.is_empty() {
            return Err("no [[marker]] entries".into());
        }
        Ok(MarkerSet {
            name: file.name.unwrap_or_else(|| default_name.to_owned()),
            markers,
        })
    }

    /// Index of the definition whose label matches a capture label (prefix stripped, any case).
    pub fn find(&self, capture_label: &str) -> Option<usize> {
        let label = without_subject(capture_label).trim();
        self.markers
            .iter()
            .position(|m| same_label(&m.label, label))
    }

    /// How many of `labels` this set knows.
    pub fn matches<'a>(&self, labels: impl IntoIterator<Item = &'a str>) -> usize {
        labels
            .into_iter()
            .filter(|l| self.find(l).is_some())
            .count()
    }

    /// The built-in set that knows most of `labels` (ties: the order of [`BUILTIN_SETS`]).
    pub fn best_builtin<'a>(labels: impl IntoIterator<Item = &'a str> + Clone) -> MarkerSet {
        let mut best: Option<(usize, MarkerSet)> = None;
        for name in BUILTIN_SETS {
            let Some(set) = MarkerSet::builtin(name) else {
                continue;
            };
            let n = set.matches(labels.clone());
            if best.as_ref().is_none_or(|(b, _)| n > *b) {
                best = Some((n, set));
            }
        }
        best.map(|(_, s)| s).unwrap_or_else(|| MarkerSet {
            name: "empty".into(),
            markers: Vec::new(),
        })
    }

    /// The model point of definition `index` on the *normalised* reference model `model` (the
    /// point's name is the definition's label).
    pub fn attach(&self, index: usize, model: &KinematicTree) -> Result<AttachedPoint, FitError> {
        let def = &self.markers[index];
        let unknown = |what: &str| FitError::UnknownTarget {
            set: self.name.clone(),
            label: def.label.clone(),
            target: what.to_owned(),
        };
        let (node, offset_mm) = match &def.target {
            Target::ModelMarker(name) => {
                let p = model.point_index(name).ok_or_else(|| unknown(name))?;
                (model.point(p).node, model.point(p).offset_mm)
            }
            Target::Between(a, b) => {
                let ia = model.point_index(a).ok_or_else(|| unknown(a))?;
                let ib = model.point_index(b).ok_or_else(|| unknown(b))?;
                let ws = zero_pose(model);
                let mid = Point3::from(
                    (ws.point_world_mm(ia).coords + ws.point_world_mm(ib).coords) / 2.0,
                );
                let node = model.point(ia).node;
                (node, local_offset(&ws, node, &mid))
            }
            Target::Segment { node, offset_mm } => {
                let n = model.node_index(node).ok_or_else(|| unknown(node))?;
                (n, Vector3::from(*offset_mm))
            }
        };
        Ok(AttachedPoint {
            name: def.label.clone(),
            node,
            offset_mm,
        })
    }
}

/// A shipped OpenSim set by its built-in name (see [`OPENSIM_SETS`]).
fn opensim_set(name: &str) -> Option<MarkerSet> {
    let (_, text) = OPENSIM_SETS.iter().find(|(n, _)| *n == name)?;
    let mut set = MarkerSet::from_toml(text, name).ok()?;
    set.name = name.to_owned();
    Some(set)
}

/// A capture label without its subject prefix (Vicon writes `Subject:Marker`): a marker set names
/// the marker alone.
///
/// ```
/// assert_eq!(mmm_fit::marker_set::without_subject("Ann:LASI"), "LASI");
/// assert_eq!(mmm_fit::marker_set::without_subject("LASI"), "LASI");
/// ```
pub fn without_subject(label: &str) -> &str {
    label.split_once(':').map_or(label, |(_, marker)| marker)
}

/// The column of `marker` among capture `labels`, their subject prefixes ignored.
///
/// ```
/// let labels = ["Ann:LASI".to_owned(), "Ann:RASI".to_owned()];
/// assert_eq!(mmm_fit::marker_set::label_column(&labels, "RASI"), Some(1));
/// ```
pub fn label_column(labels: &[String], marker: &str) -> Option<usize> {
    labels.iter().position(|l| without_subject(l) == marker)
}

/// Labels are compared trimmed and ignoring ASCII case.
fn same_label(a: &str, b: &str) -> bool {
    a.trim().eq_ignore_ascii_case(b.trim())
}

/// `"A+B"` is midway between A and B, `"@NODE:x,y,z"` a point on a node (normalised mm),
/// anything else a model marker.
fn parse_target(s: &str) -> Target {
    if let Some((node, offset)) = s.strip_prefix('@').and_then(|r| r.split_once(':')) {
        let mut v = offset.split(',').map(|c| c.parse::<f64>().unwrap_or(0.0));
        let mut next = || v.next().unwrap_or(0.0);
        return Target::Segment {
            node: node.to_owned(),
            offset_mm: [next(), next(), next()],
        };
    }
    match s.split_once('+') {
        Some((a, b)) => Target::Between(a.to_owned(), b.to_owned()),
        None => Target::ModelMarker(s.to_owned()),
    }
}

/// FK of the model at the zero pose (root at the origin, all joints 0).
fn zero_pose(model: &KinematicTree) -> mmm::FkWorkspace {
    let mut ws = model.workspace();
    let q = vec![0.0; model.dof_count()];
    model.forward(&ModelPose::new([0.0; 3], [0.0; 3]), &q, &mut ws);
    ws
}

/// A world point in the frame of `node`.
fn local_offset(ws: &mmm::FkWorkspace, node: usize, world: &Point3<f64>) -> Vector3<f64> {
    let tf = ws.node_world(node);
    tf.rotation.matrix().transpose() * (world.coords - tf.translation.vector)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlSet {
    name: Option<String>,
    #[serde(default)]
    marker: Vec<TomlMarker>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlMarker {
    label: String,
    model: Option<String>,
    between: Option<[String; 2]>,
    segment: Option<String>,
    offset_mm: Option<[f64; 3]>,
    weight: Option<f64>,
    slide: Option<String>,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn builtin_sets_resolve_on_the_reference_model() {
        let model = mmm::model::reference_model();
        for name in BUILTIN_SETS {
            let set = MarkerSet::builtin(name).unwrap();
            for i in 0..set.markers.len() {
                set.attach(i, &model).unwrap();
            }
        }
        assert_eq!(
            MarkerSet::builtin("plug-in-gait-lower")
                .unwrap()
                .markers
                .len(),
            17
        );
    }

    /// The Plug-in Gait pelvis offsets are Davis's hip-joint centre at the nominal 1.70 m adult
    /// (see [`PIG_LOWER`]), to within the table's rounding.
    #[test]
    fn pig_pelvis_follows_the_davis_hip_centre() {
        let height_mm = 1700.0;
        let (theta, beta, marker_radius_mm) = (0.5f64, 0.314f64, 7.0);
        let davis = |leg_mm: f64| {
            let c = 0.115 * leg_mm - 15.3;
            let asis_trochanter = 0.1288 * leg_mm - 48.56 + marker_radius_mm;
            let forward = asis_trochanter * beta.cos() - c * theta.cos() * beta.sin();
            let up = c * theta.cos() * beta.cos() + asis_trochanter * beta.sin();
            (forward, up)
        };
        let mut leg_mm = 900.0;
        for _ in 0..60 {
            leg_mm = (0.530 - 0.039) * height_mm + davis(leg_mm).1;
        }
        let (forward, up) = davis(leg_mm);
        assert!((leg_mm - 936.0).abs() < 0.5, "{leg_mm}");
        let set = MarkerSet::builtin("plug-in-gait").unwrap();
        let offset = |label: &str| match &set.markers[set.find(label).unwrap()].target {
            Target::Segment { offset_mm, .. } => *offset_mm,
            other => panic!("{other:?}"),
        };
        for label in ["LASI", "RASI"] {
            let o = offset(label);
            assert!(
                (o[1] - forward * 1000.0 / height_mm).abs() <= 0.5,
                "{label} {o:?}"
            );
            assert!(
                (o[2] - up * 1000.0 / height_mm).abs() <= 0.5,
                "{label} {o:?}"
            );
        }
        for label in ["LPSI", "RPSI", "SACR"] {
            let o = offset(label);
            assert_eq!(
                (o[1], o[2]),
                (offset("LASI")[1] - 106.0, offset("LASI")[2]),
                "{label}"
            );
        }
    }

    /// Issue 19.9: offsets and weights that overflow the fit are errors naming the entry.
    #[test]
    fn non_finite_or_huge_offsets_and_weights_are_errors() {
        for (entry, needle) in [
            ("segment='root_joint'\noffset_mm=[nan,0,0]", "offset_mm"),
            ("segment='root_joint'\noffset_mm=[0,1e300,0]", "offset_mm"),
            ("segment='root_joint'\noffset_mm=[0,0,-inf]", "offset_mm"),
            ("model='RASI'\nweight=1e308", "weight"),
            ("model='RASI'\nweight=nan", "weight"),
            ("model='RASI'\nweight=inf", "weight"),
        ] {
            let text =
                format!("[[marker]]\nlabel='B'\nmodel='LASI'\n[[marker]]\nlabel='A'\n{entry}\n");
            let e = MarkerSet::from_toml(&text, "x").expect_err(entry);
            assert!(e.starts_with("marker 2 (`A`)") && e.contains(needle), "{e}");
        }
        let ok =
            "[[marker]]\nlabel='A'\nsegment='root_joint'\noffset_mm=[-9999,0,1]\nweight=1000\n";
        assert!(MarkerSet::from_toml(ok, "x").is_ok());
    }

    #[test]
    fn odd_toml_does_not_panic() {
        for text in [
            "[[marker]]\nlabel='A'\nbetween=['LASI','NOPE']\n",
            "[[marker]]\nlabel='A'\nsegment='root_joint'\noffset_mm=[1e308,-1e308,nan]\n",
            "[[marker]]\nlabel=''\nmodel=''\n",
            "\u{0}\u{ff}[[",
        ] {
            crate::fuzz::marker_set_target(text.as_bytes());
        }
    }

    #[test]
    fn shipped_marker_set_files_resolve() {
        let model = mmm::model::reference_model();
        for (text, count) in [
            (include_str!("../marker_sets/opensim-rajagopal.toml"), 41),
            (
                include_str!("../marker_sets/opensim-gait10dof18musc.toml"),
                31,
            ),
            (include_str!("../marker_sets/opensim-gait2392.toml"), 49),
        ] {
            let set = MarkerSet::from_toml(text, "x").unwrap();
            assert_eq!(set.markers.len(), count);
            for i in 0..count {
                set.attach(i, &model).unwrap();
            }
        }
    }

    /// Each BVH rig's joint names, and OpenSim's TRC labels, choose their own set by label match.
    #[test]
    fn bvh_rigs_and_opensim_trcs_choose_their_set() {
        let limbs = [
            "LeftUpLeg",
            "LeftLeg",
            "LeftFoot",
            "LeftArm",
            "LeftForeArm",
            "LeftHand",
        ];
        let with = |extra: &[&'static str]| -> Vec<&'static str> {
            let right = limbs.map(|l| l.replacen("Left", "Right", 1).leak() as &str);
            limbs.iter().chain(&right).chain(extra).copied().collect()
        };
        let cmu = with(&[
            "Hips",
            "LHipJoint",
            "LowerBack",
            "Spine",
            "Spine1",
            "Neck",
            "Neck1",
        ]);
        let cmu = [
            &cmu[..],
            &["Head", "Head_End", "LeftToeBase", "LeftShoulder"],
        ]
        .concat();
        assert_eq!(MarkerSet::best_builtin(cmu.iter().copied()).name, "cmu-bvh");
        let mixamo = with(&["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"]);
        let mixamo = [&mixamo[..], &["HeadTop_End", "LeftToeBase", "RightToeBase"]].concat();
        assert_eq!(
            MarkerSet::best_builtin(mixamo.iter().copied()).name,
            "mixamo"
        );
        let prefixed: Vec<String> = mixamo.iter().map(|l| format!("mixamorig:{l}")).collect();
        let best = MarkerSet::best_builtin(prefixed.iter().map(String::as_str));
        assert_eq!(
            (
                best.name.as_str(),
                best.matches(prefixed.iter().map(String::as_str))
            ),
            ("mixamo", prefixed.len())
        );
        let lafan = with(&["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"]);
        let lafan = [&lafan[..], &["LeftToe", "RightToe", "LeftShoulder"]].concat();
        assert_eq!(
            MarkerSet::best_builtin(lafan.iter().copied()).name,
            "lafan1"
        );
        let gait = [
            "R.ASIS", "L.ASIS", "V.Sacral", "R.Heel", "R.Elbow", "R.Temple",
        ];
        assert_eq!(MarkerSet::best_builtin(gait).name, "opensim-gait2392");
        let rajagopal = [
            "R.ASIS", "L.ASIS", "R.PSIS", "S2", "R.TH1", "R.SH1", "R.MT5",
        ];
        assert_eq!(MarkerSet::best_builtin(rajagopal).name, "opensim-rajagopal");
        let hips = MarkerSet::builtin("cmu-bvh").unwrap();
        assert_eq!(hips.markers[hips.find("LHipJoint").unwrap()].weight, 0.0);
        assert_eq!(hips.markers[hips.find("LeftLeg").unwrap()].weight, 1.0);
    }

    #[test]
    fn between_is_the_midpoint_in_the_zero_pose() {
        let model = mmm::model::reference_model();
        let set = MarkerSet::builtin("cmu").unwrap();
        let toe = set.attach(set.find("LTOE").unwrap(), &model).unwrap();
        let mut points = model.points().to_vec();
        points.push(AttachedPoint {
            name: "X".into(),
            ..toe
        });
        let tree = KinematicTree::new(model.nodes().to_vec(), points).unwrap();
        let ws = zero_pose(&tree);
        let p = |n: &str| ws.point_world_mm(tree.point_index(n).unwrap());
        let mid = (p("LMT1").coords + p("LMT5").coords) / 2.0;
        assert!((p("X").coords - mid).norm() < 1e-9);
    }

    #[test]
    fn labels_match_without_prefix_and_case() {
        let set = MarkerSet::builtin("kit").unwrap();
        assert!(set.find("Subject01:lasi").is_some());
        assert!(set.find("LTIB").is_none());
        let pig = ["LASI", "RASI", "LTIB", "RTIB", "LELB", "SACR"];
        assert_eq!(MarkerSet::best_builtin(pig).name, "plug-in-gait");
    }

    #[test]
    fn toml_errors_say_what_is_wrong() {
        let e = MarkerSet::from_toml("[[marker]]\nlabel = 'A'\n", "x").unwrap_err();
        assert!(e.contains("exactly one"), "{e}");
        let e = MarkerSet::from_toml("[[marker]]\nlabel = 'A'\nmodel = 'B'\nweight = -1\n", "x")
            .unwrap_err();
        assert!(e.contains("weight"), "{e}");
        let e = MarkerSet::from_toml("[[marker]\n", "x").unwrap_err();
        assert!(e.contains("line 1"), "{e}");
        assert!(MarkerSet::from_toml("name = 'x'\n", "x").is_err());
        let set = MarkerSet::from_toml(
            "[[marker]]\nlabel='T'\nsegment='LKsegment_joint'\noffset_mm=[1,2,3]\n",
            "x",
        )
        .unwrap();
        let model = mmm::model::reference_model();
        assert_eq!(
            set.attach(0, &model).unwrap().offset_mm,
            Vector3::new(1.0, 2.0, 3.0)
        );
        assert_eq!(set.markers[0].slide, None);
        let e = MarkerSet::from_toml("[[marker]]\nlabel='T'\nmodel='LTHI'\nslide='w'\n", "x")
            .unwrap_err();
        assert!(e.contains("slide") && e.contains("`T`"), "{e}");
        let set = MarkerSet::from_toml(
            "[[marker]]\nlabel='T'\nmodel='LTHI'\nslide='Z'\nweight=0\n",
            "x",
        )
        .unwrap();
        assert_eq!(set.markers[0].slide, Some(SlideAxis::Z));
        assert_eq!(set.markers[0].weight, 0.0);
        let bad = MarkerSet::from_toml("[[marker]]\nlabel='T'\nmodel='NOPE'\n", "x").unwrap();
        assert!(matches!(
            bad.attach(0, &model),
            Err(FitError::UnknownTarget { .. })
        ));
    }
}
