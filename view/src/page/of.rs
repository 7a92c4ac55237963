//! The scenes `mmm view` shows: the motions of a file (each robot motion as its robot's links, each
//! human or model motion as its skeleton, and every motion's recorded markers), or a capture's
//! subjects as marker tracks. Only the frames a page shows are kept ([`super::page_stride`]); what
//! was left out or could not be drawn comes back as notes and warnings.

use std::path::Path;

use mmm::{Motion, Warning, WarningKind};
use mmm_converters::Capture;

use super::{
    capture_marker_track, decimation_note, marker_track, skeleton_track, MotionEntry, PageEvent,
    Scene, Track,
};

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
    /// An empty scene titled `title`, to add motions and captures to.
    pub fn titled(title: &str) -> Made {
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

    /// A new legend entry; its index for the motion's tracks.
    fn add_motion(&mut self, name: &str, kind: &str) -> usize {
        self.scene.motions.push(MotionEntry {
            name: name.to_string(),
            kind: kind.to_string(),
        });
        self.scene.motions.len() - 1
    }

    fn add_events(&mut self, events: &[mmm::events::Event]) {
        self.scene.events.extend(events.iter().map(|e| PageEvent {
            time_s: e.time_s,
            label: e.label.clone(),
            context: e.context.clone(),
        }));
        self.scene
            .events
            .sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    }
}

/// `motions` added to the scene, each its own legend entry (model files they name are looked for
/// as written, then in `base_dir`; `height_m` overrides a human subject's height). A robot that
/// cannot be loaded is an error; a motion without a model is drawn without its skeleton, with a
/// warning.
pub fn motions(
    made: &mut Made,
    motions: &[&Motion],
    base_dir: Option<&Path>,
    height_m: Option<f64>,
) -> Result<(), mmm_robots::LoadError> {
    for motion in motions {
        let robot = mmm_robots::robot_of_motion(motion, base_dir)?;
        let kind = match (&robot, motion.kind()) {
            (Some(_), _) => "robot",
            (None, mmm::MotionKind::Human) => "human",
            (None, _) => "object",
        };
        let index = made.add_motion(&motion.name, kind);
        if let Some(events) = motion.events() {
            made.add_events(&events.events);
        }
        if let Some(robot) = robot {
            let (links, warnings) = mmm_robots::LinkTrajectories::of(&robot.robot, motion);
            made.warnings.extend(warnings);
            let shapes = robot_shapes(made, motion, &robot, base_dir);
            let mut track = crate::robot::page_track(motion, &links, &shapes);
            track.motion = index;
            let all = track.times_s.len();
            let track = track.for_page();
            made.note_decimation(&track, all);
            made.scene.robots.push(track);
        } else if motion.kinematic_sensors().next().is_some() {
            match mmm_robots::motion_model(motion, base_dir, height_m) {
                Ok((tree, warning)) => {
                    made.warnings.extend(warning);
                    let (mut track, frames) = skeleton_track(motion, &tree);
                    track.motion = index;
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
            let mut track = marker_track(&motion.name, markers);
            track.motion = index;
            made.note_decimation(&track, markers.frames());
            made.scene.markers.push(track);
        }
    }
    Ok(())
}

/// A capture added to the scene: one marker track (and legend entry) per subject (`Subject:`
/// prefix), or only the subject at `subject` (an index into
/// [`mmm_converters::MarkerMotion::subject_groups`]); its events on the time slider.
pub fn capture(made: &mut Made, capture: &Capture, subject: Option<usize>) {
    made.warnings.extend(capture.warnings.iter().cloned());
    // In the page's time base (the capture's first stored frame at 0 s), all subjects'.
    if let Some(events) = capture.markers.event_sensor(None) {
        made.add_events(&events.events);
    }
    let groups = capture.markers.subject_groups();
    for (k, (name, points)) in groups.iter().enumerate() {
        if subject.is_some_and(|s| s != k) {
            continue;
        }
        let mut track = capture_marker_track(name, &capture.markers, points);
        track.motion = made.add_motion(name, "markers");
        made.note_decimation(&track, capture.markers.frames);
        made.scene.markers.push(track);
    }
}

/// The shapes of a robot motion's model: URDF visuals, the geoms of an MJCF file (found on disk
/// or shipped) or the visualisation primitives of a Simox file found on disk; meshes read from
/// beside the model file (a shipped robot has none: sticks and primitives). What could not be
/// drawn becomes one note.
fn robot_shapes(
    made: &mut Made,
    motion: &Motion,
    robot: &mmm_robots::MotionRobot,
    base_dir: Option<&Path>,
) -> Vec<crate::geometry::LinkShape> {
    let model = motion.model.as_ref();
    let shipped = model.and_then(|m| mmm_robots::models::shipped_by_file_name(&m.path));
    let file = model
        .filter(|_| shipped.is_none())
        .and_then(|m| mmm::model::find_model_file(m, base_dir));
    let dir = file.as_deref().and_then(Path::parent);
    // A shipped MJCF robot's geoms come from its compiled-in file (its meshes are not shipped).
    let shipped_mjcf = shipped.and_then(|s| s.mjcf_model(mmm_robots::MimicMode::Enforce));
    let shapes = match (&robot.urdf, &file, shipped_mjcf) {
        (Some(urdf), _, _) => crate::geometry::of_urdf(urdf, dir),
        (None, _, Some(Ok(model))) => crate::geometry::of_mjcf(&model.geoms, None),
        (None, Some(path), None) if mmm_robots::mjcf::is_mjcf_file(path) => {
            match mmm_robots::mjcf::read_file(path, mmm_robots::MimicMode::Enforce) {
                Ok(model) => crate::geometry::of_mjcf(&model.geoms, dir),
                Err(_) => crate::geometry::Shapes::default(),
            }
        }
        (None, Some(path), None) => match mmm::model::simox::read_file(path) {
            Ok(model) => crate::geometry::of_simox(&model),
            Err(_) => crate::geometry::Shapes::default(),
        },
        _ => crate::geometry::Shapes::default(),
    };
    if shipped.is_none() {
        if let Some(first) = shapes.notes.first() {
            let more = shapes.notes.len() - 1;
            let more = if more > 0 {
                format!(" (and {more} more)")
            } else {
                String::new()
            };
            made.notes.push(format!("'{}': {first}{more}", motion.name));
        }
    }
    shapes.shapes
}
