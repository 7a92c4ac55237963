//! The `mjcf` fuzz target's work on stable Rust: the MJCF reader and FK at the rest pose on
//! mutations of the fuzz seed (`fuzz/seeds/mjcf/`) and the shared MJCF corpus. A quick pass runs
//! in every test run; the long run is ignored by default:
//! `MMM_FUZZ_ITERS=200000 cargo test -p mmm-robots --release --test fuzz_smoke -- --ignored --nocapture`.

use mmm_robots::fuzz::mjcf_target;
use mmm_testdata::fuzz::{mutate, run, shared, Rng};

const SEED: &str = include_str!("../../fuzz/seeds/mjcf/arm.xml");

#[test]
#[ignore = "fuzzing smoke run; see the module docs"]
fn mjcf_mutations_never_panic() {
    let mut seeds = vec![SEED.as_bytes().to_vec()];
    seeds.extend(shared("mjcf", &["xml"], 100_000));
    run("mjcf", seeds, mjcf_target);
}

/// A few hundred mutations in every normal test run, so a regression shows without `--ignored`.
#[test]
fn quick_mutation_pass() {
    let mut rng = Rng(11);
    for _ in 0..300 {
        mjcf_target(&mutate(&mut rng, SEED.as_bytes()));
    }
}
