//! The functions of the original database paper (\[Y09\] §IV-B): motion recognition by the
//! generation probability of each clip graph, state estimation, and prediction of the next nodes.

use crate::db::Database;
use crate::error::Result;
use crate::graph::clip_graph;
use crate::search::{emission_cost, kbest_on, SearchParams, Searcher};
use crate::state::{self, RootFrames};
use mmm::MotionFile;

/// Passer states (frames × passer dim) of an observed motion file, encoded as the database was.
pub fn passer_states(db: &Database, observed: &MotionFile) -> Result<Vec<f64>> {
    let passer = state::motion(observed, &db.meta.passer, "observed")?;
    let track = state::track(&passer, &db.meta.passer_labels)?;
    let root = observed.motion(&db.meta.receiver).and_then(RootFrames::of);
    Ok(state::encode_track(
        &track,
        root.as_ref(),
        db.meta.params.velocity_weight_s,
    ))
}

/// How well one clip's transition graph explains an observation.
#[derive(Debug, Clone, PartialEq)]
pub struct Recognition {
    /// Clip index and name.
    pub clip: usize,
    /// Name of the clip (see [`crate::ClipInfo::name`]).
    pub name: String,
    /// Natural log of the generation probability (Eq. 7–8 summed over the best sequences).
    pub log_prob: f64,
}

/// Sequences summed to approximate the generation probability (the DP returns them best first).
const TOP_SEQUENCES: usize = 5;

/// Ranks the clips by the probability that their graph in `layer` generates `states` (\[Y09\] Eq. 7
/// with the posterior of Eq. 8, prior uniform over the nodes the clip visits), best first.
pub fn recognize(db: &Database, states: &[f64], layer: usize) -> Vec<Recognition> {
    let layer = layer.min(db.bottom());
    let d = db.passer_dim();
    let r = states.len() / d.max(1);
    let n = db.tree.layers[layer].len();
    let mut out = Vec::with_capacity(db.clips.len());
    for (c, clip) in db.clips.iter().enumerate() {
        let edges = &db.graphs[layer].clips[c];
        let mut nodes: Vec<u32> = edges.iter().flat_map(|e| [e.0, e.1]).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let cands: Vec<Vec<(u32, f64)>> = (0..r)
            .map(|t| posterior_costs(db, layer, &nodes, &states[t * d..(t + 1) * d]))
            .collect();
        let graph = clip_graph(n, edges);
        let seqs = kbest_on(&graph, &cands, TOP_SEQUENCES, false);
        let log_prob = log_sum_exp(seqs.iter().map(|s| -s.cost));
        out.push(Recognition {
            clip: c,
            name: clip.name.clone(),
            log_prob,
        });
    }
    out.sort_by(|a, b| b.log_prob.total_cmp(&a.log_prob));
    out
}

/// −log P_s(k | x) for the nodes `nodes` (Eq. 8 with a uniform prior over them).
fn posterior_costs(db: &Database, layer: usize, nodes: &[u32], x: &[f64]) -> Vec<(u32, f64)> {
    let d = x.len();
    let (mut resid, mut tmp) = (vec![0.0; d], vec![0.0; d]);
    let raw: Vec<(u32, f64)> = nodes
        .iter()
        .map(|&k| {
            let c = db.tree.layers[layer].cluster[k as usize];
            (k, emission_cost(db, c, x, &mut resid, &mut tmp))
        })
        .collect();
    let norm = log_sum_exp(raw.iter().map(|e| -e.1));
    raw.into_iter().map(|(k, e)| (k, e + norm)).collect()
}

fn log_sum_exp(v: impl Iterator<Item = f64> + Clone) -> f64 {
    let max = v.clone().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return f64::NEG_INFINITY;
    }
    max + v.map(|x| (x - max).exp()).sum::<f64>().ln()
}

/// The estimated current node: last node of the most likely sequence in the global graph of
/// `layer`, with the sequence's Eq. 1 cost.
pub fn estimate_state(db: &Database, states: &[f64], layer: usize) -> Option<(u32, f64)> {
    let p = SearchParams {
        layer: Some(layer),
        ..SearchParams::default()
    };
    let best = Searcher::new().search(db, states, &p).into_iter().next()?;
    Some((*best.nodes.last()?, best.cost))
}

/// Probability of being in each node `steps` transitions after `node` in the global graph of
/// `layer`, most likely first (entries below 1e-9 dropped).
pub fn predict(db: &Database, layer: usize, node: u32, steps: usize) -> Vec<(u32, f64)> {
    let layer = layer.min(db.bottom());
    let g = &db.graphs[layer].global;
    let mut dist = vec![(node, 1.0)];
    for _ in 0..steps {
        let mut next: Vec<(u32, f64)> = Vec::new();
        for &(m, p) in &dist {
            for (to, q) in g.successors(m) {
                match next.iter_mut().find(|e| e.0 == to) {
                    Some(e) => e.1 += p * q,
                    None => next.push((to, p * q)),
                }
            }
        }
        next.retain(|e| e.1 > 1e-9);
        dist = next;
    }
    dist.sort_by(|a, b| b.1.total_cmp(&a.1));
    dist
}
