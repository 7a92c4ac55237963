//! Receiver synthesis (\[Y13\] §V-C, Eq. 4): non-negative weights that best reproduce the current
//! passer state from the passer means of the last nodes of the m candidates, applied to the receiver
//! means of the same nodes. A streaming [`Synthesizer`] (one observed frame in, one receiver pose out)
//! and a batch [`synthesize`] over a whole observed motion.

use crate::db::Database;
use crate::error::{Error, Result};
use crate::search::{SearchParams, SlidingSearch};
use crate::state::{self, Normalisation, RootFrames, StateEncoder};
use mmm::{Format, MotionFile};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::Instant;

/// Parameters of synthesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthParams {
    /// Window length in seconds (0.1 in \[Y13\]); rounded to frames at the database rate,
    /// at least 1.
    pub window_s: f64,
    /// Search parameters, including m and w_c.
    pub search: SearchParams,
    /// Weight of a soft Σw = 1 row appended to Eq. 4 (relative to the mean squared norm of the node
    /// means); 0 gives Eq. 4 as published. An open variant of \[Y13\] (handover-database.md A.9):
    /// without it the weights also rescale the receiver means, which pulls the synthesised hand
    /// towards the data frame's origin whenever the passer means do not span the observed state.
    #[serde(default)]
    pub sum_to_one: f64,
    /// Share β of the passer's residual (observed hand position − the weighted passer node means,
    /// averaged over the passer markers) added to every synthesised receiver marker: 0 = Eq. 4's
    /// receiver means alone, 1 = receiver coordinates relative to the passer's hand.
    #[serde(default)]
    pub passer_offset: f64,
}

impl Default for SynthParams {
    fn default() -> Self {
        SynthParams {
            window_s: 0.1,
            search: SearchParams::default(),
            sum_to_one: 3.0,
            passer_offset: 0.0,
        }
    }
}

impl SynthParams {
    /// Window width in frames at `fps`.
    pub fn window_frames(&self, fps: f64) -> usize {
        let w = (self.window_s * fps).round();
        if w.is_finite() && w >= 1.0 {
            (w as usize).min(1000)
        } else {
            1
        }
    }
}

/// One synthesised receiver pose.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceiverPose {
    /// Receiver marker positions (database receiver labels), mm, in the observation's frame.
    pub positions_mm: Vec<[f64; 3]>,
    /// Receiver joint angles (the database's `receiver_joints`, radians): the same weights applied to
    /// the nodes' mean joint angles; empty when the database holds no receiver joint data.
    pub joint_angles_rad: Vec<f64>,
    /// Distinct last nodes of the m candidates (bottom layer, or the searched layer) and their weights.
    pub nodes: Vec<u32>,
    /// Non-negative weight of each of `nodes` (Eq. 4), same order.
    pub weights: Vec<f64>,
    /// Time spent in search + weights, µs.
    pub search_us: f64,
}

/// Streaming synthesis: push one observed passer frame, get the receiver pose.
///
/// ```
/// use mmm_handover::{build, synthetic, BuildParams, SynthParams, Synthesizer};
/// let clips = synthetic::clips(8, 40, 2);
/// let db = build(&clips, "passer", "receiver", &BuildParams::default()).unwrap();
/// let mut s = Synthesizer::new(&db, SynthParams::default());
/// let pose = s.push(0.0, &[[100.0, -300.0, 1000.0]]);
/// assert_eq!(pose.positions_mm.len(), db.meta.receiver_labels.len());
/// ```
#[derive(Debug)]
pub struct Synthesizer<'a> {
    db: &'a Database,
    params: SynthParams,
    window: usize,
    encoder: StateEncoder,
    states: VecDeque<Vec<f64>>,
    frame: u64,
    search: SlidingSearch,
    root: Option<([f64; 2], f64)>,
    flat: Vec<f64>,
    weights: WeightSolver,
}

impl<'a> Synthesizer<'a> {
    /// A synthesiser at the start of an observation.
    pub fn new(db: &'a Database, params: SynthParams) -> Self {
        let window = params.window_frames(db.meta.fps);
        Synthesizer {
            db,
            window,
            params,
            encoder: StateEncoder::new(db.meta.params.velocity_weight_s),
            states: VecDeque::new(),
            frame: 0,
            search: SlidingSearch::new(),
            root: None,
            flat: Vec::new(),
            weights: WeightSolver::default(),
        }
    }

    /// Window width in frames.
    pub fn window_frames(&self) -> usize {
        self.window
    }

    /// Sets the receiver root's floor point (m) and heading (rad) for the following frames; needed
    /// when the database is normalised by the receiver root.
    pub fn set_receiver_root(&mut self, origin_m: [f64; 2], heading_rad: f64) {
        self.root = Some((origin_m, heading_rad));
    }

    /// Starts a new observation.
    pub fn reset(&mut self) {
        self.encoder.reset();
        self.states.clear();
        self.frame = 0;
        self.search.reset();
    }

    /// Pushes the passer's markers (database passer labels, mm, world frame) at time `t_s`.
    pub fn push(&mut self, t_s: f64, passer_mm: &[[f64; 3]]) -> ReceiverPose {
        let start = Instant::now();
        let frame = self.root_frames();
        let local: Vec<[f64; 3]> = passer_mm
            .iter()
            .map(|p| frame.to_local(0, p.map(|c| c * 1e-3)))
            .collect();
        let mut x = Vec::with_capacity(self.db.passer_dim());
        self.encoder.encode(t_s, &local, &mut x);
        x.resize(self.db.passer_dim(), 0.0);
        self.states.push_back(x);
        if self.states.len() > self.window {
            self.states.pop_front();
        }
        self.flat.clear();
        self.states
            .iter()
            .for_each(|s| self.flat.extend_from_slice(s));
        let first = self.frame + 1 - self.states.len() as u64;
        self.frame += 1;
        let cands = self
            .search
            .update(self.db, &self.flat, first, &self.params.search);
        let layer = self
            .params
            .search
            .layer
            .unwrap_or(self.db.bottom())
            .min(self.db.bottom());
        let mut nodes: Vec<u32> = Vec::new();
        for c in cands {
            if let Some(&n) = c.nodes.last() {
                if !nodes.contains(&n) {
                    nodes.push(n);
                }
            }
        }
        let current = self.states.back().map(Vec::as_slice).unwrap_or(&[]);
        let (weights, positions_m, joint_angles_rad) = self.weights.receiver_from_nodes(
            self.db,
            layer,
            &nodes,
            current,
            (self.params.sum_to_one, self.params.passer_offset),
        );
        let positions_mm = positions_m
            .iter()
            .map(|&p| frame.to_world(0, p).map(|c| c * 1e3))
            .collect();
        ReceiverPose {
            positions_mm,
            joint_angles_rad,
            nodes,
            weights,
            search_us: start.elapsed().as_secs_f64() * 1e6,
        }
    }

    fn root_frames(&self) -> RootFrames {
        let (o, h) = self.root.unwrap_or(([0.0; 2], 0.0));
        RootFrames {
            origin_m: vec![o],
            heading_rad: vec![h],
        }
    }
}

/// Eq. 4 solver: the Gram matrix of the node means and its workspace, reused across frames.
#[derive(Debug, Default)]
struct WeightSolver {
    nnls: mmm::solve::Nnls,
    gram: Vec<f64>,
    atb: Vec<f64>,
}

impl WeightSolver {
    /// Eq. 4 weights over the passer means of `nodes`, the weighted receiver marker positions (m) and
    /// the weighted receiver joint angles (rad).
    /// With `sum_to_one` > 0 the problem gets the row √λ·(w₁ + … + w_k − 1), λ = `sum_to_one` times the
    /// mean squared norm of the means, so the weights interpolate rather than rescale.
    fn receiver_from_nodes(
        &mut self,
        db: &Database,
        layer: usize,
        nodes: &[u32],
        x: &[f64],
        (sum_to_one, passer_offset): (f64, f64),
    ) -> (Vec<f64>, Vec<[f64; 3]>, Vec<f64>) {
        let markers = db.meta.receiver_labels.len();
        let clusters: Vec<_> = nodes.iter().map(|&n| db.cluster(layer, n)).collect();
        let k = clusters.len();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
        self.gram.clear();
        self.gram.resize(k * k, 0.0);
        self.atb.clear();
        for (i, ci) in clusters.iter().enumerate() {
            self.atb.push(dot(&ci.passer.mean, x));
            for (j, cj) in clusters.iter().enumerate().take(i + 1) {
                let g = dot(&ci.passer.mean, &cj.passer.mean);
                self.gram[i * k + j] = g;
                self.gram[j * k + i] = g;
            }
        }
        if sum_to_one > 0.0 && k > 0 {
            let lambda = sum_to_one * (0..k).map(|i| self.gram[i * k + i]).sum::<f64>() / k as f64;
            self.gram.iter_mut().for_each(|g| *g += lambda);
            self.atb.iter_mut().for_each(|c| *c += lambda);
        }
        let mut weights = vec![0.0; k];
        if k > 0
            && self
                .nnls
                .solve_gram(&self.gram, &self.atb, &mut weights)
                .is_err()
        {
            // Non-finite input or no convergence: fall back to the best candidate's node alone.
            weights.fill(0.0);
            weights[0] = 1.0;
        }
        let mut out = vec![[0.0; 3]; markers];
        let mut joints = vec![0.0; db.meta.receiver_joints.len()];
        for (c, &w) in clusters.iter().zip(&weights) {
            for (j, o) in out.iter_mut().enumerate() {
                for (a, oa) in o.iter_mut().enumerate() {
                    *oa += w * c.receiver.mean.get(6 * j + a).copied().unwrap_or(0.0);
                }
            }
            joints
                .iter_mut()
                .zip(&c.receiver_joints)
                .for_each(|(q, m)| *q += w * m);
        }
        if passer_offset != 0.0 {
            let residual = passer_residual(&clusters, &weights, x);
            out.iter_mut()
                .for_each(|o| (0..3).for_each(|a| o[a] += passer_offset * residual[a]));
        }
        (weights, out, joints)
    }
}

/// Observed passer positions minus the weighted passer node means, averaged over the passer markers
/// (states hold position then velocity per marker), m.
fn passer_residual(clusters: &[&crate::tree::Cluster], weights: &[f64], x: &[f64]) -> [f64; 3] {
    let markers = x.len() / 6;
    let mut r = [0.0; 3];
    for j in 0..markers {
        for (a, ra) in r.iter_mut().enumerate() {
            let fitted: f64 = clusters
                .iter()
                .zip(weights)
                .map(|(c, w)| w * c.passer.mean[6 * j + a])
                .sum();
            *ra += (x[6 * j + a] - fitted) / markers as f64;
        }
    }
    r
}

/// What `mmm handover synthesize --report` writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Number of frames synthesised.
    pub frames: usize,
    /// RMS receiver-marker distance over all frames, mm (when the observation holds the receiver).
    pub rmse_mm: Option<f64>,
    /// Mean squared receiver-marker distance over the last 0.5 s, m² (\[Y13\] Table III).
    pub mean_sq_error_m2_last_0_5s: Option<f64>,
    /// Per-frame search + synthesis time, µs.
    pub search_us_median: f64,
    /// 95th percentile of the per-frame search + synthesis time, µs.
    pub search_us_p95: f64,
    /// Sliding-window width used, frames.
    pub window_frames: usize,
}

/// Synthesises the receiver for a whole observed motion file: the passer is the database's passer
/// motion; when the file also holds the receiver, the report gives the errors against it.
pub fn synthesize(
    db: &Database,
    observed: &MotionFile,
    params: &SynthParams,
) -> Result<(MotionFile, Report)> {
    let passer = state::motion(observed, &db.meta.passer, "observed")?;
    let track = state::track(&passer, &db.meta.passer_labels)?;
    let receiver = observed
        .motion(&db.meta.receiver)
        .map(state::with_virtual_markers);
    let root = receiver.as_deref().and_then(RootFrames::of);
    if db.meta.normalisation == Normalisation::ReceiverRoot && root.is_none() {
        return Err(Error::BadClip {
            clip: "observed".into(),
            reason: format!(
                "database is normalised by the receiver root but `{}` has no ModelPose",
                db.meta.receiver
            ),
        });
    }
    let mut synth = Synthesizer::new(db, params.clone());
    let mut poses = Vec::with_capacity(track.frames());
    let mut times = Vec::with_capacity(track.frames());
    for i in 0..track.frames() {
        if let Some(r) = &root {
            let (o, h) = (
                r.origin_m[i.min(r.origin_m.len() - 1)],
                r.heading_rad[i.min(r.heading_rad.len() - 1)],
            );
            synth.set_receiver_root(o, h);
        }
        let mm: Vec<[f64; 3]> = track.frame(i).iter().map(|p| p.map(|c| c * 1e3)).collect();
        poses.push(synth.push(track.times_s[i], &mm));
        times.push(track.times_s[i]);
    }
    let truth = match receiver.as_deref() {
        Some(r) => state::track(r, &db.meta.receiver_labels).ok(),
        None => None,
    };
    let report = report(
        &poses,
        &track.times_s,
        truth.as_ref(),
        synth.window_frames(),
    );
    let positions: Vec<[f64; 3]> = poses
        .iter()
        .flat_map(|p| p.positions_mm.iter().copied())
        .collect();
    let mut motion = state::marker_motion(
        &db.meta.receiver,
        &db.meta.receiver_labels,
        times.clone(),
        positions,
    );
    if !db.meta.receiver_joints.is_empty() {
        add_joint_sensors(&mut motion, db, &poses, times, receiver.as_deref());
    }
    let file = MotionFile {
        format: Format::V2,
        motions: vec![motion],
        ..MotionFile::default()
    };
    Ok((file, report))
}

/// Adds the synthesised joint angles as a `Kinematic` sensor, with the observed receiver's root pose
/// (`ModelPose`) and model reference, so that the output is a complete MMM motion of the receiver.
fn add_joint_sensors(
    motion: &mut mmm::Motion,
    db: &Database,
    poses: &[ReceiverPose],
    times: Vec<f64>,
    observed: Option<&mmm::Motion>,
) {
    let positions = poses
        .iter()
        .flat_map(|p| p.joint_angles_rad.iter().copied())
        .collect();
    let sensor_info = || mmm::SensorInfo {
        version: Some("1.0".into()),
        ..mmm::SensorInfo::default()
    };
    if let Some(pose) = observed.and_then(mmm::Motion::model_pose) {
        motion
            .sensors
            .push(mmm::Sensor::ModelPose(mmm::ModelPoseSensor {
                info: sensor_info(),
                ..pose.clone()
            }));
    }
    motion
        .sensors
        .push(mmm::Sensor::Kinematic(mmm::KinematicSensor {
            info: sensor_info(),
            joints: db.meta.receiver_joints.clone(),
            timesteps_s: times,
            positions,
            ..mmm::KinematicSensor::default()
        }));
    motion.model = observed.and_then(|o| o.model.clone());
}

fn report(
    poses: &[ReceiverPose],
    times: &[f64],
    truth: Option<&state::Track>,
    window: usize,
) -> Report {
    let mut us: Vec<f64> = poses.iter().map(|p| p.search_us).collect();
    us.sort_by(f64::total_cmp);
    let pct = |q: f64| timing_quantile(&us, q);
    let (mut rmse_mm, mut last) = (None, None);
    if let Some(t) = truth.filter(|t| t.frames() == poses.len() && !poses.is_empty()) {
        let sq: Vec<f64> = poses
            .iter()
            .enumerate()
            .map(|(i, p)| mean_sq_m2(&p.positions_mm, t.frame(i)))
            .collect();
        rmse_mm = Some((sq.iter().sum::<f64>() / sq.len() as f64).sqrt() * 1e3);
        let end = times.last().copied().unwrap_or(0.0);
        let tail: Vec<f64> = sq
            .iter()
            .zip(times)
            .filter(|(_, &s)| s >= end - 0.5 - 1e-9)
            .map(|(v, _)| *v)
            .collect();
        last = Some(tail.iter().sum::<f64>() / tail.len().max(1) as f64);
    }
    Report {
        frames: poses.len(),
        rmse_mm,
        mean_sq_error_m2_last_0_5s: last,
        search_us_median: pct(0.5),
        search_us_p95: pct(0.95),
        window_frames: window,
    }
}

/// The `q` quantile of sorted search times (µs), 0 when there are none (a report field).
pub(crate) fn timing_quantile(sorted_us: &[f64], q: f64) -> f64 {
    if sorted_us.is_empty() {
        return 0.0;
    }
    mmm::stats::quantile_sorted(sorted_us, q)
}

/// Mean over markers of the squared distance between synthesised (mm) and true (m) positions, m².
pub(crate) fn mean_sq_m2(synth_mm: &[[f64; 3]], truth_m: &[[f64; 3]]) -> f64 {
    let n = synth_mm.len().min(truth_m.len()).max(1);
    synth_mm
        .iter()
        .zip(truth_m)
        .map(|(s, t)| (0..3).map(|a| (s[a] * 1e-3 - t[a]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / n as f64
}
