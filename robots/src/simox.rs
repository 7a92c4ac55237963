//! Simox robot XML (ARMAR-III and other KIT robots) through `mmm`'s model loader, plus the joints'
//! `<MaxVelocity>`, which that loader does not keep.

use std::collections::HashMap;
use std::path::Path;

use quick_xml::events::Event;

use crate::robot::{Robot, RobotSource};

/// Why a Simox robot could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimoxRobotError {
    /// The model loader rejected the file or one of its includes.
    #[error(transparent)]
    Model(#[from] mmm::model::simox::SimoxError),
    /// A model file could not be read a second time, for its `<MaxVelocity>` values.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file (the main file or an include).
        file: String,
        /// Why it could not be read.
        source: std::io::Error,
    },
}

type ReadFn<'a> = dyn Fn(&Path) -> std::io::Result<String> + 'a;

/// Loads a Simox robot file (following `ChildFromRobot` includes) from disk.
pub fn load_file(path: impl AsRef<Path>) -> Result<Robot, SimoxRobotError> {
    let path = path.as_ref();
    let read = |p: &Path| mmm::file::read_regular_text(p, mmm::file::MAX_MODEL_BYTES);
    load_with(path, &read, RobotSource::File(path.to_path_buf()))
}

/// Loads a Simox robot whose files are read through `read` (embedded models).
pub(crate) fn load_with(
    path: &Path,
    read: &ReadFn<'_>,
    source: RobotSource,
) -> Result<Robot, SimoxRobotError> {
    let tree = mmm::model::simox::load_file_with(path, read)?;
    let mut velocity: HashMap<String, f64> = HashMap::new();
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut files = vec![path.to_path_buf()];
    while let Some(file) = files.pop() {
        let text = read(&file).map_err(|source| SimoxRobotError::Io {
            file: file.display().to_string(),
            source,
        })?;
        let includes = scan_velocities(&text, &mut velocity);
        files.extend(includes.into_iter().map(|f| dir.join(f)));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut robot = Robot::from_tree(name, source, tree);
    let limits: Vec<f64> = robot
        .joint_names()
        .map(|j| velocity.get(j).copied().unwrap_or(f64::INFINITY))
        .collect();
    robot.set_velocity_limits(limits);
    Ok(robot)
}

/// Records `<MaxVelocity value unit>` of each `RobotNode` (rad/s, mm/s) and returns the files of
/// `ChildFromRobot` includes. Malformed documents were already rejected by the model loader, so
/// this scan just stops at the first error.
fn scan_velocities(text: &str, out: &mut HashMap<String, f64>) -> Vec<String> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut node: Option<String> = None;
    let mut in_include_file = false;
    let mut includes = Vec::new();
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                let tag = e.local_name().as_ref().to_ascii_lowercase();
                let attr = |name: &str| {
                    e.attributes().flatten().find_map(|a| {
                        let key = a.key.local_name().as_ref().to_ascii_lowercase();
                        (key == name).then(|| a.value.clone().into_owned())
                    })
                };
                match tag.as_str() {
                    "robotnode" => node = attr("name"),
                    "maxvelocity" => {
                        let value = attr("value").and_then(|v| v.trim().parse::<f64>().ok());
                        let unit = attr("unit").or_else(|| attr("units")).unwrap_or_default();
                        if let (Some(n), Some(v)) = (&node, value) {
                            out.insert(n.clone(), v * velocity_unit(&unit));
                        }
                    }
                    "file" => in_include_file = true,
                    _ => {}
                }
            }
            Ok(Event::Text(t)) if in_include_file => {
                let file = {
                    let s: &str = t.as_ref();
                    s.trim().to_owned()
                };
                if file.ends_with(".xml") && !includes.contains(&file) {
                    includes.push(file);
                }
            }
            Ok(Event::End(e)) if e.local_name().as_ref().eq_ignore_ascii_case("file") => {
                in_include_file = false;
            }
            Ok(Event::Eof) | Err(_) => break,
            _ => {}
        }
    }
    includes
}

/// Factor from a Simox velocity unit to rad/s or mm/s.
fn velocity_unit(unit: &str) -> f64 {
    match unit.to_ascii_lowercase().as_str() {
        "degree" | "deg" => std::f64::consts::PI / 180.0,
        "m" | "meter" => 1000.0,
        _ => 1.0, // radian, mm, or none given (Simox defaults)
    }
}
