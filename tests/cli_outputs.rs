//! Output safety (issue 19): no output replaces an input, a config file, another output or a
//! device node; `-` is stdout where the format allows; FIFOs are not read; signals leave no
//! temporary file. Every output flag of every command is run from tests/fixtures/output_flags.tsv
//! (which a unit test in src/paths.rs keeps in step with the CLI's flags).

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{mmm, s};

fn wave() -> PathBuf {
    mmm_testdata::fixture("wave.xml")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// One line of the table.
struct Case {
    command: String,
    flag: String,
    kind: String,
    arguments: String,
}

fn cases() -> Vec<Case> {
    let table = include_str!("fixtures/output_flags.tsv");
    table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.splitn(4, '\t').collect();
            Case {
                command: f[0].into(),
                flag: f[1].into(),
                kind: f[2].into(),
                arguments: f[3].into(),
            }
        })
        .collect()
}

/// The scratch folder of one run: the inputs the table's placeholders name.
struct Scratch {
    dir: tempfile::TempDir,
    input: PathBuf,
    pair: PathBuf,
    db: Option<PathBuf>,
    prim: Option<PathBuf>,
}

impl Scratch {
    fn new() -> Scratch {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("wave.xml");
        std::fs::copy(wave(), &input).unwrap();
        let pair = dir.path().join("pair.xml");
        std::fs::write(&pair, two_motions()).unwrap();
        Scratch {
            dir,
            input,
            pair,
            db: None,
            prim: None,
        }
    }

    fn d(&self) -> &Path {
        self.dir.path()
    }

    /// The handover database of `{DB}`, built once.
    fn db(&mut self) -> PathBuf {
        if let Some(db) = &self.db {
            return db.clone();
        }
        let db = self.d().join("pair.db");
        let out = mmm(&[
            "handover",
            "build",
            s(&self.pair),
            "--passer",
            "passer",
            "--receiver",
            "receiver",
            "-o",
            s(&db),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        self.db = Some(db.clone());
        db
    }

    /// The primitive file of `{PRIM}` (two joints of `{IN}`), learned once.
    fn prim(&mut self) -> PathBuf {
        if let Some(prim) = &self.prim {
            return prim.clone();
        }
        let prim = self.d().join("prim.json");
        let out = mmm(&[
            "primitives",
            "learn",
            s(&self.input),
            "--joints",
            "RSx_joint,REx_joint",
            "-o",
            s(&prim),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        self.prim = Some(prim.clone());
        prim
    }

    /// The arguments of `case` with the output under test `x` (a path without its extension, or
    /// `None` to keep the table's).
    fn args(&mut self, case: &Case, x: &dyn Fn(Option<&str>) -> String) -> Vec<String> {
        let db = if case.arguments.contains("{DB}") {
            s(&self.db()).to_owned()
        } else {
            String::new()
        };
        let prim = if case.arguments.contains("{PRIM}") {
            s(&self.prim()).to_owned()
        } else {
            String::new()
        };
        case.arguments
            .split(' ')
            .map(|word| {
                if word == "{X}" {
                    return x(None);
                }
                if let Some(ext) = word.strip_prefix("{X.").and_then(|w| w.strip_suffix('}')) {
                    return x(Some(ext));
                }
                word.replace("{IN}", s(&self.input))
                    .replace("{PAIR}", s(&self.pair))
                    .replace("{DB}", &db)
                    .replace("{PRIM}", &prim)
                    .replace("{D}", s(self.d()))
            })
            .collect()
    }
}

/// wave.xml with its motion twice, as `passer` and `receiver` (for `mmm handover`).
fn two_motions() -> String {
    let text = std::fs::read_to_string(wave()).unwrap();
    let start = text.find("<Motion ").unwrap();
    let end = text.rfind("</Motion>").unwrap() + "</Motion>".len();
    let motion = &text[start..end];
    let renamed = |name: &str| motion.replacen("name=\"wave\"", &format!("name=\"{name}\""), 1);
    format!(
        "{}{}\n{}{}",
        &text[..start],
        renamed("passer"),
        renamed("receiver"),
        &text[end..]
    )
}

fn run(args: &[String]) -> Output {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    mmm(&refs)
}

/// Every output flag given the input file: exit 2 before any work, the input untouched.
#[test]
fn no_output_flag_may_name_the_input() {
    let mut scratch = Scratch::new();
    for case in cases() {
        // The command's own (first) input.
        let input = if case.arguments.contains("{DB}") {
            scratch.db()
        } else if case.arguments.contains("{PRIM}") {
            scratch.prim()
        } else if case.arguments.contains("{PAIR}") {
            scratch.pair.clone()
        } else {
            scratch.input.clone()
        };
        let before = std::fs::read(&input).unwrap();
        let path = s(&input).to_owned();
        let args = scratch.args(&case, &|_| path.clone());
        let out = run(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "mmm {} {} = the input: {}",
            case.command,
            case.flag,
            stderr(&out)
        );
        assert_eq!(std::fs::read(&input).unwrap(), before, "{args:?}");
        let left: Vec<_> = std::fs::read_dir(scratch.d())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n.to_string_lossy().ends_with(".part"))
            .collect();
        assert!(left.is_empty(), "{args:?}: {left:?}");
    }
}

/// Every file output flag given a device node of its own (made with mknod; needs root): written
/// in place, the node still a device afterwards. Folder outputs refuse a device.
#[cfg(unix)]
#[test]
fn no_output_flag_replaces_a_device() {
    use std::os::unix::fs::FileTypeExt;
    let mut scratch = Scratch::new();
    let mut made = 0;
    for (i, case) in cases().into_iter().enumerate() {
        let base = scratch.d().join(format!("null{i}"));
        let ext = case
            .arguments
            .split(' ')
            .find_map(|w| w.strip_prefix("{X.").and_then(|w| w.strip_suffix('}')))
            .map(str::to_owned);
        let device = match &ext {
            Some(e) => base.with_extension(e),
            None => base.clone(),
        };
        let mknod = Command::new("mknod")
            .arg(&device)
            .args(["c", "1", "3"])
            .stderr(Stdio::null())
            .status();
        if !mknod.is_ok_and(|s| s.success()) {
            eprintln!("mknod failed (not root?): device outputs not tested");
            return;
        }
        made += 1;
        let path = s(&device).to_owned();
        let args = scratch.args(&case, &|_| path.clone());
        let out = run(&args);
        let expected = match case.kind.as_str() {
            "file" | "stdout" => Some(0),
            _ => Some(2),
        };
        assert_eq!(
            out.status.code(),
            expected,
            "mmm {} {} = a device: {}",
            case.command,
            case.flag,
            stderr(&out)
        );
        let meta = std::fs::symlink_metadata(&device).unwrap();
        assert!(
            meta.file_type().is_char_device(),
            "{args:?} replaced the device"
        );
        // A device without an extension cannot choose a format.
        if case.kind == "file" {
            let plain = scratch.d().join(format!("plain{i}"));
            Command::new("mknod")
                .arg(&plain)
                .args(["c", "1", "3"])
                .status()
                .unwrap();
            let path = s(&plain).to_owned();
            let args = scratch.args(&case, &|_| path.clone());
            let out = run(&args);
            if case.command != "handover build" {
                assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
                assert!(stderr(&out).contains("is a device"), "{}", stderr(&out));
            }
            let meta = std::fs::symlink_metadata(&plain).unwrap();
            assert!(meta.file_type().is_char_device(), "{args:?}");
        }
    }
    assert!(made > 0);
    let null = std::fs::metadata("/dev/null").unwrap();
    assert!(
        null.file_type().is_char_device(),
        "/dev/null is no device any more"
    );
}

/// `-` is stdout for the outputs of one format and refused for those whose extension chooses it.
#[test]
fn a_dash_is_stdout_where_the_format_allows() {
    let mut scratch = Scratch::new();
    for case in cases() {
        if case.kind == "dir" {
            continue; // a folder named `-` is nothing special (and not to be made here)
        }
        let args = scratch.args(&case, &|_| "-".to_owned());
        let out = run(&args);
        let what = format!("mmm {} {} -: {}", case.command, case.flag, stderr(&out));
        match case.kind.as_str() {
            "stdout" => {
                assert_eq!(out.status.code(), Some(0), "{what}");
                assert!(!out.stdout.is_empty(), "{what}");
            }
            _ => assert_eq!(out.status.code(), Some(2), "{what}"),
        }
    }
    let out = mmm(&[
        "retarget",
        s(&scratch.input),
        "--robot",
        "g1",
        "-o",
        s(&scratch.d().join("r.csv")),
        "--report",
        "-",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["frames"], 101);
}

#[cfg(unix)]
#[test]
fn outputs_collide_with_configs_and_each_other() {
    let scratch = Scratch::new();
    let d = scratch.d();
    let w = s(&scratch.input);
    let trc = d.join("w.trc");
    assert!(mmm(&["convert", w, "-o", s(&trc)]).status.success());
    let before = std::fs::read(&trc).unwrap();
    let f = d.join("f.xml");
    let robot = d.join("robot.xml");
    std::fs::write(&robot, "<Robot/>").unwrap();
    let map = d.join("map.toml");
    std::fs::write(&map, "units = \"mm\"").unwrap();
    let runs: Vec<Vec<&str>> = vec![
        vec!["convert", s(&trc), "-o", s(&f), "--report", s(&f)],
        vec!["convert", w, "-o", s(&trc), "--calibrate", s(&trc)],
        vec!["convert", w, "-o", s(&trc), "--marker-set", s(&trc)],
        vec![
            "convert",
            w,
            "-o",
            s(&f),
            "--report",
            s(&trc),
            "--marker-set",
            s(&trc),
        ],
        vec![
            "convert",
            w,
            "-o",
            s(&f),
            "--report",
            s(&trc),
            "--mapping",
            s(&trc),
        ],
        vec!["retarget", w, "--robot", "g1", "-o", s(&f), "--report", w],
        vec![
            "retarget",
            w,
            "--robot",
            "g1",
            "-o",
            s(&f),
            "--profile",
            s(&trc),
            "--report",
            s(&trc),
        ],
        vec![
            "retarget",
            w,
            "--robot",
            "g1",
            "-o",
            s(&f),
            "--tcp-errors",
            s(&f),
        ],
        vec!["retarget", w, "--robot", s(&robot), "-o", s(&robot)],
        vec!["view", w, "-o", s(&map), "--mapping", s(&map)],
    ];
    for args in runs {
        let out = mmm(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("refusing") || stderr(&out).contains("both write"));
        assert_eq!(std::fs::read(&trc).unwrap(), before, "{args:?}");
        assert!(!f.exists(), "{args:?}");
    }
    assert_eq!(std::fs::read(&robot).unwrap(), b"<Robot/>");
    assert_eq!(std::fs::read(&map).unwrap(), b"units = \"mm\"");
    // Through a symlink.
    let link = d.join("link.xml");
    std::os::unix::fs::symlink(&scratch.input, &link).unwrap();
    let out = mmm(&["view", w, "-o", s(&d.join("v.html")), "--mapping", s(&link)]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let out = mmm(&[
        "convert",
        s(&link),
        "-o",
        s(&d.join("x.csv")),
        "--report",
        w,
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn batch_outputs_never_replace_inputs() {
    let scratch = Scratch::new();
    let d = scratch.d();
    let before = std::fs::read(&scratch.input).unwrap();
    // The output folder is the input's folder and the format its extension.
    let out = mmm(&["batch", "convert", s(&scratch.input), "-o", s(d)]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("is the input"), "{}", stderr(&out));
    // The summary is an input, or would be one on a rerun.
    let out = mmm(&[
        "batch",
        "convert",
        s(&scratch.input),
        "--format",
        "csv",
        "-o",
        s(&d.join("out")),
        "--summary",
        s(&scratch.input),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = mmm(&[
        "batch",
        "convert",
        s(d),
        "--format",
        "csv",
        "-o",
        s(&d.join("out")),
        "--summary",
        s(&d.join("summary.xml")),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = mmm(&[
        "batch",
        "convert",
        s(&scratch.input),
        "--format",
        "csv",
        "-o",
        s(&d.join("out")),
        "--summary",
        s(&d.join("out/wave.csv")),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert_eq!(std::fs::read(&scratch.input).unwrap(), before);
    assert!(!d.join("out").exists());
}

/// Wait for `child` at most `limit`; kill it and fail if it hangs.
fn wait_for(mut child: std::process::Child, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("mmm still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[cfg(unix)]
#[test]
fn a_fifo_is_not_read() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("in.xml");
    if !Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        return;
    }
    for args in [
        vec!["info", s(&fifo)],
        vec!["validate", s(&fifo)],
        vec!["convert", s(&fifo), "-o", "x.csv"],
        vec![
            "retarget",
            s(&wave()),
            "--robot",
            "g1",
            "-o",
            "x.csv",
            "--profile",
            s(&fifo),
        ],
        vec![
            "handover",
            "evaluate",
            s(&fifo),
            "--passer",
            "a",
            "--receiver",
            "b",
        ],
    ] {
        let child = Command::new(env!("CARGO_BIN_EXE_mmm"))
            .args(&args)
            .current_dir(dir.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let out = wait_for(child, Duration::from_secs(20));
        assert!(!out.status.success(), "{args:?}");
        let text = format!("{}{}", stderr(&out), String::from_utf8_lossy(&out.stdout));
        assert!(
            text.contains("in.xml") && text.contains("not a regular file"),
            "{args:?}: {text}"
        );
    }
}

/// A FIFO as an output is written through, not replaced by a regular file.
#[cfg(unix)]
#[test]
fn a_fifo_output_is_written_through() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("report.json");
    if !Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        return;
    }
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let out = mmm(&[
        "retarget",
        s(&wave()),
        "--robot",
        "g1",
        "-o",
        s(&dir.path().join("r.csv")),
        "--report",
        s(&fifo),
    ]);
    std::thread::sleep(Duration::from_millis(200));
    if !reader.is_finished() {
        // mmm never opened the FIFO: let the reader go (it sees an empty file).
        drop(std::fs::OpenOptions::new().write(true).open(&fifo));
    }
    assert!(out.status.success(), "{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_slice(&reader.join().unwrap()).unwrap();
    assert_eq!(report["frames"], 101);
    let meta = std::fs::symlink_metadata(&fifo).unwrap();
    assert!(meta.file_type().is_fifo());
}

#[test]
fn long_output_names_fit_their_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let name = format!("{}.csv", "n".repeat(250));
    assert_eq!(name.len(), 254);
    let out_path = dir.path().join(&name);
    let out = mmm(&["convert", s(&wave()), "-o", s(&out_path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out_path.is_file());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn too_many_jobs_are_capped_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let out = mmm(&[
        "batch",
        "convert",
        s(&wave()),
        "--format",
        "csv",
        "-o",
        s(&dir.path().join("out")),
        "--jobs",
        "100000",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("--jobs 100000: using"),
        "{}",
        stderr(&out)
    );
}

/// A capture of `frames` frames of 40 markers, as TRC.
fn big_trc(path: &Path, frames: usize) {
    use std::fmt::Write;
    let markers = 40;
    let mut t = String::new();
    writeln!(t, "PathFileType\t4\t(X/Y/Z)\tbig.trc").unwrap();
    writeln!(t, "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames").unwrap();
    writeln!(t, "100\t100\t{frames}\t{markers}\tmm\t100\t1\t{frames}").unwrap();
    let names: Vec<String> = (0..markers).map(|m| format!("M{m}\t\t")).collect();
    writeln!(t, "Frame#\tTime\t{}", names.join("\t")).unwrap();
    let axes: Vec<String> = (1..=markers).map(|m| format!("X{m}\tY{m}\tZ{m}")).collect();
    writeln!(t, "\t\t{}", axes.join("\t")).unwrap();
    writeln!(t).unwrap();
    for f in 0..frames {
        write!(t, "{}\t{:.3}", f + 1, f as f64 / 100.0).unwrap();
        for m in 0..markers {
            // Spread along y, OpenSim's up axis, as a standing subject's markers are.
            write!(t, "\t{}.25\t{}.5\t{}.125", m, m * 10 + f % 7, f % 100).unwrap();
        }
        t.push('\n');
    }
    std::fs::write(path, t).unwrap();
}

fn temps(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".part"))
        .collect()
}

fn kill(pid: u32, signal: &str) {
    Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
}

/// `mmm convert` stopped by SIGINT / SIGTERM while its temporary file exists: the file is removed,
/// exit 130 / 143.
#[cfg(unix)]
#[test]
fn a_signal_removes_the_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("big.trc");
    big_trc(&input, 60_000);
    let mut seen = 0;
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let out_dir = dir.path().join(format!("out{code}"));
        std::fs::create_dir(&out_dir).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_mmm"))
            .args(["convert", s(&input), "--markers-only", "-o"])
            .arg(out_dir.join("big.xml"))
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pid = child.id();
        let start = Instant::now();
        let mut signalled = false;
        let mut child = child;
        while child.try_wait().unwrap().is_none() && start.elapsed() < Duration::from_secs(60) {
            if !temps(&out_dir).is_empty() {
                kill(pid, signal);
                signalled = true;
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let out = wait_for(child, Duration::from_secs(60));
        if signalled {
            seen += 1;
            assert_eq!(out.status.code(), Some(code), "{}", stderr(&out));
            assert!(temps(&out_dir).is_empty(), "{:?}", temps(&out_dir));
        }
    }
    assert!(seen > 0, "the conversion never showed its temporary file");
}

/// `mmm batch` on SIGINT: no new file, the running one finished, the summary written with the
/// rest `cancelled`, exit 130, no temporary file.
#[cfg(unix)]
#[test]
fn an_interrupted_batch_writes_its_summary_and_says_how_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("in");
    std::fs::create_dir(&inputs).unwrap();
    for i in 0..6 {
        big_trc(&inputs.join(format!("t{i}.trc")), 20_000);
    }
    let out_dir = dir.path().join("out");
    let summary = dir.path().join("summary.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mmm"))
        .args([
            "batch",
            "convert",
            s(&inputs),
            "--markers-only",
            "--jobs",
            "1",
            "-o",
        ])
        .arg(&out_dir)
        .arg("--summary")
        .arg(&summary)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() && start.elapsed() < Duration::from_secs(60) {
        let done = std::fs::read_dir(&out_dir).map_or(0, |d| {
            d.filter_map(|e| e.ok())
                .filter(|e| e.path().extension().is_some_and(|x| x == "xml"))
                .count()
        });
        if done >= 1 {
            kill(child.id(), "-INT");
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let out = wait_for(child, Duration::from_secs(120));
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{text}");
    assert!(
        text.contains("interrupted after")
            && text.contains("of 6 files")
            && text.contains("--resume"),
        "{text}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let statuses: Vec<&str> = summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["status"].as_str().unwrap())
        .collect();
    assert_eq!(statuses.len(), 6);
    assert!(statuses.contains(&"cancelled"), "{statuses:?}");
    assert!(temps(&out_dir).is_empty());
    for (file, status) in summary["files"].as_array().unwrap().iter().zip(&statuses) {
        let output = PathBuf::from(file["output"].as_str().unwrap());
        let written = *status == "ok" || *status == "warnings";
        assert_eq!(output.exists(), written, "{file}");
    }
    // The rerun does the rest.
    let out = mmm(&[
        "batch",
        "convert",
        s(&inputs),
        "--markers-only",
        "--resume",
        "-o",
        s(&out_dir),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn messages_say_what_is_wrong_before_reading_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let wave = wave();
    let w = s(&wave);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["convert", w, "-o", "out.foo"],
            "(known: .xml, .csv, .c3d, .bvh, .mcap, .trc, .npz)",
        ),
        (vec!["convert", w, "-o", "out"], "no extension"),
        (vec!["convert", w, "-o", s(d)], "is a directory"),
        (
            vec!["retarget", w, "--robot", "g1", "-o", "r.bvh"],
            "(known: .xml, .csv, .npz)",
        ),
        (vec!["plot", w, "-o", "p.pdf"], "(known: .svg, .png)"),
        (
            vec!["convert", "missing.xml", "-o", "out.foo"],
            "cannot write .foo",
        ),
    ];
    for (args, expected) in cases {
        let out = mmm(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(expected),
            "{args:?}: {}",
            stderr(&out)
        );
    }
    // No doubled text: writing into a folder that is a file.
    let file = d.join("file");
    std::fs::write(&file, "x").unwrap();
    let out = mmm(&["convert", w, "-o", s(&file.join("out.csv"))]);
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains("out.csv") && text.contains("is not a directory"),
        "{text}"
    );
    let out = mmm(&["convert", w, "-o", s(&d.join("missing/out.csv"))]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("does not exist"), "{}", stderr(&out));
    // A library error wrapping an I/O error: said once, naming the file.
    let out = mmm(&["info", s(d)]);
    let text = stderr(&out);
    assert!(
        text.contains(s(d)) && text.matches("directory").count() == 1,
        "{text}"
    );
}

#[test]
fn negative_heights_are_values_and_captures_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let wave = wave();
    let w = s(&wave);
    let out = mmm(&[
        "convert",
        w,
        "-o",
        s(&d.join("a.csv")),
        "--csv",
        "joint-positions",
        "--height",
        "-1.75",
    ]);
    let text = stderr(&out);
    assert!(!text.contains("unexpected argument"), "{text}");
    let trc = d.join("w.trc");
    assert!(mmm(&["convert", w, "-o", s(&trc)]).status.success());
    // A capture is fitted before it is retargeted (issue 15); the other commands name it.
    let robot = d.join("r.csv");
    let out = mmm(&["retarget", s(&trc), "--robot", "g1", "-o", s(&robot)]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
    assert!(robot.is_file());
    for args in [
        vec!["plot", s(&trc), "-o", s(&d.join("p.svg"))],
        vec!["validate", s(&trc)],
    ] {
        let out = mmm(&args);
        assert!(!out.status.success(), "{args:?}");
        let text = format!("{}{}", stderr(&out), String::from_utf8_lossy(&out.stdout));
        assert!(text.contains("a capture file"), "{args:?}: {text}");
        assert!(
            !text.contains("outside the root element"),
            "{args:?}: {text}"
        );
    }
    let empty = d.join("empty.xml");
    std::fs::write(&empty, "").unwrap();
    let mut utf16 = vec![0xFF, 0xFE];
    for unit in "<MMM version=\"2.0\"></MMM>".encode_utf16() {
        utf16.extend(unit.to_le_bytes());
    }
    let wide = d.join("wide.xml");
    std::fs::write(&wide, utf16).unwrap();
    for (file, expected) in [(&empty, "empty"), (&wide, "UTF-16")] {
        let out = mmm(&[
            "convert",
            s(file),
            "-o",
            s(&d.join("x.csv")),
            "--csv",
            "angles",
        ]);
        let text = stderr(&out);
        assert!(
            text.contains(expected) && !text.contains("only markers"),
            "{text}"
        );
    }
}
