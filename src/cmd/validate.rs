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
    let model = mmm::model::reference_model();
    let (lower, upper) = (model.lower_limits(), model.upper_limits());
    let mut unknown = Vec::new();
    let mut outside: Vec<(String, usize, f64)> = Vec::new(); // joint, frames, largest excess (rad)
    for k in m.kinematic_sensors() {
        let n = k.joints.len();
        for (c, joint) in k.joints.iter().enumerate() {
            let Some(dof) = model.joint_index(joint) else {
                unknown.push(joint.as_str());
                continue;
            };
            let excess = (0..k.frames()).map(|f| {
                let v = k.positions[f * n + c];
                (lower[dof] - v).max(v - upper[dof])
            });
            let excess: Vec<f64> = excess.filter(|e| *e > LIMIT_SLACK_RAD).collect();
            if let Some(worst) = excess.iter().copied().reduce(f64::max) {
                outside.push((joint.clone(), excess.len(), worst));
            }
        }
    }
    let mut warnings = Vec::new();
    if !unknown.is_empty() {
        warnings.push(format!(
            "{} joints not in the reference model: {}",
            unknown.len(),
            unknown.join(", ")
        ));
    }
    if let Some((joint, frames, worst)) = outside.iter().max_by(|a, b| a.2.total_cmp(&b.2)) {
        warnings.push(format!(
            "{} joints outside the reference model's limits (worst: {joint} by {worst:.3} rad, in {frames} frames)",
            outside.len()
        ));
    }
    warnings
}

/// Files store limits with 6 significant digits; a value on the limit may differ by that much.
const LIMIT_SLACK_RAD: f64 = 1e-5;
