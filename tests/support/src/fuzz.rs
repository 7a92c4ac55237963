//! A stable-Rust mutation fuzzer for the smoke tests that run the `fuzz/` targets' functions on
//! fixed seeds (libFuzzer needs nightly): a deterministic generator, a byte mutator, seed files
//! from the shared corpus, and the run loop (`MMM_FUZZ_ITERS` iterations, 20 000 by default).

use std::path::{Path, PathBuf};

/// xorshift64*: deterministic, dependency-free.
pub struct Rng(pub u64);

impl Rng {
    /// The next pseudo-random number.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// A number in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

const INTERESTING: [u8; 10] = [0, 1, 0x50, 0x7f, 0x80, 0xff, b'\t', b',', b'\n', b'-'];

/// One to eight mutations: bit flips, interesting bytes, 16-bit extremes, truncation, chunk
/// duplication or deletion, and (for text) digit/separator swaps.
pub fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut d = seed.to_vec();
    for _ in 0..1 + rng.below(8) {
        if d.is_empty() {
            d.push(rng.next_u64() as u8);
            continue;
        }
        let i = rng.below(d.len());
        match rng.below(7) {
            0 => d[i] ^= 1 << rng.below(8),
            1 => d[i] = INTERESTING[rng.below(INTERESTING.len())],
            2 => {
                let v = [0x0000u16, 0x7fff, 0x8000, 0xffff, 0x00ff][rng.below(5)].to_le_bytes();
                d[i] = v[0];
                if i + 1 < d.len() {
                    d[i + 1] = v[1];
                }
            }
            3 => d.truncate(i),
            4 => {
                let n = rng.below(64.min(d.len() - i)) + 1;
                let chunk = d[i..i + n].to_vec();
                let at = rng.below(d.len());
                d.splice(at..at, chunk);
            }
            5 => {
                let n = rng.below(64.min(d.len() - i)) + 1;
                d.drain(i..i + n);
            }
            _ => d[i] = b"0123456789.eE+-"[rng.below(15)],
        }
    }
    d
}

/// The files of `../shared/corpus/<kind>` with one of `exts` and at most `max_bytes` (none when the
/// corpus is absent outside CI, see [`crate::corpus`]).
pub fn shared(kind: &str, exts: &[&str], max_bytes: u64) -> Vec<Vec<u8>> {
    let Some(dir) = crate::corpus(kind) else {
        return Vec::new();
    };
    let mut paths = Vec::new();
    walk(&dir, &mut paths);
    paths
        .into_iter()
        .filter(|p| {
            p.extension()
                .is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)))
        })
        .filter(|p| std::fs::metadata(p).is_ok_and(|m| m.len() <= max_bytes))
        .filter_map(|p| std::fs::read(p).ok())
        .collect()
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out)
        } else {
            out.push(p)
        }
    }
}

/// `MMM_FUZZ_ITERS`, 20 000 by default.
pub fn iterations() -> usize {
    std::env::var("MMM_FUZZ_ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000)
}

/// Runs `target` on every seed, then on `iterations()` mutations of random seeds.
pub fn run(name: &str, seeds: Vec<Vec<u8>>, target: fn(&[u8])) {
    let n = iterations();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ name.len() as u64);
    for s in &seeds {
        target(s);
    }
    for _ in 0..n {
        let seed = &seeds[rng.below(seeds.len())];
        target(&mutate(&mut rng, seed));
    }
    eprintln!(
        "{name}: {n} mutated inputs from {} seeds ran clean",
        seeds.len()
    );
}
