//! `mmm plot MOTION.xml --joints LIST -o plot.png|svg`: joint angles over time; and
//! `mmm plot REPORT.json -o err.svg`: the per-frame curves of a fitting or retargeting report
//! (`{"per_frame": {"name": [values…], …}}`, optionally with a `time_s` array among them).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde_json::Value;

use super::input;
use crate::exit::{self, Outcome};
use crate::output::{check_distinct, write_atomically};
use crate::plot::{self, Chart, Series};

/// Joints shown when `--joints` is not given: those that move most.
const DEFAULT_JOINTS: usize = 6;

#[derive(clap::Args)]
pub struct Args {
    /// An MMM motion file, or a report JSON with a `per_frame` object of named arrays.
    pub input: PathBuf,
    /// The image to write: .svg or .png.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Joints to plot, comma-separated (default: the 6 with the largest range).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub joints: Vec<String>,
    /// The motion to use in a file with several motions (default: the only one, else the first human).
    #[arg(long)]
    pub motion: Option<String>,
}

pub fn run(args: Args) -> exit::Result {
    check_distinct(&args.input, &args.output)?;
    let chart = if is_report(&args.input)? {
        report_chart(&args.input)?
    } else {
        joint_chart(&args)?
    };
    match extension(&args.output).as_str() {
        "svg" => {
            let svg = chart.to_svg();
            write_atomically(&args.output, |w| Ok(w.write_all(svg.as_bytes())?))?;
        }
        "png" => write_atomically(&args.output, |w| plot::write_png(&chart, w))?,
        other => bail!("cannot write .{other} plots (known: .svg, .png)"),
    }
    Ok(Outcome::Ok)
}

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// A JSON document (a report) rather than a motion.
fn is_report(path: &Path) -> anyhow::Result<bool> {
    if extension(path) == "json" {
        return Ok(true);
    }
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{'))
}

fn joint_chart(args: &Args) -> anyhow::Result<Chart> {
    let file = input::read_motions(&args.input)?;
    let motion = input::select(&file, args.motion.as_deref(), &args.input)?;
    let t = motion.joint_trajectory();
    if t.joints.is_empty() {
        bail!(
            "{}: motion '{}' has no joint data",
            args.input.display(),
            motion.name
        );
    }
    let column = |i: usize| -> Vec<f64> { (0..t.frames()).map(|f| t.frame(f)[i]).collect() };
    let chosen: Vec<usize> = if args.joints.is_empty() {
        most_moving(&t, column)
    } else {
        args.joints
            .iter()
            .map(|name| {
                t.joint_index(name).with_context(|| {
                    format!(
                        "{}: motion '{}' has no joint {name} (joints: {})",
                        args.input.display(),
                        motion.name,
                        t.joints.join(", ")
                    )
                })
            })
            .collect::<anyhow::Result<_>>()?
    };
    let series = chosen
        .into_iter()
        .map(|i| Series {
            name: t.joints[i].clone(),
            x: t.timesteps_s.clone(),
            y: column(i).into_iter().map(f64::to_degrees).collect(),
        })
        .collect();
    Ok(Chart {
        title: format!("{}: joint angles", motion.name),
        x_label: "time (s)".into(),
        y_label: "angle (deg)".into(),
        series,
    })
}

/// The joints with the largest range of motion, in file order.
fn most_moving(t: &mmm::JointTrajectory, column: impl Fn(usize) -> Vec<f64>) -> Vec<usize> {
    let range = |i: usize| {
        let values: Vec<f64> = column(i).into_iter().filter(|v| v.is_finite()).collect();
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

/// Per-frame curves of a report: every numeric array in `per_frame`, over `time_s` if present,
/// else over the frame number.
fn report_chart(path: &Path) -> anyhow::Result<Chart> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let report: Value = serde_json::from_slice(&bytes)
        .with_context(|| format!("{}: not a JSON document", path.display()))?;
    let Some(per_frame) = report.get("per_frame").and_then(Value::as_object) else {
        bail!(
            "{}: no \"per_frame\" object of named arrays",
            path.display()
        );
    };
    let numbers = |name: &str, v: &Value| -> anyhow::Result<Vec<f64>> {
        let items = v
            .as_array()
            .with_context(|| format!("{}: per_frame.{name} is not an array", path.display()))?;
        Ok(items
            .iter()
            .map(|x| x.as_f64().unwrap_or(f64::NAN))
            .collect())
    };
    let time = per_frame
        .get("time_s")
        .map(|v| numbers("time_s", v))
        .transpose()?;
    let mut series = Vec::new();
    for (name, values) in per_frame {
        if name == "time_s" {
            continue;
        }
        let y = numbers(name, values)?;
        let x = match &time {
            Some(t) if t.len() == y.len() => t.clone(),
            Some(t) => bail!(
                "{}: per_frame.{name} has {} values but time_s has {}",
                path.display(),
                y.len(),
                t.len()
            ),
            None => (0..y.len()).map(|i| i as f64).collect(),
        };
        series.push(Series {
            name: name.clone(),
            x,
            y,
        });
    }
    if series.is_empty() {
        bail!("{}: per_frame holds no curves", path.display());
    }
    let unit = common_unit(series.iter().map(|s| s.name.as_str()));
    Ok(Chart {
        title: format!(
            "{}: per-frame errors",
            path.file_name().unwrap_or_default().to_string_lossy()
        ),
        x_label: if time.is_some() { "time (s)" } else { "frame" }.into(),
        y_label: unit.map_or_else(|| "value".into(), |u| format!("error ({u})")),
        series,
    })
}

/// The unit all names end with (`rmse_mm`, `max_mm` → mm), if any.
fn common_unit<'a>(mut names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let unit_of = |n: &'a str| n.rsplit_once('_').map(|(_, u)| u);
    let first = unit_of(names.next()?)?;
    let known = ["mm", "m", "deg", "rad", "cm"];
    (known.contains(&first) && names.all(|n| unit_of(n) == Some(first))).then_some(first)
}
