//! Our DMPs against PyPI `movement_primitives` (`tools/dmp_peer.py`) on a KIT motion of
//! `../shared/corpus/mmm`: same demonstration, formulation, basis count, output step and Euler
//! step give trajectories within 1e-6 rad.

use std::path::Path;
use std::process::Command;

use mmm_primitives::dmp::{
    joint_demonstration, learn, BasisCount, Demonstration, Formulation, Parameters, Reproduction,
    Trajectory,
};

const JOINTS: [&str; 6] = [
    "RSx_joint",
    "RSy_joint",
    "REx_joint",
    "LSx_joint",
    "LKx_joint",
    "BTx_joint",
];

fn kit_demo() -> Option<Demonstration> {
    let path = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml")?;
    let file = mmm::xml::read(&path).expect("the KIT motion reads");
    let joints: Vec<String> = JOINTS.iter().map(|j| j.to_string()).collect();
    let demo = joint_demonstration(&file.motions[0], Some(&joints)).expect("joints");
    let learned = learn(std::slice::from_ref(&demo), &Parameters::default()).expect("learn");
    assert!(
        learned.warnings.is_empty(),
        "these joints start without a jump"
    );
    Some(demo)
}

fn write_csv(path: &Path, demo: &Demonstration) {
    let mut text = String::from("time");
    for c in &demo.channels {
        text.push(',');
        text.push_str(&c.name);
    }
    text.push('\n');
    let n = demo.channels.len();
    for (f, t) in demo.times_s.iter().enumerate() {
        text.push_str(&format!("{t:.17e}"));
        for v in &demo.values[f * n..(f + 1) * n] {
            text.push_str(&format!(",{v:.17e}"));
        }
        text.push('\n');
    }
    std::fs::write(path, text).expect("write demo");
}

/// The peer's trajectory: rows of time then channels.
fn peer(
    python: &Path,
    dir: &Path,
    basis: usize,
    formulation: &str,
    goal: Option<&[f64]>,
) -> Vec<Vec<f64>> {
    let script = mmm_testdata::workspace_root().join("tools/dmp_peer.py");
    let out = dir.join(format!("peer_{basis}_{formulation}_{}.csv", goal.is_some()));
    let mut cmd = Command::new(python);
    cmd.arg(&script).arg(dir.join("demo.csv")).arg(&out).args([
        "--basis",
        &basis.to_string(),
        "--formulation",
        formulation,
    ]);
    if let Some(goal) = goal {
        let g = dir.join("goal.csv");
        let line: Vec<String> = goal.iter().map(|v| format!("{v:.17e}")).collect();
        std::fs::write(&g, line.join(",")).expect("write goal");
        cmd.arg("--goal").arg(g);
    }
    let status = cmd.status().expect("run the peer");
    assert!(status.success(), "tools/dmp_peer.py failed");
    std::fs::read_to_string(&out)
        .expect("peer output")
        .lines()
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect()
}

/// Largest difference over the samples both have (the peer's time base may hold one sample
/// past the duration).
fn largest_difference(ours: &Trajectory, theirs: &[Vec<f64>]) -> f64 {
    let mut worst: f64 = 0.0;
    for (f, row) in theirs.iter().enumerate().take(ours.frames()) {
        assert!(
            (row[0] - ours.times_s[f]).abs() < 1e-9,
            "time of sample {f}"
        );
        for (a, b) in ours.frame(f).iter().zip(&row[1..]) {
            worst = worst.max((a - b).abs());
        }
    }
    worst
}

#[test]
fn trajectories_match_movement_primitives() {
    let Some(demo) = kit_demo() else { return };
    let Some(python) = mmm_testdata::dmp_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    write_csv(&dir.path().join("demo.csv"), &demo);
    // 76: the default count (20 per second) for this 3.77 s motion.
    for basis in [10, 76] {
        for formulation in [Formulation::Ijspeert2002, Formulation::Ijspeert2013] {
            let p = Parameters {
                formulation,
                basis_count: BasisCount::Fixed(basis),
                resample_hz: None,
                ..Parameters::default()
            };
            let prim = learn(std::slice::from_ref(&demo), &p)
                .expect("learn")
                .primitive;
            // A new goal only for 2013: movement_primitives' 2002 case has no (g − x₀) factor.
            let mut goals = vec![None];
            if formulation == Formulation::Ijspeert2013 {
                goals.push(Some(
                    prim.channels
                        .iter()
                        .map(|c| c.goal + 0.2)
                        .collect::<Vec<_>>(),
                ));
            }
            for goal in goals {
                let ours = prim
                    .reproduce(&Reproduction {
                        goal: goal.clone(),
                        ..Reproduction::default()
                    })
                    .expect("reproduce");
                let theirs = peer(
                    &python,
                    dir.path(),
                    basis,
                    formulation.as_str(),
                    goal.as_deref(),
                );
                let worst = largest_difference(&ours, &theirs);
                println!(
                    "peer: basis {basis}, formulation {}, new goal {}: largest difference {worst:.3e} rad",
                    formulation.as_str(),
                    goal.is_some()
                );
                assert!(worst < 1e-6, "{worst}");
            }
        }
    }
}
