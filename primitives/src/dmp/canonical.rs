//! The canonical system τ·ż = −α_z·z in closed form.

/// α_z such that the phase has fallen to `final_phase` at the end of the duration: −ln(z_end).
pub fn phase_constant(final_phase: f64) -> f64 {
    -final_phase.ln()
}

/// The phase at `t_s` of a primitive of `duration_s`: exp(−α_z·t/τ), 1 at the start.
pub fn phase(t_s: f64, alpha_z: f64, duration_s: f64) -> f64 {
    (-alpha_z * t_s / duration_s).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phase_falls_from_one_to_the_final_phase() {
        let alpha = phase_constant(0.01);
        assert!((alpha - 4.605_170_185_988_091).abs() < 1e-12);
        assert_eq!(phase(0.0, alpha, 2.0), 1.0);
        assert!((phase(2.0, alpha, 2.0) - 0.01).abs() < 1e-15);
    }
}
