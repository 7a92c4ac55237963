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
//!
//! [`Error::Corrupt`]: crate::Error::Corrupt

// The format table stays here rather than in `file.rs`: `file` is private, and this is the page
// users of `mmm_handover::db` read.

mod build;
mod file;
#[cfg(test)]
mod tests;

pub use build::build;
pub use file::{crc32, FORMAT_VERSION};

use crate::graph::LayerGraphs;
use crate::search::emission::Emission;
use crate::state::{MarkerSelection, Normalisation};
use crate::tree::{Cluster, Layer, Tree, TreeParams};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Parameters of [`build`](fn@build).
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

/// Default minimum frames per node of a handover database. \[Y09\] used 16 on whole-body
/// locomotion; on the KTH hand trajectories nodes of 16 frames hold one or two clips and generalise
/// poorly to another pair, and 64 was best on leave-one-pair-out folds of `learning_data`
/// (BENCHMARKS.md).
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
    /// Name of the passer motion in the clips (the observed human).
    pub passer: String,
    /// Name of the receiver motion in the clips (the one synthesised).
    pub receiver: String,
    /// Passer markers whose positions and velocities make up the passer state, in state order.
    pub passer_labels: Vec<String>,
    /// Receiver markers whose positions and velocities make up the receiver state, in state order.
    pub receiver_labels: Vec<String>,
    /// Receiver joints whose node means are stored (empty when the receiver has no joint data).
    #[serde(default)]
    pub receiver_joints: Vec<String>,
    /// Median frame rate of the clips.
    pub fps: f64,
    /// How raw states were normalised before clustering; applied again to observations.
    pub normalisation: Normalisation,
    /// The parameters the database was built with.
    pub params: BuildParams,
    /// How each open point of the papers was decided (handover-database.md A.13).
    pub choices: Vec<(String, String)>,
}

/// One source clip: its frames are `start..start + frames` of the sample matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipInfo {
    /// Clip name (normally the source file name).
    pub name: String,
    /// Index of the clip's first frame in the sample matrix.
    pub start: u64,
    /// Number of frames of the clip.
    pub frames: u64,
}

/// The hierarchical motion database of a passer/receiver pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Database {
    /// How the database was made.
    pub meta: Meta,
    /// The source clips, in build order.
    pub clips: Vec<ClipInfo>,
    /// The binary tree of passer-state clusters with per-node receiver statistics.
    pub tree: Tree,
    /// Transition graphs of each layer, same order as `tree.layers`.
    pub graphs: Vec<LayerGraphs>,
    pub(crate) emission: Emission,
}

impl Database {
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

    /// What the database holds and how it was made: sizes, markers, parameters and the recorded
    /// choices. Serialised, this is the document `mmm info DB --json` prints; the library only
    /// gathers the facts, the caller chooses how to show them.
    pub fn summary(&self) -> Summary {
        Summary {
            format: "mmm-handover-db",
            format_version: FORMAT_VERSION,
            passer: self.meta.passer.clone(),
            receiver: self.meta.receiver.clone(),
            passer_markers: self.meta.passer_labels.clone(),
            receiver_markers: self.meta.receiver_labels.clone(),
            receiver_joints: self.meta.receiver_joints.clone(),
            clips: self.clips.len(),
            frames: self.frames(),
            fps: self.meta.fps,
            layers: self.tree.layers.len(),
            nodes: self.tree.layers.iter().map(Layer::len).sum(),
            distinct_clusters: self.tree.clusters.len(),
            nodes_per_layer: self.tree.layers.iter().map(Layer::len).collect(),
            edges_per_layer: self.graphs.iter().map(|g| g.global.edges()).collect(),
            normalisation: self.meta.normalisation,
            params: self.meta.params.clone(),
            choices: self.meta.choices.iter().cloned().collect(),
        }
    }
}

/// An overview of a [`Database`], from [`Database::summary`].
///
/// The fields serialise in declaration order under these names; `mmm info DB --json` prints that
/// document, so renaming or reordering a field changes the CLI's output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Always `"mmm-handover-db"`: names the file format for a reader of the document.
    pub format: &'static str,
    /// [`FORMAT_VERSION`], the file format version this build reads and writes.
    pub format_version: u32,
    /// Name of the passer motion in the source clips.
    pub passer: String,
    /// Name of the receiver motion in the source clips.
    pub receiver: String,
    /// Passer markers forming the clustered state, in state order.
    pub passer_markers: Vec<String>,
    /// Receiver markers stored per node and synthesised.
    pub receiver_markers: Vec<String>,
    /// Receiver joints whose node means are stored (empty without joint data).
    pub receiver_joints: Vec<String>,
    /// Number of source clips.
    pub clips: usize,
    /// Total frames of all clips.
    pub frames: usize,
    /// Median frame rate of the clips.
    pub fps: f64,
    /// Number of tree layers, root layer included.
    pub layers: usize,
    /// Nodes of all layers together.
    pub nodes: usize,
    /// Distinct clusters (a leaf copied down to a deeper layer is one cluster in several nodes).
    pub distinct_clusters: usize,
    /// Nodes of each layer, root first.
    pub nodes_per_layer: Vec<usize>,
    /// Edges of each layer's global transition graph, root first.
    pub edges_per_layer: Vec<usize>,
    /// How states are expressed.
    pub normalisation: Normalisation,
    /// The parameters the database was built with.
    pub params: BuildParams,
    /// How each open point of the papers was decided, by key; sorted so the document is stable.
    pub choices: BTreeMap<String, String>,
}
