//! Projected Levenberg–Marquardt with active-set freezing (`robots-and-retargeting.md` §5.3, method D).
//!
//! One iteration at an accepted point x with gradient g = Jᵀr + W(x − c) and Gauss–Newton Hessian
//! H = JᵀJ + W:
//! 1. freeze every locked parameter and every parameter on a bound whose gradient points outward;
//! 2. solve (H_FF + λ·D_FF) δ_F = −g_F on the free set F by Cholesky;
//! 3. if x + δ leaves the box, pin the parameters that leave it at the bound they cross and solve
//!    again for the others (repeat until the step stays inside), giving the step s;
//! 4. accept when the true cost decrease is positive and agrees in sign with the quadratic model's
//!    prediction for s, updating λ by Nielsen's rule; otherwise raise λ and retry.
//!
//! Freezing is what makes this work where plain projection stalls: without it, a parameter pressed
//! against its limit keeps pulling the free step towards an infeasible direction that projection then
//! cuts off, and the iteration crawls (`robots-and-retargeting.md` §5.4: 197 vs 31 evaluations).

use super::dense::norm2;
use super::step::{is_frozen, Workspace};
use super::{Bounds, LeastSquares, Prior, SolveError};

/// Tolerances and damping of [`BoundedLm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Cap on trial steps (linear solves) per call.
    pub max_iterations: usize,
    /// Stop when the ∞-norm of the projected gradient x − P(x − g) falls to this (absolute, in units
    /// of cost per parameter unit). This is the KKT test for the box.
    pub gtol: f64,
    /// Stop when a step satisfies ‖s‖ ≤ xtol·(‖x‖ + xtol).
    pub xtol: f64,
    /// Stop when an accepted step lowers the cost by no more than ftol·cost.
    pub ftol: f64,
    /// Initial damping τ: λ₀ = τ with Marquardt scaling, τ·max diag(JᵀJ) without.
    pub initial_damping: f64,
    /// Damp with D = diag(JᵀJ) (running maximum over the solve) instead of the identity, which
    /// makes the step invariant to the units of each parameter (mm vs rad).
    pub marquardt_scaling: bool,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            gtol: 1e-10,
            xtol: 1e-10,
            ftol: 1e-10,
            initial_damping: 1e-3,
            marquardt_scaling: true,
        }
    }
}

impl LmOptions {
    fn validate(&self) -> Result<(), SolveError> {
        let checks = [
            ("gtol", self.gtol, self.gtol >= 0.0),
            ("xtol", self.xtol, self.xtol >= 0.0),
            ("ftol", self.ftol, self.ftol >= 0.0),
            (
                "initial_damping",
                self.initial_damping,
                self.initial_damping > 0.0,
            ),
        ];
        for (name, value, ok) in checks {
            if !(ok && value.is_finite()) {
                return Err(SolveError::InvalidOption { name, value });
            }
        }
        Ok(())
    }
}

/// Why a solve stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Termination {
    /// The projected gradient is below `gtol`: a KKT point of the box-constrained problem.
    ProjectedGradient,
    /// The step became smaller than `xtol` relative to x.
    StepSize,
    /// An accepted step reduced the cost by less than `ftol` relative.
    CostDecrease,
    /// `max_iterations` trial steps were taken.
    MaxIterations,
    /// The damping grew without bound and no step was accepted (no descent is possible in floating
    /// point; usually x is a minimum that the tolerances were too tight to recognise).
    NoProgress,
    /// The last trial points had non-finite residuals and the damping could not find a finite one
    /// (x is the last point with finite residuals, typically next to the region where they fail).
    NonFiniteResiduals,
    /// The Jacobian at an accepted point was not finite; x is that point.
    NonFiniteJacobian,
}

impl Termination {
    /// Whether the reason is one of the convergence tests (projected gradient, step size, cost
    /// decrease) rather than a limit or a failure.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Termination::ProjectedGradient | Termination::StepSize | Termination::CostDecrease
        )
    }
}

/// Outcome of [`BoundedLm::solve`]; `x` holds the final point.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Report {
    /// Why the solve stopped.
    pub termination: Termination,
    /// Trial steps taken (linear solves, accepted or not).
    pub iterations: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Residual evaluations, including the start point.
    pub residual_evaluations: usize,
    /// Jacobian evaluations, including the start point.
    pub jacobian_evaluations: usize,
    /// Cost at the (projected) start point: ½‖r‖² + prior.
    pub initial_cost: f64,
    /// Cost at the final point: ½‖r‖² + prior.
    pub cost: f64,
    /// ½‖r‖² at the final point, without the prior.
    pub residual_cost: f64,
    /// ∞-norm of the projected gradient at the final point.
    pub projected_gradient: f64,
    /// Parameters (not locked) on a bound with the gradient pushing outward: the active constraints.
    pub active_bounds: usize,
    /// Parameters with lo = hi.
    pub locked: usize,
}

/// Damping and counters of one solve.
#[derive(Debug, Clone, Copy)]
struct State {
    cost: f64,
    lambda: f64,
    nu: f64,
    /// λ is kept in [lambda_min, lambda_max] relative to the problem's curvature scale.
    lambda_min: f64,
    lambda_max: f64,
    iterations: usize,
    accepted: usize,
    residual_evals: usize,
    jacobian_evals: usize,
    last_trial_non_finite: bool,
}

/// Result of one trial step.
enum Trial {
    Accepted {
        rho: f64,
        decrease: f64,
        old_cost: f64,
    },
    Rejected,
    Finished(Termination),
}

/// Box-constrained Levenberg–Marquardt with its workspace. Create one per thread (or per problem
/// size) and call [`solve`](Self::solve) frame after frame, passing the previous frame's solution as
/// the start: after the first call of a given size no allocation happens.
///
/// ```
/// use mmm::solve::{Bounds, BoundedLm, LeastSquares, LmOptions, Prior, Termination};
///
/// /// Rosenbrock as least squares: r = (1 − x₀, 10 (x₁ − x₀²)).
/// struct Rosenbrock;
/// impl LeastSquares for Rosenbrock {
///     fn dims(&self) -> (usize, usize) { (2, 2) }
///     fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
///         r[0] = 1.0 - x[0];
///         r[1] = 10.0 * (x[1] - x[0] * x[0]);
///     }
///     fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
///         j.copy_from_slice(&[-1.0, 0.0, -20.0 * x[0], 10.0]);
///     }
/// }
///
/// // x₀ ≤ 0.5 cuts off the minimum (1, 1); the bounded minimum is (0.5, 0.25).
/// let bounds = Bounds::new(vec![-2.0, -2.0], vec![0.5, 2.0])?;
/// let mut lm = BoundedLm::new(LmOptions::default())?;
/// let mut x = [-1.2, 1.0];
/// let report = lm.solve(&mut Rosenbrock, &bounds, &mut x)?;
/// assert!(report.termination.converged());
/// assert_eq!(x[0], 0.5);
/// assert!((x[1] - 0.25).abs() < 1e-9);
///
/// // Next frame: stay close to the previous solution (temporal smoothness).
/// let previous = x;
/// let report = lm.solve_with_prior(&mut Rosenbrock, &bounds, &Prior::uniform(&previous, 0.1), &mut x)?;
/// assert!(report.iterations <= 2);
/// # Ok::<(), mmm::solve::SolveError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct BoundedLm {
    options: LmOptions,
    ws: Workspace,
}

impl BoundedLm {
    /// A solver with the given options (checked here: tolerances ≥ 0, damping > 0, all finite).
    pub fn new(options: LmOptions) -> Result<Self, SolveError> {
        options.validate()?;
        Ok(Self {
            options,
            ws: Workspace::default(),
        })
    }

    /// The options in use.
    pub fn options(&self) -> &LmOptions {
        &self.options
    }

    /// Minimises ½‖r(x)‖² over the box, starting from `x` (projected onto the box first) and leaving
    /// the final point in `x`.
    ///
    /// Errors (nothing is evaluated after them, `x` may have been projected): `x` or `bounds` not of
    /// length n, non-finite start values, residuals or Jacobian not finite at the start point, a
    /// workspace too large to allocate.
    pub fn solve<P: LeastSquares + ?Sized>(
        &mut self,
        problem: &mut P,
        bounds: &Bounds,
        x: &mut [f64],
    ) -> Result<Report, SolveError> {
        self.run(problem, bounds, None, x)
    }

    /// As [`solve`](Self::solve), minimising ½‖r(x)‖² + ½Σwᵢ(xᵢ − cᵢ)² with the given [`Prior`].
    pub fn solve_with_prior<P: LeastSquares + ?Sized>(
        &mut self,
        problem: &mut P,
        bounds: &Bounds,
        prior: &Prior<'_>,
        x: &mut [f64],
    ) -> Result<Report, SolveError> {
        self.run(problem, bounds, Some(prior), x)
    }

    fn run<P: LeastSquares + ?Sized>(
        &mut self,
        problem: &mut P,
        bounds: &Bounds,
        prior: Option<&Prior<'_>>,
        x: &mut [f64],
    ) -> Result<Report, SolveError> {
        let (m, n) = problem.dims();
        validate_inputs(n, bounds, prior, x)?;
        self.ws.prepare(m, n)?;
        bounds.project(x);
        let c = Constraints { bounds, prior };
        let mut state = self.start(problem, c, x)?;
        let initial_cost = state.cost;
        let termination = self.iterate(problem, c, x, &mut state);
        Ok(self.report(c, x, &state, initial_cost, termination))
    }

    /// Evaluates r and J at the start point and initialises H, g, D and λ.
    fn start<P: LeastSquares + ?Sized>(
        &mut self,
        problem: &mut P,
        c: Constraints<'_>,
        x: &[f64],
    ) -> Result<State, SolveError> {
        let ws = &mut self.ws;
        ws.jac.fill(0.0);
        problem.residuals_and_jacobian(x, &mut ws.r, &mut ws.jac);
        check_start_finite(&ws.r, &ws.jac, ws.n)?;
        ws.linearise(x, c.bounds, c.prior);
        let scale = ws.init_damping(self.options.marquardt_scaling);
        Ok(State {
            cost: objective(&ws.r, x, c.prior),
            lambda: self.options.initial_damping * scale,
            nu: 2.0,
            lambda_min: 1e-16 * scale,
            lambda_max: 1e32 * scale,
            iterations: 0,
            accepted: 0,
            residual_evals: 1,
            jacobian_evals: 1,
            last_trial_non_finite: false,
        })
    }

    fn iterate<P: LeastSquares + ?Sized>(
        &mut self,
        problem: &mut P,
        c: Constraints<'_>,
        x: &mut [f64],
        state: &mut State,
    ) -> Termination {
        loop {
            if projected_gradient_norm(x, &self.ws.grad, c.bounds) <= self.options.gtol {
                return Termination::ProjectedGradient;
            }
            if state.iterations >= self.options.max_iterations {
                return self.failure_or(state, Termination::MaxIterations);
            }
            state.iterations += 1;
            match self.trial(problem, c, x, state) {
                Trial::Finished(t) => return t,
                Trial::Rejected => {
                    if !raise_damping(state) {
                        return self.failure_or(state, Termination::NoProgress);
                    }
                }
                Trial::Accepted {
                    rho,
                    decrease,
                    old_cost,
                } => {
                    if let Some(t) = self.accept(problem, c, x, state, rho) {
                        return t;
                    }
                    if decrease <= self.options.ftol * old_cost {
                        return Termination::CostDecrease;
                    }
                }
            }
        }
    }

    /// A stop caused by running out of damping or iterations is reported as non-finite residuals
    /// when that is what kept the steps from being accepted.
    fn failure_or(&self, state: &State, otherwise: Termination) -> Termination {
        if state.last_trial_non_finite {
            Termination::NonFiniteResiduals
        } else {
            otherwise
        }
    }

    /// Computes the projected damped step, evaluates it and decides acceptance.
    fn trial<P: LeastSquares + ?Sized>(
        &mut self,
        problem: &mut P,
        c: Constraints<'_>,
        x: &[f64],
        state: &mut State,
    ) -> Trial {
        let ws = &mut self.ws;
        if !ws.bounded_step(x, c.bounds, state.lambda) {
            return Trial::Rejected;
        }
        if norm2(&ws.step) <= self.options.xtol * (norm2(x) + self.options.xtol) {
            return Trial::Finished(if state.last_trial_non_finite {
                Termination::NonFiniteResiduals
            } else {
                Termination::StepSize
            });
        }
        let predicted = ws.predicted_decrease();
        problem.residuals(&ws.x_trial, &mut ws.r_trial);
        state.residual_evals += 1;
        let decrease = cost_decrease(&ws.r, &ws.r_trial, x, &ws.x_trial, c.prior);
        state.last_trial_non_finite = !decrease.is_finite();
        // `decrease > 0` is false for NaN, so a non-finite trial is simply rejected.
        if !(decrease > 0.0 && predicted > 0.0) {
            return Trial::Rejected;
        }
        Trial::Accepted {
            rho: decrease / predicted,
            decrease,
            old_cost: state.cost,
        }
    }

    /// Moves to the trial point, re-evaluates the Jacobian and lowers λ (Nielsen's rule).
    fn accept<P: LeastSquares + ?Sized>(
        &mut self,
        problem: &mut P,
        c: Constraints<'_>,
        x: &mut [f64],
        state: &mut State,
        rho: f64,
    ) -> Option<Termination> {
        let ws = &mut self.ws;
        x.copy_from_slice(&ws.x_trial);
        std::mem::swap(&mut ws.r, &mut ws.r_trial);
        state.cost = objective(&ws.r, x, c.prior);
        state.accepted += 1;
        ws.jac.fill(0.0);
        problem.jacobian(x, &mut ws.jac);
        state.jacobian_evals += 1;
        if ws.jac.iter().any(|v| !v.is_finite()) {
            // No gradient is known here: make the report say so rather than show the old one.
            ws.grad.fill(f64::NAN);
            return Some(Termination::NonFiniteJacobian);
        }
        ws.linearise(x, c.bounds, c.prior);
        if self.options.marquardt_scaling {
            ws.update_damping();
        }
        let t = 2.0 * rho - 1.0;
        state.lambda = (state.lambda * (1.0 / 3.0f64).max(1.0 - t * t * t)).max(state.lambda_min);
        state.nu = 2.0;
        None
    }

    fn report(
        &self,
        c: Constraints<'_>,
        x: &[f64],
        state: &State,
        initial_cost: f64,
        termination: Termination,
    ) -> Report {
        let ws = &self.ws;
        let (active_bounds, locked) = count_active(x, &ws.grad, c.bounds);
        let residual_cost = 0.5 * ws.r.iter().map(|v| v * v).sum::<f64>();
        Report {
            termination,
            iterations: state.iterations,
            accepted_steps: state.accepted,
            residual_evaluations: state.residual_evals,
            jacobian_evaluations: state.jacobian_evals,
            initial_cost,
            cost: objective(&ws.r, x, c.prior),
            residual_cost,
            projected_gradient: projected_gradient_norm(x, &ws.grad, c.bounds),
            active_bounds,
            locked,
        }
    }

    /// Capacity of the workspace buffers, to check that repeated solves do not grow them.
    #[cfg(test)]
    fn capacities(&self) -> Vec<usize> {
        self.ws.capacities()
    }
}

/// What a solve minimises over: the box, and the prior when there is one.
#[derive(Clone, Copy)]
struct Constraints<'a> {
    bounds: &'a Bounds,
    prior: Option<&'a Prior<'a>>,
}

fn validate_inputs(
    n: usize,
    bounds: &Bounds,
    prior: Option<&Prior<'_>>,
    x: &[f64],
) -> Result<(), SolveError> {
    let mismatch = |what, found| SolveError::DimensionMismatch {
        what,
        expected: n,
        found,
    };
    if x.len() != n {
        return Err(mismatch("x", x.len()));
    }
    if bounds.len() != n {
        return Err(mismatch("bounds", bounds.len()));
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SolveError::NonFiniteStart { index, value });
    }
    prior.map_or(Ok(()), |p| p.validate(n))
}

fn check_start_finite(r: &[f64], jac: &[f64], n: usize) -> Result<(), SolveError> {
    if let Some((index, &value)) = r.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SolveError::NonFiniteResiduals { index, value });
    }
    if let Some((k, &value)) = jac.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SolveError::NonFiniteJacobian {
            row: k / n.max(1),
            col: k % n.max(1),
            value,
        });
    }
    Ok(())
}

/// ½‖r‖² + ½Σwᵢ(xᵢ − cᵢ)².
fn objective(r: &[f64], x: &[f64], prior: Option<&Prior<'_>>) -> f64 {
    let mut c = 0.5 * r.iter().map(|v| v * v).sum::<f64>();
    if let Some(p) = prior {
        for (i, (&xi, &ci)) in x.iter().zip(p.center).enumerate() {
            c += 0.5 * p.weight(i) * (xi - ci) * (xi - ci);
        }
    }
    c
}

/// cost(x) − cost(x_trial), summed term by term as ½(rᵢ − r′ᵢ)(rᵢ + r′ᵢ). Subtracting the two costs
/// instead would lose every decrease below eps·cost, which near the minimum is all of them; termwise,
/// residuals the step does not change cancel exactly, so the acceptance test stays meaningful down
/// to a much smaller gradient.
fn cost_decrease(
    r: &[f64],
    r_trial: &[f64],
    x: &[f64],
    x_trial: &[f64],
    prior: Option<&Prior<'_>>,
) -> f64 {
    let mut d: f64 = r
        .iter()
        .zip(r_trial)
        .map(|(a, b)| 0.5 * (a - b) * (a + b))
        .sum();
    if let Some(p) = prior {
        for (i, ((&a, &b), &c)) in x.iter().zip(x_trial).zip(p.center).enumerate() {
            d += 0.5 * p.weight(i) * (a - b) * (a + b - 2.0 * c);
        }
    }
    d
}

/// Doubles the growth factor each consecutive rejection (Nielsen); false once λ is beyond use.
fn raise_damping(state: &mut State) -> bool {
    state.lambda *= state.nu;
    state.nu *= 2.0;
    state.lambda.is_finite() && state.lambda <= state.lambda_max
}

/// ‖x − P(x − g)‖∞: zero exactly at KKT points of the box-constrained problem.
fn projected_gradient_norm(x: &[f64], g: &[f64], bounds: &Bounds) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..x.len() {
        let d = (x[i] - (x[i] - g[i]).clamp(bounds.lo()[i], bounds.hi()[i])).abs();
        // `f64::max` would drop a NaN; an unknown gradient must never look small.
        if d.is_nan() {
            return f64::INFINITY;
        }
        worst = worst.max(d);
    }
    worst
}

/// (active bounds, locked parameters) at x.
fn count_active(x: &[f64], g: &[f64], bounds: &Bounds) -> (usize, usize) {
    let (mut active, mut locked) = (0, 0);
    for i in 0..x.len() {
        let (lo, hi) = (bounds.lo()[i], bounds.hi()[i]);
        if lo == hi {
            locked += 1;
        } else if is_frozen(x[i], g[i], lo, hi) {
            active += 1;
        }
    }
    (active, locked)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// r = A x − b with a fixed 3 × 2 A.
    struct Linear {
        b: [f64; 3],
    }

    impl LeastSquares for Linear {
        fn dims(&self) -> (usize, usize) {
            (3, 2)
        }
        fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
            r[0] = x[0] + x[1] - self.b[0];
            r[1] = x[0] - x[1] - self.b[1];
            r[2] = 2.0 * x[1] - self.b[2];
        }
        fn jacobian(&mut self, _x: &[f64], j: &mut [f64]) {
            j.copy_from_slice(&[1.0, 1.0, 1.0, -1.0, 0.0, 2.0]);
        }
    }

    #[test]
    fn repeated_solves_reuse_the_workspace() {
        let mut lm = BoundedLm::default();
        let bounds = Bounds::new(vec![-1.0, -1.0], vec![1.0, 0.5]).expect("valid bounds");
        let mut x = [0.0, 0.0];
        lm.solve(&mut Linear { b: [3.0, 1.0, 2.0] }, &bounds, &mut x)
            .expect("solves");
        let caps = lm.capacities();
        for k in 0..20 {
            let b = [3.0 - 0.1 * k as f64, 1.0, 2.0];
            lm.solve(&mut Linear { b }, &bounds, &mut x)
                .expect("solves");
            assert_eq!(lm.capacities(), caps);
        }
    }

    #[test]
    fn predicted_decrease_is_exact_for_linear_residuals() {
        // For linear r the quadratic model is exact, so the prediction for the bounded step must
        // equal the true decrease, with and without pinned parameters.
        let mut problem = Linear { b: [3.0, 1.0, 2.0] };
        for bounds in [
            Bounds::unbounded(2),
            Bounds::new(vec![-1.0, -1.0], vec![0.4, 0.1]).expect("valid"),
        ] {
            let mut lm = BoundedLm::default();
            let x = [0.3, -0.2];
            lm.ws.prepare(3, 2).expect("small");
            let state = lm
                .start(
                    &mut problem,
                    Constraints {
                        bounds: &bounds,
                        prior: None,
                    },
                    &x,
                )
                .expect("finite");
            assert!(lm.ws.bounded_step(&x, &bounds, 0.5));
            let predicted = lm.ws.predicted_decrease();
            let (xt, mut r) = (lm.ws.x_trial.clone(), [0.0; 3]);
            problem.residuals(&xt, &mut r);
            let actual = state.cost - objective(&r, &xt, None);
            assert!(
                (predicted - actual).abs() < 1e-12,
                "{predicted} vs {actual}"
            );
        }
    }

    #[test]
    fn frozen_means_outward_gradient_on_a_bound() {
        assert!(is_frozen(0.0, 1.0, 0.0, 1.0));
        assert!(!is_frozen(0.0, -1.0, 0.0, 1.0));
        assert!(is_frozen(1.0, -1.0, 0.0, 1.0));
        assert!(!is_frozen(0.5, 1.0, 0.0, 1.0));
        assert!(is_frozen(0.5, 0.0, 0.5, 0.5));
    }
}
