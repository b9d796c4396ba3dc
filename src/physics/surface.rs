//! Surface tension by the CSF model of Adami, Hu & Adams (2010), paper
//! eqs. (8)–(10), with one σ per pair of fluids. The measurements behind
//! each choice below are in `docs/surface-tension.md`.
//!
//! **Normal (9).** For particle i of phase a and every other phase k,
//! `n_i^k = (1/V_i) Σ_{j∈k} (V_i² + V_j²) ρ_i/(ρ_i+ρ_j) ∇W_ij`:
//! the gradient of a colour function that is 0 in phase a and 1 in phase k,
//! with Adami's density-weighted inter-particle average. It points from a
//! towards k, and |n| approximates the interface delta function δ_S.
//! A normal is *reliable* when `|n| > ε/h` (ε = [`NORMAL_EPS`]); unreliable
//! normals are set to zero and take no part in the curvature.
//!
//! **Curvature.** The reproducing divergence of the unit normal field of
//! the a|k interface, taken from particle i's side,
//! `κ_i = −(d−1) Σ_j (n̂_i − n̂_j')·∇W_ij V_j / Σ_j |∇W_ij| (|r_ij|² − (r_ij·n̂_i)²)/|r_ij| V_j`,
//! over neighbours with a reliable normal of the same interface
//! (`n̂_j' = n̂_j^k` for j in phase a, `−n̂_j^a` for j in phase k; a third
//! phase does not enter). The denominator is the tangential second moment
//! instead of Adami's isotropic `Σ_j |r_ij||∇W_ij| V_j / d`: the interface
//! band is truncated along the normal, and this is exact for n̂ = r̂ on any
//! support. With this sign κ = +(d−1)/R on the liquid side of a drop.
//! Only neighbours whose normal faces i's enter, with the weight
//! `min(1, max(0, 2 n̂_i·n̂_j'))` (1 within 60°, 0 beyond 90°): where a
//! film or a rim is thinner than the support, the opposite face's normals
//! would read as a bend of 2/e of i's own face (e the thickness), and the
//! Laplace pressure of that false bend pushes the film's liquid into its
//! rim against the tension. Measured on a retracting sheet
//! ([`crate::verify::cases::sheet_retraction`], 2D, ratio 83): its
//! tension 0.16 / 0.18 / 0.69 / 0.81 of 2σ at e = 2 / 4 / 6 / 8 dx with
//! both faces, 0.71 / 0.90 / 0.95 / 0.98 with the same face only; on a
//! drop with R ≥ 2h the normals within a support differ by less than
//! 60° but for the noise of single particles (docs/verification.md,
//! stop 41).
//! Where a rim's radius of curvature is below about 2–3 dx the kernel
//! cannot follow the normal round it: a flattened 3D drop of width 1.3 d
//! (rim radius 1.6 dx at 12 per d) keeps 69 % of its restoring force
//! −σ dA/ds at 12 per d, 92 % at 24 ([`crate::verify::cases::flattened_drop_restoring`]).
//!
//! **Distance correction.** The divergence gives the curvature of the level
//! set through x_i, `(d−1)/(R−δ)` at a depth δ, not that of the interface;
//! with the density-weighted normal almost all the force sits on the heavy
//! side, so the error does not cancel. Each particle estimates δ from the
//! smoothed colour of the other phase, `Σ_{j∈k} V_j W_ij = Φ(δ)` (Φ the
//! kernel's volume fraction beyond a plane,
//! [`crate::kernel::plane_fraction_table`]), and uses
//! `κ_interface = κ_i / (1 + δ κ_i/(d−1))`. It costs shape modes part of
//! their stiffness, since the force still acts 0.7–0.8 dx deep (3D, 12 per
//! d: 0.77 of `−σ dA/ds` on a flattened drop, 0.90 without);
//! `numerics.curvature_distance_correction = false` switches it off
//! (docs/surface-tension.md, "What the correction costs").
//!
//! **Wetting** (static contact angle at walls; the normal correction of
//! Wieth et al. cited by the paper, as in Breinlinger et al. 2013). For a
//! particle of phase a closer than one spacing dx to a wall with a contact
//! angle θ_ab (measured inside a; the distance from the wall's smoothed
//! volume fraction), the unit normal towards b is replaced by
//! `n = sin θ t + cos θ e`: `e = −Σ_w V_w ∇W_iw / |…|` the wall normal
//! into the fluid (any wall shape), `t` the computed normal projected onto
//! the wall plane. The colour gradient includes the wall particles with
//! the colour the wall pass extrapolates into them (a neutral continuation
//! of the fluids), so that the computed normal is meaningful there. Only
//! the first layer is corrected (a thicker band forces the interface
//! straight and squeezes the liquid out along the wall). The wall with the
//! nearest particle decides which angle applies.
//!
//! **Three-fluid contact line** (the paper's normal correction, Figure 3).
//! A particle of fluid a with reliable normals towards fluids b and c sits
//! within a support of a line where a, b and c meet; its two normals should
//! span π − θ_a, θ_a the Neumann angle inside a ([`super::neumann`]). The
//! normal with the weaker support (smaller Σ_{j∈q} V_j W_ij, "the strength
//! of the kernel support") is rotated in the plane of the two to that
//! angle. Where no Neumann triangle exists, the pairwise form imposes the
//! limiting angles; the per-fluid form imposes nothing there (its negative
//! tension of the spreading fluid is the drive).
//!
//! **Per-fluid form with three fluids** (default; `numerics.surface_form =
//! "pairwise"` for the form above). The pair tensions are split into
//! per-fluid tensions, σ_a = (σ_ab + σ_ac − σ_bc)/2 (σ_ab = σ_a + σ_b),
//! and every fluid's colour C_a gets a normal (at a particle of a,
//! −Σ_{q≠a} n^q; elsewhere n^a), a curvature (the reproducing divergence
//! of n̂_a over every neighbour with one) and the force
//! `−Σ_a σ_a κ_a |∇C_a| n̂_a V_i`. For two fluids it is the pairwise force
//! term by term; at a contact line its energy Σ_a σ_a A_a is Σ σ_ab A_ab,
//! so the line forces come out consistently, and the spreading fluid's
//! negative σ_a pulls a film forward. It corrects only the triples that
//! have a Neumann triangle.
//!
//! **Fragments.** A piece of liquid of one or two particles is below the
//! resolution: its colour gradient points wherever the gas around it
//! happens to be thinner, and the non-pairwise CSF force propels it. So a
//! particle with fewer than [`FRAGMENT`] particles of its own fluid in its
//! support has no normals, and a particle sees no interface towards a fluid
//! with fewer than [`FRAGMENT`] particles in its support: a fragment moves
//! with pressure and viscosity alone, which conserve momentum.
//!
//! **Force (10).** `F_i = −σ_ak κ_i n_i^k V_i` (force density −σκ∇C times
//! the particle volume). Both sides of an interface are pushed towards its
//! centre of curvature; integrated across it this gives the Laplace jump
//! σκ. The force is not pairwise antisymmetric, so momentum is conserved
//! only to discretisation accuracy (reported by the tests).
//!
//! **Balance of a closed interface** ([`balance`], `numerics.csf_balance`,
//! default on; a departure from the paper). `∮ σ κ n̂ dA = 0` over any
//! closed surface, so (10) exerts no net force on a drop; the discrete sum
//! `Σ_i F_i` does not vanish where the curvature's error has a fore–aft
//! asymmetry. With two fluids, no wall within a support of the interface
//! and along every axis without a symmetry plane, each fluid's net is taken
//! off it as a uniform acceleration (its momentum only). Why: on the 3D fuel
//! drop the net was +9 to +16 % of the drop's drag force over 0.15–0.37 t*
//! at 12 per d0 (+3 to +6 % at 16), and it propelled a drop at rest
//! (docs/verification.md, stop 38).

use super::Model;
use crate::neighbors::NeighborList;
use crate::particles::{FLUID, MAX_PHASES, Particles, is_wall};
use crate::particles::{PHASE_TAG, WALL_TAG};
use crate::simd::Lanes;
use crate::vector::{axpy, dot, norm2, scale, sub};
use rayon::prelude::*;

/// Form of the CSF force with three fluids (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceForm {
    PerFluid,
    Pairwise,
}

/// Reliability threshold ε of a normal, in units of 1/h.
pub const NORMAL_EPS: f64 = 0.01;

/// Fewest particles of a fluid within a particle's support (itself
/// included, for its own fluid) that make an interface; see the module
/// docs ("Fragments").
pub const FRAGMENT: usize = 3;

/// Computes the colour-gradient normals (9) of every owned particle. A
/// particle of the bulk (its list holds only fluid of its own phase,
/// [`NeighborList::is_pure`]) has none and skips its list.
pub fn normal_pass<const D: usize>(p: &mut Particles<D>, nl: &NeighborList, model: &Model) {
    normal_pass_with(p, nl, model, crate::simd::Impl::chosen());
}

/// [`normal_pass`] with a given lane implementation (all give the same
/// bits; tests compare them).
pub fn normal_pass_with<const D: usize>(
    p: &mut Particles<D>,
    nl: &NeighborList,
    model: &Model,
    lanes: crate::simd::Impl,
) {
    let n = p.n_owned;
    let np = p.nphase;
    let k = model.kernel;
    let eps = NORMAL_EPS / k.h;
    let wetting = !model.wetting.is_empty();
    // distance to the wall from its smoothed volume fraction
    let wall_dist = |phi: f64| {
        if model.plane_table.is_empty() {
            0.0
        } else {
            crate::kernel::distance_from_fraction(&model.plane_table, k.support, phi)
        }
    };
    // the wall particles' extrapolated colour (their cfrac, kept as is)
    let wcol: Vec<f64> = if wetting { p.cfrac.clone() } else { Vec::new() };
    let wcol = &wcol;
    let (x, vol, rho, phase, kind) = (&p.x, &p.vol, &p.rho, &p.phase, &p.kind);
    let tag = &crate::particles::particle_tags(kind, phase);
    nl.check_bounds(x.len());
    for len in [vol.len(), rho.len(), tag.len()] {
        assert_eq!(len, x.len(), "particle arrays of one length");
    }
    assert!(
        lanes.available(),
        "lane implementation {} on this CPU",
        lanes.name()
    );
    let ctx = ColourCtx {
        x,
        vol,
        rho,
        tag,
        kernel: k,
        np,
    };
    p.normal[..n * np]
        .par_chunks_mut(np)
        .zip(p.nmag[..n * np].par_chunks_mut(np))
        .zip(p.cfrac[..n * np].par_chunks_mut(np))
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, ((nrm, mag), cfr))| {
            let xi = x[i];
            let (vi, ai) = (vol[i], phase[i]);
            let vi2 = vi * vi;
            // walls have no colour (and wall particles no normal)
            let mut any = false;
            let fluid_i = kind[i] == crate::particles::FLUID;
            if crate::particles::is_wall(kind[i]) && wetting {
                return;
            }
            // wetting: the wall colour gradient and the nearest wall
            let mut gw = [0.0; D];
            let mut phi_w = 0.0;
            let mut nearest = (f64::INFINITY, 0u8);
            // the bulk (no other fluid, no wall in the list): no colour
            // gradient, nothing to scan
            if fluid_i && nl.is_pure(i) {
                for q in 0..np {
                    nrm[q] = [0.0; D];
                    mag[q] = 0.0;
                    cfr[q] = 0.0;
                }
                return;
            }
            // only neighbours of another phase or walls contribute: they
            // are picked eight at a time (the bulk skips its whole list)
            let list: &[u32] = if fluid_i { nl.of(i) } else { &[] };
            // the fluid neighbours of other phases in lanes, with the
            // count of entries of other fluids or walls (the rest of the
            // within-support list is this particle's own fluid)
            // SAFETY: the CPU has the lanes' instructions (asserted above)
            // and every entry indexes the particle arrays (check_bounds),
            // tags included
            let sums = unsafe { colour_sums_with(lanes, &ctx, i, list) };
            let mut acc = sums.acc;
            let mut col = sums.col;
            let count = sums.count;
            let differing = sums.differing;
            any |= sums.any;
            // wall neighbours (wetting) one by one
            if wetting && sums.any_wall {
                for &j in list {
                    let j = j as usize;
                    if !crate::particles::is_wall(kind[j]) {
                        continue;
                    }
                    let d = sub(&xi, &x[j]);
                    let r2 = norm2(&d);
                    if r2 >= k.support2 {
                        continue;
                    }
                    let r = r2.sqrt();
                    let f = k.f(r);
                    axpy(&mut gw, vol[j] * f, &d);
                    if r2 < nearest.0 {
                        nearest = (r2, kind[j]);
                    }
                    // the colour extrapolated into the wall (wall pass)
                    let vj = vol[j];
                    let c = (vi2 + vj * vj) * 0.5 * f;
                    let w = k.w(r);
                    phi_w += vj * w;
                    for q in 0..np {
                        let cw = wcol[j * np + q];
                        if q != ai as usize && cw > 0.0 {
                            axpy(&mut acc[q], c * cw, &d);
                            col[q] += vj * w * cw;
                            any = true;
                        }
                    }
                }
            }
            // fragments below the resolution carry no interface: a side
            // with fewer than FRAGMENT particles of its fluid in the
            // support (this one included) has no normal (see module docs)
            let own = 1 + list.len().saturating_sub(differing);
            let lone = fluid_i && own < FRAGMENT;
            for q in 0..np {
                cfr[q] = col[q];
                let fragment = lone || (q != ai as usize && (count[q] as usize) < FRAGMENT);
                if !any || fragment {
                    nrm[q] = [0.0; D];
                    mag[q] = 0.0;
                    continue;
                }
                let g = scale(&acc[q], 1.0 / vi);
                let gm = norm2(&g).sqrt();
                if gm > eps {
                    nrm[q] = scale(&g, 1.0 / gm);
                    mag[q] = gm;
                } else {
                    nrm[q] = [0.0; D];
                    mag[q] = 0.0;
                    continue;
                }
                // static contact angle at a wall (see the module docs)
                if nearest.1 != 0 && wall_dist(phi_w) < model.wetting_band {
                    let theta = model.wetting[nearest.1 as usize - 1][ai as usize][q];
                    if theta.is_nan() {
                        continue;
                    }
                    let gwn = norm2(&gw).sqrt();
                    if gwn == 0.0 {
                        continue;
                    }
                    // e: wall normal into the fluid; t: along the wall,
                    // from this phase towards q
                    let e = scale(&gw, -1.0 / gwn);
                    let ne = crate::vector::dot(&nrm[q], &e);
                    let mut t = nrm[q];
                    axpy(&mut t, -ne, &e);
                    let tn = norm2(&t).sqrt();
                    if tn < 1e-3 {
                        continue;
                    }
                    let (s, c) = theta.sin_cos();
                    nrm[q] = std::array::from_fn(|m| s * t[m] / tn + c * e[m]);
                }
            }
            if np >= 3 && any {
                contact_line_correction(model, ai as usize, &col[..np], &mag[..], nrm);
            }
            // per-fluid form: the gradient of the own colour, −Σ_q n^q
            let own = ai as usize;
            if model.phase_sigma.is_some() && fluid_i {
                let mut g = [0.0; D];
                for q in 0..np {
                    if q != own && mag[q] > 0.0 {
                        axpy(&mut g, -mag[q], &nrm[q]);
                    }
                }
                let gm = norm2(&g).sqrt();
                if gm > eps {
                    nrm[own] = scale(&g, 1.0 / gm);
                    mag[own] = gm;
                } else {
                    nrm[own] = [0.0; D];
                    mag[own] = 0.0;
                }
            }
        });
}

/// What the colour sums read of all particles.
struct ColourCtx<'a, const D: usize> {
    x: &'a [[f64; D]],
    vol: &'a [f64],
    rho: &'a [f64],
    /// Phase | wall bit per particle ([`crate::particles::particle_tags`]).
    tag: &'a [i32],
    kernel: crate::kernel::Kernel,
    np: usize,
}

/// The colour-gradient sums (9) of fluid particle i over its fluid
/// neighbours of other phases, per phase q: `acc[q] = Σ_j (V_i² + V_j²)
/// ρ_i/(ρ_i+ρ_j) F_ij x_ij`, `col[q] = Σ_j V_j W_ij` and the count of
/// those neighbours within the support; `differing` counts the entries of
/// another phase or of a wall (the FRAGMENT rule), `any_wall` whether a
/// wall entry was met (walls are added by the caller).
struct ColourSums<const D: usize> {
    acc: [[f64; D]; MAX_PHASES],
    col: [f64; MAX_PHASES],
    count: [u32; MAX_PHASES],
    differing: usize,
    any: bool,
    any_wall: bool,
}

/// [`ColourSums`] of particle i over `list`, eight entries at a time (see
/// [`crate::simd`]); a block with no entry of another phase is skipped
/// after the tag gather. Measured on the 3D bench (64 000 particles, one
/// thread, the fastest of 4 runs alternating): the normal pass 0.0109 →
/// 0.0076 s against the scalar loop over the differing entries it
/// replaced. Wall neighbours stay scalar (they need the wall colour and the
/// nearest wall).
///
/// # Safety
/// Every entry of `list` must index the arrays of `ctx` (all of one
/// length): the gathers read them without bounds checks.
#[inline(always)]
unsafe fn colour_sums<V: Lanes, const D: usize>(
    cpu: crate::simd::Cpu<V>,
    ctx: &ColourCtx<'_, D>,
    i: usize,
    list: &[u32],
) -> ColourSums<D> {
    let k = &ctx.kernel;
    let xi = ctx.x[i];
    let xb = ctx.x.as_ptr() as *const f64;
    let (volb, rhob, tagb) = (ctx.vol.as_ptr(), ctx.rho.as_ptr(), ctx.tag.as_ptr());
    let own_tag = ctx.tag[i];
    let np = ctx.np;
    let mut count = [0u32; MAX_PHASES];
    let mut differing = 0usize;
    let mut any_wall = 0u8;
    let zero = cpu.splat(0.0);
    let mut acc = [[zero; D]; MAX_PHASES];
    let mut col = [zero; MAX_PHASES];
    let vi = cpu.splat(ctx.vol[i]);
    let vi2 = vi.mul(vi);
    let ri = cpu.splat(ctx.rho[i]);
    let support2 = cpu.splat(k.support2);
    // SAFETY (each gather below): the entries of `list` index the
    // arrays (this function's contract)
    crate::for_blocks!(cpu, list, i as u32, |idx, valid| {
        let tag = unsafe { V::gather_i32(tagb, idx) };
        let differ = !V::idx_eq(tag, own_tag) & valid;
        if differ != 0 {
            differing += differ.count_ones() as usize;
            let wall = V::idx_eq(V::idx_and(tag, WALL_TAG), WALL_TAG);
            any_wall |= wall & differ;
            let (d, r2) = unsafe { crate::simd::separations(cpu, &xi, xb, idx) };
            let f = k.f_lanes(r2);
            // within the support and F ≠ 0 (F ≤ 0 everywhere)
            let fluid = differ & !wall & r2.lt(support2) & f.lt(zero);
            if fluid != 0 {
                let (w, _) = k.w_lanes(r2);
                let volj = unsafe { V::gather_at(volb, idx) };
                let rhoj = unsafe { V::gather_at(rhob, idx) };
                let c = volj.mul_add(volj, vi2).mul(ri).div(ri.add(rhoj)).mul(f);
                let vw = volj.mul(w);
                let phj = V::idx_and(tag, PHASE_TAG);
                for q in 0..np {
                    let m = fluid & V::idx_eq(phj, q as i32);
                    if m == 0 {
                        continue;
                    }
                    let cq = c.keep(m);
                    for a in 0..D {
                        acc[q][a] = cq.mul_add(d[a], acc[q][a]);
                    }
                    col[q] = col[q].add(vw.keep(m));
                    count[q] += m.count_ones();
                }
            }
        }
    });
    let mut any = false;
    let mut out_acc = [[0.0; D]; MAX_PHASES];
    let mut out_col = [0.0; MAX_PHASES];
    for q in 0..np {
        if count[q] > 0 {
            any = true;
            out_acc[q] = crate::simd::sums(&acc[q]);
            out_col[q] = col[q].sum();
        }
    }
    ColourSums {
        acc: out_acc,
        col: out_col,
        count,
        differing,
        any,
        any_wall: any_wall != 0,
    }
}

crate::lane_dispatch!(unsafe fn colour_sums_with[const D: usize](
    ctx: &ColourCtx<'_, D>,
    i: usize,
    list: &[u32],
) -> ColourSums<D> = colour_sums[D]);

/// The three-fluid contact-line correction (see the module docs): when
/// particle i of fluid a has reliable normals towards two other fluids b
/// and c, the one with the weaker support (smaller Σ V_j W_ij) is rotated
/// in the plane of the two so that they span π − θ_a, θ_a the Neumann
/// angle inside a. With more than three fluids the two best supported
/// others are used.
fn contact_line_correction<const D: usize>(
    model: &Model,
    a: usize,
    col: &[f64],
    mag: &[f64],
    nrm: &mut [[f64; D]],
) {
    // the two best supported other fluids with a reliable normal
    let (mut b, mut c) = (usize::MAX, usize::MAX);
    for q in 0..col.len() {
        if q == a || mag[q] == 0.0 {
            continue;
        }
        if b == usize::MAX || col[q] > col[b] {
            c = b;
            b = q;
        } else if c == usize::MAX || col[q] > col[c] {
            c = q;
        }
    }
    if c == usize::MAX {
        return;
    }
    let theta = model.contact_line[a][b][c];
    if theta.is_nan() {
        return;
    }
    // b is the trusted normal; rotate c's to the angle γ = π − θ_a from it
    let gamma = std::f64::consts::PI - theta;
    let nt = nrm[b];
    let no = nrm[c];
    let cos_a = dot(&no, &nt);
    let mut u = no;
    axpy(&mut u, -cos_a, &nt);
    let un = norm2(&u).sqrt();
    let (sg, cg) = gamma.sin_cos();
    if un < 1e-9 {
        // parallel or antiparallel: the plane is undefined unless γ is 0 or π
        if sg.abs() < 1e-12 {
            nrm[c] = scale(&nt, cg.signum());
        }
        return;
    }
    nrm[c] = std::array::from_fn(|m| cg * nt[m] + sg * u[m] / un);
}

/// What the curvature sums read: positions, volumes, the tags of
/// [`crate::particles::particle_tags`] and the normals and their
/// magnitudes of the normal pass (`np` per particle).
pub(crate) struct CurvCtx<'a, const D: usize> {
    pub x: &'a [[f64; D]],
    pub vol: &'a [f64],
    pub tag: &'a [i32],
    pub normal: &'a [[f64; D]],
    pub nmag: &'a [f64],
    /// The per-fluid form (see the module docs).
    pub per_fluid: bool,
    pub kernel: crate::kernel::Kernel,
    pub np: usize,
}

/// The curvature sums (10) of interface particle i, for each interface q
/// of i (`nmag[i][q] > 0`): `num[q] = Σ_j (n_i − s n_j)·x_ij F_ij V_j` and
/// `den[q] = Σ_j |F_ij| (r² − (x_ij·n_i)²) V_j` (the tangential part, see the
/// module docs), over the fluid neighbours with a normal of that
/// interface: n_j of colour q (s = 1) where j is of i's phase or the
/// per-fluid form is used, else n_j of colour phi_i (s = −1) where j is of
/// phase q, weighted by `min(1, max(0, 2 n_i · s n_j))` (the same face). Eight
/// neighbours at a time; walls are masked out.
///
/// # Safety
/// Every entry of `list` must index `x`, `vol` and `tag` of `cc`, and
/// `normal` and `nmag` hold `np` entries per particle: the gathers read
/// them without bounds checks.
#[inline(always)]
unsafe fn curvature_sums<V: Lanes, const D: usize>(
    cpu: crate::simd::Cpu<V>,
    cc: &CurvCtx<'_, D>,
    i: usize,
    phi: usize,
    list: &[u32],
) -> ([f64; MAX_PHASES], [f64; MAX_PHASES]) {
    let np = cc.np;
    let xi = cc.x[i];
    let xb = cc.x.as_ptr() as *const f64;
    let nb = cc.normal.as_ptr() as *const f64;
    let magb = cc.nmag.as_ptr();
    let (volb, tagb) = (cc.vol.as_ptr(), cc.tag.as_ptr());
    let active: [bool; MAX_PHASES] = std::array::from_fn(|q| q < np && cc.nmag[i * np + q] != 0.0);
    let zero = cpu.splat(0.0);
    let one = cpu.splat(1.0);
    let mut num = [zero; MAX_PHASES];
    let mut den = [zero; MAX_PHASES];
    // SAFETY (each gather below): the entries of `list` index the
    // arrays (this function's contract)
    crate::for_blocks!(cpu, list, i as u32, |idx, valid| {
        let tag = unsafe { V::gather_i32(tagb, idx) };
        let wall = V::idx_eq(V::idx_and(tag, WALL_TAG), WALL_TAG);
        let phj = V::idx_and(tag, PHASE_TAG);
        let fluid = valid & !wall;
        let (d, r2) = unsafe { crate::simd::separations(cpu, &xi, xb, idx) };
        let fk = cc.kernel.f_lanes(r2);
        let volj = unsafe { V::gather_at(volb, idx) };
        let fv = fk.mul(volj);
        let afv = fk.max0().add(zero.sub(fk).max0()).mul(volj);
        let same = V::idx_eq(phj, phi as i32);
        for q in 0..np {
            if !active[q] {
                continue;
            }
            // lanes reading n_j of colour q (a) or of colour phi (b)
            let a = fluid & if cc.per_fluid { 0xff } else { same };
            let b = fluid & !a & V::idx_eq(phj, q as i32);
            let nidx = V::idx_select(
                a,
                V::idx_scale(idx, np as i32, q as i32),
                V::idx_scale(idx, np as i32, phi as i32),
            );
            let magj = unsafe { V::gather_at(magb, nidx) };
            let m = (a | b) & zero.lt(magj);
            if m == 0 {
                continue;
            }
            let sign = one.keep(a).sub(one.keep(b));
            let ni = &cc.normal[i * np + q];
            let mut dn = zero;
            let mut rn = zero;
            let mut nn = zero;
            for c in 0..D {
                let nj = unsafe { V::gather_at(nb, V::idx_scale(nidx, D as i32, c as i32)) };
                let snj = sign.mul(nj);
                let diff = cpu.splat(ni[c]).sub(snj);
                dn = diff.mul_add(d[c], dn);
                rn = d[c].mul_add(cpu.splat(ni[c]), rn);
                nn = snj.mul_add(cpu.splat(ni[c]), nn);
            }
            // the same face only: weight min(1, max(0, 2 n_i · s n_j))
            // (module docs; continuous, so that round-off stays round-off)
            let w = one.sub(one.sub(nn.add(nn).max0()).max0());
            num[q] = num[q].add(dn.mul(fv).mul(w).keep(m));
            den[q] = den[q].add(afv.mul(r2.sub(rn.mul(rn))).mul(w).keep(m));
        }
    });
    (crate::simd::sums(&num), crate::simd::sums(&den))
}

crate::lane_dispatch!(pub(crate) unsafe fn curvature_sums_with[const D: usize](
    cc: &CurvCtx<'_, D>,
    i: usize,
    phi: usize,
    list: &[u32],
) -> ([f64; MAX_PHASES], [f64; MAX_PHASES]) = curvature_sums[D]);

/// The curvature of interface q of particle i (phase phi) from its sums,
/// `κ = −(d−1) num/den`, then, where the model has the plane table, the
/// distance correction `κ / (1 + side δ κ/(d−1))` (limited below by 1/4)
/// with δ from the smoothed colour `cfrac` of the other side (the module
/// docs: the curvature of the interface, not of the level set through
/// x_i; the own colour's normal points the other way, into phi).
pub(crate) fn interface_curvature(
    model: &Model,
    dim: f64,
    num: f64,
    den: f64,
    q: usize,
    phi: usize,
    cfrac: &[f64],
) -> f64 {
    let mut kappa = -(dim - 1.0) * num / den;
    if model.distance_correction && !model.plane_table.is_empty() {
        let (frac, side) = if q == phi {
            (
                (0..cfrac.len())
                    .filter(|&m| m != phi)
                    .map(|m| cfrac[m])
                    .sum(),
                -1.0,
            )
        } else {
            (cfrac[q], 1.0)
        };
        let dist =
            crate::kernel::distance_from_fraction(&model.plane_table, model.kernel.support, frac);
        kappa /= (1.0 + side * dist * kappa / (dim - 1.0)).max(0.25);
    }
    kappa
}

/// σ of interface q of a particle of phase phi: the per-fluid tension σ_q
/// in the per-fluid form, else the pair's σ_{phi,q}.
pub(crate) fn pair_sigma(model: &Model, phi: usize, q: usize) -> f64 {
    match &model.phase_sigma {
        Some(ps) => ps[q],
        None => model.sigma[phi][q],
    }
}

/// The CSF force (10) of one interface, `F_i = −σ κ |n| n̂ V_i`, as the
/// coefficient of the unit normal n̂.
#[inline(always)]
pub(crate) fn csf_coefficient(sigma: f64, kappa: f64, mag: f64, voli: f64) -> f64 {
    -sigma * kappa * mag * voli
}

/// Removes the net CSF force of the closed interface of two fluids
/// (module docs, "Balance"): after the force pass, with `F_i` the force
/// (10) the pass added to particle i (its one interface), each fluid a's
/// net `N_a = Σ_{i∈a} F_i` over the owned particles of every rank is taken
/// off that fluid as a uniform acceleration, `a_i −= N_a / M_a` (M_a the
/// fluid's mass), along each axis of [`Model::csf_balance`]: the force then
/// changes no fluid's momentum and still shapes the interface as before.
/// Nothing changes with more than two fluids or where a wall particle lies
/// within the support of an interface particle (a contact line: the wall
/// takes the balance). The sums run in storage order on each rank, so the
/// result does not depend on the thread count.
pub fn balance<const D: usize>(p: &mut Particles<D>, nl: &NeighborList, model: &Model) {
    if !model.surface_tension || p.nphase != 2 || !model.csf_balance[..D].iter().any(|&b| b) {
        return;
    }
    let (n, np) = (p.n_owned, p.nphase);
    // per fluid: the net force (D), the mass; then the interface particles
    // next to a wall
    let mut sums = [0.0; 9];
    for i in 0..n {
        if p.kind[i] != FLUID {
            continue;
        }
        let a = p.phase[i] as usize;
        sums[4 * a + 3] += p.m[i];
        // F_i = c n̂ as the force pass computed it (its strongest, here its
        // one, interface)
        let q = p.dominant[i];
        if q == 255 {
            continue;
        }
        let q = q as usize;
        let c = csf_coefficient(
            pair_sigma(model, a, q),
            p.curv[i],
            p.nmag[i * np + q],
            p.vol[i],
        );
        let nh = &p.normal[i * np + q];
        for k in 0..D {
            sums[4 * a + k] += c * nh[k];
        }
        if nl.of(i).iter().any(|&j| is_wall(p.kind[j as usize])) {
            sums[8] += 1.0;
        }
    }
    crate::parallel::world().sum_f64(&mut sums);
    if sums[8] > 0.0 {
        return;
    }
    for i in 0..n {
        if p.kind[i] != FLUID {
            continue;
        }
        let a = p.phase[i] as usize;
        for k in 0..D {
            if model.csf_balance[k] {
                p.a[i][k] -= sums[4 * a + k] / sums[4 * a + 3];
            }
        }
    }
}
