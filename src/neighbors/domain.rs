//! The simulation box: its corners and which axes are periodic.

use crate::particles::Particles;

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
