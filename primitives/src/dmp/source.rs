//! Demonstrations taken from MMM motions: joint angles (rad) and marker coordinates (mm).

use mmm::Motion;

use super::{Channel, Demonstration};

/// Why a motion does not give the asked-for channels.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SourceError {
    /// The motion has no joint of this name.
    #[error("motion {motion}: no joint {joint}")]
    NoJoint {
        /// The motion's name.
        motion: String,
        /// The joint asked for.
        joint: String,
    },
    /// The motion has no marker of this label.
    #[error("motion {motion}: no marker {marker}")]
    NoMarker {
        /// The motion's name.
        motion: String,
        /// The label asked for.
        marker: String,
    },
    /// A marker is not recorded in some frame (a gap): a primitive needs every sample.
    #[error("motion {motion}: marker {marker} is missing in frame {frame}")]
    MarkerGap {
        /// The motion's name.
        motion: String,
        /// The label.
        marker: String,
        /// The first frame without it.
        frame: usize,
    },
}

/// The joint angles of `motion` as a demonstration: the joints named (`None`: all of them) on
/// the merged time base of its `Kinematic` sensors. Values a sensor lacks are NaN, which
/// [`super::learn`] refuses naming the joint and frame.
pub fn joint_demonstration(
    motion: &Motion,
    joints: Option<&[String]>,
) -> Result<Demonstration, SourceError> {
    let trajectory = motion.joint_trajectory();
    let names: Vec<String> = match joints {
        Some(list) => list.to_vec(),
        None => trajectory.joints.clone(),
    };
    let columns = names
        .iter()
        .map(|j| {
            trajectory
                .joint_index(j)
                .ok_or_else(|| SourceError::NoJoint {
                    motion: motion.name.clone(),
                    joint: j.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let values = (0..trajectory.frames())
        .flat_map(|f| {
            let row = trajectory.frame(f);
            columns.iter().map(move |&c| row[c])
        })
        .collect();
    Ok(Demonstration {
        channels: names.into_iter().map(Channel::joint).collect(),
        times_s: trajectory.timesteps_s,
        values,
    })
}

/// The coordinates of the markers `labels` of `motion` (world frame, mm) as a demonstration,
/// three channels per marker named `<label>_x`, `_y`, `_z`.
pub fn marker_demonstration(
    motion: &Motion,
    labels: &[String],
) -> Result<Demonstration, SourceError> {
    let no_marker = |label: &String| SourceError::NoMarker {
        motion: motion.name.clone(),
        marker: label.clone(),
    };
    let Some(markers) = motion.markers() else {
        return Err(no_marker(&labels[0]));
    };
    let indices = labels
        .iter()
        .map(|l| markers.label_index(l).ok_or_else(|| no_marker(l)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut values = Vec::with_capacity(markers.frames() * labels.len() * 3);
    for frame in 0..markers.frames() {
        for (&m, label) in indices.iter().zip(labels) {
            let p = markers
                .position_mm(frame, m)
                .ok_or_else(|| SourceError::MarkerGap {
                    motion: motion.name.clone(),
                    marker: label.clone(),
                    frame,
                })?;
            values.extend_from_slice(&p);
        }
    }
    let channels = labels
        .iter()
        .flat_map(|l| ["x", "y", "z"].map(|a| Channel::position(format!("{l}_{a}"))))
        .collect();
    Ok(Demonstration {
        channels,
        times_s: markers.timesteps_s.clone(),
        values,
    })
}
