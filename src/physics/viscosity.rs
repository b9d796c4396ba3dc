//! Viscous term of Morris, Fox & Zhu (1997), paper eq. (6):
//! `(∇·τ/ρ)_i = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (r_ij·∇W_ij)/(r_ij² + η²) · v_ij`,
//! with `η² = 0.01 h²`.
//!
//! As a pair force: `F_ij = V_i V_j μ̃_ij (r_ij·∇W_ij)/(r_ij² + η²) v_ij`, where
//! `μ̃_ij = μ_i + μ_j` (the paper's arithmetic mean, doubled) or, as an
//! option for interfaces between very different viscosities,
//! `μ̃_ij = 4 μ_i μ_j/(μ_i + μ_j)` (twice the harmonic mean, which keeps the
//! shear stress continuous across the interface). Same-phase pairs give the
//! same value with either choice.

use serde::{Deserialize, Serialize};

/// How the viscosities of two particles are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityMean {
    /// μ_i + μ_j, as in the paper's eq. (6).
    Arithmetic,
    /// 4 μ_i μ_j / (μ_i + μ_j).
    Harmonic,
}

impl ViscosityMean {
    /// Combined viscosity μ̃_ij.
    #[inline(always)]
    pub fn combine(self, mi: f64, mj: f64) -> f64 {
        match self {
            ViscosityMean::Arithmetic => mi + mj,
            ViscosityMean::Harmonic => {
                if mi + mj > 0.0 {
                    4.0 * mi * mj / (mi + mj)
                } else {
                    0.0
                }
            }
        }
    }
}

/// Scalar coefficient s with `F_ij = s · (v_i − v_j)`; `f` is the kernel's
/// F(r) (∇W = F r), `r2` = |r_ij|², `mu` the combined viscosity μ̃_ij.
#[inline(always)]
pub fn pair_coefficient(vi: f64, vj: f64, mu: f64, f: f64, r2: f64, eta2: f64) -> f64 {
    (vi * vj) * mu * f * r2 / (r2 + eta2)
}
