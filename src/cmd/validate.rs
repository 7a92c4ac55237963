//! `mmm validate FILE...`: every problem of every file, one line each.

use std::path::PathBuf;

use crate::exit::{self, Outcome};
use mmm::{Motion, MotionKind};

#[derive(clap::Args)]
pub struct Args {
    /// MMM motion files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

pub fn run(args: Args) -> exit::Result {
    let mut invalid = 0;
    for path in &args.files {
        match super::input::kind(path) {
            Ok(super::input::InputKind::Capture) => {
                exit::print(&format!(
                    "{}: a capture file (C3D, TRC, CSV…), not an MMM motion: validate reads MMM XML\n",
                    path.display()
                ));
                invalid += 1;
                continue;
            }
            Err(e) => {
                exit::print(&format!("{}\n", exit::message(&e)));
                invalid += 1;
                continue;
            }
            Ok(_) => {}
        }
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) => {
                exit::print(&format!("{}: {e}\n", path.display()));
                invalid += 1;
                continue;
            }
        };
        let (file, problems) = mmm::xml::validate_bytes(&bytes, Some(path));
        let mut report = String::new();
        for p in &problems {
            report += &format!("{p}\n");
        }
        for m in &file.motions {
            for w in motion_warnings(m) {
                report += &format!("{}: warning: motion '{}': {w}\n", path.display(), m.name);
            }
        }
        exit::print(&report);
        if problems.is_empty() {
            exit::print(&format!(
                "{}: ok ({} motions)\n",
                path.display(),
                file.motions.len()
            ));
        } else {
            invalid += 1;
        }
    }
    if invalid > 0 {
        eprintln!("{invalid} of {} files invalid", args.files.len());
        return Ok(Outcome::Failed);
    }
    Ok(Outcome::Ok)
}

/// Things that are legal but suspicious: joints the reference model does not know, values outside
/// its joint limits (one line per motion and kind, not per joint: real data has many).
fn motion_warnings(m: &Motion) -> Vec<String> {
    if m.kind() != MotionKind::Human {
        return Vec::new();
    }
    let check = mmm::model::limits::check_limits(m);
    let mut warnings = Vec::new();
    if !check.unknown_joints.is_empty() {
        warnings.push(format!(
            "{} joints not in the reference model: {}",
            check.unknown_joints.len(),
            check.unknown_joints.join(", ")
        ));
    }
    if let Some(worst) = check.worst() {
        warnings.push(format!(
            "{} joints outside the reference model's limits (worst: {} by {:.3} rad, in {} frames)",
            check.outside.len(),
            worst.joint,
            worst.worst_rad,
            worst.frames
        ));
    }
    warnings
}
