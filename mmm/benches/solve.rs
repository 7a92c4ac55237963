//! `BoundedLm` per-call time on a synthetic smooth problem the size of a per-frame retargeting or
//! marker-fitting solve: a 50-joint planar chain whose 50 joint tips chase targets (100 residuals ×
//! 50 parameters), joint limits ±0.25 rad, targets from a pose that bends past some limits so
//! that bounds are active at the solution. "cold" starts from zero; "warm" starts from the previous
//! frame's solution, as the per-frame fitting does.
//!
//! `cargo bench -p mmm --bench solve`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mmm::solve::{BoundedLm, Bounds, LeastSquares};

const JOINTS: usize = 50;
const LIMIT_RAD: f64 = 0.25;

/// Planar chain with unit total length; forward kinematics is cached by `residuals` and reused by
/// `jacobian`, which the solver's evaluation order allows.
struct Chain {
    targets: Vec<[f64; 2]>,
    tips: Vec<[f64; 2]>,
}

impl Chain {
    fn forward(q: &[f64], tips: &mut [[f64; 2]]) {
        let l = 1.0 / q.len() as f64;
        let (mut phi, mut p) = (0.0f64, [0.0, 0.0]);
        for (qi, tip) in q.iter().zip(tips.iter_mut()) {
            phi += qi;
            p = [p[0] + l * phi.cos(), p[1] + l * phi.sin()];
            *tip = p;
        }
    }

    /// Targets = tips of `pose` (which may violate the limits).
    fn reaching(pose: &[f64]) -> Self {
        let mut targets = vec![[0.0; 2]; pose.len()];
        Self::forward(pose, &mut targets);
        let tips = targets.clone();
        Self { targets, tips }
    }
}

impl LeastSquares for Chain {
    fn dims(&self) -> (usize, usize) {
        (2 * self.targets.len(), self.targets.len())
    }

    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        Self::forward(x, &mut self.tips);
        for (k, (tip, t)) in self.tips.iter().zip(&self.targets).enumerate() {
            r[2 * k] = tip[0] - t[0];
            r[2 * k + 1] = tip[1] - t[1];
        }
    }

    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
        let n = x.len();
        for k in 0..n {
            for c in 0..=k {
                let base = if c == 0 { [0.0, 0.0] } else { self.tips[c - 1] };
                j[2 * k * n + c] = -(self.tips[k][1] - base[1]);
                j[(2 * k + 1) * n + c] = self.tips[k][0] - base[0];
            }
        }
    }
}

/// A smoothly varying pose: frame t of a "motion" bending up to ±0.3 rad per joint, so that about
/// a third of the joints end on a limit (`robots-and-retargeting.md` §5.4 draws the human pose up
/// to 30 % of the range beyond the limits).
fn pose(t: f64) -> Vec<f64> {
    (0..JOINTS)
        .map(|i| 0.3 * (0.21 * i as f64 + t).sin())
        .collect()
}

fn bench(c: &mut Criterion) {
    let bounds = Bounds::new(vec![-LIMIT_RAD; JOINTS], vec![LIMIT_RAD; JOINTS]).expect("bounds");
    let mut lm = BoundedLm::default();
    let frame_dt = 0.02;
    let mut previous = vec![0.0; JOINTS];
    lm.solve(&mut Chain::reaching(&pose(0.0)), &bounds, &mut previous)
        .expect("solves");
    let mut chain = Chain::reaching(&pose(frame_dt));

    // Once, for the record: what a call does.
    for (name, start) in [("cold", vec![0.0; JOINTS]), ("warm", previous.clone())] {
        let mut x = start;
        let r = lm.solve(&mut chain, &bounds, &mut x).expect("solves");
        eprintln!(
            "{name}: {:?}, {} iterations, {} residual / {} Jacobian evaluations, cost {:.3e}, {} active bounds",
            r.termination,
            r.iterations,
            r.residual_evaluations,
            r.jacobian_evaluations,
            r.cost,
            r.active_bounds
        );
    }

    let mut group = c.benchmark_group("solve/chain_100x50");
    let mut x = vec![0.0; JOINTS];
    group.bench_function("cold", |b| {
        b.iter(|| {
            x.fill(0.0);
            black_box(lm.solve(&mut chain, &bounds, &mut x).expect("solves"))
        })
    });
    group.bench_function("warm", |b| {
        b.iter(|| {
            x.copy_from_slice(&previous);
            black_box(lm.solve(&mut chain, &bounds, &mut x).expect("solves"))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
