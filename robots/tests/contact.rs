//! Ground contact (issue 15): the stance-foot pins cut foot skate at least 5× on the corpus walk
//! with TCP errors at most 10 % worse, on the G1 and the H1 (URDF and MJCF); the ground modes
//! place the motion as documented; the fixture works without `../shared`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm_robots::contact::GroundMode;
use mmm_robots::report::RetargetReport;
use mmm_robots::retarget::{Human, RobotMotion};

const WALK: &str = "mmm/legacy_kitml/00001_mmm.xml";

/// The report of `path` retargeted to `robot` with pins of `weight` (0: none) and `ground`.
fn report(
    path: &std::path::Path,
    robot: &str,
    weight: f64,
    ground: GroundMode,
) -> (RetargetReport, RobotMotion) {
    let file = mmm::xml::read(path).unwrap();
    let motion = mmm_robots::retarget::human_motion(&file).unwrap();
    let (human, _) = Human::for_motion(motion);
    let rt = mmm_robots::models::shipped(robot)
        .unwrap()
        .retargeter(&human)
        .unwrap()
        .with_contact_weight(weight)
        .with_ground(ground);
    let out = rt.retarget(&motion.joint_trajectory(), false).unwrap();
    assert!(rt.contact_warning(&out).is_none(), "{robot}");
    (RetargetReport::of(rt.robot(), &out), out)
}

fn default_weight() -> f64 {
    mmm_robots::retarget::DEFAULT_CONTACT_WEIGHT
}

#[test]
fn pins_cut_foot_skate_five_times_on_the_corpus_walk() {
    let Some(walk) = mmm_testdata::corpus(WALK) else {
        return;
    };
    for robot in ["g1", "h1", "g1_mjcf", "h1_mjcf"] {
        let (before, _) = report(&walk, robot, 0.0, GroundMode::PerContact);
        let (after, _) = report(&walk, robot, default_weight(), GroundMode::PerContact);
        let skate = |r: &RetargetReport| r.foot_skate_mm_per_s.unwrap();
        eprintln!(
            "{robot}: skate {:.1} → {:.1} mm/s, TCP {:.2} → {:.2} mm",
            skate(&before),
            skate(&after),
            before.tcp_error_mm_mean,
            after.tcp_error_mm_mean
        );
        assert!(skate(&after) * 5.0 <= skate(&before), "{robot}");
        assert!(
            after.tcp_error_mm_mean <= 1.1 * before.tcp_error_mm_mean,
            "{robot}"
        );
        assert_eq!(after.limit_violations, 0, "{robot}");
        // A walk: each foot stands about 60 % of the time, and both during the first 1.8 s.
        let share = after.contact_share.unwrap();
        assert!((0.6..0.9).contains(&share), "{robot}: {share}");
    }
}

#[test]
fn ground_modes_place_the_walk_as_documented() {
    let Some(walk) = mmm_testdata::corpus(WALK) else {
        return;
    };
    let w = default_weight();
    let (keep, keep_motion) = report(&walk, "g1", w, GroundMode::Keep);
    let (lowest, lowest_motion) = report(&walk, "g1", w, GroundMode::Lowest);
    let (per_contact, _) = report(&walk, "g1", w, GroundMode::PerContact);
    // `lowest` is `keep` shifted by one height: the same joints, the same vertical steps.
    assert_eq!(keep_motion.positions, lowest_motion.positions);
    let heights = |m: &RobotMotion| -> Vec<f64> {
        m.base
            .as_ref()
            .unwrap()
            .iter()
            .map(|p| p.root_position_mm[2])
            .collect()
    };
    let shift: Vec<f64> = heights(&lowest_motion)
        .iter()
        .zip(heights(&keep_motion))
        .map(|(a, b)| a - b)
        .collect();
    assert!(shift.iter().all(|s| (s - shift[0]).abs() < 1e-9));
    // Its lowest standing sole is on the floor: nothing in contact below it.
    assert!(lowest.ground_penetration_mm_max.unwrap() < 20.0);
    // Per contact: a standing foot never floats more than a few mm.
    assert!(per_contact.float_mm_max.unwrap() < 15.0, "{per_contact:?}");
    assert_eq!(keep.contact_share, per_contact.contact_share);
}

#[test]
fn the_standing_fixture_keeps_its_feet_still() {
    let wave = mmm_testdata::fixture("wave.xml");
    let (before, _) = report(&wave, "g1", 0.0, GroundMode::PerContact);
    let (after, out) = report(&wave, "g1", default_weight(), GroundMode::PerContact);
    // The subject stands (shifting its weight) for the whole motion: both feet in contact.
    assert!(after.contact_share.unwrap() > 0.95, "{after:?}");
    let contacts = out.contacts.as_ref().unwrap();
    assert_eq!(contacts.feet.len(), 2);
    let skate = |r: &RetargetReport| r.foot_skate_mm_per_s.unwrap();
    // The pelvis sways over the standing feet; the default pin weight trades skate against the
    // feet's TCP terms (73 → 40 mm/s on the G1, BENCHMARKS.md).
    let (skate_before, skate_after) = (skate(&before), skate(&after));
    assert!(
        skate_after < 0.7 * skate_before,
        "{skate_before} → {skate_after}"
    );
    assert!(after.tcp_error_mm_mean <= 1.1 * before.tcp_error_mm_mean);
    assert!(after.float_mm_max.unwrap() < 5.0, "{after:?}");
    assert!(after.ground_penetration_mm_max.unwrap() < 5.0, "{after:?}");
}
