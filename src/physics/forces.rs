//! The momentum equation's right-hand side in one gather pass: pressure
//! gradient (5), Morris viscosity (6), CSF surface tension (8)–(10) and a
//! constant body force, and the wall terms of [`crate::boundary::walls`]
//! (dummy-particle pressure and no-slip velocity, repulsion). Particle i reads its neighbours and writes only its
//! own acceleration, so the pass is lock-free and deterministic.
//!
//! The pressure, viscosity and kernel-gradient sums run eight neighbours
//! at a time in the lanes of [`crate::simd`] (gathers of x, v, V, p, ρ and
//! a per-particle tag holding the phase and a wall bit; the viscosity
//! pair μ̃ is gathered from phase i's row). Wall neighbours are masked out
//! of the lanes and added one by one after them ([`wall_pair`]; a call
//! inside the lane loop keeps its sums in memory), the curvature sums of
//! interface particles run in a second lane loop over the same list
//! ([`surface::curvature_sums_with`], with the curvature and the CSF force
//! of `surface.rs`). The list is the density pass's within-support
//! list. A particle of the bulk, whose list holds only fluid of its own
//! phase ([`NeighborList::is_pure`]), takes a variant without the tag and
//! μ̃ gathers and the sum towards other phases, with the same bits. What
//! each of these bought: `docs/performance.md`.
//!
//! With the default `interface` viscosity mean, a particle next to
//! another fluid adds the interface-normal viscous part
//! ([`interface_normal_viscosity`], see `viscosity.rs`); the split
//! pressure form reads the own-fluid Shepard pressures of
//! [`pressure::own_pressure_pass`] in the lanes.

use super::repulsion;
use super::{Model, pressure, surface, viscosity};
use crate::neighbors::NeighborList;
use crate::particles::{FLUID, MAX_PHASES, PHASE_TAG, Particles, WALL_TAG, is_wall, particle_tags};
use crate::simd::{Lanes, W};
use crate::vector::{axpy, dot, norm2, sub};
use rayon::prelude::*;

pub fn force_pass<const D: usize>(p: &mut Particles<D>, nl: &NeighborList, model: &Model) {
    force_pass_with(p, nl, model, crate::simd::Impl::chosen());
}

/// [`force_pass`] with a given lane implementation (both give the same
/// bits; tests compare them).
pub fn force_pass_with<const D: usize>(
    p: &mut Particles<D>,
    nl: &NeighborList,
    model: &Model,
    lanes: crate::simd::Impl,
) {
    let n = p.n_owned;
    let np = p.nphase;
    let k = model.kernel;
    let eta2 = model.eta2;
    let dim = D as f64;
    let surface = model.surface_tension;
    let per_fluid = model.phase_sigma.is_some();
    let (x, v, vol, pr, phase, m) = (&p.x, &p.v, &p.vol, &p.p, &p.phase, &p.m);
    let rho = &p.rho;
    let kind = &p.kind;
    let pwall = &p.pwall;
    let walls = &model.walls;
    let (r0, lj) = (model.wall_r0, model.wall_strength);
    let form = model.pressure_form;
    let (normal, nmag, cfrac) = (&p.normal, &p.nmag, &p.cfrac);
    let mut g = [0.0; D];
    g.copy_from_slice(&model.body_force[..D]);
    // combined viscosity of every pair of phases, looked up in the loop
    let mu_pair = mu_pairs(model, np);
    let normal_visc = surface && model.visc_mean == super::ViscosityMean::Interface;
    let mut excess = [[0.0; MAX_PHASES]; MAX_PHASES];
    for a in 0..np {
        for b in 0..np {
            excess[a][b] = model.visc_mean.normal_excess(model.mu[a], model.mu[b]);
        }
    }
    let tag = particle_tags(kind, phase);
    let ftag = if normal_visc {
        crate::particles::fluid_tags(kind, phase)
    } else {
        Vec::new()
    };
    if normal_visc {
        assert_eq!(normal.len(), x.len() * np, "np normals per particle");
        assert!(
            normal.len() * D < i32::MAX as usize,
            "normal indices fit the lanes' i32"
        );
    }
    let multi = model.levels.multi();
    let ctx = Ctx {
        tag: &tag,
        x,
        v,
        vol,
        pr,
        rho,
        kind,
        pwall,
        p_own: &p.p_own,
        np,
        kernel: k,
        eta2,
        form,
        walls,
        r0,
        levels: &model.levels,
        hs: &p.hs,
        level: &p.level,
    };
    // the lane loops read without bounds checks (see simd.rs)
    nl.check_bounds(x.len());
    for len in [
        v.len(),
        vol.len(),
        pr.len(),
        rho.len(),
        phase.len(),
        kind.len(),
    ] {
        assert_eq!(len, x.len(), "particle arrays of one length");
    }
    assert!(
        lanes.available(),
        "lane implementation {} on this CPU",
        lanes.name()
    );
    p.grad_c.resize(n, [0.0; D]);
    p.iface_dir.resize(n, [0.0; D]);
    p.a[..n]
        .par_iter_mut()
        .zip(
            p.grad_c[..n]
                .par_iter_mut()
                .zip(p.iface_dir[..n].par_iter_mut()),
        )
        .zip(p.curv[..n].par_iter_mut())
        .zip(p.dominant[..n].par_iter_mut())
        .enumerate()
        .with_min_len(128)
        .for_each(|(i, (((ai, (gc_i, id_i)), curv_i), dom_i))| {
            if kind[i] != FLUID {
                *ai = [0.0; D];
                *gc_i = [0.0; D];
                *id_i = [0.0; D];
                *curv_i = 0.0;
                *dom_i = 255;
                return;
            }
            let (voli, pi, phi) = (vol[i], pr[i], phase[i] as usize);
            let rhoi = rho[i];
            let mu_row = &mu_pair[phi];
            // repulsion strength D = s c_i² of the wall force
            let lj_d = lj * model.eos[phi].c * model.eos[phi].c;
            // does i sit at an interface?
            let mut iface = false;
            if surface {
                for q in 0..np {
                    iface |= nmag[i * np + q] > 0.0;
                }
            }
            // pressure, viscosity and wall terms, eight entries at a time
            let list = nl.of(i);
            let pc = PairCtx {
                i,
                phi,
                voli,
                pi,
                rhoi,
                mu_row,
                lj_d,
                hs: p.hs[i],
            };
            // the bulk: no other fluid, no wall among the neighbours
            let is_pure = nl.is_pure(i);
            // SAFETY: the CPU has the lanes' instructions (asserted above) and
            // every list entry indexes the particle arrays (check_bounds)
            let sums = unsafe {
                if multi {
                    pair_sums_with::<D, false, true>(lanes, &ctx, &pc, list)
                } else if is_pure {
                    pair_sums_with::<D, true, false>(lanes, &ctx, &pc, list)
                } else {
                    pair_sums_with::<D, false, false>(lanes, &ctx, &pc, list)
                }
            };
            let (mut f, gc, cg, a_wall) = (sums.f, sums.gc, sums.cg, sums.a_wall);
            if normal_visc && !is_pure {
                // SAFETY: as for the pair sums above; the normals hold np
                // entries per particle (asserted above)
                unsafe {
                    interface_normal_viscosity_with(
                        lanes,
                        &ctx,
                        &pc,
                        &NormalViscCtx {
                            normal,
                            ftag: &ftag,
                            excess: &excess[phi],
                        },
                        list,
                        &mut f,
                    )
                };
            }
            // curvature sums for each interface of i
            let (num, den) = if iface {
                let cc = surface::CurvCtx {
                    x,
                    vol,
                    tag: &tag,
                    normal,
                    nmag,
                    per_fluid,
                    kernel: k,
                    np,
                };
                // SAFETY: as for the pair sums above; the normals hold np
                // entries per particle (asserted above)
                unsafe { surface::curvature_sums_with(lanes, &cc, i, phi, list) }
            } else {
                ([0.0; MAX_PHASES], [0.0; MAX_PHASES])
            };
            let mut best = 0.0;
            *curv_i = 0.0;
            *dom_i = 255;
            for q in 0..np {
                let mag = nmag[i * np + q];
                if mag == 0.0 || den[q] == 0.0 {
                    continue;
                }
                let kappa = surface::interface_curvature(
                    model,
                    dim,
                    num[q],
                    den[q],
                    q,
                    phi,
                    cfrac.get(i * np..(i + 1) * np).unwrap_or_default(),
                );
                let sigma = surface::pair_sigma(model, phi, q);
                axpy(
                    &mut f,
                    surface::csf_coefficient(sigma, kappa, mag, voli),
                    &normal[i * np + q],
                );
                if mag > best {
                    best = mag;
                    *curv_i = kappa;
                    *dom_i = q as u8;
                }
            }
            *gc_i = gc;
            let cgn = dot(&cg, &cg).sqrt();
            *id_i = if cgn > 0.0 {
                std::array::from_fn(|c| cg[c] / cgn)
            } else {
                [0.0; D]
            };
            let inv_m = 1.0 / m[i];
            for c in 0..D {
                ai[c] = f[c] * inv_m + g[c] + a_wall[c];
            }
        });
    surface::balance(p, nl, model);
}

/// The interface-normal part of the viscous term for
/// [`super::ViscosityMean::Interface`]: for every fluid neighbour j of
/// another phase, `F_ij += V_i V_j Δμ F(r) r²/(r² + η²) (v_ij·n̂) n̂` with
/// Δμ the arithmetic minus the harmonic mean and n̂ the pair's interface
/// normal, `n_i − n_j` normalised (i's unit normal towards j's phase minus
/// j's towards i's; either may be missing). Antisymmetric in i and j.
/// The pair terms eight at a time in the lanes (see [`crate::simd`]),
/// added to `f` one by one in list order.
///
/// # Safety
/// As [`pair_sums`]; `normal` holds `np` entries per particle of `ctx`.
#[inline(always)]
unsafe fn interface_normal_viscosity<V: Lanes, const D: usize>(
    cpu: crate::simd::Cpu<V>,
    ctx: &Ctx<'_, D>,
    pc: &PairCtx<'_>,
    nc: &NormalViscCtx<'_, D>,
    list: &[u32],
    f: &mut [f64; D],
) {
    let (normal, ftag, excess) = (nc.normal, nc.ftag, nc.excess);
    let (i, phi, np) = (pc.i, pc.phi, ctx.np);
    let k = &ctx.kernel;
    let (xi, vi) = (ctx.x[i], ctx.v[i]);
    let xb = ctx.x.as_ptr() as *const f64;
    let vb = ctx.v.as_ptr() as *const f64;
    let nb = normal.as_ptr() as *const f64;
    let (volb, tagb) = (ctx.vol.as_ptr(), ftag.as_ptr());
    // i's normals start at entry i·np·D of the flat array
    let ni0 = (i * np * D) as i32;
    let zero = cpu.splat(0.0);
    let (voli, eta2) = (cpu.splat(pc.voli), cpu.splat(ctx.eta2));
    let (inv_h, support2) = (cpu.splat(k.inv_h()), cpu.splat(k.support2));
    let sf = cpu.splat(k.kind.support_factor());
    // SAFETY (each gather below): the entries of `list` index the
    // arrays (this function's contract)
    crate::for_blocks!(cpu, list, i as u32, |idx, valid| {
        let tag = unsafe { V::gather_i32(tagb, idx) };
        // fluid neighbours of another phase with Δμ ≠ 0
        let nonfluid = V::idx_eq(V::idx_and(tag, WALL_TAG), WALL_TAG);
        let phj = V::idx_and(tag, PHASE_TAG);
        let ex = unsafe { V::gather_at(excess.as_ptr(), phj) };
        let mut m = valid & !nonfluid & !V::idx_eq(phj, phi as i32) & (ex.lt(zero) | zero.lt(ex));
        if m != 0 {
            let ic: [V::Idx; D] = std::array::from_fn(|c| V::idx_scale(idx, D as i32, c as i32));
            let mut r2 = zero;
            for c in 0..D {
                let d = cpu.splat(xi[c]).sub(unsafe { V::gather_at(xb, ic[c]) });
                r2 = r2.add(d.mul(d));
            }
            let q = r2.sqrt().mul(inv_h);
            m &= r2.lt(support2) & q.lt(sf);
            if m != 0 {
                // n_i of colour φ_j minus n_j of colour φ_i
                let nj = V::idx_scale(idx, np as i32, phi as i32);
                let mut nv = [zero; D];
                let (mut nn, mut dvn) = (zero, zero);
                for c in 0..D {
                    let nic =
                        unsafe { V::gather_at(nb, V::idx_scale(phj, D as i32, ni0 + c as i32)) };
                    let njc = unsafe { V::gather_at(nb, V::idx_scale(nj, D as i32, c as i32)) };
                    nv[c] = nic.sub(njc);
                    nn = nn.add(nv[c].mul(nv[c]));
                    let dv = cpu.splat(vi[c]).sub(unsafe { V::gather_at(vb, ic[c]) });
                    dvn = dvn.add(dv.mul(nv[c]));
                }
                m &= zero.lt(nn);
                let volj = unsafe { V::gather_at(volb, idx) };
                let s = viscosity::pair_coefficient_of(voli, volj, ex, k.f_q(q), r2, eta2)
                    .mul(dvn)
                    .div(nn);
                // added one by one in list order, as the scalar loop did
                // (a loop, not `array::from_fn`: see `simd::sums`)
                let mut terms = [[0.0; W]; D];
                for c in 0..D {
                    terms[c] = s.mul(nv[c]).to_array();
                }
                while m != 0 {
                    let l = m.trailing_zeros() as usize;
                    for c in 0..D {
                        f[c] += terms[c][l];
                    }
                    m &= m - 1;
                }
            }
        }
    });
}

crate::lane_dispatch!(unsafe fn interface_normal_viscosity_with[const D: usize](
    ctx: &Ctx<'_, D>,
    pc: &PairCtx<'_>,
    nc: &NormalViscCtx<'_, D>,
    list: &[u32],
    f: &mut [f64; D],
) -> () = interface_normal_viscosity[D]);

/// What [`interface_normal_viscosity`] reads besides [`Ctx`]: the normals
/// (`np` per particle), [`crate::particles::fluid_tags`], and Δμ of i's
/// phase with each phase.
struct NormalViscCtx<'a, const D: usize> {
    normal: &'a [[f64; D]],
    ftag: &'a [i32],
    excess: &'a [f64; MAX_PHASES],
}

/// What the pair loop reads of all particles.
pub(crate) struct Ctx<'a, const D: usize> {
    /// Phase | [`WALL_TAG`] per particle, for gathering.
    tag: &'a [i32],
    x: &'a [[f64; D]],
    v: &'a [[f64; D]],
    vol: &'a [f64],
    pr: &'a [f64],
    rho: &'a [f64],
    kind: &'a [u8],
    pwall: &'a [f64],
    /// Own-fluid Shepard pressures (`Particles::p_own`) for the split form.
    p_own: &'a [f64],
    np: usize,
    kernel: crate::kernel::Kernel,
    eta2: f64,
    form: pressure::PressureForm,
    walls: &'a [super::wall_pass::WallState],
    r0: f64,
    /// The resolution levels ([`super::levels`]) and each particle's
    /// smoothing-length factor.
    levels: &'a super::levels::Levels,
    hs: &'a [f64],
    /// Each particle's level (the wall repulsion's r0).
    level: &'a [u8],
}

impl<'a, const D: usize> Ctx<'a, D> {
    /// The context of the particle arrays of `p`; `tag` from
    /// [`particle_tags`] (empty where only wall pairs are summed).
    pub(crate) fn new(p: &'a Particles<D>, model: &'a Model, tag: &'a [i32]) -> Self {
        Ctx {
            tag,
            x: &p.x,
            v: &p.v,
            vol: &p.vol,
            pr: &p.p,
            rho: &p.rho,
            kind: &p.kind,
            pwall: &p.pwall,
            p_own: &p.p_own,
            np: p.nphase,
            kernel: model.kernel,
            eta2: model.eta2,
            form: model.pressure_form,
            walls: &model.walls,
            r0: model.wall_r0,
            levels: &model.levels,
            hs: &p.hs,
            level: &p.level,
        }
    }
}

/// The combined viscosity μ̃ of every pair of phases.
pub(crate) fn mu_pairs(model: &Model, np: usize) -> [[f64; MAX_PHASES]; MAX_PHASES] {
    let mut mu_pair = [[0.0; MAX_PHASES]; MAX_PHASES];
    for a in 0..np {
        for b in 0..np {
            mu_pair[a][b] = model.visc_mean.combine(model.mu[a], model.mu[b]);
        }
    }
    mu_pair
}

/// What the pair loop needs of particle i.
pub(crate) struct PairCtx<'a> {
    pub i: usize,
    pub phi: usize,
    pub voli: f64,
    pub pi: f64,
    pub rhoi: f64,
    pub mu_row: &'a [f64; MAX_PHASES],
    pub lj_d: f64,
    /// Particle i's smoothing-length factor (see [`super::levels`]).
    pub hs: f64,
}

/// The pair sums of particle i: Σ of the pressure and viscous forces f,
/// the volume-weighted kernel gradient gc (for shifting), the kernel
/// gradient towards other phases cg and the wall repulsion a_wall.
struct PairSums<const D: usize> {
    f: [f64; D],
    gc: [f64; D],
    cg: [f64; D],
    a_wall: [f64; D],
}

/// The pair sums over `list`, eight entries at a time (see
/// [`crate::simd`]); fluid neighbours in the lanes, wall neighbours (rare
/// away from walls) one by one into separate sums.
///
/// # Safety
/// Every entry of `list` must index the arrays of `ctx` (all of one
/// length): the gathers read them without bounds checks.
#[inline(always)]
unsafe fn pair_sums<V: Lanes, const D: usize, const PURE: bool, const LEVELS: bool>(
    cpu: crate::simd::Cpu<V>,
    ctx: &Ctx<'_, D>,
    pc: &PairCtx<'_>,
    list: &[u32],
) -> PairSums<D> {
    let i = pc.i;
    let xi = ctx.x[i];
    let vi = ctx.v[i];
    let xb = ctx.x.as_ptr() as *const f64;
    let vb = ctx.v.as_ptr() as *const f64;
    let (volb, prb, rhob) = (ctx.vol.as_ptr(), ctx.pr.as_ptr(), ctx.rho.as_ptr());
    let tagb = ctx.tag.as_ptr();
    // wall neighbours, one by one
    let mut fw = [0.0; D];
    let mut a_wall = [0.0; D];
    let zero = cpu.splat(0.0);
    let mut f = [zero; D];
    let mut gc = [zero; D];
    let mut cg = [zero; D];
    let (voli, pi, rhoi) = (cpu.splat(pc.voli), cpu.splat(pc.pi), cpu.splat(pc.rhoi));
    let eta2 = cpu.splat(ctx.eta2);
    let lv = ctx.levels;
    let si = cpu.splat(pc.hs);
    let half = cpu.splat(0.5);
    let mut any_wall = 0u8;
    // a short last block reads particle i itself in the lanes past the
    // end (masked out)
    // SAFETY (each gather below): the entries of `list` index the
    // arrays (this function's contract)
    crate::for_blocks!(cpu, list, i as u32, |idx, valid| {
        // μ̃ of each lane's pair of phases; a pure particle's
        // neighbours are all fluid of its own phase
        let (wall, fluid, other, mu) = if PURE {
            (0u8, valid, 0u8, cpu.splat(pc.mu_row[pc.phi]))
        } else {
            let tag = unsafe { V::gather_i32(tagb, idx) };
            let wall = V::idx_eq(V::idx_and(tag, WALL_TAG), WALL_TAG);
            let phj = V::idx_and(tag, PHASE_TAG);
            let other = !V::idx_eq(phj, pc.phi as i32);
            (wall, valid & !wall, other, unsafe {
                V::gather_at(pc.mu_row.as_ptr(), phj)
            })
        };
        let mut d = [zero; D];
        let mut dv = [zero; D];
        let mut r2 = zero;
        for c in 0..D {
            let ic = V::idx_scale(idx, D as i32, c as i32);
            d[c] = cpu.splat(xi[c]).sub(unsafe { V::gather_at(xb, ic) });
            dv[c] = cpu.splat(vi[c]).sub(unsafe { V::gather_at(vb, ic) });
            r2 = d[c].mul_add(d[c], r2);
        }
        let (fk, eta2) = if LEVELS {
            // the pair kernel of the mean h (see levels.rs)
            let s = si
                .add(unsafe { V::gather_at(ctx.hs.as_ptr(), idx) })
                .mul(half);
            let (inv_h, _, fcoef) = lv.lanes::<V, D>(s);
            let fk = crate::kernel::Kernel::f_lanes_each(r2, inv_h, fcoef);
            (fk, eta2.mul(s.mul(s)))
        } else {
            (ctx.kernel.f_lanes(r2), eta2)
        };
        let fk = fk.keep(valid);
        let volj = unsafe { V::gather_at(volb, idx) };
        let prj = unsafe { V::gather_at(prb, idx) };
        // gc counts every neighbour, walls too
        let g = volj.mul(fk);
        let fo = fk.keep(other & fluid);
        // −(pressure coefficient), eq. (5) and its variants in pressure.rs
        let sp = match ctx.form {
            pressure::PressureForm::Colagrossi => pressure::colagrossi_of(voli, volj, pi, prj, fk),
            pressure::PressureForm::DensityWeighted => {
                let rhoj = unsafe { V::gather_at(rhob, idx) };
                let pt = pressure::weighted_pressure_of(pi, prj, rhoi, rhoj);
                pressure::weighted_form_of(LEVELS, voli, volj, pt, fk)
            }
            pressure::PressureForm::Split => {
                let rhoj = unsafe { V::gather_at(rhob, idx) };
                let mut pt = pressure::weighted_pressure_of(pi, prj, rhoi, rhoj);
                let cross = other & fluid;
                if !PURE && cross != 0 && !ctx.p_own.is_empty() {
                    // density-weighted smooth parts, shared fluctuations
                    let (oi, oj) = (cpu.splat(ctx.p_own[i]), unsafe {
                        V::gather_at(ctx.p_own.as_ptr(), idx)
                    });
                    let split = pressure::split_pressure_of(pi, prj, oi, oj, rhoi, rhoj);
                    pt = pt.keep(!cross).add(split.keep(cross));
                }
                pressure::weighted_form_of(LEVELS, voli, volj, pt, fk)
            }
        }
        .keep(fluid);
        // viscosity coefficient, see viscosity.rs
        let sv = viscosity::pair_coefficient_of(voli, volj, mu, fk, r2, eta2).keep(fluid);
        for c in 0..D {
            gc[c] = g.mul_add(d[c], gc[c]);
            if !PURE {
                cg[c] = fo.mul_add(d[c], cg[c]);
            }
            f[c] = sv.mul_add(dv[c], zero.sub(sp).mul_add(d[c], f[c]));
        }
        any_wall |= wall;
    });
    // wall neighbours after the lanes (a call inside the lane loop
    // would make the compiler keep the lane sums in memory)
    if any_wall != 0 {
        for &j in list {
            if is_wall(ctx.kind[j as usize]) {
                wall_pair(ctx, pc, j as usize, &mut fw, &mut a_wall);
            }
        }
    }
    let mut f = crate::simd::sums(&f);
    for c in 0..D {
        f[c] += fw[c];
    }
    PairSums {
        f,
        gc: crate::simd::sums(&gc),
        cg: crate::simd::sums(&cg),
        a_wall,
    }
}

/// The terms of a wall neighbour j on fluid particle i: the pressure and
/// viscous forces (its extrapolated pressure and velocity, the fluid's
/// density; boundary::walls) and the repulsion's acceleration.
pub(crate) struct WallTerms<const D: usize> {
    pub pressure: [f64; D],
    pub viscous: [f64; D],
    pub repulsion: [f64; D],
}

/// [`WallTerms`] of wall neighbour j of fluid particle i.
#[inline(always)]
pub(crate) fn wall_terms<const D: usize>(
    ctx: &Ctx<'_, D>,
    pc: &PairCtx<'_>,
    j: usize,
) -> WallTerms<D> {
    let (i, phi, np) = (pc.i, pc.phi, ctx.np);
    let d = sub(&ctx.x[i], &ctx.x[j]);
    let r2 = norm2(&d);
    // the pair's kernel, η² and r0 (with levels, see levels.rs): r0 a
    // fraction of the pair's mean lattice spacing, not of its h (in a ramp
    // h is up to twice its level's, and an r0 that grew with it repelled
    // the lattice's own first row: 300 m/s in one step at a level's edge
    // on a wall; docs/multi-resolution.md, stop 44)
    let (fk, eta2, r0) = if ctx.levels.multi() {
        let s = 0.5 * (pc.hs + ctx.hs[j]);
        let sc = &ctx.levels.scale;
        let spacing = 0.5 * (sc[ctx.level[i] as usize] + sc[ctx.level[j] as usize]);
        (
            ctx.levels.pair(pc.hs, ctx.hs[j]).f_r2(r2),
            ctx.eta2 * s * s,
            ctx.r0 * spacing,
        )
    } else {
        (ctx.kernel.f_r2(r2), ctx.eta2, ctx.r0)
    };
    let volj = ctx.vol[j];
    let sp = pressure::pair_coefficient(
        ctx.form,
        ctx.levels.multi(),
        pc.voli,
        volj,
        pc.pi,
        ctx.pwall[j * np + phi],
        pc.rhoi,
        pc.rhoi,
        fk,
    );
    let viscous = if !ctx.walls[ctx.kind[j] as usize - 1].slip {
        let sv = viscosity::pair_coefficient(pc.voli, volj, pc.mu_row[phi], fk, r2, eta2);
        let dv = sub(&ctx.v[i], &ctx.v[j]);
        std::array::from_fn(|c| sv * dv[c])
    } else {
        [0.0; D]
    };
    let rep = repulsion::repulsion(r2, r0, pc.lj_d);
    WallTerms {
        pressure: std::array::from_fn(|c| sp * d[c]),
        viscous,
        repulsion: std::array::from_fn(|c| rep * d[c]),
    }
}

/// A wall neighbour j of fluid particle i, added to its force f and its
/// wall acceleration (see [`wall_terms`]).
#[inline(never)]
fn wall_pair<const D: usize>(
    ctx: &Ctx<'_, D>,
    pc: &PairCtx<'_>,
    j: usize,
    f: &mut [f64; D],
    a_wall: &mut [f64; D],
) {
    let t = wall_terms(ctx, pc, j);
    for c in 0..D {
        f[c] += t.pressure[c];
    }
    if !ctx.walls[ctx.kind[j] as usize - 1].slip {
        for c in 0..D {
            f[c] += t.viscous[c];
        }
    }
    for c in 0..D {
        a_wall[c] += t.repulsion[c];
    }
}

crate::lane_dispatch!(unsafe fn pair_sums_with[const D: usize, const PURE: bool, const LEVELS: bool](
    ctx: &Ctx<'_, D>,
    pc: &PairCtx<'_>,
    list: &[u32],
) -> PairSums<D> = pair_sums[D, PURE, LEVELS]);
