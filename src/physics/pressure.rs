//! Pressure gradient of Colagrossi & Landrini (2003), paper eq. (5):
//! `−(∇p/ρ)_i = −(1/ρ_i) Σ_j (m_j/ρ_j)(p_i + p_j) ∇W_ij`.
//!
//! Written as a pair force `F_ij = −V_i V_j (p_i + p_j) ∇W_ij` (so that
//! `m_i a_i = Σ_j F_ij`), the coefficient is symmetric in i and j and the
//! direction antisymmetric: total momentum is conserved to round-off.

/// Scalar coefficient s with `F_ij = s · (x_i − x_j)`, given `F(r)` of the kernel.
#[inline(always)]
pub fn pair_coefficient(vi: f64, vj: f64, pi: f64, pj: f64, f: f64) -> f64 {
    -(vi * vj) * (pi + pj) * f
}
