//! The cell scan that builds the lists, eight candidates at a time in
//! the lanes of [`crate::simd`].

use super::SearchError;
use super::grid::{Grid, cell_starts, counting_sort};
use super::list::{LIST_CHUNK, ListChunk, NeighborList};
use super::scan_levels::build_list_levels;
use crate::simd::{Cpu, Lanes, W};

pub(super) fn build_list<const D: usize>(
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
    if let Some((hs, base, pad)) = pairs {
        return build_list_levels(list, x, n_owned, radius, ids, hs, base, pad);
    }
    // Cells of half the list radius: the 5^D block around a particle's cell,
    // less the cells wholly farther than the radius, holds ~2.5x the
    // neighbours instead of the ~6x of a 3^D block of full-radius cells.
    let cell = 0.5 * radius;
    let grid = Grid::around(x, cell, ids)?;
    let keys: Vec<u32> = x.iter().map(|xi| grid.cell_of(xi) as u32).collect();
    let cell_start = cell_starts(&keys, grid.ncells);
    let items = counting_sort(&keys, grid.ncells);
    // the particles' positions in cell order, so the scan reads memory in order
    let xs: Vec<[f64; D]> = items.iter().map(|&j| x[j as usize]).collect();
    let scan = CellScan {
        grid: &grid,
        cell,
        cell_start: &cell_start,
        items: &items,
        xs: &xs,
        x,
        r2: radius * radius,
    };
    let lanes = crate::simd::Impl::chosen();
    list.fill_chunks(n_owned, |i0, i1, chunk| {
        // SAFETY: the CPU has the lanes' instructions (Impl::chosen); the
        // scan reads only the sorted arrays' own entries
        unsafe { scan_chunk_with(lanes, &scan, i0, i1, chunk) }
    });
    Ok(())
}

/// The sorted particles of one rebuild, for scanning cells.
pub(super) struct CellScan<'a, const D: usize> {
    pub(super) grid: &'a Grid<D>,
    pub(super) cell: f64,
    pub(super) cell_start: &'a [u32],
    /// Particle indices in cell order.
    pub(super) items: &'a [u32],
    /// Their positions, in the same order.
    pub(super) xs: &'a [[f64; D]],
    pub(super) x: &'a [[f64; D]],
    pub(super) r2: f64,
}

/// Lane numbers 0…7 (a constant in memory, loaded as a vector).
pub(super) static IOTA: [u32; W] = [0, 1, 2, 3, 4, 5, 6, 7];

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
                        let keep = d2.lt(cpu.splat(self.r2)) & !V::idx_eq(ids, i as i32) & valid;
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
pub(super) fn scan_chunk<V: Lanes, const D: usize>(
    cpu: Cpu<V>,
    scan: &CellScan<'_, D>,
    i0: usize,
    i1: usize,
    chunk: &mut ListChunk,
) {
    scan.chunk::<V>(cpu, i0, i1, chunk)
}

crate::lane_dispatch!(pub(super) unsafe fn scan_chunk_with[const D: usize](
    scan: &CellScan<'_, D>,
    i0: usize,
    i1: usize,
    chunk: &mut ListChunk,
) -> () = scan_chunk[D]);
