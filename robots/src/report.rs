//! The retarget report (`mmm retarget --report REPORT.json`), beside the fit report: limit and
//! velocity violations, hand (TCP) position errors and the joint-similarity term over the frames,
//! foot contact (skate, penetration, float, share of contact frames), the solve speed, and
//! per-frame curves for plotting. Means and the 95th percentile are
//! [`mmm::stats`]'s (percentile: type 7, linear interpolation); over no frames they are 0.

use serde::ser::{Serialize, SerializeMap, Serializer};

use nalgebra::Point3;

use mmm::kinematics::ModelPose;

use crate::contact::{horizontal_distance, ContactQuality, FootContacts};
use crate::robot_motion::{count_limit_violations, count_velocity_violations, RobotMotion};
use crate::Robot;

/// What `--report` writes (field names are the JSON keys, in this order).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RetargetReport {
    /// The robot's name.
    pub robot: String,
    /// Frames retargeted.
    pub frames: usize,
    /// The robot's degrees of freedom.
    pub dofs: usize,
    /// Frame·joint pairs outside the joint limits.
    pub limit_violations: usize,
    /// Frame·joint pairs whose speed exceeds the joint's velocity limit.
    pub velocity_limit_violations: usize,
    /// Mean over frames and TCPs of the hand position error, mm.
    pub tcp_error_mm_mean: f64,
    /// 95th percentile of the hand position error, mm.
    pub tcp_error_mm_p95: f64,
    /// Mean of the per-frame joint-angle similarity term.
    pub joint_term_mean: f64,
    /// Mean horizontal speed of a foot sole in contact, mm/s (contacts detected on the human;
    /// absent without feet or a floating base, as the three below).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub foot_skate_mm_per_s: Option<f64>,
    /// Deepest foot sole below the floor (z = 0) over all frames, mm (0: none below).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground_penetration_mm_max: Option<f64>,
    /// Highest foot sole in contact above the floor, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub float_mm_max: Option<f64>,
    /// Share of foot·frames in contact, 0–1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_share: Option<f64>,
    /// Frames solved per second of wall-clock time.
    pub frames_per_second: f64,
    /// Per-frame curves: `time_s`, then `{tcp}_error_mm` for each TCP.
    pub per_frame: PerFrame,
}

/// Named per-frame curves, serialised as one JSON object in their order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PerFrame(pub Vec<(String, Vec<f64>)>);

impl Serialize for PerFrame {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, values) in &self.0 {
            map.serialize_entry(name, values)?;
        }
        map.end()
    }
}

impl RetargetReport {
    /// The report of `motion`, retargeted onto `robot`.
    pub fn of(robot: &Robot, motion: &RobotMotion) -> RetargetReport {
        let contact = contact_quality(robot, motion);
        RetargetReport {
            robot: robot.name().to_string(),
            frames: motion.frames(),
            dofs: robot.dof_count(),
            limit_violations: count_limit_violations(robot, motion),
            velocity_limit_violations: count_velocity_violations(robot, motion),
            tcp_error_mm_mean: mean(&motion.tcp_error_mm),
            tcp_error_mm_p95: p95(&motion.tcp_error_mm),
            joint_term_mean: mean(&motion.joint_term),
            foot_skate_mm_per_s: contact.map(|c| c.foot_skate_mm_per_s),
            ground_penetration_mm_max: contact.map(|c| c.ground_penetration_mm_max),
            float_mm_max: contact.map(|c| c.float_mm_max),
            contact_share: contact.map(|c| c.contact_share),
            frames_per_second: motion.frames() as f64 / motion.solve_time_s.max(1e-9),
            per_frame: per_frame(motion),
        }
    }
}

/// The contact quality of `motion` (its base and joints, its contacts) on `robot` (the
/// retargeter's robot, which holds the sole points); `None` without contacts or a floating base.
pub fn contact_quality(robot: &Robot, motion: &RobotMotion) -> Option<ContactQuality> {
    let contacts = motion.contacts.as_ref()?;
    let base = motion.base.as_ref()?;
    let tracks = sole_tracks(robot, motion, base, contacts);
    let (mut skate_sum, mut skate_pairs) = (0.0, 0usize);
    let (mut penetration, mut float) = (0.0f64, 0.0f64);
    for (foot, track) in contacts.feet.iter().zip(&tracks) {
        for (f, p) in track.iter().enumerate() {
            penetration = penetration.max(-p.z);
            if !foot.stance[f] {
                continue;
            }
            float = float.max(p.z);
            let dt = f
                .checked_sub(1)
                .filter(|&g| foot.stance[g])
                .map(|g| (g, motion.timesteps_s[f] - motion.timesteps_s[g]));
            if let Some((g, dt)) = dt.filter(|(_, dt)| *dt > 0.0) {
                skate_sum += horizontal_distance(p, &track[g]) / dt;
                skate_pairs += 1;
            }
        }
    }
    Some(ContactQuality {
        foot_skate_mm_per_s: skate_sum / skate_pairs.max(1) as f64,
        ground_penetration_mm_max: penetration,
        float_mm_max: float,
        contact_share: contacts.share(),
    })
}

/// Per foot, its sole point in the world at every frame, mm.
fn sole_tracks(
    robot: &Robot,
    motion: &RobotMotion,
    base: &[ModelPose],
    contacts: &FootContacts,
) -> Vec<Vec<Point3<f64>>> {
    let tree = robot.tree();
    let mut ws = tree.workspace();
    let frames = motion.frames().min(base.len());
    let mut tracks = vec![Vec::with_capacity(frames); contacts.feet.len()];
    for (f, pose) in base.iter().enumerate().take(frames) {
        tree.forward_points(pose, motion.frame(f), &mut ws);
        for (track, foot) in tracks.iter_mut().zip(&contacts.feet) {
            track.push(ws.point_world_mm(foot.sole_point));
        }
    }
    tracks
}

fn per_frame(motion: &RobotMotion) -> PerFrame {
    let mut curves = vec![("time_s".to_string(), motion.timesteps_s.clone())];
    let tcps = motion.tcp_names.len();
    for (i, name) in motion.tcp_names.iter().enumerate() {
        let errors = (0..motion.frames())
            .map(|f| motion.tcp_error_mm[f * tcps + i])
            .collect();
        curves.push((format!("{name}_error_mm"), errors));
    }
    PerFrame(curves)
}

fn p95(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    mmm::stats::quantile(values, 0.95)
}

fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    mmm::stats::mean(values)
}
