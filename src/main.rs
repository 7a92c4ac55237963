//! `mmm`: inspect, validate and convert Master Motor Map motions.
//!
//! All printing and exit codes live here; the libraries return typed errors.

mod batch;
mod cmd;
mod exit;
mod interrupt;
mod log;
mod output;
mod paths;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

#[derive(Parser)]
#[command(name = "mmm", version, about = "Master Motor Map motions: inspect, validate, convert", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a motion or capture file: format, motions, sensors, frames, rates, names.
    Info(cmd::info::Args),
    /// Check MMM files; one line per problem, exit 1 if any file is invalid.
    Validate(cmd::validate::Args),
    /// Convert: MMM legacy ⇄ 2.0; motions to CSV, C3D, BVH, MCAP, TRC; captures and BVH to CSV, TRC, C3D, MCAP, MMM markers or fitted MMM motions.
    Convert(cmd::convert::Args),
    /// The handover motion database: build it, synthesise a receiver, evaluate against baselines.
    Handover(cmd::handover::Args),
    /// Retarget an MMM human motion to a robot (shipped name, URDF or Simox file).
    Retarget(cmd::retarget::Args),
    /// The shipped robots; `robots fk` prints the world pose of every link.
    Robots(cmd::robots::Args),
    /// Convert or export many files at once: parallel, resumable, shardable.
    Batch(cmd::batch::Args),
    /// Write a self-contained HTML page that plays a motion or capture (skeleton, markers).
    View(cmd::view::Args),
    /// Plot joint angles over time, or the per-frame errors of a report, as SVG or PNG.
    Plot(cmd::plot::Args),
    /// HMM common key points of several demonstrations, and the generalised motion through them.
    Keypoints(cmd::keypoints::Args),
    /// Write the embedded example motion and what the suite makes of it into a folder.
    Demo(cmd::demo::Args),
    /// Dynamic movement primitives: learn from demonstrations, reproduce towards a new goal,
    /// segment a motion into point-to-point primitives.
    Primitives(cmd::primitives::Args),
}

fn main() {
    let command = Cli::command();
    let matches = command.clone().get_matches();
    // Every output against every input, config file and other output, before any work.
    if let Err(e) = paths::check(&command, &matches) {
        std::process::exit(exit::report(Err(e)));
    }
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    interrupt::install();
    let outcome = match cli.command {
        Command::Info(args) => cmd::info::run(args),
        Command::Validate(args) => cmd::validate::run(args),
        Command::Convert(args) => cmd::convert::run(args),
        Command::Handover(args) => cmd::handover::run(args),
        Command::Demo(args) => cmd::demo::run(args),
        Command::Retarget(args) => cmd::retarget::run(args),
        Command::Robots(args) => cmd::robots::run(args),
        Command::Batch(args) => cmd::batch::run(args),
        Command::View(args) => cmd::view::run(args),
        Command::Plot(args) => cmd::plot::run(args),
        Command::Keypoints(args) => cmd::keypoints::run(args),
        Command::Primitives(args) => cmd::primitives::run(args),
    };
    std::process::exit(exit::report(outcome));
}
