//! Search: the top-down dynamic programme of \[Y09\] §IV-A / \[Y13\] §III-B over the cost of
//! \[Y13\] Eq. 1, and the sliding-window search with m candidates and the consistency term of
//! Eq. 2–3.
//!
//! Cost of a node sequence N over window frames x_1..x_r (Eq. 1):
//! Z = Σ_i −log P_{N_i}(x_i) − Σ_i log T(N_i, N_{i+1}), with P the node's Gaussian (regularised
//! covariance) shifted by a database constant so that Z ≥ 0 (the Eq. 3 penalties Z_i − Z_{i,k} must
//! not reward inconsistency; a constant per frame changes no ranking).
//!
//! Descending from layer l to l+1, the candidates of each frame are the children of the nodes that the
//! K surviving sequences use at that frame, pruned to those within `delta` of the frame's best child
//! (at most `max_per_frame`); a K-best list Viterbi over these sets, which drops zero-probability
//! transitions, gives the K best sequences of layer l+1. The work per layer is about
//! r · B² · K, independent of the database size, which is what makes the search sublinear.

pub(crate) mod emission;

use crate::db::Database;
use crate::graph::Graph;
use crate::linalg::mahalanobis_sq;
use serde::{Deserialize, Serialize};

/// Search parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchParams {
    /// Candidates kept per window (m of \[Y13\]; 10 in the paper).
    pub m: usize,
    /// Weight of the consistency term (w_c; 0.1 in the paper).
    pub wc: f64,
    /// Sequences kept at the target layer (K ≥ m), reranked by Eq. 2.
    pub beam: usize,
    /// Sequences kept at the layers above the target: the descent only needs the plausible region,
    /// and this bounds the work per layer.
    pub beam_mid: usize,
    /// Per-frame pruning: children costing more than the best child + `delta` (nats) are dropped.
    pub delta: f64,
    /// Per-frame pruning: at most this many children per frame.
    pub max_per_frame: usize,
    /// Stop at this layer (coarser, faster); `None` = bottom layer.
    pub layer: Option<usize>,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            m: 10,
            wc: 0.1,
            beam: 10,
            beam_mid: 4,
            delta: 20.0,
            max_per_frame: 4,
            layer: None,
        }
    }
}

/// Cost of a transition absent from the graph, used only when no valid sequence survives a layer
/// (an observation unlike anything in the database), so the search still answers.
const JUMP_COST: f64 = 50.0;

/// One node sequence of a window.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Node per window frame, in the searched layer.
    pub nodes: Vec<u32>,
    /// Eq. 1 cost Z.
    pub cost: f64,
    /// Eq. 2 cost Z′ = Z + w_c Σ_k Z_{c,k} (equals `cost` without a previous window).
    pub total: f64,
    /// Absolute index of the window's first frame (for matching overlaps across windows).
    pub first_frame: u64,
}

/// Σ_k Z_{c,k} of \[Y13\] Eq. 3 for a sequence starting at `first_frame`, against the previous
/// window's candidates: 0 for each previous candidate whose nodes agree on every shared frame, else
/// Z_i − Z_{i,k} with Z_i the sum of the previous Eq. 1 costs.
///
/// ```
/// use mmm_handover::search::{consistency_penalty, Candidate};
/// let prev = |nodes: Vec<u32>, cost| Candidate { nodes, cost, total: cost, first_frame: 0 };
/// let window_i = [prev(vec![1, 2, 2], 3.0), prev(vec![1, 2, 3], 5.0), prev(vec![2, 2, 2], 10.0)];
/// assert_eq!(consistency_penalty(&[2, 3, 4], 1, &window_i), 15.0 + 0.0 + 8.0);
/// ```
pub fn consistency_penalty(nodes: &[u32], first_frame: u64, prev: &[Candidate]) -> f64 {
    let z_i: f64 = prev.iter().map(|c| c.cost).sum();
    prev.iter()
        .filter(|p| !agrees(nodes, first_frame, p))
        .map(|p| z_i - p.cost)
        .sum()
}

fn agrees(nodes: &[u32], first: u64, p: &Candidate) -> bool {
    let start = first.max(p.first_frame);
    let end = (first + nodes.len() as u64).min(p.first_frame + p.nodes.len() as u64);
    (start..end).all(|f| nodes[(f - first) as usize] == p.nodes[(f - p.first_frame) as usize])
}

/// Partial path in the list Viterbi: cost so far and back-pointer (candidate index, rank).
#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    cost: f64,
    from: u16,
    rank: u16,
}

/// Per-frame emission costs by cluster, for the layer being expanded and the one above it: a copied
/// leaf is the same cluster as its parent, so its cost is found among the parent layer's entries.
#[derive(Debug, Default)]
struct EmissionCache {
    above: Vec<Vec<(u32, f64)>>,
    current: Vec<Vec<(u32, f64)>>,
    tmp: Vec<f64>,
    resid: Vec<f64>,
}

impl EmissionCache {
    fn start(&mut self, frames: usize, d: usize) {
        for v in [&mut self.above, &mut self.current] {
            v.iter_mut().for_each(Vec::clear);
            v.resize(frames, Vec::new());
        }
        self.tmp.resize(d, 0.0);
        self.resid.resize(d, 0.0);
    }

    /// Moves on to the next layer: the current entries become the layer above.
    fn next_layer(&mut self) {
        std::mem::swap(&mut self.above, &mut self.current);
        self.current.iter_mut().for_each(Vec::clear);
    }

    /// Emission cost of node `k` of layer `l` for window frame `t`.
    fn cost(&mut self, db: &Database, l: usize, k: u32, states: &[f64], t: usize) -> f64 {
        let c = db.tree.layers[l].cluster[k as usize];
        let found = self.current[t]
            .iter()
            .chain(&self.above[t])
            .find(|e| e.0 == c)
            .map(|e| e.1);
        let e = found.unwrap_or_else(|| {
            let d = db.passer_dim();
            let x = &states[t * d..(t + 1) * d];
            emission_cost(db, c, x, &mut self.resid, &mut self.tmp)
        });
        if !self.current[t].iter().any(|e| e.0 == c) {
            self.current[t].push((c, e));
        }
        e
    }
}

/// Reusable buffers and an emission cache, so a search allocates little.
#[derive(Debug, Default)]
pub struct Searcher {
    cache: EmissionCache,
    /// Per frame, the pruned candidates (node, emission cost) of the layer being searched.
    cands: Vec<Vec<(u32, f64)>>,
    kbest: KBest,
    seqs: Vec<Candidate>,
    next: Vec<Candidate>,
}

impl Searcher {
    /// A searcher with empty buffers.
    pub fn new() -> Self {
        Searcher::default()
    }

    /// The K best sequences (by Eq. 1) of the window `states` (frames × passer dim), descending from
    /// the root to `params.layer` (or the bottom). Sorted by cost.
    pub fn search(
        &mut self,
        db: &Database,
        states: &[f64],
        params: &SearchParams,
    ) -> Vec<Candidate> {
        let d = db.passer_dim();
        let r = states.len() / d.max(1);
        if r == 0 || d == 0 {
            return Vec::new();
        }
        self.cache.start(r, d);
        let target = params.layer.unwrap_or(db.bottom()).min(db.bottom());
        let beam = params.beam.max(params.m).max(1);
        self.seqs.clear();
        self.seqs.push(Candidate {
            nodes: vec![0; r],
            cost: 0.0,
            total: 0.0,
            first_frame: 0,
        });
        for l in 1..=target {
            self.children(db, l, states, params);
            let k = if l == target {
                beam
            } else {
                params.beam_mid.max(1)
            };
            let graph = &db.graphs[l].global;
            self.kbest.run(graph, &self.cands, k, false, &mut self.next);
            if self.next.is_empty() {
                self.kbest.run(graph, &self.cands, k, true, &mut self.next);
            }
            std::mem::swap(&mut self.seqs, &mut self.next);
            self.cache.next_layer();
        }
        if target == 0 {
            let cost = (0..r)
                .map(|t| self.cache.cost(db, 0, 0, states, t))
                .sum::<f64>();
            self.seqs[0].cost = cost;
            self.seqs[0].total = cost;
        }
        self.seqs.clone()
    }

    /// Per frame, the pruned children (node, emission cost) in layer `l` of the sequences' nodes,
    /// into `self.cands`.
    fn children(&mut self, db: &Database, l: usize, states: &[f64], p: &SearchParams) {
        let up = &db.tree.layers[l - 1];
        let r = self.seqs[0].nodes.len();
        self.cands.resize(r, Vec::new());
        for (t, set) in self.cands.iter_mut().enumerate() {
            set.clear();
            for s in &self.seqs {
                for child in up.children(s.nodes[t]) {
                    if !set.iter().any(|c| c.0 == child) {
                        let e = self.cache.cost(db, l, child, states, t);
                        set.push((child, e));
                    }
                }
            }
            set.sort_unstable_by(|a, b| a.1.total_cmp(&b.1));
            let best = set.first().map_or(0.0, |c| c.1);
            set.retain(|c| c.1 <= best + p.delta);
            set.truncate(p.max_per_frame.max(1));
        }
    }
}

/// −log P_c(x) shifted by the database's minimum log-normaliser.
pub(crate) fn emission_cost(
    db: &Database,
    c: u32,
    x: &[f64],
    resid: &mut [f64],
    tmp: &mut [f64],
) -> f64 {
    let cl = &db.tree.clusters[c as usize];
    resid
        .iter_mut()
        .zip(x.iter().zip(&cl.passer.mean))
        .for_each(|(r, (a, b))| *r = a - b);
    let m = mahalanobis_sq(&db.emission.chol[c as usize], resid, tmp);
    db.emission.log_norm[c as usize] + 0.5 * m
}

/// K-best list Viterbi on any graph of the layer (global or a clip's).
pub(crate) fn kbest_on(
    graph: &Graph,
    cands: &[Vec<(u32, f64)>],
    k: usize,
    soft: bool,
) -> Vec<Candidate> {
    let mut out = Vec::new();
    KBest::default().run(graph, cands, k, soft, &mut out);
    out
}

/// Buffers of the K-best list Viterbi over per-frame candidate sets: entry lists of at most k paths
/// per (frame, candidate), stored flat at stride k.
#[derive(Debug, Default)]
struct KBest {
    entries: Vec<Entry>,
    counts: Vec<u16>,
    /// First (frame, candidate) slot of each frame.
    offsets: Vec<usize>,
    pool: Vec<Entry>,
    ends: Vec<(f64, usize, usize)>,
}

impl KBest {
    /// The k best sequences through `cands` into `out`, best first; none when a frame has no
    /// candidate or no sequence avoids a missing transition. With `soft`, transitions absent from
    /// the graph cost [`JUMP_COST`] instead of being dropped.
    fn run(
        &mut self,
        graph: &Graph,
        cands: &[Vec<(u32, f64)>],
        k: usize,
        soft: bool,
        out: &mut Vec<Candidate>,
    ) {
        let k = k.clamp(1, usize::from(u16::MAX));
        out.clear();
        if cands.is_empty() || cands.iter().any(Vec::is_empty) {
            return;
        }
        self.offsets.clear();
        let mut slots = 0;
        for c in cands {
            self.offsets.push(slots);
            slots += c.len();
        }
        self.entries.clear();
        self.entries.resize(slots * k, Entry::default());
        self.counts.clear();
        self.counts.resize(slots, 0);
        for (j, c) in cands[0].iter().enumerate() {
            self.entries[j * k] = Entry {
                cost: c.1,
                from: 0,
                rank: 0,
            };
            self.counts[j] = 1;
        }
        for t in 1..cands.len() {
            let (prev_at, at) = (self.offsets[t - 1], self.offsets[t]);
            for (j, &(node, e)) in cands[t].iter().enumerate() {
                self.pool.clear();
                for (i, &(from, _)) in cands[t - 1].iter().enumerate() {
                    let tc = match graph.cost(from, node) {
                        Some(c) => c,
                        None if soft => JUMP_COST,
                        None => continue,
                    };
                    let slot = prev_at + i;
                    let list = &self.entries[slot * k..slot * k + usize::from(self.counts[slot])];
                    self.pool
                        .extend(list.iter().enumerate().map(|(rank, en)| Entry {
                            cost: en.cost + tc + e,
                            from: i as u16,
                            rank: rank as u16,
                        }));
                }
                keep_best(&mut self.pool, k);
                let slot = at + j;
                self.entries[slot * k..slot * k + self.pool.len()].copy_from_slice(&self.pool);
                self.counts[slot] = self.pool.len() as u16;
            }
        }
        self.backtrack(cands, k, out);
    }

    fn backtrack(&mut self, cands: &[Vec<(u32, f64)>], k: usize, out: &mut Vec<Candidate>) {
        let r = cands.len();
        let last_at = self.offsets[r - 1];
        self.ends.clear();
        for j in 0..cands[r - 1].len() {
            let slot = last_at + j;
            for rank in 0..usize::from(self.counts[slot]) {
                self.ends
                    .push((self.entries[slot * k + rank].cost, j, rank));
            }
        }
        self.ends.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        self.ends.truncate(k);
        for &(cost, mut j, mut rank) in &self.ends {
            let mut nodes = vec![0u32; r];
            for t in (0..r).rev() {
                nodes[t] = cands[t][j].0;
                let e = self.entries[(self.offsets[t] + j) * k + rank];
                j = usize::from(e.from);
                rank = usize::from(e.rank);
            }
            out.push(Candidate {
                nodes,
                cost,
                total: cost,
                first_frame: 0,
            });
        }
    }
}

fn keep_best(pool: &mut Vec<Entry>, k: usize) {
    if pool.len() > k {
        pool.select_nth_unstable_by(k - 1, |a, b| a.cost.total_cmp(&b.cost));
        pool.truncate(k);
    }
    pool.sort_unstable_by(|a, b| a.cost.total_cmp(&b.cost));
}

/// Sliding-window search state: the m candidates of the previous window (\[Y13\] §V-B).
#[derive(Debug, Default)]
pub struct SlidingSearch {
    searcher: Searcher,
    prev: Vec<Candidate>,
}

impl SlidingSearch {
    /// A search with no previous window.
    pub fn new() -> Self {
        SlidingSearch::default()
    }

    /// Forgets the previous window.
    pub fn reset(&mut self) {
        self.prev.clear();
    }

    /// The previous window's candidates.
    pub fn previous(&self) -> &[Candidate] {
        &self.prev
    }

    /// Searches the window whose first frame has absolute index `first_frame`, reranks the K best by
    /// Eq. 2 against the previous window, keeps the m best (with their plain Eq. 1 cost for the next
    /// window) and returns them best first.
    pub fn update(
        &mut self,
        db: &Database,
        states: &[f64],
        first_frame: u64,
        p: &SearchParams,
    ) -> &[Candidate] {
        let mut cands = self.searcher.search(db, states, p);
        for c in &mut cands {
            c.first_frame = first_frame;
            c.total = c.cost + p.wc * consistency_penalty(&c.nodes, first_frame, &self.prev);
        }
        cands.sort_by(|a, b| a.total.total_cmp(&b.total));
        cands.truncate(p.m.max(1));
        self.prev = cands;
        &self.prev
    }
}

/// Dense Viterbi over all nodes of one layer: the O(r·N²) search the tree avoids. Used as the speed
/// baseline in the benchmarks and as an exactness oracle in tests.
#[derive(Debug)]
pub struct DenseViterbi {
    layer: usize,
    /// Transition costs −log p, N × N row-major (∞ where there is no edge).
    trans: Vec<f64>,
}

impl DenseViterbi {
    /// Precomputes the dense transition-cost matrix of `layer` (N² memory).
    pub fn new(db: &Database, layer: usize) -> Self {
        let n = db.tree.layers[layer].len();
        let mut trans = vec![f64::INFINITY; n * n];
        let g = &db.graphs[layer].global;
        for m in 0..n as u32 {
            for (to, p) in g.successors(m) {
                trans[m as usize * n + to as usize] = -p.ln();
            }
        }
        DenseViterbi { layer, trans }
    }

    /// The best sequence and its Eq. 1 cost.
    pub fn search(&self, db: &Database, states: &[f64]) -> (Vec<u32>, f64) {
        let d = db.passer_dim();
        let r = states.len() / d.max(1);
        let layer = &db.tree.layers[self.layer];
        let n = layer.len();
        let (mut resid, mut tmp) = (vec![0.0; d], vec![0.0; d]);
        let mut emit = |t: usize, k: usize| {
            emission_cost(
                db,
                layer.cluster[k],
                &states[t * d..(t + 1) * d],
                &mut resid,
                &mut tmp,
            )
        };
        let mut score: Vec<f64> = (0..n).map(|k| emit(0, k)).collect();
        let mut back = vec![0u32; r * n];
        for t in 1..r {
            let mut next = vec![f64::INFINITY; n];
            for (j, nj) in next.iter_mut().enumerate() {
                let (mut best, mut arg) = (f64::INFINITY, 0);
                for (i, s) in score.iter().enumerate() {
                    let c = s + self.trans[i * n + j];
                    if c < best {
                        best = c;
                        arg = i;
                    }
                }
                if best.is_finite() {
                    *nj = best + emit(t, j);
                }
                back[t * n + j] = arg as u32;
            }
            score = next;
        }
        let (mut j, cost) =
            score.iter().enumerate().fold(
                (0, f64::INFINITY),
                |a, (k, &s)| if s < a.1 { (k, s) } else { a },
            );
        let mut nodes = vec![0u32; r];
        for t in (0..r).rev() {
            nodes[t] = j as u32;
            j = back[t * n + j] as usize;
        }
        (nodes, cost)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(nodes: Vec<u32>, cost: f64, first_frame: u64) -> Candidate {
        Candidate {
            nodes,
            cost,
            total: cost,
            first_frame,
        }
    }

    /// Table I of \[Y13\]: window i candidates N1→N2→N2 (3), N1→N2→N3 (5),
    /// N2→N2→N2 (10); the window i+1 candidates get Σ_k Z_{c,k} = 36, 23 and 13.
    #[test]
    fn table_one_of_the_icra_paper() {
        let window_i = [
            cand(vec![1, 2, 2], 3.0, 10),
            cand(vec![1, 2, 3], 5.0, 10),
            cand(vec![2, 2, 2], 10.0, 10),
        ];
        assert_eq!(
            consistency_penalty(&[3, 3, 4], 11, &window_i),
            15.0 + 13.0 + 8.0
        );
        assert_eq!(
            consistency_penalty(&[2, 3, 4], 11, &window_i),
            15.0 + 0.0 + 8.0
        );
        assert_eq!(
            consistency_penalty(&[2, 2, 3], 11, &window_i),
            0.0 + 13.0 + 0.0
        );
        assert_eq!(consistency_penalty(&[3, 3, 4], 11, &window_i), 36.0);
        assert_eq!(consistency_penalty(&[2, 3, 4], 11, &window_i), 23.0);
        assert_eq!(consistency_penalty(&[2, 2, 3], 11, &window_i), 13.0);
        // The weighted term of Eq. 2 with w_c = 0.1 on top of an Eq. 1 cost.
        let z = 4.0 + 0.1 * consistency_penalty(&[2, 2, 3], 11, &window_i);
        assert!((z - 5.3).abs() < 1e-12);
    }

    #[test]
    fn no_previous_window_no_penalty() {
        assert_eq!(consistency_penalty(&[1, 2], 0, &[]), 0.0);
        // Windows that share no frame always agree.
        let prev = [cand(vec![1], 2.0, 0), cand(vec![2], 3.0, 0)];
        assert_eq!(consistency_penalty(&[5], 1, &prev), 0.0);
    }
}
