//! Particles of different sizes: the resolution levels of multi-resolution
//! SPH (issue 20; where particles change level: [`crate::refine`]).
//!
//! A particle of level l has the spacing `dx·2^l` and the lattice volume
//! `V0·2^(D l)` of the case's `dx` and `V0 = dx^D` (its mass follows from
//! its volume and density), and its own smoothing length `h_i = h s_i`.
//!
//! * **Smoothing length.** `s_i = 2^l` inside a level's region, rising
//!   linearly to the next level's `2^(l+1)` over a transition band of
//!   `transition` smoothing lengths of level l inside the region's edge, so
//!   that h is continuous where the levels meet (`refinement.ramp_inside`
//!   < 1 moves part of the band outside, onto the coarser level's
//!   particles: cheaper, as the fine particles with a large h have up to 8
//!   times a uniform particle's neighbours, but less accurate at the edge;
//!   docs/multi-resolution.md, stop 37). Why: with h jumping by 2
//!   at the boundary, no symmetric pair kernel is a partition of unity
//!   there (the two sides integrate different kernels), and the summation
//!   density and the pressure term's zeroth-order part `2 p_i V_i Σ_j V_j
//!   ∇W_ij` pushed the particles into clumps and gaps: Poiseuille flow
//!   across two levels at 40 per H (fine half) had rows of 17 and 27
//!   particles instead of 24, densities 0.953–1.024 and an L2 error of 5.2
//!   % (1.6 % at 20 per H); with one h for all, rows intact, densities
//!   within 0.6 % (docs/multi-resolution.md). A particle's s follows its
//!   position (re-set every step by [`crate::refine::Refiner::set_h`]).
//! * **Pair kernel.** A pair interacts with the kernel of the mean
//!   smoothing length, `W_ij = W(r_ij, (h_i + h_j)/2)`: symmetric in i and
//!   j, so every pair force stays antisymmetric and momentum is conserved
//!   pair by pair (the "mean h" of Vacondio et al. 2013).
//! * **Density: the continuity equation** (`numerics.density =
//!   "continuity"`, the default with levels and one fluid; with more,
//!   `"continuity-gas"`: in the gas only, (4) in the other fluids, which
//!   stay at the finest level; [`super::density::continuity_pass`]):
//!   ρ is advanced by the renormalised velocity divergence with a δ-SPH
//!   diffusion term, and a split or merge hands it on unchanged (children
//!   take the parent's ρ, a merged particle the mass-weighted mean).
//!   Masses are the lattice's, `ρ V0_i`. Why: the summation (4) over two
//!   lattices is a quadrature whose error near their edge (about 1 % at
//!   h = 2 dx, the same at every resolution) jumps wherever a particle is
//!   split or merged, and each jump sent a pressure pulse of about ρU² at
//!   c = 10 U (flow through a refined band: 1.47 ρU² by summation, 0.005 by
//!   continuity; docs/multi-resolution.md).
//! * **Summation density (4)** (`numerics.density = "summation"`) in the
//!   gather form with the particle's own h, `σ_i = Σ_j W(r_ij, h_i)
//!   V0_j/V0_i / B(h_i/dx_i)`, `V_i = 1/σ_i`, `ρ_i = m_i σ_i`: each
//!   neighbour counts by its lattice volume relative to the particle's own,
//!   the own h because with the mean h the sum depends on the neighbours'
//!   h, B the regular lattice's `Σ W V0` at that h/dx
//!   ([`Levels::lattice_bias`]). The list entry of a pair is kept by the
//!   pair kernel's support (both forms).
//! * **Pressure (5)** in the paper's form `V_i V_j (p_i + p_j)`
//!   (`numerics.pressure_form = "colagrossi"`, the default with levels and
//!   one fluid), or the split and density-weighted forms with the volume
//!   factor `2 V_i V_j` ([`super::pressure::weighted_levels_of`], the
//!   default with more fluids): `(V_i² + V_j²) p̃` weighs a neighbour by
//!   its own volume squared, which for a constant pressure leaves a net
//!   force where volumes differ (a static two-level box, 2D, 40/20 per
//!   unit: speeds up to 0.085 c with it, 0.025 c with (5)).
//! * **The rest** (viscosity (6), walls, shifting) takes the pair kernel
//!   and each particle's own volume, which those terms already carry per
//!   particle; η scales with the pair's h, the wall repulsion's r0 with
//!   the pair's mean lattice spacing (a ramp's h would repel the lattice's
//!   own first row), the
//!   shifting coefficient and cap with the particle's. With the continuity
//!   density the shifting acts in every direction at the level edges too;
//!   with the summation density only along them ([`crate::refine`]).
//!
//! The time step is the finest level's (one global step). With one level
//! every pass takes its uniform path, bit for bit the code without levels.

use crate::kernel::{Kernel, KernelKind};
use crate::simd::Lanes;

/// Largest number of resolution levels.
pub const MAX_LEVELS: usize = 4;

/// The levels of a case.
#[derive(Clone, Debug)]
pub struct Levels {
    /// Number of levels; 1 is a uniform resolution.
    pub count: usize,
    /// The case's kernel (level 0, s = 1).
    pub base: Kernel,
    /// `V0_b / V0_a = 2^(D (b − a))`, the weight of a neighbour of level b
    /// in the summation density of a particle of level a.
    pub ratio: [[f64; MAX_LEVELS]; MAX_LEVELS],
    /// 2^l: the spacing of level l relative to the case's.
    pub scale: [f64; MAX_LEVELS],
    /// The kernel's normalisation without h: `α = norm / h^D`.
    norm: f64,
    /// The case's h/dx (level 0, hs = 1).
    pub h_over_dx: f64,
    /// `Σ_n W(|n| dx, r dx) dx^D` over the regular lattice at `r = h/dx =
    /// 1 + k/100`, k < 401 (see [`Levels::lattice_sum`]); empty with one
    /// level.
    lattice: Vec<f64>,
}

impl Levels {
    /// The levels 0..count of the case's kernel `k`.
    pub fn new(k: &Kernel, count: usize, h_over_dx: f64) -> Self {
        assert!(
            (1..=MAX_LEVELS).contains(&count),
            "1 to {MAX_LEVELS} levels"
        );
        assert!(
            count == 1 || k.kind == KernelKind::Wendland,
            "resolution levels need the Wendland kernel"
        );
        let scale: [f64; MAX_LEVELS] = std::array::from_fn(|l| (1u32 << l) as f64);
        Levels {
            count,
            base: *k,
            ratio: std::array::from_fn(|a| {
                std::array::from_fn(|b| (scale[b] / scale[a]).powi(k.dim as i32))
            }),
            scale,
            norm: k.alpha() * k.h.powi(k.dim as i32),
            h_over_dx,
            lattice: if count > 1 {
                (0..401)
                    .map(|i| lattice_sum(k.kind, k.dim, 1.0 + i as f64 / 100.0))
                    .collect()
            } else {
                Vec::new()
            },
        }
    }

    /// The summation density's bias `Σ_j W_ij V0` on a regular lattice of
    /// the particle's own spacing at its h (level `l`, factor `hs`):
    /// 1.0012 at h/dx = 2, 1.00004 at 4 (2D), interpolated in a table.
    pub fn lattice_bias(&self, l: u8, hs: f64) -> f64 {
        let r = self.h_over_dx * hs / self.scale[l as usize];
        let t = ((r - 1.0) * 100.0).clamp(0.0, 400.0);
        let i = (t as usize).min(399);
        let f = t - i as f64;
        self.lattice[i] * (1.0 - f) + self.lattice[i + 1] * f
    }

    /// Whether there is more than one level.
    #[inline]
    pub fn multi(&self) -> bool {
        self.count > 1
    }

    /// The largest pair support (the neighbour search's radius).
    #[inline]
    pub fn max_support(&self) -> f64 {
        self.base.support * self.scale[self.count - 1]
    }

    /// The kernel of a pair of particles of smoothing-length factors
    /// `si`, `sj` (one level: the case's kernel).
    #[inline]
    pub fn pair(&self, si: f64, sj: f64) -> Kernel {
        if !self.multi() {
            return self.base;
        }
        Kernel::new(
            self.base.kind,
            self.base.h * (0.5 * (si + sj)),
            self.base.dim,
        )
    }

    /// The pair kernel's `F(r)` (∇W = F (x_i − x_j)) from `r²`, and the
    /// pair's h, for smoothing-length factors `si`, `sj` (Wendland C2, which
    /// levels require); F = 0 beyond the support.
    #[inline]
    pub fn pair_f(&self, si: f64, sj: f64, r2: f64) -> (f64, f64) {
        let h = self.base.h * (0.5 * (si + sj));
        if r2 >= 4.0 * h * h {
            return (0.0, h);
        }
        let inv_h = 1.0 / h;
        let t = 1.0 - 0.5 * r2.sqrt() * inv_h;
        let ih2 = inv_h * inv_h;
        let alpha = if self.base.dim == 3 {
            self.norm * ih2 * inv_h
        } else {
            self.norm * ih2
        };
        (-5.0 * alpha * t * t * t * ih2, h)
    }

    /// The pair kernels' constants on lanes, from the pairs' mean factor
    /// `s = (s_i + s_j)/2`: (1/h, α, −5α/h²) of the Wendland C2 kernel of
    /// smoothing length `h s` (see [`Kernel::w_lanes_each`] and
    /// [`Kernel::f_lanes_each`]).
    #[inline(always)]
    pub fn lanes<V: Lanes, const D: usize>(&self, s: V) -> (V, V, V) {
        let cpu = s.cpu();
        let inv_h = cpu.splat(1.0).div(s.mul(cpu.splat(self.base.h)));
        let ih2 = inv_h.mul(inv_h);
        let ihd = if D == 3 { ih2.mul(inv_h) } else { ih2 };
        let alpha = cpu.splat(self.norm).mul(ihd);
        (inv_h, alpha, cpu.splat(-5.0).mul(alpha).mul(ih2))
    }
}

/// `Σ_n W(|n|, r)` over the integer lattice of dimension `dim` (h = r).
fn lattice_sum(kind: KernelKind, dim: usize, r: f64) -> f64 {
    let k = Kernel::new(kind, r, dim);
    let m = k.support.ceil() as i64;
    let mut s = 0.0;
    for a in -m..=m {
        for b in -m..=m {
            if dim == 2 {
                s += k.w(((a * a + b * b) as f64).sqrt());
            } else {
                for c in -m..=m {
                    s += k.w(((a * a + b * b + c * c) as f64).sqrt());
                }
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With one level the pair kernel is the case's; with several, the
    /// kernel of the mean h, normalised at every h.
    #[test]
    fn pair_kernels() {
        let k = Kernel::new(KernelKind::Wendland, 0.02, 3);
        assert_eq!(Levels::new(&k, 1, 2.0).pair(1.0, 2.0).h, k.h);
        let l = Levels::new(&k, 3, 2.0);
        assert_eq!(l.pair(1.0, 1.0).h, k.h);
        assert_eq!(l.pair(2.0, 4.0).h, 0.02 * 3.0);
        assert_eq!(l.ratio[0][1], 8.0);
        assert_eq!(l.ratio[2][0], 1.0 / 64.0);
        for s in [1.0, 1.5, 3.0] {
            let kk = l.pair(s, s);
            let n = 400;
            let dr = kk.support / n as f64;
            let m: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    4.0 * std::f64::consts::PI * r * r * kk.w(r) * dr
                })
                .sum();
            assert!((m - 1.0).abs() < 1e-4, "∫W = {m} at h·{s}");
            // the lanes' constants agree with the scalar kernel's
            let cpu = crate::simd::Cpu::<crate::simd::Portable>::detect().unwrap();
            let (ih, a, fc) = l.lanes::<crate::simd::Portable, 3>(cpu.splat(s));
            let ih = ih.to_array()[0];
            let (a, fc) = (a.to_array()[0], fc.to_array()[0]);
            assert!((ih * kk.h - 1.0).abs() < 1e-14);
            assert!((a / kk.alpha() - 1.0).abs() < 1e-13);
            assert!((fc / kk.fcoef() - 1.0).abs() < 1e-13);
        }
    }
}
