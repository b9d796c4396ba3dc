//! Recursive coordinate bisection, balanced by particle count.
//!
//! The ranks are split in two halves, and the region in two along its
//! longest side at the cut that gives each half its share of the
//! particles; each half is split again until a region holds one rank. On
//! a channel the first cuts are all along x (slabs); a cube is cut in all
//! three directions, which keeps the ghosts per particle low at many ranks
//! (docs/cluster.md). The cuts come from global histograms of the owned
//! particles' positions (reduced over ranks, so every rank builds the same
//! tree) and are made again at every neighbour-list rebuild. A region
//! narrower than twice `min_width` along its longest side is not cut: its
//! second half of the ranks gets an empty box, and those ranks simply hold
//! no particles.

use super::Comm;

#[derive(Clone, Debug, PartialEq)]
enum Node {
    Leaf(usize),
    Split {
        axis: usize,
        cut: f64,
        left: usize,
        right: usize,
    },
}

/// The ranks' boxes: a bisection tree and, per rank, its box (outer faces
/// at ±∞, an empty box has `lo == hi` on some axis).
#[derive(Clone, Debug, PartialEq)]
pub struct Decomp<const D: usize> {
    nodes: Vec<Node>,
    pub boxes: Vec<([f64; D], [f64; D])>,
}

impl<const D: usize> Decomp<D> {
    /// One rank owning everything.
    pub fn single() -> Self {
        Decomp {
            nodes: vec![Node::Leaf(0)],
            boxes: vec![([f64::NEG_INFINITY; D], [f64::INFINITY; D])],
        }
    }

    /// The rank whose box holds `x`.
    pub fn owner(&self, x: &[f64; D]) -> usize {
        let mut k = 0;
        loop {
            match self.nodes[k] {
                Node::Leaf(r) => return r,
                Node::Split {
                    axis,
                    cut,
                    left,
                    right,
                } => k = if x[axis] < cut { left } else { right },
            }
        }
    }

    /// Rank `rank`'s box with its outer faces at the domain on the axes
    /// given in `clip` (periodic axes).
    fn clipped(&self, rank: usize, clip: &[Option<(f64, f64)>; D]) -> ([f64; D], [f64; D]) {
        let (mut lo, mut hi) = self.boxes[rank];
        for k in 0..D {
            if let Some((a, b)) = clip[k] {
                lo[k] = lo[k].max(a);
                hi[k] = hi[k].min(b);
            }
        }
        (lo, hi)
    }

    /// Whether `x` lies within `r` of rank `rank`'s (clipped) box.
    pub fn is_near(
        &self,
        rank: usize,
        x: &[f64; D],
        r: f64,
        clip: &[Option<(f64, f64)>; D],
    ) -> bool {
        let (lo, hi) = self.clipped(rank, clip);
        (0..D).all(|k| lo[k] < hi[k] && x[k] >= lo[k] - r && x[k] < hi[k] + r)
    }

    /// Whether `x`, inside rank `rank`'s box, is farther than `r` from
    /// every face of it (then no other rank needs it as a ghost).
    pub fn is_interior(
        &self,
        rank: usize,
        x: &[f64; D],
        r: f64,
        clip: &[Option<(f64, f64)>; D],
    ) -> bool {
        let (lo, hi) = self.clipped(rank, clip);
        (0..D).all(|k| x[k] >= lo[k] + r && x[k] < hi[k] - r)
    }

    /// Balanced boxes for the owned positions `x` of every rank, in the
    /// domain `[lo, hi]`; no box is cut narrower than `min_width`.
    pub fn balance(
        comm: &Comm,
        x: &[[f64; D]],
        lo: [f64; D],
        hi: [f64; D],
        min_width: f64,
    ) -> Self {
        let size = comm.size();
        let mut d = Decomp {
            nodes: Vec::new(),
            boxes: vec![([f64::NEG_INFINITY; D], [f64::INFINITY; D]); size],
        };
        let open = ([f64::NEG_INFINITY; D], [f64::INFINITY; D]);
        d.split(comm, x, (0, size), open, (lo, hi), min_width);
        d
    }

    fn split(
        &mut self,
        comm: &Comm,
        x: &[[f64; D]],
        ranks: (usize, usize),
        bx: ([f64; D], [f64; D]),
        dom: ([f64; D], [f64; D]),
        min_width: f64,
    ) -> usize {
        let me = self.nodes.len();
        self.nodes.push(Node::Leaf(ranks.0));
        let n = ranks.1 - ranks.0;
        if n == 1 {
            self.boxes[ranks.0] = bx;
            return me;
        }
        let (lo, hi) = bx;
        // the region's extent within the domain; cut its longest side
        let elo: [f64; D] = std::array::from_fn(|k| lo[k].max(dom.0[k]));
        let ehi: [f64; D] = std::array::from_fn(|k| hi[k].min(dom.1[k]));
        let mut axis = 0;
        for k in 1..D {
            if ehi[k] - elo[k] > ehi[axis] - elo[axis] {
                axis = k;
            }
        }
        let nl = n / 2;
        let ext = ehi[axis] - elo[axis];
        let cut = if ext >= 2.0 * min_width {
            let nb = 256 * n;
            let w = ext / nb as f64;
            let mut hist = vec![0.0f64; nb];
            for p in x {
                if (0..D).all(|k| p[k] >= lo[k] && p[k] < hi[k]) {
                    let b = ((p[axis] - elo[axis]) / w)
                        .floor()
                        .clamp(0.0, (nb - 1) as f64);
                    hist[b as usize] += 1.0;
                }
            }
            comm.sum_f64(&mut hist);
            let total: f64 = hist.iter().sum();
            let target = total * nl as f64 / n as f64;
            let mut acc = 0.0;
            let mut cut = ehi[axis];
            for (b, h) in hist.iter().enumerate() {
                acc += h;
                if acc >= target {
                    cut = elo[axis] + (b + 1) as f64 * w;
                    break;
                }
            }
            cut.clamp(elo[axis] + min_width, ehi[axis] - min_width)
        } else {
            // too narrow to cut: the second half gets an empty box
            hi[axis]
        };
        let (mut lhi, mut rlo) = (hi, lo);
        lhi[axis] = cut;
        rlo[axis] = cut;
        let left = self.split(comm, x, (ranks.0, ranks.0 + nl), (lo, lhi), dom, min_width);
        let right = self.split(comm, x, (ranks.0 + nl, ranks.1), (rlo, hi), dom, min_width);
        self.nodes[me] = Node::Split {
            axis,
            cut,
            left,
            right,
        };
        me
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_rank_owns_everything() {
        let d = Decomp::<2>::balance(
            super::super::world(),
            &[[0.1, 0.2]],
            [0.0; 2],
            [1.0; 2],
            0.1,
        );
        assert_eq!(d, Decomp::single());
        assert_eq!(d.owner(&[123.0, -5.0]), 0);
    }

    #[test]
    fn owner_and_near_follow_the_tree() {
        // two ranks cut at x = 1, the second split again at y = 0.5
        let inf = f64::INFINITY;
        let d = Decomp::<2> {
            nodes: vec![
                Node::Split {
                    axis: 0,
                    cut: 1.0,
                    left: 1,
                    right: 2,
                },
                Node::Leaf(0),
                Node::Split {
                    axis: 1,
                    cut: 0.5,
                    left: 3,
                    right: 4,
                },
                Node::Leaf(1),
                Node::Leaf(2),
            ],
            boxes: vec![
                ([-inf, -inf], [1.0, inf]),
                ([1.0, -inf], [inf, 0.5]),
                ([1.0, 0.5], [inf, inf]),
            ],
        };
        assert_eq!(d.owner(&[0.5, 0.9]), 0);
        assert_eq!(d.owner(&[1.5, 0.2]), 1);
        assert_eq!(d.owner(&[1.5, 0.7]), 2);
        let none = [None, None];
        assert!(d.is_near(1, &[0.95, 0.2], 0.1, &none));
        assert!(!d.is_near(2, &[0.95, 0.2], 0.1, &none));
        assert!(d.is_interior(0, &[0.5, 0.5], 0.1, &none));
        assert!(!d.is_interior(0, &[0.95, 0.5], 0.1, &none));
        // a periodic x: the outer faces stop at the domain
        let clip = [Some((0.0, 2.0)), None];
        assert!(!d.is_near(1, &[2.5, 0.2], 0.1, &clip));
        assert!(d.is_near(1, &[2.05, 0.2], 0.1, &clip));
    }
}
