//! Density by summation, paper eq. (4): `ρ_i = m_i Σ_j W_ij`.
//!
//! This is the number-density form of Hu & Adams (2006): the particle volume
//! is `V_i = 1 / Σ_j W_ij` and `ρ_i = m_i / V_i`, so a density jump of 1:100
//! across an interface is represented sharply (no smearing of mass into the
//! light phase). The sum includes the particle itself. Pressure follows from
//! the fluid's Tait law (7) in the same pass. Wall particles count in the
//! sum like fluid ones (a complete support at the wall); their own values
//! come from [`super::wall_pass`].
//!
//! With resolution levels, and in 3D with more than one fluid, the density
//! is by default advanced by the continuity equation ([`continuity_pass`],
//! after the sum, which still writes the sub-list), with more than one
//! fluid in the gas only (`"continuity-gas"`: the other fluids keep the
//! sum; see [`DensityForm::ContinuityGas`] for why in 3D);
//! by summation (`numerics.density = "summation"`)
//! it is `Σ_j W(r_ij, h_i) V0_j/V0_i` with the particle's own h, divided
//! by the lattice bias at its h/dx (see [`super::levels`]).
//!
//! The pass also writes the sub-list of the neighbour list's entries that
//! lie within the kernel support now (`near`), for the passes after it.

use super::Model;
use crate::kernel::Kernel;
use crate::neighbors::{ChunkWriter, LIST_CHUNK, NeighborList};
use crate::particles::{FLUID, Particles, WALL_TAG};
use crate::simd::Lanes;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub fn density_pass<const D: usize>(
    p: &mut Particles<D>,
    nl: &NeighborList,
    near: &mut NeighborList,
    model: &Model,
) {
    density_pass_with(p, nl, near, model, crate::simd::Impl::chosen());
}

/// [`density_pass`] with a given lane implementation (both give the same
/// bits; tests compare them).
pub fn density_pass_with<const D: usize>(
    p: &mut Particles<D>,
    nl: &NeighborList,
    near: &mut NeighborList,
    model: &Model,
    lanes: crate::simd::Impl,
) {
    let n = p.n_owned;
    let w0 = model.kernel.w(0.0);
    let k = model.kernel;
    let lv = &model.levels;
    let lev: Vec<i32> = if lv.multi() {
        p.level.iter().map(|&l| l as i32).collect()
    } else {
        Vec::new()
    };
    let (level, hs) = (&p.level, &p.hs);
    let lctx = LevelCtx { lv, lev: &lev, hs };
    let x = &p.x;
    let m = &p.m;
    let phase = &p.phase;
    let kind = &p.kind;
    let (rho, rest) = (&mut p.rho[..n], (&mut p.vol[..n], &mut p.p[..n]));
    let (vol, pres) = rest;
    let chunks = rho
        .par_chunks_mut(LIST_CHUNK)
        .zip(vol.par_chunks_mut(LIST_CHUNK))
        .zip(pres.par_chunks_mut(LIST_CHUNK));
    // the lane loops read x[j] unchecked: every list entry indexes the
    // particle arrays (checked once per rebuild, see NeighborList::check)
    nl.check_bounds(x.len());
    assert!(
        lanes.available(),
        "lane implementation {} on this CPU",
        lanes.name()
    );
    nl.par_filter(near, chunks, |first, src, dst, ((rho, vol), pres)| {
        assert_eq!(
            src.len(),
            rho.len(),
            "a neighbour list for every owned particle"
        );
        for c in 0..src.len() {
            let i = first + c;
            let list = src.of(c);
            // SAFETY: the CPU has the lanes' instructions (asserted above) and
            // every index is in bounds (check_bounds above)
            let s = unsafe {
                if lv.multi() {
                    let bias = lv.lattice_bias(level[i], hs[i]);
                    let s = lv.pair(hs[i], hs[i]).w(0.0)
                        + kernel_sum_levels_with(
                            lanes,
                            &lctx,
                            (level[i], hs[i]),
                            &x[i],
                            x,
                            list,
                            dst,
                        );
                    s / bias
                } else {
                    w0 + kernel_sum_with(lanes, &k, &x[i], x, list, dst)
                }
            };
            if kind[i] != FLUID {
                // wall particles keep their lattice volume; their pressure
                // comes from the wall pass
                continue;
            }
            if model.continued(phase[i]) {
                // the density is advanced by continuity_pass; with the
                // partition form its number-density volume until then
                vol[c] = if model.partition {
                    1.0 / s
                } else {
                    m[i] / rho[c]
                };
            } else {
                vol[c] = 1.0 / s;
                rho[c] = m[i] * s;
            }
            pres[c] = model.eos[phase[i] as usize].pressure(rho[c]) + model.p_background;
        }
    });
}

/// The partition form of (4) for the summed fluids next to a continued one
/// (`numerics.interface_density = "partition"`): a summed particle i with a
/// neighbour of a continued fluid takes
///
/// `1/V_i = Σ_{j summed} W_ij / (1 − Σ_{j continued} V_j W_ij)`,
///
/// the count of its own kind of particles over the part of the support the
/// continued fluid leaves, with `V_j = 1/Σ_k W_jk` the continued
/// particle's number-density volume (written by [`density_pass`] in this
/// form; the halo refreshed). Then the continued particles' volumes go back
/// to `m/ρ`. On one lattice it is (4); but a continued gas that crowds
/// against a drop (its density does not see its arrangement) no longer
/// counts as the drop's compression. The denominator is kept above
/// `W(0) V_i⁰ / 2`. Not the default: it hardly moves the 3D fuel drop at 8
/// and 16 per d0, and a rim particle nearly surrounded by gas can reach
/// 1.19 ρ_l (`docs/results/3d-fuel-we10-convergence`, stop 35).
pub fn partition_pass<const D: usize>(p: &mut Particles<D>, near: &NeighborList, model: &Model) {
    let n = p.n_owned;
    let k = model.kernel;
    let w0 = k.w(0.0);
    let (x, m, phase, kind, vol) = (&p.x, &p.m, &p.phase, &p.kind, &p.vol);
    // (particle, its new Σ W): the summed particles next to a continued one
    let out: Vec<(usize, f64)> = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .filter_map(|i| {
            if kind[i] != FLUID || model.continued(phase[i]) || near.is_pure(i) {
                return None;
            }
            let (mut own, mut other, mut any) = (w0, 0.0, false);
            for &j in near.of(i) {
                let j = j as usize;
                let w = k.w(crate::vector::norm2(&crate::vector::sub(&x[i], &x[j])).sqrt());
                if kind[j] == FLUID && model.continued(phase[j]) {
                    other += vol[j] * w;
                    any = true;
                } else {
                    own += w;
                }
            }
            if !any {
                return None;
            }
            let v0 = m[i] / model.eos[phase[i] as usize].rho0;
            Some((i, own / (1.0 - other).max(0.5 * w0 * v0)))
        })
        .collect();
    for (i, s) in out {
        p.vol[i] = 1.0 / s;
        p.rho[i] = p.m[i] * s;
        p.p[i] = model.eos[p.phase[i] as usize].pressure(p.rho[i]) + model.p_background;
    }
    // the continued particles' volumes back to m/ρ
    for i in 0..n {
        if p.kind[i] == FLUID && model.continued(p.phase[i]) {
            p.vol[i] = p.m[i] / p.rho[i];
        }
    }
}

/// Σ_j W_ij over `list` (eight entries at a time, see [`crate::simd`]),
/// writing the entries within the support to `dst`.
///
/// # Safety
/// Every entry of `list` must index `x`: the gathers read it without
/// bounds checks.
#[inline(always)]
unsafe fn kernel_sum<V: Lanes, const D: usize>(
    cpu: crate::simd::Cpu<V>,
    k: &Kernel,
    xi: &[f64; D],
    x: &[[f64; D]],
    list: &[u32],
    dst: &mut ChunkWriter<'_>,
) -> f64 {
    let base = x.as_ptr() as *const f64;
    dst.begin(list.len());
    let mut acc = cpu.splat(0.0);
    // a short last block reads entry 0 in the lanes past the end
    // (masked out)
    let fill = list.first().copied().unwrap_or(0);
    // SAFETY (each gather below): the entries of `list` index the
    // arrays (this function's contract)
    crate::for_blocks!(cpu, list, fill, |idx, valid| {
        let r2 = unsafe { crate::simd::distances2(cpu, xi, base, idx) };
        let (w, within) = k.w_lanes(r2);
        acc = acc.add(w.keep(valid));
        let k = V::compress(idx, within & valid, dst.room());
        dst.advance(k);
    });
    dst.end();
    acc.sum()
}

crate::lane_dispatch!(unsafe fn kernel_sum_with[const D: usize](
    k: &Kernel,
    xi: &[f64; D],
    x: &[[f64; D]],
    list: &[u32],
    dst: &mut ChunkWriter<'_>,
) -> f64 = kernel_sum[D]);

/// [`kernel_sum`] across resolution levels: `Σ_j W(r_ij, h_ij) V0_j/V0_i`
/// with the mean smoothing length `h_ij = h (s_i + s_j)/2` (see
/// [`super::levels`]).
///
/// # Safety
/// As [`kernel_sum`]; `lev` and `hs` hold every particle's level and h
/// factor.
#[inline(always)]
unsafe fn kernel_sum_levels<V: Lanes, const D: usize>(
    cpu: crate::simd::Cpu<V>,
    ctx: &LevelCtx<'_>,
    (li, si): (u8, f64),
    xi: &[f64; D],
    x: &[[f64; D]],
    list: &[u32],
    dst: &mut ChunkWriter<'_>,
) -> f64 {
    let base = x.as_ptr() as *const f64;
    let (lv, lev, hs) = (ctx.lv, ctx.lev, ctx.hs);
    let ratio = lv.ratio[li as usize].as_ptr();
    let own = lv.lanes::<V, D>(cpu.splat(si));
    dst.begin(list.len());
    let mut acc = cpu.splat(0.0);
    let fill = list.first().copied().unwrap_or(0);
    // SAFETY (each gather below): the entries of `list` index the
    // arrays (this function's contract)
    crate::for_blocks!(cpu, list, fill, |idx, valid| {
        let r2 = unsafe { crate::simd::distances2(cpu, xi, base, idx) };
        let lj = unsafe { V::gather_i32(lev.as_ptr(), idx) };
        let s = cpu
            .splat(si)
            .add(unsafe { V::gather_at(hs.as_ptr(), idx) })
            .mul(cpu.splat(0.5));
        // the pair's support decides the list; W is the particle's own
        let (inv_h, _, _) = lv.lanes::<V, D>(s);
        let within = r2.sqrt().mul(inv_h).lt(cpu.splat(2.0));
        let (w, _) = Kernel::w_lanes_each(r2, own.0, own.1);
        acc = acc.add(w.mul(unsafe { V::gather_at(ratio, lj) }).keep(valid));
        let k = V::compress(idx, within & valid, dst.room());
        dst.advance(k);
    });
    dst.end();
    acc.sum()
}

/// What the sums across levels read of all particles: the levels, each
/// particle's level (as i32, for gathering) and h factor.
struct LevelCtx<'a> {
    lv: &'a super::levels::Levels,
    lev: &'a [i32],
    hs: &'a [f64],
}

crate::lane_dispatch!(unsafe fn kernel_sum_levels_with[const D: usize](
    ctx: &LevelCtx<'_>,
    li_si: (u8, f64),
    xi: &[f64; D],
    x: &[[f64; D]],
    list: &[u32],
    dst: &mut ChunkWriter<'_>,
) -> f64 = kernel_sum_levels[D]);

/// The summed fluids' density next to a continued fluid
/// (`numerics.interface_density`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InterfaceDensity {
    /// (4) over every neighbour.
    #[default]
    Number,
    /// [`partition_pass`].
    Partition,
}

/// How the density is found (`numerics.density`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensityForm {
    /// Eq. (4), from the particles' positions each step.
    Summation,
    /// The continuity equation with δ-SPH diffusion ([`continuity_pass`]).
    Continuity,
    /// The continuity equation in the gas (`initial.fluid`), the only fluid
    /// that changes level, and eq. (4) in every other fluid, which stays
    /// inside the finest level ([`Continuity::summed`]). The default with
    /// levels and, in 3D, with more than one fluid: the summed gas density
    /// next to a deforming drop lowered the gas pressure on its lee side
    /// and doubled its early drag at 8 per d0 (2.32 against 1.27; 16 per
    /// d0 by summation 1.24; docs/results/3d-fuel-we10-ablation).
    ContinuityGas,
}

impl DensityForm {
    /// Whether any fluid's density follows the continuity equation.
    pub fn continuity(self) -> bool {
        self != DensityForm::Summation
    }
}

/// The continuity density's settings (`model.continuity`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Continuity {
    /// δ of the δ-SPH diffusion term.
    pub delta: f64,
    /// The phases whose density is summed by (4) instead (those of
    /// [`DensityForm::ContinuityGas`]'s liquids).
    ///
    /// Why: in 3D the continuity density does not hold a drop in a gas
    /// stream (its volume +24 % by 0.54 t* at 8 per d0): the liquid's
    /// divergence samples the gas's slip along the interface. A liquid
    /// never changes level, so (4) there is the uniform run's density,
    /// and the continuity equation is kept where splits and merges happen.
    pub summed: [bool; crate::particles::MAX_PHASES],
    /// `numerics.interface_diffusion`: the diffusion term within a support
    /// of another fluid too, corrected ([`corrected_diffusion`]).
    pub interface_corrected: bool,
    /// `numerics.interface_relaxation`: within a support of another fluid
    /// the density relaxes to its number density (4) over `k h / c`
    /// ([`ContinuityCtx::number_density`]); `(k, B)` with B the summation's
    /// lattice bias `Σ W V0` on one level (with levels, [`Levels`]'s).
    ///
    /// [`Levels`]: super::levels::Levels
    pub interface_relaxation: Option<(f64, f64)>,
}

/// The continuity density (`model.continuity`): advances the density of
/// every owned fluid particle of a phase not [`Continuity::summed`] over
/// `dt`,
///
/// `dρ_i/dt = −ρ_i tr(Σ_j V_j (v_j − v_i) ⊗ ∇W_ij · A_i⁻¹)
///           + δ c_i Σ_j h_ij 2(ρ_j − ρ_i) (x_j − x_i)·∇W_ij / r_ij² V_j`,
///
/// `A_i = Σ_j V_j (x_j − x_i) ⊗ ∇W_ij` (the renormalised divergence, exact
/// for a linear velocity field on any arrangement of particles; Randles &
/// Libersky 1996), the pair kernel of the mean h, and the diffusion term
/// of Molteni & Colagrossi (2009) among particles of one fluid (buffer
/// particles of an open boundary included), and only for a particle with
/// no other fluid within its support. Wall particles count with
/// their wall's velocity. Then V = m/ρ and p from
/// the equation of state. `near` holds the entries within each pair's
/// support (the density pass's sub-list); x is at the end of the step and
/// v at its middle, as for the drift.
///
/// Next to another fluid, no diffusion: there the one-sided sum lags
/// the drop's acoustic breathing and feeds it (a 3D drop at rest, 8 per d,
/// ratio 83, `continuity-gas`: the liquid's mean density swing grew from
/// 0.2 % to 23 % in 12 breathing periods with δ = 0.1; corrected by the
/// density gradient, [`corrected_diffusion`], `numerics.interface_diffusion
/// = true`, still 18 %). Instead such a particle's density relaxes to its
/// number density (4) over `k h / c` (`numerics.interface_relaxation = k`,
/// default 1 where a continued fluid meets another; 0 = none):
/// `+ (ρ_i^(4) − ρ_i) c / (k h)` ([`ContinuityCtx::number_density`]), so
/// its pressure reads the arrangement as the summed liquid's does. Why:
/// without a term the first gas layer keeps a density of its own (1 %
/// above the next layer at the rear of the 3D drop at 12 per d0, a
/// pressure error of twice the dynamic pressure at c = 10 U), and the drop's
/// drag then grew with resolution; with it the drop at rest keeps its
/// swing (0.25 %). Measurements: docs/verification.md, stops 39–41.
///
/// Why: the summation (4) over two lattices of different spacings is a
/// quadrature whose error (about 1 % at h = 2 dx, independent of the
/// resolution) jumps wherever a particle is split or merged; every split
/// then sent a pressure pulse of about ρU² at c = 10 U. The continuity
/// density does not change under a split, a merge or a uniform flow.
pub fn continuity_pass<const D: usize>(
    p: &mut Particles<D>,
    near: &NeighborList,
    model: &Model,
    dt: f64,
) {
    continuity_pass_with(p, near, model, dt, crate::simd::Impl::chosen());
}

/// [`continuity_pass`] with a given lane implementation (all give the same
/// bits; tests compare them).
pub fn continuity_pass_with<const D: usize>(
    p: &mut Particles<D>,
    near: &NeighborList,
    model: &Model,
    dt: f64,
    lanes: crate::simd::Impl,
) {
    let Some(Continuity {
        delta,
        summed,
        interface_corrected,
        interface_relaxation,
    }) = model.continuity
    else {
        return;
    };
    if dt <= 0.0 {
        return;
    }
    let n = p.n_owned;
    assert!(
        lanes.available(),
        "lane implementation {} on this CPU",
        lanes.name()
    );
    let tag = crate::particles::particle_tags(&p.kind, &p.phase);
    let ctx = ContinuityCtx {
        x: &p.x,
        v: &p.v,
        vol: &p.vol,
        rho: &p.rho,
        hs: &p.hs,
        level: &p.level,
        tag: &tag,
        kernel: &model.kernel,
        levels: &model.levels,
    };
    // the lane loops read x[j] unchecked: every list entry indexes the
    // particle arrays (checked once per rebuild, see NeighborList::check)
    near.check_bounds(p.x.len());
    let (kind, phase) = (&p.kind, &p.phase);
    let rate: Vec<f64> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            if kind[i] != FLUID || summed[phase[i] as usize] {
                return 0.0;
            }
            let list = near.of(i);
            // SAFETY: every entry indexes the arrays (check_bounds above)
            let ContinuitySums {
                am,
                mut gm,
                dif,
                any_wall,
                interface,
            } = unsafe {
                if model.levels.multi() {
                    continuity_sums_with::<D, true, false>(lanes, &ctx, i, list)
                } else if near.is_pure(i) {
                    // the bulk: every entry a fluid particle of i's phase
                    continuity_sums_with::<D, false, true>(lanes, &ctx, i, list)
                } else {
                    continuity_sums_with::<D, false, false>(lanes, &ctx, i, list)
                }
            };
            // wall neighbours count with their wall's velocity
            for &j in list.iter().filter(|_| any_wall) {
                let j = j as usize;
                if !crate::particles::is_wall(kind[j]) {
                    continue;
                }
                let d = crate::vector::sub(&ctx.x[i], &ctx.x[j]);
                let wf = ctx.vol[j] * ctx.pair_f(i, j, crate::vector::norm2(&d)).0;
                let vw = &model.walls[kind[j] as usize - 1].velocity;
                for a in 0..D {
                    let dva = wf * (vw[a] - ctx.v[i][a]);
                    for b in 0..D {
                        gm[a][b] += dva * d[b];
                    }
                }
            }
            let div: f64 = match invert(&am) {
                Some(ai) => (0..D)
                    .map(|a| (0..D).map(|b| gm[a][b] * ai[b][a]).sum::<f64>())
                    .sum(),
                None => (0..D).map(|a| gm[a][a]).sum(),
            };
            // no diffusion within a support of another fluid (see above),
            // or the corrected one
            let c = model.eos[phase[i] as usize].c;
            if let (true, Some((k, bias))) = (interface, interface_relaxation) {
                let (rho_n, h) = ctx.number_density(i, list, bias);
                return -ctx.rho[i] * div + (rho_n - ctx.rho[i]) * c / (k * h);
            }
            let dif = match (interface, interface_corrected) {
                (false, _) => dif,
                (true, false) => 0.0,
                (true, true) => corrected_diffusion(&ctx, i, list),
            };
            -ctx.rho[i] * div + delta * c * dif
        })
        .collect();
    for (i, r) in rate.into_iter().enumerate() {
        if p.kind[i] != FLUID || summed[p.phase[i] as usize] {
            continue;
        }
        p.rho[i] += dt * r;
        p.vol[i] = p.m[i] / p.rho[i];
        p.p[i] = model.eos[p.phase[i] as usize].pressure(p.rho[i]) + model.p_background;
    }
}

/// The δ-SPH sum of particle i next to another fluid with the correction
/// of Antuono et al. (2010, Comput. Phys. Commun. 181, 532), over the
/// fluid neighbours j of i's phase:
///
/// `Σ_j h_ij ψ_ij (x_j − x_i)·∇W_ij / r_ij² V_j`,
/// `ψ_ij = 2 (ρ_j − ρ_i − ∇ρ_i·(x_j − x_i))`,
///
/// with `∇ρ_i = L_i Σ_j V_j (ρ_j − ρ_i) ∇W_ij` and `L_i = (Σ_j V_j (x_j −
/// x_i) ⊗ ∇W_ij)⁻¹` over the same neighbours: zero for a linear density
/// field however one-sided the support, so next to an interface it does
/// not diffuse the layer's own gradient (the uncorrected term's first-order
/// error there fed a drop's breathing), while a particle that drifted off
/// its neighbours' linear field is pulled back to it. i's own gradient
/// stands for (∇ρ_i + ∇ρ_j)/2 (the neighbours' are not known on the halo).
/// Scalar: it runs for the interface particles only.
fn corrected_diffusion<const D: usize>(ctx: &ContinuityCtx<'_, D>, i: usize, list: &[u32]) -> f64 {
    // One pass: with x_j − x_i = −d and (x_j − x_i)·∇W_ij / r² = −F the sum
    // is −Σ 2 (Δρ + ∇ρ_i·d) F V_j h_ij = −2 (s + ∇ρ_i·sd), so ∇ρ_i can
    // come after the sums.
    let phi = ctx.tag[i];
    let mut am = [[0.0; D]; D];
    let (mut b, mut sd, mut s) = ([0.0; D], [0.0; D], 0.0);
    for &j in list {
        let j = j as usize;
        if ctx.tag[j] != phi {
            continue;
        }
        let d = crate::vector::sub(&ctx.x[i], &ctx.x[j]);
        let (f, hij) = ctx.pair_f(i, j, crate::vector::norm2(&d));
        let wf = ctx.vol[j] * f;
        let drho = ctx.rho[j] - ctx.rho[i];
        s += drho * wf * hij;
        for a in 0..D {
            b[a] += wf * drho * d[a];
            sd[a] += wf * hij * d[a];
            for c in 0..D {
                // (x_j − x_i) ⊗ ∇W_ij = −d ⊗ F d
                am[a][c] -= wf * d[a] * d[c];
            }
        }
    }
    // ∇ρ_a = Σ_c b_c (A⁻¹)_ca, as the continuity pass's divergence
    let grad: [f64; D] = match invert(&am) {
        Some(l) => std::array::from_fn(|a| (0..D).map(|c| l[c][a] * b[c]).sum()),
        None => [0.0; D],
    };
    -2.0 * (s + crate::vector::dot(&grad, &sd))
}

/// What the continuity sums read of all particles.
struct ContinuityCtx<'a, const D: usize> {
    x: &'a [[f64; D]],
    v: &'a [[f64; D]],
    vol: &'a [f64],
    rho: &'a [f64],
    hs: &'a [f64],
    level: &'a [u8],
    /// [`crate::particles::particle_tags`]: phase | wall bit.
    tag: &'a [i32],
    kernel: &'a Kernel,
    levels: &'a super::levels::Levels,
}

impl<const D: usize> ContinuityCtx<'_, D> {
    /// The number density (4) of particle i, `m_i Σ_j W_ij / B` over every
    /// entry of `list` and i itself (the summed fluids' density; `B` the
    /// lattice bias, so that a regular lattice gives ρ0), and i's h.
    /// Scalar: it runs for the interface particles only.
    fn number_density(&self, i: usize, list: &[u32], bias: f64) -> (f64, f64) {
        let (w0, h, bias) = if self.levels.multi() {
            let k = self.levels.pair(self.hs[i], self.hs[i]);
            (
                k.w(0.0),
                k.h,
                self.levels.lattice_bias(self.level[i], self.hs[i]),
            )
        } else {
            (self.kernel.w(0.0), self.kernel.h, bias)
        };
        let mut s = w0;
        for &j in list {
            let j = j as usize;
            let r2 = crate::vector::norm2(&crate::vector::sub(&self.x[i], &self.x[j]));
            s += if self.levels.multi() {
                self.levels.pair(self.hs[i], self.hs[j]).w_r2(r2)
            } else {
                self.kernel.w_r2(r2)
            };
        }
        (self.vol[i] * self.rho[i] * s / bias, h)
    }

    /// F of the pair (i, j) at `r2` and the pair's h: the case's kernel on
    /// one level, the mean h's Wendland kernel across levels.
    fn pair_f(&self, i: usize, j: usize, r2: f64) -> (f64, f64) {
        if self.levels.multi() {
            self.levels.pair_f(self.hs[i], self.hs[j], r2)
        } else {
            (self.kernel.f(r2.sqrt()), self.kernel.h)
        }
    }
}

/// The sums of [`continuity_pass`] over particle i's `list` (eight
/// entries at a time, see [`crate::simd`]): `A_i` (every neighbour), the
/// velocity gradient's `Σ_j V_j (v_j − v_i) ⊗ ∇W_ij` over fluid
/// neighbours (walls are added by the caller, with their wall's velocity)
/// and the δ-SPH sum over fluid of i's phase. `PURE`: every entry is a
/// fluid particle of i's phase ([`NeighborList::is_pure`]), so the masks
/// are known without the tag gather (the same arithmetic, the same bits).
///
/// # Safety
/// Every entry of `list` must index the arrays of `ctx`.
#[inline(always)]
unsafe fn continuity_sums<V: Lanes, const D: usize, const LEVELS: bool, const PURE: bool>(
    cpu: crate::simd::Cpu<V>,
    ctx: &ContinuityCtx<'_, D>,
    i: usize,
    list: &[u32],
) -> ContinuitySums<D> {
    let (xi, vi) = (ctx.x[i], ctx.v[i]);
    let (xb, vb) = (ctx.x.as_ptr(), ctx.v.as_ptr());
    let (volb, rhob, tagb) = (ctx.vol.as_ptr(), ctx.rho.as_ptr(), ctx.tag.as_ptr());
    let phi = ctx.tag[i];
    let zero = cpu.splat(0.0);
    // A_i is symmetric: its upper triangle, row by row (3 or 6 sums)
    let mut am = [zero; 6];
    let mut gm = [[zero; D]; D];
    let mut dif = zero;
    let mut any_wall = 0u8;
    let mut any_other = 0u8;
    let (si, rhoi) = (cpu.splat(ctx.hs[i]), cpu.splat(ctx.rho[i]));
    let half = cpu.splat(0.5);
    let h = cpu.splat(ctx.kernel.h);
    // a short last block reads particle i itself in the lanes past the
    // end (masked out)
    // SAFETY (each gather below): the entries of `list` index the arrays
    // (this function's contract)
    crate::for_blocks!(cpu, list, i as u32, |idx, valid| {
        let (fluid, same) = if PURE {
            (valid, valid)
        } else {
            let tag = unsafe { V::gather_i32(tagb, idx) };
            let wall = valid & V::idx_eq(V::idx_and(tag, WALL_TAG), WALL_TAG);
            let fluid = valid & !wall;
            any_wall |= wall;
            any_other |= fluid & !V::idx_eq(tag, phi);
            (fluid, valid & V::idx_eq(tag, phi))
        };
        let mut d = [zero; D];
        let mut dv = [zero; D];
        let mut r2 = zero;
        let (xj, vj) = unsafe { (V::gather_vec(xb, idx), V::gather_vec(vb, idx)) };
        for c in 0..D {
            d[c] = cpu.splat(xi[c]).sub(xj[c]);
            dv[c] = vj[c].sub(cpu.splat(vi[c]));
            r2 = d[c].mul_add(d[c], r2);
        }
        let (fk, hij) = if LEVELS {
            // the pair kernel of the mean h (see levels.rs)
            let s = si
                .add(unsafe { V::gather_at(ctx.hs.as_ptr(), idx) })
                .mul(half);
            let (inv_h, _, fcoef) = ctx.levels.lanes::<V, D>(s);
            (
                crate::kernel::Kernel::f_lanes_each(r2, inv_h, fcoef),
                h.mul(s),
            )
        } else {
            (ctx.kernel.f_lanes(r2), h)
        };
        // ∇W_ij = F d, x_j − x_i = −d
        let wf = unsafe { V::gather_at(volb, idx) }.mul(fk).keep(valid);
        let wv = wf.keep(fluid);
        let mut k = 0;
        for a in 0..D {
            let (da, dva) = (wf.mul(d[a]), wv.mul(dv[a]));
            for b in 0..D {
                if b >= a {
                    am[k] = da.mul_add(d[b], am[k]);
                    k += 1;
                }
                gm[a][b] = dva.mul_add(d[b], gm[a][b]);
            }
        }
        let drho = unsafe { V::gather_at(rhob, idx) }.sub(rhoi);
        dif = drho.mul(wf).mul(hij).keep(same).add(dif);
    });
    let (mut ams, mut gms) = ([[0.0; D]; D], [[0.0; D]; D]);
    let s6 = crate::simd::sums(&am);
    let mut k = 0;
    for a in 0..D {
        for b in a..D {
            ams[a][b] = -s6[k];
            ams[b][a] = -s6[k];
            k += 1;
        }
        gms[a] = crate::simd::sums(&gm[a]);
    }
    ContinuitySums {
        am: ams,
        gm: gms,
        dif: -2.0 * dif.sum(),
        any_wall: any_wall != 0,
        interface: any_other != 0,
    }
}

/// The sums of [`continuity_sums`]: `A_i`, the velocity gradient's sum
/// over fluid, the δ-SPH sum, whether a wall is among the neighbours and
/// whether another fluid is.
struct ContinuitySums<const D: usize> {
    am: [[f64; D]; D],
    gm: [[f64; D]; D],
    dif: f64,
    any_wall: bool,
    interface: bool,
}

crate::lane_dispatch!(unsafe fn continuity_sums_with[const D: usize, const LEVELS: bool, const PURE: bool](
    ctx: &ContinuityCtx<'_, D>,
    i: usize,
    list: &[u32],
) -> ContinuitySums<D> = continuity_sums[D, LEVELS, PURE]);

/// The inverse of a 2×2 or 3×3 matrix, None where it is singular.
fn invert<const D: usize>(m: &[[f64; D]; D]) -> Option<[[f64; D]; D]> {
    let mut r = [[0.0; D]; D];
    if D == 2 {
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        if det.abs() < 1e-12 {
            return None;
        }
        r[0][0] = m[1][1] / det;
        r[1][1] = m[0][0] / det;
        r[0][1] = -m[0][1] / det;
        r[1][0] = -m[1][0] / det;
    } else {
        let c = |a: usize, b: usize| {
            let (a1, a2, b1, b2) = ((a + 1) % 3, (a + 2) % 3, (b + 1) % 3, (b + 2) % 3);
            m[a1][b1] * m[a2][b2] - m[a1][b2] * m[a2][b1]
        };
        let det: f64 = (0..3).map(|b| m[0][b] * c(0, b)).sum();
        if det.abs() < 1e-12 {
            return None;
        }
        for a in 0..3 {
            for b in 0..3 {
                r[b][a] = c(a, b) / det;
            }
        }
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    /// A 2D lattice (dx = 0.1, 17 × 17 about the origin, Wendland h = 2 dx):
    /// phase 0 at and below y = 0, phase 1 above.
    #[allow(clippy::type_complexity)]
    fn two_fluid_lattice() -> (
        f64,
        Kernel,
        super::super::levels::Levels,
        Vec<[f64; 2]>,
        Vec<i32>,
    ) {
        let dx = 0.1;
        let k = Kernel::new(KernelKind::Wendland, 2.0 * dx, 2);
        let levels = super::super::levels::Levels::new(&k, 1, 2.0);
        let (mut x, mut tag) = (Vec::new(), Vec::new());
        for a in -8..=8 {
            for b in -8..=8 {
                x.push([a as f64 * dx, b as f64 * dx]);
                tag.push(if b > 0 { 1 } else { 0 });
            }
        }
        (dx, k, levels, x, tag)
    }

    /// Antuono's correction: next to another fluid (a one-sided support),
    /// the corrected δ-SPH sum of a linear density field vanishes to
    /// round-off, while the plain one does not (its first-order error at
    /// an interface); and it still pulls a particle off its neighbours'
    /// linear field back to it (the sign of a diffusion).
    #[test]
    fn the_corrected_diffusion_of_a_linear_field_vanishes_at_an_interface() {
        let (dx, k, levels, x, tag) = two_fluid_lattice();
        let n = x.len();
        let lin = |p: &[f64; 2]| 1.0 + 0.3 * p[0] - 0.7 * p[1];
        let mut rho: Vec<f64> = x.iter().map(lin).collect();
        let vol = vec![dx * dx; n];
        let (v, hs, level) = (vec![[0.0; 2]; n], vec![1.0; n], vec![0u8; n]);
        let i = x.iter().position(|p| p[0] == 0.0 && p[1] == 0.0).unwrap();
        let list: Vec<u32> = (0..n)
            .filter(|&j| {
                j != i && crate::vector::norm2(&crate::vector::sub(&x[i], &x[j])) < k.support2
            })
            .map(|j| j as u32)
            .collect();
        let plain = |rho: &[f64]| -> f64 {
            let mut s = 0.0;
            for &j in &list {
                let j = j as usize;
                if tag[j] == tag[i] {
                    let d = crate::vector::sub(&x[i], &x[j]);
                    s -= 2.0
                        * (rho[j] - rho[i])
                        * k.f(crate::vector::norm2(&d).sqrt())
                        * vol[j]
                        * k.h;
                }
            }
            s
        };
        let ctx = |rho: &[f64]| {
            corrected_diffusion(
                &ContinuityCtx {
                    x: &x,
                    v: &v,
                    vol: &vol,
                    rho,
                    hs: &hs,
                    level: &level,
                    tag: &tag,
                    kernel: &k,
                    levels: &levels,
                },
                i,
                &list,
            )
        };
        let scale = plain(&rho).abs();
        assert!(scale > 1e-3, "the plain term at an interface: {scale}");
        assert!(
            ctx(&rho).abs() < 1e-12 * scale.max(1.0),
            "corrected: {}",
            ctx(&rho)
        );
        // i above its neighbours' linear field: the term lowers it
        rho[i] += 0.01;
        assert!(ctx(&rho) < 0.0, "{}", ctx(&rho));
    }

    #[test]
    fn the_number_density_next_to_another_fluid_is_the_lattice_density() {
        // a gas particle (continued, V0 = dx², ρ0 = 0.012) on the lattice it
        // shares with a liquid above y = 0: (4) over both fluids gives ρ0
        // whatever its own continuity density, and more when its
        // neighbours crowd in (the relaxation's target)
        let (dx, k, levels, x, tag) = two_fluid_lattice();
        let bias = dx * dx / crate::case::build::lattice_volume(&k, &[dx; 2]);
        let n = x.len();
        let rho0 = 0.012;
        // its continuity density 2 % off: the number density does not see it
        let mut rho = vec![rho0; n];
        let i = x.iter().position(|p| p[0] == 0.0 && p[1] == 0.0).unwrap();
        rho[i] = 1.02 * rho0;
        let vol: Vec<f64> = rho.iter().map(|r| rho0 * dx * dx / r).collect();
        let (v, hs, level) = (vec![[0.0; 2]; n], vec![1.0; n], vec![0u8; n]);
        let list = |x: &[[f64; 2]]| -> Vec<u32> {
            (0..n)
                .filter(|&j| {
                    j != i && crate::vector::norm2(&crate::vector::sub(&x[i], &x[j])) < k.support2
                })
                .map(|j| j as u32)
                .collect()
        };
        let nd = |x: &[[f64; 2]]| {
            ContinuityCtx {
                x,
                v: &v,
                vol: &vol,
                rho: &rho,
                hs: &hs,
                level: &level,
                tag: &tag,
                kernel: &k,
                levels: &levels,
            }
            .number_density(i, &list(x), bias)
        };
        let (r, h) = nd(&x);
        assert!((r / rho0 - 1.0).abs() < 1e-12, "{r} against {rho0}");
        assert_eq!(h, k.h);
        // the lattice squeezed by 1 % about i: the number density rises 2 %
        let squeezed: Vec<[f64; 2]> = x.iter().map(|p| [0.99 * p[0], 0.99 * p[1]]).collect();
        let (r, _) = nd(&squeezed);
        assert!(
            (r / rho0 - 1.0 / 0.99f64.powi(2)).abs() < 2e-3,
            "{}",
            r / rho0
        );
    }
    /// The continuity sums with every lane implementation this CPU runs
    /// give the portable lanes' bits: a jittered 3D cloud of two fluids and walls, two
    /// levels, every list length from 0 to 3 W + 5 (full blocks and tails).
    #[test]
    fn continuity_sums_agree_bit_for_bit_on_every_lane_implementation() {
        let dx = 0.1;
        let k = Kernel::new(KernelKind::Wendland, 2.0 * dx, 3);
        let levels = super::super::levels::Levels::new(&k, 2, 2.0);
        let mut rnd = crate::verify::cases::unit_random(12345);
        let n = 64;
        let x: Vec<[f64; 3]> = (0..n)
            .map(|_| [0.3 * rnd(), 0.3 * rnd(), 0.3 * rnd()])
            .collect();
        let v: Vec<[f64; 3]> = (0..n).map(|_| [rnd() - 0.5, rnd() - 0.5, rnd()]).collect();
        let vol: Vec<f64> = (0..n).map(|_| 1e-3 * (1.0 + rnd())).collect();
        let rho: Vec<f64> = (0..n).map(|_| 1.0 + 0.1 * rnd()).collect();
        let hs: Vec<f64> = (0..n).map(|_| 1.0 + rnd()).collect();
        let level = vec![0u8; n];
        let tag: Vec<i32> = (0..n as i32)
            .map(|j| match j % 5 {
                0 => WALL_TAG,
                1 => 1,
                _ => 0,
            })
            .collect();
        let ctx = ContinuityCtx {
            x: &x,
            v: &v,
            vol: &vol,
            rho: &rho,
            hs: &hs,
            level: &level,
            tag: &tag,
            kernel: &k,
            levels: &levels,
        };
        let i = 2;
        let all: Vec<u32> = (0..n as u32).filter(|&j| j != i as u32).collect();
        let bits = |s: &ContinuitySums<3>| {
            let mut b: Vec<u64> = s.am.iter().flatten().map(|f| f.to_bits()).collect();
            b.extend(s.gm.iter().flatten().map(|f| f.to_bits()));
            b.push(s.dif.to_bits());
            b.push(s.any_wall as u64);
            b.push(s.interface as u64);
            b
        };
        for len in 0..=(3 * crate::simd::W + 5) {
            let list = &all[..len];
            let mut want = None;
            for lanes in crate::simd::Impl::all_available() {
                // SAFETY: `lanes` is available; the list indexes the arrays
                let got = unsafe {
                    [
                        bits(&continuity_sums_with::<3, true, false>(
                            lanes, &ctx, i, list,
                        )),
                        bits(&continuity_sums_with::<3, false, false>(
                            lanes, &ctx, i, list,
                        )),
                    ]
                };
                match &want {
                    None => want = Some(got),
                    Some(w) => assert_eq!(w, &got, "{} entries, {}", len, lanes.name()),
                }
            }
        }
    }
}
