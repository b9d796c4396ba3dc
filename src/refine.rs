//! Refinement and coarsening: particles change level where they cross the
//! edge of a level's region (issue 20, step 2; levels in
//! [`crate::physics::levels`], regions in [`crate::case::refinement`]).
//!
//! * **Split** (Vacondio et al. 2013; Feldman & Bonet 2007 for the
//!   stencil): a particle of level l whose position lies inside a box of a
//!   finer level, by more than one spacing of level l − 1, becomes 2^D
//!   children of level l − 1 at `x ± dx_{l−1}/2` along every axis (a cube
//!   of the finer lattice's spacing centred on it), each with mass m/2^D,
//!   the parent's velocity and density. Mass, momentum and centroid are
//!   conserved exactly; the shifting then regularises the children among
//!   their neighbours.
//! * **Merge**: particles of level l outside every box of level ≤ l, by
//!   more than one spacing of level l, are binned by the cells of level
//!   l + 1's lattice (from `domain.lo`); every 2^D of them in a cell (in
//!   order of id, so that runs are reproducible) become one particle of
//!   level l + 1 at their mass-weighted centroid with their momentum:
//!   mass, momentum and centroid exact (kinetic energy of their relative
//!   motion is lost). Fewer than 2^D in a cell wait for the next ones.
//! * The margins (one spacing each way) keep a particle from being split
//!   and merged back at once. Each particle's h factor is re-set from its
//!   position (the transition ramp of `levels.rs`).
//! * **Density.** With the continuity density (the default with levels)
//!   children take the parent's ρ and a merged particle the mass-weighted
//!   mean, so a split or merge leaves every density unchanged; with the
//!   summation density the next density pass re-sums them.
//! * **Shifting along the edges only, with the summation density.** Where
//!   levels meet, `Σ_j V_j ∇W_ij` is not zero even on the initial lattices
//!   (two lattices, and h varying over the ramp); with the summation
//!   density the shifting moved particles down that spurious gradient
//!   (a 2D box at rest, a band at 40 per unit between parts at 20, c = 10:
//!   speeds 0.025 c within 0.1 time units), so within reach of an edge (the
//!   ramp plus two supports) its component normal to the edge is removed.
//!   With the continuity density the full shift is kept: with the
//!   tangential one the Taylor–Green vortex across levels decayed 8.9 %
//!   too fast, with the full one −1.4 % (both at zero background pressure,
//!   transition 4 h; docs/multi-resolution.md).
//!
//! * **When.** This runs where the neighbour list is rebuilt (as the open
//!   boundaries' creations do), with the thresholds above lowered by a
//!   lead of half the new list's skin (at most half the spacing): no
//!   particle moves farther before the next rebuild, so none lies past a
//!   split threshold before it is split, and the step's check
//!   ([`Refiner::due`], the split thresholds without the lead) forces a
//!   rebuild only where the lead was capped; merges wait for the next
//!   rebuild. Before, a particle of the stream crossed a threshold (or a
//!   merge cell filled) almost every step and every such step rebuilt the
//!   list: 53 % of the three-level 12-per-d0 drop's time after the load
//!   was the scan (docs/multi-resolution.md, stop 45).
//! * **Following** (`refinement.follow`): the boxes move with the
//!   mass-weighted centroid of the fluids other than the gas along the
//!   named axes, continuously: [`Refiner::follow`] sets them at each step
//!   after the drift, before the h factors, from the state then, so a
//!   resumed run recomputes them from its checkpoint and stays bit-exact.
//!   A box that reaches a wall across the followed axes stays where it is
//!   (the wall's particles keep the level they were laid at), and the
//!   finer boxes inside it follow within it, keeping its nesting gap
//!   ([`crate::case::refinement::nest_gap`]); the others keep two coarsest
//!   supports from the domain's faces along a followed axis. A box at its
//!   limit waits there; should the drop then leave level 0's margin, the
//!   run stops as with fixed boxes ([`Refiner::outside_fine`]).

use crate::particles::{FLUID, Particles};

/// The reach of a level's edge at smoothing length `h`: its h ramp
/// (`transition` h) and two kernel supports (4 h). Within it of a box's
/// face the shifting keeps off the edge's normal; another fluid than the
/// gas keeps outside it ([`Refiner::fine_margin`]), and the droplet's
/// boxes are nested by it (`case::droplet`).
pub fn reach(transition: f64, h: f64) -> f64 {
    (transition + 4.0) * h
}

/// A box of one finer level.
#[derive(Clone, Debug)]
pub struct LevelBox<const D: usize> {
    pub level: usize,
    pub lo: [f64; D],
    pub hi: [f64; D],
}

/// The regions of the levels of a case and what refinement needs of it.
#[derive(Clone, Debug)]
pub struct Refiner<const D: usize> {
    pub levels: usize,
    pub boxes: Vec<LevelBox<D>>,
    /// The case's spacing and smoothing length (level 0).
    pub dx: f64,
    pub h: f64,
    /// The h ramp's width in smoothing lengths of the finer level.
    pub transition: f64,
    /// The part of the ramp inside the finer level's region (1: all).
    pub ramp_inside: f64,
    pub dom_lo: [f64; D],
    pub dom_hi: [f64; D],
    /// Whether particles change level where they cross an edge (false:
    /// the levels are fixed at the start).
    pub adapt: bool,
    /// The phase that may take any level (the case's `initial.fluid`, the
    /// gas); every other fluid stays [`Self::fine_margin`] inside a box of
    /// level 0.
    pub gas_phase: u8,
    /// Boxes that follow the other fluids (None: fixed boxes).
    pub follow: Option<Follow<D>>,
}

/// What boxes that follow the fluids other than the gas need.
#[derive(Clone, Debug)]
pub struct Follow<const D: usize> {
    /// The axes along which the boxes move.
    pub axes: [bool; D],
    /// The boxes as the case gives them, about [`Self::origin`].
    pub base: Vec<LevelBox<D>>,
    /// The followed fluids' centroid at the build.
    pub origin: [f64; D],
    /// Per box: whether it moves (a box that reaches a wall across the
    /// followed axes stays, its wall particles keeping their level).
    pub moves: Vec<bool>,
    /// Per box: its faces may not pass these along a followed axis (the
    /// domain's faces less two coarsest supports, or a fixed coarser box's
    /// faces less its nesting gap).
    pub lo_limit: Vec<[f64; D]>,
    pub hi_limit: Vec<[f64; D]>,
}

/// What one [`Refiner::apply`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Changes {
    pub split: usize,
    pub merged: usize,
}

impl<const D: usize> Refiner<D> {
    /// The spacing of level l.
    fn spacing(&self, l: usize) -> f64 {
        self.dx * (1u32 << l) as f64
    }

    /// The level of a point, with every box grown by `grow` (shrunk where
    /// negative); faces on the domain's boundary do not move.
    pub fn level_at(&self, x: &[f64; D], grow: f64) -> u8 {
        let mut level = self.levels - 1;
        for b in &self.boxes {
            if self.depth(b, x) > -grow {
                level = level.min(b.level);
            }
        }
        level as u8
    }

    /// How deep `x` lies inside box `b` (negative outside), faces on the
    /// domain's boundary left out; points beyond the domain (wall
    /// particles) are taken on its boundary.
    fn depth(&self, b: &LevelBox<D>, x: &[f64; D]) -> f64 {
        let mut d = f64::INFINITY;
        for k in 0..D {
            let xk = x[k].clamp(self.dom_lo[k], self.dom_hi[k]);
            let tol = 1e-9 * (self.dom_hi[k] - self.dom_lo[k]);
            if (b.lo[k] - self.dom_lo[k]).abs() > tol {
                d = d.min(xk - b.lo[k]);
            } else if xk < b.lo[k] - tol {
                return f64::NEG_INFINITY;
            }
            if (b.hi[k] - self.dom_hi[k]).abs() > tol {
                d = d.min(b.hi[k] - xk);
            } else if xk > b.hi[k] + tol {
                return f64::NEG_INFINITY;
            }
        }
        d
    }

    /// The smoothing-length factor `h_i/h` of a particle of `level` at `x`:
    /// `2^level`, rising linearly to `2^(level+1)` over the transition band
    /// across the edge of its level's region (and `2^(level+1)` beyond
    /// it); the band lies `ramp_inside` of its width inside the edge. With
    /// part of it outside, a particle of the next coarser level near the
    /// edge takes the same ramp (the smaller of the two factors), so that h
    /// is continuous across the edge.
    pub fn h_factor(&self, x: &[f64; D], level: u8) -> f64 {
        let l = level as usize;
        let s = (1u32 << l) as f64;
        let own = if l + 1 >= self.levels {
            s
        } else {
            self.ramp(x, l)
        };
        // the outer part of the finer level's ramp, where it lies on this
        // level's particles (below 2^l there; this level's own ramp, at its
        // region's edge, is 2^l or more)
        let finer = if self.ramp_inside < 1.0 && l >= 1 {
            self.ramp(x, l - 1)
        } else {
            s
        };
        if finer < s { finer } else { own }
    }

    /// The ramp across the edge of level l's region: `2^l (1 + r)`, r from
    /// 0 at `ramp_inside` of the band inside the edge to 1 at the band's
    /// outer end.
    fn ramp(&self, x: &[f64; D], l: usize) -> f64 {
        let s = (1u32 << l) as f64;
        let band = self.transition * self.h * s;
        let depth = self
            .boxes
            .iter()
            .filter(|b| b.level <= l)
            .map(|b| self.depth(b, x))
            .fold(f64::NEG_INFINITY, f64::max);
        if band <= 0.0 {
            return if depth >= 0.0 { s } else { 2.0 * s };
        }
        s * (1.0 + (self.ramp_inside - depth / band).clamp(0.0, 1.0))
    }

    /// How far inside a box of level 0 a particle of any fluid but the gas
    /// must stay: the h ramp and two kernel supports (2 × 2h), so that
    /// every particle within a support of an interface, and each of its
    /// neighbours, has the finest spacing and h. The normal, curvature
    /// and interface-viscosity passes are then those of a uniform run.
    pub fn fine_margin(&self) -> f64 {
        reach(self.ramp_inside * self.transition, self.h)
    }

    /// The first owned particle of a fluid other than the gas that lies
    /// less than [`Self::fine_margin`] inside every box of level 0, with
    /// its depth in the deepest one (negative outside); None if there is
    /// none.
    pub fn outside_fine(&self, p: &Particles<D>) -> Option<(usize, f64)> {
        let margin = self.fine_margin();
        (0..p.n_owned)
            .filter(|&i| p.kind[i] == FLUID && p.phase[i] != self.gas_phase)
            .map(|i| {
                let depth = self
                    .boxes
                    .iter()
                    .filter(|b| b.level == 0)
                    .map(|b| self.depth(b, &p.x[i]))
                    .fold(f64::NEG_INFINITY, f64::max);
                (i, depth)
            })
            .find(|&(_, depth)| depth < margin)
    }

    /// Splits and merges the owned fluid particles that crossed an edge
    /// and re-sets every fluid particle's h factor (halo entries must have
    /// been cleared). New particles take ids from `next_id`.
    pub fn apply(&self, p: &mut Particles<D>, next_id: &mut u32, lead: f64) -> Changes {
        let mut ch = Changes::default();
        if self.adapt {
            ch.split = self.split(p, next_id, lead);
            ch.merged = self.merge(p, lead);
        }
        self.set_h(p);
        for i in 0..p.n_owned {
            if p.kind[i] == FLUID {
                p.level_dir[i] = self.edge_normal(&p.x[i]);
            }
        }
        ch
    }

    /// The unit normal of the nearest box face (not on the domain's
    /// boundary) within reach of `x`: the transition band of the box's
    /// level plus two supports of the next level's kernel; zero if none.
    pub fn edge_normal(&self, x: &[f64; D]) -> [f64; D] {
        let mut best = (f64::INFINITY, [0.0; D]);
        for b in &self.boxes {
            let s = (1u32 << b.level) as f64;
            let reach = reach(self.transition, self.h) * s;
            for k in 0..D {
                let tol = 1e-9 * (self.dom_hi[k] - self.dom_lo[k]);
                // within the face's extent (grown by the reach) along the other axes
                let near =
                    (0..D).all(|a| a == k || (x[a] > b.lo[a] - reach && x[a] < b.hi[a] + reach));
                if !near {
                    continue;
                }
                for (face, on_dom) in [
                    (b.lo[k], (b.lo[k] - self.dom_lo[k]).abs() <= tol),
                    (b.hi[k], (b.hi[k] - self.dom_hi[k]).abs() <= tol),
                ] {
                    let d = (x[k] - face).abs();
                    if !on_dom && d < reach && d < best.0 {
                        let mut n = [0.0; D];
                        n[k] = 1.0;
                        best = (d, n);
                    }
                }
            }
        }
        best.1
    }

    /// Whether particle i is to be split: it lies deeper than one spacing
    /// of the finer level, less `lead` (at most half that spacing), inside
    /// a finer box.
    fn splits(&self, p: &Particles<D>, i: usize, lead: f64) -> bool {
        let l = p.level[i] as usize;
        if p.kind[i] != FLUID || l == 0 {
            return false;
        }
        let s = self.spacing(l - 1);
        (self.level_at(&p.x[i], lead.min(0.5 * s) - s) as usize) < l
    }

    /// Whether particle i is to be merged (once 2^D are in its cell): it
    /// lies farther than one spacing of its level, less `lead` (at most
    /// half of it), outside every box of its level or finer.
    fn merges(&self, p: &Particles<D>, i: usize, lead: f64) -> bool {
        let l = p.level[i] as usize;
        if p.kind[i] != FLUID || l + 1 >= self.levels {
            return false;
        }
        let s = self.spacing(l);
        (self.level_at(&p.x[i], s - lead.min(0.5 * s)) as usize) > l
    }

    /// The mass-weighted centroid of the owned fluid particles other than
    /// the gas (zero without any).
    pub fn centroid(&self, p: &Particles<D>) -> [f64; D] {
        let (mut m, mut c) = (0.0, [0.0; D]);
        for i in 0..p.n_owned {
            if p.kind[i] == FLUID && p.phase[i] != self.gas_phase {
                m += p.m[i];
                for (ck, xk) in c.iter_mut().zip(&p.x[i]) {
                    *ck += p.m[i] * xk;
                }
            }
        }
        if m > 0.0 {
            c.iter_mut().for_each(|ck| *ck /= m);
        }
        c
    }

    /// With [`Follow`]: moves every box that follows by the followed
    /// fluids' centroid's displacement from its origin along the followed
    /// axes, each held within its limits (a box at its limit waits there;
    /// the liquid's margin inside level 0 is checked at every rebuild,
    /// [`Self::outside_fine`]).
    pub fn follow(&mut self, p: &Particles<D>) {
        let Some(f) = &self.follow else {
            return;
        };
        let c = self.centroid(p);
        for (i, (b, base)) in self.boxes.iter_mut().zip(&f.base).enumerate() {
            if !f.moves[i] {
                continue;
            }
            for k in (0..D).filter(|&k| f.axes[k]) {
                let room = (f.lo_limit[i][k] - base.lo[k], f.hi_limit[i][k] - base.hi[k]);
                let shift = (c[k] - f.origin[k]).clamp(room.0.min(0.0), room.1.max(0.0));
                b.lo[k] = base.lo[k] + shift;
                b.hi[k] = base.hi[k] + shift;
            }
        }
    }

    /// Re-sets every owned fluid particle's h factor from its position
    /// (each step, before the halo's kinematics are refreshed, which carry
    /// it to the copies).
    pub fn set_h(&self, p: &mut Particles<D>) {
        for i in 0..p.n_owned {
            if p.kind[i] == FLUID {
                p.hs[i] = self.h_factor(&p.x[i], p.level[i]);
            }
        }
    }

    /// Whether a particle lies past a split threshold without lead:
    /// checked every step, so that no coarse particle lies deeper in a
    /// finer box than a step past its threshold (at the list rebuilds only
    /// and without the lead, the crossings drifted by up to half the skin
    /// and the stencils left gaps and clumps). Merges wait for the next
    /// rebuild: a cell of the stream filled to 2^D from its neighbours'
    /// leftovers almost every step, and forcing those rebuilds cost 1.4×
    /// the drop's wall time (docs/multi-resolution.md, stop 45); a fine
    /// particle a little past its region is only finer than needed.
    pub fn due(&self, p: &Particles<D>) -> bool {
        if !self.adapt {
            return false;
        }
        let n = p.n_owned;
        (0..n).any(|i| self.splits(p, i, 0.0))
    }

    /// The merge candidates: (level, cell of the next level's lattice,
    /// id, index), sorted.
    fn merge_candidates(&self, p: &Particles<D>, lead: f64) -> Vec<Candidate<D>> {
        let mut cand: Vec<Candidate<D>> = (0..p.n_owned)
            .filter(|&i| self.merges(p, i, lead))
            .map(|i| {
                let cs = self.spacing(p.level[i] as usize + 1);
                let cell =
                    std::array::from_fn(|k| ((p.x[i][k] - self.dom_lo[k]) / cs).floor() as i64);
                (p.level[i], cell, p.id[i], i)
            })
            .collect();
        cand.sort_unstable_by_key(|a| (a.0, a.1, a.2));
        cand
    }

    fn split(&self, p: &mut Particles<D>, next_id: &mut u32, lead: f64) -> usize {
        let n = p.n_owned;
        let children = 1usize << D;
        let mut count = 0;
        for i in 0..n {
            if !self.splits(p, i, lead) {
                continue;
            }
            let l = p.level[i] as usize;
            let fine = self.spacing(l - 1);
            count += 1;
            let (x, v, m, rho) = (p.x[i], p.v[i], p.m[i] / children as f64, p.rho[i]);
            let (phase, vol) = (p.phase[i], p.vol[i] / children as f64);
            for c in 0..children {
                let xc: [f64; D] =
                    std::array::from_fn(|k| x[k] + if c >> k & 1 == 1 { 0.5 } else { -0.5 } * fine);
                // the first child takes the parent's slot and id
                let j = if c == 0 {
                    p.x[i] = xc;
                    p.m[i] = m;
                    i
                } else {
                    p.push_owned(xc, v, m, rho, phase, FLUID, *next_id);
                    *next_id = next_id.wrapping_add(1);
                    p.n_owned - 1
                };
                p.vol[j] = vol;
                p.level[j] = (l - 1) as u8;
                p.a[j] = p.a[i];
            }
        }
        count
    }

    fn merge(&self, p: &mut Particles<D>, lead: f64) -> usize {
        let n = p.n_owned;
        let group = 1usize << D;
        let cand = self.merge_candidates(p, lead);
        let mut keep = vec![true; n];
        let mut count = 0;
        for cell in cells(&cand) {
            for chunk in cell.chunks_exact(group) {
                let idx: Vec<usize> = chunk.iter().map(|c| c.3).collect();
                let m: f64 = idx.iter().map(|&i| p.m[i]).sum();
                let x: [f64; D] = std::array::from_fn(|k| {
                    idx.iter().map(|&i| p.m[i] * p.x[i][k]).sum::<f64>() / m
                });
                let v: [f64; D] = std::array::from_fn(|k| {
                    idx.iter().map(|&i| p.m[i] * p.v[i][k]).sum::<f64>() / m
                });
                let rho = idx.iter().map(|&i| p.m[i] * p.rho[i]).sum::<f64>() / m;
                let vol: f64 = idx.iter().map(|&i| p.vol[i]).sum();
                let a: [f64; D] = std::array::from_fn(|k| {
                    idx.iter().map(|&i| p.m[i] * p.a[i][k]).sum::<f64>() / m
                });
                let t = idx[0];
                (p.x[t], p.v[t], p.m[t], p.rho[t], p.vol[t], p.a[t]) = (x, v, m, rho, vol, a);
                p.level[t] += 1;
                for &j in &idx[1..] {
                    keep[j] = false;
                }
                count += 1;
            }
        }
        if count > 0 {
            p.retain_owned(&keep);
        }
        count
    }
}

/// A merge candidate: (level, cell of the next level's lattice, id, index).
type Candidate<const D: usize> = (u8, [i64; D], u32, usize);

/// The sorted candidates, one run per (level, cell).
fn cells<const D: usize>(cand: &[Candidate<D>]) -> impl Iterator<Item = &[Candidate<D>]> {
    cand.chunk_by(|a, b| a.0 == b.0 && a.1 == b.1)
}

#[cfg(test)]
mod tests {
    use crate::case::Case;
    use crate::case::refinement::tests::CHANNEL;

    /// h doubles over the transition band inside the region's edge; faces
    /// on the domain's boundary are no edge.
    #[test]
    fn h_factor_ramps_to_the_coarse_level() {
        let text = CHANNEL.replace("levels = 2", "levels = 2\ntransition = 4.0");
        let c = Case::parse(&text, "c.toml", &[]).unwrap();
        let r = c.refinement.as_ref().unwrap().refiner::<2>(&c);
        // h = 0.1: the band of 4 h = 0.4 below y = 0.5
        let f = |y: f64| r.h_factor(&[0.6, y], r.level_at(&[0.6, y], 0.0));
        assert_eq!(f(0.05), 1.0);
        assert_eq!(f(0.75), 2.0);
        assert!((f(0.3) - 1.5).abs() < 1e-12);
        assert!((f(0.499) - 1.9975).abs() < 1e-9);
        // a wall particle behind the lower face: level 0, far from the edge
        assert_eq!(f(-0.05), 1.0);
    }

    /// With `ramp_inside` < 1 part of the ramp lies outside the finer
    /// region, where the coarser level's particles take it; h stays
    /// continuous across the edge, and the liquid's margin shrinks.
    #[test]
    fn the_ramp_can_lie_on_the_coarse_side() {
        for (inside, at) in [
            (0.0, [(0.3, 1.0), (0.499, 1.0), (0.7, 1.5), (0.95, 2.0)]),
            (0.5, [(0.05, 1.0), (0.4, 1.25), (0.6, 1.75), (0.75, 2.0)]),
        ] {
            let text = CHANNEL.replace(
                "levels = 2",
                &format!("levels = 2\ntransition = 4.0\nramp_inside = {inside:?}"),
            );
            let c = Case::parse(&text, "c.toml", &[]).unwrap();
            let r = c.refinement.as_ref().unwrap().refiner::<2>(&c);
            // h = 0.1: the band of 4 h = 0.4, (1 − inside) of it above y = 0.5
            let f = |y: f64| r.h_factor(&[0.6, y], r.level_at(&[0.6, y], 0.0));
            for (y, s) in at {
                assert!(
                    (f(y) - s).abs() < 1e-12,
                    "inside {inside}: y {y}: {} against {s}",
                    f(y)
                );
            }
            // continuous across the edge: both levels' particles at y = 0.5
            let (f0, f1) = (r.h_factor(&[0.6, 0.5], 0), r.h_factor(&[0.6, 0.5], 1));
            assert!((f0 - f1).abs() < 1e-12 && (f0 - (1.0 + inside)).abs() < 1e-12);
            assert!((r.fine_margin() - (4.0 * inside + 4.0) * 0.1).abs() < 1e-12);
        }
        let e = Case::parse(
            &CHANNEL.replace("levels = 2", "levels = 2\nramp_inside = 1.5"),
            "c.toml",
            &[],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("refinement.ramp_inside"), "{e}");
    }

    /// Three levels with part of each ramp outside: a particle of the
    /// middle level takes the finer ramp's outer part next to the finer
    /// box and its own ramp at its box's edge (it once took the smaller of
    /// the two everywhere, so it never ramped towards the coarsest level
    /// and h jumped from 2 to 3.5 across that edge: the coarsest particles
    /// there paired up at rest, and split into overlapping children once
    /// the flow carried them into the box).
    #[test]
    fn a_middle_level_ramps_both_ways() {
        let text = CHANNEL
            .replace(
                "levels = 2",
                "levels = 3\ntransition = 1.0\nramp_inside = 0.5",
            )
            .replace(
                "hi = [1.2, 0.5]",
                "hi = [1.2, 0.2]\n[[refinement.region]]\nlevel = 1\nlo = [0.0, 0.0]\nhi = [1.2, 0.6]",
            );
        let c = Case::parse(&text, "c.toml", &[]).unwrap();
        let r = c.refinement.as_ref().unwrap().refiner::<2>(&c);
        // h = 0.1; bands T h 2^l: 0.1 at y = 0.2, 0.2 at y = 0.6, half inside
        for (y, level, s) in [
            (0.1, 0, 1.0),
            (0.18, 0, 1.3),
            (0.22, 1, 1.7),
            (0.4, 1, 2.0),
            (0.55, 1, 2.5),
            (0.62, 2, 3.2),
            (0.8, 2, 4.0),
        ] {
            assert_eq!(r.level_at(&[0.6, y], 0.0), level, "y {y}");
            let f = r.h_factor(&[0.6, y], level);
            assert!((f - s).abs() < 1e-12, "y {y}: {f} against {s}");
        }
        // continuous across both edges
        for (y, l) in [(0.2, 0u8), (0.6, 1)] {
            let (a, b) = (r.h_factor(&[0.6, y], l), r.h_factor(&[0.6, y], l + 1));
            assert!((a - b).abs() < 1e-12, "y {y}: {a} against {b}");
        }
    }

    /// A particle of any fluid but the gas must lie the h ramp and two
    /// supports inside a box of level 0; faces on the domain's boundary
    /// do not count.
    #[test]
    fn other_fluids_stay_inside_the_finest_level() {
        use crate::particles::Particles;
        let text = CHANNEL.replace("levels = 2", "levels = 2\ntransition = 4.0");
        let c = Case::parse(&text, "c.toml", &[]).unwrap();
        let mut r = c.refinement.as_ref().unwrap().refiner::<2>(&c);
        // h = 0.1: margin (4 + 4) h = 0.8; the box of level 0 is y < 0.5,
        // its lower face on the domain's boundary
        assert!((r.fine_margin() - 0.8).abs() < 1e-12);
        // no ramp: margin 4 h = 0.4; y = 0.05 lies 0.45 deep, y = 0.3 0.2
        r.transition = 0.0;
        let mut p = Particles::<2>::new(
            2,
            vec![[0.6, 0.05], [0.6, 0.3]],
            vec![[0.0; 2]; 2],
            vec![0.01; 2],
            vec![1.0; 2],
            vec![1, 0],
        );
        assert_eq!(r.gas_phase, 0);
        assert_eq!(r.outside_fine(&p), None);
        // a gas particle anywhere is fine; the other fluid 0.2 deep is not
        p.phase = vec![0, 1];
        let (i, depth) = r.outside_fine(&p).unwrap();
        assert_eq!(i, 1);
        assert!((depth - 0.2).abs() < 1e-12);
    }

    /// A split and the merge of its children conserve mass, momentum and
    /// centroid exactly (to round-off), and put the parent back.
    #[test]
    fn split_and_merge_conserve_mass_momentum_and_centroid() {
        use crate::particles::Particles;
        let c = Case::parse(CHANNEL, "c.toml", &[]).unwrap();
        let r = c.refinement.as_ref().unwrap().refiner::<2>(&c);
        // a coarse particle deep inside the fine box: split
        let mut p = Particles::<2>::new(
            1,
            vec![[0.65, 0.25]],
            vec![[0.7, -0.3]],
            vec![0.01],
            vec![1.0],
            vec![0],
        );
        p.level[0] = 1;
        let mut next = 10;
        let ch = r.apply(&mut p, &mut next, 0.0);
        assert_eq!((ch.split, ch.merged, p.n_owned, next), (1, 0, 4, 13));
        let mass: f64 = p.m.iter().sum();
        let mom: [f64; 2] = std::array::from_fn(|k| (0..4).map(|i| p.m[i] * p.v[i][k]).sum());
        let cen: [f64; 2] =
            std::array::from_fn(|k| (0..4).map(|i| p.m[i] * p.x[i][k]).sum::<f64>() / mass);
        assert_eq!(mass, 0.01);
        assert!((mom[0] - 0.007).abs() < 1e-17 && (mom[1] + 0.003).abs() < 1e-17);
        assert!((cen[0] - 0.65).abs() < 1e-15 && (cen[1] - 0.25).abs() < 1e-15);
        assert!(p.level.iter().all(|&l| l == 0));
        // the same four children outside the fine box: merged back
        for i in 0..4 {
            p.x[i][1] += 0.5;
        }
        let ch = r.apply(&mut p, &mut next, 0.0);
        assert_eq!((ch.split, ch.merged, p.n_owned), (0, 1, 1));
        assert_eq!(p.m[0], 0.01);
        assert!((p.v[0][0] - 0.7).abs() < 1e-15 && (p.v[0][1] + 0.3).abs() < 1e-15);
        assert!((p.x[0][0] - 0.65).abs() < 1e-15 && (p.x[0][1] - 0.75).abs() < 1e-15);
        assert_eq!((p.level[0], p.id[0]), (1, 0));
    }
}
