//! The scenes `mmm view` shows: the motions of a file (each robot motion as its robot's links, each
//! human or model motion as its skeleton, and every motion's recorded markers), or a capture's
//! subjects as marker tracks. Only the frames a page shows are kept ([`super::page_stride`]); what
//! was left out or could not be drawn comes back as notes and warnings.

use std::path::Path;

use mmm::{Motion, Warning, WarningKind};
use mmm_converters::Capture;

use super::{capture_marker_track, decimation_note, marker_track, skeleton_track, Scene, Track};

/// A scene and what making it found.
#[derive(Debug, Default)]
pub struct Made {
    /// The page's scene.
    pub scene: Scene,
    /// Motions drawn without their skeleton (no model), a guessed height, held link samples.
    pub warnings: Vec<Warning>,
    /// Tracks thinned to fit a page.
    pub notes: Vec<String>,
}

impl Made {
    fn titled(title: &str) -> Made {
        let scene = Scene {
            title: title.to_string(),
            ..Scene::default()
        };
        Made {
            scene,
            ..Made::default()
        }
    }

    fn note_decimation(&mut self, track: &Track, frames: usize) {
        self.notes.extend(decimation_note(track, frames));
    }
}

/// The scene of `motions` (model files they name are looked for as written, then in `base_dir`;
/// `height_m` overrides a human subject's height). A robot that cannot be loaded is an error; a
/// motion without a model is drawn without its skeleton, with a warning.
pub fn motions(
    motions: &[&Motion],
    title: &str,
    base_dir: Option<&Path>,
    height_m: Option<f64>,
) -> Result<Made, mmm_robots::LoadError> {
    let mut made = Made::titled(title);
    for motion in motions {
        if let Some(robot) = mmm_robots::robot_of_motion(motion, base_dir)? {
            let (links, warnings) = mmm_robots::LinkTrajectories::of(&robot.robot, motion);
            made.warnings.extend(warnings);
            let track = crate::robot::page_track(motion, &links);
            let all = track.times_s.len();
            let track = track.for_page();
            made.note_decimation(&track, all);
            made.scene.robots.push(track);
        } else if motion.kinematic_sensors().next().is_some() {
            match mmm_robots::motion_model(motion, base_dir, height_m) {
                Ok((tree, warning)) => {
                    made.warnings.extend(warning);
                    let (track, frames) = skeleton_track(motion, &tree);
                    made.note_decimation(&track, frames);
                    made.scene.skeletons.push(track);
                }
                Err(e) => made.warnings.push(Warning::new(
                    WarningKind::DataDropped,
                    format!("motion '{}': no skeleton: {e}", motion.name),
                )),
            }
        }
        if let Some(markers) = motion.markers() {
            let track = marker_track(&motion.name, markers);
            made.note_decimation(&track, markers.frames());
            made.scene.markers.push(track);
        }
    }
    Ok(made)
}

/// The scene of a capture: one marker track per subject (`Subject:` prefix), or only the subject
/// at `subject` (an index into [`mmm_converters::MarkerMotion::subject_groups`]).
pub fn capture(capture: &Capture, title: &str, subject: Option<usize>) -> Made {
    let mut made = Made::titled(title);
    made.warnings.extend(capture.warnings.iter().cloned());
    let groups = capture.markers.subject_groups();
    for (k, (name, points)) in groups.iter().enumerate() {
        if subject.is_some_and(|s| s != k) {
            continue;
        }
        let track = capture_marker_track(name, &capture.markers, points);
        made.note_decimation(&track, capture.markers.frames);
        made.scene.markers.push(track);
    }
    made
}
