//! Foot contact with and without the stance-foot pins, per robot, on one motion (the corpus walk
//! KIT 00001 by default): `cargo run -p mmm-robots --example contact_quality --
//! [MOTION.xml] [ROBOT...]`. Prints one Markdown table row per robot (BENCHMARKS.md).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm_robots::report::RetargetReport;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let path = if args.first().is_some_and(|a| a.ends_with(".xml")) {
        std::path::PathBuf::from(args.remove(0))
    } else {
        mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml").expect("../shared")
    };
    if args.is_empty() {
        args = ["g1", "g1_mjcf", "h1", "h1_mjcf"]
            .map(String::from)
            .to_vec();
    }
    // SMOOTH=1: with --smooth; CONTACT_WEIGHT=W: another pin weight than the default.
    let smooth = std::env::var_os("SMOOTH").is_some();
    let weight = std::env::var("CONTACT_WEIGHT")
        .ok()
        .map(|w| w.parse::<f64>().expect("CONTACT_WEIGHT: a number"))
        .unwrap_or(mmm_robots::retarget::DEFAULT_CONTACT_WEIGHT);
    let file = mmm::xml::read(&path).unwrap();
    let motion = mmm_robots::retarget::human_motion(&file).unwrap();
    let (human, _) = mmm_robots::retarget::Human::for_motion(motion);
    let t = motion.joint_trajectory();
    println!(
        "| robot | skate before → after, mm/s | ratio | TCP mean before → after, mm | \
         penetration max before → after, mm | float max before → after, mm | contact share | \
         limit violations after |"
    );
    for name in &args {
        let model = mmm_robots::models::shipped(name).unwrap();
        let rt = model
            .retargeter(&human)
            .unwrap()
            .with_contact_weight(weight);
        let robot = rt.robot().clone();
        let off = model.retargeter(&human).unwrap().with_contact_weight(0.0);
        let before = RetargetReport::of(&robot, &off.retarget(&t, smooth).unwrap());
        let after = RetargetReport::of(&robot, &rt.retarget(&t, smooth).unwrap());
        if std::env::var_os("PER_TCP").is_some() {
            for (r, label) in [(&before, "before"), (&after, "after")] {
                for (name, v) in r.per_frame.0.iter().skip(1) {
                    eprintln!(
                        "{label} {name} {:.1}",
                        v.iter().sum::<f64>() / v.len() as f64
                    );
                }
            }
        }
        let skate = |r: &RetargetReport| r.foot_skate_mm_per_s.unwrap_or(f64::NAN);
        println!(
            "| {name} | {:.1} → {:.1} | {:.1}× | {:.1} → {:.1} ({:+.1} %) | {:.1} → {:.1} | \
             {:.1} → {:.1} | {:.2} | {} |",
            skate(&before),
            skate(&after),
            skate(&before) / skate(&after),
            before.tcp_error_mm_mean,
            after.tcp_error_mm_mean,
            100.0 * (after.tcp_error_mm_mean / before.tcp_error_mm_mean - 1.0),
            before.ground_penetration_mm_max.unwrap_or(f64::NAN),
            after.ground_penetration_mm_max.unwrap_or(f64::NAN),
            before.float_mm_max.unwrap_or(f64::NAN),
            after.float_mm_max.unwrap_or(f64::NAN),
            after.contact_share.unwrap_or(f64::NAN),
            after.limit_violations,
        );
    }
}
