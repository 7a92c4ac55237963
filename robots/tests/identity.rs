//! The synthetic check: the MMM reference model loaded as a robot, with a profile mapping every
//! body joint onto itself, retargets a motion back to itself (joint RMS < 0.5°, TCP < 1 mm).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm_robots::profile::Profile;
use mmm_robots::retarget::{Human, Retargeter};
use mmm_robots::{Robot, RobotSource};

fn is_finger(joint: &str) -> bool {
    joint.contains("Finger") || joint.contains("Thumb")
}

fn identity_profile(tree: &mmm::KinematicTree) -> Profile {
    let mut toml = String::from("root = \"fixed\"\nrobot_frame = \"mmm\"\nposition_scale = 1.0\n");
    for name in tree.joint_names().filter(|n| !is_finger(n)) {
        toml.push_str(&format!(
            "\n[[joint]]\nmmm = \"{name}\"\nrobot = \"{name}\"\nsign = 1.0\n"
        ));
    }
    for (tcp, point, anchor) in [
        ("left_hand", "LWy_joint", "LSx_joint"),
        ("right_hand", "RWy_joint", "RSx_joint"),
        ("left_foot", "LAx_joint", "LHx_joint"),
        ("right_foot", "RAx_joint", "RHx_joint"),
    ] {
        toml.push_str(&format!(
            "\n[[tcp]]\nname = \"{tcp}\"\nmmm = \"{point}\"\nrobot = \"{point}\"\nmmm_anchor = \"{anchor}\"\nrobot_anchor = \"{anchor}\"\narm = true\n"
        ));
    }
    Profile::from_toml(&toml, "identity.toml").unwrap()
}

fn check(rel: &str) {
    let Some(path) = mmm_testdata::corpus(rel) else {
        return;
    };
    let file = mmm::xml::read(&path).unwrap();
    let motion = mmm_robots::retarget::human_motion(&file).unwrap();
    let (human, _) = Human::for_motion(motion);
    let robot = Robot::from_tree(
        "mmm",
        RobotSource::BuiltIn("mmm.xml".into()),
        human.tree.clone(),
    );
    let profile = identity_profile(robot.tree());
    let rt = Retargeter::new(&robot, &human, &profile).unwrap();
    assert!((rt.position_scale() - 1.0).abs() < 1e-12);
    let trajectory = motion.joint_trajectory();
    let out = rt.run(&trajectory).unwrap();
    let mut sum_sq = 0.0;
    let mut count = 0usize;
    for f in 0..out.frames() {
        let robot_q = out.frame(f);
        for (c, name) in trajectory.joints.iter().enumerate() {
            // Body joints only: the 2.0 bimanual files carry finger angles outside the model's
            // own limits (up to 5 rad), which no bounded retargeting can reproduce.
            if is_finger(name) {
                continue;
            }
            let Some(d) = robot.tree().joint_index(name) else {
                continue;
            };
            let v = trajectory.frame(f)[c];
            if !v.is_finite() {
                continue;
            }
            sum_sq += (robot_q[d] - v).powi(2);
            count += 1;
        }
    }
    let rms_deg = (sum_sq / count as f64).sqrt().to_degrees();
    let max_tcp = out.tcp_error_mm.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "{rel}: joint RMS {rms_deg:.2e} deg over {count} values, max TCP error {max_tcp:.2e} mm"
    );
    assert!(rms_deg < 0.5, "{rel}: joint RMS {rms_deg} deg");
    assert!(max_tcp < 1.0, "{rel}: TCP error {max_tcp} mm");
}

#[test]
fn walk_retargets_to_the_mmm_model_itself() {
    check("mmm/legacy_kitml/00001_mmm.xml");
}

#[test]
fn bimanual_cut_retargets_to_the_mmm_model_itself() {
    check("mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml");
}
