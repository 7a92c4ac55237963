//! Evaluation on the KTH handover corpus:
//! `cargo run --release -p mmm-handover --example kth_eval -- DIR [GROUP_REGEX]`
//! (DIR = the corpus's `kth_stl_handovers/learning_data`; default grouping: by pair, `^(P\d+)_`).

use mmm_handover::{evaluate, evaluate_held_out, EvalParams};
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().ok_or("usage: kth_eval DIR [GROUP_REGEX]")?);
    let group = args.next().unwrap_or_else(|| r"^(P\d+)_".to_string());
    let names = csv_names(&dir)?;
    // HO_STEP=k keeps every k-th trial (parameter studies on databases of another size).
    let step = std::env::var("HO_STEP")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let names: Vec<String> = names.into_iter().step_by(step).collect();
    let clips = load(&dir, &names)?;
    let mut p = EvalParams {
        group_by: Some(group),
        ..EvalParams::default()
    };
    // Optional overrides for parameter studies.
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("HO_VELOCITY_WEIGHT_S") {
        p.build.velocity_weight_s = v;
    }
    if let Some(v) = env("HO_MIN_FRACTION") {
        p.build.tree.min_fraction = v;
    }
    if let Some(v) = env("HO_COV_REG") {
        p.build.cov_reg = v;
    }
    if let Some(v) = env("HO_WINDOW_S") {
        p.synth.window_s = v;
    }
    if let Some(v) = env("HO_BEAM_MID") {
        p.synth.search.beam_mid = v as usize;
    }
    if let Some(v) = env("HO_MAX_PER_FRAME") {
        p.synth.search.max_per_frame = v as usize;
    }
    if let Some(v) = env("HO_SUM_TO_ONE") {
        p.synth.sum_to_one = v;
    }
    if let Some(v) = env("HO_M") {
        p.synth.search.m = v as usize;
        p.synth.search.beam = p.synth.search.beam.max(v as usize);
    }
    if let Some(v) = env("HO_WC") {
        p.synth.search.wc = v;
    }
    if let Some(v) = env("HO_MIN_FRAMES") {
        p.build.tree.min_frames = v as usize;
    }
    if let Some(v) = env("HO_DELTA") {
        p.synth.search.delta = v;
    }
    if let Some(v) = env("HO_BEAM") {
        p.synth.search.beam = v as usize;
    }
    if let Some(v) = env("HO_LAYER") {
        p.synth.search.layer = Some(v as usize);
    }
    if let Ok(m) = std::env::var("HO_METHODS") {
        p.methods = m.split(',').map(str::parse).collect::<Result<_, _>>()?;
    }
    if let Some(v) = env("HO_PROMP_K") {
        p.promp.bases = v as usize;
    }
    if let Some(v) = env("HO_PROMP_WIDTH") {
        p.promp.width = v;
    }
    if let Some(v) = env("HO_PROMP_RIDGE") {
        p.promp.ridge = v;
    }
    if let Some(v) = env("HO_PROMP_NOISE_M") {
        p.promp.obs_noise_m = v;
    }
    if let Some(v) = env("HO_PASSER_OFFSET") {
        p.synth.passer_offset = v;
    }
    if let Some(v) = env("HO_PROMP_BLEND") {
        p.promp_blend = v;
    }
    if std::env::var("HO_PROMP_MIXTURE").is_ok() {
        p.promp.phase = mmm_handover::PhaseEstimate::Mixture;
    }
    if std::env::var("HO_QUIET").is_ok() {
        p.timing_widths = vec![];
    }
    let start = std::time::Instant::now();
    // HO_TEST_DIR=DIR2: build from DIR (other pairs), test on DIR2 (held-out protocol).
    let e = match std::env::var("HO_TEST_DIR") {
        Ok(test_dir) => {
            let test_dir = PathBuf::from(test_dir);
            let test = load(&test_dir, &csv_names(&test_dir)?)?;
            evaluate_held_out(&clips, &test, "giver", "taker", &p)?
        }
        Err(_) => evaluate(&clips, "giver", "taker", &p)?,
    };
    println!("{e}");
    if std::env::var("HO_QUIET").is_err() {
        println!("{}", serde_json::to_string(&e)?);
    }
    eprintln!("evaluated in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

fn csv_names(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut names: Vec<String> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".csv"))
        .collect();
    names.sort();
    Ok(names)
}

fn load(
    dir: &Path,
    names: &[String],
) -> Result<Vec<(String, mmm::MotionFile)>, Box<dyn std::error::Error>> {
    let mut clips = Vec::new();
    for n in names {
        let file = mmm_converters::text::kth::read(&dir.join(n))?;
        clips.push((n.trim_end_matches(".csv").to_string(), file));
    }
    Ok(clips)
}
