//! The resolved joint map of a shipped robot's profile and, over a motion, the RMS difference
//! between each robot joint and its mapped target: `cargo run -p mmm-robots --example joint_map -- g1`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "g1".into());
    let path = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml")
        .unwrap_or_else(|| mmm_testdata::fixture("wave.xml"));
    let file = mmm::xml::read(&path).unwrap();
    let motion = mmm_robots::retarget::human_motion(&file).unwrap();
    let (human, _) = mmm_robots::retarget::Human::for_motion(motion);
    let rt = mmm_robots::models::shipped(&name)
        .unwrap()
        .retargeter(&human)
        .unwrap();
    let t = motion.joint_trajectory();
    let out = rt.run(&t).unwrap();
    for (mmm_joint, robot_joint, sign, scale, offset) in rt.joint_map() {
        let c = t.joint_index(&mmm_joint);
        let d = out.joints.iter().position(|j| *j == robot_joint).unwrap();
        let rms = c.map(|c| {
            let s: f64 = (0..out.frames())
                .map(|f| (out.frame(f)[d] - (sign * scale * t.frame(f)[c] + offset)).powi(2))
                .sum();
            (s / out.frames() as f64).sqrt().to_degrees()
        });
        println!(
            "{mmm_joint:12} -> {robot_joint:28} sign {sign:+.0} offset {offset:+.2}  RMS {:.1} deg",
            rms.unwrap_or(f64::NAN)
        );
    }
}
