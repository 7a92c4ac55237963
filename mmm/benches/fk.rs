//! FK of the whole MMM reference model (125 nodes, 94 DoFs, 53 markers), FK of just the 53
//! markers (`forward_points`: skips fingers and eyes), and the marker Jacobian.
//!
//! `cargo bench -p mmm --bench fk`
//!
//! On a busy machine wall-clock figures are inflated; `MMM_FK_LOOP=<n>` instead runs n plain FK
//! evaluations, so that `perf stat -e task-clock` on the bench binary gives CPU time per frame.

use criterion::{criterion_group, Criterion};
use mmm::kinematics::{KinematicTree, ModelPose};
use mmm::model::scaled_reference_model;
use nalgebra::DMatrix;
use std::hint::black_box;

/// A small deterministic generator: the benchmark needs varied in-limit poses, not quality randomness.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// 64 random poses within the joint limits.
fn poses(tree: &KinematicTree) -> Vec<(ModelPose, Vec<f64>)> {
    let mut rng = Lcg(7);
    (0..64)
        .map(|_| {
            let q = (0..tree.dof_count())
                .map(|d| {
                    let (lo, hi) = (tree.lower_limits()[d], tree.upper_limits()[d]);
                    lo + (hi - lo) * rng.unit()
                })
                .collect();
            let root = ModelPose::new(
                [rng.unit() * 1000.0, rng.unit() * 1000.0, 900.0],
                [rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() * 6.0],
            );
            (root, q)
        })
        .collect()
}

fn fk(c: &mut Criterion) {
    let tree = scaled_reference_model(1.75, 70.0);
    let samples = poses(&tree);
    let mut ws = tree.workspace();
    let mut i = 0;
    c.bench_function("fk_reference_model_all_nodes_and_53_markers", |b| {
        b.iter(|| {
            let (root, q) = &samples[i % samples.len()];
            i += 1;
            tree.forward(black_box(root), black_box(q), &mut ws);
            black_box(ws.point_world_mm(0))
        })
    });
    c.bench_function("fk_reference_model_53_markers_only", |b| {
        b.iter(|| {
            let (root, q) = &samples[i % samples.len()];
            i += 1;
            tree.forward_points(black_box(root), black_box(q), &mut ws);
            black_box(ws.point_world_mm(0))
        })
    });
    let all: Vec<usize> = (0..tree.point_count()).collect();
    let mut jac = DMatrix::zeros(3 * all.len(), 6 + tree.dof_count());
    c.bench_function("jacobian_53_markers_x_100_columns", |b| {
        b.iter(|| {
            let (root, q) = &samples[i % samples.len()];
            i += 1;
            tree.forward(root, q, &mut ws);
            tree.points_jacobian(root, &ws, &all, &mut jac);
            black_box(jac[(0, 0)])
        })
    });
}

criterion_group!(benches, fk);

fn main() {
    match std::env::var("MMM_FK_LOOP")
        .ok()
        .and_then(|n| n.parse::<usize>().ok())
    {
        Some(n) => plain_loop(n),
        None => {
            benches();
            Criterion::default().configure_from_args().final_summary();
        }
    }
}

fn plain_loop(n: usize) {
    let tree = scaled_reference_model(1.75, 70.0);
    let samples = poses(&tree);
    let mut ws = tree.workspace();
    let mut sum = 0.0;
    for i in 0..n {
        let (root, q) = &samples[i % samples.len()];
        tree.forward(black_box(root), black_box(q), &mut ws);
        sum += ws.point_world_mm(i % tree.point_count()).z;
    }
    println!("{n} FK evaluations (checksum {sum:.3})");
}
