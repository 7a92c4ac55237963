#![warn(missing_docs)]
//! # mmm-batch — the batch engine of the Master Motor Map suite
//!
//! One job = one input file → one output file, run in parallel with a per-file function that
//! returns a [`Done`] or an error.
//!
//! The engine knows nothing about formats: the caller gives it a closure. It lists the inputs
//! ([`inputs::list`]: files, folders walked recursively, glob patterns), plans the outputs
//! ([`plan`]: each mirrors its input's path below the output folder), picks the shard, skips
//! up-to-date outputs under `resume`, runs the jobs on a rayon pool, records every failure without
//! stopping (unless `fail_fast`), and returns a [`Report`] whose [`Report::to_json`] is the
//! summary. It never prints: a [`Progress`] hears of each file as it finishes.
//!
//! ```
//! use std::io::Write;
//! use std::path::PathBuf;
//!
//! use mmm_batch::{inputs, plan, run, Done, Settings};
//!
//! let dir = tempfile::tempdir()?;
//! let (data, out) = (dir.path().join("data"), dir.path().join("out"));
//! std::fs::create_dir_all(data.join("walks"))?;
//! std::fs::write(data.join("a.txt"), "1 2 3")?;
//! std::fs::write(data.join("walks/b.txt"), "4 5")?;
//!
//! let extensions = ["txt".to_string()];
//! let selection = inputs::Selection {
//!     extensions: &extensions,
//!     exclude: Some(&out),
//!     not_input: None,
//! };
//! let inputs = inputs::list(&[data], &selection)?;
//! let settings = Settings {
//!     jobs: 2,
//!     shard: None,
//!     resume: false,
//!     fail_fast: false,
//!     out_dir: out.clone(),
//! };
//! // Count the numbers of each file into `out/…/NAME.count`.
//! let report = run(plan(&inputs, &out, "count"), &settings, &(), |job, _notes| {
//!     let text = std::fs::read_to_string(&job.input)?;
//!     let count = text.split_whitespace().count();
//!     mmm::io::write_atomically(&job.output, |w| writeln!(w, "{count}"))?;
//!     Ok::<_, std::io::Error>(Done::default())
//! })?;
//!
//! assert_eq!(report.succeeded(), 2);
//! assert_eq!(std::fs::read_to_string(out.join("walks/b.count"))?, "2\n");
//! assert_eq!(report.to_json()["files"][0]["status"], "ok");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod inputs;

use std::collections::{BTreeSet, HashMap, HashSet};
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Instant, SystemTime};

use rayon::prelude::*;
use serde_json::{json, Value};

pub use inputs::{Input, Shard};

/// What can stop a batch before its files run (a file's own failure is in its [`FileReport`]).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The pool of worker threads could not start.
    #[error("cannot start the worker threads")]
    Pool(#[source] rayon::ThreadPoolBuildError),
    /// A temporary file an interrupted run left could not be removed.
    #[error("cannot remove {}", path.display())]
    RemoveTemp {
        /// The temporary file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A folder could not be listed.
    #[error("cannot list {}", path.display())]
    List {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// What a folder entry is could not be found out.
    #[error("cannot stat {}", path.display())]
    Stat {
        /// The entry.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A glob pattern that does not parse.
    #[error("invalid pattern {}", pattern.display())]
    Pattern {
        /// The pattern.
        pattern: PathBuf,
        /// Why.
        source: glob::PatternError,
    },
    /// A path matching a pattern could not be read.
    #[error("expanding {}", pattern.display())]
    Glob {
        /// The pattern.
        pattern: PathBuf,
        /// Why.
        source: glob::GlobError,
    },
    /// A pattern without any input file.
    #[error("pattern {} matches no input file", pattern.display())]
    NoMatch {
        /// The pattern.
        pattern: PathBuf,
    },
    /// An input that is neither a file, a folder nor a pattern.
    #[error("input {} does not exist", path.display())]
    Missing {
        /// The input given.
        path: PathBuf,
    },
}

/// Outputs that would replace an input or each other ([`check_paths`]): the batch is refused
/// before any work.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PathConflict(pub String);

/// One input and the output it should become.
#[derive(Debug, Clone)]
pub struct Job {
    /// The input file.
    pub input: PathBuf,
    /// The output file.
    pub output: PathBuf,
    /// Why the input is skipped unread (see [`inputs::Selection::not_input`]).
    pub not_input: Option<String>,
}

/// A job, or the job with why it cannot run (its output is already another input's).
pub type Planned = Result<Job, (Job, String)>;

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

/// How to run a batch.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Files run at the same time (at least 1).
    pub jobs: usize,
    /// Only this part of the planned jobs.
    pub shard: Option<Shard>,
    /// Skip jobs whose output exists and is not older than its input.
    pub resume: bool,
    /// Start no file after the first failure.
    pub fail_fast: bool,
    /// The output folder: folders made below it for a file that then failed are removed again.
    pub out_dir: PathBuf,
}

/// What became of one job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Written.
    Ok,
    /// Written, with warnings.
    Warnings,
    /// Not written: the job failed.
    Failed,
    /// `resume`: the output is newer than the input.
    Skipped,
    /// Picked by its extension, but no input by its first bytes (a `.tsv` provenance list): not
    /// read, `skipped` in the summary with the reason, counted neither as succeeded nor failed.
    NotInput,
    /// `fail_fast`: not started after an earlier failure; or not started after an interrupt
    /// ([`Progress::interrupted`]).
    Cancelled,
}

impl Status {
    /// The status as the summary writes it.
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
    /// The job.
    pub job: Job,
    /// What became of it.
    pub status: Status,
    /// The error of a failed job; the warnings (one per line) of a job with warnings; why a job
    /// was not run.
    pub message: Option<String>,
    /// The warnings of a job with warnings.
    pub warnings: Vec<mmm::Warning>,
    /// What the job noted: data no output of its kind holds (analog channels), choices made.
    pub notes: Vec<String>,
    /// For a fit: its RMS (mm, mean over the frames).
    pub rms_mm_mean: Option<f64>,
    /// Frames of the input, when the job knows them.
    pub frames: Option<usize>,
    /// How long the job took.
    pub seconds: f64,
}

/// The results of a batch, in input order.
#[derive(Debug)]
pub struct Report {
    /// One per job of this shard.
    pub files: Vec<FileReport>,
    /// How long the batch took.
    pub seconds: f64,
}

impl Report {
    /// How many files ended with one of `status`.
    pub fn count(&self, status: &[Status]) -> usize {
        self.files
            .iter()
            .filter(|f| status.contains(&f.status))
            .count()
    }

    /// Outputs now in place and up to date: written, or skipped by `resume`.
    pub fn succeeded(&self) -> usize {
        self.count(&[Status::Ok, Status::Warnings, Status::Skipped])
    }

    /// Files that failed or were not started.
    pub fn failed(&self) -> usize {
        self.count(&[Status::Failed, Status::Cancelled])
    }

    /// Files written with warnings.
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
}

/// Hears how a batch goes; it is called from the worker threads. `()` hears nothing.
pub trait Progress: Sync {
    /// The batch starts `total` jobs (those of its shard).
    fn started(&self, total: usize);
    /// One job is done, in the order the jobs finish.
    fn finished(&self, report: &FileReport);
    /// Asked before each job starts: `true` (a signal came) cancels it.
    fn interrupted(&self) -> bool {
        false
    }
}

impl Progress for () {
    fn started(&self, _total: usize) {}
    fn finished(&self, _report: &FileReport) {}
}

/// The jobs for `inputs`: output = `out_dir` / relative path with `extension`. An input whose
/// output another (earlier) input already takes gets an error instead of a job.
pub fn plan(inputs: &[Input], out_dir: &Path, extension: &str) -> Vec<Planned> {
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

/// Refuse, before any work, a batch whose outputs would replace an input, and a `summary` file
/// that is an input, an output, or a file a rerun would take as an input (in an input folder, with
/// an input extension, outside the output folder). `arguments` are the inputs as given (files,
/// folders, patterns), `extensions` those taken from folders.
pub fn check_paths(
    inputs: &[Input],
    planned: &[Planned],
    summary: Option<&Path>,
    arguments: &[PathBuf],
    extensions: &[String],
    out_dir: &Path,
) -> Result<(), PathConflict> {
    use mmm::io::resolve;
    let conflict = |text: String| Err(PathConflict(text));
    if let Some(Err((_, why))) = planned.iter().find(|p| p.is_err()) {
        return conflict(format!(
            "{why} (inputs of several folders keep their folder's name below the output folder)"
        ));
    }
    let sources: HashMap<PathBuf, &Path> = inputs
        .iter()
        .map(|i| (resolve(&i.path), i.path.as_path()))
        .collect();
    let mut outputs = HashSet::new();
    for job in planned {
        let job = match job {
            Ok(job) | Err((job, _)) => job,
        };
        let target = resolve(&job.output);
        if let Some(input) = sources.get(&target) {
            return conflict(format!(
                "output {} of {} is the input {}: refusing to overwrite it (choose another output folder or --format)",
                job.output.display(),
                job.input.display(),
                input.display()
            ));
        }
        outputs.insert(target);
    }
    let Some(summary) = summary else {
        return Ok(());
    };
    let target = resolve(summary);
    if let Some(input) = sources.get(&target) {
        return conflict(format!(
            "--summary {} is the input {}: refusing to overwrite it",
            summary.display(),
            input.display()
        ));
    }
    if outputs.contains(&target) {
        return conflict(format!(
            "--summary {} is also the output of an input: give the summary its own file",
            summary.display()
        ));
    }
    let input_extension = mmm::io::extension(summary).is_some_and(|e| extensions.contains(&e));
    let out_dir = resolve(out_dir);
    for folder in arguments.iter().filter(|a| a.is_dir()) {
        if input_extension && target.starts_with(resolve(folder)) && !target.starts_with(&out_dir) {
            return conflict(format!(
                "--summary {} lies in the input folder {} with an input extension: a rerun would take it as an input",
                summary.display(),
                folder.display()
            ));
        }
    }
    Ok(())
}

/// Run the jobs of this shard with `work`, one call per file, which also gets the file's notes to
/// fill (kept in its report even when it fails). Its errors are formatted with `{:#}`, so an
/// `anyhow::Error` gives its whole chain. A panic in `work` fails that file only.
pub fn run<F, E>(
    planned: Vec<Planned>,
    settings: &Settings,
    progress: &dyn Progress,
    work: F,
) -> Result<Report, Error>
where
    F: Fn(&Job, &mut Vec<String>) -> Result<Done, E> + Sync,
    E: Display,
{
    let start = Instant::now();
    let mine: Vec<Planned> = planned
        .into_iter()
        .enumerate()
        .filter(|(i, _)| settings.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, job)| job)
        .collect();
    remove_stale_temps(&mine)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.jobs.max(1))
        .build()
        .map_err(Error::Pool)?;
    progress.started(mine.len());
    let stop = AtomicBool::new(false);
    let files: Vec<FileReport> = pool.install(|| {
        mine.into_par_iter()
            .map(|planned| {
                let report = match planned {
                    Ok(job) => run_one(job, settings, progress, &stop, &work),
                    Err((job, why)) => failed(job, why, 0.0),
                };
                if report.status == Status::Failed && settings.fail_fast {
                    stop.store(true, Ordering::Relaxed);
                }
                progress.finished(&report);
                report
            })
            .collect()
    });
    // Only now, with no job running that could be about to write into one of them.
    for f in files.iter().filter(|f| f.status == Status::Failed) {
        remove_empty_folders(&f.job.output, &settings.out_dir);
    }
    Ok(Report {
        files,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The report of a job that wrote nothing.
fn unwritten(job: Job, status: Status, message: Option<String>, seconds: f64) -> FileReport {
    FileReport {
        job,
        status,
        message,
        warnings: Vec::new(),
        notes: Vec::new(),
        rms_mm_mean: None,
        frames: None,
        seconds,
    }
}

fn failed(job: Job, why: String, seconds: f64) -> FileReport {
    unwritten(job, Status::Failed, Some(why), seconds)
}

/// Why a job is not run at all, and how it is reported then.
fn not_run(
    job: &Job,
    settings: &Settings,
    progress: &dyn Progress,
    stop: &AtomicBool,
) -> Option<(Status, Option<String>)> {
    if progress.interrupted() {
        return Some((Status::Cancelled, Some("not run: interrupted".to_string())));
    }
    if stop.load(Ordering::Relaxed) {
        let why = "not run: --fail-fast after an earlier failure".to_string();
        return Some((Status::Cancelled, Some(why)));
    }
    if let Some(why) = &job.not_input {
        return Some((Status::NotInput, Some(why.clone())));
    }
    if settings.resume && is_up_to_date(job) {
        return Some((Status::Skipped, None));
    }
    None
}

fn run_one<F, E>(
    job: Job,
    settings: &Settings,
    progress: &dyn Progress,
    stop: &AtomicBool,
    work: &F,
) -> FileReport
where
    F: Fn(&Job, &mut Vec<String>) -> Result<Done, E> + Sync,
    E: Display,
{
    if let Some((status, message)) = not_run(&job, settings, progress, stop) {
        return unwritten(job, status, message, 0.0);
    }
    let start = Instant::now();
    let mut notes = Vec::new();
    let result = prepare(&job).and_then(|()| guarded(&job, &mut notes, work));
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
        Err(why) => failed(job, why, seconds),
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
fn prepare(job: &Job) -> Result<(), String> {
    match job.output.parent() {
        Some(dir) => std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display())),
        None => Ok(()),
    }
}

/// `work` on one file, its error as text, a panic turned into this file's error so that one bad
/// file cannot end the batch.
fn guarded<F, E>(job: &Job, notes: &mut Vec<String>, work: &F) -> Result<Done, String>
where
    F: Fn(&Job, &mut Vec<String>) -> Result<Done, E> + Sync,
    E: Display,
{
    let call = std::panic::AssertUnwindSafe(|| work(job, notes));
    match std::panic::catch_unwind(call) {
        Ok(result) => result.map_err(|e| format!("{e:#}")),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(format!("internal error (please report): {what}"))
        }
    }
}

/// `resume`: the output exists and is not older than its input.
fn is_up_to_date(job: &Job) -> bool {
    let modified = |p: &Path| -> Option<SystemTime> { std::fs::metadata(p).ok()?.modified().ok() };
    match (modified(&job.input), modified(&job.output)) {
        (Some(input), Some(output)) => output >= input,
        _ => false,
    }
}

/// Remove the temporary files an interrupted run of these jobs left beside their outputs (only
/// ours: each output belongs to one input and one shard).
fn remove_stale_temps(jobs: &[Planned]) -> Result<(), Error> {
    let outputs: HashSet<PathBuf> = jobs
        .iter()
        .filter_map(|j| j.as_ref().ok())
        .map(|j| mmm::io::temp_key(&j.output))
        .collect();
    let dirs: BTreeSet<&Path> = outputs.iter().filter_map(|o| o.parent()).collect();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue; // not created yet
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let ours = mmm::io::temp_target(&path)
                .is_some_and(|target| outputs.contains(target.as_path()));
            if ours {
                std::fs::remove_file(&path).map_err(|source| Error::RemoveTemp {
                    path: path.clone(),
                    source,
                })?;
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn settings(out_dir: &Path) -> Settings {
        Settings {
            jobs: 2,
            shard: None,
            resume: false,
            fail_fast: false,
            out_dir: out_dir.to_path_buf(),
        }
    }

    /// Inputs `a.txt`, `sub/b.txt`, `c.txt` below `dir/in`, planned into `dir/out`.
    fn three_jobs(dir: &Path) -> Vec<Planned> {
        let input = dir.join("in");
        std::fs::create_dir_all(input.join("sub")).unwrap();
        for name in ["a.txt", "sub/b.txt", "c.txt"] {
            std::fs::write(input.join(name), name).unwrap();
        }
        let extensions = ["txt".to_string()];
        let selection = inputs::Selection {
            extensions: &extensions,
            exclude: None,
            not_input: None,
        };
        let inputs = inputs::list(&[input], &selection).unwrap();
        plan(&inputs, &dir.join("out"), "out")
    }

    #[test]
    fn a_failing_or_panicking_file_fails_alone_and_keeps_its_notes() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let report = run(
            three_jobs(dir.path()),
            &settings(&out),
            &(),
            |job, notes| {
                notes.push("looked".to_string());
                let name = job.input.file_name().unwrap().to_string_lossy();
                match name.as_ref() {
                    "a.txt" => Err(format!("{name}: broken")),
                    "b.txt" => panic!("bug"),
                    _ => Ok(Done::default()),
                }
            },
        )
        .unwrap();
        let status: Vec<Status> = report.files.iter().map(|f| f.status).collect();
        assert_eq!(status, [Status::Failed, Status::Ok, Status::Failed]);
        assert_eq!(report.files[0].notes, ["looked"]);
        let panicked = report.files[2].message.as_deref().unwrap();
        assert!(panicked.contains("internal error") && panicked.contains("bug"));
        // The folder made for the failed sub/b.txt is gone again.
        assert!(!out.join("sub").exists());
        assert_eq!((report.succeeded(), report.failed()), (1, 2));
    }

    #[test]
    fn resume_skips_outputs_not_older_than_their_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let write = |job: &Job, _: &mut Vec<String>| {
            mmm::io::write_atomically(&job.output, |w| w.write_all(b"done"))?;
            Ok::<_, std::io::Error>(Done::default())
        };
        let planned = three_jobs(dir.path());
        run(planned.clone(), &settings(&out), &(), write).unwrap();
        let resume = Settings {
            resume: true,
            ..settings(&out)
        };
        let report = run(planned, &resume, &(), write).unwrap();
        assert_eq!(report.count(&[Status::Skipped]), 3);
        assert_eq!(report.to_json()["succeeded"], 3);
    }
}
