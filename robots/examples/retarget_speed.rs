//! Frames per second of retargeting a motion to a shipped robot, single thread, best of 5 runs:
//! `cargo run --release -p mmm-robots --example retarget_speed -- g1 [MOTION.xml]`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "g1".into());
    let path = std::env::args()
        .nth(2)
        .map(std::path::PathBuf::from)
        .or_else(|| mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml"))
        .unwrap_or_else(|| mmm_testdata::fixture("wave.xml"));
    let file = mmm::xml::read(&path).unwrap();
    let motion = mmm_robots::retarget::human_motion(&file).unwrap();
    let (human, _) = mmm_robots::retarget::Human::for_motion(motion);
    let rt = mmm_robots::models::shipped(&name)
        .unwrap()
        .retargeter(&human)
        .unwrap();
    let t = motion.joint_trajectory();
    let mut best = 0.0f64;
    let mut tcp = 0.0;
    for _ in 0..5 {
        let out = rt.run(&t).unwrap();
        best = best.max(out.frames() as f64 / out.solve_time_s);
        tcp = out.tcp_error_mm.iter().sum::<f64>() / out.tcp_error_mm.len() as f64;
    }
    println!(
        "{name}: {} frames, {best:.0} frames/s (best of 5), {} free DoFs, TCP mean {tcp:.2} mm",
        t.frames(),
        rt.free_dof_count()
    );
}
