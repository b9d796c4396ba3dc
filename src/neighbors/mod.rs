//! Neighbour search: cell-linked list, particles re-sorted by cell, and a
//! Verlet neighbour list with a skin.
//!
//! At each *rebuild* the owned particles are wrapped into the periodic box,
//! counting-sorted by cell (so neighbours are near in memory), periodic halo
//! copies are made of the particles within `radius` of a periodic face and
//! mirrored copies of those within `radius` of a symmetry plane, and
//! a CSR neighbour list of radius `support + skin` is built for every owned
//! particle (itself excluded), scanning cells of half that radius (the 5^D
//! block less the cells wholly out of range). The list stays valid while no particle has
//! moved more than `skin / 2` since the rebuild; [`NeighborSearch::check`]
//! checks that after every step. The pair loops then scan ~1.3× the true
//! neighbours instead of all 3^D cells' candidates. The skin adapts to the
//! flow ([`skin`]): narrow while the particles creep, up to the case's
//! `numerics.skin` when they move fast.
//!
//! Everything is deterministic: the order of neighbours depends only on the
//! particle positions, never on the thread count.
//!
//! Files: `domain.rs` the box, `grid.rs` the cells and the sort by cell,
//! `list.rs` the CSR list, `scan.rs` the cell scan that fills it
//! (`scan_levels.rs` with resolution levels: a grid per h group), `skin.rs`
//! the adaptive skin; this file the rebuild and its halo copies.

pub mod skin;

use crate::particles::{HaloFields, Particles};
use crate::vector::norm2;
use rayon::prelude::*;
use skin::{Decision, SkinControl};

mod domain;
mod grid;
mod list;
mod scan;
mod scan_levels;

pub use domain::Domain;
use grid::{Grid, counting_sort};
pub use list::{ChunkReader, ChunkWriter, LIST_CHUNK, NeighborList};
use scan::build_list;

/// Error raised when the particle cloud cannot be gridded (a particle has
/// left the domain or a value is not finite).
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    #[error("particle {id} at {pos:?} is not finite")]
    NotFinite { id: u32, pos: Vec<f64> },
    #[error(
        "the particle cloud spans {cells} cells (more than the limit {limit}): a particle has flown far outside the domain"
    )]
    TooManyCells { cells: usize, limit: usize },
    #[error("a checkpoint's particles are not in the order of their last rebuild")]
    Inconsistent,
}

/// Neighbour search state.
#[derive(Clone, Debug)]
pub struct NeighborSearch<const D: usize> {
    pub support: f64,
    pub skin: f64,
    pub list: NeighborList,
    /// The entries of `list` within the kernel support at the current
    /// positions: written by the density pass of each evaluation and read
    /// by the passes after it (see [`crate::physics::evaluate`]). Entries
    /// in the Verlet skin (~40 % of `list` at the default skin) contribute
    /// exactly zero, so the later passes give the same result without them.
    pub near: NeighborList,
    /// Positions of the owned particles at the last rebuild.
    x_ref: Vec<[f64; D]>,
    /// Their h factors then (with `pair_support`: the list depends on them).
    hs_ref: Vec<f64>,
    pub rebuilds: u64,
    /// The adaptive skin ([`skin`]); None: `skin` stays as set.
    pub control: Option<SkinControl>,
    /// With resolution levels, the case's kernel support (h factor 1): a
    /// pair is listed within `support_1 max(s_i, (s_i + s_j)/2) + 1.5 skin`
    /// (the particle's own support and the pair kernel's, plus their growth
    /// while a particle crosses the h ramp) instead of the coarsest level's
    /// support. None: every pair within `support + skin`.
    pub pair_support: Option<f64>,
}

impl<const D: usize> NeighborSearch<D> {
    pub fn new(support: f64, skin: f64) -> Self {
        NeighborSearch {
            support,
            skin,
            list: NeighborList::default(),
            near: NeighborList::default(),
            x_ref: Vec::new(),
            hs_ref: Vec::new(),
            rebuilds: 0,
            control: None,
            pair_support: None,
        }
    }

    /// A search whose skin adapts to the flow between `0.02 support` and
    /// `max_skin` (see [`skin`]); it starts at `max_skin`.
    pub fn adaptive(support: f64, max_skin: f64) -> Self {
        let mut s = Self::new(support, max_skin);
        s.control = Some(SkinControl::new(support, max_skin));
        s
    }

    /// Steps since the last rebuild (counted by [`check`](Self::check)).
    pub fn age(&self) -> u64 {
        self.control.map_or(0, |c| c.age)
    }

    /// Puts back the skin and list age a checkpoint recorded.
    pub fn set_state(&mut self, skin: f64, age: u64) {
        self.skin = skin;
        if let Some(c) = self.control.as_mut() {
            c.age = age;
        }
    }

    /// After a step of size `dt`: whether to rebuild, and with which skin
    /// (the skin in use unless adaptive). The list must be rebuilt when
    /// some particle moved more than skin/2 since the last rebuild (or the
    /// particle count changed); the adaptive skin may also ask for an
    /// early rebuild with a narrower skin. A collective call.
    pub fn check(&mut self, p: &Particles<D>, dt: f64) -> Decision {
        let n = p.n_owned;
        let counted = self.x_ref.len() == n;
        let (d2, v2) = if counted {
            p.x[..n]
                .par_iter()
                .zip(self.x_ref.par_iter())
                .zip(p.v[..n].par_iter())
                .map(|((x, x0), v)| (norm2(&crate::vector::sub(x, x0)), norm2(v)))
                .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)))
        } else {
            (f64::INFINITY, 0.0)
        };
        // every rank decides alike
        let comm = crate::parallel::world();
        let mut m = [d2, v2, if counted { 0.0 } else { 1.0 }];
        comm.max_f64(&mut m);
        let expired = m[2] > 0.0 || m[0] > 0.25 * self.skin * self.skin;
        match self.control.as_mut() {
            None => {
                if expired {
                    Decision::Rebuild(self.skin)
                } else {
                    Decision::Keep
                }
            }
            Some(c) => {
                let disp = if m[2] > 0.0 { 0.0 } else { m[0].sqrt() };
                c.after_step(self.skin, disp, m[1].sqrt() * dt, expired, D)
            }
        }
    }

    pub fn radius(&self) -> f64 {
        self.support + self.skin
    }

    /// The owned positions at the last rebuild (the list was built from
    /// them).
    pub fn reference_positions(&self) -> &[[f64; D]] {
        &self.x_ref
    }

    /// The owned particles' h factors at the last rebuild (with
    /// `pair_support`; empty otherwise).
    pub fn reference_h(&self) -> &[f64] {
        &self.hs_ref
    }

    /// Rebuilds the list a checkpoint's run had: `p` holds the owned
    /// particles in the order of their last rebuild, `x_ref` their
    /// positions then. The rebuild from `x_ref` keeps that order (the
    /// positions are wrapped already and sorted by cell, and the sort is
    /// stable), so halos and list come out as they were; the current
    /// positions are then put back and the halo moved to them.
    pub fn rebuild_as_at(
        &mut self,
        p: &mut Particles<D>,
        dom: &Domain<D>,
        x_ref: Vec<[f64; D]>,
        hs_ref: Option<Vec<f64>>,
    ) -> Result<(), SearchError> {
        let n = p.n_owned;
        assert_eq!(
            x_ref.len(),
            n,
            "reference positions for every owned particle"
        );
        let x_now = std::mem::replace(&mut p.x, x_ref);
        // with levels the list depends on the h factors then too
        let hs_now = hs_ref.filter(|h| h.len() == n).map(|mut h| {
            h.extend_from_slice(&p.hs[n..]);
            std::mem::replace(&mut p.hs, h)
        });
        let ids: Vec<u32> = p.id[..n].to_vec();
        self.rebuild(p, dom)?;
        if p.id[..n] != ids[..] {
            return Err(SearchError::Inconsistent);
        }
        p.x[..n].copy_from_slice(&x_now[..n]);
        if let Some(h) = hs_now {
            p.hs[..n].copy_from_slice(&h[..n]);
        }
        crate::parallel::refresh_halo(p, HaloFields::Kinematics);
        Ok(())
    }

    /// Wraps, sorts, makes periodic halos and builds the neighbour list;
    /// with several MPI ranks also rebalances the boxes, migrates particles
    /// and exchanges ghosts (a collective call).
    pub fn rebuild(&mut self, p: &mut Particles<D>, dom: &Domain<D>) -> Result<(), SearchError> {
        self.rebuild_with(p, dom, crate::parallel::world().is_parallel())
    }

    /// [`rebuild`](Self::rebuild) of this rank's particles alone, as in a
    /// serial run (for set-up passes over a whole particle set).
    pub fn rebuild_local(
        &mut self,
        p: &mut Particles<D>,
        dom: &Domain<D>,
    ) -> Result<(), SearchError> {
        self.rebuild_with(p, dom, false)
    }

    fn rebuild_with(
        &mut self,
        p: &mut Particles<D>,
        dom: &Domain<D>,
        parallel: bool,
    ) -> Result<(), SearchError> {
        let radius = self.radius();
        p.clear_halo();
        // 1. wrap periodic axes
        for x in p.x.iter_mut() {
            for k in 0..D {
                if dom.periodic[k] {
                    let l = dom.length(k);
                    if x[k] < dom.lo[k] || x[k] >= dom.hi[k] {
                        x[k] = dom.lo[k] + (x[k] - dom.lo[k]).rem_euclid(l);
                        if x[k] >= dom.hi[k] {
                            x[k] = dom.lo[k];
                        }
                    }
                }
            }
        }
        // 2. with several ranks: boxes by recursive bisection, balanced by
        //    particle count; particles moved to the rank of their box
        let comm = crate::parallel::world();
        let decomp = if parallel {
            let d = crate::parallel::decomp::Decomp::balance(comm, &p.x, dom.lo, dom.hi, radius);
            crate::parallel::ghosts::migrate(comm, p, &d);
            Some(d)
        } else {
            None
        };
        let n = p.n_owned;
        // 3. sort owned particles by cell
        if n > 0 {
            let grid = Grid::around(&p.x[..n], radius, &p.id)?;
            let keys: Vec<u32> = p.x[..n].iter().map(|x| grid.cell_of(x) as u32).collect();
            let order = counting_sort(&keys, grid.ncells);
            p.permute_owned(&order);
        }
        // 4. with several ranks: ghosts from the other boxes and this
        //    rank's own periodic images (every periodic axis)
        if let Some(d) = &decomp {
            let periodic =
                std::array::from_fn(|k| dom.periodic[k].then_some((dom.lo[k], dom.hi[k])));
            crate::parallel::ghosts::build(comm, p, d, radius, periodic);
        }
        // 5. periodic and mirror halo copies, axis by axis (so corners get
        //    their copies); a copy of a copy composes the transforms (a
        //    ghost from another rank is a source of its own)
        for k in 0..D {
            let mirror = dom.mirror[k];
            let periodic = dom.periodic[k] && !parallel;
            if !periodic && !mirror[0] && !mirror[1] {
                continue;
            }
            let l = dom.length(k);
            let cur = p.len();
            for i in 0..cur {
                let xi = p.x[i][k];
                let (src, base, mask) =
                    if i < n || p.halo_src[i - n] == crate::parallel::ghosts::REMOTE {
                        (i, [0.0; D], 0u8)
                    } else {
                        (
                            p.halo_src[i - n] as usize,
                            p.halo_shift[i - n],
                            p.halo_flip[i - n],
                        )
                    };
                let near_lo = xi < dom.lo[k] + radius;
                let near_hi = xi >= dom.hi[k] - radius;
                if periodic {
                    if near_lo {
                        let mut s = base;
                        s[k] += l;
                        p.push_halo_mirrored(src, s, mask);
                    }
                    if near_hi {
                        let mut s = base;
                        s[k] -= l;
                        p.push_halo_mirrored(src, s, mask);
                    }
                    continue;
                }
                for (side, near, plane) in [(0, near_lo, dom.lo[k]), (1, near_hi, dom.hi[k])] {
                    if mirror[side] && near {
                        let mut s = base;
                        s[k] = 2.0 * plane - base[k];
                        p.push_halo_mirrored(src, s, mask ^ (1 << k));
                    }
                }
            }
        }
        // 6. bucket everything and build the list
        let pairs = self.pair_support.map(|b| (&p.hs[..], b, 1.5 * self.skin));
        build_list(&mut self.list, &p.x, n, radius, &p.id, pairs)?;
        self.list
            .mark_pure(&crate::particles::particle_tags(&p.kind, &p.phase));
        self.x_ref.clear();
        self.x_ref.extend_from_slice(&p.x[..n]);
        self.hs_ref.clear();
        if self.pair_support.is_some() {
            self.hs_ref.extend_from_slice(&p.hs[..n]);
        }
        self.rebuilds += 1;
        if let Some(c) = self.control.as_mut() {
            c.age = 0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_matches_brute_force_with_periodic_images() {
        // pseudo-random points in a periodic unit square
        let n = 500;
        let mut rnd = crate::verify::cases::unit_random(12345);
        let x: Vec<[f64; 2]> = (0..n).map(|_| [rnd(), rnd()]).collect();
        let mut p = Particles::new(
            1,
            x.clone(),
            vec![[0.0; 2]; n],
            vec![1.0; n],
            vec![1.0; n],
            vec![0; n],
        );
        let dom = Domain::new([0.0; 2], [1.0; 2], [true; 2]);
        let mut ns = NeighborSearch::new(0.08, 0.02);
        ns.rebuild(&mut p, &dom).unwrap();
        let r = 0.1;
        for i in 0..n {
            let mut found: Vec<u32> = ns.list.of(i).iter().map(|&j| p.id[j as usize]).collect();
            found.sort();
            let xi = p.x[i];
            let mut brute: Vec<u32> = (0..n)
                .filter(|&j| j != i)
                .filter(|&j| {
                    let mut d2 = 0.0;
                    for k in 0..2 {
                        let mut d = xi[k] - p.x[j][k];
                        d -= d.round();
                        d2 += d * d;
                    }
                    d2 < r * r
                })
                .map(|j| p.id[j])
                .collect();
            brute.sort();
            assert_eq!(found, brute, "particle {i}");
        }
    }
}
