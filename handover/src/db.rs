//! The database: clips, tree, graphs, metadata; building it from MMM motions and its file format.
//!
//! # File format (`.mmmdb`, version 2, little-endian)
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `MMMHODB\0` |
//! | 4 | format version (u32) |
//! | 8 | payload length (u64) |
//! | 4 | CRC-32 (IEEE) of the payload |
//! | … | payload |
//!
//! The payload holds the metadata as JSON (every open choice of the papers is recorded there), the
//! clips, the frame permutation, per-cluster passer/receiver means and covariances and receiver
//! joint-angle means (version 2; none when the receiver has no joint data) as raw f64 arrays,
//! and per layer the node→cluster map, tree links, global transition counts (CSR) and per-clip
//! transition counts. Arrays are read in bulk, so loading costs about as much as reading the file;
//! Cholesky factors for the search are recomputed on load rather than trusted from disk. Every read
//! is bounds-checked and every index validated: a damaged file gives [`Error::Corrupt`] with the
//! byte offset, never a panic.

use crate::error::{Error, Result};
use crate::graph::{layer_graphs, ClipEdges, Graph, LayerGraphs};
use crate::linalg::cholesky;
use crate::state::{self, MarkerSelection, Normalisation, RootFrames};
use crate::tree::{self, Cluster, Gaussian, Layer, ReceiverData, Tree, TreeParams, NONE};
use mmm::MotionFile;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"MMMHODB\0";
/// Version of the file format written by [`Database::save`].
pub const FORMAT_VERSION: u32 = 2;
const HEADER_LEN: usize = 24;

/// Parameters of [`build`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildParams {
    /// Passer markers that form the clustered state.
    pub markers: MarkerSelection,
    /// Receiver markers stored per node and synthesised (all by default).
    #[serde(default)]
    pub receiver_markers: MarkerSelection,
    /// Tree thresholds (minimum frames per node etc.).
    pub tree: TreeParams,
    /// Seconds multiplying velocities in the state, so position (m) and velocity (m/s · s) compare.
    pub velocity_weight_s: f64,
    /// Covariance regularisation: each node's passer covariance gets `cov_reg · tr(Σ_root)/d · I`
    /// added for the likelihood (nodes have far fewer frames than a full covariance needs).
    pub cov_reg: f64,
}

/// Default minimum frames per node of a handover database. [Y09] used 16 on whole-body locomotion;
/// on the KTH hand trajectories nodes of 16 frames hold one or two clips and generalise poorly to
/// another pair, and 64 was best on leave-one-pair-out folds of `learning_data` (BENCHMARKS.md).
pub const DEFAULT_MIN_FRAMES: usize = 64;

impl Default for BuildParams {
    /// Defaults chosen on leave-one-pair-out folds of the KTH `learning_data` only (full and
    /// every-4th-trial subsets, the latter of the size of the `validation_data` folds); the
    /// `validation_data` figures in BENCHMARKS.md were measured once with these fixed values.
    fn default() -> Self {
        BuildParams {
            markers: MarkerSelection::All,
            receiver_markers: MarkerSelection::All,
            tree: TreeParams {
                min_frames: DEFAULT_MIN_FRAMES,
                ..TreeParams::default()
            },
            velocity_weight_s: 0.05,
            cov_reg: 0.3,
        }
    }
}

/// Everything recorded about how the database was made; JSON in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub passer: String,
    pub receiver: String,
    pub passer_labels: Vec<String>,
    pub receiver_labels: Vec<String>,
    /// Receiver joints whose node means are stored (empty when the receiver has no joint data).
    #[serde(default)]
    pub receiver_joints: Vec<String>,
    /// Median frame rate of the clips.
    pub fps: f64,
    pub normalisation: Normalisation,
    pub params: BuildParams,
    /// How each open point of the papers was decided (handover-database.md A.13).
    pub choices: Vec<(String, String)>,
}

/// One source clip: its frames are `start..start + frames` of the sample matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipInfo {
    pub name: String,
    pub start: u64,
    pub frames: u64,
}

/// Per-cluster likelihood model: Cholesky factor of the regularised covariance and log-normaliser.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Emission {
    pub chol: Vec<Vec<f64>>,
    /// ½ d ln 2π + ½ ln |Σ_reg| minus the database minimum, so Eq. 1 costs are ≥ 0.
    pub log_norm: Vec<f64>,
}

/// The hierarchical motion database of a passer/receiver pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Database {
    pub meta: Meta,
    pub clips: Vec<ClipInfo>,
    pub tree: Tree,
    /// Transition graphs of each layer, same order as `tree.layers`.
    pub graphs: Vec<LayerGraphs>,
    pub(crate) emission: Emission,
}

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

    /// Passer state dimension (6 per marker).
    pub fn passer_dim(&self) -> usize {
        6 * self.meta.passer_labels.len()
    }

    /// Receiver state dimension (6 per marker).
    pub fn receiver_dim(&self) -> usize {
        6 * self.meta.receiver_labels.len()
    }

    /// Total frames.
    pub fn frames(&self) -> usize {
        self.tree.perm.len()
    }

    /// Index of the bottom layer.
    pub fn bottom(&self) -> usize {
        self.tree.layers.len() - 1
    }

    /// The cluster of node `k` of `layer`.
    pub fn cluster(&self, layer: usize, k: u32) -> &Cluster {
        &self.tree.clusters[self.tree.layers[layer].cluster[k as usize] as usize]
    }

    /// JSON for `mmm info DB`: clips, frames, layers, nodes per layer and the recorded choices.
    pub fn describe(&self) -> serde_json::Value {
        let nodes: Vec<usize> = self.tree.layers.iter().map(Layer::len).collect();
        let edges: Vec<usize> = self.graphs.iter().map(|g| g.global.edges()).collect();
        serde_json::json!({
            "format": "mmm-handover-db",
            "format_version": FORMAT_VERSION,
            "passer": self.meta.passer,
            "receiver": self.meta.receiver,
            "passer_markers": self.meta.passer_labels,
            "receiver_markers": self.meta.receiver_labels,
            "receiver_joints": self.meta.receiver_joints,
            "clips": self.clips.len(),
            "frames": self.frames(),
            "fps": self.meta.fps,
            "layers": self.tree.layers.len(),
            "nodes": self.tree.layers.iter().map(Layer::len).sum::<usize>(),
            "distinct_clusters": self.tree.clusters.len(),
            "nodes_per_layer": nodes,
            "edges_per_layer": edges,
            "normalisation": format!("{:?}", self.meta.normalisation),
            "params": self.meta.params,
            "choices": self.meta.choices.iter().cloned().collect::<std::collections::BTreeMap<_, _>>(),
        })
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

fn emission(tree: &Tree, d: usize, cov_reg: f64) -> Emission {
    let root = &tree.clusters[0].passer.cov;
    let trace: f64 = (0..d).map(|i| root[i * d + i]).sum();
    let base = (cov_reg * trace / d.max(1) as f64).max(1e-12);
    let mut out = Emission::default();
    for c in &tree.clusters {
        let (l, logdet) = regularised_cholesky(&c.passer.cov, d, base);
        out.log_norm
            .push(0.5 * d as f64 * std::f64::consts::TAU.ln() + 0.5 * logdet);
        out.chol.push(l);
    }
    let min = out.log_norm.iter().copied().fold(f64::INFINITY, f64::min);
    out.log_norm.iter_mut().for_each(|v| *v -= min);
    out
}

/// Cholesky of Σ + λI, raising λ tenfold until it succeeds (always does for λ > 0 and finite Σ).
fn regularised_cholesky(cov: &[f64], d: usize, mut lambda: f64) -> (Vec<f64>, f64) {
    for _ in 0..40 {
        let mut a = cov.to_vec();
        (0..d).for_each(|i| a[i * d + i] += lambda);
        if let Some(l) = cholesky(&a, d) {
            let logdet = (0..d).map(|i| 2.0 * l[i * d + i].ln()).sum();
            return (l, logdet);
        }
        lambda *= 10.0;
    }
    // Non-finite covariance: fall back to an isotropic unit model so search stays defined.
    let mut l = vec![0.0; d * d];
    (0..d).for_each(|i| l[i * d + i] = 1.0);
    (l, 0.0)
}

// ---------------------------------------------------------------- file format

impl Database {
    /// Serialises to bytes (header + checksummed payload).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::default();
        let meta = serde_json::to_vec(&self.meta).unwrap_or_default();
        w.bytes(&meta);
        w.u32(self.clips.len() as u32);
        for c in &self.clips {
            w.bytes(c.name.as_bytes());
            w.u64(c.start);
            w.u64(c.frames);
        }
        w.u32s(&self.tree.perm);
        w.u32(self.tree.clusters.len() as u32);
        for c in &self.tree.clusters {
            w.u32(c.lo);
            w.u32(c.hi);
            for g in [&c.passer, &c.receiver] {
                w.f64s(&g.mean);
                w.f64s(&g.cov);
            }
            w.f64s(&c.receiver_joints);
        }
        w.u32(self.tree.layers.len() as u32);
        for (layer, g) in self.tree.layers.iter().zip(&self.graphs) {
            write_layer(&mut w, layer, g);
        }
        let payload = w.0;
        let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&crc32(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Writes the database file.
    pub fn save(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_bytes()).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a database file.
    pub fn load(path: &Path) -> Result<Database> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Database::from_bytes(&bytes)
    }

    /// Parses and validates a database from bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Database> {
        let payload = check_header(bytes)?;
        let mut r = Reader {
            buf: payload,
            pos: 0,
            base: HEADER_LEN,
        };
        let meta_at = r.offset();
        let meta: Meta = serde_json::from_slice(r.bytes()?)
            .map_err(|e| Error::corrupt(meta_at, format!("metadata JSON: {e}")))?;
        let (d, e) = (6 * meta.passer_labels.len(), 6 * meta.receiver_labels.len());
        let clips = read_clips(&mut r)?;
        let perm = r.u32s()?;
        let clusters = read_clusters(&mut r, (d, e, meta.receiver_joints.len()), perm.len())?;
        let n_layers = r.count(1)?;
        let mut layers = Vec::with_capacity(n_layers);
        let mut graphs = Vec::with_capacity(n_layers);
        for _ in 0..n_layers {
            let (layer, g) = read_layer(&mut r, clusters.len(), clips.len())?;
            layers.push(layer);
            graphs.push(g);
        }
        if r.pos != r.buf.len() {
            return Err(Error::corrupt(r.offset(), "trailing bytes"));
        }
        let tree = Tree {
            clusters,
            layers,
            perm,
        };
        validate(&tree, &clips, &meta, HEADER_LEN)?;
        let emission = emission(&tree, d, meta.params.cov_reg);
        Ok(Database {
            meta,
            clips,
            tree,
            graphs,
            emission,
        })
    }
}

fn write_layer(w: &mut Writer, layer: &Layer, g: &LayerGraphs) {
    w.u32s(&layer.cluster);
    w.u32s(&layer.parent);
    w.u32s(&layer.first_child);
    w.bytes(&layer.child_count);
    w.u32s(&g.global.row_ptr);
    w.u32s(&g.global.to);
    w.u32s(&g.global.count);
    w.u32(g.clips.len() as u32);
    for edges in &g.clips {
        let flat: Vec<u32> = edges.iter().flat_map(|e| [e.0, e.1, e.2]).collect();
        w.u32s(&flat);
    }
}

fn check_header(bytes: &[u8]) -> Result<&[u8]> {
    if bytes.len() < HEADER_LEN {
        return Err(Error::corrupt(
            bytes.len(),
            "file shorter than the 24-byte header",
        ));
    }
    if &bytes[..8] != MAGIC {
        return Err(Error::corrupt(0, "not a handover database (bad magic)"));
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != FORMAT_VERSION {
        return Err(Error::corrupt(
            8,
            format!("format version {version}, this build reads {FORMAT_VERSION}"),
        ));
    }
    let mut len8 = [0u8; 8];
    len8.copy_from_slice(&bytes[12..20]);
    let len = u64::from_le_bytes(len8);
    let actual = (bytes.len() - HEADER_LEN) as u64;
    if len != actual {
        return Err(Error::corrupt(
            12,
            format!("payload length {len}, file holds {actual}"),
        ));
    }
    let crc = u32::from_le_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    let payload = &bytes[HEADER_LEN..];
    if crc32(payload) != crc {
        return Err(Error::corrupt(20, "payload checksum mismatch"));
    }
    Ok(payload)
}

fn read_clips(r: &mut Reader) -> Result<Vec<ClipInfo>> {
    let n = r.count(20)?;
    let mut clips = Vec::with_capacity(n);
    for _ in 0..n {
        let at = r.offset();
        let name = String::from_utf8(r.bytes()?.to_vec())
            .map_err(|_| Error::corrupt(at, "clip name is not UTF-8"))?;
        clips.push(ClipInfo {
            name,
            start: r.u64()?,
            frames: r.u64()?,
        });
    }
    Ok(clips)
}

fn read_clusters(
    r: &mut Reader,
    (d, e, j): (usize, usize, usize),
    frames: usize,
) -> Result<Vec<Cluster>> {
    let n = r.count(8)?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let at = r.offset();
        let (lo, hi) = (r.u32()?, r.u32()?);
        if lo >= hi || hi as usize > frames {
            return Err(Error::corrupt(
                at,
                format!("cluster range {lo}..{hi} of {frames} frames"),
            ));
        }
        let passer = read_gaussian(r, d)?;
        let receiver = read_gaussian(r, e)?;
        let joints_at = r.offset();
        let receiver_joints = r.f64s()?;
        if receiver_joints.len() != j {
            return Err(Error::corrupt(
                joints_at,
                format!("{} joint means, expected {j}", receiver_joints.len()),
            ));
        }
        out.push(Cluster {
            lo,
            hi,
            passer,
            receiver,
            receiver_joints,
        });
    }
    if out.is_empty() {
        return Err(Error::corrupt(r.offset(), "no cluster"));
    }
    Ok(out)
}

fn read_gaussian(r: &mut Reader, d: usize) -> Result<Gaussian> {
    let at = r.offset();
    let mean = r.f64s()?;
    let cov = r.f64s()?;
    if mean.len() != d || cov.len() != d * d {
        return Err(Error::corrupt(
            at,
            format!(
                "Gaussian of dimension {} / {}, expected {d}",
                mean.len(),
                cov.len()
            ),
        ));
    }
    Ok(Gaussian { mean, cov })
}

fn read_layer(r: &mut Reader, clusters: usize, clips: usize) -> Result<(Layer, LayerGraphs)> {
    let at = r.offset();
    let layer = Layer {
        cluster: r.u32s()?,
        parent: r.u32s()?,
        first_child: r.u32s()?,
        child_count: r.bytes()?.to_vec(),
    };
    let n = layer.len();
    if n == 0
        || [
            layer.parent.len(),
            layer.first_child.len(),
            layer.child_count.len(),
        ] != [n; 3]
    {
        return Err(Error::corrupt(at, "layer arrays of different lengths"));
    }
    if layer.cluster.iter().any(|&c| c as usize >= clusters) {
        return Err(Error::corrupt(at, "node refers to a missing cluster"));
    }
    let gat = r.offset();
    let (row_ptr, to, count) = (r.u32s()?, r.u32s()?, r.u32s()?);
    let global = checked_graph(n, row_ptr, to, count)
        .ok_or_else(|| Error::corrupt(gat, "invalid transition graph"))?;
    let cat = r.offset();
    if r.count(4)? != clips {
        return Err(Error::corrupt(
            cat,
            "clip graph count differs from clip count",
        ));
    }
    let mut per_clip = Vec::with_capacity(clips);
    for _ in 0..clips {
        let eat = r.offset();
        per_clip.push(
            checked_edges(n, &r.u32s()?)
                .ok_or_else(|| Error::corrupt(eat, "invalid clip graph"))?,
        );
    }
    Ok((
        layer,
        LayerGraphs {
            global,
            clips: per_clip,
        },
    ))
}

fn checked_graph(n: usize, row_ptr: Vec<u32>, to: Vec<u32>, count: Vec<u32>) -> Option<Graph> {
    if row_ptr.len() != n + 1 || to.len() != count.len() || row_ptr[0] != 0 {
        return None;
    }
    if row_ptr.windows(2).any(|w| w[0] > w[1]) || row_ptr[n] as usize != to.len() {
        return None;
    }
    let mut row_total = vec![0u32; n];
    for m in 0..n {
        let row = row_ptr[m] as usize..row_ptr[m + 1] as usize;
        if to[row.clone()].windows(2).any(|w| w[0] >= w[1])
            || to[row.clone()].iter().any(|&t| t as usize >= n)
        {
            return None;
        }
        row_total[m] = count[row].iter().try_fold(0u32, |a, &c| a.checked_add(c))?;
    }
    Some(Graph::from_parts(row_ptr, to, count, row_total))
}

fn checked_edges(n: usize, flat: &[u32]) -> Option<ClipEdges> {
    if flat.len() % 3 != 0 {
        return None;
    }
    let edges: ClipEdges = flat.chunks_exact(3).map(|c| (c[0], c[1], c[2])).collect();
    let ok = edges
        .iter()
        .all(|e| (e.0 as usize) < n && (e.1 as usize) < n)
        && edges
            .windows(2)
            .all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1));
    ok.then_some(edges)
}

/// Structural checks a search relies on: tree links consistent, clips tile the frames.
fn validate(tree: &Tree, clips: &[ClipInfo], meta: &Meta, at: usize) -> Result<()> {
    let bad = |what: &str| Err(Error::corrupt(at, what.to_string()));
    let frames = tree.perm.len();
    let mut seen = vec![false; frames];
    for &f in &tree.perm {
        match seen.get_mut(f as usize) {
            Some(s) if !*s => *s = true,
            _ => return bad("frame permutation is not a permutation"),
        }
    }
    let mut next = 0u64;
    for c in clips {
        if c.start != next || c.frames == 0 {
            return bad("clips do not tile the frames");
        }
        next = c.start.saturating_add(c.frames);
    }
    if next as usize != frames || meta.passer_labels.is_empty() {
        return bad("clip frames differ from the sample count, or no passer marker");
    }
    if tree.layers.is_empty() || tree.layers[0].len() != 1 {
        return bad("layer 0 must hold the root alone");
    }
    for l in 0..tree.layers.len() {
        let layer = &tree.layers[l];
        let below = tree.layers.get(l + 1).map_or(0, Layer::len);
        for k in 0..layer.len() {
            let kids = layer.children(k as u32);
            let ok = if l + 1 == tree.layers.len() {
                kids.is_empty()
            } else {
                !kids.is_empty()
                    && kids.end as usize <= below
                    && layer.child_count[k] <= 2
                    && kids
                        .clone()
                        .all(|c| tree.layers[l + 1].parent[c as usize] == k as u32)
            };
            if !ok {
                return bad("inconsistent parent/child links");
            }
        }
        if l == 0 && layer.parent[0] != NONE {
            return bad("root has a parent");
        }
    }
    Ok(())
}

#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        v.iter()
            .for_each(|x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter()
            .for_each(|x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    /// Offset of `buf` in the file, for error messages.
    base: usize,
}

impl<'a> Reader<'a> {
    fn offset(&self) -> usize {
        self.base + self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        let Some(end) = end else {
            return Err(Error::corrupt(
                self.offset(),
                format!("truncated: {n} bytes needed"),
            ));
        };
        let out = &self.buf[self.pos..end];
        self.pos = end;
        Ok(out)
    }

    fn u32(&mut self) -> Result<u32> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self) -> Result<u64> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(a))
    }

    /// A u32 element count whose elements (at least `min_size` bytes each) must fit in the rest.
    fn count(&mut self, min_size: usize) -> Result<usize> {
        let at = self.offset();
        let n = self.u32()? as usize;
        if n.saturating_mul(min_size) > self.buf.len() - self.pos {
            return Err(Error::corrupt(at, format!("count {n} exceeds the file")));
        }
        Ok(n)
    }

    /// A u64 length followed by that many elements of `size` bytes; the slice of raw bytes.
    fn array(&mut self, size: usize) -> Result<&'a [u8]> {
        let at = self.offset();
        let n = self.u64()?;
        let bytes = usize::try_from(n).ok().and_then(|n| n.checked_mul(size));
        match bytes {
            Some(b) if b <= self.buf.len() - self.pos => self.take(b),
            _ => Err(Error::corrupt(
                at,
                format!("array length {n} exceeds the file"),
            )),
        }
    }

    fn bytes(&mut self) -> Result<&'a [u8]> {
        self.array(1)
    }

    fn u32s(&mut self) -> Result<Vec<u32>> {
        let raw = self.array(4)?;
        Ok(raw
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    fn f64s(&mut self) -> Result<Vec<f64>> {
        let raw = self.array(8)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| {
                let mut a = [0u8; 8];
                a.copy_from_slice(c);
                f64::from_le_bytes(a)
            })
            .collect())
    }
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), table-driven.
pub fn crc32(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = crc_table();
    let mut crc = !0u32;
    for &b in data {
        crc = TABLE[((crc ^ u32::from(b)) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

const fn crc_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic;

    fn small_db() -> Database {
        let clips = synthetic::clips(5, 50, 3);
        build(&clips, "passer", "receiver", &BuildParams::default()).expect("build")
    }

    #[test]
    fn crc_of_check_string() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn round_trip_is_identical() {
        let db = small_db();
        let bytes = db.to_bytes();
        let back = Database::from_bytes(&bytes).expect("load");
        assert_eq!(back, db);
    }

    #[test]
    fn corruption_gives_typed_errors() {
        let bytes = small_db().to_bytes();
        for cut in [0, 10, 23, 24, 100, bytes.len() - 1] {
            assert!(matches!(
                Database::from_bytes(&bytes[..cut]),
                Err(Error::Corrupt { .. })
            ));
        }
        let mut flipped = bytes.clone();
        flipped[200] ^= 0x40;
        match Database::from_bytes(&flipped) {
            Err(Error::Corrupt { offset, .. }) => assert_eq!(offset, 20),
            other => panic!("expected checksum error, got {other:?}"),
        }
    }

    #[test]
    fn corrupted_payload_with_valid_checksum_never_panics() {
        let bytes = small_db().to_bytes();
        let mut rng = 0x1234_5678_u64;
        for _ in 0..300 {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let mut b = bytes.clone();
            let at = HEADER_LEN + (rng as usize % (b.len() - HEADER_LEN));
            b[at] = (rng >> 40) as u8;
            let crc = crc32(&b[HEADER_LEN..]);
            b[20..24].copy_from_slice(&crc.to_le_bytes());
            let _ = Database::from_bytes(&b);
        }
    }

    #[test]
    fn describe_lists_layers() {
        let db = small_db();
        let j = db.describe();
        assert_eq!(j["clips"], 5);
        let frames: u64 = db.clips.iter().map(|c| c.frames).sum();
        assert_eq!(j["frames"], frames);
        assert_eq!(
            j["nodes_per_layer"].as_array().map(Vec::len),
            Some(db.tree.layers.len())
        );
    }
}
