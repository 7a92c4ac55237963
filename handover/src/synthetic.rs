//! Small synthetic handover clips: a fixture that needs no corpus, for tests, doctests and benches.
//!
//! The passer's right hand moves from a rest point to a handover point by a minimum-jerk profile;
//! the receiver's hand starts later and meets it there. The handover point varies per clip, so the
//! receiver's goal can only be inferred from the passer's motion, as in real handovers.

use crate::state::marker_motion;
use mmm::{Format, MotionFile};

/// Frame rate of the synthetic clips (the KTH rate).
pub const FPS: f64 = 24.0;

/// Deterministic xorshift generator.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn centred(&mut self, half: f64) -> f64 {
        (2.0 * self.uniform() - 1.0) * half
    }
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// `n` clips named `clip_<i>` with motions `passer` and `receiver` (marker `RHand`, mm), of about
/// `frames` frames each (±20 %), from `seed`.
pub fn clips(n: usize, frames: usize, seed: u64) -> Vec<(String, MotionFile)> {
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    (0..n)
        .map(|i| (format!("clip_{i}"), clip(&mut rng, frames)))
        .collect()
}

fn clip(rng: &mut Rng, frames: usize) -> MotionFile {
    let n = ((frames as f64) * (1.0 + rng.centred(0.2)))
        .round()
        .max(4.0) as usize;
    let goal = [rng.centred(0.12), rng.centred(0.12), rng.centred(0.08)];
    let p0 = [
        -0.35 + rng.centred(0.03),
        -0.25 + rng.centred(0.03),
        -0.2 + rng.centred(0.03),
    ];
    let r0 = [
        0.3 + rng.centred(0.03),
        0.05 + rng.centred(0.03),
        -0.15 + rng.centred(0.03),
    ];
    let delay = 0.15 + rng.centred(0.05);
    let times: Vec<f64> = (0..n).map(|i| i as f64 / FPS).collect();
    let mut passer = Vec::with_capacity(n);
    let mut receiver = Vec::with_capacity(n);
    for i in 0..n {
        let s = i as f64 / (n - 1) as f64;
        let a = min_jerk(s);
        let b = min_jerk((s - delay) / (1.0 - delay));
        passer.push(lerp(p0, goal, a, [0.0; 3]));
        receiver.push(lerp(r0, goal, b, [0.02, 0.0, 0.0]));
    }
    let label = vec!["RHand".to_string()];
    MotionFile {
        format: Format::V2,
        motions: vec![
            marker_motion("passer", &label, times.clone(), passer),
            marker_motion("receiver", &label, times, receiver),
        ],
        ..MotionFile::default()
    }
}

/// Point between `a` and `b + off` at fraction `s`, in mm.
fn lerp(a: [f64; 3], b: [f64; 3], s: f64, off: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| (a[k] + s * (b[k] + off[k] - a[k])) * 1e3)
}

/// Joints of the right arm that [`joint_clips`] moves (MMM reference model names).
pub const ARM_JOINTS: [&str; 4] = ["RSx_joint", "RSy_joint", "RSz_joint", "REx_joint"];

/// `n` clips like [`clips`] but given **only as joint angles** of the MMM reference model (a
/// `Kinematic` sensor of the right-arm joints and a `ModelPose`, no markers), subjects 1.75 m tall:
/// the passer stands 1.2 m in front of the receiver, facing it, and both raise the right arm to a
/// per-clip goal posture; the receiver starts later and its goal follows the passer's.
pub fn joint_clips(n: usize, frames: usize, seed: u64) -> Vec<(String, MotionFile)> {
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    (0..n)
        .map(|i| (format!("joint_clip_{i}"), joint_clip(&mut rng, frames)))
        .collect()
}

fn joint_clip(rng: &mut Rng, frames: usize) -> MotionFile {
    let n = ((frames as f64) * (1.0 + rng.centred(0.2)))
        .round()
        .max(4.0) as usize;
    // Shoulder flexion, abduction, rotation and elbow flexion at the handover, radians.
    let goal = [
        -0.9 + rng.centred(0.3),
        0.2 + rng.centred(0.2),
        rng.centred(0.2),
        0.6 + rng.centred(0.3),
    ];
    let delay = 0.15 + rng.centred(0.05);
    let times: Vec<f64> = (0..n).map(|i| i as f64 / FPS).collect();
    let (mut passer, mut receiver) = (Vec::with_capacity(n * 4), Vec::with_capacity(n * 4));
    for i in 0..n {
        let s = i as f64 / (n - 1) as f64;
        let (a, b) = (min_jerk(s), min_jerk((s - delay) / (1.0 - delay)));
        passer.extend(goal.iter().map(|g| a * g));
        receiver.extend(goal.iter().map(|g| b * (0.9 * g)));
    }
    let human = |name: &str, root_mm: [f64; 3], yaw: f64, q: Vec<f64>| mmm::Motion {
        name: name.to_string(),
        model: Some(mmm::ModelRef {
            path: "mmm.xml".into(),
            processor: Some(mmm::ModelProcessorConfig {
                kind: "Winter".into(),
                height_m: Some(1.75),
                mass_kg: Some(70.0),
                ..mmm::ModelProcessorConfig::default()
            }),
            ..mmm::ModelRef::default()
        }),
        sensors: vec![
            mmm::Sensor::ModelPose(mmm::ModelPoseSensor {
                timesteps_s: times.clone(),
                root_position_mm: vec![root_mm; n],
                root_rotation_rpy_rad: vec![[0.0, 0.0, yaw]; n],
                ..mmm::ModelPoseSensor::default()
            }),
            mmm::Sensor::Kinematic(mmm::KinematicSensor {
                joints: ARM_JOINTS.iter().map(|j| j.to_string()).collect(),
                timesteps_s: times.clone(),
                positions: q,
                ..mmm::KinematicSensor::default()
            }),
        ],
        ..mmm::Motion::default()
    };
    MotionFile {
        format: Format::V2,
        motions: vec![
            human("passer", [0.0, 1200.0, 950.0], std::f64::consts::PI, passer),
            human("receiver", [0.0, 0.0, 950.0], 0.0, receiver),
        ],
        ..MotionFile::default()
    }
}
