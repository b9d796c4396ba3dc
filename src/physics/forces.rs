//! The momentum equation's right-hand side in one gather pass: pressure
//! gradient (5), Morris viscosity (6), CSF surface tension (8)–(10) and a
//! constant body force, and the wall terms of [`crate::boundary::walls`]
//! (dummy-particle pressure and no-slip velocity, repulsion). Particle i reads its neighbours and writes only its
//! own acceleration, so the pass is lock-free and deterministic.

use super::{Model, pressure, viscosity};
use crate::boundary::walls;
use crate::neighbors::NeighborList;
use crate::particles::{FLUID, MAX_PHASES, Particles, is_wall};
use crate::vector::{axpy, dot, norm2, sub};
use rayon::prelude::*;

pub fn force_pass<const D: usize>(p: &mut Particles<D>, nl: &NeighborList, model: &Model) {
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
    let mut mu_pair = [[0.0; MAX_PHASES]; MAX_PHASES];
    for a in 0..np {
        for b in 0..np {
            mu_pair[a][b] = model.visc_mean.combine(model.mu[a], model.mu[b]);
        }
    }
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
            let xi = x[i];
            let vi_ = v[i];
            let (voli, pi, phi) = (vol[i], pr[i], phase[i] as usize);
            let rhoi = rho[i];
            let mu_row = &mu_pair[phi];
            // repulsion strength D = s c_i² of the wall force
            let lj_d = lj * model.eos[phi].c * model.eos[phi].c;
            let mut f = [0.0; D];
            let mut a_wall = [0.0; D];
            let mut gc = [0.0; D];
            let mut cg = [0.0; D];
            // does i sit at an interface?
            let mut iface = false;
            if surface {
                for q in 0..np {
                    iface |= nmag[i * np + q] > 0.0;
                }
            }
            let mut num = [0.0; MAX_PHASES];
            let mut den = [0.0; MAX_PHASES];
            for &j in nl.of(i) {
                let j = j as usize;
                let d = sub(&xi, &x[j]);
                let r2 = norm2(&d);
                // zero beyond the support, without a branch (see Kernel::f_r2)
                let fk = k.f_r2(r2);
                let volj = vol[j];
                axpy(&mut gc, volj * fk, &d);
                let kj = kind[j];
                if is_wall(kj) {
                    // a wall particle: its extrapolated pressure and
                    // velocity, the fluid's density (boundary::walls)
                    let sp = pressure::pair_coefficient(
                        form,
                        voli,
                        volj,
                        pi,
                        pwall[j * np + phi],
                        rhoi,
                        rhoi,
                        fk,
                    );
                    axpy(&mut f, sp, &d);
                    if !walls[kj as usize - 1].slip {
                        let sv = viscosity::pair_coefficient(voli, volj, mu_row[phi], fk, r2, eta2);
                        let dv = sub(&vi_, &v[j]);
                        axpy(&mut f, sv, &dv);
                    }
                    axpy(&mut a_wall, walls::repulsion(r2, r0, lj_d), &d);
                    continue;
                }
                let phj = phase[j] as usize;
                if phj != phi {
                    axpy(&mut cg, fk, &d);
                }
                let sp = pressure::pair_coefficient(form, voli, volj, pi, pr[j], rhoi, rho[j], fk);
                axpy(&mut f, sp, &d);
                let mu = mu_row[phj];
                let sv = viscosity::pair_coefficient(voli, volj, mu, fk, r2, eta2);
                let dv = sub(&vi_, &v[j]);
                axpy(&mut f, sv, &dv);
                if !iface {
                    continue;
                }
                // curvature sums for each interface of i
                for q in 0..np {
                    if nmag[i * np + q] == 0.0 {
                        continue;
                    }
                    // oriented neighbour normal of the (phi | q) interface;
                    // in the per-fluid form the gradient of colour q itself
                    let (sign, idx) = if per_fluid || phj == phi {
                        (1.0, j * np + q)
                    } else if phj == q {
                        (-1.0, j * np + phi)
                    } else {
                        continue;
                    };
                    if nmag[idx] == 0.0 {
                        continue;
                    }
                    let ni = &normal[i * np + q];
                    let nj = &normal[idx];
                    let mut diff = [0.0; D];
                    for c in 0..D {
                        diff[c] = ni[c] - sign * nj[c];
                    }
                    num[q] += dot(&diff, &d) * fk * volj;
                    // tangential part of |r| |∇W| V_j (see surface.rs)
                    let rn = dot(&d, ni);
                    den[q] += fk.abs() * (r2 - rn * rn) * volj;
                }
            }
            let mut best = 0.0;
            *curv_i = 0.0;
            *dom_i = 255;
            for q in 0..np {
                let mag = nmag[i * np + q];
                if mag == 0.0 || den[q] == 0.0 {
                    continue;
                }
                let mut kappa = -(dim - 1.0) * num[q] / den[q];
                if !model.plane_table.is_empty() {
                    // curvature of the interface, not of the level set
                    // through particle i (see surface.rs); the own colour's
                    // normal points the other way (into phase phi)
                    let (frac, side) = if q == phi {
                        (
                            (0..np)
                                .filter(|&m| m != phi)
                                .map(|m| cfrac[i * np + m])
                                .sum(),
                            -1.0,
                        )
                    } else {
                        (cfrac[i * np + q], 1.0)
                    };
                    let dist =
                        crate::kernel::distance_from_fraction(&model.plane_table, k.support, frac);
                    kappa /= (1.0 + side * dist * kappa / (dim - 1.0)).max(0.25);
                }
                let sigma = match &model.phase_sigma {
                    Some(ps) => ps[q],
                    None => model.sigma[phi][q],
                };
                axpy(&mut f, -sigma * kappa * mag * voli, &normal[i * np + q]);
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
}
