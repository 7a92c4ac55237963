//! `mmm batch convert|export INPUTS... -o OUTDIR`: a single-file command over many files, in
//! parallel, resumable and shardable (the engine is the `mmm-batch` crate, run through
//! `crate::batch`).
//!
//! Each subcommand turns its options into a per-file closure ([`convert_job`], [`retarget_job`]).

use std::path::PathBuf;

use anyhow::bail;
use clap::builder::PossibleValuesParser;

use super::{convert, retarget};
use mmm_batch::{inputs, Done, Job, Settings, Shard};

use crate::batch;
use crate::exit;
use crate::paths::{CONVERT_FORMATS, RETARGET_FORMATS};

/// Output formats of `mmm batch export`: the formats of other tools.
pub const EXPORT_FORMATS: &[&str] = &["bvh", "mcap", "trc", "c3d", "csv", "xml"];

/// Input extensions taken from folders and patterns unless `--ext` says otherwise.
pub const INPUT_EXTENSIONS: &[&str] = &["xml", "c3d", "trc", "tsv", "csv", "bvh"];

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// `mmm convert` over many files (default output: MMM 2.0 .xml).
    Convert(ConvertBatchArgs),
    /// Export many files to the format of another tool, chosen by --format.
    Export(ExportBatchArgs),
    /// `mmm retarget` over many MMM motions or captures (default output: MMM 2.0 .xml robot
    /// motions).
    Retarget(RetargetBatchArgs),
}

/// The flags every batch subcommand shares.
#[derive(clap::Args)]
pub struct Common {
    /// Input files, folders (searched recursively) and glob patterns (quote them: 'data/**/*.c3d').
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder: each output mirrors its input's path below the folder or pattern given.
    #[arg(short, long, value_name = "OUTDIR")]
    pub output: PathBuf,
    /// Files converted at the same time (default: the number of cores).
    #[arg(short, long)]
    pub jobs: Option<usize>,
    /// Process only the I-th of N parts of the sorted inputs (I from 0), e.g. a Slurm array task.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Skip inputs whose output exists and is newer than the input (to finish an interrupted run).
    #[arg(long)]
    pub resume: bool,
    /// Stop starting new files after the first failure.
    #[arg(long)]
    pub fail_fast: bool,
    /// Write a JSON summary of every file here.
    #[arg(long, value_name = "SUMMARY.json")]
    pub summary: Option<PathBuf>,
    /// No progress bar, notes or warnings; only errors.
    #[arg(short, long)]
    pub quiet: bool,
    /// Extensions of the files taken from folders and patterns (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "LIST", default_values_t = INPUT_EXTENSIONS.iter().map(|s| s.to_string()))]
    pub ext: Vec<String>,
}

#[derive(clap::Args)]
struct ConvertBatchArgs {
    #[command(flatten)]
    common: Common,
    /// Output format (extension).
    #[arg(long, default_value = "xml", value_parser = PossibleValuesParser::new(CONVERT_FORMATS))]
    format: String,
    #[command(flatten)]
    options: convert::Options,
}

#[derive(clap::Args)]
struct ExportBatchArgs {
    #[command(flatten)]
    common: Common,
    /// Output format (extension).
    #[arg(long, value_parser = PossibleValuesParser::new(EXPORT_FORMATS))]
    format: String,
    #[command(flatten)]
    options: convert::Options,
}

#[derive(clap::Args)]
struct RetargetBatchArgs {
    #[command(flatten)]
    common: Common,
    /// Output format (extension).
    #[arg(long, default_value = "xml", value_parser = PossibleValuesParser::new(RETARGET_FORMATS))]
    format: String,
    #[command(flatten)]
    options: retarget::Options,
}

pub fn run(args: Args) -> exit::Result {
    match args.command {
        Command::Convert(a) => {
            no_shared_report(a.options.fit.report.is_some())?;
            run_batch(&a.common, &a.format, convert_job(&a.options))
        }
        Command::Export(a) => {
            no_shared_report(a.options.fit.report.is_some())?;
            run_batch(&a.common, &a.format, convert_job(&a.options))
        }
        Command::Retarget(a) => {
            no_shared_report(a.options.report.is_some() || a.options.tcp_errors.is_some())?;
            run_batch(&a.common, &a.format, retarget_job(&a.options))
        }
    }
}

/// One report path for every file would be overwritten by each in turn: refuse it.
fn no_shared_report(given: bool) -> anyhow::Result<()> {
    if given {
        return Err(crate::exit::usage(
            "a batch writes no per-file reports; use --summary SUMMARY.json".into(),
        ));
    }
    Ok(())
}

/// `mmm retarget` of one job with these options.
fn retarget_job(options: &retarget::Options) -> impl Fn(&Job) -> anyhow::Result<Done> + Sync + '_ {
    move |job| {
        let args = retarget::Args {
            input: job.input.clone(),
            output: job.output.clone(),
            options: options.clone(),
        };
        let (outcome, frames) = retarget::retarget_file(&args)?;
        batch::done(outcome, Some(frames))
    }
}

/// `mmm convert` of one job with these options.
fn convert_job(options: &convert::Options) -> impl Fn(&Job) -> anyhow::Result<Done> + Sync + '_ {
    move |job| {
        let args = convert::Args {
            input: job.input.clone(),
            output: job.output.clone(),
            options: options.clone(),
        };
        let converted = convert::convert_file(&args)?;
        let mut done = batch::done(converted.outcome, converted.frames)?;
        done.rms_mm_mean = converted.rms_mm_mean;
        Ok(done)
    }
}

/// List, plan and run a batch whose outputs get `extension`.
fn run_batch<F>(common: &Common, extension: &str, work: F) -> exit::Result
where
    F: Fn(&Job) -> anyhow::Result<Done> + Sync,
{
    let extensions: Vec<String> = common
        .ext
        .iter()
        .map(|e| e.trim_start_matches('.').to_ascii_lowercase())
        .collect();
    let selection = inputs::Selection {
        extensions: &extensions,
        exclude: Some(&common.output),
        not_input: Some(&batch::not_input),
    };
    let inputs = inputs::list(&common.inputs, &selection)?;
    if inputs.is_empty() {
        bail!(
            "no input files (extensions taken from folders: {})",
            extensions.join(", ")
        );
    }
    let planned = mmm_batch::plan(&inputs, &common.output, extension);
    let summary = common.summary.as_deref();
    mmm_batch::check_paths(
        &inputs,
        &planned,
        summary.filter(|s| !crate::output::is_stdout(s)),
        &common.inputs,
        &extensions,
        &common.output,
    )
    .map_err(|conflict| exit::usage(conflict.0))?;
    std::fs::create_dir_all(&common.output)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", common.output.display()))?;
    let settings = Settings {
        jobs: jobs(common.jobs, common.quiet),
        shard: common.shard,
        resume: common.resume,
        fail_fast: common.fail_fast,
        out_dir: common.output.clone(),
    };
    batch::run(planned, &settings, common.quiet, summary, work)
}

fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// More threads than this many per core only cost memory: `--jobs` is capped here.
const JOBS_PER_CORE: usize = 4;

/// `--jobs`, or the cores; at most [`JOBS_PER_CORE`] × the cores (with a note).
fn jobs(asked: Option<usize>, quiet: bool) -> usize {
    let cores = default_jobs();
    let most = JOBS_PER_CORE * cores;
    match asked {
        Some(n) if n > most => {
            if !quiet {
                crate::log::note(format!(
                    "--jobs {n}: using {most} ({JOBS_PER_CORE} per core on {cores} cores)"
                ));
            }
            most
        }
        Some(n) => n.max(1),
        None => cores,
    }
}
