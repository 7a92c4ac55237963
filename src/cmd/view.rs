//! `mmm view MOTION.xml|CAPTURE [MORE…] -o motion.html`: one self-contained page that plays the
//! motions together (each its own colour in the legend), optionally with joint-angle or report
//! curves under the view.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use mmm_view::page::{self, Made, PagePlot, Scene};

use super::input::{self, InputKind};
use crate::exit::{self, Outcome};
use crate::output::{check_distinct, write_atomically};

#[derive(clap::Args)]
pub struct Args {
    /// MMM motion files or capture files (C3D, TRC, CSV/TSV exports), shown together in one world
    /// (a human and the robot motion `mmm retarget` made of it coincide).
    #[arg(required = true, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
    /// The HTML file to write.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Show only this motion of each file (default: all).
    #[arg(long)]
    pub motion: Option<String>,
    /// Subject height in metres for FK, overriding the file's ModelProcessorConfig.
    #[arg(long, allow_negative_numbers = true, value_parser = super::convert::height_m)]
    pub height: Option<f64>,
    /// For a CSV export no preset recognises: a TOML column map (see the README).
    #[arg(long, value_name = "MAP.toml")]
    pub mapping: Option<PathBuf>,
    /// A capture's up axis (default: the format's convention; C3D: found in the markers).
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub up: Option<mmm_converters::axes::Up>,
    /// Plot these joints' angles under the view (comma-separated; `auto`: the 6 that move most),
    /// of the first motion shown that has them.
    #[arg(long, value_delimiter = ',', value_name = "JOINTS")]
    pub plot: Vec<String>,
    /// Plot the per-frame curves of a fitting or retargeting report under the view.
    #[arg(long, value_name = "R.json")]
    pub report: Vec<PathBuf>,
}

pub fn run(args: Args) -> exit::Result {
    for input in &args.inputs {
        check_distinct(input, &args.output)?;
    }
    let mut warnings = Vec::new();
    let scene = scene(&args, &mut warnings)?;
    if scene.skeletons.is_empty() && scene.markers.is_empty() && scene.robots.is_empty() {
        let names: Vec<String> = args
            .inputs
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        bail!(
            "{}: nothing to show (no joint data and no markers)",
            names.join(", ")
        );
    }
    write_atomically(&args.output, |w| Ok(scene.write_html(w)?))?;
    Ok(Outcome::Warnings(warnings))
}

pub fn scene(args: &Args, warnings: &mut Vec<mmm::Warning>) -> anyhow::Result<Scene> {
    let title: Vec<String> = args
        .inputs
        .iter()
        .map(|p| {
            p.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        })
        .collect();
    let mut made = Made::titled(&title.join(" + "));
    let mut files = Vec::new();
    for input in &args.inputs {
        if input::kind(input)? == InputKind::Capture {
            let capture = super::capture::read(input, args.mapping.as_deref(), args.up)?;
            let subject = match &args.motion {
                Some(name) => Some(subject_index(&capture, name, input)?),
                None => None,
            };
            page::capture(&mut made, &capture, subject);
        } else {
            let file = input::read_motions(input)?;
            let motions: Vec<&mmm::Motion> = match &args.motion {
                Some(_) => vec![input::select(&file, args.motion.as_deref(), input)?],
                None => file.motions.iter().collect(),
            };
            let dir = input.parent().unwrap_or(Path::new("."));
            page::motions(&mut made, &motions, Some(dir), args.height)?;
            files.push(file);
        }
    }
    if !args.plot.is_empty() {
        let motions: Vec<&mmm::Motion> = files.iter().flat_map(|f| &f.motions).collect();
        made.scene.plots.push(joint_plot(&motions, &args.plot)?);
    }
    for report in &args.report {
        made.scene.plots.push(report_plot(report)?);
    }
    warnings.extend(made.warnings);
    for note in &made.notes {
        crate::log::note(note);
    }
    Ok(made.scene)
}

/// The angles of `joints` (`auto`: the most moving) of the first motion that has them all.
fn joint_plot(motions: &[&mmm::Motion], joints: &[String]) -> anyhow::Result<PagePlot> {
    let joints: &[String] = if joints == ["auto"] { &[] } else { joints };
    let mut first_error = None;
    for motion in motions {
        match mmm_view::chart::joint_angles(motion, joints) {
            Ok(chart) => return Ok(PagePlot::of(chart)),
            Err(e) => first_error = first_error.or(Some(e)),
        }
    }
    match first_error {
        Some(e) => Err(e).context("--plot"),
        None => bail!("--plot: no motion with joint data among the inputs"),
    }
}

fn report_plot(path: &Path) -> anyhow::Result<PagePlot> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file_name = path.file_name().unwrap_or_default().to_string_lossy();
    let chart = mmm_view::chart::per_frame_report(&file_name, &bytes)
        .with_context(|| path.display().to_string())?;
    Ok(PagePlot::of(chart))
}

/// The capture's subject named `name` (an error names the subjects there are).
fn subject_index(
    capture: &mmm_converters::Capture,
    name: &str,
    path: &Path,
) -> anyhow::Result<usize> {
    let groups = capture.markers.subject_groups();
    groups.iter().position(|(n, _)| n == name).with_context(|| {
        let names: Vec<&str> = groups.iter().map(|(n, _)| n.as_str()).collect();
        format!(
            "{}: no motion named '{name}' (motions: {})",
            path.display(),
            names.join(", ")
        )
    })
}

/// The page of motion files already in memory (for `mmm demo`: the example, and the example
/// with its G1 motion), with the given plots under the view.
pub fn write_motion_page(
    files: &[&mmm::MotionFile],
    title: &str,
    plots: Vec<PagePlot>,
    output: &std::path::Path,
) -> anyhow::Result<()> {
    let mut made = Made::titled(title);
    for file in files {
        let motions: Vec<&mmm::Motion> = file.motions.iter().collect();
        page::motions(&mut made, &motions, None, None)?;
    }
    made.scene.plots = plots;
    write_atomically(output, |w| Ok(made.scene.write_html(w)?))
        .with_context(|| format!("writing {}", output.display()))
}
