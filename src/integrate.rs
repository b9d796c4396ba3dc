//! Time integration: kick-drift-kick (velocity Verlet), second order, with
//! the adaptive time step of DESIGN.md.
//!
//! One step: `v += dt/2 a; x += dt v;` neighbour refresh; evaluate ρ, p, n,
//! κ and a at the new positions (the viscous term sees the half-step
//! velocity); `v += dt/2 a`. Then the next dt is the minimum of
//!
//! * acoustic: `C_cfl h / (c_max + |v|_max)`, C_cfl = 0.25 by default,
//! * viscous: `0.125 h² / ν_max`,
//! * capillary (Brackbill): `0.25 sqrt(ρ̄ h³ / (2π σ))` for every pair of
//!   phases, ρ̄ the pair's mean density,
//! * body force / acceleration: `0.25 sqrt(h / |a|_max)`,
//!
//! and never grows by more than 5 % per step (smooth changes keep the
//! scheme's second order).

use crate::particles::{FLUID, Particles};
use crate::physics::Model;
use crate::vector::norm2;
use rayon::prelude::*;
use serde::Serialize;

/// Which criterion set the time step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum DtLimit {
    Acoustic,
    Viscous,
    Capillary,
    Acceleration,
    Growth,
    User,
}

/// Time-step controller settings.
#[derive(Clone, Copy, Debug)]
pub struct DtControl {
    pub cfl: f64,
    pub max_dt: f64,
    /// A constant step instead of the stability limits (`numerics.fixed_dt`).
    pub fixed_dt: Option<f64>,
}

/// The stable time step for the current state.
pub fn stable_dt<const D: usize>(
    p: &Particles<D>,
    model: &Model,
    ctl: &DtControl,
) -> (f64, DtLimit) {
    if let Some(dt) = ctl.fixed_dt {
        return (dt, DtLimit::User);
    }
    let n = p.n_owned;
    let h = model.kernel.h;
    let (v2, a2) = p.v[..n]
        .par_iter()
        .zip(p.a[..n].par_iter())
        .zip(p.kind[..n].par_iter())
        .map(|((v, a), &k)| {
            if k == FLUID {
                (norm2(v), norm2(a))
            } else {
                (0.0, 0.0)
            }
        })
        .reduce(|| (0.0, 0.0), |x, y| (x.0.max(y.0), x.1.max(y.1)));
    // the largest over all ranks: every rank takes the same step
    let mut m = [v2, a2];
    crate::parallel::world().max_f64(&mut m);
    let [v2, a2] = m;
    let c_max = model.eos.iter().map(|e| e.c).fold(0.0, f64::max);
    let mut best = (ctl.cfl * h / (c_max + v2.sqrt()), DtLimit::Acoustic);
    let mut consider = |dt: f64, lim: DtLimit| {
        if dt < best.0 {
            best = (dt, lim);
        }
    };
    for (e, mu) in model.eos.iter().zip(&model.mu) {
        if *mu > 0.0 {
            consider(0.125 * h * h * e.rho0 / mu, DtLimit::Viscous);
        }
    }
    let np = model.nphase();
    for a in 0..np {
        for b in a + 1..np {
            let s = model.sigma[a][b];
            if s > 0.0 {
                let rho = 0.5 * (model.eos[a].rho0 + model.eos[b].rho0);
                consider(
                    0.25 * (rho * h * h * h / (2.0 * std::f64::consts::PI * s)).sqrt(),
                    DtLimit::Capillary,
                );
            }
        }
    }
    if a2 > 0.0 {
        consider(0.25 * (h / a2.sqrt()).sqrt(), DtLimit::Acceleration);
    }
    consider(ctl.max_dt, DtLimit::User);
    best
}

/// v += s a for the owned fluid particles (walls are not integrated).
pub fn kick<const D: usize>(p: &mut Particles<D>, s: f64) {
    let n = p.n_owned;
    p.v[..n]
        .par_iter_mut()
        .zip(p.a[..n].par_iter())
        .zip(p.kind[..n].par_iter())
        .with_min_len(4096)
        .filter(|(_, kind)| **kind == FLUID)
        .for_each(|((v, a), _)| {
            for k in 0..D {
                v[k] += s * a[k];
            }
        });
}

/// x += dt v for the owned fluid particles (sliding walls keep their
/// place, see [`crate::boundary::walls`]; buffer particles are moved by
/// their open boundary, [`crate::boundary::open::OpenBoundaries::transfer`]).
pub fn drift<const D: usize>(p: &mut Particles<D>, dt: f64) {
    let n = p.n_owned;
    p.x[..n]
        .par_iter_mut()
        .zip(p.v[..n].par_iter())
        .zip(p.kind[..n].par_iter())
        .with_min_len(4096)
        .filter(|(_, kind)| **kind == FLUID)
        .for_each(|((x, v), _)| {
            for k in 0..D {
                x[k] += dt * v[k];
            }
        });
}

/// Rigid fluids: every owned particle of a phase with `rigid[phase]` takes
/// the phase's mass-weighted mean velocity (summed over all ranks). Called
/// after each kick, it makes the phase translate as one body under the
/// sum of the forces on its particles (the internal ones cancel pair by
/// pair), with momentum conserved; no rotation (a drop on the channel's
/// axis feels no torque by symmetry). A diagnostic: the drop made rigid,
/// whose drag is compared with a rigid sphere's of wall particles.
pub fn rigid<const D: usize>(p: &mut Particles<D>, rigid: &[bool; crate::particles::MAX_PHASES]) {
    let np = p.nphase;
    if !rigid[..np].iter().any(|&r| r) {
        return;
    }
    let n = p.n_owned;
    // Σ m v and Σ m per phase, in order (the same bits on any thread count)
    let mut sums = vec![0.0; np * (D + 1)];
    for i in 0..n {
        let ph = p.phase[i] as usize;
        if p.kind[i] != FLUID || !rigid[ph] {
            continue;
        }
        let s = &mut sums[ph * (D + 1)..(ph + 1) * (D + 1)];
        for k in 0..D {
            s[k] += p.m[i] * p.v[i][k];
        }
        s[D] += p.m[i];
    }
    crate::parallel::world().sum_f64(&mut sums);
    for i in 0..n {
        let ph = p.phase[i] as usize;
        if p.kind[i] != FLUID || !rigid[ph] {
            continue;
        }
        let s = &sums[ph * (D + 1)..(ph + 1) * (D + 1)];
        if s[D] > 0.0 {
            p.v[i] = std::array::from_fn(|k| s[k] / s[D]);
        }
    }
}
