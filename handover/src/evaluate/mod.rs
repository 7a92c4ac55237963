//! Leave-one-out / leave-one-group-out evaluation of the database against its peer and two baselines
//! computed on the same folds ([`Method`]): Interaction ProMP with estimated phase (and, told the
//! duration, its oracle variant), the time-normalised mean receiver trajectory (told the duration)
//! and k-nearest-neighbour regression of the receiver from the passer's window of positions.
//! Streaming for every method: at each frame the passer up to that frame is known and the receiver
//! at that frame is predicted. Figures per trial, pooled, over the last 50 % of each trial, with
//! bootstrap intervals over trials and per group (`score.rs`).

use crate::db::{build, BuildParams, Database};
use crate::error::{Error, Result};
use crate::promp::{Demo, Ipromp, Promp, PrompParams};
use crate::state::{self, Track};
use crate::synth::{synthesize, SynthParams, Synthesizer};
use mmm::MotionFile;
use regex::Regex;
use serde::{Deserialize, Serialize};
use std::fmt;

mod score;

use score::TrialErrors;
pub use score::{Bootstrap, Figures, Interval};

/// A method of the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The database of the seed papers (search + Eq. 4 synthesis), streaming.
    Database,
    /// The database's synthesis blended with the estimated-phase Interaction ProMP's prediction
    /// ([`EvalParams::promp_blend`]), streaming; not told the duration.
    DatabaseIpromp,
    /// Interaction ProMP with the duration estimated from the passer frames so far, streaming.
    Ipromp,
    /// Interaction ProMP told each test trial's duration (an oracle).
    IprompOracle,
    /// The time-normalised mean receiver trajectory (told the duration).
    Mean,
    /// kNN regression of the receiver from the passer's window of positions.
    Knn,
}

impl Method {
    /// Every method, in report order.
    pub const ALL: [Method; 6] = [
        Method::Database,
        Method::DatabaseIpromp,
        Method::Ipromp,
        Method::IprompOracle,
        Method::Mean,
        Method::Knn,
    ];

    /// Whether the method is given each test trial's duration (an oracle the others lack).
    pub fn told_duration(self) -> bool {
        matches!(self, Method::IprompOracle | Method::Mean)
    }

    /// The name used on the command line (`--methods`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Database => "database",
            Method::DatabaseIpromp => "database+ipromp",
            Method::Ipromp => "ipromp",
            Method::IprompOracle => "ipromp-oracle",
            Method::Mean => "mean",
            Method::Knn => "knn",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s.trim())
            .ok_or_else(|| {
                Error::param(
                    "methods",
                    format!(
                        "unknown method {s:?} (database, database+ipromp, ipromp, ipromp-oracle, \
                         mean, knn)"
                    ),
                )
            })
    }
}

/// Parameters of [`evaluate()`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalParams {
    /// How each fold's database is built from its training clips.
    pub build: BuildParams,
    /// How the receiver is synthesised on the test clips.
    pub synth: SynthParams,
    /// Folds: clips whose names give the same key (first capture group, else the whole match) are
    /// left out together; `None` = leave one clip out.
    pub group_by: Option<String>,
    /// The methods compared, in report order (differences are taken against the first).
    pub methods: Vec<Method>,
    /// Neighbours of the kNN baseline.
    pub knn_k: usize,
    /// The Interaction ProMP peer.
    pub promp: PrompParams,
    /// Weight of the IProMP prediction in [`Method::DatabaseIpromp`] (0 = the database alone).
    pub promp_blend: f64,
    /// Resampling of the trials for the 95 % intervals.
    pub bootstrap: Bootstrap,
    /// Window widths (frames) whose search time is measured (the paper's Fig. 7).
    pub timing_widths: Vec<usize>,
    /// Test clips of the first fold used for the timing sweep.
    pub timing_clips: usize,
}

impl Default for EvalParams {
    fn default() -> Self {
        EvalParams {
            build: BuildParams::default(),
            synth: SynthParams::default(),
            group_by: None,
            methods: Method::ALL.to_vec(),
            knn_k: 5,
            promp: PrompParams::default(),
            promp_blend: 0.3,
            bootstrap: Bootstrap {
                resamples: 1000,
                seed: 20,
            },
            timing_widths: (1..=7).collect(),
            timing_clips: 20,
        }
    }
}

/// Error figures of one method over all test clips (streaming: at each frame the methods have seen
/// the passer up to that frame and predict the receiver at that frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodScore {
    /// The method with its parameters, e.g. `database (m=10, wc=…)`, `mean trajectory
    /// (time-normalised)`, `kNN-5 on passer window`.
    pub method: String,
    /// Which method.
    pub id: Method,
    /// Whether it was given each test trial's duration.
    pub told_duration: bool,
    /// RMS receiver-marker distance over all test frames (pooled), mm.
    pub rmse_mm: f64,
    /// Mean over clips of each clip's RMSE, mm.
    pub clip_rmse_mm: f64,
    /// All figures with bootstrap 95 % intervals over trials.
    pub figures: Figures,
    /// Mean squared distance over the last 0.5 s of each clip, m² (\[Y13\] Table III).
    pub mse_last_0_5s_m2: f64,
    /// Per group (`group_by` key, fold order): trials, mean per-trial RMSE and pooled RMSE, mm.
    pub groups: Vec<GroupScore>,
}

/// One group's figures under one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupScore {
    /// The group key.
    pub group: String,
    /// Trials of the group.
    pub trials: usize,
    /// Mean of the trials' RMSEs, mm.
    pub trial_rmse_mm: f64,
    /// Pooled RMSE, mm.
    pub pooled_rmse_mm: f64,
}

/// A method's mean per-trial RMSE minus the first method's, paired over the same trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    /// The method.
    pub method: Method,
    /// The method it is compared with (the first of [`EvalParams::methods`]).
    pub against: Method,
    /// Difference of the mean per-trial RMSE (positive: `against` is better), with its interval.
    pub trial_rmse: Interval,
}

/// When the synthesised receiver starts moving relative to the passer's arrival.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeadTime {
    /// Median over clips of (passer arrival − synthesised receiver onset), s; positive = early.
    pub median_s: f64,
    /// Share of clips with a positive lead.
    pub positive_share: f64,
    /// The same median for the true receiver, for reference.
    pub true_receiver_median_s: f64,
}

/// Search time per sliding-window update at one window width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WidthTiming {
    /// Sliding-window width, frames.
    pub window_frames: usize,
    /// Median search time per update, µs.
    pub median_us: f64,
    /// 95th percentile of the search time per update, µs.
    pub p95_us: f64,
    /// RMS receiver-marker distance at this width over the timing clips, mm.
    pub rmse_mm: f64,
}

/// The result of [`evaluate()`]; `Display` prints the table, `serde_json` gives the JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Number of clips evaluated.
    pub clips: usize,
    /// Number of folds (clips or `group_by` groups left out together).
    pub folds: usize,
    /// Frames synthesised over all test clips.
    pub test_frames: usize,
    /// Sliding-window width used, frames (from the synthesis window at the clips' frame rate).
    pub window_frames: usize,
    /// Mean frames, layers and bottom-layer nodes of the fold databases.
    pub db_frames: f64,
    /// Mean number of tree layers of the fold databases.
    pub db_layers: f64,
    /// Mean number of bottom-layer nodes of the fold databases.
    pub db_bottom_nodes: f64,
    /// Scores of [`EvalParams::methods`], in that order.
    pub methods: Vec<MethodScore>,
    /// Each further method's mean per-trial RMSE minus the first method's, paired.
    pub differences: Vec<Difference>,
    /// How the intervals were drawn.
    pub bootstrap: Bootstrap,
    /// When the synthesised receiver starts moving relative to the passer (database method; NaN
    /// without it).
    pub lead_time: LeadTime,
    /// Search time per window width in [`EvalParams::timing_widths`].
    pub search_time: Vec<WidthTiming>,
}

impl Evaluation {
    /// The score of `method`, if it was evaluated.
    pub fn score(&self, method: Method) -> Option<&MethodScore> {
        self.methods.iter().find(|m| m.id == method)
    }
}

/// Leave-one-out (or leave-one-group-out) build-and-synthesise over `clips`.
pub fn evaluate(
    clips: &[(String, MotionFile)],
    passer: &str,
    receiver: &str,
    p: &EvalParams,
) -> Result<Evaluation> {
    let groups = groups(clips, p.group_by.as_deref())?;
    let folds: Vec<Fold> = groups
        .iter()
        .map(|(key, test)| Fold {
            key: key.clone(),
            train: (0..clips.len())
                .filter(|i| !test.contains(i))
                .map(|i| &clips[i])
                .collect(),
            test: test.iter().map(|&i| &clips[i]).collect(),
        })
        .collect();
    run_folds(&folds, clips.len(), (passer, receiver), p)
}

/// Held-out evaluation across two clip sets: for each group (`p.group_by`, required) of `test`, the
/// database is built from the clips of `train` in **other** groups and tested on that group's clips
/// of `test`. With the KTH `learning_data` as `train`, `validation_data` as `test` and groups =
/// pairs, no test trial and no test pair is ever in the database.
pub fn evaluate_held_out(
    train: &[(String, MotionFile)],
    test: &[(String, MotionFile)],
    passer: &str,
    receiver: &str,
    p: &EvalParams,
) -> Result<Evaluation> {
    if p.group_by.is_none() {
        return Err(Error::param("group_by", "held-out evaluation needs groups"));
    }
    let train_groups = groups(train, p.group_by.as_deref())?;
    let folds: Vec<Fold> = groups(test, p.group_by.as_deref())?
        .into_iter()
        .map(|(key, idx)| Fold {
            key: key.clone(),
            train: train_groups
                .iter()
                .filter(|g| g.0 != key)
                .flat_map(|g| g.1.iter().map(|&i| &train[i]))
                .collect(),
            test: idx.iter().map(|&i| &test[i]).collect(),
        })
        .collect();
    run_folds(&folds, test.len(), (passer, receiver), p)
}

/// One fold: the clips the database is built from and the clips it is tested on.
struct Fold<'a> {
    key: String,
    train: Vec<&'a (String, MotionFile)>,
    test: Vec<&'a (String, MotionFile)>,
}

fn run_folds(
    folds: &[Fold],
    clips: usize,
    (passer, receiver): (&str, &str),
    p: &EvalParams,
) -> Result<Evaluation> {
    if folds.len() < 2 {
        return Err(Error::param("group_by", "need at least two folds"));
    }
    if p.methods.is_empty() {
        return Err(Error::param("methods", "no method to evaluate"));
    }
    let mut acc = Accumulator::new(p.methods.len());
    let mut timing = Vec::new();
    let mut stats = [0.0; 3];
    for (f, fold) in folds.iter().enumerate() {
        let train: Vec<(String, MotionFile)> = fold.train.iter().map(|&c| c.clone()).collect();
        let db = build(&train, passer, receiver, &p.build)?;
        stats[0] += db.frames() as f64;
        stats[1] += db.tree.layers.len() as f64;
        stats[2] += db.tree.layers[db.bottom()].len() as f64;
        let base = Baselines::fit(&db, &train, p)?;
        acc.groups.push(fold.key.clone());
        for &clip in &fold.test {
            evaluate_clip(&db, &base, clip, p, &mut acc)?;
        }
        if f == 0 && p.methods.contains(&Method::Database) {
            let sample: Vec<&(String, MotionFile)> =
                fold.test.iter().take(p.timing_clips).copied().collect();
            timing = time_widths(&db, &sample, p)?;
        }
    }
    let nf = folds.len() as f64;
    let draws = score::resamples(acc.trial_group.len(), &p.bootstrap);
    Ok(Evaluation {
        clips,
        folds: folds.len(),
        test_frames: acc.frames,
        window_frames: p.synth.window_frames(acc.fps),
        db_frames: stats[0] / nf,
        db_layers: stats[1] / nf,
        db_bottom_nodes: stats[2] / nf,
        methods: acc.scores(p, &draws),
        differences: acc.differences(p, &draws),
        bootstrap: p.bootstrap,
        lead_time: acc.lead_time(),
        search_time: timing,
    })
}

/// Clip index sets by group key (first capture group of `group_by`, else the whole match; the clip
/// name when it does not match), in order of first appearance; one clip per group without a pattern.
fn groups(
    clips: &[(String, MotionFile)],
    group_by: Option<&str>,
) -> Result<Vec<(String, Vec<usize>)>> {
    let Some(pattern) = group_by else {
        return Ok(clips
            .iter()
            .enumerate()
            .map(|(i, c)| (c.0.clone(), vec![i]))
            .collect());
    };
    let re = Regex::new(pattern)?;
    let mut keys: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, (name, _)) in clips.iter().enumerate() {
        let key = match re.captures(name) {
            Some(c) => c
                .get(1)
                .or_else(|| c.get(0))
                .map_or(name.clone(), |m| m.as_str().to_string()),
            None => name.clone(),
        };
        match keys.iter_mut().find(|k| k.0 == key) {
            Some(k) => k.1.push(i),
            None => keys.push((key, vec![i])),
        }
    }
    Ok(keys)
}

/// Samples of the normalised-time mean receiver trajectory.
const MEAN_SAMPLES: usize = 101;

/// The two baselines fitted on the training clips.
struct Baselines {
    /// Mean receiver positions at normalised time s = i / (MEAN_SAMPLES − 1), per marker, m.
    mean: Vec<Vec<[f64; 3]>>,
    /// kNN features (passer window positions, m) and targets (receiver positions, m).
    features: Vec<f64>,
    targets: Vec<Vec<[f64; 3]>>,
    width: usize,
    /// The Interaction ProMP over the training clips (when an IProMP method is evaluated).
    promp: Option<Ipromp>,
}

impl Baselines {
    fn fit(db: &Database, train: &[(String, MotionFile)], p: &EvalParams) -> Result<Baselines> {
        let width = p.synth.window_frames(db.meta.fps);
        let mut b = Baselines {
            mean: vec![vec![[0.0; 3]; db.meta.receiver_labels.len()]; MEAN_SAMPLES],
            features: Vec::new(),
            targets: Vec::new(),
            width,
            promp: None,
        };
        let mut demos = Vec::new();
        for (name, file) in train {
            let (pt, rt) = tracks(db, name, file)?;
            demos.push(demo(&pt, &rt));
            for (s, row) in b.mean.iter_mut().enumerate() {
                let at = resample(&rt, s as f64 / (MEAN_SAMPLES - 1) as f64);
                row.iter_mut()
                    .zip(at)
                    .for_each(|(m, v)| (0..3).for_each(|a| m[a] += v[a]));
            }
            for i in 0..pt.frames() {
                b.features.extend(window_features(&pt, i, width));
                b.targets.push(rt.frame(i).to_vec());
            }
        }
        let n = train.len().max(1) as f64;
        b.mean
            .iter_mut()
            .flatten()
            .for_each(|m| m.iter_mut().for_each(|v| *v /= n));
        let promp = [Method::Ipromp, Method::IprompOracle, Method::DatabaseIpromp]
            .iter()
            .any(|m| p.methods.contains(m));
        if promp {
            let dims = (
                3 * db.meta.passer_labels.len(),
                3 * db.meta.receiver_labels.len(),
            );
            let model = Promp::fit(&demos, dims.0, dims.1, &p.promp)?;
            b.promp = Some(Ipromp::new(model)?);
        }
        Ok(b)
    }

    fn mean_at(&self, s: f64) -> Vec<[f64; 3]> {
        let x = s.clamp(0.0, 1.0) * (MEAN_SAMPLES - 1) as f64;
        let i = (x.floor() as usize).min(MEAN_SAMPLES - 2);
        let f = x - i as f64;
        self.mean[i]
            .iter()
            .zip(&self.mean[i + 1])
            .map(|(a, b)| [0, 1, 2].map(|k| a[k] + f * (b[k] - a[k])))
            .collect()
    }

    fn knn(&self, query: &[f64], k: usize) -> Vec<[f64; 3]> {
        let dim = query.len();
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
        for (j, row) in self.features.chunks_exact(dim).enumerate() {
            let d2: f64 = row.iter().zip(query).map(|(a, b)| (a - b) * (a - b)).sum();
            if best.len() < k || d2 < best[best.len() - 1].0 {
                let at = best.partition_point(|e| e.0 <= d2);
                best.insert(at, (d2, j));
                best.truncate(k);
            }
        }
        let markers = self.targets.first().map_or(0, Vec::len);
        let mut out = vec![[0.0; 3]; markers];
        for &(_, j) in &best {
            out.iter_mut()
                .zip(&self.targets[j])
                .for_each(|(o, t)| (0..3).for_each(|a| o[a] += t[a]));
        }
        let n = best.len().max(1) as f64;
        out.iter_mut()
            .for_each(|o| o.iter_mut().for_each(|v| *v /= n));
        out
    }
}

/// Passer and receiver tracks of a clip, with the database's labels.
fn tracks(db: &Database, name: &str, file: &MotionFile) -> Result<(Track, Track)> {
    let p = state::motion(file, &db.meta.passer, name)?;
    let r = state::motion(file, &db.meta.receiver, name)?;
    Ok((
        state::track(&p, &db.meta.passer_labels)?,
        state::track(&r, &db.meta.receiver_labels)?,
    ))
}

/// Receiver positions at normalised time s (linear interpolation between frames).
fn resample(t: &Track, s: f64) -> Vec<[f64; 3]> {
    let x = s * (t.frames() - 1) as f64;
    let i = (x.floor() as usize).min(t.frames().saturating_sub(2));
    let f = (x - i as f64).clamp(0.0, 1.0);
    let j = (i + 1).min(t.frames() - 1);
    t.frame(i)
        .iter()
        .zip(t.frame(j))
        .map(|(a, b)| [0, 1, 2].map(|k| a[k] + f * (b[k] - a[k])))
        .collect()
}

/// Passer positions of frames i−w+1..=i (the first frame repeated before the clip starts), flat.
fn window_features(t: &Track, i: usize, w: usize) -> Vec<f64> {
    (0..w)
        .flat_map(|k| {
            t.frame((i + k + 1).saturating_sub(w))
                .iter()
                .flatten()
                .copied()
                .collect::<Vec<_>>()
        })
        .collect()
}

/// A clip's tracks as a ProMP demonstration (positions, m).
fn demo(pt: &Track, rt: &Track) -> Demo {
    let flat = |t: &Track| t.positions_m.iter().flatten().copied().collect();
    Demo {
        passer: flat(pt),
        receiver: flat(rt),
    }
}

/// Per-method, per-trial errors, plus clip timing figures.
struct Accumulator {
    /// Per method (in [`EvalParams::methods`] order), per trial.
    trials: Vec<Vec<TrialErrors>>,
    /// Group (index into `groups`) of each trial.
    trial_group: Vec<usize>,
    /// Fold keys.
    groups: Vec<String>,
    frames: usize,
    fps: f64,
    leads: Vec<f64>,
    true_leads: Vec<f64>,
}

fn evaluate_clip(
    db: &Database,
    base: &Baselines,
    clip: &(String, MotionFile),
    p: &EvalParams,
    acc: &mut Accumulator,
) -> Result<()> {
    let (pt, rt) = tracks(db, &clip.0, &clip.1)?;
    let n = pt.frames();
    for (m, &method) in p.methods.iter().enumerate() {
        let pred = predict(db, base, clip, &pt, method, p)?;
        if method == Method::Database {
            acc.lead_times(db, &pt, &pred, &rt);
        }
        let sq: Vec<f64> = (0..n).map(|i| sq_m2(&pred[i], rt.frame(i))).collect();
        acc.trials[m].push(TrialErrors::of(&sq, &pt.times_s));
    }
    acc.trial_group.push(acc.groups.len() - 1);
    acc.frames += n;
    acc.fps = db.meta.fps;
    Ok(())
}

/// The receiver positions (m) `method` predicts at every frame of a test clip, streaming.
fn predict(
    db: &Database,
    base: &Baselines,
    clip: &(String, MotionFile),
    pt: &Track,
    method: Method,
    p: &EvalParams,
) -> Result<Vec<Vec<[f64; 3]>>> {
    let n = pt.frames();
    Ok(match method {
        Method::Database => {
            let (synth, _) = synthesize(db, &clip.1, &p.synth)?;
            let synth_m: Track = state::track(&synth.motions[0], &db.meta.receiver_labels)?;
            (0..n).map(|i| synth_m.frame(i).to_vec()).collect()
        }
        Method::DatabaseIpromp => {
            let db_pred = predict(db, base, clip, pt, Method::Database, p)?;
            let ip_pred = predict(db, base, clip, pt, Method::Ipromp, p)?;
            blend(&db_pred, &ip_pred, p.promp_blend)
        }
        Method::Ipromp | Method::IprompOracle => {
            let Some(ip) = &base.promp else {
                return Err(Error::param("methods", "IProMP not fitted"));
            };
            let oracle;
            let ip = match method {
                Method::IprompOracle => {
                    oracle = Ipromp::oracle(ip.model().clone(), n)?;
                    &oracle
                }
                _ => ip,
            };
            promp_predictions(ip, pt, db.meta.receiver_labels.len())
        }
        Method::Mean => (0..n)
            .map(|i| base.mean_at(i as f64 / (n - 1).max(1) as f64))
            .collect(),
        Method::Knn => (0..n)
            .map(|i| base.knn(&window_features(pt, i, base.width), p.knn_k.max(1)))
            .collect(),
    })
}

/// (1 − `alpha`) · `a` + `alpha` · `b`, frame by frame and marker by marker.
fn blend(a: &[Vec<[f64; 3]>], b: &[Vec<[f64; 3]>], alpha: f64) -> Vec<Vec<[f64; 3]>> {
    a.iter()
        .zip(b)
        .map(|(fa, fb)| {
            fa.iter()
                .zip(fb)
                .map(|(x, y)| [0, 1, 2].map(|k| (1.0 - alpha) * x[k] + alpha * y[k]))
                .collect()
        })
        .collect()
}

/// IProMP receiver predictions at every frame, conditioned on the passer up to that frame.
fn promp_predictions(ip: &Ipromp, pt: &Track, markers: usize) -> Vec<Vec<[f64; 3]>> {
    let mut stream = ip.stream();
    let mut out = vec![0.0; 3 * markers];
    (0..pt.frames())
        .map(|i| {
            let passer: Vec<f64> = pt.frame(i).iter().flatten().copied().collect();
            stream.push(&passer, &mut out);
            out.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        })
        .collect()
}

fn sq_m2(pred: &[[f64; 3]], truth: &[[f64; 3]]) -> f64 {
    let n = pred.len().min(truth.len()).max(1) as f64;
    pred.iter()
        .zip(truth)
        .map(|(a, b)| dist(*a, *b).powi(2))
        .sum::<f64>()
        / n
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Share of the total path that counts as "moving" or "arrived".
const MOTION_SHARE: f64 = 0.1;

/// First frame where the passer's first marker is within 10 % of its start–end distance of the
/// handover point (its final position: the clips end at the transfer).
fn arrival_frame(t: &Track) -> usize {
    let n = t.frames();
    let goal = t.frame(n - 1)[0];
    let total = dist(t.frame(0)[0], goal);
    (0..n)
        .find(|&i| dist(t.frame(i)[0], goal) <= MOTION_SHARE * total)
        .unwrap_or(n - 1)
}

/// First frame where the first marker has moved 10 % of `scale` from its first position.
fn onset_frame(frames: &[Vec<[f64; 3]>], scale: f64) -> Option<usize> {
    let start = frames.first()?[0];
    (0..frames.len()).find(|&i| dist(frames[i][0], start) >= MOTION_SHARE * scale)
}

impl Accumulator {
    fn new(methods: usize) -> Accumulator {
        Accumulator {
            trials: vec![Vec::new(); methods],
            trial_group: Vec::new(),
            groups: Vec::new(),
            frames: 0,
            fps: 0.0,
            leads: Vec::new(),
            true_leads: Vec::new(),
        }
    }

    /// Lead times of the synthesised (`synth`) and true (`rt`) receiver against the passer `pt`.
    fn lead_times(&mut self, db: &Database, pt: &Track, synth: &[Vec<[f64; 3]>], rt: &Track) {
        let n = pt.frames();
        let arrival = arrival_frame(pt);
        let scale = dist(rt.frame(0)[0], rt.frame(n - 1)[0]);
        let dt = 1.0 / db.meta.fps.max(1e-9);
        if let Some(o) = onset_frame(synth, scale) {
            self.leads.push((arrival as f64 - o as f64) * dt);
        }
        let truth: Vec<Vec<[f64; 3]>> = (0..n).map(|i| rt.frame(i).to_vec()).collect();
        if let Some(o) = onset_frame(&truth, scale) {
            self.true_leads.push((arrival as f64 - o as f64) * dt);
        }
    }

    fn scores(&self, p: &EvalParams, draws: &[Vec<usize>]) -> Vec<MethodScore> {
        p.methods
            .iter()
            .zip(&self.trials)
            .map(|(&id, trials)| {
                let figures = score::figures(trials, draws);
                MethodScore {
                    method: method_label(id, p),
                    id,
                    told_duration: id.told_duration(),
                    rmse_mm: figures.pooled_rmse.mm,
                    clip_rmse_mm: figures.trial_rmse.mm,
                    figures,
                    mse_last_0_5s_m2: mean(
                        &trials.iter().map(|t| t.last_0_5s_m2).collect::<Vec<_>>(),
                    ),
                    groups: self.group_scores(trials, p),
                }
            })
            .collect()
    }

    fn group_scores(&self, trials: &[TrialErrors], p: &EvalParams) -> Vec<GroupScore> {
        if p.group_by.is_none() {
            return Vec::new();
        }
        (0..self.groups.len())
            .map(|g| {
                let idx: Vec<usize> = (0..trials.len())
                    .filter(|&i| self.trial_group[i] == g)
                    .collect();
                GroupScore {
                    group: self.groups[g].clone(),
                    trials: idx.len(),
                    trial_rmse_mm: score::trial_rmse_mm(trials, &idx),
                    pooled_rmse_mm: score::pooled_rmse_mm(trials, &idx),
                }
            })
            .collect()
    }

    fn differences(&self, p: &EvalParams, draws: &[Vec<usize>]) -> Vec<Difference> {
        (1..p.methods.len())
            .map(|m| Difference {
                method: p.methods[m],
                against: p.methods[0],
                trial_rmse: score::difference(&self.trials[m], &self.trials[0], draws),
            })
            .collect()
    }

    fn lead_time(&self) -> LeadTime {
        LeadTime {
            median_s: median(&self.leads),
            positive_share: self.leads.iter().filter(|&&l| l > 0.0).count() as f64
                / self.leads.len().max(1) as f64,
            true_receiver_median_s: median(&self.true_leads),
        }
    }
}

/// A method's label with its parameters.
fn method_label(m: Method, p: &EvalParams) -> String {
    let pp = &p.promp;
    let promp = format!(
        "K={}, width={}, ridge={:e}, noise={} m",
        pp.bases, pp.width, pp.ridge, pp.obs_noise_m
    );
    match m {
        Method::Database => format!(
            "database (m={}, wc={})",
            p.synth.search.m, p.synth.search.wc
        ),
        Method::Ipromp => format!("IProMP, estimated phase ({promp}, {:?})", pp.phase),
        Method::IprompOracle => format!("IProMP, duration given ({promp})"),
        Method::DatabaseIpromp => format!(
            "database + IProMP (weight {}, estimated phase)",
            p.promp_blend
        ),
        Method::Mean => "mean trajectory (time-normalised, duration given)".to_string(),
        Method::Knn => format!("kNN-{} on passer window", p.knn_k),
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Streams `clips` through the database at each window width and times every update.
fn time_widths(
    db: &Database,
    clips: &[&(String, MotionFile)],
    p: &EvalParams,
) -> Result<Vec<WidthTiming>> {
    let mut out = Vec::new();
    for &w in &p.timing_widths {
        let mut sp = p.synth.clone();
        sp.window_s = w as f64 / db.meta.fps.max(1e-9);
        let (mut us, mut sq, mut n) = (Vec::new(), 0.0, 0usize);
        for (name, file) in clips {
            let (pt, rt) = tracks(db, name, file)?;
            let mut s = Synthesizer::new(db, sp.clone());
            for i in 0..pt.frames() {
                let mm: Vec<[f64; 3]> = pt.frame(i).iter().map(|q| q.map(|c| c * 1e3)).collect();
                let pose = s.push(pt.times_s[i], &mm);
                us.push(pose.search_us);
                sq += crate::synth::mean_sq_m2(&pose.positions_mm, rt.frame(i));
                n += 1;
            }
        }
        us.sort_by(f64::total_cmp);
        let pct = |q: f64| crate::synth::timing_quantile(&us, q);
        out.push(WidthTiming {
            window_frames: w,
            median_us: pct(0.5),
            p95_us: pct(0.95),
            rmse_mm: (sq / n.max(1) as f64).sqrt() * 1e3,
        });
    }
    Ok(out)
}

impl fmt::Display for Evaluation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} clips, {} folds, {} test frames, window {} frames",
            self.clips, self.folds, self.test_frames, self.window_frames
        )?;
        writeln!(
            f,
            "fold databases: {:.0} frames, {:.1} layers, {:.0} bottom nodes (mean)",
            self.db_frames, self.db_layers, self.db_bottom_nodes
        )?;
        let b = &self.bootstrap;
        writeln!(
            f,
            "mm, [95 % interval over trials, {} bootstrap resamples, seed {}]; streaming: at each frame the passer up to that frame is known",
            b.resamples, b.seed
        )?;
        for told in [false, true] {
            let rows = self.methods.iter().filter(|m| m.told_duration == told);
            let rows: Vec<Vec<String>> = rows.map(method_row).collect();
            if rows.is_empty() {
                continue;
            }
            let title = match told {
                false => "not told the trial's duration",
                true => "told each trial's duration (oracle)",
            };
            let header = [
                title,
                "trial_rmse",
                "pooled_rmse",
                "last50%_trial_rmse",
                "mse_last_0.5s_m2",
            ];
            write_table(f, &header, &[-50, 22, 22, 22, 17], rows.into_iter())?;
        }
        for d in &self.differences {
            let i = &d.trial_rmse;
            writeln!(
                f,
                "{} - {}: {:+.1} mm [{:+.1}, {:+.1}] (mean per-trial RMSE, paired)",
                d.method.name(),
                d.against.name(),
                i.mm,
                i.lo_mm,
                i.hi_mm
            )?;
        }
        if self.methods.first().is_some_and(|m| !m.groups.is_empty()) {
            let mut header = vec!["group".to_string(), "trials".to_string()];
            header.extend(self.methods.iter().map(|m| m.id.name().to_string()));
            let header: Vec<&str> = header.iter().map(String::as_str).collect();
            let mut widths = vec![-8, 7];
            widths.extend(self.methods.iter().map(|_| 14));
            let rows = (0..self.methods[0].groups.len()).map(|g| {
                let first = &self.methods[0].groups[g];
                let mut row = vec![first.group.clone(), first.trials.to_string()];
                row.extend(
                    self.methods
                        .iter()
                        .map(|m| format!("{:.1}", m.groups[g].trial_rmse_mm)),
                );
                row
            });
            write_table(f, &header, &widths, rows)?;
        }
        let l = &self.lead_time;
        writeln!(f, "lead time (passer arrival - receiver onset): synthesised median {:.3} s ({:.0} % early), true receiver {:.3} s", l.median_s, 100.0 * l.positive_share, l.true_receiver_median_s)?;
        let times = self.search_time.iter().map(|t| {
            let figures = [t.median_us, t.p95_us, t.rmse_mm].map(|v| format!("{v:.1}"));
            std::iter::once(t.window_frames.to_string())
                .chain(figures)
                .collect()
        });
        let header = ["window", "median_us", "p95_us", "rmse_mm"];
        write_table(f, &header, &[7, 11, 9, 9], times)
    }
}

/// A method's row: label, the three RMSE figures with intervals, the last-0.5 s MSE.
fn method_row(m: &MethodScore) -> Vec<String> {
    let cell = |i: &Interval| format!("{:.1} [{:.1}, {:.1}]", i.mm, i.lo_mm, i.hi_mm);
    let fig = &m.figures;
    vec![
        m.method.clone(),
        cell(&fig.trial_rmse),
        cell(&fig.pooled_rmse),
        cell(&fig.last_half_trial_rmse),
        format!("{:.3e}", m.mse_last_0_5s_m2),
    ]
}

/// A table of `header` and `rows`, columns space-separated in `widths` (right-aligned; a
/// negative width left-aligns).
fn write_table(
    f: &mut fmt::Formatter<'_>,
    header: &[&str],
    widths: &[isize],
    rows: impl Iterator<Item = Vec<String>>,
) -> fmt::Result {
    let line = |f: &mut fmt::Formatter<'_>, cells: &[&str]| {
        let padded: Vec<String> = cells
            .iter()
            .zip(widths)
            .map(|(cell, &w)| match w {
                w if w < 0 => format!("{cell:<0$}", w.unsigned_abs()),
                w => format!("{cell:>0$}", w.unsigned_abs()),
            })
            .collect();
        writeln!(f, "{}", padded.join(" "))
    };
    line(f, header)?;
    for row in rows {
        let cells: Vec<&str> = row.iter().map(String::as_str).collect();
        line(f, &cells)?;
    }
    Ok(())
}
