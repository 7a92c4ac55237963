//! Node transition graphs (\[Y09\] §III-C, Eq. 6): per layer, one global graph over all clips and
//! one graph per clip, both from counts of consecutive frames **within** a clip.
//!
//! Probabilities are p_mn = t_mn / Σ_l t_ml (row-stochastic, Eq. 6), not the "/ samples in the origin
//! node" wording of \[Y13\], which leaves rows of clip-final nodes summing to less than one. Counts
//! are stored (exact integers) and probabilities derived.

/// A sparse transition graph of one layer: CSR rows of `(to, count)`, targets sorted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Graph {
    /// Row `m` spans `row_ptr[m]..row_ptr[m+1]`.
    pub row_ptr: Vec<u32>,
    /// Target node of each edge (index in the layer), sorted within a row.
    pub to: Vec<u32>,
    /// Number of observed frame-to-frame transitions along each edge.
    pub count: Vec<u32>,
    /// Σ counts of each row (0 for a node without successors).
    pub row_total: Vec<u32>,
    /// −ln p of each edge (derived from the counts; the search adds these, so they are computed once).
    pub cost: Vec<f64>,
}

impl Graph {
    /// Builds from `(from, to, count)` triples sorted by (from, to) with distinct pairs.
    pub fn from_sorted(nodes: usize, edges: &[(u32, u32, u32)]) -> Graph {
        let mut row_ptr = vec![0u32; nodes + 1];
        let mut row_total = vec![0u32; nodes];
        for &(f, _, c) in edges {
            row_ptr[f as usize + 1] += 1;
            row_total[f as usize] += c;
        }
        for m in 0..nodes {
            row_ptr[m + 1] += row_ptr[m];
        }
        Graph::from_parts(
            row_ptr,
            edges.iter().map(|e| e.1).collect(),
            edges.iter().map(|e| e.2).collect(),
            row_total,
        )
    }

    /// A graph from its CSR arrays (already validated), deriving the edge costs.
    pub(crate) fn from_parts(
        row_ptr: Vec<u32>,
        to: Vec<u32>,
        count: Vec<u32>,
        row_total: Vec<u32>,
    ) -> Graph {
        let mut cost = Vec::with_capacity(to.len());
        for m in 0..row_total.len() {
            let total = f64::from(row_total[m].max(1)).ln();
            for &c in &count[row_ptr[m] as usize..row_ptr[m + 1] as usize] {
                cost.push(total - f64::from(c).ln());
            }
        }
        Graph {
            row_ptr,
            to,
            count,
            row_total,
            cost,
        }
    }

    /// Transition cost −ln p(m → n), `None` when there is no edge.
    pub fn cost(&self, m: u32, n: u32) -> Option<f64> {
        let row = self.row(m)?;
        let k = self.to[row.clone()].binary_search(&n).ok()?;
        self.cost.get(row.start + k).copied()
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.row_total.len()
    }

    /// Number of edges.
    pub fn edges(&self) -> usize {
        self.to.len()
    }

    /// Transition probability m → n (0 when there is no edge).
    pub fn prob(&self, m: u32, n: u32) -> f64 {
        let Some(row) = self.row(m) else { return 0.0 };
        match self.to[row.clone()].binary_search(&n) {
            Ok(k) => f64::from(self.count[row.start + k]) / f64::from(self.row_total[m as usize]),
            Err(_) => 0.0,
        }
    }

    /// Successors of `m` with their probabilities.
    pub fn successors(&self, m: u32) -> impl Iterator<Item = (u32, f64)> + '_ {
        let row = self.row(m).unwrap_or(0..0);
        let total = self.row_total.get(m as usize).copied().unwrap_or(0).max(1);
        row.map(move |k| (self.to[k], f64::from(self.count[k]) / f64::from(total)))
    }

    fn row(&self, m: u32) -> Option<std::ops::Range<usize>> {
        let m = m as usize;
        (m < self.nodes()).then(|| self.row_ptr[m] as usize..self.row_ptr[m + 1] as usize)
    }
}

/// Transition counts of one clip in one layer: `(from, to, count)` sorted, distinct pairs.
pub type ClipEdges = Vec<(u32, u32, u32)>;

/// Transition graphs of one layer.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LayerGraphs {
    /// The transitions of all clips together.
    pub global: Graph,
    /// One edge list per clip, in clip order.
    pub clips: Vec<ClipEdges>,
}

/// Counts transitions of node assignments `node_of` (one per frame) for clips given as frame
/// ranges. Self-transitions dominate, so runs are counted directly and only node changes sorted.
pub fn layer_graphs(
    nodes: usize,
    node_of: &[u32],
    clips: &[std::ops::Range<usize>],
) -> LayerGraphs {
    let mut self_count = vec![0u32; nodes];
    let mut changes: Vec<u64> = Vec::new();
    let mut per_clip = Vec::with_capacity(clips.len());
    let mut pairs = Vec::new();
    for r in clips {
        per_clip.push(clip_edges(&node_of[r.clone()], &mut pairs));
        for w in node_of[r.clone()].windows(2) {
            if w[0] == w[1] {
                self_count[w[0] as usize] += 1;
            } else {
                changes.push((u64::from(w[0]) << 32) | u64::from(w[1]));
            }
        }
    }
    changes.sort_unstable();
    let mut edges: Vec<(u32, u32, u32)> = Vec::with_capacity(changes.len() + nodes);
    let mut k = 0;
    for m in 0..nodes as u32 {
        let row_start = edges.len();
        if self_count[m as usize] > 0 {
            edges.push((m, m, self_count[m as usize]));
        }
        while k < changes.len() && (changes[k] >> 32) as u32 == m {
            let to = changes[k] as u32;
            let start = k;
            while k < changes.len() && changes[k] == changes[start] {
                k += 1;
            }
            edges.push((m, to, (k - start) as u32));
        }
        edges[row_start..].sort_unstable_by_key(|e| e.1);
    }
    LayerGraphs {
        global: Graph::from_sorted(nodes, &edges),
        clips: per_clip,
    }
}

/// The edge list of one clip, `pairs` being a reused buffer (a clip is short, the build makes one
/// list per clip and layer).
fn clip_edges(nodes: &[u32], pairs: &mut Vec<(u32, u32)>) -> ClipEdges {
    pairs.clear();
    pairs.extend(nodes.windows(2).map(|w| (w[0], w[1])));
    pairs.sort_unstable();
    let distinct = 1 + pairs.windows(2).filter(|w| w[0] != w[1]).count();
    let mut out: ClipEdges = Vec::with_capacity(distinct.min(pairs.len()));
    for &(f, t) in pairs.iter() {
        match out.last_mut() {
            Some(last) if last.0 == f && last.1 == t => last.2 += 1,
            _ => out.push((f, t, 1)),
        }
    }
    out
}

/// The graph of one clip as a [`Graph`] over all `nodes` of the layer.
pub fn clip_graph(nodes: usize, edges: &ClipEdges) -> Graph {
    Graph::from_sorted(nodes, edges)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_within_clips_only() {
        // Two clips: [0 0 1 1] and [1 2 2]; the boundary 1 → 1 between them must not count.
        let node_of = [0, 0, 1, 1, 1, 2, 2];
        let g = layer_graphs(3, &node_of, &[0..4, 4..7]);
        assert_eq!(g.global.prob(0, 0), 0.5);
        assert_eq!(g.global.prob(0, 1), 0.5);
        // Node 1: 1→1 once (clip 1), 1→2 once (clip 2).
        assert_eq!(g.global.prob(1, 1), 0.5);
        assert_eq!(g.global.prob(1, 2), 0.5);
        assert_eq!(g.global.prob(2, 2), 1.0);
        assert_eq!(g.global.prob(2, 0), 0.0);
        for m in 0..3 {
            let s: f64 = g.global.successors(m).map(|e| e.1).sum();
            assert!((s - 1.0).abs() < 1e-12);
        }
        assert_eq!(g.clips[0], vec![(0, 0, 1), (0, 1, 1), (1, 1, 1)]);
        assert_eq!(g.clips[1], vec![(1, 2, 1), (2, 2, 1)]);
        assert_eq!(clip_graph(3, &g.clips[1]).prob(1, 2), 1.0);
    }
}
