//! `mmm plot MOTION.xml --joints LIST -o plot.png|svg`: joint angles over time; and
//! `mmm plot REPORT.json -o err.svg`: the per-frame curves of a fitting or retargeting report
//! (`{"per_frame": {"name": [values…], …}}`, optionally with a `time_s` array among them).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use mmm_view::chart::{self, Chart};

use super::input;
use crate::exit::{self, Outcome};
use crate::output::{check_distinct, write_atomically};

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
        "svg" => write_atomically(&args.output, |w| Ok(chart.write_svg(w)?))?,
        "png" => write_atomically(&args.output, |w| Ok(chart.write_png(w)?))?,
        other => bail!("cannot write .{other} plots (known: .svg, .png)"),
    }
    Ok(Outcome::Ok)
}

fn extension(path: &Path) -> String {
    mmm::io::extension(path).unwrap_or_default()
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
    chart::joint_angles(motion, &args.joints).with_context(|| args.input.display().to_string())
}

fn report_chart(path: &Path) -> anyhow::Result<Chart> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file_name = path.file_name().unwrap_or_default().to_string_lossy();
    chart::per_frame_report(&file_name, &bytes).with_context(|| path.display().to_string())
}
