//! Where a wall is: a face of the domain, a box or a ball (a sphere in 3D,
//! a circle in 2D), and the questions the walls, the wall pass and the
//! case's build ask of it (inside, depth, nearest surface). Plain geometry
//! below the physics, so that the physics passes and the boundaries both
//! use it without depending on each other.

use crate::vector::{norm2, sub};

/// Where a wall is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallGeometry<const D: usize> {
    /// The face of the domain normal to `axis`, at `pos` (the domain's lo or
    /// hi); the wall lies beyond it (`upper`: x[axis] ≥ pos).
    Face { axis: usize, upper: bool, pos: f64 },
    /// An obstacle filling the box lo..hi.
    Box { lo: [f64; D], hi: [f64; D] },
    /// An obstacle filling the ball |x − center| < radius (a sphere in 3D,
    /// a circle in 2D): the rigid bodies whose drag verifies the gas flow.
    Ball { center: [f64; D], radius: f64 },
}

impl<const D: usize> WallGeometry<D> {
    /// Whether `x` lies inside the wall.
    pub fn contains(&self, x: &[f64; D]) -> bool {
        match *self {
            WallGeometry::Face { axis, upper, pos } => {
                if upper {
                    x[axis] > pos
                } else {
                    x[axis] < pos
                }
            }
            WallGeometry::Box { lo, hi } => (0..D).all(|k| x[k] > lo[k] && x[k] < hi[k]),
            WallGeometry::Ball { center, radius } => norm2(&sub(x, &center)) < radius * radius,
        }
    }

    /// How far below the surface `x` lies (positive inside the wall).
    pub fn depth(&self, x: &[f64; D]) -> f64 {
        match *self {
            WallGeometry::Face { axis, upper, pos } => {
                if upper {
                    x[axis] - pos
                } else {
                    pos - x[axis]
                }
            }
            WallGeometry::Box { lo, hi } => (0..D)
                .map(|k| (x[k] - lo[k]).min(hi[k] - x[k]))
                .fold(f64::INFINITY, f64::min),
            WallGeometry::Ball { center, radius } => radius - norm2(&sub(x, &center)).sqrt(),
        }
    }

    /// The outward unit normal (into the fluid) and the surface point of
    /// the surface nearest to `x`, a point inside the wall: the plane to
    /// mirror a particle that crossed back across.
    pub fn nearest_surface(&self, x: &[f64; D]) -> ([f64; D], [f64; D]) {
        let mut n = [0.0; D];
        let mut s = *x;
        match *self {
            WallGeometry::Face { axis, upper, pos } => {
                n[axis] = if upper { -1.0 } else { 1.0 };
                s[axis] = pos;
            }
            WallGeometry::Box { lo, hi } => {
                let mut best = (f64::INFINITY, 0, 0.0, 1.0);
                for k in 0..D {
                    let (dl, dh) = (x[k] - lo[k], hi[k] - x[k]);
                    if dl < best.0 {
                        best = (dl, k, lo[k], -1.0);
                    }
                    if dh < best.0 {
                        best = (dh, k, hi[k], 1.0);
                    }
                }
                n[best.1] = best.3;
                s[best.1] = best.2;
            }
            WallGeometry::Ball { center, radius } => {
                let d = sub(x, &center);
                let r = norm2(&d).sqrt();
                if r > 0.0 {
                    n = std::array::from_fn(|k| d[k] / r);
                } else {
                    n[0] = 1.0;
                }
                s = std::array::from_fn(|k| center[k] + radius * n[k]);
            }
        }
        (n, s)
    }

    /// Whether the wall is an obstacle inside the domain (its force on
    /// the fluid is written to history.csv), not a face of the domain.
    pub fn is_obstacle(&self) -> bool {
        !matches!(self, WallGeometry::Face { .. })
    }
}

impl<const D: usize> WallGeometry<D> {
    /// The same geometry in three components (2D: z = 0 for points, the
    /// box unbounded in z).
    pub fn padded(&self) -> WallGeometry<3> {
        let pad = |a: &[f64; D], fill: f64| -> [f64; 3] {
            std::array::from_fn(|k| if k < D { a[k] } else { fill })
        };
        match *self {
            WallGeometry::Face { axis, upper, pos } => WallGeometry::Face { axis, upper, pos },
            WallGeometry::Box { lo, hi } => WallGeometry::Box {
                lo: pad(&lo, f64::NEG_INFINITY),
                hi: pad(&hi, f64::INFINITY),
            },
            WallGeometry::Ball { center, radius } => WallGeometry::Ball {
                center: pad(&center, 0.0),
                radius,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_nearest_surface_picks_nearest_face() {
        let g = WallGeometry::<2>::Box {
            lo: [0.0, 0.0],
            hi: [1.0, 2.0],
        };
        assert!(g.contains(&[0.9, 1.0]) && !g.contains(&[1.5, 0.1]));
        assert_eq!(g.nearest_surface(&[0.9, 1.0]), ([1.0, 0.0], [1.0, 1.0]));
        assert_eq!(g.nearest_surface(&[0.5, 0.1]), ([0.0, -1.0], [0.5, 0.0]));
        assert!((g.depth(&[0.5, 0.1]) - 0.1).abs() < 1e-15);
    }
}
