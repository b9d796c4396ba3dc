//! The pressure gradient, as a pair force `F_ij = s (x_i − x_j)` with `m_i
//! a_i = Σ_j F_ij`. Both forms are symmetric in i and j, so total momentum
//! is conserved to round-off.
//!
//! * **Colagrossi & Landrini (2003)**, the paper's eq. (5):
//!   `−(∇p/ρ)_i = −(1/ρ_i) Σ_j (m_j/ρ_j)(p_i + p_j) ∇W_ij`, i.e.
//!   `F_ij = −V_i V_j (p_i + p_j) ∇W_ij`.
//! * **Density-weighted** (Hu & Adams 2006; Adami et al. 2013), the default:
//!   `F_ij = −(V_i² + V_j²) p̃_ij ∇W_ij` with the inter-particle pressure
//!   `p̃_ij = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j)`. For equal densities and
//!   volumes it *is* (5). Across a large density jump the pressure seen
//!   at the interface is dominated by the heavy side, which removes most of
//!   the spurious currents: 2D static drop, density ratio 83, 20 per
//!   diameter: capillary number of the spurious velocity 1.1e-1 with (5),
//!   5.2e-3 with this form.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureForm {
    Colagrossi,
    DensityWeighted,
}

/// Scalar coefficient s with `F_ij = s · (x_i − x_j)`, given the kernel's
/// `F(r)` (∇W = F r).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn pair_coefficient(
    form: PressureForm,
    vi: f64,
    vj: f64,
    pi: f64,
    pj: f64,
    ri: f64,
    rj: f64,
    f: f64,
) -> f64 {
    match form {
        PressureForm::Colagrossi => -(vi * vj) * (pi + pj) * f,
        PressureForm::DensityWeighted => {
            let pt = (rj * pi + ri * pj) / (ri + rj);
            -(vi * vi + vj * vj) * pt * f
        }
    }
}
