//! The charts `mmm plot` draws: a motion's joint angles over time, and the per-frame curves of a
//! fitting, retargeting or handover report.

use mmm::{JointTrajectory, Motion};
use serde_json::Value;

use super::{Chart, Series};

/// Joints drawn when none are named: those that move most.
pub const DEFAULT_JOINTS: usize = 6;

/// Why a chart could not be made of a motion or a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ChartError {
    /// The motion has no `Kinematic` sensor with joints.
    #[error("motion '{motion}' has no joint data")]
    NoJointData {
        /// The motion's name.
        motion: String,
    },
    /// A joint asked for is not in the motion.
    #[error("motion '{motion}' has no joint {joint} (joints: {})", joints.join(", "))]
    UnknownJoint {
        /// The motion's name.
        motion: String,
        /// The joint asked for.
        joint: String,
        /// The motion's joints, in file order.
        joints: Vec<String>,
    },
    /// The report is not JSON.
    #[error("not a JSON document")]
    NotJson(#[source] serde_json::Error),
    /// The report has no `per_frame` object.
    #[error("no \"per_frame\" object of named arrays")]
    NoPerFrame,
    /// A member of `per_frame` is not an array.
    #[error("per_frame.{0} is not an array")]
    NotAnArray(String),
    /// A curve has another length than `time_s`.
    #[error("per_frame.{name} has {values} values but time_s has {times}")]
    LengthMismatch {
        /// The curve's name.
        name: String,
        /// Its number of values.
        values: usize,
        /// The number of times.
        times: usize,
    },
    /// `per_frame` holds no curve besides `time_s`.
    #[error("per_frame holds no curves")]
    NoCurves,
}

/// The angles (deg) of `joints` over time (s), or of the [`DEFAULT_JOINTS`] joints with the
/// largest range of motion when `joints` is empty (in file order).
pub fn joint_angles(motion: &Motion, joints: &[String]) -> Result<Chart, ChartError> {
    let t = motion.joint_trajectory();
    if t.joints.is_empty() {
        return Err(ChartError::NoJointData {
            motion: motion.name.clone(),
        });
    }
    let chosen: Vec<usize> = if joints.is_empty() {
        most_moving(&t)
    } else {
        joints
            .iter()
            .map(|name| {
                t.joint_index(name).ok_or_else(|| ChartError::UnknownJoint {
                    motion: motion.name.clone(),
                    joint: name.clone(),
                    joints: t.joints.clone(),
                })
            })
            .collect::<Result<_, _>>()?
    };
    let series = chosen
        .into_iter()
        .map(|i| Series {
            name: t.joints[i].clone(),
            x: t.timesteps_s.clone(),
            y: column(&t, i).into_iter().map(f64::to_degrees).collect(),
        })
        .collect();
    Ok(Chart {
        title: format!("{}: joint angles", motion.name),
        x_label: "time (s)".into(),
        y_label: "angle (deg)".into(),
        series,
    })
}

/// Joint `i`'s value in every frame.
fn column(t: &JointTrajectory, i: usize) -> Vec<f64> {
    (0..t.frames()).map(|f| t.frame(f)[i]).collect()
}

/// The joints with the largest range of motion, in file order.
fn most_moving(t: &JointTrajectory) -> Vec<usize> {
    let range = |i: usize| {
        let values: Vec<f64> = column(t, i).into_iter().filter(|v| v.is_finite()).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi >= lo {
            hi - lo
        } else {
            0.0
        }
    };
    let mut by_range: Vec<(usize, f64)> = (0..t.joints.len()).map(|i| (i, range(i))).collect();
    by_range.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut chosen: Vec<usize> = by_range
        .into_iter()
        .take(DEFAULT_JOINTS)
        .map(|(i, _)| i)
        .collect();
    chosen.sort_unstable();
    chosen
}

/// The per-frame curves of a report (`{"per_frame": {"name": [values…], …}}`): every array in
/// `per_frame`, in the file's order, over its `time_s` array if present, else over the frame
/// number. A value that is no number breaks its curve. `file_name` goes into the title.
pub fn per_frame_report(file_name: &str, json: &[u8]) -> Result<Chart, ChartError> {
    let report: Value = serde_json::from_slice(json).map_err(ChartError::NotJson)?;
    let Some(per_frame) = report.get("per_frame").and_then(Value::as_object) else {
        return Err(ChartError::NoPerFrame);
    };
    let time = per_frame
        .get("time_s")
        .map(|v| numbers("time_s", v))
        .transpose()?;
    let mut series = Vec::new();
    for (name, values) in per_frame.iter().filter(|(name, _)| *name != "time_s") {
        let y = numbers(name, values)?;
        let x = match &time {
            Some(t) if t.len() == y.len() => t.clone(),
            Some(t) => {
                return Err(ChartError::LengthMismatch {
                    name: name.clone(),
                    values: y.len(),
                    times: t.len(),
                })
            }
            None => (0..y.len()).map(|i| i as f64).collect(),
        };
        series.push(Series {
            name: name.clone(),
            x,
            y,
        });
    }
    if series.is_empty() {
        return Err(ChartError::NoCurves);
    }
    let unit = common_unit(series.iter().map(|s| s.name.as_str()));
    Ok(Chart {
        title: format!("{file_name}: per-frame errors"),
        x_label: if time.is_some() { "time (s)" } else { "frame" }.into(),
        y_label: unit.map_or_else(|| "value".into(), |u| format!("error ({u})")),
        series,
    })
}

/// The numbers of `per_frame.name`, NaN for any item that is no number.
fn numbers(name: &str, v: &Value) -> Result<Vec<f64>, ChartError> {
    let items = v
        .as_array()
        .ok_or_else(|| ChartError::NotAnArray(name.to_string()))?;
    Ok(items
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect())
}

/// The unit all names end with (`rmse_mm`, `max_mm` → mm), if any.
fn common_unit<'a>(mut names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let unit_of = |n: &'a str| n.rsplit_once('_').map(|(_, u)| u);
    let first = unit_of(names.next()?)?;
    let known = ["mm", "m", "deg", "rad", "cm"];
    (known.contains(&first) && names.all(|n| unit_of(n) == Some(first))).then_some(first)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_report_chart_keeps_the_file_order_and_names_the_common_unit() {
        let json = br#"{"per_frame": {"time_s": [0, 0.5], "b_mm": [1, null], "a_mm": [2, 3]}}"#;
        let chart = per_frame_report("r.json", json).unwrap();
        let names: Vec<&str> = chart.series.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["b_mm", "a_mm"]);
        assert_eq!(
            (chart.x_label.as_str(), chart.y_label.as_str()),
            ("time (s)", "error (mm)")
        );
        assert!(chart.series[0].y[1].is_nan(), "a null breaks the curve");
        let short = br#"{"per_frame": {"time_s": [0, 1], "a_mm": [1]}}"#;
        assert!(matches!(
            per_frame_report("r.json", short),
            Err(ChartError::LengthMismatch {
                values: 1,
                times: 2,
                ..
            })
        ));
        assert!(matches!(
            per_frame_report("r.json", b"{}"),
            Err(ChartError::NoPerFrame)
        ));
        assert_eq!(common_unit(["x_mm", "y_deg"].into_iter()), None);
    }

    #[test]
    fn an_unknown_joint_is_an_error_naming_the_joints() {
        let mut motion = Motion {
            name: "m".into(),
            ..Motion::default()
        };
        motion
            .sensors
            .push(mmm::Sensor::Kinematic(mmm::KinematicSensor {
                joints: vec!["a".into(), "b".into()],
                timesteps_s: vec![0.0, 1.0],
                positions: vec![0.0, 0.0, 1.0, 0.5],
                ..Default::default()
            }));
        let chart = joint_angles(&motion, &[]).unwrap();
        assert_eq!(chart.series.len(), 2);
        assert_eq!(chart.series[0].y[1], 1f64.to_degrees());
        let error = joint_angles(&motion, &["c".into()])
            .unwrap_err()
            .to_string();
        assert_eq!(error, "motion 'm' has no joint c (joints: a, b)");
    }
}
