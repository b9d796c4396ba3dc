//! Interface geometry of a finished run, for the verification cases:
//! points on an interface between two fluids, and circle and mean fits
//! through them.

use crate::sim::Simulation;

/// Points on the a|b interface: the particles of both fluids within half a
/// support of it (with a reliable normal), each moved along its normal by
/// its distance to the interface, estimated from the smoothed colour as the
/// curvature's distance correction does (`physics::surface`). Only the
/// points that `keep` accepts are returned.
pub fn interface_points<const D: usize>(
    sim: &Simulation<D>,
    a: u8,
    b: u8,
    keep: impl Fn(&[f64; D]) -> bool,
) -> Vec<[f64; D]> {
    let p = &sim.p;
    let np = p.nphase;
    let support = sim.model.kernel.support;
    let mut out = Vec::new();
    for i in 0..p.n_owned {
        if !p.is_fluid(i) {
            continue;
        }
        let q = match p.phase[i] {
            ph if ph == a => b as usize,
            ph if ph == b => a as usize,
            _ => continue,
        };
        if p.nmag[i * np + q] == 0.0 {
            continue;
        }
        let dist = crate::kernel::distance_from_fraction(
            &sim.model.plane_table,
            support,
            p.cfrac[i * np + q],
        );
        if !(dist < 0.5 * support) {
            continue;
        }
        let nn = p.normal[i * np + q];
        let x: [f64; D] = std::array::from_fn(|k| p.x[i][k] + dist * nn[k]);
        if keep(&x) {
            out.push(x);
        }
    }
    out
}

/// Kåsa least-squares circle `x² + y² + D x + E y + F = 0` through the
/// points: (centre x, centre y, radius). NaN for fewer than 3 points.
pub fn fit_circle(pts: &[[f64; 2]]) -> (f64, f64, f64) {
    if pts.len() < 3 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut m = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    for &[x, y] in pts {
        let row = [x, y, 1.0];
        let z = -(x * x + y * y);
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] += row[r] * row[c];
            }
            rhs[r] += row[r] * z;
        }
    }
    let sol = solve3(m, rhs);
    let (cx, cy) = (-0.5 * sol[0], -0.5 * sol[1]);
    let r = (cx * cx + cy * cy - sol[2]).max(0.0).sqrt();
    (cx, cy, r)
}

/// Arithmetic mean (NaN when empty).
pub fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n as f64
}

/// Solves a 3×3 linear system (Cramer's rule).
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |a: &[[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(&m);
    std::array::from_fn(|k| {
        let mut a = m;
        for r in 0..3 {
            a[r][k] = b[r];
        }
        det(&a) / d
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_fit_recovers_an_arc() {
        let pts: Vec<[f64; 2]> = (0..20)
            .map(|k| {
                let a = 0.3 + 0.05 * k as f64;
                [1.0 + 2.0 * a.cos(), -0.5 + 2.0 * a.sin()]
            })
            .collect();
        let (cx, cy, r) = fit_circle(&pts);
        assert!((cx - 1.0).abs() < 1e-9 && (cy + 0.5).abs() < 1e-9 && (r - 2.0).abs() < 1e-9);
    }
}
