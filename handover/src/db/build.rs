//! Building a database from MMM motions: parameter checks, the concatenated sample matrices, the
//! tree, the transition graphs and the emission model of the search.

use super::{BuildParams, ClipInfo, Database, Meta};
use crate::error::{Error, Result};
use crate::graph::{layer_graphs, LayerGraphs};
use crate::search::emission::emission;
use crate::state::{self, Normalisation, RootFrames};
use crate::tree::{self, ReceiverData, Tree};
use mmm::MotionFile;

/// The choices recorded in every database (A.13 of the design notes).
fn choices(p: &BuildParams, norm: Normalisation) -> Vec<(String, String)> {
    let c = |k: &str, v: String| (k.to_string(), v);
    vec![
        c("state", format!("per marker [p (m), v (m/s) x {} s]; velocity = backward difference (first frame 0); no size scaling", p.velocity_weight_s)),
        c("normalisation", format!("{norm:?}; forward axis = MMM +y of the receiver root, z up")),
        c("eq5_spread", "standard deviation (Kittler-Illingworth), unbinned sample scan".into()),
        c("undersized_split", format!("constrained scan: both classes >= max(min_frames {}, {} of node)", p.tree.min_frames, p.tree.min_fraction)),
        c("covariance", format!("full covariance + {} * tr(root cov)/d * I for the likelihood", p.cov_reg)),
        c("transition_denominator", "Eq. 6 row-stochastic, no transitions across clips".into()),
        c("cost_offset", "emission costs shifted by the minimum log-normaliser so Eq. 1 >= 0".into()),
        c("pruning", "per frame keep children within delta of the best, at most max_per_frame; K-best list Viterbi; zero-probability transitions dropped unless no sequence survives".into()),
        c("overlap", "consistency compares the frames shared by successive windows (r - 1)".into()),
        c("sum_to_one", "chosen at synthesis: a soft sum-to-one row of weight SynthParams::sum_to_one (default 3; 0 = Eq. 4 as published)".into()),
    ]
}

/// Builds a database from clips `(name, file)`, each holding a `passer` and a `receiver` motion with
/// MoCapMarker data.
///
/// ```
/// use mmm_handover::{build, synthetic, BuildParams};
/// let clips = synthetic::clips(6, 40, 1);
/// let db = build(&clips, "passer", "receiver", &BuildParams::default()).unwrap();
/// assert_eq!(db.clips.len(), 6);
/// assert!(db.tree.layers.len() > 1);
/// ```
pub fn build(
    clips: &[(String, MotionFile)],
    passer: &str,
    receiver: &str,
    params: &BuildParams,
) -> Result<Database> {
    validate_params(params)?;
    let first = clips
        .first()
        .ok_or_else(|| Error::param("motions", "no clip given"))?;
    let p0 = state::motion(&first.1, passer, &first.0)?;
    let r0 = state::motion(&first.1, receiver, &first.0)?;
    let passer_labels = state::select_labels(&p0, &params.markers)?;
    let receiver_labels = state::select_labels(&r0, &params.receiver_markers)?;
    let rooted = RootFrames::of(&r0).is_some();
    let frames0 = state::track(&r0, &receiver_labels)?.frames();
    let receiver_joints = state::joint_track(&r0, frames0).map_or_else(Vec::new, |j| j.0);
    let mut samples = Samples::default();
    for (name, file) in clips {
        samples.add_clip(
            name,
            file,
            (passer, receiver),
            (&passer_labels, &receiver_labels, &receiver_joints),
            rooted,
            params,
        )?;
    }
    let normalisation = if rooted {
        Normalisation::ReceiverRoot
    } else {
        Normalisation::DataFrame
    };
    let meta = Meta {
        passer: passer.to_string(),
        receiver: receiver.to_string(),
        passer_labels,
        receiver_labels,
        receiver_joints,
        fps: median(&mut samples.fps),
        normalisation,
        params: params.clone(),
        choices: choices(params, normalisation),
    };
    Ok(Database::from_samples(meta, samples))
}

fn validate_params(p: &BuildParams) -> Result<()> {
    if p.tree.min_frames == 0 {
        return Err(Error::param("min_frames", "must be at least 1"));
    }
    if !(0.0..0.5).contains(&p.tree.min_fraction) {
        return Err(Error::param("min_fraction", "must be in [0, 0.5)"));
    }
    if !(p.velocity_weight_s.is_finite() && p.velocity_weight_s >= 0.0) {
        return Err(Error::param("velocity_weight_s", "must be finite and >= 0"));
    }
    if !(p.cov_reg.is_finite() && p.cov_reg > 0.0) {
        return Err(Error::param("cov_reg", "must be finite and > 0"));
    }
    Ok(())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// The concatenated sample matrices while building.
#[derive(Default)]
struct Samples {
    clips: Vec<ClipInfo>,
    passer: Vec<f64>,
    receiver: Vec<f64>,
    /// Receiver joint angles, frames × joints of the first clip (empty without joint data).
    joints: Vec<f64>,
    fps: Vec<f64>,
}

impl Samples {
    fn add_clip(
        &mut self,
        name: &str,
        file: &MotionFile,
        (passer, receiver): (&str, &str),
        labels: (&[String], &[String], &[String]),
        rooted: bool,
        params: &BuildParams,
    ) -> Result<()> {
        let p = state::motion(file, passer, name)?;
        let r = state::motion(file, receiver, name)?;
        let pt = state::track(&p, labels.0)?;
        let rt = state::track(&r, labels.1)?;
        if pt.frames() != rt.frames() || pt.frames() < 2 {
            return Err(Error::BadClip {
                clip: name.to_string(),
                reason: format!(
                    "passer has {} frames, receiver {} (need equal, >= 2)",
                    pt.frames(),
                    rt.frames()
                ),
            });
        }
        if !labels.2.is_empty() {
            self.add_joints(name, &r, rt.frames(), labels.2)?;
        }
        let root = RootFrames::of(&r);
        if root.is_some() != rooted {
            return Err(Error::BadClip {
                clip: name.to_string(),
                reason: "receiver root pose present in some clips only".into(),
            });
        }
        let start = self.passer.len() / (6 * labels.0.len());
        let w = params.velocity_weight_s;
        self.passer
            .extend(state::encode_track(&pt, root.as_ref(), w));
        self.receiver
            .extend(state::encode_track(&rt, root.as_ref(), w));
        let span = pt.times_s[pt.frames() - 1] - pt.times_s[0];
        if span > 0.0 {
            self.fps.push((pt.frames() - 1) as f64 / span);
        }
        self.clips.push(ClipInfo {
            name: name.to_string(),
            start: start as u64,
            frames: pt.frames() as u64,
        });
        Ok(())
    }
}

impl Samples {
    /// Appends the receiver's joint values in the order of `joints` (the first clip's joints).
    fn add_joints(
        &mut self,
        name: &str,
        receiver: &mmm::Motion,
        frames: usize,
        joints: &[String],
    ) -> Result<()> {
        let bad = |reason: String| Error::BadClip {
            clip: name.to_string(),
            reason,
        };
        let (names, values) = state::joint_track(receiver, frames).ok_or_else(|| {
            bad("receiver has no joint data on its marker frames, unlike the first clip".into())
        })?;
        let columns = joints
            .iter()
            .map(|j| {
                names
                    .iter()
                    .position(|n| n == j)
                    .ok_or_else(|| bad(format!("receiver has no joint `{j}`")))
            })
            .collect::<Result<Vec<usize>>>()?;
        for row in values.chunks_exact(names.len()) {
            self.joints.extend(columns.iter().map(|&c| row[c]));
        }
        Ok(())
    }
}

impl Database {
    fn from_samples(meta: Meta, s: Samples) -> Database {
        let d = 6 * meta.passer_labels.len();
        let e = 6 * meta.receiver_labels.len();
        let receiver = ReceiverData {
            states: &s.receiver,
            e,
            joints: &s.joints,
            j: meta.receiver_joints.len(),
        };
        let tree = tree::build(&s.passer, d, receiver, &meta.params.tree);
        let graphs = all_graphs(&tree, &s.clips);
        let emission = emission(&tree, d, meta.params.cov_reg);
        Database {
            meta,
            clips: s.clips,
            tree,
            graphs,
            emission,
        }
    }
}

fn all_graphs(tree: &Tree, clips: &[ClipInfo]) -> Vec<LayerGraphs> {
    let ranges: Vec<_> = clips
        .iter()
        .map(|c| c.start as usize..(c.start + c.frames) as usize)
        .collect();
    (0..tree.layers.len())
        .map(|l| layer_graphs(tree.layers[l].len(), &tree.assignment(l), &ranges))
        .collect()
}
