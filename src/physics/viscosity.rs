//! Viscous term of Morris, Fox & Zhu (1997), paper eq. (6):
//! `(∇·τ/ρ)_i = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (r_ij·∇W_ij)/(r_ij² + η²) · v_ij`,
//! with `η² = 0.01 h²`.
//!
//! As a pair force: `F_ij = V_i V_j μ̃_ij (r_ij·∇W_ij)/(r_ij² + η²) v_ij`, where
//! `μ̃_ij = μ_i + μ_j` (the paper's arithmetic mean, doubled; the default)
//! or `μ̃_ij = 4 μ_i μ_j/(μ_i + μ_j)` (twice the harmonic mean). Same-phase
//! pairs give the same value with either choice.
//!
//! **Which mean across an interface (issue 18, open).** The shear stress
//! is continuous across an interface, so a pair straddling it is two
//! resistances in series, `r/2 (1/μ_i + 1/μ_j)`: the harmonic mean (Hu &
//! Adams 2006). The arithmetic mean gives a gas particle next to a fuel
//! drop 43 times its own viscosity and glues a gas shell one kernel support
//! thick to the drop. Measured on the 3D fuel drop at We 10, 8 per d0, made
//! rigid (`fluid.rigid`) so that only the aerodynamics differ: early drag
//! (0.1–0.5 t*) 1.89 arithmetic, 0.49 harmonic (a steady sphere at Re 375:
//! 0.63); this is what doubles the 3D drop's drag. The harmonic mean is
//! not the default yet because, with the CSF force at density ratio 83, it
//! lets the interface go unstable: the 2D mode-2 oscillation at 20 per
//! diameter (μ_l = 0.01) gains kinetic energy 250-fold in two time units
//! and its period fit fails (30 per d: 1.81 against 0.916), where the
//! arithmetic mean gives +1.8 % (docs/verification.md).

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
