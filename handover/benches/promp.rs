//! Interaction ProMP streaming update (condition on one passer frame, predict the receiver) with
//! estimated phase, on demonstrations of the KTH layout (one hand each, 24 Hz, 20–80 frames).
//! `cargo bench -p mmm-handover --bench promp` (throughput = frames, so criterion prints per frame).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mmm_handover::promp::{Demo, Ipromp, Promp, PrompParams};
use std::hint::black_box;

/// A reach of `frames` frames, passer and receiver hand (3 coordinates each, m).
fn demo(n: usize, frames: usize) -> Demo {
    let goal = [
        0.3 + 0.002 * (n % 50) as f64,
        -0.1,
        0.1 + 0.001 * (n % 30) as f64,
    ];
    let s = |i: usize| {
        let z = i as f64 / (frames - 1) as f64;
        z * z * (3.0 - 2.0 * z)
    };
    Demo {
        passer: (0..frames).flat_map(|i| goal.map(|g| g * s(i))).collect(),
        receiver: (0..frames)
            .flat_map(|i| goal.map(|g| 0.6 - (0.6 - g) * s(i)))
            .collect(),
    }
}

fn bench(c: &mut Criterion) {
    // 560 demonstrations (the KTH learning folds' size), durations 20–80 frames: 61 candidates.
    let demos: Vec<Demo> = (0..560).map(|n| demo(n, 20 + (n * 37) % 61)).collect();
    let ip = Ipromp::new(Promp::fit(&demos, 3, 3, &PrompParams::default()).expect("fit"))
        .expect("gains");
    let test = demo(7, 40);
    let frames = test.passer.len() / 3;
    let mut g = c.benchmark_group("ipromp");
    g.throughput(Throughput::Elements(frames as u64));
    g.bench_function("stream 40 frames, estimated phase", |b| {
        b.iter(|| {
            let mut stream = ip.stream();
            let mut out = [0.0; 3];
            for t in 0..frames {
                stream.push(black_box(&test.passer[3 * t..3 * t + 3]), &mut out);
            }
            out
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
