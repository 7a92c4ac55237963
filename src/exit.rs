//! Exit codes: 0 ok, 1 failure, 2 usage (clap), 3 finished with warnings.

/// How a command ended.
pub enum Outcome {
    Ok,
    /// Done, but something was dropped, clamped or guessed: one line each.
    Warnings(Vec<String>),
    /// Problems already printed (e.g. by `validate`).
    Failed,
}

pub type Result = anyhow::Result<Outcome>;

/// A command line that cannot work (an output format the command does not write): exit 2, like
/// clap's own usage errors, before any input is read.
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

/// Print what remains to be said and return the exit code.
pub fn report(outcome: Result) -> i32 {
    match outcome {
        Ok(Outcome::Ok) => 0,
        Ok(Outcome::Warnings(w)) if w.is_empty() => 0,
        Ok(Outcome::Warnings(warnings)) => {
            for w in warnings {
                eprintln!("warning: {w}");
            }
            3
        }
        Ok(Outcome::Failed) => 1,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<UsageError>().is_some() {
                2
            } else {
                1
            }
        }
    }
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
