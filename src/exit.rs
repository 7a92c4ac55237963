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

/// The error and its causes, `a: b: c`, each cause said once: an I/O error wrapped by a library
/// error that prints it too would otherwise read "Is a directory (os error 21): Is a directory
/// (os error 21)".
pub fn message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if part.is_empty() || text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    shorten_long_words(&text)
}

/// Words (paths, labels) longer than this are shortened in messages.
const LONG_WORD: usize = 120;

/// Every word longer than [`LONG_WORD`] characters as its start, `…` and its end, so that a
/// 4,000-character path or label cannot bury the message.
fn shorten_long_words(text: &str) -> String {
    if text
        .split_whitespace()
        .all(|w| w.chars().count() <= LONG_WORD)
    {
        return text.to_owned();
    }
    let mut out = String::with_capacity(text.len().min(4096));
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        let n = word.chars().count();
        if n > LONG_WORD {
            let head: String = word.chars().take(50).collect();
            let tail: String = word.chars().skip(n - 50).collect();
            out.push_str(&format!("{head}…{tail}"));
        } else {
            out.push_str(word);
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_whitespace() {
            flush(&mut word, &mut out);
            out.push(c);
        } else {
            word.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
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
mod long_word_tests {
    #[test]
    fn long_words_are_shortened() {
        let long = "a".repeat(4000);
        let text = super::shorten_long_words(&format!("{long}.xml: not found"));
        assert!(text.chars().count() < 120, "{text}");
        assert!(text.ends_with("a.xml: not found") && text.contains('…'));
        assert_eq!(
            super::shorten_long_words("short words stay"),
            "short words stay"
        );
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
