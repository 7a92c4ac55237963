//! Foot contacts in the retargeting: detected on the human motion, then pinned on the robot.
//!
//! A foot in contact is pinned from the frame after its contact starts: its sole point keeps the
//! world position it had then horizontally and stays on the floor plane vertically (z = 0 with
//! `--ground per-contact`; the height of the motion's first contact otherwise, which `lowest`
//! then shifts to z = 0). The per-frame problem works in the robot base frame while pins are world
//! points; the base pose of each frame is known, and four more parameters — a world offset of
//! the base and a turn about the vertical, carried from frame to frame — let the solver move the
//! base so that a standing foot stays put while the leg still matches the human's (the human
//! root path, scaled by the arm ratio, and the legs, scaled by the leg ratio, do not agree about
//! step length; human and robot hips are not equally wide, so in double support the pelvis must
//! turn differently).

use nalgebra::Point3;

use mmm::kinematics::ModelPose;
use mmm::JointTrajectory;

use super::setup::Retargeter;
use super::{human_frame, human_root};
use crate::contact::{self, FootContact, FootContacts, GroundMode};
use crate::profile::RootMode;
use crate::robot_motion::RobotMotion;

/// The largest change of the base offset from one frame to the next, mm (per axis): pins move
/// the base by the mismatch of human and robot step lengths, a few mm per frame; the box keeps a
/// bad frame from throwing the base away.
pub(super) const OFFSET_STEP_MM: f64 = 20.0;

/// Weight of the pull of the base offset towards the previous frame's, per mm²: weak beside the
/// pins, so that the pins decide where the base goes, and the offset is held between contacts.
pub(super) const OFFSET_PRIOR_WEIGHT: f64 = 1e-9;

/// The largest change of the base's turn about the vertical from one frame to the next, rad.
pub(super) const TURN_STEP_RAD: f64 = 0.02;

/// Weight of the pull of the base's turn towards the previous frame's, per rad²: the offset's
/// weight at a lever of 500 mm (a foot's distance from the base).
pub(super) const TURN_PRIOR_WEIGHT: f64 = OFFSET_PRIOR_WEIGHT * 500.0 * 500.0;

impl Retargeter {
    /// The warning for a motion whose feet cannot be pinned (kind `data_dropped`: the contacts
    /// are left out of the motion and its report): a robot with a floating base standing above
    /// the floor (`base_height_m` > 0) whose profile has no foot TCP (below 15 % of the body
    /// height), or a motion in which no foot is ever in contact. A robot whose base rests on the
    /// floor (`base_height_m = 0`, ARMAR-III's platform) has no feet to pin and gets none.
    pub fn contact_warning(&self, result: &RobotMotion) -> Option<mmm::Warning> {
        let legged = self.profile.root == RootMode::Floating
            && self.profile.base_height_m.is_some_and(|h| h > 0.0);
        let message = match &result.contacts {
            _ if !legged => return None,
            None => "the profile has no foot TCP: foot contacts not detected, feet not pinned",
            Some(c) if !(0..result.frames()).any(|f| c.any(f)) => {
                "no foot ever stands still on the floor (a treadmill, or a frame moving with the \
                 subject?): foot contacts not detected, feet not pinned"
            }
            Some(_) => return None,
        };
        Some(mmm::Warning::new(
            mmm::WarningKind::DataDropped,
            message.to_owned(),
        ))
    }

    /// The foot contacts of the human motion, on the robot's sole points; `None` when the robot
    /// has no floating base or the profile no foot TCP (see `ground.rs`).
    pub fn detect_contacts(&self, motion: &JointTrajectory) -> Option<FootContacts> {
        let grounding = self.grounding.as_ref()?;
        let columns = self.human_columns(motion);
        let mut human_q = vec![0.0; self.human.dof_count()];
        let mut ws = self.human.workspace();
        let feet: Vec<(&str, usize, usize)> = grounding.feet().collect();
        let mut tracks: Vec<Vec<Point3<f64>>> = vec![Vec::new(); feet.len()];
        for f in 0..motion.frames() {
            human_frame(&columns, motion.frame(f), &mut human_q);
            self.human
                .forward_points(&human_root(motion, f), &human_q, &mut ws);
            for (track, (_, human_sole, _)) in tracks.iter_mut().zip(&feet) {
                track.push(ws.point_world_mm(*human_sole));
            }
        }
        let floor_mm = human_floor_mm(&tracks, &motion.timesteps_s);
        let feet = feet
            .iter()
            .zip(&tracks)
            .map(|((name, _, robot_sole), track)| {
                let heights: Vec<f64> = track
                    .iter()
                    .zip(&floor_mm)
                    .map(|(p, floor)| p.z - floor)
                    .collect();
                let speeds = contact::horizontal_speeds(track, &motion.timesteps_s);
                FootContact {
                    name: (*name).to_owned(),
                    sole_point: *robot_sole,
                    stance: contact::detect(
                        &heights,
                        &speeds,
                        &motion.timesteps_s,
                        &self.contact_thresholds,
                    ),
                }
            })
            .collect();
        Some(FootContacts { feet })
    }
}

/// How far around a frame the human's floor height is taken from, s: within it a walking or
/// standing subject has a foot on the floor (walking, at least one foot always stands).
const FLOOR_HALF_WINDOW_S: f64 = 0.5;

/// The human's floor height at each frame, mm: the 5th percentile of the lowest sole per frame
/// within [`FLOOR_HALF_WINDOW_S`] of it (robust to a few frames of marker noise). A local floor
/// rather than one height for the motion, because fitted captures drift: the CMU walk's
/// standing ankles sink 30 mm over its 3 m, so one floor put the first steps' soles above the
/// contact threshold.
fn human_floor_mm(tracks: &[Vec<Point3<f64>>], timesteps_s: &[f64]) -> Vec<f64> {
    let frames = tracks.iter().map(Vec::len).min().unwrap_or(0);
    let lowest: Vec<f64> = (0..frames)
        .map(|f| tracks.iter().map(|t| t[f].z).fold(f64::INFINITY, f64::min))
        .collect();
    let (mut first, mut end) = (0, 0);
    let mut window = Vec::new();
    (0..frames)
        .map(|f| {
            let t = timesteps_s[f];
            while timesteps_s[first] < t - FLOOR_HALF_WINDOW_S {
                first += 1;
            }
            while end < frames && timesteps_s[end] <= t + FLOOR_HALF_WINDOW_S {
                end += 1;
            }
            window.clear();
            window.extend(lowest[first..end].iter().copied().filter(|z| z.is_finite()));
            if window.is_empty() {
                0.0
            } else {
                mmm::stats::quantile(&window, 0.05)
            }
        })
        .collect()
}

/// The pins of one retargeting as it goes through the frames.
pub(super) struct Pins {
    /// Per foot, the world point (mm) it is pinned to while its contact lasts.
    pub(super) points: Vec<Option<Point3<f64>>>,
    /// The floor plane the pins hold the feet on, mm; set by the first contact unless the mode
    /// fixes it at 0.
    pub(super) plane_z_mm: Option<f64>,
}

impl Pins {
    pub(super) fn new(feet: usize, ground: GroundMode) -> Pins {
        Pins {
            points: vec![None; feet],
            plane_z_mm: (ground == GroundMode::PerContact).then_some(0.0),
        }
    }

    /// Drops the pins of feet not in contact at frame `f`.
    pub(super) fn release(&mut self, contacts: &FootContacts, f: usize) {
        for (pin, foot) in self.points.iter_mut().zip(&contacts.feet) {
            if !foot.stance[f] {
                *pin = None;
            }
        }
    }

    /// The pinned feet: robot sole point and world pin.
    pub(super) fn active(&self, contacts: &FootContacts) -> Vec<(usize, Point3<f64>)> {
        self.points
            .iter()
            .zip(&contacts.feet)
            .filter_map(|(pin, foot)| pin.map(|p| (foot.sole_point, p)))
            .collect()
    }

    /// Is any foot pinned.
    pub(super) fn any(&self) -> bool {
        self.points.iter().any(Option::is_some)
    }

    /// Pins every foot in contact at frame `f` that has no pin yet where its sole is in `soles`
    /// (world, mm, per foot), on the floor plane.
    pub(super) fn catch(&mut self, contacts: &FootContacts, f: usize, soles: &[Point3<f64>]) {
        for ((pin, foot), sole) in self.points.iter_mut().zip(&contacts.feet).zip(soles) {
            if foot.stance[f] && pin.is_none() {
                let z = *self.plane_z_mm.get_or_insert(sole.z);
                *pin = Some(Point3::new(sole.x, sole.y, z));
            }
        }
    }
}

/// The world sole points of every foot for the base pose `base` and joints `q`.
pub(super) fn soles_world(
    rt: &Retargeter,
    contacts: &FootContacts,
    base: &ModelPose,
    q: &[f64],
    ws: &mut mmm::kinematics::FkWorkspace,
) -> Vec<Point3<f64>> {
    rt.robot.tree().forward_points(base, q, ws);
    contacts
        .feet
        .iter()
        .map(|foot| ws.point_world_mm(foot.sole_point))
        .collect()
}

/// The vertical shift (mm) that puts the lowest sole of the feet in contact at frame `f` on the
/// floor, or `None` when no foot is.
pub(super) fn stance_lift_mm(
    contacts: &FootContacts,
    f: usize,
    soles: &[Point3<f64>],
) -> Option<f64> {
    let lowest = contacts
        .feet
        .iter()
        .zip(soles)
        .filter(|(foot, _)| foot.stance[f])
        .map(|(_, p)| p.z)
        .fold(f64::INFINITY, f64::min);
    lowest.is_finite().then_some(-lowest)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a floor that sinks 30 mm over the motion (as the fitted CMU walk's does), the local
    /// floor follows it: a standing sole is at 0 mm above it at the start and at the end.
    #[test]
    fn the_floor_is_local_to_each_frame() {
        let timesteps_s: Vec<f64> = (0..300).map(|f| f as f64 / 100.0).collect();
        let floor = |f: usize| -30.0 * f as f64 / 299.0;
        // One foot stands while the other swings 100 mm high, alternating every 0.5 s.
        let foot = |phase: usize| -> Vec<Point3<f64>> {
            (0..300)
                .map(|f| {
                    let up = if (f / 50) % 2 == phase { 100.0 } else { 0.0 };
                    Point3::new(0.0, 0.0, floor(f) + up)
                })
                .collect()
        };
        let local = human_floor_mm(&[foot(0), foot(1)], &timesteps_s);
        for f in [0, 150, 299] {
            assert!((local[f] - floor(f)).abs() < 6.0, "frame {f}: {}", local[f]);
        }
    }
}
