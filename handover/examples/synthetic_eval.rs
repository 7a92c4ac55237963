//! Leave-one-out evaluation on the synthetic fixture: `cargo run --release -p mmm-handover --example synthetic_eval`.
use mmm_handover::{evaluate, synthetic, EvalParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let clips = synthetic::clips(30, 40, 9);
    let p = EvalParams::default();
    let e = evaluate(&clips, "passer", "receiver", &p)?;
    println!("{e}");
    Ok(())
}
