//! The cell grid and the counting sort of particles by cell.

use super::SearchError;

/// A uniform grid of cubic cells over a bounding box.
pub(super) struct Grid<const D: usize> {
    pub(super) lo: [f64; D],
    pub(super) inv: f64,
    pub(super) dims: [usize; D],
    pub(super) ncells: usize,
}

pub(super) const MAX_CELLS: usize = 1 << 27;

impl<const D: usize> Grid<D> {
    pub(super) fn around(x: &[[f64; D]], cell: f64, ids: &[u32]) -> Result<Self, SearchError> {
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
    pub(super) fn coords(&self, x: &[f64; D]) -> [usize; D] {
        std::array::from_fn(|k| (((x[k] - self.lo[k]) * self.inv) as usize).min(self.dims[k] - 1))
    }

    #[inline]
    pub(super) fn linear(&self, c: &[usize; D]) -> usize {
        let mut idx = 0;
        for k in 0..D {
            idx = idx * self.dims[k] + c[k];
        }
        idx
    }

    #[inline]
    pub(super) fn cell_of(&self, x: &[f64; D]) -> usize {
        self.linear(&self.coords(x))
    }
}

/// Where each cell's entries start in the order of [`counting_sort`]:
/// `ncells + 1` offsets (cell b holds `start[b]..start[b + 1]`).
pub(super) fn cell_starts(keys: &[u32], ncells: usize) -> Vec<u32> {
    let mut start = vec![0u32; ncells + 1];
    for &k in keys {
        start[k as usize + 1] += 1;
    }
    for b in 0..ncells {
        start[b + 1] += start[b];
    }
    start
}

/// Stable counting sort: returns the permutation that orders `keys`.
pub(super) fn counting_sort(keys: &[u32], nbins: usize) -> Vec<u32> {
    let mut start = cell_starts(keys, nbins);
    let mut order = vec![0u32; keys.len()];
    for (i, &k) in keys.iter().enumerate() {
        let s = &mut start[k as usize];
        order[*s as usize] = i as u32;
        *s += 1;
    }
    order
}
