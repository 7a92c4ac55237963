//! Build time vs frames (10k, 100k, 1M synthetic frames): should grow about as N log N.
//! `cargo bench -p mmm-handover --bench build`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use mmm_handover::{build, synthetic, BuildParams};
use std::time::Duration;

fn build_scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("build");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(100));
    for frames in [10_000usize, 100_000, 1_000_000] {
        let clips = synthetic::clips(frames / 40, 40, 3);
        let total: usize = clips
            .iter()
            .map(|c| c.1.motions[0].markers().map_or(0, |m| m.frames()))
            .sum();
        g.bench_with_input(BenchmarkId::from_parameter(total), &clips, |b, clips| {
            b.iter(|| build(clips, "passer", "receiver", &BuildParams::default()).expect("build"))
        });
    }
    g.finish();
}

criterion_group!(benches, build_scaling);
criterion_main!(benches);
