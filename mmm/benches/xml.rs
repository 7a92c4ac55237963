//! MMM XML read and write throughput on a large file: a corpus motion repeated to ≥ 50 MB.
//!
//! `cargo bench -p mmm --bench xml`. The large file is written to `target/bench-data/` (or
//! `$MMM_BENCH_DATA`), where `benches/python/etree_parse.py` times Python's `xml.etree` on the same
//! bytes for the side-by-side figure in BENCHMARKS.md.
//!
//! `mmm_xml_motions`: the file `benches/python/bench_python.py` reads with `mmm.read` (the Cut
//! file's 9 motions repeated as text, 315 motions, 53 MB) on one thread and in pieces on the
//! machine's cores.

use std::path::PathBuf;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const SOURCE: &str = "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml";
const TARGET_BYTES: usize = 50 << 20;

/// The corpus file with its motions repeated (renamed) until the document is ≥ 50 MB.
fn large_document() -> Option<(PathBuf, Vec<u8>)> {
    let source = mmm_testdata::corpus(SOURCE)?;
    let dir = bench_dir();
    let path = dir.join("mmm_large.xml");
    if let Ok(bytes) = std::fs::read(&path) {
        return Some((path, bytes));
    }
    let file = mmm::xml::read(&source).expect("corpus file reads");
    let one = std::fs::metadata(&source).expect("size").len() as usize;
    let copies = TARGET_BYTES.div_ceil(one);
    let mut large = file.clone();
    large.motions.clear();
    for c in 0..copies {
        for m in &file.motions {
            let mut m = m.clone();
            m.name = format!("{}_{c}", m.name);
            large.motions.push(m);
        }
    }
    let mut bytes = Vec::new();
    mmm::xml::write(&large, &mut bytes, mmm::Format::V2).expect("write");
    std::fs::write(&path, &bytes).expect("write bench data");
    Some((path, bytes))
}

/// The document `benches/python/bench_python.py` makes: the Cut file's text with its motions
/// repeated (renamed `<name>_<copy>`) until it is ≥ 50 MB.
fn python_document() -> Option<(PathBuf, Vec<u8>)> {
    let source = mmm_testdata::corpus(SOURCE)?;
    let path = bench_dir().join("mmm_large_python.xml");
    if let Ok(bytes) = std::fs::read(&path) {
        return Some((path, bytes));
    }
    let text = std::fs::read_to_string(source).expect("corpus file reads");
    let start = text.find("<Motion ").expect("a motion");
    let end = text.rfind("</Motion>").expect("a motion's end") + "</Motion>".len();
    let motions = &text[start..end];
    let copies = TARGET_BYTES.div_ceil(text.len());
    let body: Vec<String> = (0..copies).map(|c| renamed(motions, c)).collect();
    let bytes = [&text[..start], &body.join("\n"), &text[end..]]
        .concat()
        .into_bytes();
    std::fs::write(&path, &bytes).expect("write bench data");
    Some((path, bytes))
}

/// `motions` with `_<copy>` after the name of every `<Motion …>` tag.
fn renamed(motions: &str, copy: usize) -> String {
    let mut out = String::with_capacity(motions.len() + 64);
    let mut rest = motions;
    while let Some(tag) = rest.find("<Motion ") {
        let name = rest[tag..]
            .find('>')
            .and_then(|close| rest[tag..tag + close].find("name=\""))
            .map(|n| tag + n + "name=\"".len());
        let Some(quote) = name.and_then(|n| rest[n..].find('"').map(|q| n + q)) else {
            break;
        };
        out.push_str(&rest[..quote]);
        out.push_str(&format!("_{copy}"));
        rest = &rest[quote..];
    }
    out.push_str(rest);
    out
}

fn bench_dir() -> PathBuf {
    let dir = std::env::var_os("MMM_BENCH_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| mmm_testdata::workspace_root().join("target/bench-data"));
    std::fs::create_dir_all(&dir).expect("bench data folder");
    dir
}

/// The many-motion document on one thread and in pieces on the machine's cores.
fn bench_motions(c: &mut Criterion) {
    let Some((path, bytes)) = python_document() else {
        return;
    };
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    eprintln!(
        "{}: {:.1} MB, {cores} cores",
        path.display(),
        bytes.len() as f64 / 1e6
    );
    let serial = mmm::xml::validate_bytes_in_pieces(&bytes, None, 1);
    assert!(serial.1.is_empty(), "{:?}", serial.1.first());
    assert!(mmm::xml::from_bytes(&bytes).expect("reads") == serial.0);
    let mut group = c.benchmark_group("mmm_xml_motions");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("read_serial", |b| {
        b.iter(|| mmm::xml::validate_bytes_in_pieces(&bytes, None, 1))
    });
    // What `mmm::xml::read` does: as many pieces as cores.
    group.bench_function("read_in_pieces", |b| {
        b.iter(|| mmm::xml::from_bytes(&bytes).expect("reads"))
    });
    // Two pieces whatever the cores (on one core: the cost of cutting and merging).
    group.bench_function("read_2_pieces", |b| {
        b.iter(|| mmm::xml::validate_bytes_in_pieces(&bytes, None, 2))
    });
    group.finish();
    // The file into memory, before any parsing: one read, or a piece per core.
    let mut group = c.benchmark_group("file_into_memory");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.sample_size(20);
    group.bench_function("std_fs_read", |b| {
        b.iter(|| std::fs::read(&path).expect("reads"))
    });
    group.bench_function("mmm_file_read_all", |b| {
        b.iter(|| mmm::file::read_all(&path).expect("reads"))
    });
    group.finish();
}

fn bench(c: &mut Criterion) {
    let Some((path, bytes)) = large_document() else {
        return;
    };
    eprintln!("{}: {:.1} MB", path.display(), bytes.len() as f64 / 1e6);
    let file = mmm::xml::from_bytes(&bytes).expect("reads");
    let mut group = c.benchmark_group("mmm_xml");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    group.bench_function("read", |b| {
        b.iter(|| mmm::xml::from_bytes(&bytes).expect("reads"))
    });
    let mut out = Vec::with_capacity(bytes.len() + (1 << 20));
    group.bench_function("write", |b| {
        b.iter(|| {
            out.clear();
            mmm::xml::write(&file, &mut out, mmm::Format::V2).expect("write");
        })
    });
    group.finish();
}

criterion_group!(benches, bench, bench_motions);
criterion_main!(benches);
