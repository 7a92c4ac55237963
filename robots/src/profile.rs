//! Robot profiles (TOML): how an MMM motion maps onto one robot.
//!
//! ```toml
//! robot = "g1"                 # shipped name or a path; a robot of another name is refused
//! root = "floating"            # "floating": write a ModelPose for the base; "fixed": base at the origin
//! base_height_m = 0.79         # height of the robot base above the floor when standing
//! joint_weight = 1.0           # weight of the joint-angle term
//! tcp_weight = 1.0             # weight of the TCP term
//! position_scale = "auto"      # robot/human size ratio for positions, or a number
//! limb_scaling = true          # scale each anchored pair by its own limb ratio
//! robot_frame = "x_forward"    # robot axes: "x_forward" (URDF) or "mmm" (Simox robots)
//! smooth_weight = 10.0         # --smooth: weight of the jitter (second-difference) term
//! acceleration_limit = 20.0    # --smooth: rad/s² for joints whose file gives none (optional)
//!
//! [[joint]]                    # robot = sign · scale · mmm + offset (rad)
//! mmm = "LSx_joint"
//! robot = "left_shoulder_pitch_joint"
//! sign = -1.0                  # optional: inferred from the joint axes when absent
//!
//! [[tcp]]                      # a hand, foot or other point matched in position
//! name = "left_hand"
//! mmm = "LWy_joint"            # MMM node or marker; offset in its frame, mm
//! robot = "left_wrist_yaw_link"
//! offset_m = [0.0, 0.0, 0.0]   # in the robot link frame (for robots without a hand link)
//! mmm_anchor = "LSx_joint"     # optional: compare positions relative to these points
//! robot_anchor = "left_shoulder_pitch_link"
//! arm = true                   # this pair defines the arm length (normalisation, auto scale)
//! ```
//!
//! MMM joints a profile does not list have no counterpart; robot joints no entry drives are moved
//! only by the TCP term, or stay at 0 when nothing depends on them.

use std::path::Path;

use serde::Deserialize;

use crate::robot::{Robot, RobotSource};

/// Why a profile is not usable.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct ProfileError {
    /// The profile: its path, or `<name>/profile.toml` for a shipped model's.
    pub file: String,
    /// What is wrong: the TOML parser's message, or the value that fails a check.
    pub message: String,
}

/// How the robot base moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum RootMode {
    /// The base follows the human root (scaled position, aligned heading): a `ModelPose` is written.
    #[default]
    Floating,
    /// The base stays at the origin; the human root is mapped onto it.
    Fixed,
}

/// A number or `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Scale {
    /// This robot/human ratio (> 0).
    Value(f64),
    /// Chosen by the retargeter: robot arm length over human arm length (anchored TCP pairs), or
    /// without those `base_height_m` over the human's hip height (1 without `base_height_m`).
    Auto(AutoTag),
}

/// The string `"auto"` of a [`Scale`], as TOML writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutoTag {
    /// `"auto"`.
    Auto,
}

impl Default for Scale {
    fn default() -> Self {
        Scale::Auto(AutoTag::Auto)
    }
}

/// One MMM → robot joint pair: `robot = sign · scale · mmm + offset`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointMap {
    /// The MMM joint (`LSx_joint`).
    pub mmm: String,
    /// The robot joint it drives; at most one entry per robot joint.
    pub robot: String,
    /// +1 or −1; when absent, inferred from the joint axes in the reference pose (the robot at
    /// zero, the MMM model at the angles that explicit-sign pairs with offsets map to zero).
    pub sign: Option<f64>,
    /// rad (or mm for prismatic robot joints).
    #[serde(default)]
    pub offset: f64,
    /// Factor on the MMM angle (default 1).
    #[serde(default = "one")]
    pub scale: f64,
    /// Weight of this pair in the joint-angle term, ≥ 0 (default 1).
    #[serde(default = "one")]
    pub weight: f64,
}

/// One TCP pair.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TcpPair {
    /// The pair's name (`left_hand`), used in reports and errors.
    pub name: String,
    /// MMM node or marker name.
    pub mmm: String,
    /// Offset of the point from the MMM node or marker, in its frame, mm.
    #[serde(default)]
    pub mmm_offset_mm: [f64; 3],
    /// Robot link.
    pub robot: String,
    /// Offset of the point from the robot link, in the link frame, m (for robots without a hand
    /// link).
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// MMM node or marker that positions are compared relative to (a shoulder for a hand);
    /// `None`: compare in the world frame.
    pub mmm_anchor: Option<String>,
    /// Robot link matching [`TcpPair::mmm_anchor`].
    pub robot_anchor: Option<String>,
    /// Weight of this pair in the TCP term, ≥ 0 (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// Whether this pair's anchor→TCP distance is an arm length.
    #[serde(default)]
    pub arm: bool,
}

/// A robot profile.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// The robot the profile is for (shipped name or a path); `None` fits any robot. See
    /// [`Profile::check_robot`].
    pub robot: Option<String>,
    /// How the robot base moves (default floating).
    #[serde(default)]
    pub root: RootMode,
    /// The robot's axes: `"x_forward"` (URDF: +x forward, +y left; default) or `"mmm"` (+x right,
    /// +y forward, as Simox robots).
    pub robot_frame: Option<String>,
    /// Weight of the acceleration (jitter) term of `--smooth`, relative to tracking.
    #[serde(default = "default_smooth")]
    pub smooth_weight: f64,
    /// Acceleration limit (rad/s², mm/s² for prismatic joints) that `--smooth` enforces on joints
    /// whose robot file gives none.
    pub acceleration_limit: Option<f64>,
    /// Base height above the floor when standing, m; used to place a floating base.
    pub base_height_m: Option<f64>,
    /// Weight of the joint-angle term, ≥ 0 (default 1).
    #[serde(default = "one")]
    pub joint_weight: f64,
    /// Weight of the TCP position term, ≥ 0 (default 1).
    #[serde(default = "one")]
    pub tcp_weight: f64,
    /// Weight of the pull towards the previous frame (regularises joints the terms do not see).
    #[serde(default = "default_temporal")]
    pub temporal_weight: f64,
    /// Robot/human size ratio applied to positions (root path, TCP targets); default `"auto"`.
    #[serde(default)]
    pub position_scale: Scale,
    /// Scale each anchored TCP pair by its own limb ratio (robot anchor→TCP over human, in the
    /// reference pose) instead of the global `position_scale`: arms by arm length, legs by leg
    /// length (GMR's non-uniform scaling).
    #[serde(default = "yes")]
    pub limb_scaling: bool,
    /// The `[[joint]]` pairs.
    #[serde(default, rename = "joint")]
    pub joints: Vec<JointMap>,
    /// The `[[tcp]]` pairs.
    #[serde(default, rename = "tcp")]
    pub tcps: Vec<TcpPair>,
}

fn yes() -> bool {
    true
}

fn one() -> f64 {
    1.0
}

fn default_smooth() -> f64 {
    10.0
}

fn default_temporal() -> f64 {
    1e-6
}

impl Profile {
    /// Parses and checks a profile; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Profile, ProfileError> {
        let err = |message: String| ProfileError {
            file: file.to_owned(),
            message,
        };
        let profile: Profile = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let numbers = [
            ("joint_weight", profile.joint_weight),
            ("tcp_weight", profile.tcp_weight),
            ("temporal_weight", profile.temporal_weight),
            ("smooth_weight", profile.smooth_weight),
        ];
        for (name, v) in numbers {
            if !(v.is_finite() && v >= 0.0) {
                return Err(err(format!("{name} = {v} must be finite and ≥ 0")));
            }
        }
        for j in &profile.joints {
            let ok = [j.sign.unwrap_or(1.0), j.offset, j.scale, j.weight]
                .iter()
                .all(|v| v.is_finite())
                && j.weight >= 0.0;
            if !ok {
                return Err(err(format!(
                    "joint {} → {}: sign, offset, scale and weight must be finite (weight ≥ 0)",
                    j.mmm, j.robot
                )));
            }
        }
        for t in &profile.tcps {
            if t.mmm_anchor.is_some() != t.robot_anchor.is_some() {
                return Err(err(format!(
                    "tcp {}: give both mmm_anchor and robot_anchor, or neither",
                    t.name
                )));
            }
        }
        if let Some(h) = profile.base_height_m {
            if !(h.is_finite() && h >= 0.0) {
                return Err(err(format!(
                    "base_height_m = {h} must be a finite height ≥ 0"
                )));
            }
        }
        for t in &profile.tcps {
            let finite = t
                .mmm_offset_mm
                .iter()
                .chain(&t.offset_m)
                .all(|v| v.is_finite());
            if !(finite && t.weight.is_finite() && t.weight >= 0.0) {
                return Err(err(format!(
                    "tcp {}: mmm_offset_mm, offset_m and weight must be finite (weight ≥ 0)",
                    t.name
                )));
            }
        }
        check_duplicate_joints(&profile.joints).map_err(err)?;
        if let Some(a) = profile.acceleration_limit {
            if !(a.is_finite() && a > 0.0) {
                return Err(err(format!("acceleration_limit = {a} must be > 0")));
            }
        }
        if let Scale::Value(v) = profile.position_scale {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(format!("position_scale = {v} must be > 0")));
            }
        }
        Ok(profile)
    }

    /// Whether the profile's `robot = …` names `robot` (its name, its shipped name, or its file,
    /// compared by file stem and case-insensitively); a profile without `robot` fits any robot.
    /// A profile made for another robot maps joints that happen to share names onto the wrong
    /// axes, so callers refuse the pair.
    pub fn check_robot(&self, robot: &Robot) -> Result<(), String> {
        let Some(wanted) = self.robot.as_deref() else {
            return Ok(());
        };
        let stem = |s: &str| {
            let p = Path::new(s.trim());
            p.file_stem()
                .map_or(s.trim().to_owned(), |f| f.to_string_lossy().into_owned())
                .to_ascii_lowercase()
        };
        let mut names = vec![stem(robot.name())];
        match robot.source() {
            RobotSource::File(p) => {
                names.push(stem(&p.to_string_lossy()));
                // A shipped model given by its path (`robots/models/g1_mjcf/g1.xml`) is named
                // by its folder, as when it is given by name.
                if let Some(folder) = p.parent().and_then(Path::file_name) {
                    names.push(stem(&folder.to_string_lossy()));
                }
            }
            RobotSource::Embedded(p) => {
                names.push(stem(&p.to_string_lossy()));
                // Shipped models live in `<name>/…`: the directory is the shipped name.
                if let Some(first) = p.components().next() {
                    names.push(stem(&first.as_os_str().to_string_lossy()));
                }
            }
            RobotSource::BuiltIn(n) => names.push(stem(n)),
        }
        if names.contains(&stem(wanted)) {
            return Ok(());
        }
        Err(format!(
            "the profile is for robot `{wanted}`, not `{}` ({})",
            robot.name(),
            robot.source().model_path()
        ))
    }

    /// Reads a profile file.
    pub fn from_file(path: &std::path::Path) -> Result<Profile, ProfileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ProfileError {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Profile::from_toml(&text, &file)
    }
}

/// No robot joint driven twice, and no pair given twice: one of the two entries would be ignored
/// or fight the other.
fn check_duplicate_joints(joints: &[JointMap]) -> Result<(), String> {
    let mut robot_joints = std::collections::HashSet::new();
    for j in joints {
        if !robot_joints.insert(j.robot.as_str()) {
            return Err(format!(
                "joint {} → {}: robot joint `{}` is already driven by another [[joint]]",
                j.mmm, j.robot, j.robot
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn shipped_profiles_parse() {
        for model in crate::models::SHIPPED {
            let p = model.load_profile().unwrap();
            assert!(!p.joints.is_empty() && !p.tcps.is_empty(), "{}", model.name);
        }
    }

    #[test]
    fn defaults_and_errors_name_the_file() {
        let p = Profile::from_toml(
            "[[tcp]]\nname = \"h\"\nmmm = \"LWy_joint\"\nrobot = \"hand\"\n",
            "p.toml",
        )
        .unwrap();
        assert_eq!(p.root, RootMode::Floating);
        assert_eq!(p.position_scale, Scale::Auto(AutoTag::Auto));
        assert!(p.limb_scaling);
        for (text, needle) in [
            ("joint_weight = -1.0", "joint_weight"),
            ("position_scale = 0.0", "position_scale"),
            ("position_scale = \"big\"", "p.toml"),
            ("[[joint]]\nmmm = \"a\"\nrobot = \"b\"\nsigns = 1", "signs"),
            (
                "[[tcp]]\nname = \"h\"\nmmm = \"a\"\nrobot = \"b\"\nmmm_anchor = \"c\"",
                "robot_anchor",
            ),
            ("root = \"hovering\"", "hovering"),
            ("base_height_m = nan", "base_height_m"),
            ("base_height_m = inf", "base_height_m"),
            ("base_height_m = -0.5", "base_height_m"),
            (
                "[[tcp]]\nname = \"h\"\nmmm = \"a\"\nrobot = \"b\"\noffset_m = [0, nan, 0]",
                "tcp h",
            ),
            (
                "[[joint]]\nmmm = \"a\"\nrobot = \"k\"\n[[joint]]\nmmm = \"b\"\nrobot = \"k\"",
                "`k` is already driven",
            ),
        ] {
            let err = Profile::from_toml(text, "p.toml").unwrap_err().to_string();
            assert!(
                err.starts_with("p.toml") && err.contains(needle),
                "{text}: {err}"
            );
        }
    }

    /// Issue 19.12: a profile names the robot it was made for.
    #[test]
    fn a_profile_for_another_robot_is_refused() {
        let g1 = crate::models::SHIPPED
            .iter()
            .find(|m| m.name == "g1")
            .unwrap();
        let robot = g1.load(crate::urdf::MimicMode::Enforce).unwrap();
        let profile = g1.load_profile().unwrap();
        assert_eq!(profile.check_robot(&robot), Ok(()));
        for other in crate::models::SHIPPED.iter().filter(|m| m.name != "g1") {
            let e = other
                .load_profile()
                .unwrap()
                .check_robot(&robot)
                .unwrap_err();
            assert!(e.contains("not `"), "{e}");
        }
        let anonymous =
            Profile::from_toml("[[tcp]]\nname = \"h\"\nmmm = \"a\"\nrobot = \"b\"\n", "p").unwrap();
        assert_eq!(anonymous.check_robot(&robot), Ok(()));
    }

    /// A shipped model given by its path keeps its shipped name (the folder).
    #[test]
    fn a_shipped_model_given_by_its_path_takes_its_profile() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/g1_mjcf/g1.xml");
        let robot = crate::load_robot(path, crate::urdf::MimicMode::Enforce).unwrap();
        let shipped = crate::models::shipped("g1_mjcf").unwrap();
        assert_eq!(shipped.load_profile().unwrap().check_robot(&robot), Ok(()));
    }
}
