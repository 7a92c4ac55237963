//! The `primitives_json` fuzz target's work on stable Rust: the primitive and segments readers
//! on mutations of the fuzz seed (`fuzz/seeds/primitives/`). A quick pass runs in every test
//! run; the long run is ignored by default:
//! `MMM_FUZZ_ITERS=200000 cargo test -p mmm-primitives --release --test fuzz_smoke -- --ignored --nocapture`.

use mmm_primitives::dmp::fuzz_target;
use mmm_testdata::fuzz::{mutate, run, Rng};

const SEED: &str = include_str!("../../fuzz/seeds/primitives/prim.json");

#[test]
#[ignore = "fuzzing smoke run; see the module docs"]
fn primitive_file_mutations_never_panic() {
    run(
        "primitives_json",
        vec![SEED.as_bytes().to_vec()],
        fuzz_target,
    );
}

/// A few hundred mutations in every normal test run, so a regression shows without `--ignored`.
#[test]
fn quick_mutation_pass() {
    let mut rng = Rng(17);
    for _ in 0..300 {
        fuzz_target(&mutate(&mut rng, SEED.as_bytes()));
    }
}

#[test]
fn the_seed_is_a_primitive_file() {
    let (primitive, source) = mmm_primitives::dmp::read_primitive(SEED.as_bytes()).expect("seed");
    assert_eq!(primitive.channels.len(), 2);
    assert!(source.is_some());
}
