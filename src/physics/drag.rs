//! The force the fluid exerts on each obstacle (a box or ball wall inside
//! the domain): the drag and lift of rigid bodies, for the aerodynamics
//! verification (circle and sphere in a channel).
//!
//! The wall terms of [`super::forces`] are antisymmetric pair forces, so
//! the force on the body is the reaction of the forces its wall particles
//! exert on the fluid: `F_body = −Σ_i Σ_{j∈body} (F_ij^p + F_ij^v + m_i
//! a_ij^rep)`, summed over the fluid particles i, split into the pressure
//! part (5) with the extrapolated wall pressure, the viscous part (6) with
//! the no-slip wall velocity, and the repulsion. The same function
//! ([`super::forces::wall_terms`]) computes the pair terms here and in the
//! force pass, so the two agree to round-off. On a symmetry plane the force
//! is that on the part of the body inside the domain (a quarter sphere on
//! a quarter domain).

use super::Model;
use super::forces::{Ctx, PairCtx, mu_pairs, wall_terms};
use crate::neighbors::NeighborList;
use crate::particles::{FLUID, Particles};
use rayon::prelude::*;

/// The force [N in 3D, N/m in 2D] of the fluid on one obstacle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyForce {
    pub pressure: [f64; 3],
    pub viscous: [f64; 3],
    pub repulsion: [f64; 3],
}

impl BodyForce {
    pub fn total(&self) -> [f64; 3] {
        std::array::from_fn(|c| self.pressure[c] + self.viscous[c] + self.repulsion[c])
    }
}

/// The force on every wall `w` with `obstacle[w]` (index = particle kind −
/// 1), summed over all ranks; the others get zero. `nl` is the
/// within-support list of the last evaluation, whose wall pressures and
/// velocities are current.
pub fn obstacle_forces<const D: usize>(
    p: &Particles<D>,
    nl: &NeighborList,
    model: &Model,
    obstacle: &[bool],
) -> Vec<BodyForce> {
    let nw = obstacle.len();
    if !obstacle.iter().any(|&o| o) {
        return vec![BodyForce::default(); nw];
    }
    let np = p.nphase;
    let mu_pair = mu_pairs(model, np);
    let ctx = Ctx::new(p, model, &[]);
    let (kind, phase) = (&p.kind, &p.phase);
    let mut out = vec![BodyForce::default(); nw];
    for (w, sum) in out.iter_mut().enumerate() {
        if !obstacle[w] {
            continue;
        }
        let body = w as u8 + 1;
        // per particle, collected in order and summed in order: the same
        // bits on any number of threads
        let per: Vec<BodyForce> = (0..p.n_owned)
            .into_par_iter()
            .with_min_len(1024)
            .filter(|&i| kind[i] == FLUID && !nl.is_pure(i))
            .filter_map(|i| {
                let phi = phase[i] as usize;
                let c = model.eos[phi].c;
                let pc = PairCtx {
                    i,
                    phi,
                    voli: p.vol[i],
                    pi: p.p[i],
                    rhoi: p.rho[i],
                    mu_row: &mu_pair[phi],
                    lj_d: model.wall_strength * c * c,
                    hs: p.hs[i],
                };
                let mut f = BodyForce::default();
                let mut any = false;
                for &j in nl.of(i) {
                    if kind[j as usize] != body {
                        continue;
                    }
                    any = true;
                    let t = wall_terms(&ctx, &pc, j as usize);
                    for c in 0..D {
                        f.pressure[c] -= t.pressure[c];
                        f.viscous[c] -= t.viscous[c];
                        f.repulsion[c] -= p.m[i] * t.repulsion[c];
                    }
                }
                any.then_some(f)
            })
            .collect();
        for f in &per {
            add(sum, f);
        }
    }
    let mut flat: Vec<f64> = out
        .iter()
        .flat_map(|f| f.pressure.into_iter().chain(f.viscous).chain(f.repulsion))
        .collect();
    crate::parallel::world().sum_f64(&mut flat);
    flat.chunks(9)
        .map(|c| BodyForce {
            pressure: [c[0], c[1], c[2]],
            viscous: [c[3], c[4], c[5]],
            repulsion: [c[6], c[7], c[8]],
        })
        .collect()
}

fn add(s: &mut BodyForce, f: &BodyForce) {
    for c in 0..3 {
        s.pressure[c] += f.pressure[c];
        s.viscous[c] += f.viscous[c];
        s.repulsion[c] += f.repulsion[c];
    }
}
