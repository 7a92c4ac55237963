//! Robot FK and retargeting speed: `cargo bench -p mmm-robots --bench robots`.
//!
//! - `fk/<robot>`: forward kinematics of every link (one call), zero-free random configuration.
//! - `retarget/<robot>`: the whole legacy 00001 walk (378 frames; the in-repo wave fixture when
//!   ../shared is absent), single thread; frames/s = frames ÷ time.
//! - `tracking/<fps>`: that walk retargeted to the MuJoCo G1 (`g1_mjcf`), as the arrays of a
//!   trainer's npz (`TrackingMotion::of_motion`: resampling, FK of the 30 bodies, velocities);
//!   throughput in output frames.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mmm_robots::models::shipped;
use mmm_robots::retarget::Human;
use mmm_robots::tracking::TrackingMotion;
use mmm_robots::MimicMode;

fn fk(c: &mut Criterion) {
    let mut group = c.benchmark_group("fk");
    for name in ["g1", "h1", "atlas_v4", "jvrc1", "armar3"] {
        let robot = shipped(name).unwrap().load(MimicMode::Enforce).unwrap();
        let tree = robot.tree();
        let q: Vec<f64> = (0..tree.dof_count())
            .map(|d| {
                let (lo, hi) = (
                    tree.lower_limits()[d].max(-1.0),
                    tree.upper_limits()[d].min(1.0),
                );
                lo + (hi - lo) * ((d as f64 * 0.618).fract())
            })
            .collect();
        let mut ws = tree.workspace();
        group.bench_function(name, |b| {
            b.iter(|| {
                tree.forward(&mmm::ModelPose::IDENTITY, std::hint::black_box(&q), &mut ws);
                ws.node_world(tree.node_count() - 1).translation.x
            })
        });
    }
    group.finish();
}

fn retarget(c: &mut Criterion) {
    let path = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml")
        .unwrap_or_else(|| mmm_testdata::fixture("wave.xml"));
    let file = mmm::xml::read(&path).unwrap();
    let motion = mmm_robots::retarget::human_motion(&file).unwrap();
    let (human, _) = Human::for_motion(motion);
    let trajectory = motion.joint_trajectory();
    let mut group = c.benchmark_group("retarget");
    group.sample_size(10);
    for name in ["g1", "armar3", "h1", "atlas_v4", "jvrc1"] {
        let rt = shipped(name).unwrap().retargeter(&human).unwrap();
        let out = rt.run(&trajectory).unwrap();
        eprintln!(
            "retarget/{name}: {} frames, {:.0} frames/s in one run",
            out.frames(),
            out.frames() as f64 / out.solve_time_s
        );
        group.bench_function(name, |b| b.iter(|| rt.run(&trajectory).unwrap().frames()));
    }
    group.finish();
}

fn tracking(c: &mut Criterion) {
    let path = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml")
        .unwrap_or_else(|| mmm_testdata::fixture("wave.xml"));
    let file = mmm::xml::read(&path).unwrap();
    let human_motion = mmm_robots::retarget::human_motion(&file).unwrap();
    let (human, _) = Human::for_motion(human_motion);
    let shipped_g1 = shipped("g1_mjcf").unwrap();
    let rt = shipped_g1.retargeter(&human).unwrap();
    let result = rt.run(&human_motion.joint_trajectory()).unwrap();
    let robot = shipped_g1.load(MimicMode::Enforce).unwrap();
    let robot_file = result.to_robot_motion_file(&robot, human_motion);
    let motion = &robot_file.motions[0];
    let mut group = c.benchmark_group("tracking");
    for fps in [None, Some(50.0)] {
        let (arrays, _) = TrackingMotion::of_motion(&robot, motion, fps).unwrap();
        group.throughput(Throughput::Elements(arrays.frames() as u64));
        let label = fps.map_or("own_rate".to_string(), |f| format!("{f}fps"));
        group.bench_function(label, |b| {
            b.iter(|| TrackingMotion::of_motion(&robot, motion, fps).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, fk, retarget, tracking);
criterion_main!(benches);
