//! The CSR neighbour list and the chunks it is built and read in.

use rayon::prelude::*;

/// Compressed neighbour list, in chunks of [`LIST_CHUNK`] owned particles:
/// the neighbours of owned particle `i` are indices into the particle arrays
/// (owned or halo), in the order the cell scan meets them (sorting them
/// costs half a rebuild and made no pass faster). The chunks are built in parallel and
/// keep their buffers from one rebuild to the next, so a rebuild neither
/// allocates nor copies the (hundreds of MB) list.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    pub(super) chunks: Vec<ListChunk>,
    /// The particle count [`check_bounds`](Self::check_bounds) last
    /// passed (0: not checked since the list changed).
    pub(super) checked_len: AtomicUsizeClone,
}

/// An atomic that clones by value (for `#[derive(Clone)]`).
#[derive(Debug, Default)]
pub(super) struct AtomicUsizeClone(std::sync::atomic::AtomicUsize);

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
pub(super) struct ListChunk {
    /// `offsets[k]..offsets[k+1]` indexes `idx` for particle `chunk·LIST_CHUNK + k`.
    pub(super) offsets: Vec<u32>,
    pub(super) idx: Vec<u32>,
    /// Per particle of the chunk: every entry carries the particle's own
    /// tag (see [`NeighborList::mark_pure`]); empty: not marked.
    pub(super) pure: Vec<bool>,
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

    /// Fills the chunks of the owned particles 0..n_owned in parallel:
    /// `f(i0, i1, chunk)` writes the lists of particles i0..i1.
    pub(super) fn fill_chunks<F>(&mut self, n_owned: usize, f: F)
    where
        F: Fn(usize, usize, &mut ListChunk) + Sync + Send,
    {
        self.chunks
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, chunk)| {
                let i0 = c * LIST_CHUNK;
                f(i0, (i0 + LIST_CHUNK).min(n_owned), chunk)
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
    pub(super) src: &'a ListChunk,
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
    pub(super) dst: &'a mut ListChunk,
    /// Entries written (the buffer may be longer).
    pub(super) len: usize,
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
