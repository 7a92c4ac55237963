//! `mmm view MOTION.xml|CAPTURE -o motion.html`: one self-contained page that plays the motion.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use mmm_view::page::{self, Scene};

use super::input::{self, InputKind};
use crate::exit::{self, Outcome};
use crate::output::{check_distinct, write_atomically};

#[derive(clap::Args)]
pub struct Args {
    /// An MMM motion file, or a capture file (C3D, TRC, CSV/TSV exports).
    pub input: PathBuf,
    /// The HTML file to write.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Show only this motion of the file (default: all).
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
}

pub fn run(args: Args) -> exit::Result {
    check_distinct(&args.input, &args.output)?;
    let mut warnings = Vec::new();
    let scene = scene(&args, &mut warnings)?;
    if scene.skeletons.is_empty() && scene.markers.is_empty() && scene.robots.is_empty() {
        bail!(
            "{}: nothing to show (no joint data and no markers)",
            args.input.display()
        );
    }
    write_atomically(&args.output, |w| Ok(scene.write_html(w)?))?;
    Ok(Outcome::Warnings(warnings))
}

pub fn scene(args: &Args, warnings: &mut Vec<mmm::Warning>) -> anyhow::Result<Scene> {
    let title = args
        .input
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let made = if input::kind(&args.input)? == InputKind::Capture {
        let capture = super::capture::read(&args.input, args.mapping.as_deref(), args.up)?;
        let subject = match &args.motion {
            Some(name) => Some(subject_index(&capture, name, &args.input)?),
            None => None,
        };
        page::capture(&capture, &title, subject)
    } else {
        let file = input::read_motions(&args.input)?;
        let motions: Vec<&mmm::Motion> = match &args.motion {
            Some(_) => vec![input::select(&file, args.motion.as_deref(), &args.input)?],
            None => file.motions.iter().collect(),
        };
        let dir = args.input.parent().unwrap_or(Path::new("."));
        page::motions(&motions, &title, Some(dir), args.height)?
    };
    warnings.extend(made.warnings);
    for note in &made.notes {
        crate::log::note(note);
    }
    Ok(made.scene)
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

/// The page of a motion file already in memory (for `mmm demo`).
pub fn write_motion_page(
    file: &mmm::MotionFile,
    title: &str,
    output: &std::path::Path,
) -> anyhow::Result<()> {
    let motions: Vec<&mmm::Motion> = file.motions.iter().collect();
    let scene = page::motions(&motions, title, None, None)?.scene;
    write_atomically(output, |w| Ok(scene.write_html(w)?))
        .with_context(|| format!("writing {}", output.display()))
}
