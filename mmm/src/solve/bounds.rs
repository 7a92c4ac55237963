//! The box lo ≤ x ≤ hi and the optional quadratic prior of [`super::BoundedLm`].

use super::SolveError;

/// Per-parameter bounds lo ≤ x ≤ hi, checked once at construction so that per-frame solves need not.
///
/// Infinite bounds are allowed (`f64::NEG_INFINITY` / `f64::INFINITY` for a free side); `lo == hi`
/// locks a parameter at that value.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Bounds {
    /// Bounds from lower and upper limits of equal length.
    ///
    /// Errors: different lengths; NaN; `lo > hi`; `lo = +∞` or `hi = −∞` (no finite value fits).
    pub fn new(lo: Vec<f64>, hi: Vec<f64>) -> Result<Self, SolveError> {
        if lo.len() != hi.len() {
            return Err(SolveError::DimensionMismatch {
                what: "upper bounds",
                expected: lo.len(),
                found: hi.len(),
            });
        }
        for (index, (&l, &h)) in lo.iter().zip(&hi).enumerate() {
            check_pair(index, l, h)?;
        }
        Ok(Self { lo, hi })
    }

    /// `n` parameters without bounds.
    pub fn unbounded(n: usize) -> Self {
        Self {
            lo: vec![f64::NEG_INFINITY; n],
            hi: vec![f64::INFINITY; n],
        }
    }

    /// Changes the bounds of parameter `index`.
    pub fn set(&mut self, index: usize, lo: f64, hi: f64) -> Result<(), SolveError> {
        if index >= self.lo.len() {
            return Err(SolveError::DimensionMismatch {
                what: "bounds (index out of range)",
                expected: self.lo.len(),
                found: index + 1,
            });
        }
        check_pair(index, lo, hi)?;
        self.lo[index] = lo;
        self.hi[index] = hi;
        Ok(())
    }

    /// Locks parameter `index` at `value` (lo = hi = value).
    pub fn lock(&mut self, index: usize, value: f64) -> Result<(), SolveError> {
        self.set(index, value, value)
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.lo.len()
    }

    /// Whether there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.lo.is_empty()
    }

    /// Lower bounds.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// Upper bounds.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// Projects `x` onto the box in place.
    pub fn project(&self, x: &mut [f64]) {
        for ((xi, &l), &h) in x.iter_mut().zip(&self.lo).zip(&self.hi) {
            *xi = xi.clamp(l, h);
        }
    }

    /// Whether parameter `index` is locked (lo = hi).
    pub fn is_locked(&self, index: usize) -> bool {
        self.lo.get(index) == self.hi.get(index)
    }
}

fn check_pair(index: usize, lo: f64, hi: f64) -> Result<(), SolveError> {
    // `!(lo <= hi)` also catches NaN on either side.
    let ok = lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY;
    if ok {
        Ok(())
    } else {
        Err(SolveError::InvalidBounds { index, lo, hi })
    }
}

/// Weights of a [`Prior`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PriorWeights<'a> {
    /// One weight w for every parameter.
    Uniform(f64),
    /// One weight per parameter (e.g. different for root translation in mm and joint angles in rad).
    PerParameter(&'a [f64]),
}

/// A quadratic pull towards `center`: adds ½·Σ wᵢ (xᵢ − centerᵢ)² to the cost. With the previous
/// frame's solution as centre this penalises joint velocity (temporal smoothness); it also makes
/// parameters that the residuals do not see well-determined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior<'a> {
    /// The point the prior pulls towards (length n).
    pub center: &'a [f64],
    /// The weights w (≥ 0, finite).
    pub weights: PriorWeights<'a>,
}

impl<'a> Prior<'a> {
    /// ½·w·‖x − center‖².
    pub fn uniform(center: &'a [f64], weight: f64) -> Self {
        Self {
            center,
            weights: PriorWeights::Uniform(weight),
        }
    }

    /// ½·Σ wᵢ (xᵢ − centerᵢ)².
    pub fn per_parameter(center: &'a [f64], weights: &'a [f64]) -> Self {
        Self {
            center,
            weights: PriorWeights::PerParameter(weights),
        }
    }

    /// Weight of parameter `i` (callers have validated the lengths).
    pub(crate) fn weight(&self, i: usize) -> f64 {
        match self.weights {
            PriorWeights::Uniform(w) => w,
            PriorWeights::PerParameter(w) => w[i],
        }
    }

    /// Checks lengths and values against `n` parameters.
    pub(crate) fn validate(&self, n: usize) -> Result<(), SolveError> {
        if self.center.len() != n {
            return Err(SolveError::DimensionMismatch {
                what: "prior center",
                expected: n,
                found: self.center.len(),
            });
        }
        if let PriorWeights::PerParameter(w) = self.weights {
            if w.len() != n {
                return Err(SolveError::DimensionMismatch {
                    what: "prior weights",
                    expected: n,
                    found: w.len(),
                });
            }
        }
        self.validate_values(n)
    }

    fn validate_values(&self, n: usize) -> Result<(), SolveError> {
        for i in 0..n {
            let c = self.center[i];
            if !c.is_finite() {
                return Err(SolveError::InvalidPrior {
                    what: "center",
                    index: i,
                    value: c,
                });
            }
            let w = self.weight(i);
            if !(w.is_finite() && w >= 0.0) {
                return Err(SolveError::InvalidPrior {
                    what: "weight",
                    index: i,
                    value: w,
                });
            }
        }
        Ok(())
    }
}
