//! Retargeting the corpus motions (legacy 00001 walk, the two 2.0 bimanual motions) to every
//! shipped robot: no joint-limit violations, and none of the velocity limits after `smooth`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm_robots::models::SHIPPED;
use mmm_robots::retarget::{count_limit_violations, count_velocity_violations, Human, Retargeter};
use mmm_robots::MimicMode;

const MOTIONS: [&str; 3] = [
    "mmm/legacy_kitml/00001_mmm.xml",
    "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml",
    "mmm/mmm2_bimanual/Pour_files_motions_2967_Pour1_cs_ms_0_20l_04__0000000000.xml",
];

#[test]
fn corpus_motions_to_every_shipped_robot_stay_within_limits() {
    for rel in MOTIONS {
        let Some(path) = mmm_testdata::corpus(rel) else {
            return;
        };
        let file = mmm::xml::read(&path).unwrap();
        let motion = mmm_robots::retarget::human_motion(&file).expect("a human motion");
        let (human, _) = Human::for_motion(motion);
        let trajectory = motion.joint_trajectory();
        for model in SHIPPED {
            let robot = model.load(MimicMode::Enforce).unwrap();
            let profile = model.load_profile().unwrap();
            let rt = Retargeter::new(&robot, &human, &profile).unwrap();
            let out = rt.run(&trajectory).unwrap();
            let limits = count_limit_violations(rt.robot(), &out);
            let mean_tcp = out.tcp_error_mm.iter().sum::<f64>() / out.tcp_error_mm.len() as f64;
            let mut smoothed =
                mmm_robots::smooth::smooth(rt.robot(), &out, profile.smooth_weight).unwrap();
            rt.rescore(&trajectory, &mut smoothed);
            let smoothed_tcp =
                smoothed.tcp_error_mm.iter().sum::<f64>() / smoothed.tcp_error_mm.len() as f64;
            let velocity_after = count_velocity_violations(rt.robot(), &smoothed);
            let limits_after = count_limit_violations(rt.robot(), &smoothed);
            eprintln!(
                "{rel} → {}: {} frames, {:.0} frames/s, TCP mean {mean_tcp:.1} mm ({smoothed_tcp:.1} smoothed), limit violations {limits}, velocity violations {} → {velocity_after}",
                model.name,
                out.frames(),
                out.frames() as f64 / out.solve_time_s,
                count_velocity_violations(rt.robot(), &out),
            );
            assert_eq!(limits, 0, "{rel} → {}", model.name);
            assert_eq!(limits_after, 0, "{rel} → {} (smoothed)", model.name);
            assert_eq!(velocity_after, 0, "{rel} → {} (smoothed)", model.name);
        }
    }
}

#[test]
fn armar3_from_the_corpus_files_equals_the_shipped_model() {
    let Some(path) = mmm_testdata::corpus("mmm/robot_armar3/ArmarIII.xml") else {
        return;
    };
    let from_file = mmm_robots::load_robot(path.to_str().unwrap(), MimicMode::Enforce).unwrap();
    let shipped = mmm_robots::load_robot("armar3", MimicMode::Enforce).unwrap();
    assert_eq!(from_file.dof_count(), shipped.dof_count());
    assert_eq!(from_file.velocity_limits(), shipped.velocity_limits());
    // Joint names with spaces, from the ChildFromRobot includes.
    assert!(from_file.joint_names().any(|j| j == "Shoulder 1 L"));
    let q: Vec<f64> = (0..shipped.dof_count()).map(|d| 0.01 * d as f64).collect();
    let (mut a, mut b) = (from_file.tree().workspace(), shipped.tree().workspace());
    let pa = from_file.link_poses(&mmm::ModelPose::IDENTITY, &q, &mut a);
    let pb = shipped.link_poses(&mmm::ModelPose::IDENTITY, &q, &mut b);
    assert_eq!(pa, pb);
}
