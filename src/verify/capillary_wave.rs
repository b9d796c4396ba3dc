//! The linear viscous normal mode of a 2D circular interface between two
//! fluids: the reference for the oscillating drop.
//!
//! The inviscid period `2π / sqrt(n(n²−1) σ / ((ρ_i + ρ_o) R³))` holds only
//! for vanishing viscosity. With equal densities the vorticity boundary
//! layers on both sides of the interface lengthen the period at first
//! order in sqrt(ν/(ωR²)): for the verification drop (R = 0.5, σ = 1,
//! ρ = 1, μ = 0.01 inside and out) by 6.8 %, and the mode decays at
//! β = 0.353, the damping the SPH fit measures (0.36). So the test compares
//! with the exact linear theory instead:
//!
//! Interface `r = R + ζ cos nθ e^{st}`; in each fluid `u = ∇φ + ∇×(ψ ẑ)`
//! with `∇²φ = 0`, `∇²ψ = (s/ν) ψ`, `p = −ρ s φ`:
//! inside `φ = A rⁿ`, `ψ = B I_n(k_i r)`; outside `φ = C r⁻ⁿ`,
//! `ψ = D K_n(k_o r)` (times cos nθ, sin nθ), `k = sqrt(s/ν)`. At r = R:
//! u_r = s ζ on both sides (kinematics), u_θ and the shear stress
//! continuous, and the normal-stress jump `σ_rr,o − σ_rr,i = σ (n²−1) ζ /
//! R²`. The 5 × 5 determinant of these conditions vanishes at the mode's
//! s = −β + iω, found by the secant method from the inviscid value.
//! Checked against the limits: the inviscid frequency for ν → 0 and, for a
//! free drop (outer fluid → vacuum), the weak-damping rate 2n(n−1)ν/R²
//! to 6 %.
//!
//! I_n by its power series and K_n by its large-argument expansion, which
//! needs |k R| ≥ 8 (the boundary layer thinner than R/8): true for the
//! verification drops; otherwise the function returns None.

use num_complex::Complex64 as C;

/// e^{−z} I_n(z): power series for |z| < 20, else the large-argument
/// expansion (the e^{−z} part of I_n, exponentially small for Re z > 0,
/// dropped). Only ratios of I_{n−1}, I_n, I_{n+1} at one z enter the
/// determinant, so the common factor e^{−z} is harmless and keeps the
/// large-|z| values finite.
fn bessel_i(n: u32, z: C) -> C {
    if z.norm() >= 20.0 {
        return large_z_series(n, z, -1.0) / (2.0 * std::f64::consts::PI * z).sqrt();
    }
    let h = z * 0.5;
    let h2 = h * h;
    // (z/2)^n / n!
    let mut term = C::new(1.0, 0.0);
    for k in 1..=n {
        term = term * h / k as f64;
    }
    let mut sum = term;
    for m in 1..200 {
        term = term * h2 / (m as f64 * (m + n) as f64);
        sum += term;
        if term.norm() < 1e-17 * sum.norm() {
            break;
        }
    }
    sum * (-z).exp()
}

/// e^{z} K_n(z), large-|z| asymptotic expansion (accurate to ~e^{−2|z|};
/// used for |z| ≥ 8).
fn bessel_k(n: u32, z: C) -> C {
    (std::f64::consts::PI / (2.0 * z)).sqrt() * large_z_series(n, z, 1.0)
}

/// `Σ_k sign^k a_k(n) / z^k` with `a_k = Π_{j≤k} (4n² − (2j−1)²) / (k! 8^k)`,
/// the common series of the large-argument expansions of I_n (sign −1) and
/// K_n (sign +1), summed to its smallest term.
fn large_z_series(n: u32, z: C, sign: f64) -> C {
    let mu = 4.0 * (n * n) as f64;
    let mut term = C::new(1.0, 0.0);
    let mut sum = term;
    let mut last = f64::INFINITY;
    for k in 1..60 {
        let next = term * (sign * (mu - ((2 * k - 1) * (2 * k - 1)) as f64)) / (8.0 * k as f64 * z);
        if next.norm() >= last {
            break;
        }
        last = next.norm();
        term = next;
        sum += term;
    }
    sum
}

/// The determinant of the interface conditions at growth rate s.
#[allow(clippy::too_many_arguments)]
fn determinant(
    s: C,
    n: u32,
    r: f64,
    rho_i: f64,
    mu_i: f64,
    rho_o: f64,
    mu_o: f64,
    sigma: f64,
) -> C {
    let nf = n as f64;
    let ki = (s * rho_i / mu_i).sqrt();
    let ko = (s * rho_o / mu_o).sqrt();
    let (zi, zo) = (ki * r, ko * r);
    let i_n = bessel_i(n, zi);
    let i_p = (bessel_i(n - 1, zi) + bessel_i(n + 1, zi)) * 0.5;
    let i_pp = i_n * (1.0 + nf * nf / (zi * zi)) - i_p / zi;
    let k_n = bessel_k(n, zo);
    let k_p = -(bessel_k(n - 1, zo) + bessel_k(n + 1, zo)) * 0.5;
    let k_pp = k_n * (1.0 + nf * nf / (zo * zo)) - k_p / zo;
    let z = C::new(0.0, 0.0);
    let re = |x: f64| C::new(x, 0.0);
    // columns A, B, C, D, ζ; fields and radial derivatives at r = R
    let ur_i = [re(nf * r.powf(nf - 1.0)), i_n * (nf / r), z, z];
    let ut_i = [re(-nf * r.powf(nf - 1.0)), -ki * i_p, z, z];
    let ur_o = [z, z, re(-nf * r.powf(-nf - 1.0)), k_n * (nf / r)];
    let ut_o = [z, z, re(-nf * r.powf(-nf - 1.0)), -ko * k_p];
    let dur_i = [
        re(nf * (nf - 1.0) * r.powf(nf - 2.0)),
        -i_n * (nf / (r * r)) + ki * i_p * (nf / r),
        z,
        z,
    ];
    let dut_i = [
        re(-nf * (nf - 1.0) * r.powf(nf - 2.0)),
        -ki * ki * i_pp,
        z,
        z,
    ];
    let dur_o = [
        z,
        z,
        re(nf * (nf + 1.0) * r.powf(-nf - 2.0)),
        -k_n * (nf / (r * r)) + ko * k_p * (nf / r),
    ];
    let dut_o = [
        z,
        z,
        re(nf * (nf + 1.0) * r.powf(-nf - 2.0)),
        -ko * ko * k_pp,
    ];
    // shear stress μ (∂u_θ/∂r − u_θ/r + (1/r) ∂u_r/∂θ), ∂/∂θ of cos nθ → −n sin nθ
    let tau = |mu: f64, ut: &[C; 4], dut: &[C; 4], ur: &[C; 4]| -> [C; 4] {
        std::array::from_fn(|k| (dut[k] - ut[k] / r - ur[k] * (nf / r)) * mu)
    };
    let (ti, to) = (
        tau(mu_i, &ut_i, &dut_i, &ur_i),
        tau(mu_o, &ut_o, &dut_o, &ur_o),
    );
    // normal stress −p + 2μ ∂u_r/∂r with p = −ρ s φ
    let snn_i = [
        s * rho_i * r.powf(nf) + dur_i[0] * (2.0 * mu_i),
        dur_i[1] * (2.0 * mu_i),
        z,
        z,
    ];
    let snn_o = [
        z,
        z,
        s * rho_o * r.powf(-nf) + dur_o[2] * (2.0 * mu_o),
        dur_o[3] * (2.0 * mu_o),
    ];
    let row = |a: [C; 4], last: C| -> [C; 5] { [a[0], a[1], a[2], a[3], last] };
    let m = [
        row(ur_i, -s),
        row(ur_o, -s),
        row(std::array::from_fn(|k| ut_i[k] - ut_o[k]), z),
        row(std::array::from_fn(|k| ti[k] - to[k]), z),
        row(
            std::array::from_fn(|k| snn_o[k] - snn_i[k]),
            re(-sigma * (nf * nf - 1.0) / (r * r)),
        ),
    ];
    det5(m)
}

/// Determinant by Gaussian elimination with partial pivoting.
fn det5(mut m: [[C; 5]; 5]) -> C {
    let mut det = C::new(1.0, 0.0);
    for c in 0..5 {
        let p = (c..5)
            .max_by(|&a, &b| m[a][c].norm().total_cmp(&m[b][c].norm()))
            .unwrap_or(c);
        if m[p][c].norm() == 0.0 {
            return C::new(0.0, 0.0);
        }
        if p != c {
            m.swap(p, c);
            det = -det;
        }
        det *= m[c][c];
        for r in c + 1..5 {
            let f = m[r][c] / m[c][c];
            for k in c..5 {
                let v = m[c][k];
                m[r][k] -= f * v;
            }
        }
    }
    det
}

/// The viscous mode n of a 2D drop of radius `r`: (ω, β) with the
/// interface ∝ e^{−βt} cos ωt, or None when the boundary layers are too
/// thick for the K_n expansion (|kR| < 8) or the iteration fails.
#[allow(clippy::too_many_arguments)]
pub fn viscous_mode_2d(
    n: u32,
    r: f64,
    rho_i: f64,
    mu_i: f64,
    rho_o: f64,
    mu_o: f64,
    sigma: f64,
) -> Option<(f64, f64)> {
    let nf = n as f64;
    let w0 = (nf * (nf * nf - 1.0) * sigma / ((rho_i + rho_o) * r.powi(3))).sqrt();
    let f = |s: C| determinant(s, n, r, rho_i, mu_i, rho_o, mu_o, sigma);
    let mut s0 = C::new(-0.05 * w0, w0);
    let mut s1 = C::new(-0.1 * w0, 0.95 * w0);
    let (mut f0, mut f1) = (f(s0), f(s1));
    for _ in 0..100 {
        let ds = f1 * (s1 - s0) / (f1 - f0);
        if !ds.re.is_finite() || !ds.im.is_finite() {
            return None;
        }
        s0 = s1;
        f0 = f1;
        s1 -= ds;
        f1 = f(s1);

        if ds.norm() < 1e-13 * w0 {
            let ki = (s1 * rho_i / mu_i).sqrt().norm() * r;
            let ko = (s1 * rho_o / mu_o).sqrt().norm() * r;
            if ki.min(ko) < 8.0 || s1.im <= 0.0 {
                return None;
            }
            return Some((s1.im, -s1.re));
        }
    }
    None
}

/// The two inviscid modes n of a concentric compound 2D drop: a core of
/// radius `a` (density `rho[0]`) in a shell to radius `b` (`rho[1]`) in an
/// outer fluid (`rho[2]`), tensions `sigma_inner` (core|shell) and
/// `sigma_outer` (shell|outside). Returns (ω_slow, ω_fast): the slow mode
/// moves both interfaces in phase, the fast one against each other.
///
/// Potentials `A rⁿ` (core), `B rⁿ + C r⁻ⁿ` (shell), `D r⁻ⁿ` (outside),
/// times cos nθ; interfaces `r = R + ε_R cos nθ`. Kinematics `ε̇_R = ∂φ/∂r`
/// on both sides of each interface gives A…D linearly in (ε̇_a, ε̇_b); the
/// linearised Bernoulli pressures `−ρ ∂φ/∂t` jump by `σ (n²−1) ε_R / R²`,
/// so `L ε̈ = S ε` and ω² are the eigenvalues of `−L⁻¹ S` (2 × 2). Checked
/// against the single-interface value `n(n²−1)σ/((ρ_i+ρ_o)R³)` when either
/// tension is zero and the densities across it are equal.
pub fn compound_modes_2d(
    n: u32,
    a: f64,
    b: f64,
    rho: [f64; 3],
    sigma_inner: f64,
    sigma_outer: f64,
) -> (f64, f64) {
    let nf = n as f64;
    // shell coefficients (B, C) from (ε̇_a, ε̇_b): M (B, C) = ε̇ / n
    let m = [
        [a.powf(nf - 1.0), -a.powf(-nf - 1.0)],
        [b.powf(nf - 1.0), -b.powf(-nf - 1.0)],
    ];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let mut l = [[0.0f64; 2]; 2];
    for k in 0..2 {
        let e = if k == 0 { [1.0, 0.0] } else { [0.0, 1.0] };
        let (ra, rb) = (e[0] / nf, e[1] / nf);
        let bb = (ra * m[1][1] - m[0][1] * rb) / det;
        let cc = (m[0][0] * rb - m[1][0] * ra) / det;
        let aa = e[0] / (nf * a.powf(nf - 1.0));
        let dd = -e[1] * b.powf(nf + 1.0) / nf;
        l[0][k] = -rho[0] * aa * a.powf(nf) + rho[1] * (bb * a.powf(nf) + cc * a.powf(-nf));
        l[1][k] = -rho[1] * (bb * b.powf(nf) + cc * b.powf(-nf)) + rho[2] * dd * b.powf(-nf);
    }
    let s = [
        sigma_inner * (nf * nf - 1.0) / (a * a),
        sigma_outer * (nf * nf - 1.0) / (b * b),
    ];
    // −L⁻¹ S
    let dl = l[0][0] * l[1][1] - l[0][1] * l[1][0];
    let q = [
        [-l[1][1] * s[0] / dl, l[0][1] * s[1] / dl],
        [l[1][0] * s[0] / dl, -l[0][0] * s[1] / dl],
    ];
    let tr = q[0][0] + q[1][1];
    let dq = q[0][0] * q[1][1] - q[0][1] * q[1][0];
    let root = (0.25 * tr * tr - dq).max(0.0).sqrt();
    let (lo, hi) = (0.5 * tr - root, 0.5 * tr + root);
    (lo.max(0.0).sqrt(), hi.max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compound_modes_reduce_to_one_interface() {
        // no inner tension, equal core and shell densities: the slow mode
        // vanishes and the fast one is the single drop's
        let (w0, w1) = compound_modes_2d(2, 0.2, 0.5, [1.0, 1.0, 0.01], 0.0, 1.0);
        let single = (6.0 / (1.01 * 0.125f64)).sqrt();
        assert!(w0.abs() < 1e-6 && (w1 / single - 1.0).abs() < 1e-12);
        // no outer tension, shell as dense as the outside: the core alone
        let (w0, w1) = compound_modes_2d(2, 0.2, 0.5, [1.0, 1.0, 1.0], 1.0, 0.0);
        let core = (6.0 / (2.0 * 0.008f64)).sqrt();
        assert!(w0.abs() < 1e-6 && (w1 / core - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bessel_values() {
        // I_2(1) = 0.1357476698, I_2(25) = 5.321931396e9, K_2(10) =
        // 2.150981700e-5 (tables), scaled by e^{∓z}
        let e = |x: f64| x.exp();
        assert!(
            (bessel_i(2, C::new(1.0, 0.0)).re * e(1.0) - 0.135_747_669_767_038_3).abs() < 1e-12
        );
        assert!(
            (bessel_i(2, C::new(25.0, 0.0)).re * e(25.0) / 5.321_931_396_076_01e9 - 1.0).abs()
                < 1e-9
        );
        assert!(
            (bessel_k(2, C::new(10.0, 0.0)).re / e(10.0) / 2.150_981_700_693_277e-5 - 1.0).abs()
                < 1e-9
        );
    }

    #[test]
    fn weak_viscosity_limits() {
        // nearly inviscid: the inviscid frequency
        let w0 = (6.0f64 / (2.0 * 0.125)).sqrt();
        let (w, b) = viscous_mode_2d(2, 0.5, 1.0, 1e-5, 1.0, 1e-5, 1.0).unwrap();
        assert!((w / w0 - 1.0).abs() < 3e-3 && b < 0.02, "{w} {b}");
        // free drop: β → 2 n (n − 1) ν / R² = 0.16 for ν = 0.01
        let (_, b) = viscous_mode_2d(2, 0.5, 1.0, 0.01, 1e-6, 1e-9, 1.0).unwrap();
        assert!((b / 0.16 - 1.0).abs() < 0.06, "{b}");
        // the verification drop: equal fluids, μ = 0.01 (mpmath: ω 4.58547, β 0.353137)
        let (w, b) = viscous_mode_2d(2, 0.5, 1.0, 0.01, 1.0, 0.01, 1.0).unwrap();
        assert!(
            (w - 4.585_471_131_601_36).abs() < 1e-8 && (b - 0.353_136_781_749_764).abs() < 1e-8
        );
    }
}
