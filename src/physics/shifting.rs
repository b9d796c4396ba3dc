//! Fickian particle shifting (Lind et al. 2012): after each step every
//! particle moves by `δr_i = −D ∇C_i`, `∇C_i = Σ_j V_j ∇W_ij`, i.e. down
//! the gradient of the particle concentration, with `D = A h c_min dt`
//! (c_min the slowest sound speed of the case; Lind's `D = 0.5 h²` per
//! step corresponds to A ≈ 2 at CFL 0.25), capped at 0.05 h per step.
//!
//! Why: the paper's scheme (4)–(7) on its own lets the particle
//! distribution degrade in straining flows (particles line up and clump);
//! the summation density then carries arrangement errors of order 1 % that
//! the equation of state turns into pressure noise ∝ ρc², which drains
//! kinetic energy. Measured on the Taylor–Green vortex at Re 100 (50²,
//! c = 10U, Wendland h = 2 dx): without shifting the decay rate is 30 %
//! too high; with A = 2 it is within 1 %. D scales with dt so that a light
//! phase with a large sound speed (small dt) is not shifted harder per unit
//! time: with Lind's per-step D the 2D static drop at density ratio 83 had
//! spurious velocities of Ca = 0.4; with this D, 2e-3.
//! Within a kernel support of another phase only the part of the shift
//! tangential to the direction of that phase is applied, so shifting never moves particles across
//! an interface. Mass, momentum and the particle set are untouched. A rigid
//! fluid ([`crate::integrate::rigid`]) is not shifted.
//!
//! With `numerics.interface_shifting = "gas-full"` a particle whose density
//! follows the continuity equation takes the whole shift there too. Why:
//! such a density does not see the particles' arrangement, so nothing
//! else keeps its arrangement next to a drop; in the 3D fuel drop the band
//! gas's number density drifts from its density by 1.5–3 % (sd). Not the
//! default: at 8 per d0 it halves the drift and moves the drop as much as
//! 12 → 16 per d0 does (`docs/results/3d-fuel-we10-ablation`, footnote 9).

use super::Model;
use crate::particles::Particles;
use crate::vector::{dot, norm2};
use rayon::prelude::*;

/// Which particles within a support of another fluid take the normal part
/// of the shift (`numerics.interface_shifting`, see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InterfaceShifting {
    /// None: only the tangential part.
    #[default]
    Tangential,
    /// The fluids with a continuity density take all of it.
    GasFull,
}

pub fn shift<const D: usize>(p: &mut Particles<D>, model: &Model, dt: f64) {
    if model.shifting <= 0.0 {
        return;
    }
    let n = p.n_owned;
    let h = model.kernel.h;
    let cap = 0.05 * h;
    let a = model.shifting;
    // the slowest sound speed: shifting acts at the same rate per unit of
    // simulated time whatever the time step (a light, fast phase shrinks dt)
    let c_ref = model.eos.iter().map(|e| e.c).fold(f64::INFINITY, f64::min);
    let (gc, dir, kind, phase) = (&p.grad_c, &p.iface_dir, &p.kind, &p.phase);
    let rigid = &model.rigid;
    let (multi, hs, level_dir) = (model.levels.multi(), &p.hs, &p.level_dir);
    p.x[..n]
        .par_iter_mut()
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, x)| {
            if kind[i] != crate::particles::FLUID || rigid[phase[i] as usize] {
                return;
            }
            // with levels the particle's own h (see levels.rs)
            let (h, cap) = if multi {
                (h * hs[i], cap * hs[i])
            } else {
                (h, cap)
            };
            let coef = -a * h * c_ref * dt;
            let mut dr: [f64; D] = std::array::from_fn(|k| coef * gc[i][k]);
            let whole =
                model.interface_shifting == InterfaceShifting::GasFull && model.continued(phase[i]);
            if !whole {
                let nn = &dir[i];
                let s = dot(&dr, nn);
                for k in 0..D {
                    dr[k] -= s * nn[k];
                }
            }
            if multi && !model.continued(phase[i]) {
                // with the summation density: not across the edges between
                // resolution levels (refine.rs)
                let e = &level_dir[i];
                let s = dot(&dr, e);
                for k in 0..D {
                    dr[k] -= s * e[k];
                }
            }
            let l = norm2(&dr).sqrt();
            let f = if l > cap { cap / l } else { 1.0 };
            for k in 0..D {
                x[k] += f * dr[k];
            }
        });
}
