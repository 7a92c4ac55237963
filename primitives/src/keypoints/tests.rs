#![allow(clippy::unwrap_used)]
use super::*;

/// A two-channel reach with a via point: out to (1, 0.5), back through (0.5, 1); each
/// demonstration faster or slower and a little offset.
fn demo(duration_s: f64, offset: f64, rate_hz: f64) -> Demonstration {
    let frames = (duration_s * rate_hz) as usize + 1;
    let mut times_s = Vec::new();
    let mut values = Vec::new();
    for i in 0..frames {
        let t = i as f64 / rate_hz;
        let u = t / duration_s;
        let s = |u: f64| 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
        let (x, y) = if u < 0.5 {
            let w = s(u * 2.0);
            (w, 0.5 * w)
        } else {
            let w = s(u * 2.0 - 1.0);
            (1.0 - 0.5 * w, 0.5 + 0.5 * w)
        };
        times_s.push(t);
        values.extend([x + offset, y - offset]);
    }
    Demonstration { times_s, values }
}

#[test]
fn demonstrations_share_their_via_point() {
    let demos = [
        demo(2.0, 0.0, 100.0),
        demo(2.4, 0.02, 100.0),
        demo(1.8, -0.02, 120.0),
    ];
    let learnt = learn(&demos, 2, &LearnOptions::default()).unwrap();
    assert!(learnt.common.len() >= 2, "{:?}", learnt.common);
    for a in &learnt.demonstrations {
        eprintln!("{:?} {:?}", a.key_frames, a.states);
    }
    for p in &learnt.common {
        eprintln!("{:.3} {:?} {:?}", p.time_s, p.values, p.velocities);
    }
    let via = learnt
        .common
        .iter()
        .min_by(|a, b| {
            let d = |p: &CommonKeyPoint| (p.values[0] - 1.0).hypot(p.values[1] - 0.5);
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    assert!(
        (via.values[0] - 1.0).abs() < 0.05 && (via.values[1] - 0.5).abs() < 0.05,
        "{via:?}"
    );
    assert!((via.time_s - 1.0 * 2.0667 / 2.0).abs() < 0.15, "{via:?}");
    for a in &learnt.demonstrations {
        assert!(a.log_likelihood.is_finite());
        assert_eq!(a.states.len(), a.key_frames.len());
        assert!(a.states.windows(2).all(|w| w[1] >= w[0]));
    }
    let (times, values) = learnt.reproduce();
    assert_eq!(values.len(), times.len() * 2);
    assert!((times.last().unwrap() - learnt.duration_s).abs() < 1e-9);
    let held_out = demo(2.2, 0.01, 100.0);
    let to_held_out = |times: &[f64], values: &[f64]| {
        time_normalised_rms(
            (times, values),
            (&held_out.times_s, &held_out.values),
            2,
            100,
        )
    };
    let generalised = to_held_out(&times, &values);
    let training = demos
        .iter()
        .map(|d| to_held_out(&d.times_s, &d.values))
        .sum::<f64>()
        / 3.0;
    // The training demonstrations differ from the held-out one only by offsets of 0.01–0.03
    // (RMS about 0.017), less than the interpolation between a handful of key points costs.
    assert!(generalised < 0.03, "{generalised} (training: {training})");
}

#[test]
fn bad_demonstrations_are_errors() {
    let one = Demonstration {
        times_s: vec![0.0],
        values: vec![1.0, 2.0],
    };
    assert!(matches!(
        learn(&[one], 2, &LearnOptions::default()),
        Err(KeyPointError::TooFewFrames { frames: 1, .. })
    ));
    let mut nan = demo(1.0, 0.0, 50.0);
    nan.values[7] = f64::NAN;
    assert!(matches!(
        learn(&[demo(1.0, 0.0, 50.0), nan], 2, &LearnOptions::default()),
        Err(KeyPointError::NotFinite {
            demo: 1,
            frame: 3,
            channel: 1
        })
    ));
    assert!(matches!(
        learn(&[demo(1.0, 0.0, 50.0)], 3, &LearnOptions::default()),
        Err(KeyPointError::Shape { .. })
    ));
    assert!(matches!(
        learn(&[], 2, &LearnOptions::default()),
        Err(KeyPointError::NoDemonstrations)
    ));
}

#[test]
fn constant_channels_do_not_break_training() {
    let d = Demonstration {
        times_s: (0..50).map(|i| i as f64 * 0.01).collect(),
        values: vec![0.3; 50],
    };
    let learnt = learn(&[d.clone(), d], 1, &LearnOptions::default()).unwrap();
    assert!(learnt
        .model
        .variances
        .iter()
        .all(|v| v.is_finite() && *v > 0.0));
    let (_, values) = learnt.reproduce();
    assert!(values.iter().all(|v| (v - 0.3).abs() < 1e-12));
}
