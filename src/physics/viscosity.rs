//! Viscous term of Morris, Fox & Zhu (1997), paper eq. (6):
//! `(∇·τ/ρ)_i = Σ_j m_j (μ_i + μ_j)/(ρ_i ρ_j) · (r_ij·∇W_ij)/(r_ij² + η²) · v_ij`,
//! with `η² = 0.01 h²`.
//!
//! As a pair force: `F_ij = V_i V_j μ̃_ij (r_ij·∇W_ij)/(r_ij² + η²) v_ij`, where
//! μ̃_ij is, by `numerics.viscosity_mean`,
//!
//! * `arithmetic`: `μ_i + μ_j` (the paper's mean, doubled);
//! * `harmonic`: `4 μ_i μ_j/(μ_i + μ_j)` (twice the harmonic mean);
//! * `interface` (the default): harmonic, plus, for a pair of two fluids,
//!   the difference to the arithmetic mean acting on the relative velocity
//!   along the pair's interface normal n̂ only,
//!   `F_ij += V_i V_j (μ̃_a − μ̃_h) (r_ij·∇W_ij)/(r_ij² + η²) (v_ij·n̂) n̂`,
//!   with `n̂ = (n_i − n_j)/|n_i − n_j|` from the unit normals of (9) (i's
//!   towards j's fluid, j's towards i's), so F_ji = −F_ij.
//!
//! Same-phase pairs give the same value with every choice.
//!
//! **Why.** The shear stress is continuous across an interface, so for
//! the tangential velocity a pair straddling it is two resistances in
//! series: the harmonic mean (Hu & Adams 2006). The arithmetic mean gives a
//! gas particle next to a fuel drop 43 times its own viscosity and glues a
//! gas shell one kernel support thick to the drop: the 3D fuel drop at We
//! 10, 8 per d0, made rigid, has an early drag (0.1–0.5 t*) of 1.89 with
//! it, 0.49 with the harmonic mean and 0.84 with `interface` (0.78 with
//! the split pressure, the defaults). The harmonic
//! mean alone lets the gas next to a heavy fluid go unstable: the
//! density-weighted pressure (`pressure.rs`) makes a gas particle's pair
//! force with the liquid respond to the gas's own pressure only, and the
//! first gas layer oscillates along the normal with growing amplitude
//! (flat interface at rest, density ratio 83, σ = 0: velocity × 5·10⁶
//! in 0.3 time units from round-off; arithmetic mean or Colagrossi's form
//! (5): none). The normal relative velocity of the two sides is
//! continuous in the continuum, so a stiff coupling of it is consistent,
//! and it damps exactly that mode: the 2D mode-2 oscillation at ratio 83
//! (30 per d) rings within 2.1 % of the viscous normal mode with the
//! theory's damping (0.163 against 0.163; arithmetic +2.3 %, 0.154;
//! harmonic unstable). It does add drag where the gas is stopped by the
//! drop (the rigid drop's 0.49 → 0.84/0.78; a steady sphere at that Re has
//! 0.63, which an impulsively started one exceeds early on); how much of
//! that is right needs the resolved sphere of `verify::drag`.
//! Measurements: docs/verification.md. Where no interface
//! normal exists (no surface tension) `interface` is the harmonic mean.

use crate::simd::Real;
use serde::{Deserialize, Serialize};

/// How the viscosities of two particles are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityMean {
    /// μ_i + μ_j, as in the paper's eq. (6).
    Arithmetic,
    /// 4 μ_i μ_j / (μ_i + μ_j).
    Harmonic,
    /// Harmonic, except for the relative velocity along the interface
    /// normal of a pair of two fluids, which gets the arithmetic mean (see
    /// the module docs). The default.
    Interface,
}

impl ViscosityMean {
    /// Combined viscosity μ̃_ij.
    #[inline(always)]
    pub fn combine(self, mi: f64, mj: f64) -> f64 {
        match self {
            ViscosityMean::Arithmetic => mi + mj,
            ViscosityMean::Harmonic | ViscosityMean::Interface => {
                if mi + mj > 0.0 {
                    4.0 * mi * mj / (mi + mj)
                } else {
                    0.0
                }
            }
        }
    }

    /// The extra combined viscosity of the interface-normal relative
    /// velocity of a pair of two fluids: arithmetic minus harmonic for
    /// [`ViscosityMean::Interface`], else 0.
    #[inline(always)]
    pub fn normal_excess(self, mi: f64, mj: f64) -> f64 {
        match self {
            ViscosityMean::Interface => {
                ViscosityMean::Arithmetic.combine(mi, mj) - ViscosityMean::Harmonic.combine(mi, mj)
            }
            _ => 0.0,
        }
    }
}

/// Scalar coefficient s with `F_ij = s · (v_i − v_j)`; `f` is the kernel's
/// F(r) (∇W = F r), `r2` = |r_ij|², `mu` the combined viscosity μ̃_ij.
#[inline(always)]
pub fn pair_coefficient(vi: f64, vj: f64, mu: f64, f: f64, r2: f64, eta2: f64) -> f64 {
    pair_coefficient_of(vi, vj, mu, f, r2, eta2)
}

/// [`pair_coefficient`] for one value or eight lanes alike (the same bits
/// value for value): `V_i V_j μ̃ F r² / (r² + η²)`, the one place eq. (6)
/// is written; the wall pairs and the lane loops of
/// [`super::forces`] call it.
#[inline(always)]
pub fn pair_coefficient_of<T: Real>(vi: T, vj: T, mu: T, f: T, r2: T, eta2: T) -> T {
    vi.times(vj)
        .times(mu)
        .times(f)
        .times(r2)
        .over(r2.plus(eta2))
}
