//! Smoothing kernels W(r, h) and their gradients, in 2D and 3D.
//!
//! Two kernels are provided:
//!
//! * **Wendland C2** (default, Wendland 1995; Dehnen & Aly 2012):
//!   `W = α_D (1 - q/2)^4 (2q + 1)`, `q = r/h`, support `2h`,
//!   `α_2 = 7/(4π h²)`, `α_3 = 21/(16π h³)`. It has no pairing instability,
//!   which matters for the long relaxations of droplet cases.
//! * **Quintic spline** (Morris 1997): support `3h`,
//!   `W = α_D [(3-q)^5 - 6(2-q)^5 + 15(1-q)^5]` (each bracket only where
//!   positive), `α_2 = 7/(478π h²)`, `α_3 = 1/(120π h³)`.
//!
//! **Default h = 2 dx for Wendland C2** (DESIGN.md suggested 1.3 dx). Measured:
//! at h = 1.3 dx the lattice sum Σ W V is 1.0105 (2D) and, worse, it changes
//! by ~2 % when a straining flow deforms the lattice, which the equation of
//! state turns into pressure noise ∝ ρc²: the Taylor–Green vortex (Re 100)
//! then loses kinetic energy 4× too fast, more so at larger c. At h = 1.7 dx
//! the decay rate is 3 % off, at 2 dx (with shifting) 0.5 %. The price is
//! ~3.6× more neighbours in 3D than at 1.3 dx.
//!
//! The gradient is returned in the form `∇_i W(x_i - x_j) = F(r) (x_i - x_j)`
//! so that the hot loops never divide by `r` (F is finite at r = 0).

use crate::simd::{Lanes, Real};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Kernel family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    /// Wendland C2, support 2h (default).
    Wendland,
    /// Quintic spline, support 3h.
    Quintic,
}

impl KernelKind {
    /// Support radius in units of h.
    pub fn support_factor(self) -> f64 {
        match self {
            KernelKind::Wendland => 2.0,
            KernelKind::Quintic => 3.0,
        }
    }
    /// The default ratio h/dx for this kernel.
    pub fn default_h_over_dx(self) -> f64 {
        match self {
            KernelKind::Wendland => 2.0,
            KernelKind::Quintic => 1.0,
        }
    }
}

/// A kernel of a given family, smoothing length and dimension, with its
/// normalisation precomputed.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    pub kind: KernelKind,
    pub h: f64,
    pub dim: usize,
    inv_h: f64,
    alpha: f64,
    /// Support radius (2h or 3h).
    pub support: f64,
    /// Square of the support radius.
    pub support2: f64,
}

impl Kernel {
    pub fn new(kind: KernelKind, h: f64, dim: usize) -> Self {
        assert!(dim == 2 || dim == 3, "dimension must be 2 or 3");
        let hd = h.powi(dim as i32);
        let alpha = match (kind, dim) {
            (KernelKind::Wendland, 2) => 7.0 / (4.0 * PI * hd),
            (KernelKind::Wendland, _) => 21.0 / (16.0 * PI * hd),
            (KernelKind::Quintic, 2) => 7.0 / (478.0 * PI * hd),
            (KernelKind::Quintic, _) => 1.0 / (120.0 * PI * hd),
        };
        Kernel {
            kind,
            h,
            dim,
            inv_h: 1.0 / h,
            alpha,
            support: kind.support_factor() * h,
            support2: (kind.support_factor() * h).powi(2),
        }
    }

    /// The normalisation α (W = α w(q)).
    #[inline]
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The Wendland C2 gradient factor `−5 α / h²` of
    /// [`f_lanes`](Self::f_lanes).
    #[inline]
    pub fn fcoef(&self) -> f64 {
        -5.0 * self.alpha * self.inv_h * self.inv_h
    }

    /// W(r); zero beyond the support.
    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        self.w_q(r * self.inv_h)
    }

    /// W at `q = r/h`, zero beyond the support, for one value or eight
    /// lanes alike (the same bits value for value; [`w`](Self::w) and
    /// [`w_r2`](Self::w_r2) are this on f64). No branches: `max(1 − q/2,
    /// 0)` ends the Wendland C2 support, as each bracket's positive part
    /// ends the quintic's. [`w_lanes`](Self::w_lanes) is the variant with
    /// fused multiply-adds of the density pass.
    #[inline(always)]
    pub fn w_q<T: Real>(&self, q: T) -> T {
        let one = q.lit(1.0);
        match self.kind {
            KernelKind::Wendland => {
                let t = one.minus(q.lit(0.5).times(q)).max_zero();
                let t2 = t.times(t);
                q.lit(self.alpha)
                    .times(t2)
                    .times(t2)
                    .times(q.lit(2.0).times(q).plus(one))
            }
            KernelKind::Quintic => {
                let p5 = |x: T| {
                    let x = x.max_zero();
                    let x2 = x.times(x);
                    x2.times(x2).times(x)
                };
                let br = p5(q.lit(3.0).minus(q))
                    .minus(q.lit(6.0).times(p5(q.lit(2.0).minus(q))))
                    .plus(q.lit(15.0).times(p5(one.minus(q))));
                q.lit(self.alpha).times(br)
            }
        }
    }

    /// 1/h.
    #[inline(always)]
    pub fn inv_h(&self) -> f64 {
        self.inv_h
    }

    /// W from the squared distance (see [`w_q`](Self::w_q)).
    #[inline(always)]
    pub fn w_r2(&self, r2: f64) -> f64 {
        self.w_q(r2.sqrt() * self.inv_h)
    }

    /// F(r) such that ∇_i W(x_i - x_j) = F(r) (x_i - x_j); F ≤ 0, zero beyond
    /// the support.
    #[inline(always)]
    pub fn f(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= self.kind.support_factor() {
            return 0.0;
        }
        self.f_q(q)
    }

    /// F at `q = r/h` inside the support, for one value or eight lanes
    /// alike (the same bits value for value; [`f`](Self::f) is this on
    /// f64 with `+0` beyond the support, [`f_lanes`](Self::f_lanes) the
    /// fused variant of the force loop). Wendland C2: `dW/dr = −5 α q t³/h`
    /// with `t = 1 − q/2`, so `F = −5 α t³/h²`. Quintic: `dW/dq = −5 α
    /// [(3−q)⁴ − 6(2−q)⁴ + 15(1−q)⁴]` over `q h²`, and at `q → 0` its limit
    /// `−120 α/h²` (the bracket's second derivative at 0 is
    /// 20[3³ − 6·2³ + 15] = −120, so dW/dq ≈ −120 α q).
    #[inline(always)]
    pub fn f_q<T: Real>(&self, q: T) -> T {
        let one = q.lit(1.0);
        match self.kind {
            KernelKind::Wendland => {
                let t = one.minus(q.lit(0.5).times(q)).max_zero();
                q.lit(-5.0 * self.alpha)
                    .times(t)
                    .times(t)
                    .times(t)
                    .times(q.lit(self.inv_h))
                    .times(q.lit(self.inv_h))
            }
            KernelKind::Quintic => {
                let p4 = |x: T| {
                    let x = x.max_zero();
                    let x2 = x.times(x);
                    x2.times(x2)
                };
                let br = p4(q.lit(3.0).minus(q))
                    .minus(q.lit(6.0).times(p4(q.lit(2.0).minus(q))))
                    .plus(q.lit(15.0).times(p4(one.minus(q))));
                let dwdq = q.lit(-5.0 * self.alpha).times(br);
                dwdq.over(q.times(q.lit(self.h)).times(q.lit(self.h)))
                    .or_where_below(
                        q,
                        1e-12,
                        q.lit(-120.0 * self.alpha * self.inv_h * self.inv_h),
                    )
            }
        }
    }

    /// F from the squared distance, without branches for Wendland C2 (zero
    /// beyond the support through `max(1 − q/2, 0)`): the force and normal
    /// loops then do not mispredict on the list entries in the Verlet skin.
    #[inline(always)]
    pub fn f_r2(&self, r2: f64) -> f64 {
        match self.kind {
            KernelKind::Wendland => self.f_q(r2.sqrt() * self.inv_h),
            KernelKind::Quintic => self.f(r2.sqrt()),
        }
    }

    /// [`w_r2`](Self::w_r2) on eight lanes (see [`crate::simd`]), and the
    /// bit mask of the lanes that can contribute to any pass: inside the
    /// support by `r2 < support²` (the test of the normal and wall passes)
    /// or by `r/h < support/h` (the test inside `w_r2` and
    /// [`f_r2`](Self::f_r2); the two can differ by rounding at the
    /// support's edge). Pairs outside the mask add exactly zero everywhere.
    /// The lane arithmetic is that of [`w`](Self::w) with fused
    /// multiply-adds in the polynomial (see [`crate::simd`]).
    #[inline(always)]
    pub fn w_lanes<V: Lanes>(&self, r2: V) -> (V, u8) {
        let cpu = r2.cpu();
        let q = r2.sqrt().mul(cpu.splat(self.inv_h));
        let within = r2.lt(cpu.splat(self.support2)) | q.lt(cpu.splat(self.kind.support_factor()));
        let one = cpu.splat(1.0);
        let w = match self.kind {
            KernelKind::Wendland => {
                let t = q.mul_add(cpu.splat(-0.5), one).max0();
                let t2 = t.mul(t);
                let p = t2.mul(t2).mul(q.mul_add(cpu.splat(2.0), one));
                cpu.splat(self.alpha).mul(p)
            }
            KernelKind::Quintic => {
                let p5 = |x: V| {
                    let x = x.max0();
                    let x2 = x.mul(x);
                    x2.mul(x2).mul(x)
                };
                let a = p5(cpu.splat(3.0).sub(q));
                let b = p5(cpu.splat(2.0).sub(q));
                let c = p5(one.sub(q));
                let br = a.sub(cpu.splat(6.0).mul(b)).add(cpu.splat(15.0).mul(c));
                cpu.splat(self.alpha).mul(br)
            }
        };
        (w, within)
    }

    /// [`f_r2`](Self::f_r2) on eight lanes (see [`crate::simd`]; `1 − q/2`
    /// by a fused multiply-add).
    #[inline(always)]
    pub fn f_lanes<V: Lanes>(&self, r2: V) -> V {
        let cpu = r2.cpu();
        let q = r2.sqrt().mul(cpu.splat(self.inv_h));
        let one = cpu.splat(1.0);
        match self.kind {
            KernelKind::Wendland => {
                let t = q.mul_add(cpu.splat(-0.5), one).max0();
                let c = -5.0 * self.alpha * self.inv_h * self.inv_h;
                cpu.splat(c).mul(t.mul(t).mul(t))
            }
            KernelKind::Quintic => {
                let p4 = |x: V| {
                    let x = x.max0();
                    let x2 = x.mul(x);
                    x2.mul(x2)
                };
                let a = p4(cpu.splat(3.0).sub(q));
                let b = p4(cpu.splat(2.0).sub(q));
                let c = p4(one.sub(q));
                let br = a.sub(cpu.splat(6.0).mul(b)).add(cpu.splat(15.0).mul(c));
                let dwdq = cpu.splat(-5.0 * self.alpha).mul(br);
                let f = dwdq.div(q.mul(cpu.splat(self.h * self.h)));
                // r → 0: the limit (see `f`)
                let small = q.lt(cpu.splat(1e-12));
                let limit = cpu.splat(-120.0 * self.alpha * self.inv_h * self.inv_h);
                f.keep(!small).add(limit.keep(small))
            }
        }
    }

    /// Wendland C2 W and the contributing lanes (`q < 2`) with each lane's
    /// own 1/h and α: the pair kernels of particles of different sizes
    /// ([`crate::physics::levels`]).
    #[inline(always)]
    pub fn w_lanes_each<V: Lanes>(r2: V, inv_h: V, alpha: V) -> (V, u8) {
        let cpu = r2.cpu();
        let q = r2.sqrt().mul(inv_h);
        let within = q.lt(cpu.splat(2.0));
        let one = cpu.splat(1.0);
        let t = q.mul_add(cpu.splat(-0.5), one).max0();
        let t2 = t.mul(t);
        let p = t2.mul(t2).mul(q.mul_add(cpu.splat(2.0), one));
        (alpha.mul(p), within)
    }

    /// Wendland C2 F (as [`f_lanes`](Self::f_lanes)) with each lane's own
    /// 1/h and gradient factor [`fcoef`](Self::fcoef).
    #[inline(always)]
    pub fn f_lanes_each<V: Lanes>(r2: V, inv_h: V, fcoef: V) -> V {
        let cpu = r2.cpu();
        let q = r2.sqrt().mul(inv_h);
        let t = q.mul_add(cpu.splat(-0.5), cpu.splat(1.0)).max0();
        fcoef.mul(t.mul(t).mul(t))
    }

    /// dW/dr (≤ 0).
    #[inline(always)]
    pub fn dwdr(&self, r: f64) -> f64 {
        self.f(r) * r
    }
}

/// Fraction of the kernel's volume beyond a plane at distance `d` from its
/// centre, tabulated at `n + 1` points d = 0 … support: Φ(0) = 1/2,
/// Φ(support) = 0. For a particle at distance d from a flat interface the
/// smoothed colour of the other side is Φ(d).
pub fn plane_fraction_table(k: &Kernel, n: usize) -> Vec<f64> {
    let s = k.support;
    let m = 400; // quadrature points per axis
    let hx = s / m as f64;
    // w1(x): the kernel integrated over the plane at distance x
    let w1: Vec<f64> = (0..=m)
        .map(|a| {
            let x = a as f64 * hx;
            let mut sum = 0.0;
            for b in 0..m {
                let rho = (b as f64 + 0.5) * hx;
                let w = k.w((x * x + rho * rho).sqrt());
                sum += if k.dim == 2 {
                    2.0 * w * hx
                } else {
                    2.0 * std::f64::consts::PI * rho * w * hx
                };
            }
            sum
        })
        .collect();
    // cumulative integral from x to s (trapezoid), normalised so Φ(0) = 1/2
    let mut cum = vec![0.0; m + 1];
    for a in (0..m).rev() {
        cum[a] = cum[a + 1] + 0.5 * (w1[a] + w1[a + 1]) * hx;
    }
    let norm = 0.5 / cum[0];
    (0..=n)
        .map(|t| {
            let x = s * t as f64 / n as f64;
            let fa = x / hx;
            let a = (fa.floor() as usize).min(m - 1);
            let f = fa - a as f64;
            norm * (cum[a] * (1.0 - f) + cum[a + 1] * f)
        })
        .collect()
}

/// Inverse of the tabulated Φ: the distance to the interface of a particle
/// whose smoothed colour of the other side is `c` (0 for c ≥ 1/2, the
/// support for c ≤ 0).
pub fn distance_from_fraction(table: &[f64], support: f64, c: f64) -> f64 {
    let n = table.len() - 1;
    if c >= table[0] {
        return 0.0;
    }
    if c <= 0.0 {
        return support;
    }
    // table is decreasing: find t with table[t] ≥ c > table[t+1]
    let (mut lo, mut hi) = (0usize, n);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if table[mid] >= c { lo = mid } else { hi = mid }
    }
    let f = (table[lo] - c) / (table[lo] - table[hi]).max(1e-300);
    support * (lo as f64 + f) / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_fraction_is_half_at_the_centre_and_monotone() {
        for dim in [2, 3] {
            let k = Kernel::new(KernelKind::Wendland, 1.0, dim);
            let t = plane_fraction_table(&k, 128);
            assert!((t[0] - 0.5).abs() < 1e-12 && t[128].abs() < 1e-9);
            assert!(t.windows(2).all(|w| w[1] <= w[0]));
            let d = distance_from_fraction(&t, k.support, t[40]);
            assert!((d - 40.0 / 128.0 * k.support).abs() < 1e-9);
        }
    }

    #[test]
    fn branch_free_w_matches_w() {
        for &kind in &[KernelKind::Wendland, KernelKind::Quintic] {
            let k = Kernel::new(kind, 0.7, 3);
            for i in 0..200 {
                let r = 1.2 * k.support * i as f64 / 200.0;
                assert!(
                    (k.w_r2(r * r) - k.w(r)).abs() <= 1e-14 * k.w(0.0),
                    "{kind:?} r={r}"
                );
            }
        }
    }

    #[test]
    fn wendland_gradient_matches_finite_difference() {
        for &kind in &[KernelKind::Wendland, KernelKind::Quintic] {
            for dim in [2, 3] {
                let k = Kernel::new(kind, 0.7, dim);
                for i in 1..50 {
                    let r = k.support * i as f64 / 50.0;
                    let e = 1e-6;
                    let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                    assert!(
                        (fd - k.dwdr(r)).abs() < 1e-6 * k.w(0.0) / k.h,
                        "{kind:?} {dim} r={r}"
                    );
                }
            }
        }
    }
}
