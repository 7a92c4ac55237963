//! Learn + reproduce of one DMP per joint of the KIT walk of `../shared/corpus/mmm` (44 joints,
//! 377 frames at 100 Hz, the default 76 bases, Euler at 1 ms, samples every 10 ms), next to PyPI
//! movement_primitives 0.9.1 doing the same in the same run (`tools/dmp_peer.py --repeat`, its
//! Python Euler step and its compiled one).
//! `cargo bench -p mmm-primitives --bench dmp` (the peer needs a Python with movement_primitives:
//! $MMM_PYTHON or .ci/venv, see `.ci/run`).

use std::process::Command;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use mmm_primitives::dmp::{joint_demonstration, learn, Demonstration, Parameters, Reproduction};

/// The walk's joints as learned (its jumping first frame dropped, as `learn` does).
fn walk() -> Option<Demonstration> {
    let path = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml")?;
    let file = mmm::xml::read(&path).expect("KIT walk");
    let mut demo = joint_demonstration(&file.motions[0], None).expect("joints");
    let n = demo.channels.len();
    demo.times_s.remove(0);
    demo.values.drain(..n);
    Some(demo)
}

fn learn_and_reproduce(demo: &Demonstration) -> usize {
    let learned = learn(std::slice::from_ref(demo), &Parameters::default()).expect("learn");
    let out = learned
        .primitive
        .reproduce(&Reproduction::default())
        .expect("reproduce");
    out.frames()
}

/// Seconds per learn + reproduce of the peer, `step` = `euler` or `euler-cython`.
fn peer_seconds(demo: &Demonstration, basis: usize, step: &str) -> Option<f64> {
    let python = mmm_testdata::dmp_python()?;
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = dir.path().join("demo.csv");
    let n = demo.channels.len();
    let mut text = String::from("time");
    for c in &demo.channels {
        text.push_str(&format!(",{}", c.name));
    }
    text.push('\n');
    for (f, t) in demo.times_s.iter().enumerate() {
        text.push_str(&format!("{t}"));
        for v in &demo.values[f * n..(f + 1) * n] {
            text.push_str(&format!(",{v:.17e}"));
        }
        text.push('\n');
    }
    std::fs::write(&csv, text).expect("demo csv");
    let script = mmm_testdata::workspace_root().join("tools/dmp_peer.py");
    let out = Command::new(python)
        .arg(script)
        .arg(&csv)
        .arg(dir.path().join("unused.csv"))
        .args(["--basis", &basis.to_string(), "--formulation", "2013"])
        .args(["--repeat", "5", "--step", step])
        .output()
        .expect("run the peer");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

fn dmp(c: &mut Criterion) {
    let Some(demo) = walk() else {
        eprintln!("skipping: no ../shared corpus");
        return;
    };
    let basis = learn(std::slice::from_ref(&demo), &Parameters::default())
        .expect("learn")
        .primitive
        .channels[0]
        .weights
        .len();
    let mut g = c.benchmark_group("dmp");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(500));
    g.bench_function("kit_walk_44_joints_learn_reproduce", |b| {
        b.iter(|| learn_and_reproduce(&demo))
    });
    g.finish();
    let start = std::time::Instant::now();
    let runs = 20;
    for _ in 0..runs {
        learn_and_reproduce(&demo);
    }
    let ours = start.elapsed().as_secs_f64() / runs as f64;
    for step in ["euler", "euler-cython"] {
        if let Some(theirs) = peer_seconds(&demo, basis, step) {
            eprintln!(
                "peer movement_primitives ({step}): {:.1} ms per learn + reproduce; ours {:.2} ms \
                 ({basis} bases, {} joints): {:.0}× faster",
                theirs * 1e3,
                ours * 1e3,
                demo.channels.len(),
                theirs / ours
            );
        }
    }
}

criterion_group!(benches, dmp);
criterion_main!(benches);
