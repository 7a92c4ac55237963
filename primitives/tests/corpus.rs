//! DMPs on the corpus: the KIT motions of `../shared/corpus/mmm` reproduced within 0.5° RMS with
//! the default basis count, new goals reached without losing the shape, the 2013 variant not
//! mirroring; several demonstrations (KTH handover trials of one pair, strides of the Plug-in Gait
//! walk) generalised closer to a held-back one than the single demonstrations are.

use mmm_primitives::dmp::{
    joint_demonstration, learn, marker_demonstration, shape_correlation, Demonstration,
    Formulation, Parameters, Primitive, Reproduction, Trajectory,
};

/// The KIT human motions: (file, motion).
const KIT: [(&str, &str); 3] = [
    ("mmm/legacy_kitml/00001_mmm.xml", "subject_id_4"),
    (
        "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml",
        "true_1723",
    ),
    (
        "mmm/mmm2_bimanual/Pour_files_motions_2967_Pour1_cs_ms_0_20l_04__0000000000.xml",
        "true_1480",
    ),
];

fn kit_demos() -> Vec<(String, Demonstration)> {
    let mut out = Vec::new();
    for (rel, name) in KIT {
        let Some(path) = mmm_testdata::corpus(rel) else {
            continue;
        };
        let file = mmm::xml::read(&path).expect("KIT motion reads");
        let motion = file.motion(name).expect("motion");
        let demo = joint_demonstration(motion, None).expect("joints");
        out.push((rel.to_owned(), without_jumping_first_frame(rel, demo)));
    }
    out
}

/// The demonstration as it is learned: the legacy KIT motion's first frame jumps (the neck 15°
/// off in one frame) and is dropped with a warning; the others are learned whole.
fn without_jumping_first_frame(rel: &str, mut demo: Demonstration) -> Demonstration {
    let warnings = learn(std::slice::from_ref(&demo), &Parameters::default())
        .expect("learn")
        .warnings;
    assert_eq!(warnings.len(), usize::from(rel.contains("legacy")), "{rel}");
    if let Some(w) = warnings.first() {
        assert_eq!(w.kind, mmm::WarningKind::DataDropped);
        let n = demo.channels.len();
        demo.times_s.remove(0);
        demo.values.drain(..n);
    }
    demo
}

/// The reproduction at the demonstration's own time stamps (linear between output samples).
fn at_demo_times(out: &Trajectory, demo: &Demonstration, c: usize) -> Vec<f64> {
    let n = out.channels.len();
    let t0 = demo.times_s[0];
    demo.times_s
        .iter()
        .map(|&t| {
            let x = (t - t0) / (out.times_s[1] - out.times_s[0]);
            let i = (x.floor() as usize).min(out.frames() - 2);
            let w = (x - i as f64).clamp(0.0, 1.0);
            out.values[i * n + c] * (1.0 - w) + out.values[(i + 1) * n + c] * w
        })
        .collect()
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn kit_motions_are_reproduced_within_half_a_degree() {
    for (rel, demo) in kit_demos() {
        let prim = learn(std::slice::from_ref(&demo), &Parameters::default())
            .expect("learn")
            .primitive;
        let out = prim.reproduce(&Reproduction::default()).expect("reproduce");
        let (mut worst, mut worst_joint, mut all) = (0.0_f64, String::new(), 0.0);
        for c in 0..demo.channels.len() {
            let e = rms(&at_demo_times(&out, &demo, c), &demo.column(c));
            all += e * e;
            if e > worst {
                (worst, worst_joint) = (e, demo.channels[c].name.clone());
            }
        }
        let all = (all / demo.channels.len() as f64).sqrt();
        println!(
            "{rel}: {} joints, {} bases: RMS {:.3}° over all joints, worst {worst_joint} {:.3}°",
            demo.channels.len(),
            prim.channels[0].weights.len(),
            all.to_degrees(),
            worst.to_degrees()
        );
        assert!(all.to_degrees() <= 0.5, "{rel}");
        // The legacy motion's neck (BUN*) jitters by up to 0.12 rad from frame to frame at its
        // end, which no smooth primitive follows; every other joint stays within 0.5°.
        assert!(worst.to_degrees() <= 1.0, "{rel}: {worst_joint}");
    }
}

#[test]
fn a_10_hz_demonstration_needs_resampling() {
    let Some((rel, demo)) = kit_demos().into_iter().nth(1) else {
        return;
    };
    let direct = Parameters {
        resample_hz: None,
        ..Parameters::default()
    };
    let mut figures = Vec::new();
    for p in [direct, Parameters::default()] {
        let prim = learn(std::slice::from_ref(&demo), &p)
            .expect("learn")
            .primitive;
        let out = prim.reproduce(&Reproduction::default()).expect("reproduce");
        let worst = (0..demo.channels.len())
            .map(|c| rms(&at_demo_times(&out, &demo, c), &demo.column(c)))
            .fold(0.0, f64::max);
        figures.push(worst.to_degrees());
    }
    println!(
        "{rel} (10 Hz): worst joint RMS {:.2}° fitted directly, {:.3}° resampled to 100 Hz",
        figures[0], figures[1]
    );
    assert!(figures[1] < figures[0] && figures[1] <= 0.5);
}

/// The joints that move most in a demonstration (largest range), up to `count`.
fn moving_joints(demo: &Demonstration, count: usize) -> Vec<usize> {
    let mut ranges: Vec<(usize, f64)> = (0..demo.channels.len())
        .map(|c| {
            let y = demo.column(c);
            let (lo, hi) = y
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
            (c, hi - lo)
        })
        .collect();
    ranges.sort_by(|a, b| b.1.total_cmp(&a.1));
    ranges.into_iter().take(count).map(|(c, _)| c).collect()
}

/// The demonstration resampled at `frames` equally spaced phases (time-normalised), channel `c`.
fn normalised(values: &[f64], frames: usize) -> Vec<f64> {
    let n = values.len();
    (0..frames)
        .map(|k| {
            let x = k as f64 * (n - 1) as f64 / (frames - 1) as f64;
            let i = (x.floor() as usize).min(n - 2);
            let w = x - i as f64;
            values[i] * (1.0 - w) + values[i + 1] * w
        })
        .collect()
}

#[test]
fn a_new_goal_is_reached_and_keeps_the_shape() {
    for (rel, demo) in kit_demos() {
        let prim = learn(std::slice::from_ref(&demo), &Parameters::default())
            .expect("learn")
            .primitive;
        for c in moving_joints(&demo, 5) {
            let mut goal: Vec<f64> = prim.channels.iter().map(|ch| ch.goal).collect();
            goal[c] += 0.1;
            let out = prim
                .reproduce(&Reproduction {
                    goal: Some(goal.clone()),
                    settle_s: Some(prim.duration_s),
                    ..Reproduction::default()
                })
                .expect("reproduce");
            let column: Vec<f64> = (0..out.frames()).map(|f| out.frame(f)[c]).collect();
            let end = column[column.len() - 1];
            // The motion itself: the samples up to the duration, time-normalised.
            let frames = (prim.duration_s * 100.0).round() as usize + 1;
            let moved = &column[..frames.min(column.len())];
            let r = shape_correlation(&normalised(&demo.column(c), 200), &normalised(moved, 200));
            println!(
                "{rel}: {} goal +0.1 rad: ends {:.2e} rad from it, shape correlation {r:.4}",
                demo.channels[c].name,
                (end - goal[c]).abs()
            );
            assert!((end - goal[c]).abs() < 1e-3, "{}", demo.channels[c].name);
            assert!(r >= 0.95, "{}: {r}", demo.channels[c].name);
        }
    }
}

#[test]
fn a_goal_across_the_start_mirrors_only_in_2002() {
    let Some((rel, demo)) = kit_demos().into_iter().next() else {
        return;
    };
    for c in moving_joints(&demo, 3) {
        let mut seen = Vec::new();
        for formulation in [Formulation::Ijspeert2002, Formulation::Ijspeert2013] {
            let p = Parameters {
                formulation,
                ..Parameters::default()
            };
            let prim = learn(std::slice::from_ref(&demo), &p)
                .expect("learn")
                .primitive;
            let ch = &prim.channels[c];
            let mut goal: Vec<f64> = prim.channels.iter().map(|x| x.goal).collect();
            goal[c] = ch.start - (ch.goal - ch.start);
            let out = prim
                .reproduce(&Reproduction {
                    goal: Some(goal),
                    ..Reproduction::default()
                })
                .expect("reproduce");
            let column: Vec<f64> = (0..out.frames()).map(|f| out.frame(f)[c]).collect();
            seen.push(shape_correlation(
                &normalised(&demo.column(c), 200),
                &normalised(&column, 200),
            ));
        }
        println!(
            "{rel}: {} goal mirrored about the start: shape correlation 2002 {:.3}, 2013 {:.3}",
            demo.channels[c].name, seen[0], seen[1]
        );
        assert!(seen[0] < 0.0 && seen[1] > 0.0, "{}", demo.channels[c].name);
    }
}

/// Leave-one-out over `demos`: the primitive of the others reproduced with the held-back one's
/// start, goal and duration, against the same for each single training demonstration. Returns
/// (mean RMS of the generalised motion, mean RMS of the single demonstrations), in the unit of
/// the channels.
fn leave_one_out(demos: &[Demonstration], p: &Parameters) -> (f64, f64) {
    let (mut generalised, mut single) = (0.0, 0.0);
    for held in 0..demos.len() {
        let target = &demos[held];
        let training: Vec<Demonstration> = demos
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != held)
            .map(|(_, d)| d.clone())
            .collect();
        let error = |prim: &Primitive| -> f64 {
            let n = target.channels.len();
            let how = Reproduction {
                start: Some(target.values[..n].to_vec()),
                goal: Some(target.values[target.values.len() - n..].to_vec()),
                duration_s: Some(target.times_s[target.frames() - 1] - target.times_s[0]),
                ..Reproduction::default()
            };
            let out = prim.reproduce(&how).expect("reproduce");
            let sq: f64 = (0..n)
                .map(|c| rms(&at_demo_times(&out, target, c), &target.column(c)).powi(2))
                .sum();
            (sq / n as f64).sqrt()
        };
        let all = learn(&training, p).expect("learn").primitive;
        generalised += error(&all);
        single += training
            .iter()
            .map(|d| error(&learn(std::slice::from_ref(d), p).expect("learn").primitive))
            .sum::<f64>()
            / training.len() as f64;
    }
    let k = demos.len() as f64;
    (generalised / k, single / k)
}

#[test]
fn handover_trials_generalise_to_a_held_back_one() {
    let Some(dir) = mmm_testdata::corpus("handover/kth_stl_handovers/learning_data") else {
        return;
    };
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("P1_S1_"))
        })
        .collect();
    paths.sort();
    paths.truncate(10);
    let demos: Vec<Demonstration> = paths
        .iter()
        .map(|p| {
            let file = mmm_converters::text::kth::read(p).expect("KTH trial");
            let taker = file.motion("taker").expect("taker");
            marker_demonstration(taker, &["RHand".to_owned()]).expect("RHand")
        })
        .collect();
    let (generalised, single) = leave_one_out(&demos, &Parameters::default());
    println!(
        "KTH P1_S1, {} trials, receiver hand (Cartesian): held-back RMS {generalised:.1} mm \
         generalised, {single:.1} mm single demonstrations on average",
        demos.len()
    );
    assert!(generalised < single);
}

/// The strides of one foot: from one lowest point of its heel marker to the next.
fn strides(markers: &Demonstration) -> Vec<Demonstration> {
    let z = markers.column(2);
    let n = z.len();
    let lowest: Vec<usize> = (10..n - 10)
        .filter(|&i| (i - 10..=i + 10).all(|j| z[j] >= z[i]))
        .collect();
    let mut minima: Vec<usize> = Vec::new();
    for i in lowest {
        if minima.last().is_none_or(|&m| i > m + 20) {
            minima.push(i);
        }
    }
    minima
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let t0 = markers.times_s[a];
            Demonstration {
                channels: markers.channels.clone(),
                times_s: markers.times_s[a..=b].iter().map(|t| t - t0).collect(),
                values: markers.values[a * 3..(b + 1) * 3].to_vec(),
            }
        })
        .collect()
}

#[test]
fn plug_in_gait_strides_generalise_to_a_held_back_one() {
    let Some(path) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let capture = mmm_converters::capture::read(&path).expect("C3D");
    let file = capture.to_motion_file();
    let motion = &file.motions[0];
    let mut demos = Vec::new();
    for heel in ["LHEE", "RHEE"] {
        let mut markers = marker_demonstration(motion, &[heel.to_owned()]).expect("heel marker");
        // Left and right strides as demonstrations of one heel.
        for (c, axis) in markers.channels.iter_mut().zip(["x", "y", "z"]) {
            c.name = format!("heel_{axis}");
        }
        demos.extend(strides(&markers));
    }
    assert!(demos.len() >= 3, "{} strides", demos.len());
    let (generalised, single) = leave_one_out(&demos, &Parameters::default());
    println!(
        "Plug-in Gait walk, {} strides (heel markers, Cartesian): held-back RMS {generalised:.1} mm \
         generalised, {single:.1} mm single demonstrations on average",
        demos.len()
    );
    assert!(generalised < single);
}
