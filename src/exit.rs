//! Exit codes: 0 ok, 1 failure, 2 usage (clap, and [`UsageError`]s: refused paths), 3 finished
//! with warnings, 130 / 143 interrupted by SIGINT / SIGTERM ([`Interrupted`]).

/// How a command ended.
pub enum Outcome {
    Ok,
    /// Done, but something was dropped, clamped or guessed: one typed warning each.
    Warnings(Vec<mmm::Warning>),
    /// Problems already printed (e.g. by `validate`).
    Failed,
    /// Done, with warnings already printed (a batch prints each file's as it finishes).
    Warned,
}

pub type Result = anyhow::Result<Outcome>;

/// A command line that cannot work (an output that is an input, a folder, an output format the
/// command does not write…): exit 2, like clap's own usage errors, before any input is read.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// A [`UsageError`] as an `anyhow::Error`.
pub fn usage(message: String) -> anyhow::Error {
    UsageError(message).into()
}

/// A run stopped by a signal after cleaning up: exit 128 + the signal's number.
#[derive(Debug)]
pub struct Interrupted {
    pub message: String,
    pub code: i32,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Interrupted {}

/// Print what remains to be said and return the exit code.
pub fn report(outcome: Result) -> i32 {
    match outcome {
        Ok(Outcome::Ok) => 0,
        Ok(Outcome::Warnings(w)) if w.is_empty() => 0,
        Ok(Outcome::Warnings(warnings)) => {
            crate::log::warnings(&warnings);
            3
        }
        Ok(Outcome::Failed) => 1,
        Ok(Outcome::Warned) => 3,
        Err(e) => {
            if let Some(stop) = e.downcast_ref::<Interrupted>() {
                eprintln!("{stop}");
                return stop.code;
            }
            eprintln!("error: {}", message(&e));
            if e.downcast_ref::<UsageError>().is_some() {
                2
            } else {
                1
            }
        }
    }
}

/// The error and its causes, `a: b: c`, each said once, long words shortened
/// ([`mmm::error::message`], which the Python package's exceptions carry too).
pub fn message(e: &anyhow::Error) -> String {
    mmm::error::message(e.as_ref())
}

/// Print to stdout; a closed pipe (`mmm info … | head`) ends the program quietly instead of
/// panicking.
pub fn print(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_already_said_is_not_repeated() {
        let io = std::io::Error::from(std::io::ErrorKind::IsADirectory);
        let e = anyhow::Error::new(io).context("cannot write out.csv");
        let e = e.context("cannot write out.csv");
        assert_eq!(
            message(&e),
            format!(
                "cannot write out.csv: {}",
                std::io::Error::from(std::io::ErrorKind::IsADirectory)
            )
        );
    }

    #[test]
    fn usage_errors_exit_2() {
        let e = usage("no".into()).context("--report");
        assert_eq!(report(Err(e)), 2);
        assert_eq!(report(Err(anyhow::anyhow!("failed"))), 1);
    }
}
