//! The batch engine: one job = one input file → one output file, run in parallel with a per-file
//! function that returns a [`Done`] or an error.
//!
//! The engine knows nothing about formats: `mmm batch convert|export` (src/cmd/batch.rs) give it a
//! closure. It plans the outputs (mirroring each input's path below the output folder), picks the
//! shard, skips up-to-date outputs under `--resume`, runs the jobs on a rayon pool with a progress
//! bar, records every failure without stopping (unless `--fail-fast`), and writes the summary.

pub mod inputs;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Instant, SystemTime};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde_json::{json, Value};

pub use inputs::{Input, Shard};

use crate::exit::Outcome;
use crate::log;

/// One input and the output it should become.
#[derive(Debug, Clone)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    /// Why the input is skipped unread (no capture, BVH or MMM file by its first bytes).
    pub not_input: Option<String>,
}

/// What a job did.
#[derive(Debug, Default)]
pub struct Done {
    /// Frames of the input, when the job knows them.
    pub frames: Option<usize>,
    /// For a fit: its RMS (mm, mean over the frames).
    pub rms_mm_mean: Option<f64>,
    /// Things dropped, clamped or guessed, one typed warning each.
    pub warnings: Vec<mmm::Warning>,
}

impl Done {
    /// From the outcome of a single-file command.
    pub fn from_outcome(outcome: Outcome, frames: Option<usize>) -> anyhow::Result<Done> {
        match outcome {
            Outcome::Ok | Outcome::Warned => Ok(Done {
                frames,
                ..Done::default()
            }),
            Outcome::Warnings(warnings) => Ok(Done {
                frames,
                warnings,
                ..Done::default()
            }),
            Outcome::Failed => anyhow::bail!("failed"),
        }
    }
}

/// How to run a batch (the flags every `mmm batch` subcommand shares).
#[derive(Debug, Clone)]
pub struct Settings {
    pub jobs: usize,
    pub shard: Option<Shard>,
    pub resume: bool,
    pub fail_fast: bool,
    pub summary: Option<PathBuf>,
    pub quiet: bool,
    /// The output folder: folders made below it for a file that then failed are removed again.
    pub out_dir: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warnings,
    Failed,
    /// `--resume`: the output is newer than the input.
    Skipped,
    /// Picked by its extension, but no input by its first bytes (a `.tsv` provenance list): not
    /// read, `skipped` in the summary with the reason, counted neither as succeeded nor failed.
    NotInput,
    /// `--fail-fast`: not started after an earlier failure; or not started when SIGINT / SIGTERM
    /// stopped the batch.
    Cancelled,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Warnings => "warnings",
            Status::Failed => "failed",
            Status::Skipped | Status::NotInput => "skipped",
            Status::Cancelled => "cancelled",
        }
    }
}

/// The result of one job.
#[derive(Debug)]
pub struct FileReport {
    pub job: Job,
    pub status: Status,
    /// The error of a failed job; the warnings (one per line) of a job with warnings.
    pub message: Option<String>,
    /// The warnings of a job with warnings.
    pub warnings: Vec<mmm::Warning>,
    /// What the job noted: data no output of its kind holds (analog channels), choices made.
    pub notes: Vec<String>,
    /// For a fit: its RMS (mm, mean over the frames).
    pub rms_mm_mean: Option<f64>,
    pub frames: Option<usize>,
    pub seconds: f64,
}

/// The results of a batch, in input order.
#[derive(Debug)]
pub struct Report {
    pub files: Vec<FileReport>,
    pub seconds: f64,
}

impl Report {
    fn count(&self, status: &[Status]) -> usize {
        self.files
            .iter()
            .filter(|f| status.contains(&f.status))
            .count()
    }

    /// Outputs now in place and up to date: written, or skipped by `--resume`.
    pub fn succeeded(&self) -> usize {
        self.count(&[Status::Ok, Status::Warnings, Status::Skipped])
    }

    pub fn failed(&self) -> usize {
        self.count(&[Status::Failed, Status::Cancelled])
    }

    pub fn with_warnings(&self) -> usize {
        self.count(&[Status::Warnings])
    }

    /// `{"inputs", "succeeded", "failed", "warnings", "warnings_by_kind", "seconds", "files":
    /// [{"input", "output", "status", "error", "warnings", "notes", "rms_mm_mean", "frames",
    /// "seconds"}]}`; `notes` lists what each file's conversion noted (analog channels left out);
    /// `rms_mm_mean` for fits (null otherwise); `warnings`
    /// counts files with warnings, whose `error` holds them (one per line) and whose `warnings`
    /// counts them by kind (`{"truncated": 1}`); `warnings_by_kind` adds those up over the files.
    pub fn to_json(&self) -> Value {
        let all: Vec<mmm::Warning> = self
            .files
            .iter()
            .flat_map(|f| f.warnings.iter().cloned())
            .collect();
        let files: Vec<Value> = self
            .files
            .iter()
            .map(|f| {
                json!({
                    "input": f.job.input.to_string_lossy(),
                    "output": f.job.output.to_string_lossy(),
                    "status": f.status.as_str(),
                    "error": f.message,
                    "warnings": by_kind(&f.warnings),
                    "notes": f.notes,
                    "rms_mm_mean": f.rms_mm_mean,
                    "frames": f.frames,
                    "seconds": f.seconds,
                })
            })
            .collect();
        json!({
            "inputs": self.files.len(),
            "succeeded": self.succeeded(),
            "failed": self.failed(),
            "warnings": self.with_warnings(),
            "warnings_by_kind": by_kind(&all),
            "seconds": self.seconds,
            "files": files,
        })
    }

    /// The exit outcome: failed if any file failed, warnings if any had warnings.
    pub fn outcome(&self) -> Outcome {
        let not_inputs = match self.count(&[Status::NotInput]) {
            0 => String::new(),
            n => format!(", {n} skipped as no capture"),
        };
        let recap = format!(
            "{} inputs: {} succeeded ({} skipped as up to date), {} with warnings, {} failed{not_inputs} in {:.1} s",
            self.files.len(),
            self.succeeded(),
            self.count(&[Status::Skipped]),
            self.with_warnings(),
            self.failed(),
            self.seconds
        );
        if self.failed() > 0 {
            log::error(format!("batch: {recap}"));
            Outcome::Failed
        } else if self.with_warnings() > 0 {
            // The per-file warnings were printed as the files finished.
            log::line(&format!("batch: {recap}"));
            Outcome::Warned
        } else {
            if !log::is_quiet() {
                log::line(&format!("batch: {recap}"));
            }
            Outcome::Ok
        }
    }
}

/// The jobs for `inputs`: output = `out_dir` / relative path with `extension`. An input whose
/// output another (earlier) input already takes gets an error instead of a job.
pub fn plan(inputs: &[Input], out_dir: &Path, extension: &str) -> Vec<Result<Job, (Job, String)>> {
    let mut taken: HashMap<PathBuf, &Path> = HashMap::new();
    inputs
        .iter()
        .map(|input| {
            let job = Job {
                input: input.path.clone(),
                output: out_dir.join(input.relative.with_extension(extension)),
                not_input: input.not_input.clone(),
            };
            match taken.get(&job.output) {
                Some(first) => {
                    let why = format!(
                        "output {} is already that of {}; convert one of them separately",
                        job.output.display(),
                        first.display()
                    );
                    Err((job, why))
                }
                None if input.not_input.is_some() => Ok(job),
                None => {
                    taken.insert(job.output.clone(), &input.path);
                    Ok(job)
                }
            }
        })
        .collect()
}

/// Refuse, before any work, a batch whose outputs would replace an input, and a `--summary` that is
/// an input, an output, or a file a rerun would take as an input (in an input folder, with an input
/// extension, outside the output folder).
pub fn check_paths(
    inputs: &[Input],
    planned: &[Result<Job, (Job, String)>],
    summary: Option<&Path>,
    arguments: &[PathBuf],
    extensions: &[String],
    out_dir: &Path,
) -> anyhow::Result<()> {
    use mmm::io::resolve;
    let usage = |text: String| crate::exit::usage(text);
    if let Some(Err((_, why))) = planned.iter().find(|p| p.is_err()) {
        return Err(usage(format!(
            "{why} (inputs of several folders keep their folder's name below the output folder)"
        )));
    }
    let sources: HashMap<PathBuf, &Path> = inputs
        .iter()
        .map(|i| (resolve(&i.path), i.path.as_path()))
        .collect();
    let mut outputs = std::collections::HashSet::new();
    for job in planned {
        let job = match job {
            Ok(job) | Err((job, _)) => job,
        };
        let target = resolve(&job.output);
        if let Some(input) = sources.get(&target) {
            return Err(usage(format!(
                "output {} of {} is the input {}: refusing to overwrite it (choose another output folder or --format)",
                job.output.display(),
                job.input.display(),
                input.display()
            )));
        }
        outputs.insert(target);
    }
    let Some(summary) = summary.filter(|s| !crate::output::is_stdout(s)) else {
        return Ok(());
    };
    let target = resolve(summary);
    if let Some(input) = sources.get(&target) {
        return Err(usage(format!(
            "--summary {} is the input {}: refusing to overwrite it",
            summary.display(),
            input.display()
        )));
    }
    if outputs.contains(&target) {
        return Err(usage(format!(
            "--summary {} is also the output of an input: give the summary its own file",
            summary.display()
        )));
    }
    let input_extension = summary
        .extension()
        .is_some_and(|e| extensions.contains(&e.to_string_lossy().to_ascii_lowercase()));
    let out_dir = resolve(out_dir);
    for folder in arguments.iter().filter(|a| a.is_dir()) {
        if input_extension && target.starts_with(resolve(folder)) && !target.starts_with(&out_dir) {
            return Err(usage(format!(
                "--summary {} lies in the input folder {} with an input extension: a rerun would take it as an input",
                summary.display(),
                folder.display()
            )));
        }
    }
    Ok(())
}

/// Run the jobs of this shard with `work`, one call per file.
pub fn run<F>(
    planned: Vec<Result<Job, (Job, String)>>,
    settings: &Settings,
    work: F,
) -> anyhow::Result<Report>
where
    F: Fn(&Job) -> anyhow::Result<Done> + Sync,
{
    let start = Instant::now();
    let mine: Vec<Result<Job, (Job, String)>> = planned
        .into_iter()
        .enumerate()
        .filter(|(i, _)| settings.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, job)| job)
        .collect();
    remove_stale_temps(&mine)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.jobs.max(1))
        .build()
        .context("cannot start the worker threads")?;
    let total = mine.len();
    let bar = progress_bar(total as u64, settings.quiet);
    log::set_quiet(settings.quiet);
    log::set_bar(Some(bar.clone()));
    let stop = AtomicBool::new(false);
    // A first SIGINT / SIGTERM now stops starting files instead of ending the program.
    crate::interrupt::graceful(true);
    let files: Vec<FileReport> = pool.install(|| {
        mine.into_par_iter()
            .map(|planned| {
                let report = match planned {
                    Ok(job) => run_one(job, settings, &stop, &work),
                    Err((job, why)) => failed(job, why, 0.0),
                };
                if report.status == Status::Failed && settings.fail_fast {
                    stop.store(true, Ordering::Relaxed);
                }
                say(&report);
                let name = report.job.input.file_name().unwrap_or_default();
                bar.set_message(name.to_string_lossy().into_owned());
                bar.inc(1);
                report
            })
            .collect()
    });
    bar.finish_and_clear();
    log::set_bar(None);
    // Only now, with no job running that could be about to write into one of them.
    for f in files.iter().filter(|f| f.status == Status::Failed) {
        remove_empty_folders(&f.job.output, &settings.out_dir);
    }
    let report = Report {
        files,
        seconds: start.elapsed().as_secs_f64(),
    };
    if let Some(path) = &settings.summary {
        let text = serde_json::to_string_pretty(&report.to_json())?;
        crate::output::write_atomically(path, |w| Ok(writeln!(w, "{text}")?))?;
    }
    crate::interrupt::graceful(false);
    if let Some(signal) = crate::interrupt::requested() {
        let done = report
            .files
            .iter()
            .filter(|f| f.status != Status::Cancelled)
            .count();
        return Err(anyhow::Error::new(crate::exit::Interrupted {
            message: format!(
                "interrupted after {done} of {total} files; rerun with --resume to do the rest"
            ),
            code: crate::interrupt::exit_code(signal),
        }));
    }
    Ok(report)
}

fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    // Drawn only when stderr is a terminal: indicatif hides the stderr target otherwise.
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(
        "{bar:40.cyan/blue} {pos}/{len} files  {elapsed_precise} (eta {eta})  {wide_msg}",
    ) {
        bar.set_style(style);
    }
    bar
}

/// Print what went wrong with a file, above the bar.
fn say(report: &FileReport) {
    let input = report.job.input.display().to_string();
    match (report.status, &report.message) {
        // Most errors name their file already.
        (Status::Failed, Some(why)) if why.contains(&input) => log::error(why),
        (Status::Failed, Some(why)) => log::error(format!("{input}: {why}")),
        (Status::Warnings, _) => {
            log::in_file(&report.job.input, || log::warnings(&report.warnings))
        }
        _ => {}
    }
}

fn failed(job: Job, why: String, seconds: f64) -> FileReport {
    FileReport {
        job,
        status: Status::Failed,
        message: Some(why),
        warnings: Vec::new(),
        notes: Vec::new(),
        rms_mm_mean: None,
        frames: None,
        seconds,
    }
}

fn run_one<F>(job: Job, settings: &Settings, stop: &AtomicBool, work: &F) -> FileReport
where
    F: Fn(&Job) -> anyhow::Result<Done> + Sync,
{
    let report = |status, message| FileReport {
        job: job.clone(),
        status,
        message,
        warnings: Vec::new(),
        notes: Vec::new(),
        rms_mm_mean: None,
        frames: None,
        seconds: 0.0,
    };
    if crate::interrupt::requested().is_some() {
        let why = "not run: interrupted".to_string();
        return report(Status::Cancelled, Some(why));
    }
    if stop.load(Ordering::Relaxed) {
        let why = "not run: --fail-fast after an earlier failure".to_string();
        return report(Status::Cancelled, Some(why));
    }
    if let Some(why) = &job.not_input {
        return report(Status::NotInput, Some(why.clone()));
    }
    if settings.resume && is_up_to_date(&job) {
        return report(Status::Skipped, None);
    }
    let start = Instant::now();
    let (result, notes) =
        log::collecting_notes(|| prepare(&job).and_then(|()| guarded(&job, work)));
    let seconds = start.elapsed().as_secs_f64();
    let mut report = match result {
        Ok(done) => FileReport {
            status: if done.warnings.is_empty() {
                Status::Ok
            } else {
                Status::Warnings
            },
            message: (!done.warnings.is_empty()).then(|| {
                let lines: Vec<String> = done.warnings.iter().map(|w| w.to_string()).collect();
                lines.join("\n")
            }),
            warnings: done.warnings,
            notes: Vec::new(),
            rms_mm_mean: done.rms_mm_mean,
            frames: done.frames,
            seconds,
            job,
        },
        Err(e) => failed(job, format!("{e:#}"), seconds),
    };
    report.notes = notes;
    report
}

/// The folders of `output` below `out_dir` that are empty (made for a file that failed).
fn remove_empty_folders(output: &Path, out_dir: &Path) {
    let mut dir = output.parent();
    while let Some(d) = dir.filter(|d| d.starts_with(out_dir) && *d != out_dir) {
        // Fails, and stops the walk, at the first folder that holds anything.
        if std::fs::remove_dir(d).is_err() {
            break;
        }
        dir = d.parent();
    }
}

/// Create the output's folder.
fn prepare(job: &Job) -> anyhow::Result<()> {
    if let Some(dir) = job.output.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    Ok(())
}

/// `work` on one file, its notes prefixed with the file, a panic turned into this file's error so
/// that one bad file cannot end the batch.
fn guarded<F>(job: &Job, work: &F) -> anyhow::Result<Done>
where
    F: Fn(&Job) -> anyhow::Result<Done> + Sync,
{
    let call = std::panic::AssertUnwindSafe(|| log::in_file(&job.input, || work(job)));
    match std::panic::catch_unwind(call) {
        Ok(result) => result,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            anyhow::bail!("internal error (please report): {what}")
        }
    }
}

/// `--resume`: the output exists and is not older than its input.
fn is_up_to_date(job: &Job) -> bool {
    let modified = |p: &Path| -> Option<SystemTime> { std::fs::metadata(p).ok()?.modified().ok() };
    match (modified(&job.input), modified(&job.output)) {
        (Some(input), Some(output)) => output >= input,
        _ => false,
    }
}

/// Remove the temporary files an interrupted run of these jobs left beside their outputs (only
/// ours: each output belongs to one input and one shard).
fn remove_stale_temps(jobs: &[Result<Job, (Job, String)>]) -> anyhow::Result<()> {
    let outputs: std::collections::HashSet<PathBuf> = jobs
        .iter()
        .filter_map(|j| j.as_ref().ok())
        .map(|j| mmm::io::temp_key(&j.output))
        .collect();
    let dirs: std::collections::BTreeSet<&Path> =
        outputs.iter().filter_map(|o| o.parent()).collect();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue; // not created yet
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let ours = mmm::io::temp_target(&path)
                .is_some_and(|target| outputs.contains(target.as_path()));
            if ours {
                std::fs::remove_file(&path)
                    .with_context(|| format!("cannot remove {}", path.display()))?;
            }
        }
    }
    Ok(())
}

/// `{"kind": count}` of these warnings, kinds in order.
pub fn by_kind(warnings: &[mmm::Warning]) -> Value {
    let counts: serde_json::Map<String, Value> = mmm::warning::count_by_kind(warnings)
        .into_iter()
        .map(|(kind, n)| (kind.as_str().to_owned(), json!(n)))
        .collect();
    Value::Object(counts)
}
