//! Which kinematic model a motion uses: the reference model scaled to the subject for a human
//! motion, else the Simox model file the motion names (looked up beside the motion file too).

use std::path::{Path, PathBuf};

use super::simox::{self, SimoxError};
use crate::kinematics::KinematicTree;
use crate::motion::{ModelRef, Motion, MotionKind};

/// Body height (m) a human motion's model is scaled to when neither the caller nor the motion
/// gives one: the unscaled (normalised) reference model, as MMMTools does.
pub const DEFAULT_HEIGHT_M: f64 = 1.0;

/// Body mass (kg) when a motion gives none: the normalised model's masses (summing to 1).
pub const DEFAULT_MASS_KG: f64 = 1.0;

/// Where the body height a model is scaled to came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeightSource {
    /// The caller gave it (e.g. `--height`).
    Given,
    /// The motion's `ModelProcessorConfig` states it.
    File,
    /// Neither: [`DEFAULT_HEIGHT_M`].
    Default,
}

/// Why a motion's model cannot be had.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A non-human motion without a `Model`.
    #[error("motion '{motion}' names no model")]
    NoModel {
        /// Name of the motion.
        motion: String,
    },
    /// The model file is neither where the motion says nor beside the motion file.
    #[error("model '{model}' of motion '{motion}' not found (looked beside {})", dir.display())]
    NotFound {
        /// The model path as the motion writes it.
        model: String,
        /// Name of the motion.
        motion: String,
        /// The folder searched besides that path (the motion file's folder, or `.`).
        dir: PathBuf,
    },
    /// The model file was found but does not load.
    #[error(transparent)]
    Simox(#[from] SimoxError),
}

/// The body height (m) to scale a motion's model to: `given`, else the motion's own
/// ([`Motion::height_m`]), else [`DEFAULT_HEIGHT_M`]; with where it came from.
pub fn subject_height_m(motion: &Motion, given: Option<f64>) -> (f64, HeightSource) {
    match (given, motion.height_m()) {
        (Some(h), _) => (h, HeightSource::Given),
        (None, Some(h)) => (h, HeightSource::File),
        (None, None) => (DEFAULT_HEIGHT_M, HeightSource::Default),
    }
}

/// The reference model scaled to the motion's subject: height by [`subject_height_m`], mass the
/// motion's or [`DEFAULT_MASS_KG`]. Whatever the motion's kind.
pub fn human_model(motion: &Motion, height_m: Option<f64>) -> (KinematicTree, HeightSource) {
    let (height_m, source) = subject_height_m(motion, height_m);
    let mass_kg = motion.mass_kg().unwrap_or(DEFAULT_MASS_KG);
    (super::scaled_reference_model(height_m, mass_kg), source)
}

/// The model file a motion names, if it exists: its path as written, then relative to `base_dir`
/// (the motion file's folder), then its file name in `base_dir` (real files carry foreign
/// absolute paths).
pub fn find_model_file(model: &ModelRef, base_dir: Option<&Path>) -> Option<PathBuf> {
    let mut candidates = vec![PathBuf::from(&model.path)];
    if let Some(dir) = base_dir {
        candidates.extend([dir.join(&model.path), dir.join(model.basename())]);
    }
    candidates.into_iter().find(|p| p.is_file())
}

/// The kinematic model of a motion: [`human_model`] for a human motion (with where its height came
/// from), else the Simox model file it names, found by [`find_model_file`] (height `None`: a model
/// file is not scaled). Robot files other than Simox ones (URDF) are the robots crate's to load.
pub fn for_motion(
    motion: &Motion,
    base_dir: Option<&Path>,
    height_m: Option<f64>,
) -> Result<(KinematicTree, Option<HeightSource>), ModelError> {
    if motion.kind() == MotionKind::Human {
        let (tree, source) = human_model(motion, height_m);
        return Ok((tree, Some(source)));
    }
    let model = motion.model.as_ref().ok_or_else(|| ModelError::NoModel {
        motion: motion.name.clone(),
    })?;
    let found = find_model_file(model, base_dir).ok_or_else(|| ModelError::NotFound {
        model: model.path.clone(),
        motion: motion.name.clone(),
        dir: base_dir.unwrap_or(Path::new(".")).to_path_buf(),
    })?;
    Ok((simox::load_file(found)?, None))
}

/// The warning for a human motion scaled to [`DEFAULT_HEIGHT_M`] because nothing gave a height.
pub fn default_height_warning(motion: &Motion) -> crate::Warning {
    crate::Warning::new(
        crate::WarningKind::Guessed,
        format!(
            "motion '{}' has no Height: using the unscaled model ({DEFAULT_HEIGHT_M} m), as MMMTools does",
            motion.name
        ),
    )
}
