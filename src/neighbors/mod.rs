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

pub mod skin;

use crate::particles::{HaloFields, Particles};
use crate::simd::{Cpu, Lanes, W};
use crate::vector::norm2;
use rayon::prelude::*;
use skin::{Decision, SkinControl};

/// The simulation box, which axes are periodic and which faces are
/// symmetry planes (`mirror[k][0]` at lo, `mirror[k][1]` at hi).
#[derive(Clone, Copy, Debug)]
pub struct Domain<const D: usize> {
    pub lo: [f64; D],
    pub hi: [f64; D],
    pub periodic: [bool; D],
    pub mirror: [[bool; 2]; D],
}

impl<const D: usize> Domain<D> {
    /// A box with the given periodic axes and no symmetry planes.
    pub fn new(lo: [f64; D], hi: [f64; D], periodic: [bool; D]) -> Self {
        Domain {
            lo,
            hi,
            periodic,
            mirror: [[false; 2]; D],
        }
    }

    pub fn length(&self, k: usize) -> f64 {
        self.hi[k] - self.lo[k]
    }

    /// Mirrors owned particles that crossed a symmetry plane back inside
    /// (position and normal velocity reflected: what the particle's mirror
    /// image did).
    pub fn reflect(&self, p: &mut Particles<D>) {
        if !self.mirror.iter().flatten().any(|m| *m) {
            return;
        }
        let n = p.n_owned;
        for i in 0..n {
            for k in 0..D {
                let (x, v) = (&mut p.x[i][k], &mut p.v[i][k]);
                if self.mirror[k][0] && *x < self.lo[k] {
                    *x = 2.0 * self.lo[k] - *x;
                    *v = -*v;
                }
                if self.mirror[k][1] && *x > self.hi[k] {
                    *x = 2.0 * self.hi[k] - *x;
                    *v = -*v;
                }
            }
        }
    }
}

/// Compressed neighbour list, in chunks of [`LIST_CHUNK`] owned particles:
/// the neighbours of owned particle `i` are indices into the particle arrays
/// (owned or halo), in the order the cell scan meets them (sorting them
/// costs half a rebuild and made no pass faster). The chunks are built in parallel and
/// keep their buffers from one rebuild to the next, so a rebuild neither
/// allocates nor copies the (hundreds of MB) list.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    chunks: Vec<ListChunk>,
    /// The particle count [`check_bounds`](Self::check_bounds) last
    /// passed (0: not checked since the list changed).
    checked_len: AtomicUsizeClone,
}

/// An atomic that clones by value (for `#[derive(Clone)]`).
#[derive(Debug, Default)]
struct AtomicUsizeClone(std::sync::atomic::AtomicUsize);

impl Clone for AtomicUsizeClone {
    fn clone(&self) -> Self {
        use std::sync::atomic::Ordering::Relaxed;
        AtomicUsizeClone(self.0.load(Relaxed).into())
    }
}

impl std::ops::Deref for AtomicUsizeClone {
    type Target = std::sync::atomic::AtomicUsize;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

#[derive(Clone, Debug, Default)]
struct ListChunk {
    /// `offsets[k]..offsets[k+1]` indexes `idx` for particle `chunk·LIST_CHUNK + k`.
    offsets: Vec<u32>,
    idx: Vec<u32>,
    /// Per particle of the chunk: every entry carries the particle's own
    /// tag (see [`NeighborList::mark_pure`]); empty: not marked.
    pure: Vec<bool>,
}

/// Owned particles per list chunk (a power of two).
pub const LIST_CHUNK: usize = 2048;

impl NeighborList {
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let c = &self.chunks[i / LIST_CHUNK];
        let k = i % LIST_CHUNK;
        &c.idx[c.offsets[k] as usize..c.offsets[k + 1] as usize]
    }

    /// Whether every entry of owned particle i is a fluid particle of i's
    /// own fluid, as marked at the rebuild ([`mark_pure`](Self::mark_pure));
    /// false when not marked.
    #[inline]
    pub fn is_pure(&self, i: usize) -> bool {
        let c = &self.chunks[i / LIST_CHUNK];
        c.pure.get(i % LIST_CHUNK).copied().unwrap_or(false)
    }

    /// Marks the owned particles whose entries all carry their own `tag`
    /// (phase | wall bit, `particles::particle_tags`): a particle of
    /// the bulk, with no other fluid and no wall in its list. Phases and
    /// kinds change only at rebuilds, so the marks hold until the next one,
    /// and a sub-list ([`par_filter`](Self::par_filter)) inherits them.
    pub fn mark_pure(&mut self, tag: &[i32]) {
        self.chunks.par_iter_mut().enumerate().for_each(|(c, ch)| {
            let count = ch.offsets.len().saturating_sub(1);
            ch.pure.clear();
            for k in 0..count {
                let t = tag[c * LIST_CHUNK + k];
                let l = &ch.idx[ch.offsets[k] as usize..ch.offsets[k + 1] as usize];
                ch.pure.push(l.iter().all(|&j| tag[j as usize] == t));
            }
        });
    }

    /// Total number of entries (pairs i → j).
    pub fn entries(&self) -> usize {
        self.chunks.iter().map(|c| c.idx.len()).sum()
    }

    /// Panics unless every entry indexes an array of `len` particles (the
    /// lane loops of [`crate::simd`] read without bounds checks). The
    /// check runs once per list: it is remembered for that `len`.
    pub fn check_bounds(&self, len: usize) {
        use std::sync::atomic::Ordering::Relaxed;
        if self.checked_len.load(Relaxed) == len {
            return;
        }
        let ok = self
            .chunks
            .par_iter()
            .all(|c| c.idx.iter().all(|&j| (j as usize) < len));
        assert!(ok, "a neighbour-list entry beyond the {len} particles");
        assert!(
            len.saturating_mul(3) < i32::MAX as usize,
            "{len} particles on one rank: too many for 32-bit gathers"
        );
        self.checked_len.store(len, Relaxed);
    }

    /// Fills `out` with a sub-list of this one, chunk by chunk in parallel:
    /// `f(first, src, dst, item)` gets the first owned particle of a chunk,
    /// the chunk's lists, a writer for its sub-lists and the chunk's item
    /// of `per_chunk` (e.g. chunks of output arrays, [`LIST_CHUNK`] long),
    /// and must call [`ChunkWriter::end`] once per particle of the chunk.
    /// `out` keeps its buffers from one call to the next.
    pub fn par_filter<I, F>(&self, out: &mut NeighborList, per_chunk: I, f: F)
    where
        I: IndexedParallelIterator,
        F: Fn(usize, ChunkReader<'_>, &mut ChunkWriter<'_>, I::Item) + Sync + Send,
    {
        assert_eq!(
            per_chunk.len(),
            self.chunks.len(),
            "one item per list chunk"
        );
        out.chunks
            .resize_with(self.chunks.len(), ListChunk::default);
        // a sub-list indexes what its source did
        use std::sync::atomic::Ordering::Relaxed;
        out.checked_len
            .store(self.checked_len.load(Relaxed), Relaxed);
        self.chunks
            .par_iter()
            .zip(out.chunks.par_iter_mut())
            .zip(per_chunk)
            .enumerate()
            .for_each(|(c, ((src, dst), item))| {
                dst.offsets.clear();
                dst.offsets.push(0);
                // a sub-list of a pure list is pure
                dst.pure.clear();
                dst.pure.extend_from_slice(&src.pure);
                let count = src.offsets.len().saturating_sub(1);
                let mut w = ChunkWriter { dst, len: 0 };
                f(c * LIST_CHUNK, ChunkReader { src }, &mut w, item);
                assert_eq!(w.dst.offsets.len(), count + 1, "one end() per particle");
                let len = w.len;
                dst.idx.truncate(len);
            });
    }
}

/// Read access to one chunk of a [`NeighborList`] (see
/// [`NeighborList::par_filter`]).
#[derive(Clone, Copy)]
pub struct ChunkReader<'a> {
    src: &'a ListChunk,
}

impl ChunkReader<'_> {
    /// Particles in the chunk.
    pub fn len(&self) -> usize {
        self.src.offsets.len().saturating_sub(1)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Neighbours of the chunk's k-th particle.
    #[inline]
    pub fn of(&self, k: usize) -> &[u32] {
        &self.src.idx[self.src.offsets[k] as usize..self.src.offsets[k + 1] as usize]
    }
}

/// Writes one chunk of a filtered [`NeighborList`]: for each particle,
/// [`begin`](Self::begin) with the number of candidates, the kept entries
/// eight slots at a time ([`room`](Self::room), [`advance`](Self::advance):
/// no branch on which are kept), then [`end`](Self::end).
pub struct ChunkWriter<'a> {
    dst: &'a mut ListChunk,
    /// Entries written (the buffer may be longer).
    len: usize,
}

impl ChunkWriter<'_> {
    /// Makes room for `n` more entries (and eight spare, for
    /// [`room`](Self::room)).
    #[inline]
    pub fn begin(&mut self, n: usize) {
        if self.dst.idx.len() < self.len + n + 8 {
            self.dst.idx.resize(self.len + n + 8, 0);
        }
    }
    /// The next eight slots, to write up to eight entries at once; then
    /// [`advance`](Self::advance) by the number written. At most
    /// [`begin`](Self::begin)'s `n` entries may be written in all.
    #[inline(always)]
    pub fn room(&mut self) -> &mut [u32; 8] {
        (&mut self.dst.idx[self.len..self.len + 8])
            .try_into()
            .expect("eight slots")
    }
    #[inline(always)]
    pub fn advance(&mut self, k: usize) {
        debug_assert!(k <= 8);
        self.len += k;
    }
    /// Closes the current particle's sub-list.
    #[inline]
    pub fn end(&mut self) {
        self.dst.offsets.push(self.len as u32);
    }
}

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

/// A uniform grid of cubic cells over a bounding box.
struct Grid<const D: usize> {
    lo: [f64; D],
    inv: f64,
    dims: [usize; D],
    ncells: usize,
}

const MAX_CELLS: usize = 1 << 27;

impl<const D: usize> Grid<D> {
    fn around(x: &[[f64; D]], cell: f64, ids: &[u32]) -> Result<Self, SearchError> {
        let mut lo = [f64::INFINITY; D];
        let mut hi = [f64::NEG_INFINITY; D];
        for (i, xi) in x.iter().enumerate() {
            for k in 0..D {
                if !xi[k].is_finite() {
                    return Err(SearchError::NotFinite {
                        id: ids[i],
                        pos: xi.to_vec(),
                    });
                }
                lo[k] = lo[k].min(xi[k]);
                hi[k] = hi[k].max(xi[k]);
            }
        }
        let mut dims = [1usize; D];
        let mut ncells = 1usize;
        for k in 0..D {
            let nk = ((hi[k] - lo[k]) / cell).floor() + 1.0;
            if nk > MAX_CELLS as f64 {
                return Err(SearchError::TooManyCells {
                    cells: usize::MAX,
                    limit: MAX_CELLS,
                });
            }
            dims[k] = nk as usize;
            ncells = ncells.saturating_mul(dims[k]);
        }
        if ncells > MAX_CELLS {
            return Err(SearchError::TooManyCells {
                cells: ncells,
                limit: MAX_CELLS,
            });
        }
        Ok(Grid {
            lo,
            inv: 1.0 / cell,
            dims,
            ncells,
        })
    }

    #[inline]
    fn coords(&self, x: &[f64; D]) -> [usize; D] {
        std::array::from_fn(|k| (((x[k] - self.lo[k]) * self.inv) as usize).min(self.dims[k] - 1))
    }

    #[inline]
    fn linear(&self, c: &[usize; D]) -> usize {
        let mut idx = 0;
        for k in 0..D {
            idx = idx * self.dims[k] + c[k];
        }
        idx
    }

    #[inline]
    fn cell_of(&self, x: &[f64; D]) -> usize {
        self.linear(&self.coords(x))
    }
}

/// Stable counting sort: returns the permutation that orders `keys`.
fn counting_sort(keys: &[u32], nbins: usize) -> Vec<u32> {
    let mut start = vec![0u32; nbins + 1];
    for &k in keys {
        start[k as usize + 1] += 1;
    }
    for b in 0..nbins {
        start[b + 1] += start[b];
    }
    let mut order = vec![0u32; keys.len()];
    for (i, &k) in keys.iter().enumerate() {
        let s = &mut start[k as usize];
        order[*s as usize] = i as u32;
        *s += 1;
    }
    order
}

fn build_list<const D: usize>(
    list: &mut NeighborList,
    x: &[[f64; D]],
    n_owned: usize,
    radius: f64,
    ids: &[u32],
    pairs: Option<(&[f64], f64, f64)>,
) -> Result<(), SearchError> {
    let nchunks = n_owned.div_ceil(LIST_CHUNK);
    list.chunks.resize_with(nchunks, ListChunk::default);
    list.checked_len
        .store(0, std::sync::atomic::Ordering::Relaxed);
    if n_owned == 0 {
        return Ok(());
    }
    // Cells of half the list radius: the 5^D block around a particle's cell,
    // less the cells wholly farther than the radius, holds ~2.5x the
    // neighbours instead of the ~6x of a 3^D block of full-radius cells.
    let cell = 0.5 * radius;
    let grid = Grid::around(x, cell, ids)?;
    let keys: Vec<u32> = x.iter().map(|xi| grid.cell_of(xi) as u32).collect();
    let mut cell_start = vec![0u32; grid.ncells + 1];
    for &k in &keys {
        cell_start[k as usize + 1] += 1;
    }
    for b in 0..grid.ncells {
        cell_start[b + 1] += cell_start[b];
    }
    let items = counting_sort(&keys, grid.ncells);
    // the particles' positions in cell order, so the scan reads memory in order
    let xs: Vec<[f64; D]> = items.iter().map(|&j| x[j as usize]).collect();
    // with levels: the h factors in cell order
    let hss: Vec<f64> = pairs.map_or(Vec::new(), |(hs, _, _)| {
        items.iter().map(|&j| hs[j as usize]).collect()
    });
    let scan = CellScan {
        pairs: pairs.map(|(hs, base, pad)| PairRadius {
            hs,
            hss: &hss,
            base,
            pad,
        }),
        grid: &grid,
        cell,
        cell_start: &cell_start,
        items: &items,
        xs: &xs,
        x,
        r2: radius * radius,
    };
    let lanes = crate::simd::Impl::chosen();
    list.chunks
        .par_iter_mut()
        .enumerate()
        .for_each(|(c, chunk)| {
            let i0 = c * LIST_CHUNK;
            let i1 = (i0 + LIST_CHUNK).min(n_owned);
            // SAFETY: the CPU has the lanes' instructions (Impl::chosen);
            // the scan reads only the sorted arrays' own entries
            unsafe {
                scan_chunk_with(lanes, &scan, i0, i1, chunk);
            }
        });
    Ok(())
}

/// The sorted particles of one rebuild, for scanning cells.
struct CellScan<'a, const D: usize> {
    grid: &'a Grid<D>,
    cell: f64,
    cell_start: &'a [u32],
    /// Particle indices in cell order.
    items: &'a [u32],
    /// Their positions, in the same order.
    xs: &'a [[f64; D]],
    x: &'a [[f64; D]],
    r2: f64,
    pairs: Option<PairRadius<'a>>,
}

/// The per-pair list radius with levels (see [`NeighborSearch::pair_support`]).
struct PairRadius<'a> {
    /// The h factors in storage order and in cell order.
    hs: &'a [f64],
    hss: &'a [f64],
    base: f64,
    pad: f64,
}

/// Lane numbers 0…7 (a constant in memory, loaded as a vector).
static IOTA: [u32; W] = [0, 1, 2, 3, 4, 5, 6, 7];

impl<const D: usize> CellScan<'_, D> {
    /// The lists of owned particles i0..i1 into `chunk`: every particle
    /// within the radius (itself excluded), cell by cell of the 5^D block
    /// in a fixed order, and within a cell in storage order, eight
    /// candidates at a time (see [`crate::simd`]).
    #[inline(always)]
    fn chunk<V: Lanes>(&self, cpu: Cpu<V>, i0: usize, i1: usize, chunk: &mut ListChunk) {
        let grid = self.grid;
        let (offsets, idx) = (&mut chunk.offsets, &mut chunk.idx);
        offsets.clear();
        offsets.push(0);
        let mut len = 0usize;
        let nblock = 5usize.pow(D as u32);
        let base = self.xs.as_ptr() as *const f64;
        let nx = self.xs.len();
        for i in i0..i1 {
            let xi = self.x[i];
            let ci = grid.coords(&xi);
            'cells: for b in 0..nblock {
                // offset of this cell in the 5^D block, and its distance
                let mut rem = b;
                let mut cc = [0usize; D];
                let mut gap2 = 0.0;
                for k in (0..D).rev() {
                    let o = (rem % 5) as isize - 2;
                    rem /= 5;
                    let v = ci[k] as isize + o;
                    if v < 0 || v >= grid.dims[k] as isize {
                        continue 'cells;
                    }
                    cc[k] = v as usize;
                    let lo = grid.lo[k] + v as f64 * self.cell;
                    let g = if xi[k] < lo {
                        lo - xi[k]
                    } else if xi[k] > lo + self.cell {
                        xi[k] - lo - self.cell
                    } else {
                        0.0
                    };
                    gap2 += g * g;
                }
                if gap2 >= self.r2 {
                    continue;
                }
                let cl = grid.linear(&cc);
                let (s0, s1) = (
                    self.cell_start[cl] as usize,
                    self.cell_start[cl + 1] as usize,
                );
                if idx.len() < len + (s1 - s0) + W {
                    idx.resize(len + (s1 - s0) + W, 0);
                }
                let mut s = s0;
                while s < s1 {
                    let n = (s1 - s).min(W);
                    let valid = if n == W { 0xffu8 } else { (1u8 << n) - 1 };
                    // lanes past the cell's end read the start of the
                    // array instead (masked out)
                    let (first, mut pad) = if s + W <= nx {
                        (s, [0u32; W])
                    } else {
                        (0, [0; W])
                    };
                    {
                        let (pos, ids) = if first == s {
                            let ids: &[u32; W] = self.items[s..s + W].try_into().expect("8");
                            (
                                V::idx_scale(cpu.load_idx(&IOTA), 1, s as i32),
                                cpu.load_idx(ids),
                            )
                        } else {
                            let mut at = [0u32; W];
                            for l in 0..n {
                                at[l] = (s + l) as u32;
                                pad[l] = self.items[s + l];
                            }
                            (cpu.load_idx(&at), cpu.load_idx(&pad))
                        };
                        let mut d2 = cpu.splat(0.0);
                        for c in 0..D {
                            let ic = V::idx_scale(pos, D as i32, c as i32);
                            // SAFETY: the indices first..first+8 lie inside xs (nx ≥ 8
                            // here, or the pad is used)
                            let d = cpu.splat(xi[c]).sub(unsafe { V::gather_at(base, ic) });
                            d2 = d2.add(d.mul(d));
                        }
                        let mut keep =
                            d2.lt(cpu.splat(self.r2)) & !V::idx_eq(ids, i as i32) & valid;
                        if let Some(pr) = &self.pairs {
                            // r = base (s_i + max(0, (s_j − s_i)/2)) + pad
                            let si = cpu.splat(pr.hs[i]);
                            // SAFETY: as above (hss is as long as xs)
                            let sj =
                                unsafe { V::gather_at(pr.hss.as_ptr(), V::idx_scale(pos, 1, 0)) };
                            let ds = sj.sub(si).mul(cpu.splat(0.5)).max0();
                            let r = si.add(ds).mul(cpu.splat(pr.base)).add(cpu.splat(pr.pad));
                            keep &= d2.lt(r.mul(r));
                        }
                        let room: &mut [u32; W] = (&mut idx[len..len + W]).try_into().expect("8");
                        len += V::compress(ids, keep, room);
                    }
                    s += n;
                }
            }
            offsets.push(len as u32);
        }
        idx.truncate(len);
    }
}

/// [`CellScan::chunk`] as a function, for [`crate::lane_dispatch`].
#[inline(always)]
fn scan_chunk<V: Lanes, const D: usize>(
    cpu: Cpu<V>,
    scan: &CellScan<'_, D>,
    i0: usize,
    i1: usize,
    chunk: &mut ListChunk,
) {
    scan.chunk::<V>(cpu, i0, i1, chunk)
}

crate::lane_dispatch!(unsafe fn scan_chunk_with[const D: usize](
    scan: &CellScan<'_, D>,
    i0: usize,
    i1: usize,
    chunk: &mut ListChunk,
) -> () = scan_chunk[D]);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_matches_brute_force_with_periodic_images() {
        // pseudo-random points in a periodic unit square
        let n = 500;
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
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
