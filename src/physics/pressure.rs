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

use crate::simd::{Real, Unfused};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureForm {
    Colagrossi,
    DensityWeighted,
    Split,
}

/// Scalar coefficient s with `F_ij = s · (x_i − x_j)`, given the kernel's
/// `F(r)` (∇W = F r): `−`[`colagrossi_of`] or `−`[`weighted_of`] of
/// [`weighted_pressure_of`], for the wall pairs (the lane loop of
/// [`super::forces`] calls the same functions on lanes). Evaluated
/// [`Unfused`], as the wall pairs always were, so wall cases keep their
/// bits.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn pair_coefficient(
    form: PressureForm,
    levels: bool,
    vi: f64,
    vj: f64,
    pi: f64,
    pj: f64,
    ri: f64,
    rj: f64,
    f: f64,
) -> f64 {
    let u = Unfused;
    let s = match form {
        PressureForm::Colagrossi => colagrossi_of(u(vi), u(vj), u(pi), u(pj), u(f)),
        PressureForm::DensityWeighted | PressureForm::Split => {
            let pt = weighted_pressure_of(u(pi), u(pj), u(ri), u(rj));
            weighted_form_of(levels, u(vi), u(vj), pt, u(f))
        }
    };
    -s.0
}

/// Eq. (5), Colagrossi & Landrini: `V_i V_j (p_i + p_j) F`, the pair
/// force's coefficient with its sign reversed (`F_ij = −… x_ij`); one
/// value or eight lanes alike.
#[inline(always)]
pub fn colagrossi_of<T: Real>(vi: T, vj: T, pi: T, pj: T, f: T) -> T {
    vi.times(vj).times(pi.plus(pj)).times(f)
}

/// The density-weighted form, `(V_i² + V_j²) p̃_ij F`, the coefficient with
/// its sign reversed, for an inter-particle pressure `pt`
/// ([`weighted_pressure_of`] or [`split_pressure_of`]).
#[inline(always)]
pub fn weighted_of<T: Real>(vi: T, vj: T, pt: T, f: T) -> T {
    vj.times_plus(vj, vi.times(vi)).times(pt).times(f)
}

/// The density-weighted forms across resolution levels, `2 V_i V_j p̃_ij
/// F`. Where two levels meet, particles of different lattice volumes are
/// neighbours, and `V_i² + V_j²` is not the volume factor of (5) (a
/// coarse and a fine particle in 2D: 17 V_f² against 2 · 4 V_f²);
/// `2 V_i V_j` is, with `2 p̃_ij = p_i + p_j` for one fluid at one
/// density. Where two fluids meet, every particle is of the finest level
/// ([`crate::refine::Refiner::fine_margin`]) and the two factors differ by
/// `(V_i − V_j)²`. Why not (5) there: the 2D static drop at density
/// ratio 83 and 20 per diameter, with (5), gives a Laplace jump 14 % low
/// (uniform) and 28 % low (levels); with this form see
/// docs/multi-resolution.md.
#[inline(always)]
pub fn weighted_levels_of<T: Real>(vi: T, vj: T, pt: T, f: T) -> T {
    vi.times(vj).times(pt.plus(pt)).times(f)
}

/// [`weighted_levels_of`] with resolution levels, else [`weighted_of`].
#[inline(always)]
pub fn weighted_form_of<T: Real>(levels: bool, vi: T, vj: T, pt: T, f: T) -> T {
    if levels {
        weighted_levels_of(vi, vj, pt, f)
    } else {
        weighted_of(vi, vj, pt, f)
    }
}

/// `p̃_ij = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j)` (Hu & Adams 2006).
#[inline(always)]
pub fn weighted_pressure_of<T: Real>(pi: T, pj: T, ri: T, rj: T) -> T {
    rj.times_plus(pi, ri.times(pj)).over(ri.plus(rj))
}

/// The split form's `p̃_ij` of a pair of two fluids: the smooth pressures
/// `P_i`, `P_j` density-weighted, the fluctuations shared,
/// `(ρ_j P_i + ρ_i P_j)/(ρ_i + ρ_j) + ((p_i − P_i) + (p_j − P_j))/2`.
#[inline(always)]
pub fn split_pressure_of<T: Real>(pi: T, pj: T, own_i: T, own_j: T, ri: T, rj: T) -> T {
    let fluct = pi.lit(0.5).times(pi.minus(own_i).plus(pj.minus(own_j)));
    weighted_pressure_of(own_i, own_j, ri, rj).plus(fluct)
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
    own_pressure_pass_with(p, nl, model, crate::simd::Impl::chosen());
}

/// [`own_pressure_pass`] with a given lane implementation (all give the
/// same bits; tests compare them).
pub fn own_pressure_pass_with<const D: usize>(
    p: &mut crate::particles::Particles<D>,
    nl: &crate::neighbors::NeighborList,
    model: &super::Model,
    lanes: crate::simd::Impl,
) {
    use crate::particles::FLUID;
    use rayon::prelude::*;
    let n = p.n_owned;
    let k = model.kernel;
    let mut own = std::mem::take(&mut p.p_own);
    own.clear();
    own.extend_from_slice(&p.p);
    let (x, vol, pr, phase, kind) = (&p.x, &p.vol, &p.p, &p.phase, &p.kind);
    let tag = crate::particles::fluid_tags(kind, phase);
    // the lane loop reads without bounds checks (see simd.rs)
    nl.check_bounds(x.len());
    for len in [vol.len(), pr.len(), tag.len()] {
        assert_eq!(len, x.len(), "particle arrays of one length");
    }
    assert!(
        lanes.available(),
        "lane implementation {} on this CPU",
        lanes.name()
    );
    let arrays = OwnArrays {
        x,
        vol,
        pr,
        tag: &tag,
    };
    own[..n]
        .par_iter_mut()
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, out)| {
            if kind[i] != FLUID || nl.is_pure(i) {
                return;
            }
            let w0 = vol[i] * k.w(0.0);
            // SAFETY: the CPU has the lanes' instructions and every list
            // entry indexes the particle arrays (both checked above)
            let (s, c) = unsafe { own_sums_with(lanes, &k, &arrays, i, w0 * pr[i], w0, nl.of(i)) };
            *out = s / c;
        });
    p.p_own = own;
}

/// What [`own_sums`] reads of all particles; `tag` from
/// [`crate::particles::fluid_tags`].
struct OwnArrays<'a, const D: usize> {
    x: &'a [[f64; D]],
    vol: &'a [f64],
    pr: &'a [f64],
    tag: &'a [i32],
}

/// `s0 + Σ V_j W_ij p_j` and `c0 + Σ V_j W_ij` over the fluid neighbours
/// of i's phase in `list`, eight entries at a time (see [`crate::simd`]):
/// the kernel in the lanes, the sums term by term in list order.
///
/// # Safety
/// Every entry of `list` must index the arrays of `a` (all of one
/// length): the gathers read them without bounds checks.
#[inline(always)]
unsafe fn own_sums<V: crate::simd::Lanes, const D: usize>(
    cpu: crate::simd::Cpu<V>,
    k: &crate::kernel::Kernel,
    a: &OwnArrays<'_, D>,
    i: usize,
    s0: f64,
    c0: f64,
    list: &[u32],
) -> (f64, f64) {
    let xi = a.x[i];
    let ti = a.tag[i];
    let (xb, volb, prb, tagb) = (
        a.x.as_ptr() as *const f64,
        a.vol.as_ptr(),
        a.pr.as_ptr(),
        a.tag.as_ptr(),
    );
    let zero = cpu.splat(0.0);
    let inv_h = cpu.splat(k.inv_h());
    let (mut s, mut c) = (s0, c0);
    // SAFETY (each gather below): the entries of `list` index the
    // arrays (this function's contract)
    crate::for_blocks!(cpu, list, i as u32, |idx, valid| {
        let same = V::idx_eq(unsafe { V::gather_i32(tagb, idx) }, ti) & valid;
        if same != 0 {
            let mut r2 = zero;
            for q in 0..D {
                let ic = V::idx_scale(idx, D as i32, q as i32);
                let d = cpu.splat(xi[q]).sub(unsafe { V::gather_at(xb, ic) });
                r2 = r2.add(d.mul(d));
            }
            let inside = same & r2.lt(cpu.splat(k.support2));
            if inside != 0 {
                let w = unsafe { V::gather_at(volb, idx) }.mul(k.w_q(r2.sqrt().mul(inv_h)));
                let wp = w.mul(unsafe { V::gather_at(prb, idx) });
                // summed one by one in list order, as the scalar loop
                // did (the same bits)
                let (wa, pa) = (w.to_array(), wp.to_array());
                let mut m = inside;
                while m != 0 {
                    let l = m.trailing_zeros() as usize;
                    s += pa[l];
                    c += wa[l];
                    m &= m - 1;
                }
            }
        }
    });
    (s, c)
}

crate::lane_dispatch!(unsafe fn own_sums_with[const D: usize](
    k: &crate::kernel::Kernel,
    a: &OwnArrays<'_, D>,
    i: usize,
    s0: f64,
    c0: f64,
    list: &[u32],
) -> (f64, f64) = own_sums[D]);
