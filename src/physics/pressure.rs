//! The pressure gradient, as a pair force `F_ij = s (x_i − x_j)` with `m_i
//! a_i = Σ_j F_ij`. Every form is symmetric in i and j, so total momentum
//! is conserved to round-off.
//!
//! * **Colagrossi & Landrini (2003)**, the paper's eq. (5):
//!   `−(∇p/ρ)_i = −(1/ρ_i) Σ_j (m_j/ρ_j)(p_i + p_j) ∇W_ij`, i.e.
//!   `F_ij = −V_i V_j (p_i + p_j) ∇W_ij`.
//! * **Density-weighted** (Hu & Adams 2006; Adami et al. 2013):
//!   `F_ij = −(V_i² + V_j²) p̃_ij ∇W_ij` with the inter-particle pressure
//!   `p̃_ij = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j)`. For equal densities and
//!   volumes it *is* (5). Across a large density jump the pressure seen
//!   at the interface is dominated by the light side, so the light fluid
//!   does not feel the heavy one's Laplace pressure: 2D static drop,
//!   density ratio 83, 20 per diameter: capillary number of the spurious
//!   velocity 1.1e-1 with (5), 5.2e-3 with this form.
//! * **Split** (the default): the same, except that for a pair of two
//!   fluids the density weighting applies to the smooth pressures only,
//!   `P_i`, the Shepard mean over i's own fluid in its support
//!   ([`own_pressure_pass`]), and each particle's fluctuation about it is
//!   shared as in (5):
//!   `p̃_ij = (ρ_j P_i + ρ_i P_j)/(ρ_i + ρ_j) + ((p_i − P_i) + (p_j − P_j))/2`.
//!   At rest (each side's pressure uniform) it is the density-weighted
//!   form. **Why:** with the density weighting a gas particle's pair force
//!   with the liquid depends on the gas's pressure alone, so the pair
//!   stiffness is not symmetric, and the first gas layers of an interface
//!   oscillate along the normal with growing amplitude. Flat liquid layer
//!   at rest in gas, density ratio 83, velocity noise 1e-6, one time unit
//!   (`verify::cases::flat_interface_at_rest`): kinetic energy ×6.5e9
//!   (arithmetic viscosity mean), ×5.1e10 (harmonic); with this form ×0.023
//!   and ×0.10. Measurements: docs/verification.md.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureForm {
    Colagrossi,
    DensityWeighted,
    Split,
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
        PressureForm::DensityWeighted | PressureForm::Split => {
            let pt = (rj * pi + ri * pj) / (ri + rj);
            -(vi * vi + vj * vj) * pt * f
        }
    }
}

/// The Shepard mean pressure of each fluid particle's own fluid in its
/// support, `P_i = Σ_{j∈φ_i} V_j W_ij p_j / Σ_{j∈φ_i} V_j W_ij` (i
/// included), for the particles next to another fluid (`Particles::p_own`;
/// the others keep their own pressure). The halo's pressures must be fresh.
pub fn own_pressure_pass<const D: usize>(
    p: &mut crate::particles::Particles<D>,
    nl: &crate::neighbors::NeighborList,
    model: &super::Model,
) {
    use crate::particles::FLUID;
    use rayon::prelude::*;
    let n = p.n_owned;
    let k = model.kernel;
    let mut own = std::mem::take(&mut p.p_own);
    own.clear();
    own.extend_from_slice(&p.p);
    let (x, vol, pr, phase, kind) = (&p.x, &p.vol, &p.p, &p.phase, &p.kind);
    own[..n]
        .par_iter_mut()
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, out)| {
            if kind[i] != FLUID || nl.is_pure(i) {
                return;
            }
            let w0 = vol[i] * k.w(0.0);
            let (mut s, mut c) = (w0 * pr[i], w0);
            for &j in nl.of(i) {
                let j = j as usize;
                if kind[j] != FLUID || phase[j] != phase[i] {
                    continue;
                }
                let d: [f64; D] = std::array::from_fn(|a| x[i][a] - x[j][a]);
                let r2 = crate::vector::norm2(&d);
                if r2 >= k.support2 {
                    continue;
                }
                let w = vol[j] * k.w(r2.sqrt());
                s += w * pr[j];
                c += w;
            }
            *out = s / c;
        });
    p.p_own = own;
}
