//! `mmm demo [-o DIR]`: the example motion embedded in the binary, converted to every output the
//! core offers, so a new user sees what the suite does without any data of their own.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mmm_converters::motion_csv::{self, CsvKind};

use mmm_view::page::PagePlot;

use crate::exit::{self, Outcome};
use crate::output::write_atomically;

/// `tests/fixtures/wave.xml`: written by this project with the reference model (see
/// `tests/fixture_wave.rs`).
const WAVE: &[u8] = include_bytes!("../../tests/fixtures/wave.xml");

#[derive(clap::Args)]
pub struct Args {
    /// Folder to write into (created if needed).
    #[arg(short, long, default_value = "mmm-demo")]
    pub output: PathBuf,
}

pub fn run(args: Args) -> exit::Result {
    let dir = &args.output;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let file = mmm::xml::from_bytes(WAVE)?;
    let motion = &file.motions[0];
    let (tree, _) = mmm::model::human_model(motion, None);
    let mut written = Vec::new();
    let mut write = |name: &str,
                     what: &str,
                     f: &dyn Fn(&mut dyn std::io::Write) -> anyhow::Result<()>|
     -> anyhow::Result<()> {
        let path = dir.join(name);
        write_atomically(&path, f)?;
        written.push(format!("  {:<40} {what}", path.display()));
        Ok(())
    };
    write("wave.xml", "the example motion, MMM 2.0", &|w| {
        Ok(w.write_all(WAVE)?)
    })?;
    let legacy = mmm::convert::to_legacy(&file);
    write(
        "wave_legacy.xml",
        "root pose and joints in the legacy dialect (no markers)",
        &|w| Ok(mmm::xml::write(&legacy.file, w, mmm::Format::Legacy)?),
    )?;
    write(
        "wave_angles.csv",
        "root pose and joint angles (mm, rad)",
        &|w| Ok(motion_csv::write_angles(motion, w)?),
    )?;
    write(
        "wave_joint_positions.csv",
        "joint centres after forward kinematics (mm)",
        &|w| {
            motion_csv::write_fk(motion, &tree, CsvKind::JointPositions, w)?;
            Ok(())
        },
    )?;
    write(
        "wave_virtual_markers.csv",
        "the model's 53 markers after forward kinematics (mm)",
        &|w| {
            motion_csv::write_fk(motion, &tree, CsvKind::VirtualMarkers, w)?;
            Ok(())
        },
    )?;
    let page = dir.join("wave.html");
    let angles = || mmm_view::chart::joint_angles(motion, &[]).map(PagePlot::of);
    super::view::write_motion_page(&[&file], "wave (mmm demo)", vec![angles()?], &page)?;
    written.push(format!(
        "  {:<40} the motion playing in a browser (skeleton, markers, joint angles; no network needed)",
        page.display()
    ));
    let plot = dir.join("wave_angles.svg");
    let chart = angles()?.chart;
    write_atomically(&plot, |w: &mut dyn std::io::Write| Ok(chart.write_svg(w)?))?;
    written.push(format!(
        "  {:<40} the 6 joints that move most, degrees over time",
        plot.display()
    ));
    written.extend(pipeline(dir)?);
    let robot = mmm::xml::read(dir.join("wave_g1.xml"))?;
    let page = dir.join("wave_g1.html");
    super::view::write_motion_page(&[&file, &robot], "wave + G1 (mmm demo)", vec![], &page)?;
    written.push(format!(
        "  {:<40} the human and its G1 motion together in one world",
        page.display()
    ));
    exit::print(&summary(dir, &file, &written));
    Ok(Outcome::Ok)
}

/// The rest of the suite on the example: its markers fitted back to the model, the motion
/// retargeted to the Unitree G1, and exports for Blender and Foxglove.
fn pipeline(dir: &Path) -> anyhow::Result<Vec<String>> {
    let wave = dir.join("wave.xml");
    let mut written = Vec::new();
    let mut done = |path: PathBuf, what: &str| {
        written.push(format!("  {:<40} {what}", path.display()));
    };
    let fitted = dir.join("wave_fitted.xml");
    let mut options = super::convert::Options::default();
    options.fit.fitting.marker_set = Some("kit".into());
    super::convert::convert_file(&super::convert::Args {
        input: wave.clone(),
        output: fitted.clone(),
        options,
    })?;
    done(fitted, "the model fitted to the example's 53 markers");
    let robot = dir.join("wave_g1.xml");
    super::retarget::retarget_file(&super::retarget::Args {
        input: wave.clone(),
        output: robot.clone(),
        options: super::retarget::Options {
            robot: "g1".into(),
            profile: None,
            motion: None,
            smooth: true,
            ground: Default::default(),
            report: None,
            tcp_errors: None,
            csv: super::retarget::RobotCsv::Joints,
            fps: None,
            capture: Default::default(),
        },
    })?;
    done(robot, "retargeted to the Unitree G1 (MMM 2.0 robot motion)");
    for (name, what) in [
        ("wave.bvh", "the skeleton for Blender (File > Import > BVH)"),
        ("wave.mcap", "skeleton, markers and transforms for Foxglove"),
        ("wave.trc", "the markers for OpenSim"),
    ] {
        let path = dir.join(name);
        super::export::export_file(&wave, &path, &super::export::ExportOptions::default())?;
        done(path, what);
    }
    Ok(written)
}

fn summary(dir: &Path, file: &mmm::MotionFile, written: &[String]) -> String {
    let motion = &file.motions[0];
    let frames = motion.model_pose().map_or(0, |p| p.timesteps_s.len());
    format!(
        "Example motion '{}': a {} m subject waving, {frames} frames at 50 Hz, {} sensors.\nWrote to {}:\n{}\n\
         Next: mmm info {} · mmm validate {} · mmm convert {} -o out.csv --csv joint-positions\n",
        motion.name,
        motion.height_m().unwrap_or(0.0),
        motion.sensors.len(),
        dir.display(),
        written.join("\n"),
        dir.join("wave.xml").display(),
        dir.join("wave.xml").display(),
        dir.join("wave.xml").display(),
    )
}
