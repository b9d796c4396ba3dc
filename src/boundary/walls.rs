//! Solid walls: fixed dummy particles, no-slip or free-slip, sliding walls,
//! Lennard-Jones-like repulsion, and the count of wall crossings. A wall is
//! a face of the domain or an obstacle: a box, or a ball (a sphere in 3D, a
//! circle in 2D) whose drag [`crate::physics::drag`] measures.
//!
//! **Dummy particles** (the paper's "fixed pseudo particles placed outside of
//! the boundary surface"). A wall is filled with particles on the fluid's
//! initial lattice, in as many layers as the kernel support needs (`⌈2h/dx⌉`
//! behind a face of the domain; the shell of an obstacle within one
//! support of its surface; a ball's surface is the lattice's staircase). They take part in every sum of the fluid
//! particles: the summation density (4) sees a complete support at the wall.
//! Their pressure and velocity follow the generalised wall boundary
//! condition of Adami, Hu & Adams (2012), eqs. (22)–(28):
//!
//! * `p_w = [Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f (x_w − x_f) W_wf] / Σ_f W_wf`,
//!   the fluid pressure extrapolated to the wall particle *including the
//!   hydrostatic part* (so a resting column feels no spurious force);
//!   a_w = 0 because wall velocities are piecewise constant;
//! * no-slip: `v_w = 2 u_wall − ṽ_w` with `ṽ_w = Σ_f v_f W_wf / Σ_f W_wf`, so
//!   the velocity interpolated at the wall surface is the wall's;
//!   free-slip (`slip = true`): the wall exerts no viscous force.
//!
//! An obstacle's particle sums only the fluid on its own side, outside the
//! tangent plane of the obstacle's nearest surface: a body thinner than two
//! supports (a sphere of 8 particles across has R = 2h) would otherwise
//! give its front particles the mean of the stagnation and the wake
//! pressures. Measured on the impulsively started sphere of
//! `cases/verify/sphere-droplet-channel.toml` (8 per d, Re 375): with the
//! two-sided sums the pressure drag over 0.1–0.5 t* was 0.24, 421 particles
//! crossed into the sphere, and the repulsion carried 1.57 of Cd 1.92
//! (docs/verification.md).
//!
//! With contact angles given (wetting), the pass also extrapolates the
//! fluids' colour into the wall: `c_w^k = Σ_{f∈k} W_wf / Σ_f W_wf`, stored
//! in the wall particle's `cfrac`, which the colour gradient (9) then sees
//! (see [`crate::physics::surface`]).
//!
//! In the pair terms a wall particle j takes the density of the fluid
//! particle i it interacts with (so the density-weighted pressure of
//! [`crate::physics::pressure`] is `(p_i + p_w)/2`) and its lattice volume
//! `1/Σ W` of a full lattice. Walls are invisible to the colour gradient
//! (9) and the curvature: a wall is not a fluid phase.
//!
//! **Repulsion** (Monaghan 1994, as in the paper): a fluid particle closer
//! than `r0` to a wall particle is pushed away from it; the term and its
//! defaults are [`crate::physics::repulsion`].
//!
//! **Sliding walls.** Face walls move only along themselves (the channel's
//! walls move with the inflow): the geometry is invariant, so the particles
//! stay where they are and only their velocity enters (6). The velocity
//! may change once, at `change_time`: the sudden load of the droplet
//! experiment.
//!
//! **Crossings.** After each drift a fluid particle found behind a face
//! wall or inside a box wall is counted and mirrored back across the
//! surface (its normal velocity reversed relative to the wall), so a run
//! never loses a particle into a wall; tests assert the count is zero.

pub use crate::geometry::WallGeometry;
use crate::particles::{FLUID, Particles};
pub use crate::physics::wall_pass::WallState;
use crate::vector::{dot, sub};
use rayon::prelude::*;

/// One wall of a case.
#[derive(Clone, Debug, PartialEq)]
pub struct WallSpec<const D: usize> {
    pub name: String,
    pub geometry: WallGeometry<D>,
    /// Velocity until `change` (tangential for a face wall).
    pub velocity: [f64; D],
    /// `(time, velocity)`: the velocity from that time on.
    pub change: Option<(f64, [f64; D])>,
    /// Free-slip instead of no-slip.
    pub slip: bool,
}

impl<const D: usize> WallSpec<D> {
    pub fn velocity_at(&self, t: f64) -> [f64; D] {
        match self.change {
            Some((tc, v)) if t >= tc => v,
            _ => self.velocity,
        }
    }
}

/// All walls of a case.
#[derive(Clone, Debug, Default)]
pub struct Walls<const D: usize> {
    pub specs: Vec<WallSpec<D>>,
}

impl<const D: usize> Walls<D> {
    /// The wall states at time `t` (index = kind − 1).
    pub fn states_at(&self, t: f64) -> Vec<WallState> {
        self.specs
            .iter()
            .map(|s| {
                let v = s.velocity_at(t);
                let mut velocity = [0.0; 3];
                velocity[..D].copy_from_slice(&v);
                WallState {
                    velocity,
                    slip: s.slip,
                    geometry: s.geometry.padded(),
                }
            })
            .collect()
    }

    /// Mirrors fluid particles that crossed into a wall back into the fluid;
    /// returns how many did.
    pub fn enforce(&self, p: &mut Particles<D>, t: f64) -> u64 {
        if self.specs.is_empty() {
            return 0;
        }
        let n = p.n_owned;
        let specs = &self.specs;
        let kind = &p.kind;
        p.x[..n]
            .par_iter_mut()
            .zip(p.v[..n].par_iter_mut())
            .enumerate()
            .with_min_len(4096)
            .map(|(i, (x, v))| {
                if kind[i] != FLUID {
                    return 0u64;
                }
                let mut count = 0;
                for s in specs {
                    if s.geometry.contains(x) {
                        // mirror across the nearest surface, the normal
                        // velocity reversed relative to the wall
                        let (nrm, at) = s.geometry.nearest_surface(x);
                        let depth = dot(&sub(&at, x), &nrm);
                        let vw = s.velocity_at(t);
                        let vn = dot(&sub(v, &vw), &nrm);
                        for k in 0..D {
                            x[k] += 2.0 * depth * nrm[k];
                            v[k] -= 2.0 * vn * nrm[k];
                        }
                        count += 1;
                    }
                }
                count.min(1)
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ball_mirrors_radially() {
        let g = WallGeometry::<3>::Ball {
            center: [1.0, 0.0, 0.0],
            radius: 0.5,
        };
        assert!(g.contains(&[1.3, 0.0, 0.0]) && !g.contains(&[1.6, 0.0, 0.0]));
        let (n, at) = g.nearest_surface(&[1.0, 0.3, 0.0]);
        assert_eq!(n, [0.0, 1.0, 0.0]);
        assert_eq!(at, [1.0, 0.5, 0.0]);
        assert!((g.depth(&[1.0, 0.3, 0.0]) - 0.2).abs() < 1e-15);
        // a crossed particle comes back as far outside, moving outward
        let walls = Walls {
            specs: vec![WallSpec {
                name: "ball".into(),
                geometry: g,
                velocity: [0.0; 3],
                change: None,
                slip: false,
            }],
        };
        let mut p = Particles::<3>::new(
            1,
            vec![[1.0, 0.45, 0.0]],
            vec![[0.0, -2.0, 0.0]],
            vec![1.0],
            vec![1.0],
            vec![0],
        );
        assert_eq!(walls.enforce(&mut p, 0.0), 1);
        assert!((p.x[0][1] - 0.55).abs() < 1e-12 && p.v[0] == [0.0, 2.0, 0.0]);
    }
}
