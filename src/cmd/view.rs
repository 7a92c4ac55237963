//! `mmm view MOTION.xml|CAPTURE -o motion.html`: one self-contained page that plays the motion.

use std::path::PathBuf;

use anyhow::{bail, Context};
use mmm_view::page::{self, Scene};
use mmm_view::robot;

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

/// The skeletons (motions with joint data, after FK), robots (robot motions: their links after
/// FK) and markers of the input.
pub fn scene(args: &Args, warnings: &mut Vec<mmm::Warning>) -> anyhow::Result<Scene> {
    let title = args
        .input
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    if input::kind(&args.input)? == InputKind::Capture {
        return capture_scene(args, title, warnings);
    }
    let file = input::read_motions(&args.input)?;
    let motions: Vec<&mmm::Motion> = match &args.motion {
        Some(_) => vec![input::select(&file, args.motion.as_deref(), &args.input)?],
        None => file.motions.iter().collect(),
    };
    let mut scene = Scene {
        title,
        ..Default::default()
    };
    for motion in motions {
        if let Some(robot) = super::robot_motion::robot_model(motion, &args.input)? {
            let (links, link_warnings) = mmm_robots::LinkTrajectories::of(&robot.robot, motion);
            warnings.extend(link_warnings);
            let track = robot::page_track(motion, &links);
            let all = track.times_s.len();
            let track = track.for_page();
            note_decimation(&track, all);
            scene.robots.push(track);
        } else if motion.kinematic_sensors().next().is_some() {
            match super::model::model_for(motion, &args.input, args.height, warnings) {
                Ok(tree) => {
                    let (track, frames) = page::skeleton_track(motion, &tree);
                    note_decimation(&track, frames);
                    scene.skeletons.push(track);
                }
                Err(e) => warnings.push(mmm::Warning::new(
                    mmm::WarningKind::DataDropped,
                    format!("motion '{}': no skeleton: {e:#}", motion.name),
                )),
            }
        }
        if let Some(markers) = motion.markers() {
            let track = page::marker_track(&motion.name, markers);
            note_decimation(&track, markers.frames());
            scene.markers.push(track);
        }
    }
    Ok(scene)
}

/// A capture's page: per subject (the motions `to_motion_file` would make, `--motion` picks one)
/// its markers, read from the capture for the frames the page shows (no copy of the capture).
fn capture_scene(
    args: &Args,
    title: String,
    warnings: &mut Vec<mmm::Warning>,
) -> anyhow::Result<Scene> {
    let capture = super::capture::read(&args.input, args.mapping.as_deref(), args.up)?;
    warnings.extend(capture.warnings.iter().cloned());
    let groups = capture.markers.subject_groups();
    let names = mmm::MotionFile {
        motions: groups
            .iter()
            .map(|(name, _)| mmm::Motion {
                name: name.clone(),
                ..mmm::Motion::default()
            })
            .collect(),
        ..mmm::MotionFile::default()
    };
    let chosen = match &args.motion {
        Some(_) => {
            let m = input::select(&names, args.motion.as_deref(), &args.input)?;
            names.motions.iter().position(|n| std::ptr::eq(n, m))
        }
        None => None,
    };
    let mut scene = Scene {
        title,
        ..Default::default()
    };
    for (k, (name, points)) in groups.iter().enumerate() {
        if chosen.is_some_and(|c| c != k) {
            continue;
        }
        let track = page::capture_marker_track(name, &capture.markers, points);
        note_decimation(&track, capture.markers.frames);
        scene.markers.push(track);
    }
    Ok(scene)
}

/// A note when a track shows fewer frames than its motion has (a long motion on one page).
fn note_decimation(track: &page::Track, frames: usize) {
    if let Some(note) = page::decimation_note(track, frames) {
        crate::log::note(note);
    }
}

/// The page of a motion file already in memory (for `mmm demo`).
pub fn write_motion_page(
    file: &mmm::MotionFile,
    title: &str,
    output: &std::path::Path,
) -> anyhow::Result<()> {
    let scene = Scene::of_motion_file(file, title);
    write_atomically(output, |w| Ok(scene.write_html(w)?))
        .with_context(|| format!("writing {}", output.display()))
}
