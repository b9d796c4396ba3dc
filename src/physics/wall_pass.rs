//! The wall pass (Adami, Hu & Adams 2012, eqs. 22–28): each wall
//! particle's pressure `p_w = (Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf)
//! / Σ_f W_wf` and velocity extrapolated from the fluid around it. The
//! walls' geometry, motion, wetting and the choices behind this pass are
//! documented in [`crate::boundary::walls`]; the pair terms that use its
//! values are in [`super::forces`]. It is a pass over the particles with
//! the model, so it lives with the other passes; [`WallState`], what it
//! and the pair terms read of a wall, is made by the boundary module
//! (above the physics) from a wall's spec.

use super::Model;
use crate::geometry::WallGeometry;
use crate::neighbors::NeighborList;
use crate::particles::{MAX_PHASES, Particles, is_wall};
use crate::vector::{norm2, sub};
use rayon::prelude::*;

/// What the physics passes need of a wall at the current time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallState {
    pub velocity: [f64; 3],
    pub slip: bool,
    /// The geometry in three components (a 2D case's padded), for the
    /// side of an obstacle a wall particle extrapolates from.
    pub geometry: WallGeometry<3>,
}

/// The wall pass: extrapolated pressure and velocity of every owned wall
/// particle from the fluid (and buffer) particles around it (Adami et al.
/// 2012). Runs after the density and open-boundary passes (their p, ρ, v
/// and the halo's fresh).
pub fn wall_pass<const D: usize>(p: &mut Particles<D>, nl: &NeighborList, model: &Model) {
    if model.walls.is_empty() {
        return;
    }
    let n = p.n_owned;
    let k = model.kernel;
    let lv = &model.levels;
    let mut g = [0.0; D];
    g.copy_from_slice(&model.body_force[..D]);
    let (x, rho, kind, pf, vf, phase) = (&p.x, &p.rho, &p.kind, &p.p, &p.v, &p.phase);
    let (level, hs) = (&p.level, &p.hs);
    let wetting = !model.wetting.is_empty();
    // wall entries are written, fluid entries read: gather into a buffer
    type WallValues<const D: usize> = (usize, f64, [f64; D], [f64; MAX_PHASES], [f64; MAX_PHASES]);
    let out: Vec<WallValues<D>> = (0..n)
        .into_par_iter()
        .with_min_len(256)
        .filter(|&i| is_wall(kind[i]))
        .map(|i| {
            let state = &model.walls[kind[i] as usize - 1];
            let xi = x[i];
            // an obstacle's particle extrapolates from the fluid on its own
            // side only (outside the tangent plane of the nearest surface)
            let side = state.geometry.is_obstacle().then(|| {
                let xi3: [f64; 3] = std::array::from_fn(|c| if c < D { xi[c] } else { 0.0 });
                state.geometry.nearest_surface(&xi3).0
            });
            let (mut sw, mut sp) = (0.0, 0.0);
            let mut sv = [0.0; D];
            let mut sc = [0.0; MAX_PHASES];
            let mut spk = [0.0; MAX_PHASES];
            for &j in nl.of(i) {
                let j = j as usize;
                if is_wall(kind[j]) {
                    continue;
                }
                let d = sub(&xi, &x[j]);
                let r2 = norm2(&d);
                // with levels: the pair kernel, each fluid particle
                // weighted by its lattice volume (see physics::levels)
                let (kp, weight) = if lv.multi() {
                    let (a, b) = (level[i] as usize, level[j] as usize);
                    (lv.pair(hs[i], hs[j]), lv.ratio[a][b])
                } else {
                    (k, 1.0)
                };
                if r2 >= kp.support2 {
                    continue;
                }
                if let Some(n) = &side
                    && (0..D).map(|c| d[c] * n[c]).sum::<f64>() >= 0.0
                {
                    continue;
                }
                let w = if lv.multi() {
                    kp.w_r2(r2) * weight
                } else {
                    kp.w_r2(r2)
                };
                sw += w;
                let mut gd = 0.0;
                for c in 0..D {
                    gd += g[c] * d[c];
                }
                let pj = (pf[j] + rho[j] * gd) * w;
                sp += pj;
                spk[phase[j] as usize] += pj;
                sc[phase[j] as usize] += w;
                for c in 0..D {
                    sv[c] += vf[j][c] * w;
                }
            }
            if sw > 0.0 {
                let v = std::array::from_fn(|c| 2.0 * state.velocity[c] - sv[c] / sw);
                let pw = sp / sw;
                let pk = std::array::from_fn(|q| if sc[q] > 0.0 { spk[q] / sc[q] } else { pw });
                (i, pw, v, sc.map(|c| c / sw), pk)
            } else {
                let v = std::array::from_fn(|c| state.velocity[c]);
                let pb = model.p_background;
                (i, pb, v, [0.0; MAX_PHASES], [pb; MAX_PHASES])
            }
        })
        .collect();
    let np = p.nphase;
    for (i, pw, vw, cw, pk) in out {
        p.p[i] = pw;
        p.v[i] = vw;
        p.pwall[i * np..(i + 1) * np].copy_from_slice(&pk[..np]);
        if wetting {
            p.cfrac[i * np..(i + 1) * np].copy_from_slice(&cw[..np]);
        }
    }
}
