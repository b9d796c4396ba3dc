//! Density by summation, paper eq. (4): `ρ_i = m_i Σ_j W_ij`.
//!
//! This is the number-density form of Hu & Adams (2006): the particle volume
//! is `V_i = 1 / Σ_j W_ij` and `ρ_i = m_i / V_i`, so a density jump of 1:100
//! across an interface is represented sharply (no smearing of mass into the
//! light phase). The sum includes the particle itself. Pressure follows from
//! the fluid's Tait law (7) in the same pass. Wall particles count in the
//! sum like fluid ones (a complete support at the wall); their own values
//! come from [`crate::boundary::walls::wall_pass`].

use super::Model;
use crate::neighbors::NeighborList;
use crate::particles::{FLUID, Particles};
use crate::vector::{norm2, sub};
use rayon::prelude::*;

pub fn density_pass<const D: usize>(p: &mut Particles<D>, nl: &NeighborList, model: &Model) {
    let n = p.n_owned;
    let w0 = model.kernel.w(0.0);
    let k = model.kernel;
    let x = &p.x;
    let m = &p.m;
    let phase = &p.phase;
    let kind = &p.kind;
    let (rho, rest) = (&mut p.rho[..n], (&mut p.vol[..n], &mut p.p[..n]));
    let (vol, pres) = rest;
    rho.par_iter_mut()
        .zip(vol.par_iter_mut())
        .zip(pres.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, ((rho_i, vol_i), p_i))| {
            if kind[i] != FLUID {
                // wall particles keep their lattice volume; their pressure
                // comes from the wall pass
                return;
            }
            let xi = x[i];
            let mut s = w0;
            for &j in nl.of(i) {
                let r2 = norm2(&sub(&xi, &x[j as usize]));
                s += k.w_r2(r2);
            }
            *vol_i = 1.0 / s;
            *rho_i = m[i] * s;
            *p_i = model.eos[phase[i] as usize].pressure(*rho_i) + model.p_background;
        });
}
