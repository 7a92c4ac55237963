//! MMM XML read and write throughput on a large file: a corpus motion repeated to ≥ 50 MB.
//!
//! `cargo bench -p mmm --bench xml`. The large file is written to `target/bench-data/` (or
//! `$MMM_BENCH_DATA`), where `benches/python/etree_parse.py` times Python's `xml.etree` on the same
//! bytes for the side-by-side figure in BENCHMARKS.md.

use std::path::PathBuf;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const SOURCE: &str = "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml";
const TARGET_BYTES: usize = 50 << 20;

/// The corpus file with its motions repeated (renamed) until the document is ≥ 50 MB.
fn large_document() -> Option<(PathBuf, Vec<u8>)> {
    let source = mmm_testdata::corpus(SOURCE)?;
    let dir = std::env::var_os("MMM_BENCH_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| mmm_testdata::workspace_root().join("target/bench-data"));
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
    std::fs::create_dir_all(&dir).expect("bench data folder");
    std::fs::write(&path, &bytes).expect("write bench data");
    Some((path, bytes))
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

criterion_group!(benches, bench);
criterion_main!(benches);
