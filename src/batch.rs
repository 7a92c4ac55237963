//! The CLI's side of the batch engine (the `mmm-batch` crate): the progress bar and the per-file
//! lines on stderr, each file's notes, which files are no inputs by their first bytes, the summary
//! file (`-`: stdout), SIGINT / SIGTERM and the exit outcome.

use std::path::Path;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mmm_batch::{Done, FileReport, Job, Planned, Progress, Report, Settings, Status};

use crate::exit::{self, Outcome};
use crate::log;

/// Fit reports count their warnings by kind like a batch summary does.
pub use mmm_batch::by_kind;

/// Run the planned jobs with `work` (notes and warnings on stderr above a bar unless `quiet`),
/// write the summary, and say how the batch ended.
pub fn run<F>(
    planned: Vec<Planned>,
    settings: &Settings,
    quiet: bool,
    summary: Option<&Path>,
    work: F,
) -> exit::Result
where
    F: Fn(&Job) -> anyhow::Result<Done> + Sync,
{
    log::set_quiet(quiet);
    let bar = Bar(progress_bar(quiet));
    let result = mmm_batch::run(planned, settings, &bar, |job, notes| {
        let (result, said) = log::collecting_notes(|| log::in_file(&job.input, || work(job)));
        *notes = said;
        result
    });
    bar.0.finish_and_clear();
    log::set_bar(None);
    let report = result?;
    if let Some(path) = summary {
        let text = serde_json::to_string_pretty(&report.to_json())?;
        crate::output::write_atomically(path, |w| Ok(writeln!(w, "{text}")?))?;
    }
    crate::interrupt::graceful(false);
    if let Some(signal) = crate::interrupt::requested() {
        let total = report.files.len();
        let done = total - report.count(&[Status::Cancelled]);
        return Err(anyhow::Error::new(exit::Interrupted {
            message: format!(
                "interrupted after {done} of {total} files; rerun with --resume to do the rest"
            ),
            code: crate::interrupt::exit_code(signal),
        }));
    }
    Ok(outcome(&report))
}

/// What a job did, from the outcome of a single-file command.
pub fn done(outcome: Outcome, frames: Option<usize>) -> anyhow::Result<Done> {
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

/// The progress bar, and the lines of each finished file above it.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn started(&self, total: usize) {
        self.0.set_length(total as u64);
        log::set_bar(Some(self.0.clone()));
        // A first SIGINT / SIGTERM now stops starting files instead of ending the program.
        crate::interrupt::graceful(true);
    }

    fn finished(&self, report: &FileReport) {
        say(report);
        let name = report.job.input.file_name().unwrap_or_default();
        self.0.set_message(name.to_string_lossy().into_owned());
        self.0.inc(1);
    }

    fn interrupted(&self) -> bool {
        crate::interrupt::requested().is_some()
    }
}

fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    // Drawn only when stderr is a terminal: indicatif hides the stderr target otherwise.
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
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

/// The exit outcome: failed if any file failed, warnings if any had warnings; with a recap line.
fn outcome(report: &Report) -> Outcome {
    let not_inputs = match report.count(&[Status::NotInput]) {
        0 => String::new(),
        n => format!(", {n} skipped as no capture"),
    };
    let recap = format!(
        "{} inputs: {} succeeded ({} skipped as up to date), {} with warnings, {} failed{not_inputs} in {:.1} s",
        report.files.len(),
        report.succeeded(),
        report.count(&[Status::Skipped]),
        report.with_warnings(),
        report.failed(),
        report.seconds
    );
    if report.failed() > 0 {
        log::error(format!("batch: {recap}"));
        Outcome::Failed
    } else if report.with_warnings() > 0 {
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

/// For a table picked by its extension alone (`.csv`, `.tsv`: provenance lists, force-plate
/// exports), why its first bytes are no capture; for an `.xml` file, why it is no MMM motion (a
/// Simox, URDF or MuJoCo robot model beside the motions); `None` when it is an input. Files of
/// the other extensions (`.c3d`, `.trc`, `.bvh`) have a signature: one without it is a broken
/// input, whose job fails and says why.
pub fn not_input(path: &Path) -> Option<String> {
    use mmm_converters::probe::{probe, Kind, Unrecognised};
    let extension = mmm::io::extension(path).unwrap_or_default();
    let extension_is = |names: &[&str]| names.contains(&extension.as_str());
    let (table, xml) = (extension_is(&["csv", "tsv", "txt"]), extension_is(&["xml"]));
    if !table && !xml {
        return None;
    }
    // An unreadable or empty input is a broken one: its job fails and says why.
    match probe(path).ok()? {
        Ok(Kind::SimoxModel | Kind::Urdf | Kind::Mjcf) if xml => {
            Some("a robot or model file, not an MMM motion".to_string())
        }
        Err(Unrecognised::Unknown(first)) if table => Some(format!(
            "not a capture, BVH or MMM file (line 1 is {:?})",
            first.chars().take(40).collect::<String>()
        )),
        _ => None,
    }
}
