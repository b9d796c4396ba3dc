//! Slab decomposition along x, balanced by particle count.
//!
//! Rank r owns the particles with `cuts[r] <= x < cuts[r + 1]` (the first
//! and last slabs are open-ended). The cuts are chosen at each
//! neighbour-list rebuild from a global histogram of the owned particles'
//! x (reduced over ranks, so every rank computes the same cuts) so that the
//! slabs hold equal numbers of particles, and no slab is thinner than the
//! list radius (a ghost then comes from a neighbouring slab only, and an
//! empty slab is allowed: its rank simply has no particles).

use super::Comm;

/// The slab boundaries: `cuts.len() == size + 1`, `cuts[0] = −∞`,
/// `cuts[size] = +∞`.
#[derive(Clone, Debug, PartialEq)]
pub struct Slabs {
    pub cuts: Vec<f64>,
}

impl Slabs {
    /// The rank whose slab holds `x` (along the decomposed axis).
    pub fn owner(&self, x: f64) -> usize {
        let n = self.cuts.len() - 1;
        // first cut above x, minus one
        let k = self.cuts[1..n].partition_point(|&c| c <= x);
        k.min(n - 1)
    }

    /// The ranks whose slab, widened by `r`, contains `x`; with `clip` the
    /// open ends of the first and last slab stop at (lo, hi) (a periodic
    /// axis: a shifted image beyond the domain is no one's ghost).
    pub fn near(
        &self,
        x: f64,
        r: f64,
        clip: Option<(f64, f64)>,
    ) -> impl Iterator<Item = usize> + '_ {
        let n = self.cuts.len() - 1;
        let (lo, hi) = clip.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        (0..n).filter(move |&k| x >= self.cuts[k].max(lo) - r && x < self.cuts[k + 1].min(hi) + r)
    }

    /// Balanced cuts for the owned positions `x0` (axis 0) of every rank,
    /// inside `[lo, hi]` (the domain along x), none closer than `min_width`.
    pub fn balance(comm: &Comm, x0: &[f64], lo: f64, hi: f64, min_width: f64) -> Slabs {
        let size = comm.size();
        let nb = 256 * size;
        let mut hist = vec![0.0f64; nb];
        let w = (hi - lo) / nb as f64;
        for &x in x0 {
            let b = (((x - lo) / w).floor().max(0.0) as usize).min(nb - 1);
            hist[b] += 1.0;
        }
        comm.sum_f64(&mut hist);
        let total: f64 = hist.iter().sum();
        let mut cuts = vec![f64::NEG_INFINITY];
        let mut acc = 0.0;
        let mut next = 1;
        for (b, h) in hist.iter().enumerate() {
            acc += h;
            while next < size && acc >= total * next as f64 / size as f64 {
                let c = lo + (b + 1) as f64 * w;
                cuts.push(c);
                next += 1;
            }
        }
        while cuts.len() < size {
            cuts.push(hi);
        }
        cuts.push(f64::INFINITY);
        // no slab thinner than min_width (a ghost then comes only from the
        // two neighbouring slabs); push cuts right, then clip at hi
        for k in 1..size {
            let floor = if k == 1 { lo } else { cuts[k - 1] } + min_width;
            if cuts[k] < floor {
                cuts[k] = floor;
            }
        }
        for k in (1..size).rev() {
            let ceil = if k == size - 1 { hi } else { cuts[k + 1] } - min_width;
            if cuts[k] > ceil {
                cuts[k] = ceil;
            }
        }
        Slabs { cuts }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owner_and_near() {
        let s = Slabs {
            cuts: vec![f64::NEG_INFINITY, 1.0, 2.0, f64::INFINITY],
        };
        assert_eq!(s.owner(-5.0), 0);
        assert_eq!(s.owner(0.99), 0);
        assert_eq!(s.owner(1.0), 1);
        assert_eq!(s.owner(2.5), 2);
        assert_eq!(s.near(1.05, 0.1, None).collect::<Vec<_>>(), vec![0, 1]);
        assert_eq!(s.near(1.5, 0.1, None).collect::<Vec<_>>(), vec![1]);
        assert_eq!(s.near(9.0, 0.1, None).collect::<Vec<_>>(), vec![2]);
        assert!(s.near(9.0, 0.1, Some((0.0, 3.0))).next().is_none());
        assert_eq!(
            s.near(3.05, 0.1, Some((0.0, 3.0))).collect::<Vec<_>>(),
            vec![2]
        );
    }

    #[test]
    fn single_rank_owns_everything() {
        let s = Slabs::balance(super::super::world(), &[0.1, 0.5], 0.0, 1.0, 0.1);
        assert_eq!(s.cuts, vec![f64::NEG_INFINITY, f64::INFINITY]);
        assert_eq!(s.owner(123.0), 0);
    }
}
