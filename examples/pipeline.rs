//! Capture → fitted MMM motion → Unitree G1, with the library crates alone (no CLI code):
//!
//! ```text
//! cargo run --release --example pipeline -- CAPTURE.c3d OUT_DIR
//! ```
//!
//! writes `OUT_DIR/human.xml` (the MMM reference model fitted to the capture's markers),
//! `OUT_DIR/human.mcap` (that motion for Foxglove) and `OUT_DIR/g1.xml` (it retargeted to the
//! shipped G1, smoothed). The two MMM files are those of
//! `mmm convert CAPTURE.c3d -o human.xml` and `mmm retarget human.xml --robot g1 --smooth -o g1.xml`,
//! byte for byte.

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mmm_fit::{FitOptions, Subject};
use mmm_robots::retarget::{Human, Retargeter};

/// The files [`run`] wrote.
pub struct Outputs {
    pub human_xml: PathBuf,
    pub human_mcap: PathBuf,
    pub g1_xml: PathBuf,
}

/// Fit, retarget and write everything for the capture at `input` into `out_dir`.
pub fn run(input: &Path, out_dir: &Path) -> Result<Outputs, Box<dyn Error>> {
    std::fs::create_dir_all(out_dir)?;
    let out = Outputs {
        human_xml: out_dir.join("human.xml"),
        human_mcap: out_dir.join("human.mcap"),
        g1_xml: out_dir.join("g1.xml"),
    };

    // Capture → the reference model fitted to its (first) subject's markers, with the file's
    // height and mass, all cores as `mmm convert` uses them (frames are fitted in one chunk per
    // thread, so the thread count is part of the result).
    let capture = mmm_converters::capture::read(input)?;
    let captured = capture.markers.subject(None, input)?;
    let subject = Subject::new(captured.name, captured.sensor)
        .with_events(captured.events)
        .with_body(captured.height_m, captured.mass_kg);
    let options = FitOptions {
        threads: 0,
        ..FitOptions::default()
    };
    let human = subject.fit(&options, None)?.into_motion_file();
    write(&out.human_xml, |w| {
        mmm::xml::write(&human, w, mmm::Format::V2)
    })?;

    // The fitted motion as MCAP: skeleton, joint states and the recorded markers.
    let motion = &human.motions[0];
    let (model, _) = mmm::model::human_model(motion, None);
    let (scene, _) = mmm_converters::mcap::Scene::from_motion(motion, &model);
    write(&out.human_mcap, |w| {
        mmm_converters::mcap::write(&scene, w)
            .map(|_| ())
            .map_err(std::io::Error::other)
    })?;

    // → the G1 with its shipped profile, smoothed (and rescored) by the trajectory QP.
    let g1 = mmm_robots::models::shipped("g1").ok_or("no shipped g1")?;
    let (subject_model, _) = Human::for_motion(motion);
    let robot = g1.load(mmm_robots::MimicMode::Enforce)?;
    let retargeter = Retargeter::new(&robot, &subject_model, &g1.load_profile()?)?;
    let result = retargeter.retarget(&motion.joint_trajectory(), true)?;
    let g1_file = result.to_robot_motion_file(retargeter.robot(), motion);
    write(&out.g1_xml, |w| {
        mmm::xml::write(&g1_file, w, mmm::Format::V2)
    })?;
    Ok(out)
}

/// Write a file through a buffer.
fn write(
    path: &Path,
    body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    body(&mut w)?;
    w.flush()
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, out_dir] = args.as_slice() else {
        return Err("usage: pipeline CAPTURE.c3d OUT_DIR".into());
    };
    let out = run(Path::new(input), Path::new(out_dir))?;
    for path in [out.human_xml, out.human_mcap, out.g1_xml] {
        println!("wrote {}", path.display());
    }
    Ok(())
}
