//! The cell scan with resolution levels: one grid per h group (h factors
//! s in [2^g, 2^(g+1))), each with cells of half its own largest list
//! radius, so that a fine particle scans fine cells and reaches a coarse
//! group's cells only where they come within its pair radius.
//!
//! A pair is listed within `min(base (s_i + max(0, (s_j − s_i)/2)) + pad,
//! R)` ([`super::NeighborSearch::pair_support`]; R the list radius at the
//! coarsest support); against group g that is at most `r_ig = min(base
//! (s_i + max(0, (s_max,g − s_i)/2)) + pad, R)`, so particle
//! i scans the cells of g within r_ig (a block of `ceil(r_ig / cell_g)`
//! cells to each side, clipped to g's grid, less the cells wholly farther)
//! and keeps each candidate by the pair's own radius.
//!
//! Why: one grid at the coarsest level's support made a fine particle of
//! three levels scan 4^D times the volume it needs (the scan took 18 % of a
//! step of the 12-per-d0 drop with three levels; docs/multi-resolution.md,
//! stop 38). The entries and their order within a group are those of a
//! scan of that group alone; one level never comes here (its list is
//! [`super::scan`]'s, bit for bit).

use super::SearchError;
use super::grid::{Grid, cell_starts, counting_sort};
use super::list::{ListChunk, NeighborList};
use super::scan::IOTA;
use crate::simd::{Cpu, Lanes, W};

/// At most this many h groups (s up to 2^16).
const MAX_GROUPS: usize = 16;

/// The group of an h factor s: floor(log2 s), s ≥ 1.
fn group_of(s: f64) -> usize {
    (s.max(1.0).log2().floor() as usize).min(MAX_GROUPS - 1)
}

/// The particles of one h group, sorted by the cells of its grid.
struct Group<const D: usize> {
    grid: Grid<D>,
    cell: f64,
    cell_start: Vec<u32>,
    /// Particle indices (into the particle arrays) in cell order.
    items: Vec<u32>,
    /// Their positions and h factors, in the same order.
    xs: Vec<[f64; D]>,
    hss: Vec<f64>,
    /// The group's largest h factor.
    smax: f64,
}

/// What the scan of one rebuild reads.
pub(super) struct LevelScan<'a, const D: usize> {
    groups: Vec<Group<D>>,
    x: &'a [[f64; D]],
    hs: &'a [f64],
    base: f64,
    pad: f64,
    /// The list radius at the coarsest support: no pair is listed beyond.
    radius: f64,
}

/// Fills `list` with the owned particles' neighbours within each pair's
/// radius `min(base (s_i + max(0, (s_j − s_i)/2)) + pad, radius)` (`hs`:
/// every particle's h factor s).
#[allow(clippy::too_many_arguments)]
pub(super) fn build_list_levels<const D: usize>(
    list: &mut NeighborList,
    x: &[[f64; D]],
    n_owned: usize,
    radius: f64,
    ids: &[u32],
    hs: &[f64],
    base: f64,
    pad: f64,
) -> Result<(), SearchError> {
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); MAX_GROUPS];
    for (j, &s) in hs.iter().enumerate().take(x.len()) {
        members[group_of(s)].push(j as u32);
    }
    let mut groups = Vec::new();
    for m in members.iter().filter(|m| !m.is_empty()) {
        let smax = m.iter().map(|&j| hs[j as usize]).fold(1.0, f64::max);
        let cell = 0.5 * (base * smax + pad).min(radius);
        let gx: Vec<[f64; D]> = m.iter().map(|&j| x[j as usize]).collect();
        let gids: Vec<u32> = m.iter().map(|&j| ids[j as usize]).collect();
        let grid = Grid::around(&gx, cell, &gids)?;
        let keys: Vec<u32> = gx.iter().map(|xi| grid.cell_of(xi) as u32).collect();
        let cell_start = cell_starts(&keys, grid.ncells);
        let items: Vec<u32> = counting_sort(&keys, grid.ncells)
            .into_iter()
            .map(|k| m[k as usize])
            .collect();
        let xs = items.iter().map(|&j| x[j as usize]).collect();
        let hss = items.iter().map(|&j| hs[j as usize]).collect();
        groups.push(Group {
            grid,
            cell,
            cell_start,
            items,
            xs,
            hss,
            smax,
        });
    }
    let scan = LevelScan {
        groups,
        x,
        hs,
        base,
        pad,
        radius,
    };
    let lanes = crate::simd::Impl::chosen();
    list.fill_chunks(n_owned, |i0, i1, chunk| {
        // SAFETY: the CPU has the lanes' instructions (Impl::chosen); the
        // scan reads only the sorted arrays' own entries
        unsafe { scan_levels_chunk_with(lanes, &scan, i0, i1, chunk) }
    });
    Ok(())
}

impl<const D: usize> LevelScan<'_, D> {
    /// The lists of owned particles i0..i1 into `chunk`: group by group,
    /// cell by cell of the clipped block in lexicographic order, and
    /// within a cell in storage order, eight candidates at a time.
    #[inline(always)]
    fn chunk<V: Lanes>(&self, cpu: Cpu<V>, i0: usize, i1: usize, chunk: &mut ListChunk) {
        let (offsets, idx) = (&mut chunk.offsets, &mut chunk.idx);
        offsets.clear();
        offsets.push(0);
        let mut len = 0usize;
        for i in i0..i1 {
            let (xi, si) = (self.x[i], self.hs[i]);
            for g in &self.groups {
                let r =
                    (self.base * (si + (0.5 * (g.smax - si)).max(0.0)) + self.pad).min(self.radius);
                let r2 = r * r;
                // the block of cells within r, clipped to the group's grid
                let k = (r / g.cell).ceil();
                let mut lo = [0usize; D];
                let mut hi = [0usize; D];
                let mut outside = false;
                for a in 0..D {
                    let c = ((xi[a] - g.grid.lo[a]) * g.grid.inv).floor();
                    let (l, h) = ((c - k).max(0.0), (c + k).min(g.grid.dims[a] as f64 - 1.0));
                    if l > h {
                        outside = true;
                        break;
                    }
                    (lo[a], hi[a]) = (l as usize, h as usize);
                }
                if outside {
                    continue;
                }
                let mut cc = lo;
                'cells: loop {
                    let mut gap2 = 0.0;
                    for a in 0..D {
                        let l = g.grid.lo[a] + cc[a] as f64 * g.cell;
                        let d = if xi[a] < l {
                            l - xi[a]
                        } else if xi[a] > l + g.cell {
                            xi[a] - l - g.cell
                        } else {
                            0.0
                        };
                        gap2 += d * d;
                    }
                    if gap2 < r2 {
                        let cl = g.grid.linear(&cc);
                        let (s0, s1) = (g.cell_start[cl] as usize, g.cell_start[cl + 1] as usize);
                        if idx.len() < len + (s1 - s0) + W {
                            idx.resize(len + (s1 - s0) + W, 0);
                        }
                        len = self.scan_cell::<V>(cpu, g, i, s0, s1, idx, len);
                    }
                    // the next cell, the last axis fastest
                    let mut a = D;
                    loop {
                        if a == 0 {
                            break 'cells;
                        }
                        a -= 1;
                        if cc[a] < hi[a] {
                            cc[a] += 1;
                            break;
                        }
                        cc[a] = lo[a];
                    }
                }
            }
            offsets.push(len as u32);
        }
        idx.truncate(len);
    }

    /// Appends to `idx` (from `len`, room reserved) the candidates
    /// `s0..s1` of group g (in cell order) within their pair radius of
    /// particle i; returns the new length.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn scan_cell<V: Lanes>(
        &self,
        cpu: Cpu<V>,
        g: &Group<D>,
        i: usize,
        s0: usize,
        s1: usize,
        idx: &mut [u32],
        mut len: usize,
    ) -> usize {
        let (xi, si) = (self.x[i], self.hs[i]);
        let base = g.xs.as_ptr() as *const f64;
        let nx = g.xs.len();
        let mut s = s0;
        while s < s1 {
            let n = (s1 - s).min(W);
            let valid = if n == W { 0xffu8 } else { (1u8 << n) - 1 };
            // lanes past the cell's end read the start of the arrays
            // instead (masked out)
            let (pos, items) = if s + W <= nx {
                let items: &[u32; W] = g.items[s..s + W].try_into().expect("8");
                (
                    V::idx_scale(cpu.load_idx(&IOTA), 1, s as i32),
                    cpu.load_idx(items),
                )
            } else {
                let (mut at, mut pad) = ([0u32; W], [g.items[0]; W]);
                for l in 0..n {
                    at[l] = (s + l) as u32;
                    pad[l] = g.items[s + l];
                }
                (cpu.load_idx(&at), cpu.load_idx(&pad))
            };
            let mut d2 = cpu.splat(0.0);
            for c in 0..D {
                let ic = V::idx_scale(pos, D as i32, c as i32);
                // SAFETY: every lane's index lies inside xs (s + 8 ≤ nx, or
                // the lanes past the cell read index 0)
                let d = cpu.splat(xi[c]).sub(unsafe { V::gather_at(base, ic) });
                d2 = d2.add(d.mul(d));
            }
            // r = base (s_i + max(0, (s_j − s_i)/2)) + pad
            let vsi = cpu.splat(si);
            // SAFETY: as above (hss is as long as xs)
            let sj = unsafe { V::gather_at(g.hss.as_ptr(), V::idx_scale(pos, 1, 0)) };
            let ds = sj.sub(vsi).mul(cpu.splat(0.5)).max0();
            let r = vsi
                .add(ds)
                .mul(cpu.splat(self.base))
                .add(cpu.splat(self.pad));
            let keep = d2.lt(r.mul(r))
                & d2.lt(cpu.splat(self.radius * self.radius))
                & !V::idx_eq(items, i as i32)
                & valid;
            let room: &mut [u32; W] = (&mut idx[len..len + W]).try_into().expect("8");
            len += V::compress(items, keep, room);
            s += n;
        }
        len
    }
}

/// [`LevelScan::chunk`] as a function, for [`crate::lane_dispatch`].
#[inline(always)]
fn scan_levels_chunk<V: Lanes, const D: usize>(
    cpu: Cpu<V>,
    scan: &LevelScan<'_, D>,
    i0: usize,
    i1: usize,
    chunk: &mut ListChunk,
) {
    scan.chunk::<V>(cpu, i0, i1, chunk)
}

crate::lane_dispatch!(unsafe fn scan_levels_chunk_with[const D: usize](
    scan: &LevelScan<'_, D>,
    i0: usize,
    i1: usize,
    chunk: &mut ListChunk,
) -> () = scan_levels_chunk[D]);

#[cfg(test)]
mod tests {
    use super::*;

    /// The list with levels holds exactly the pairs within their radius,
    /// across h groups (fine, ramp and two coarse levels), against brute
    /// force.
    #[test]
    fn the_list_with_levels_holds_every_pair_within_its_radius() {
        let n = 3000;
        let mut rnd = crate::verify::cases::unit_random(987654321);
        let x: Vec<[f64; 3]> = (0..n).map(|_| [rnd(), rnd(), 0.5 * rnd()]).collect();
        // h factor from 1 near x = 0 to 5 at x = 1: groups 0, 1 and 2
        let hs: Vec<f64> = x.iter().map(|p| 1.0 + 4.0 * p[0] * p[0]).collect();
        let ids: Vec<u32> = (0..n as u32).collect();
        let (base, pad) = (0.03, 0.006);
        // the list radius at the coarsest support caps the pair radius
        let radius = 0.135;
        let n_owned = 2500;
        let mut list = NeighborList::default();
        super::super::scan::build_list(
            &mut list,
            &x,
            n_owned,
            radius,
            &ids,
            Some((&hs, base, pad)),
        )
        .unwrap();
        for i in 0..n_owned {
            let mut found: Vec<u32> = list.of(i).to_vec();
            found.sort();
            let mut brute: Vec<u32> = (0..n)
                .filter(|&j| j != i)
                .filter(|&j| {
                    let r = base * (hs[i] + (0.5 * (hs[j] - hs[i])).max(0.0)) + pad;
                    let d2 = crate::vector::norm2(&crate::vector::sub(&x[i], &x[j]));
                    d2 < r * r && d2 < radius * radius
                })
                .map(|j| j as u32)
                .collect();
            brute.sort();
            assert_eq!(found, brute, "particle {i} (s = {})", hs[i]);
        }
    }
}
