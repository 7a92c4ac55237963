//! Search time per sliding-window update vs window width, on a KTH-sized database and on one 100×
//! larger, next to a dense Viterbi over the bottom layer (the cost of not using the tree).
//! `cargo bench -p mmm-handover --bench search`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use mmm_handover::recognize::passer_states;
use mmm_handover::search::{DenseViterbi, SearchParams, SlidingSearch};
use mmm_handover::{build, synthetic, BuildParams, Database};
use std::hint::black_box;
use std::time::Duration;

/// A database of about `clips` × 40 frames, and the passer states of 20 unseen clips.
fn setup(clips: usize) -> (Database, Vec<Vec<f64>>) {
    let train = synthetic::clips(clips, 40, 1);
    let db = build(&train, "passer", "receiver", &BuildParams::default()).expect("build");
    let test = synthetic::clips(20, 40, 2);
    let states = test
        .iter()
        .map(|c| passer_states(&db, &c.1).expect("states"))
        .collect();
    (db, states)
}

/// Every window of width `w` of the test clips, flattened.
fn windows(db: &Database, states: &[Vec<f64>], w: usize) -> Vec<(u64, Vec<f64>)> {
    let d = db.passer_dim();
    let mut out = Vec::new();
    for s in states {
        let n = s.len() / d;
        for t in 0..n {
            let first = (t + 1).saturating_sub(w);
            out.push((first as u64, s[first * d..(t + 1) * d].to_vec()));
        }
    }
    out
}

fn bench_db(c: &mut Criterion, label: &str, clips: usize, dense: bool) {
    let (db, states) = setup(clips);
    eprintln!(
        "{label}: {} frames, {} layers, {} bottom nodes",
        db.frames(),
        db.tree.layers.len(),
        db.tree.layers[db.bottom()].len()
    );
    let mut g = c.benchmark_group(format!("search_{label}"));
    g.sample_size(20)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    let p = SearchParams::default();
    for w in 1..=7 {
        let wins = windows(&db, &states, w);
        g.bench_with_input(BenchmarkId::new("top_down_sliding", w), &w, |b, _| {
            let mut s = SlidingSearch::new();
            let mut i = 0;
            b.iter(|| {
                let (first, x) = &wins[i % wins.len()];
                i += 1;
                black_box(s.update(&db, x, *first, &p).len())
            })
        });
        if dense {
            let v = DenseViterbi::new(&db, db.bottom());
            g.bench_with_input(BenchmarkId::new("dense_viterbi_bottom", w), &w, |b, _| {
                let mut i = 0;
                b.iter(|| {
                    let (_, x) = &wins[i % wins.len()];
                    i += 1;
                    black_box(v.search(&db, x).1)
                })
            });
        }
    }
    g.finish();
}

fn search(c: &mut Criterion) {
    bench_db(c, "16k", 400, true);
    bench_db(c, "1600k", 40_000, false);
}

criterion_group!(benches, search);
criterion_main!(benches);
