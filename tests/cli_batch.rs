//! `mmm batch`: over the whole shared corpus (broken files included), killed and resumed, sharded;
//! exit codes, `--fail-fast` and patterns on the repo's own fixture.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use serde_json::Value;

mod common;
use common::{mmm, s};

/// Every regular file below `dir` with its bytes, by path relative to `dir`.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path.strip_prefix(root).unwrap().to_path_buf();
                match std::fs::read(&path) {
                    Ok(bytes) => {
                        out.insert(rel, bytes);
                    }
                    // A temp file the running batch renamed between listing and reading.
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => panic!("{}: {e}", path.display()),
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn is_temp(path: &Path) -> bool {
    let name = path.file_name().unwrap().to_string_lossy();
    name.starts_with('.') && name.ends_with(".part")
}

fn summary(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).expect("summary written")).expect("summary JSON")
}

fn files(summary: &Value) -> &Vec<Value> {
    summary["files"].as_array().expect("files")
}

fn status_of<'a>(summary: &'a Value, input_suffix: &str) -> &'a str {
    files(summary)
        .iter()
        .find(|f| f["input"].as_str().unwrap().ends_with(input_suffix))
        .unwrap_or_else(|| panic!("{input_suffix} not among the inputs"))["status"]
        .as_str()
        .unwrap()
}

fn batch_csv(inputs: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "batch",
        "convert",
        s(inputs),
        "-o",
        s(out),
        "--format",
        "csv",
    ];
    args.extend_from_slice(extra);
    mmm(&args)
}

#[test]
fn batch_over_the_corpus_records_broken_files_and_converts_the_rest() {
    let Some(corpus) = mmm_testdata::corpus("") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let summary_path = dir.path().join("summary.json");
    let run = batch_csv(&corpus, &out, &["--summary", s(&summary_path), "-j", "2"]);
    assert_eq!(run.status.code(), Some(1), "some corpus files are broken");
    let summary = summary(&summary_path);
    let keys: Vec<&str> = summary
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys,
        [
            "inputs",
            "succeeded",
            "failed",
            "warnings",
            "warnings_by_kind",
            "seconds",
            "files"
        ]
    );
    let files = files(&summary);
    assert_eq!(summary["inputs"].as_u64(), Some(files.len() as u64));
    assert!(files.len() > 800, "{} inputs", files.len());
    for broken in [
        "text/btkdata/Input/TRCSamples/Truncated.trc",
        "c3d/c3d.org/sample_18/bad_parameter_section.c3d",
    ] {
        assert_eq!(status_of(&summary, broken), "failed", "{broken}");
    }
    // Robot and model files beside the motions are no inputs: skipped with their reason.
    for model in ["mmm/model_original/mmm.xml", "mjcf/unitree_g1/g1.xml"] {
        assert_eq!(status_of(&summary, model), "skipped", "{model}");
    }
    for good in [
        "mmm/legacy_kitml/00001_mmm.xml",
        "c3d/generated/pyc3d_70000frames_int.c3d",
        "text/opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc",
        "text/reiv27-biomechanics/data/Measurement1.tsv",
    ] {
        assert_eq!(status_of(&summary, good), "ok", "{good}");
    }
    let outputs = tree(&out);
    for f in files {
        let output = PathBuf::from(f["output"].as_str().unwrap());
        let written = output.is_file();
        match f["status"].as_str().unwrap() {
            "ok" => {
                assert!(written, "{output:?}");
                assert!(
                    f["error"].is_null() && f["frames"].as_u64().is_some(),
                    "{f}"
                );
            }
            // A guess the file left open (the unit of a BVH file) is a warning; its output is written.
            "warnings" => {
                assert!(written, "{output:?}");
                assert!(!f["error"].as_str().unwrap().is_empty(), "{f}");
            }
            "failed" => {
                assert!(!written, "failed file has an output: {output:?}");
                assert!(!f["error"].as_str().unwrap().is_empty());
            }
            // Tables picked by their extension whose first bytes are no capture: the provenance
            // lists, the raw KTH wrench and pose tables.
            "skipped" => {
                assert!(!written, "skipped file has an output: {output:?}");
                assert!(!f["error"].as_str().unwrap().is_empty(), "{f}");
            }
            other => panic!("unexpected status {other}: {f}"),
        }
    }
    let ok = files
        .iter()
        .filter(|f| f["status"] == "ok" || f["status"] == "warnings")
        .count();
    assert_eq!(
        outputs.len(),
        ok,
        "one output per converted file, no temp files"
    );
    assert_eq!(summary["succeeded"].as_u64(), Some(ok as u64));
    // The batch writes what `mmm convert` writes.
    let single = dir.path().join("single.csv");
    let input = corpus.join("mmm/legacy_kitml/00001_mmm.xml");
    assert!(mmm(&["convert", s(&input), "-o", s(&single)])
        .status
        .success());
    assert_eq!(
        std::fs::read(&single).unwrap(),
        outputs[Path::new("mmm/legacy_kitml/00001_mmm.csv")]
    );
}

#[test]
fn killed_batch_resumed_gives_the_outputs_of_one_clean_run() {
    let Some(corpus) = mmm_testdata::corpus("") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let clean = dir.path().join("clean");
    batch_csv(&corpus, &clean, &["-q"]);
    let clean_tree = tree(&clean);

    let resumed = dir.path().join("resumed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mmm"))
        .args(["batch", "convert", s(&corpus), "-o", s(&resumed)])
        .args(["--format", "csv", "-j", "1", "-q"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn mmm batch");
    let deadline = Instant::now() + Duration::from_secs(120);
    while tree(&resumed).len() < 40 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().expect("kill -9"); // SIGKILL on Unix
    let status = child.wait().unwrap();
    assert!(!status.success(), "the batch finished before it was killed");
    let partial = tree(&resumed);
    assert!(partial.len() < clean_tree.len(), "killed midway");
    for (rel, bytes) in &partial {
        if !is_temp(rel) {
            assert_eq!(Some(bytes), clean_tree.get(rel), "partial output {rel:?}");
        }
    }

    let summary_path = dir.path().join("resume.json");
    batch_csv(
        &corpus,
        &resumed,
        &["--resume", "-q", "--summary", s(&summary_path)],
    );
    let after = tree(&resumed);
    assert_eq!(
        after.keys().collect::<Vec<_>>(),
        clean_tree.keys().collect::<Vec<_>>(),
        "same files, temporary files of the killed run removed"
    );
    assert!(
        after == clean_tree,
        "resumed outputs differ from a clean run"
    );
    let skipped = files(&summary(&summary_path))
        .iter()
        .filter(|f| f["status"] == "skipped")
        .count();
    let kept = partial.keys().filter(|rel| !is_temp(rel)).count();
    assert!(
        skipped >= kept && kept > 0,
        "{skipped} outputs skipped, {kept} kept from the killed run"
    );
}

#[test]
fn shards_cover_every_input_exactly_once() {
    let Some(text) = mmm_testdata::corpus("text") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let inputs_of = |shard: &str| -> Vec<String> {
        let summary_path = dir.path().join(format!("{}.json", shard.replace('/', "-")));
        let out = dir.path().join(shard.replace('/', "-"));
        batch_csv(
            &text,
            &out,
            &["--shard", shard, "-q", "--summary", s(&summary_path)],
        );
        files(&summary(&summary_path))
            .iter()
            .map(|f| f["input"].as_str().unwrap().to_string())
            .collect()
    };
    let all = inputs_of("0/1");
    assert!(all.len() >= 20, "{all:?}");
    let mut union: Vec<String> = (0..3).flat_map(|i| inputs_of(&format!("{i}/3"))).collect();
    let sizes: Vec<usize> = (0..3).map(|i| inputs_of(&format!("{i}/3")).len()).collect();
    assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
    union.sort();
    assert_eq!(union, all, "each input in exactly one shard");
    let bad = mmm(&["batch", "convert", s(&text), "-o", "x", "--shard", "3/3"]);
    assert_eq!(bad.status.code(), Some(2));
}

/// A folder with two copies of the fixture and a broken file.
fn small_batch() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("in");
    std::fs::create_dir_all(inputs.join("sub")).unwrap();
    let wave = mmm_testdata::fixture("wave.xml");
    std::fs::copy(&wave, inputs.join("a.xml")).unwrap();
    std::fs::copy(&wave, inputs.join("sub/b.xml")).unwrap();
    (dir, inputs)
}

#[test]
fn exit_codes_say_ok_warnings_or_failed() {
    let (dir, inputs) = small_batch();
    let out = dir.path().join("out");
    let ok = mmm(&["batch", "convert", s(&inputs), "-o", s(&out), "-q"]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(out.join("a.xml").is_file() && out.join("sub/b.xml").is_file());

    // Legacy files cannot hold markers: dropped with a warning.
    let legacy = dir.path().join("legacy");
    let warned = mmm(&[
        "batch",
        "export",
        s(&inputs),
        "-o",
        s(&legacy),
        "--format",
        "xml",
        "--legacy",
    ]);
    assert_eq!(warned.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&warned.stderr).contains("MoCapMarker"));

    std::fs::write(inputs.join("broken.xml"), "<MMM><Motion").unwrap();
    let summary_path = dir.path().join("s.json");
    let failed = mmm(&[
        "batch",
        "convert",
        s(&inputs),
        "-o",
        s(&out),
        "-q",
        "--summary",
        s(&summary_path),
    ]);
    assert_eq!(failed.status.code(), Some(1));
    let summary = summary(&summary_path);
    assert_eq!(summary["failed"], 1);
    assert_eq!(summary["succeeded"], 2);
    assert!(String::from_utf8_lossy(&failed.stderr).contains("broken.xml"));
}

#[test]
fn fail_fast_stops_after_the_first_failure() {
    let (dir, inputs) = small_batch();
    std::fs::write(inputs.join("0-broken.xml"), "not xml").unwrap();
    let summary_path = dir.path().join("s.json");
    let out = dir.path().join("out");
    let run = mmm(&[
        "batch",
        "convert",
        s(&inputs),
        "-o",
        s(&out),
        "-q",
        "-j",
        "1",
        "--fail-fast",
        "--summary",
        s(&summary_path),
    ]);
    assert_eq!(run.status.code(), Some(1));
    let statuses: Vec<String> = files(&summary(&summary_path))
        .iter()
        .map(|f| f["status"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(statuses, ["failed", "cancelled", "cancelled"]);
    assert!(tree(&out).is_empty());
}

#[test]
fn patterns_mirror_below_their_literal_prefix() {
    let (dir, inputs) = small_batch();
    let out = dir.path().join("out");
    let pattern = format!("{}/**/*.xml", s(&inputs));
    let run = mmm(&[
        "batch",
        "export",
        &pattern,
        "-o",
        s(&out),
        "--format",
        "csv",
        "-q",
    ]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let written: Vec<PathBuf> = tree(&out).into_keys().collect();
    assert_eq!(written, [PathBuf::from("a.csv"), "sub/b.csv".into()]);
    // Rerun with --resume: nothing to do, same outputs; what a killed writer of a.csv left goes.
    let stale = out.join(".a.csv.mmm-AbC123.part");
    std::fs::write(&stale, "half").unwrap();
    std::fs::write(out.join("notes.part"), "mine").unwrap();
    let again = mmm(&[
        "batch",
        "export",
        &pattern,
        "-o",
        s(&out),
        "--format",
        "csv",
        "-q",
        "--resume",
    ]);
    assert_eq!(again.status.code(), Some(0));
    assert!(!stale.exists() && out.join("notes.part").exists());
}

#[test]
fn retarget_and_export_run_per_file_and_refuse_a_shared_report() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir_all(&input).unwrap();
    let wave = mmm_testdata::fixture("wave.xml");
    std::fs::copy(&wave, input.join("a.xml")).unwrap();
    std::fs::copy(&wave, input.join("b.xml")).unwrap();
    let robots = dir.path().join("g1");
    let out = mmm(&[
        "batch",
        "retarget",
        s(&input),
        "-o",
        s(&robots),
        "--robot",
        "g1",
        "-q",
    ]);
    assert!(out.status.success(), "{out:?}");
    for name in ["a.xml", "b.xml"] {
        let text = std::fs::read_to_string(robots.join(name)).unwrap();
        assert!(text.contains("g1"), "{name} is a G1 motion");
    }
    let bvh = dir.path().join("bvh");
    let out = mmm(&[
        "batch",
        "export",
        s(&input),
        "-o",
        s(&bvh),
        "--format",
        "bvh",
        "-q",
    ]);
    assert!(out.status.success(), "{out:?}");
    assert!(std::fs::read_to_string(bvh.join("a.bvh"))
        .unwrap()
        .starts_with("HIERARCHY"));
    let report = dir.path().join("r.json");
    let out = mmm(&[
        "batch",
        "retarget",
        s(&input),
        "-o",
        s(&robots),
        "--robot",
        "g1",
        "--report",
        s(&report),
    ]);
    assert_eq!(out.status.code(), Some(2), "a usage error");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--summary"));
}

/// A TRC of one marker over `frames` frames, y up (OpenSim's convention).
fn tiny_trc(path: &Path, frames: usize) {
    let mut t = String::from(
        "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n",
    );
    t += &format!("100\t100\t{frames}\t1\tmm\nFrame#\tTime\tM\t\t\n\t\tX1\tY1\tZ1\n");
    for f in 0..frames {
        t += &format!("{}\t{}\t1\t{}\t3\n", f + 1, f as f64 / 100.0, 1000 + f);
    }
    std::fs::write(path, t).unwrap();
}

#[test]
fn several_roots_keep_their_subtrees_and_non_captures_are_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    std::fs::create_dir_all(a.join("deep")).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    tiny_trc(&a.join("x.trc"), 3);
    tiny_trc(&b.join("x.trc"), 4);
    std::fs::write(
        b.join("SOURCES.tsv"),
        "file\trepo\tlicence\nx.trc\tsomewhere\tMIT\n",
    )
    .unwrap();
    // A robot model beside the motions: no input, skipped.
    std::fs::write(
        b.join("robot.xml"),
        "<?xml version='1.0'?>\n<Robot Type='r'/>\n",
    )
    .unwrap();
    // A broken capture in a folder of its own: it fails and leaves no empty folder.
    std::fs::write(a.join("deep/broken.trc"), "PathFileType\t4\n").unwrap();
    let out = dir.path().join("out");
    let summary_path = dir.path().join("summary.json");
    let run = mmm(&[
        "batch",
        "convert",
        s(&a),
        s(&b),
        "-o",
        s(&out),
        "--format",
        "csv",
        "--csv",
        "markers",
        "--summary",
        s(&summary_path),
    ]);
    assert_eq!(
        run.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(out.join("a/x.csv").is_file() && out.join("b/x.csv").is_file());
    // A fit in a batch: its RMS is in the summary.
    let fits = dir.path().join("fits");
    let fit_summary = dir.path().join("fit-summary.json");
    let wave = mmm_testdata::fixture("wave.xml");
    let run = mmm(&[
        "batch",
        "convert",
        s(&wave),
        "-o",
        s(&fits),
        "--marker-set",
        "kit",
        "--summary",
        s(&fit_summary),
    ]);
    assert!(
        matches!(run.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rms = files(&summary(&fit_summary))[0]["rms_mm_mean"].as_f64();
    assert!(rms.is_some_and(|r| r < 1.0), "{rms:?}");
    assert!(
        !out.join("a/deep").exists(),
        "an empty folder for a failed file"
    );
    let summary = summary(&summary_path);
    assert_eq!(status_of(&summary, "SOURCES.tsv"), "skipped");
    assert_eq!(status_of(&summary, "robot.xml"), "skipped");
    assert_eq!(status_of(&summary, "broken.trc"), "failed");
    // Two inputs of one folder that would write one output: refused before any work.
    tiny_trc(&a.join("x.TRC.trc"), 2);
    std::fs::copy(a.join("x.trc"), a.join("y.trc")).unwrap();
    std::fs::write(a.join("y.tsv"), "NO_OF_FRAMES\t1\n").unwrap();
    let out2 = dir.path().join("out2");
    let run = mmm(&[
        "batch",
        "convert",
        s(&a),
        "-o",
        s(&out2),
        "--format",
        "csv",
        "--csv",
        "markers",
    ]);
    assert_eq!(
        run.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(String::from_utf8_lossy(&run.stderr).contains("y."));
    assert!(!out2.join("x.csv").exists());
}
