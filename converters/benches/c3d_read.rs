//! C3D read throughput (MB/s of file) on the largest corpus files: this crate against `c3dio`.
//! `cargo bench -p mmm-converters --bench c3d_read`. Both read from memory (file bytes loaded once)
//! so the figures compare parsing, not the disk; `ours/file` also times the streaming file path.
//! Files that c3dio rejects are reported and skipped for it.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

/// The largest corpus files of different kinds (float, int, analog-heavy, many points).
const FILES: [&str; 6] = [
    "c3d/c3d.org/sample_00/Advanced_Realtime_Tracking_GmbH/arthuman-sample.c3d",
    "c3d/c3d.org/sample_00/Cometa_Systems/EMG_Data_Cometa.c3d",
    "c3d/c3d.org/sample_34/AlbertoREAL.c3d",
    "c3d/c3d.org/sample_34/AlbertoINT.c3d",
    "c3d/c3d.org/sample_00/Codamotion/codamotion_gaitwands_20150204.c3d",
    "c3d/pig/PiG_Motion-FlatFoot-Full.c3d",
];

fn bench(c: &mut Criterion) {
    let files: Vec<PathBuf> = FILES
        .iter()
        .filter_map(|f| mmm_testdata::corpus(f))
        .collect();
    let mut g = c.benchmark_group("c3d_read");
    g.sample_size(30);
    g.warm_up_time(std::time::Duration::from_secs(1));
    g.measurement_time(std::time::Duration::from_secs(2));
    for path in &files {
        let bytes = std::fs::read(path).expect("corpus file");
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_function(format!("ours/{name}"), |b| {
            b.iter(|| mmm_converters::c3d::from_bytes(&bytes).expect("ours reads it"))
        });
        g.bench_function(format!("ours_file/{name}"), |b| {
            b.iter(|| mmm_converters::c3d::read(path).expect("ours reads it"))
        });
        match c3dio::C3d::from_bytes(&bytes) {
            Ok(_) => {
                g.bench_function(format!("c3dio/{name}"), |b| {
                    b.iter(|| c3dio::C3d::from_bytes(&bytes).expect("c3dio reads it"))
                });
            }
            Err(e) => eprintln!("c3dio cannot read {name}: {e:?}"),
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
