//! Every file a command line names, checked before any work: outputs must not be an input, a
//! config file or another output of the same run; outputs that choose their format by extension
//! must have a known one; inputs must be regular files (a FIFO would block the reader forever).
//!
//! The paths are taken from clap's matches by [`role`], one table for every command: each
//! `PathBuf` argument of the CLI has a role there (a unit test walks the command tree to make sure
//! a new flag cannot be forgotten), so no command collects its own.

use std::path::PathBuf;

use clap::{ArgMatches, Command};

pub use mmm::io::guard::Role;
use mmm::io::guard::{self, GuardError, NamedPath};

/// Formats of `mmm convert -o` and of `mmm batch convert --format` (one list, so a new format
/// is added once).
pub const CONVERT_FORMATS: &[&str] = &["xml", "csv", "c3d", "bvh", "mcap", "trc", "npz"];
/// Formats of `mmm retarget -o` and `mmm batch retarget --format`.
pub const RETARGET_FORMATS: &[&str] = &["xml", "csv", "npz"];
/// Formats of `mmm plot -o`.
pub const PLOT_FORMATS: &[&str] = &["svg", "png"];
/// What `mmm handover build|evaluate` take from folders.
const HANDOVER_FOLDER_FILES: &[&str] = &["xml", "csv"];

/// The role of argument `id` of `command` (`"convert"`, `"batch retarget"`, …); `None` for
/// arguments that are no paths.
pub fn role(command: &str, id: &str) -> Option<Role> {
    let one = |formats| Role::Output {
        formats: Some(formats),
        stdout: false,
    };
    let any = |stdout| Role::Output {
        formats: None,
        stdout,
    };
    let batch = command.starts_with("batch ");
    Some(match (command, id) {
        (_, "input" | "file" | "files" | "db" | "observed" | "config") => {
            Role::Input { folders: None }
        }
        ("handover build" | "handover evaluate", "motions" | "test") => Role::Input {
            folders: Some(HANDOVER_FOLDER_FILES),
        },
        // Folders and patterns; the batch checks its outputs against the files it lists.
        (_, "inputs") if batch => Role::Input { folders: Some(&[]) },
        // `mmm view A B …` and the reports it plots under the view.
        ("view", "inputs" | "report") => Role::Input { folders: None },
        (_, "mapping" | "profile" | "calibrate") => Role::Config,
        (_, "marker_set" | "robot") => Role::NameOrConfig,
        ("convert", "output") => one(CONVERT_FORMATS),
        ("retarget", "output") => one(RETARGET_FORMATS),
        ("plot", "output") => one(PLOT_FORMATS),
        ("handover synthesize", "output") => one(&["xml"]),
        ("keypoints", "output") => one(&["xml"]),
        ("primitives learn" | "primitives segment", "output") => one(&["json"]),
        ("primitives reproduce", "output") => one(&["xml", "csv"]),
        ("primitives reproduce", "start" | "goal") => Role::Config,
        ("view", "output") => any(true),
        // The build prints its summary on stdout.
        ("handover build", "output") => any(false),
        ("demo", "output") => Role::OutputDir,
        (_, "output") if batch => Role::OutputDir,
        (_, "report" | "tcp_errors" | "summary") => any(true),
        _ => return None,
    })
}

/// Check the paths of the subcommand `matches` holds (`cli` is the whole command tree).
pub fn check(cli: &Command, matches: &ArgMatches) -> anyhow::Result<()> {
    let (name, command, matches) = subcommand(cli, matches);
    let named = collect(&name, command, matches);
    guard::check(&named).map_err(|e| match e {
        GuardError::Refused(message) => crate::exit::usage(message),
        GuardError::Unreadable(e) => e.into(),
    })
}

/// The innermost subcommand: its name path (`"handover build"`), definition and matches.
fn subcommand<'a>(
    cli: &'a Command,
    matches: &'a ArgMatches,
) -> (String, &'a Command, &'a ArgMatches) {
    let mut names = Vec::new();
    let (mut command, mut matches) = (cli, matches);
    while let Some((name, sub)) = matches.subcommand() {
        let Some(def) = command.find_subcommand(name) else {
            break;
        };
        names.push(name.to_owned());
        command = def;
        matches = sub;
    }
    (names.join(" "), command, matches)
}

fn collect(name: &str, command: &Command, matches: &ArgMatches) -> Vec<NamedPath> {
    let mut named = Vec::new();
    for arg in command.get_arguments() {
        let id = arg.get_id().as_str();
        let Some(role) = role(name, id) else {
            continue;
        };
        let Ok(Some(values)) = matches.try_get_raw(id) else {
            continue;
        };
        let flag = match (arg.get_short(), arg.get_long()) {
            (Some(s), _) => format!("-{s}"),
            (None, Some(l)) => format!("--{l}"),
            (None, None) => guard::INPUT_LABEL.to_owned(),
        };
        for value in values {
            named.push(NamedPath::new(&flag, PathBuf::from(value), role));
        }
    }
    named
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::exit::UsageError;
    use clap::CommandFactory;
    use std::any::TypeId;

    #[test]
    fn convert_formats_are_the_exports() {
        let exports = mmm_converters::export::OutputFormat::ALL.map(|f| f.extension());
        assert_eq!(CONVERT_FORMATS, exports);
    }

    /// `(command, flag)` of every argument of the CLI, with its definition.
    fn walk(command: &Command, name: &str, found: &mut Vec<(String, clap::Arg)>) {
        for arg in command.get_arguments() {
            found.push((name.to_owned(), arg.clone()));
        }
        for sub in command.get_subcommands() {
            let path = if name.is_empty() {
                sub.get_name().to_owned()
            } else {
                format!("{name} {}", sub.get_name())
            };
            walk(sub, &path, found);
        }
    }

    fn all_args() -> Vec<(String, clap::Arg)> {
        let mut found = Vec::new();
        walk(&crate::Cli::command(), "", &mut found);
        found
    }

    fn flag(arg: &clap::Arg) -> String {
        match (arg.get_short(), arg.get_long()) {
            (Some(s), _) => format!("-{s}"),
            (None, Some(l)) => format!("--{l}"),
            (None, None) => guard::INPUT_LABEL.to_owned(),
        }
    }

    #[test]
    fn every_path_argument_has_a_role() {
        let mut paths = 0;
        for (command, arg) in all_args() {
            let is_path = arg.get_value_parser().type_id() == TypeId::of::<PathBuf>();
            let id = arg.get_id().as_str();
            if is_path {
                paths += 1;
                assert!(
                    role(&command, id).is_some(),
                    "`mmm {command}` {id}: a path argument without a role in paths::role"
                );
            }
        }
        assert!(
            paths > 30,
            "{paths} path arguments: is the type test still right?"
        );
    }

    /// The table the end-to-end tests run every output flag from (tests/cli_outputs.rs) lists
    /// exactly the output flags of the CLI.
    #[test]
    fn the_output_table_lists_every_output_flag() {
        let mut from_cli: Vec<String> = all_args()
            .into_iter()
            .filter(|(command, arg)| {
                matches!(
                    role(command, arg.get_id().as_str()),
                    Some(Role::Output { .. } | Role::OutputDir)
                )
            })
            .map(|(command, arg)| format!("{command}\t{}", flag(&arg)))
            .collect();
        from_cli.sort();
        let table = include_str!("../tests/fixtures/output_flags.tsv");
        let mut listed: Vec<String> = table
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| l.splitn(3, '\t').take(2).collect::<Vec<_>>().join("\t"))
            .collect();
        listed.sort();
        listed.dedup();
        assert_eq!(
            from_cli, listed,
            "tests/fixtures/output_flags.tsv must list every output flag (command<TAB>flag<TAB>arguments)"
        );
    }

    fn check_args(args: &[&str]) -> anyhow::Result<()> {
        let cli = crate::Cli::command();
        let matches = cli.clone().try_get_matches_from(args).unwrap();
        check(&cli, &matches)
    }

    fn is_usage(result: anyhow::Result<()>) -> String {
        let e = result.unwrap_err();
        assert!(e.downcast_ref::<UsageError>().is_some(), "{e:#}");
        format!("{e:#}")
    }

    /// The role table and the guard together (the guard's cases are tested in mmm::io::guard).
    #[test]
    fn an_output_naming_an_input_is_a_usage_error() {
        let dir = tempfile::tempdir().unwrap();
        let w = dir.path().join("w.xml");
        std::fs::write(&w, "<MMM/>").unwrap();
        let w = w.to_str().unwrap();
        let f = dir.path().join("f.xml");
        let f = f.to_str().unwrap();
        let args = [
            "mmm", "retarget", w, "--robot", "g1", "-o", f, "--report", w,
        ];
        let m = is_usage(check_args(&args));
        assert!(m.contains("--report") && m.contains("is the input"), "{m}");
        let m = is_usage(check_args(&[
            "mmm",
            "convert",
            f,
            "-o",
            w,
            "--calibrate",
            w,
        ]));
        assert!(m.contains("--calibrate"), "{m}");
        let m = is_usage(check_args(&["mmm", "convert", w, "-o", "out"]));
        assert!(
            m.contains("no extension") && m.contains(".bvh, .mcap, .trc"),
            "{m}"
        );
        assert!(check_args(&["mmm", "convert", w, "-o", f, "--report", "-"]).is_ok());
    }

    #[test]
    fn a_fifo_input_is_refused_before_it_is_opened() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("in.xml");
        if !std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success())
        {
            return;
        }
        let e = check_args(&["mmm", "info", fifo.to_str().unwrap()]).unwrap_err();
        let m = format!("{e:#}");
        assert!(
            m.contains("in.xml") && m.contains("not a regular file"),
            "{m}"
        );
        assert!(mmm::io::require_regular(&fifo).is_err());
    }
}
