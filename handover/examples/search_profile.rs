//! Sliding-window search on a synthetic database, for profiling (callgrind) and quick timing:
//! `cargo run --release -p mmm-handover --example search_profile -- CLIPS WIDTH UPDATES`
//! (CLIPS × ~40 frames; 400 ≈ the KTH corpus size, 40000 = 100× larger).

use mmm_handover::recognize::passer_states;
use mmm_handover::search::{SearchParams, SlidingSearch};
use mmm_handover::{build, synthetic, BuildParams};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1).map(|a| a.parse::<usize>());
    let clips = args.next().unwrap_or(Ok(400))?;
    let width = args.next().unwrap_or(Ok(6))?.max(1);
    let updates = args.next().unwrap_or(Ok(20_000))?;
    let mut params = BuildParams::default();
    // HO_MAX_LAYERS raises the depth cap (32 by default), to see the cost of the full depth.
    if let Some(v) = std::env::var("HO_MAX_LAYERS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        params.tree.max_layers = v;
    }
    let t = Instant::now();
    let db = build(
        &synthetic::clips(clips, 40, 1),
        "passer",
        "receiver",
        &params,
    )?;
    eprintln!(
        "{} frames, {} layers, {} bottom nodes, built in {:.2} s",
        db.frames(),
        db.tree.layers.len(),
        db.tree.layers[db.bottom()].len(),
        t.elapsed().as_secs_f64()
    );
    let d = db.passer_dim();
    let mut windows = Vec::new();
    for c in synthetic::clips(20, 40, 2) {
        let s = passer_states(&db, &c.1)?;
        for t in 0..s.len() / d {
            let first = (t + 1).saturating_sub(width);
            windows.push((first as u64, s[first * d..(t + 1) * d].to_vec()));
        }
    }
    let p = SearchParams::default();
    let mut search = SlidingSearch::new();
    let mut us = Vec::with_capacity(updates);
    let mut check = 0usize;
    for i in 0..updates {
        let (first, x) = &windows[i % windows.len()];
        if *first == 0 && x.len() == d {
            search.reset();
        }
        let t = Instant::now();
        check += search.update(&db, x, *first, &p).len();
        us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    us.sort_by(f64::total_cmp);
    println!(
        "width {width}: median {:.1} µs, p95 {:.1} µs over {updates} updates ({check} candidates)",
        us[us.len() / 2],
        us[us.len() * 95 / 100]
    );
    Ok(())
}
