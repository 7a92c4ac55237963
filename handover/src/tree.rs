//! The binary tree of \[Y09\] §III-B: PCA of each node, Kittler–Illingworth split of the first-axis
//! projections, minimum frame counts, branch equalisation by copying leaves.
//!
//! Frames are never copied: the tree keeps one permutation of the frame indices, and every node
//! (a [`Cluster`]) owns a contiguous range of it. Splitting a node sorts its range by the PC1
//! projection and cuts it in two, so building costs O(N (d² + log N)) per layer. A copied leaf is
//! the same cluster appearing again in the next layer, so copies cost one index each.

use crate::linalg::leading_eigen;
use serde::{Deserialize, Serialize};

/// Marker for "no node" in parent links.
pub const NONE: u32 = u32::MAX;

/// Thresholds of the tree; stored in the database metadata.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TreeParams {
    /// Minimum frames per node (\[Y09\] uses 16). A split whose smaller child would hold fewer
    /// frames is not taken; the split index is searched only among admissible ones (a constrained
    /// scan), because the unconstrained criterion almost always prefers a tiny edge class (Part C,
    /// pitfall 1).
    pub min_frames: usize,
    /// Minimum share of a node's frames in each child. Kittler–Illingworth makes unbalanced trees;
    /// this caps the depth at about log(N / min_frames) / −log(1 − min_fraction).
    pub min_fraction: f64,
    /// Hard cap on the number of layers (root = layer 0).
    pub max_layers: usize,
    /// When set, a node becomes a leaf if the best split does not lower the Kittler–Illingworth
    /// criterion J below the one-Gaussian value by this margin (unimodal data, pitfall 6). Off by
    /// default: \[Y09\] keeps splitting until the minimum frame count stops it.
    pub unimodal_margin: Option<f64>,
}

impl Default for TreeParams {
    fn default() -> Self {
        TreeParams {
            min_frames: 16,
            min_fraction: 0.2,
            max_layers: 32,
            unimodal_margin: None,
        }
    }
}

/// Mean and covariance (row-major) of a set of states.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Gaussian {
    /// Mean state, length `d`.
    pub mean: Vec<f64>,
    /// Covariance, `d × d` row-major.
    pub cov: Vec<f64>,
}

impl Gaussian {
    /// Sample mean and (biased, 1/n) covariance of `rows` (each of length `d`).
    pub fn of_rows<'a, I>(rows: I, d: usize) -> Gaussian
    where
        I: Iterator<Item = &'a [f64]> + Clone,
    {
        let mean = mean_of(rows.clone(), d);
        let mut n = 0usize;
        let mut cov = vec![0.0; d * d];
        let mut r = vec![0.0; d];
        for row in rows {
            n += 1;
            r.iter_mut()
                .zip(row.iter().zip(&mean))
                .for_each(|(ri, (v, m))| *ri = v - m);
            for a in 0..d {
                let ra = r[a];
                let out = &mut cov[a * d..a * d + a + 1];
                out.iter_mut()
                    .zip(&r[..=a])
                    .for_each(|(c, rb)| *c += ra * rb);
            }
        }
        let n = n.max(1) as f64;
        for a in 0..d {
            for b in 0..=a {
                let v = cov[a * d + b] / n;
                cov[a * d + b] = v;
                cov[b * d + a] = v;
            }
        }
        Gaussian { mean, cov }
    }
}

/// Mean of `rows` (each of length `d`).
fn mean_of<'a>(rows: impl Iterator<Item = &'a [f64]>, d: usize) -> Vec<f64> {
    let mut mean = vec![0.0; d];
    let mut n = 0usize;
    for row in rows {
        n += 1;
        mean.iter_mut().zip(row).for_each(|(m, v)| *m += v);
    }
    let n = n.max(1) as f64;
    mean.iter_mut().for_each(|m| *m /= n);
    mean
}

/// Rows `lo..hi` of a row-major matrix of width `w` (none for w = 0).
fn block(x: &[f64], w: usize, lo: usize, hi: usize) -> std::slice::ChunksExact<'_, f64> {
    x[lo * w..hi * w].chunks_exact(w.max(1))
}

/// Puts rows `lo + order[k]` of `x` (width `w`) at `lo + k`, through `scratch`.
fn reorder_rows(x: &mut [f64], w: usize, lo: usize, order: &[u32], scratch: &mut Vec<f64>) {
    scratch.clear();
    for &k in order {
        let r = lo + k as usize;
        scratch.extend_from_slice(&x[r * w..(r + 1) * w]);
    }
    x[lo * w..lo * w + scratch.len()].copy_from_slice(scratch);
}

/// One node's frames and statistics (shared by a leaf and its copies).
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Range `lo..hi` of [`Tree::perm`].
    pub lo: u32,
    /// End (exclusive) of the range in [`Tree::perm`].
    pub hi: u32,
    /// Passer state distribution.
    pub passer: Gaussian,
    /// Receiver state distribution over the same frames.
    pub receiver: Gaussian,
    /// Mean receiver joint angles over the same frames (empty when the receiver has no joint data).
    pub receiver_joints: Vec<f64>,
}

impl Cluster {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        (self.hi - self.lo) as usize
    }
}

/// One layer: nodes (each a cluster), their parents and children.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layer {
    /// Cluster of each node.
    pub cluster: Vec<u32>,
    /// Parent node in the layer above ([`NONE`] for the root).
    pub parent: Vec<u32>,
    /// First child in the layer below and number of children (0 in the bottom layer, 1 for a copy, 2).
    pub first_child: Vec<u32>,
    /// Number of children of each node: 0 in the bottom layer, 1 for a copy, else 2.
    pub child_count: Vec<u8>,
}

impl Layer {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.cluster.len()
    }

    /// True when the layer has no node.
    pub fn is_empty(&self) -> bool {
        self.cluster.is_empty()
    }

    /// Children of node `k` in the next layer.
    pub fn children(&self, k: u32) -> std::ops::Range<u32> {
        let f = self.first_child[k as usize];
        f..f + u32::from(self.child_count[k as usize])
    }
}

/// The equal-depth binary tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// All clusters; layer nodes refer to them by index (a copied leaf shares its cluster).
    pub clusters: Vec<Cluster>,
    /// Layers top-down; layer 0 is the root alone.
    pub layers: Vec<Layer>,
    /// Frame indices; cluster `c` owns `perm[c.lo..c.hi]`.
    pub perm: Vec<u32>,
}

/// Result of the Kittler–Illingworth scan over sorted projections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KiSplit {
    /// Number of samples in the first class (the split index m of \[Y09\] Eq. 5).
    pub index: usize,
    /// The Kittler–Illingworth criterion J at that split (lower is better).
    pub j: f64,
    /// J of a single Gaussian over all samples, 1 + ln σ².
    pub j_single: f64,
}

/// Minimum-error threshold of sorted samples `s` (\[Y09\] Eq. 5 with σ the standard deviation, i.e.
/// Kittler–Illingworth on the unbinned samples), scanning every split index `i` with both classes
/// of at least `min_class` samples, a strict gap `s[i-1] < s[i]` (identical samples never straddle
/// the threshold) and both class variances above a floor relative to the total variance (so ln σ
/// never diverges). `None` when no index is admissible. O(n) with prefix sums.
pub fn ki_split(s: &[f64], min_class: usize) -> Option<KiSplit> {
    let n = s.len();
    let min_class = min_class.max(1);
    if n < 2 * min_class {
        return None;
    }
    // Shift by the mean so the prefix sums of squares do not cancel catastrophically.
    let mu = s.iter().sum::<f64>() / n as f64;
    let mut p1 = vec![0.0; n + 1];
    let mut p2 = vec![0.0; n + 1];
    for (i, &v) in s.iter().enumerate() {
        let c = v - mu;
        p1[i + 1] = p1[i] + c;
        p2[i + 1] = p2[i] + c * c;
    }
    let var_total = p2[n] / n as f64;
    if var_total.is_nan() || var_total <= 0.0 {
        return None;
    }
    let floor = var_total * 1e-9;
    let mut best: Option<KiSplit> = None;
    for i in min_class..=n - min_class {
        if s[i - 1] >= s[i] {
            continue;
        }
        let Some(j) = ki_j(&p1, &p2, i, n, floor) else {
            continue;
        };
        if best.is_none_or(|b| j < b.j) {
            best = Some(KiSplit {
                index: i,
                j,
                j_single: 1.0 + var_total.ln(),
            });
        }
    }
    best
}

/// J(i) = 1 + P₁ ln σ₁² + P₂ ln σ₂² − 2 P₁ ln P₁ − 2 P₂ ln P₂ from prefix sums; `None` below the floor.
fn ki_j(p1: &[f64], p2: &[f64], i: usize, n: usize, floor: f64) -> Option<f64> {
    let (a, b) = (i as f64, (n - i) as f64);
    let m1 = p1[i] / a;
    let v1 = p2[i] / a - m1 * m1;
    let m2 = (p1[n] - p1[i]) / b;
    let v2 = (p2[n] - p2[i]) / b - m2 * m2;
    if v1 <= floor || v2 <= floor {
        return None;
    }
    let (q1, q2) = (a / n as f64, b / n as f64);
    Some(1.0 + q1 * v1.ln() + q2 * v2.ln() - 2.0 * q1 * q1.ln() - 2.0 * q2 * q2.ln())
}

/// Receiver data stored per node but not clustered: states (`n × e`) and joint angles (`n × j`,
/// `j` = 0 when there are none).
#[derive(Debug, Clone, Copy)]
pub struct ReceiverData<'a> {
    /// Receiver states, `n × e` row-major.
    pub states: &'a [f64],
    /// Receiver state dimension.
    pub e: usize,
    /// Receiver joint angles, rad, `n × j` row-major.
    pub joints: &'a [f64],
    /// Number of receiver joints (0 without joint data).
    pub j: usize,
}

/// Builds the tree over `n` passer states (`n × d`), storing the receiver's statistics per node.
pub fn build(passer: &[f64], d: usize, receiver: ReceiverData<'_>, params: &TreeParams) -> Tree {
    let n = passer.len().checked_div(d).unwrap_or(0);
    let perm: Vec<u32> = (0..n as u32).collect();
    let mut b = Builder {
        passer: passer.to_vec(),
        d,
        receiver: receiver.states.to_vec(),
        e: receiver.e,
        joints: receiver.joints.to_vec(),
        j: receiver.j,
        scratch: Vec::new(),
        params,
        tree: Tree {
            clusters: Vec::new(),
            layers: Vec::new(),
            perm,
        },
        terminal: Vec::new(),
    };
    b.push_cluster(0, n as u32);
    b.tree.layers.push(Layer {
        cluster: vec![0],
        parent: vec![NONE],
        first_child: vec![0],
        child_count: vec![0],
    });
    while b.tree.layers.len() < params.max_layers.max(1) && b.grow() {}
    b.tree
}

/// The tree under construction. The sample rows are copied and kept in `perm` order, so every node
/// reads its frames as one contiguous block: gathering rows through the permutation instead made
/// the build memory-bound at a million frames.
struct Builder<'a> {
    passer: Vec<f64>,
    d: usize,
    receiver: Vec<f64>,
    e: usize,
    joints: Vec<f64>,
    j: usize,
    scratch: Vec<f64>,
    params: &'a TreeParams,
    tree: Tree,
    /// Clusters known not to split (so copies are not re-examined every layer).
    terminal: Vec<bool>,
}

impl Builder<'_> {
    fn push_cluster(&mut self, lo: u32, hi: u32) -> u32 {
        let (lo_, hi_) = (lo as usize, hi as usize);
        let passer = Gaussian::of_rows(block(&self.passer, self.d, lo_, hi_), self.d);
        let receiver = Gaussian::of_rows(block(&self.receiver, self.e, lo_, hi_), self.e);
        let receiver_joints = if self.j == 0 {
            Vec::new()
        } else {
            mean_of(block(&self.joints, self.j, lo_, hi_), self.j)
        };
        self.tree.clusters.push(Cluster {
            lo,
            hi,
            passer,
            receiver,
            receiver_joints,
        });
        self.terminal.push(false);
        (self.tree.clusters.len() - 1) as u32
    }

    /// Adds one layer below the current bottom; false (and nothing added) when no node splits.
    fn grow(&mut self) -> bool {
        let bottom = self.tree.layers.len() - 1;
        let parents = self.tree.layers[bottom].cluster.clone();
        let mut next = Layer::default();
        let mut links = Vec::with_capacity(parents.len());
        let mut any = false;
        for (k, &c) in parents.iter().enumerate() {
            let first = next.cluster.len() as u32;
            let children = match self.split(c) {
                Some((a, b)) => {
                    any = true;
                    vec![a, b]
                }
                None => vec![c],
            };
            for &child in &children {
                next.cluster.push(child);
                next.parent.push(k as u32);
            }
            links.push((first, children.len() as u8));
        }
        if !any {
            return false;
        }
        next.first_child = vec![0; next.cluster.len()];
        next.child_count = vec![0; next.cluster.len()];
        let layer = &mut self.tree.layers[bottom];
        for (k, (first, count)) in links.into_iter().enumerate() {
            layer.first_child[k] = first;
            layer.child_count[k] = count;
        }
        self.tree.layers.push(next);
        true
    }

    /// Splits cluster `c` into two new clusters, or marks it terminal.
    fn split(&mut self, c: u32) -> Option<(u32, u32)> {
        if self.terminal[c as usize] {
            return None;
        }
        let found = self.split_index(c);
        let Some(m) = found else {
            self.terminal[c as usize] = true;
            return None;
        };
        let (lo, hi) = (
            self.tree.clusters[c as usize].lo,
            self.tree.clusters[c as usize].hi,
        );
        let a = self.push_cluster(lo, lo + m as u32);
        let b = self.push_cluster(lo + m as u32, hi);
        Some((a, b))
    }

    /// Sorts the cluster's frames by PC1 projection and returns the admissible KI split index.
    fn split_index(&mut self, c: u32) -> Option<usize> {
        let cl = &self.tree.clusters[c as usize];
        let n = cl.frames();
        let min_class = self
            .params
            .min_frames
            .max((self.params.min_fraction * n as f64).ceil() as usize)
            .max(1);
        if n < 2 * min_class {
            return None;
        }
        let (axis, lambda) = leading_eigen(&cl.passer.cov, self.d);
        if lambda.is_nan() || lambda <= 0.0 {
            return None;
        }
        let (lo, hi) = (cl.lo as usize, cl.hi as usize);
        let mean = &cl.passer.mean;
        // (projection, frame, row in the block); ties broken by frame index, for determinism.
        let mut keyed: Vec<(f64, u32, u32)> = block(&self.passer, self.d, lo, hi)
            .zip(&self.tree.perm[lo..hi])
            .enumerate()
            .map(|(k, (row, &i))| (project(row, mean, &axis), i, k as u32))
            .collect();
        keyed.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let s: Vec<f64> = keyed.iter().map(|k| k.0).collect();
        let split = ki_split(&s, min_class)?;
        if let Some(margin) = self.params.unimodal_margin {
            if split.j > split.j_single - margin {
                return None;
            }
        }
        for (slot, k) in self.tree.perm[lo..hi].iter_mut().zip(&keyed) {
            *slot = k.1;
        }
        let order: Vec<u32> = keyed.iter().map(|k| k.2).collect();
        for (x, w) in [
            (&mut self.passer, self.d),
            (&mut self.receiver, self.e),
            (&mut self.joints, self.j),
        ] {
            if w > 0 {
                reorder_rows(x, w, lo, &order, &mut self.scratch);
            }
        }
        Some(split.index)
    }
}

/// Projection of `row − mean` on `axis`.
fn project(row: &[f64], mean: &[f64], axis: &[f64]) -> f64 {
    row.iter()
        .zip(mean)
        .zip(axis)
        .map(|((x, m), a)| (x - m) * a)
        .sum()
}

impl Tree {
    /// Node of every frame in `layer` (frames × 1).
    pub fn assignment(&self, layer: usize) -> Vec<u32> {
        let mut out = vec![NONE; self.perm.len()];
        for (k, &c) in self.layers[layer].cluster.iter().enumerate() {
            let cl = &self.clusters[c as usize];
            for &f in &self.perm[cl.lo as usize..cl.hi as usize] {
                out[f as usize] = k as u32;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn receiver(x: &[f64], e: usize) -> ReceiverData<'_> {
        ReceiverData {
            states: x,
            e,
            joints: &[],
            j: 0,
        }
    }

    /// Direct J(i) from the class samples, no prefix sums.
    fn brute_force(s: &[f64], min_class: usize) -> Option<usize> {
        let n = s.len();
        let mu = s.iter().sum::<f64>() / n as f64;
        let var_total = s.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n as f64;
        let stats = |c: &[f64]| {
            let m = c.iter().sum::<f64>() / c.len() as f64;
            c.iter().map(|v| (v - m).powi(2)).sum::<f64>() / c.len() as f64
        };
        let mut best: Option<(usize, f64)> = None;
        for i in min_class..=n - min_class {
            if s[i - 1] >= s[i] {
                continue;
            }
            let (v1, v2) = (stats(&s[..i]), stats(&s[i..]));
            if v1 <= var_total * 1e-9 || v2 <= var_total * 1e-9 {
                continue;
            }
            let (q1, q2) = (i as f64 / n as f64, (n - i) as f64 / n as f64);
            let j = 1.0 + q1 * v1.ln() + q2 * v2.ln() - 2.0 * q1 * q1.ln() - 2.0 * q2 * q2.ln();
            if best.is_none_or(|b| j < b.1) {
                best = Some((i, j));
            }
        }
        best.map(|b| b.0)
    }

    /// Deterministic pseudo-random numbers (xorshift) and a Box–Muller normal.
    pub(crate) struct Rng(pub u64);
    impl Rng {
        pub fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        pub fn normal(&mut self) -> f64 {
            let u = self.uniform().max(1e-300);
            let v = self.uniform();
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    #[test]
    fn ki_matches_brute_force() {
        let mut rng = Rng(0x9e3779b97f4a7c15);
        for trial in 0..40 {
            let n = 20 + trial * 7;
            let split = 0.2 + 0.6 * rng.uniform();
            let mut s: Vec<f64> = (0..n)
                .map(|i| {
                    let (mu, sd) = if (i as f64) < split * n as f64 {
                        (0.0, 0.5 + rng.uniform())
                    } else {
                        (4.0 * rng.uniform(), 0.2 + rng.uniform())
                    };
                    mu + sd * rng.normal()
                })
                .collect();
            // Add duplicated samples to exercise the tie guard.
            s.extend(std::iter::repeat_n(1.25, trial % 5));
            s.sort_by(f64::total_cmp);
            for min_class in [1, 3, 8] {
                let fast = ki_split(&s, min_class).map(|k| k.index);
                assert_eq!(
                    fast,
                    brute_force(&s, min_class),
                    "trial {trial} min {min_class}"
                );
            }
        }
    }

    #[test]
    fn ki_guards_degenerate_input() {
        assert_eq!(ki_split(&[1.0; 50], 4), None);
        assert_eq!(ki_split(&[0.0, 1.0], 2), None);
        assert_eq!(ki_split(&[], 1), None);
        // One outlier: the minimum class size keeps it from being split off alone.
        let mut s: Vec<f64> = (0..40).map(|i| i as f64 * 0.01).collect();
        s.push(100.0);
        let k = ki_split(&s, 5).expect("a split");
        assert!(k.index >= 5 && k.index <= 36);
    }

    #[test]
    fn two_clusters_split_where_they_should() {
        let mut rng = Rng(7);
        let d = 4;
        let (na, nb) = (300, 200);
        let mut x = Vec::new();
        for i in 0..na + nb {
            let centre = if i < na {
                [0.0, 0.0, 0.0, 0.0]
            } else {
                [3.0, -2.0, 1.0, 0.5]
            };
            for c in centre {
                x.push(c + 0.3 * rng.normal());
            }
        }
        let tree = build(&x, d, receiver(&x, d), &TreeParams::default());
        assert!(tree.layers.len() >= 2);
        let layer1 = &tree.layers[1];
        assert_eq!(layer1.len(), 2);
        for &c in &layer1.cluster {
            let cl = &tree.clusters[c as usize];
            let idx = &tree.perm[cl.lo as usize..cl.hi as usize];
            let first = idx.iter().filter(|&&i| (i as usize) < na).count();
            assert!(first == 0 || first == idx.len(), "mixed child");
            assert!(cl.frames() == na || cl.frames() == nb);
        }
    }

    #[test]
    fn every_layer_partitions_all_frames() {
        let mut rng = Rng(11);
        let x: Vec<f64> = (0..2000).map(|_| rng.normal()).collect();
        let p = TreeParams {
            min_frames: 8,
            ..TreeParams::default()
        };
        let tree = build(&x, 2, receiver(&x, 2), &p);
        for l in 0..tree.layers.len() {
            let total: usize = tree.layers[l]
                .cluster
                .iter()
                .map(|&c| tree.clusters[c as usize].frames())
                .sum();
            assert_eq!(total, 1000);
            assert!(tree.assignment(l).iter().all(|&k| k != NONE));
        }
        let bottom = tree.layers.last().expect("layers");
        assert!(bottom.child_count.iter().all(|&c| c == 0));
        assert!(tree.clusters.iter().all(|c| c.frames() >= 8));
    }
}
