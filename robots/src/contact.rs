//! Foot contacts: which foot stands on the floor in which frame, and how well a robot motion
//! keeps its standing feet still and on the floor (z = 0 of the MMM world).
//!
//! Contacts are detected on the human motion, on the sole point under each foot TCP (see
//! `ground.rs`), before any retargeting: the human's contacts are the ground truth the robot
//! should reproduce, and the same contacts measure a robot motion with and without the pins of
//! the retargeting. A foot is in contact while its sole is low and slow, with hysteresis:
//!
//! - it **enters** contact when its height above the human's floor is below
//!   [`ContactThresholds::enter_height_mm`] and its horizontal speed below
//!   [`ContactThresholds::enter_speed_mm_per_s`];
//! - it **leaves** contact when its height exceeds [`ContactThresholds::leave_height_mm`] or its
//!   speed exceeds [`ContactThresholds::leave_speed_mm_per_s`];
//! - gaps in a contact and contacts shorter than [`ContactThresholds::min_duration_s`] are
//!   dropped, so single-frame flickers neither start nor end one.
//!
//! The human's floor at a frame is the 5th percentile of the lowest sole per frame within 0.5 s
//! of it: a recorded motion need not put its floor exactly at z = 0 nor keep it level (a fitted
//! capture's floor drifts), and a few frames of marker noise must not set it.

use std::str::FromStr;

use nalgebra::Point3;

/// How a robot motion is placed on the floor (`--ground`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GroundMode {
    /// The base height as the human's root height, scaled: no floor placement (a human recorded
    /// above the floor gives a robot above it).
    Keep,
    /// One vertical shift for the whole motion: the lowest standing sole over the contact frames
    /// on z = 0.
    Lowest,
    /// Per frame: with a foot in contact, the lowest standing sole on z = 0; without one, the
    /// lowest sole as high above the floor as the human's, scaled (the default: every frame on
    /// the floor, the grounding of earlier versions).
    #[default]
    PerContact,
}

impl GroundMode {
    /// Every mode, in the order of `--help`.
    pub const ALL: [GroundMode; 3] = [GroundMode::Keep, GroundMode::Lowest, GroundMode::PerContact];

    /// The name on the command line: `keep`, `lowest`, `per-contact`.
    pub fn as_str(self) -> &'static str {
        match self {
            GroundMode::Keep => "keep",
            GroundMode::Lowest => "lowest",
            GroundMode::PerContact => "per-contact",
        }
    }
}

impl FromStr for GroundMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        GroundMode::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                format!("unknown ground mode `{s}`: expected keep, lowest or per-contact")
            })
    }
}

/// Thresholds of the contact detection, on the human's sole points (mm, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactThresholds {
    /// A foot enters contact below this height above the floor, mm.
    pub enter_height_mm: f64,
    /// A foot in contact leaves it above this height, mm.
    pub leave_height_mm: f64,
    /// A foot enters contact below this horizontal speed, mm/s.
    pub enter_speed_mm_per_s: f64,
    /// A foot in contact leaves it above this horizontal speed, mm/s.
    pub leave_speed_mm_per_s: f64,
    /// Contacts and gaps between contacts shorter than this are dropped, s.
    pub min_duration_s: f64,
}

impl ContactThresholds {
    /// The thresholds for walking humans, from the corpus walk (KIT `00001`, 1.82 m, 100 Hz:
    /// 1.8 s of standing, then three steps). A standing sole stays within 10 mm of the floor and
    /// below 75 mm/s; at heel-off it rises through 15–45 mm at 50–170 mm/s, then swings 40–190 mm
    /// high at 350–3,200 mm/s. Entering needs a sole below 15 mm and 100 mm/s; leaving, one above
    /// 25 mm or 200 mm/s, so the contact ends as the heel rises (a pin on a rising heel would pull
    /// it back down against the leg's target); 0.1 s is well under the walk's shortest stance
    /// (about 0.6 s) and drops one- to nine-frame flickers at 100 Hz.
    pub const WALKING: ContactThresholds = ContactThresholds {
        enter_height_mm: 15.0,
        leave_height_mm: 25.0,
        enter_speed_mm_per_s: 100.0,
        leave_speed_mm_per_s: 200.0,
        min_duration_s: 0.1,
    };
}

impl Default for ContactThresholds {
    fn default() -> Self {
        ContactThresholds::WALKING
    }
}

/// The contact frames of one foot.
#[derive(Debug, Clone, PartialEq)]
pub struct FootContact {
    /// The foot TCP's name in the profile.
    pub name: String,
    /// The robot's sole point of this foot (a point index of the retargeter's robot tree).
    pub sole_point: usize,
    /// Per frame: is the foot in contact.
    pub stance: Vec<bool>,
}

impl FootContact {
    /// Frames at which a contact starts (in contact, and not in the frame before).
    pub fn starts(&self, f: usize) -> bool {
        self.stance[f] && (f == 0 || !self.stance[f - 1])
    }
}

/// The contacts of every foot over a motion.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FootContacts {
    /// One entry per foot TCP of the profile.
    pub feet: Vec<FootContact>,
}

impl FootContacts {
    /// Is any foot in contact at frame `f`.
    pub fn any(&self, f: usize) -> bool {
        self.feet
            .iter()
            .any(|foot| foot.stance.get(f) == Some(&true))
    }

    /// Share of foot·frames in contact (0 without feet or frames).
    pub fn share(&self) -> f64 {
        let total: usize = self.feet.iter().map(|f| f.stance.len()).sum();
        let on: usize = self
            .feet
            .iter()
            .map(|f| f.stance.iter().filter(|s| **s).count())
            .sum();
        if total == 0 {
            0.0
        } else {
            on as f64 / total as f64
        }
    }
}

/// Per frame, is a foot in contact: `heights_mm` above the floor and `speeds_mm_per_s`
/// (horizontal) of its sole, at `timesteps_s`; see the module docs.
pub fn detect(
    heights_mm: &[f64],
    speeds_mm_per_s: &[f64],
    timesteps_s: &[f64],
    thresholds: &ContactThresholds,
) -> Vec<bool> {
    let mut on = false;
    let mut stance: Vec<bool> = heights_mm
        .iter()
        .zip(speeds_mm_per_s)
        .map(|(&h, &v)| {
            on = if on {
                h <= thresholds.leave_height_mm && v <= thresholds.leave_speed_mm_per_s
            } else {
                h < thresholds.enter_height_mm && v < thresholds.enter_speed_mm_per_s
            };
            on
        })
        .collect();
    drop_short_runs(&mut stance, false, timesteps_s, thresholds.min_duration_s);
    drop_short_runs(&mut stance, true, timesteps_s, thresholds.min_duration_s);
    stance
}

/// Flips the runs of `value` shorter than `min_s` (first to last frame) that lie between runs of
/// the other value; for `value == true` also those at either end.
fn drop_short_runs(stance: &mut [bool], value: bool, timesteps_s: &[f64], min_s: f64) {
    let n = stance.len();
    let mut start = 0;
    while start < n {
        let mut end = start;
        while end + 1 < n && stance[end + 1] == stance[start] {
            end += 1;
        }
        let inner = start > 0 && end + 1 < n;
        let short = timesteps_s[end] - timesteps_s[start] < min_s;
        if stance[start] == value && short && (value || inner) {
            stance[start..=end].iter_mut().for_each(|s| *s = !value);
        }
        start = end + 1;
    }
}

/// Horizontal speed of a track at each frame (central differences; one-sided at the ends), mm/s.
pub fn horizontal_speeds(track_mm: &[Point3<f64>], timesteps_s: &[f64]) -> Vec<f64> {
    let n = track_mm.len();
    (0..n)
        .map(|f| {
            let (a, b) = (f.saturating_sub(1), (f + 1).min(n.saturating_sub(1)));
            let dt = timesteps_s[b] - timesteps_s[a];
            if dt > 0.0 {
                horizontal_distance(&track_mm[a], &track_mm[b]) / dt
            } else {
                0.0
            }
        })
        .collect()
}

/// Distance in the floor plane, mm.
pub fn horizontal_distance(a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    (a.xy() - b.xy()).norm()
}

/// How well a robot motion keeps its contact feet still and on the floor (computed by
/// `report::contact_quality`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactQuality {
    /// Mean horizontal speed of the sole of a foot in contact (over consecutive contact frames
    /// of every foot), mm/s.
    pub foot_skate_mm_per_s: f64,
    /// Deepest sole below the floor over all frames and feet, mm (0: none below).
    pub ground_penetration_mm_max: f64,
    /// Highest sole of a foot in contact above the floor, mm.
    pub float_mm_max: f64,
    /// Share of foot·frames in contact.
    pub contact_share: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(n: usize) -> Vec<f64> {
        (0..n).map(|f| f as f64 * 0.01).collect()
    }

    #[test]
    fn hysteresis_keeps_a_contact_through_values_between_the_thresholds() {
        let t = ContactThresholds::WALKING;
        // Enters at 10 mm, stays through 20 mm (below the leave height), leaves at 60 mm.
        let mut heights = vec![10.0; 30];
        heights.extend(vec![20.0; 30]);
        heights.extend(vec![60.0; 30]);
        let speeds = vec![0.0; 90];
        let stance = detect(&heights, &speeds, &times(90), &t);
        assert!(stance[..60].iter().all(|s| *s));
        assert!(stance[60..].iter().all(|s| !*s));
        // Starting at 20 mm never enters.
        let stance = detect(&heights[30..], &speeds[30..], &times(60), &t);
        assert!(stance.iter().all(|s| !*s));
    }

    #[test]
    fn single_frame_flickers_neither_start_nor_end_a_contact() {
        let t = ContactThresholds::WALKING;
        let mut heights = vec![5.0; 200];
        heights[50] = 80.0; // one frame up: no end
        heights[80..].iter_mut().for_each(|h| *h = 100.0);
        heights[140] = 5.0; // one frame down in the swing: no start
        let speeds = vec![0.0; 200];
        let stance = detect(&heights, &speeds, &times(200), &t);
        assert!(stance[..80].iter().all(|s| *s));
        assert!(stance[80..].iter().all(|s| !*s));
    }

    #[test]
    fn a_fast_foot_is_not_in_contact() {
        let t = ContactThresholds::WALKING;
        let stance = detect(&[5.0; 40], &[2000.0; 40], &times(40), &t);
        assert!(stance.iter().all(|s| !*s));
    }

    #[test]
    fn ground_modes_read_back_their_names() {
        for m in GroundMode::ALL {
            assert_eq!(m.as_str().parse::<GroundMode>(), Ok(m));
        }
        assert!("floor".parse::<GroundMode>().is_err());
        assert_eq!(GroundMode::default(), GroundMode::PerContact);
    }

    #[test]
    fn speeds_are_horizontal() {
        let track = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(3.0, 4.0, 100.0),
            Point3::new(6.0, 8.0, 0.0),
        ];
        let v = horizontal_speeds(&track, &[0.0, 1.0, 2.0]);
        assert_eq!(v, vec![5.0, 5.0, 5.0]);
    }
}
