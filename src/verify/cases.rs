//! The verification cases themselves. Each function takes its size
//! parameters so that `cargo test` can run the acceptance sizes and
//! `dropsph verify --quick` reduced ones.

use super::Check;
use crate::case::{Case, build};
use crate::kernel::{Kernel, KernelKind};
use crate::sim::Simulation;
use crate::vector::{norm2, sub};

pub(crate) fn vec_str(v: f64, d: usize) -> String {
    format!("[{}]", vec![format!("{v:?}"); d].join(", "))
}

/// Kernel consistency on a lattice: partition of unity and the gradient of
/// a linear field, in 2D and 3D, for the quintic spline at its default
/// h = dx and Wendland C2 at h = 2.5 dx. (Wendland C2 needs a wide support
/// for this lattice consistency: Σ W V − 1 is 1.0e-2 at h = 1.3 dx,
/// 1.2e-3 at its default h = 2 dx and 4e-4 at 2.5 dx in 2D; the run-time
/// masses are normalised by the initial lattice sum, so the density starts
/// exact whatever h is.)
pub fn kernel_consistency() -> Vec<Check> {
    let mut out = Vec::new();
    for (kind, h_over_dx) in [(KernelKind::Wendland, 2.5), (KernelKind::Quintic, 1.0)] {
        for dim in [2usize, 3] {
            let dx = 0.1;
            let h = h_over_dx * dx;
            let k = Kernel::new(kind, h, dim);
            let n = (k.support / dx).ceil() as i64 + 1;
            let vol = dx.powi(dim as i32);
            // particle i at a generic point of the lattice's cell structure
            let xi = [0.0, 0.0, 0.0];
            let mut sum = 0.0;
            let mut grad = [0.0f64; 3]; // gradient of f(x) = 1 + 2x − 3y (+ 0.5 z)
            let coef = [2.0, -3.0, 0.5];
            let f = |x: &[f64; 3]| {
                1.0 + coef[0] * x[0] + coef[1] * x[1] + if dim == 3 { coef[2] * x[2] } else { 0.0 }
            };
            let zr = if dim == 3 { -n..=n } else { 0..=0 };
            for a in -n..=n {
                for b in -n..=n {
                    for c in zr.clone() {
                        let xj = [a as f64 * dx, b as f64 * dx, c as f64 * dx];
                        let d: [f64; 3] = std::array::from_fn(|q| xi[q] - xj[q]);
                        let r = norm2(&d).sqrt();
                        sum += k.w(r) * vol;
                        let fk = k.f(r);
                        for q in 0..3 {
                            grad[q] += (f(&xj) - f(&xi)) * vol * fk * d[q];
                        }
                    }
                }
            }
            let name = format!("kernel {kind:?} h={h_over_dx}dx {dim}D");
            out.push(Check {
                case: name.clone(),
                quantity: "sum W V".into(),
                measured: sum,
                expected: 1.0,
                tolerance: 1e-3,
                note: String::new(),
            });
            let gerr = (0..dim)
                .map(|q| (grad[q] - coef[q]).abs())
                .fold(0.0, f64::max);
            let gnorm = (0..dim).map(|q| coef[q] * coef[q]).sum::<f64>().sqrt();
            out.push(Check {
                case: name,
                quantity: "grad of linear field".into(),
                measured: 1.0 + gerr / gnorm,
                expected: 1.0,
                tolerance: 1e-3,
                note: "measured = 1 + max|error|/|grad|".into(),
            });
        }
    }
    out
}

/// Text of a drop case: a liquid sphere of diameter 1 (σ = 1, ρ_l = 1) in a
/// periodic box of side `box_d` diameters filled with gas of density
/// `1/ratio`.
#[allow(clippy::too_many_arguments)]
pub fn drop_case_text(
    name: &str,
    dim: usize,
    ppd: f64,
    ratio: f64,
    box_d: f64,
    mu_l: f64,
    end_time: f64,
    perturb: Option<(u32, f64)>,
) -> String {
    let l = box_d;
    let c = 0.5 * l;
    let pert = perturb
        .map(|(m, a)| format!("mode = {m}\namplitude = {a:?}\n"))
        .unwrap_or_default();
    format!(
        r#"[case]
name = "{name}"
dim = {dim}
end_time = {end_time:?}
frame_interval = 0.0
history_interval = {hi:?}

[domain]
lo = {lo}
hi = {hi_}

[resolution]
particles_per_diameter = {ppd:?}

[[fluid]]
name = "gas"
density = {rg:?}
viscosity = {mg:?}

[[fluid]]
name = "liquid"
density = 1.0
viscosity = {mu_l:?}

[surface_tension]
"gas-liquid" = 1.0

[initial]
fluid = "gas"

[[region]]
fluid = "liquid"
shape = "sphere"
center = {center}
radius = 0.5
{pert}"#,
        hi = end_time / 400.0,
        lo = vec_str(0.0, dim),
        hi_ = vec_str(l, dim),
        rg = 1.0 / ratio,
        mg = mu_l / ratio,
        center = vec_str(c, dim),
    )
}

/// A [`drop_case_text`] with `[numerics]` lines (`key = value`, one per
/// line) before its `[initial]` table.
fn with_numerics(text: &str, lines: &str) -> String {
    text.replace("[initial]", &format!("[numerics]\n{lines}\n\n[initial]"))
}

/// Extra `--set` overrides for experiments, from the environment variable
/// `DROPSPH_VERIFY_SET` (`;`-separated `key=value`); empty normally.
fn env_overrides() -> Vec<String> {
    std::env::var("DROPSPH_VERIFY_SET")
        .map(|s| {
            s.split(';')
                .filter(|x| !x.trim().is_empty())
                .map(String::from)
                .collect()
        })
        .unwrap_or_default()
}

pub(crate) fn setup<const D: usize>(text: &str, name: &str) -> Simulation<D> {
    let case = Case::parse(text, name, &env_overrides())
        .unwrap_or_else(|e| panic!("verification case invalid: {e}"));
    build::simulation::<D>(&case.resolve(), name)
        .unwrap_or_else(|e| panic!("verification case invalid: {e}"))
}

/// Mean pressure of the particles deeper than `margin` inside the sphere
/// (`center`, `r`) minus that of those farther than `margin` outside.
pub fn pressure_jump<const D: usize>(
    sim: &Simulation<D>,
    center: &[f64; D],
    r: f64,
    margin: f64,
) -> f64 {
    let (mut pin, mut nin, mut pout, mut nout) = (0.0, 0, 0.0, 0);
    for i in 0..sim.p.n_owned {
        if !sim.p.is_fluid(i) {
            continue;
        }
        let dist = norm2(&sub(&sim.p.x[i], center)).sqrt();
        if dist < r - margin {
            pin += sim.p.p[i];
            nin += 1;
        } else if dist > r + margin {
            pout += sim.p.p[i];
            nout += 1;
        }
    }
    pin / nin.max(1) as f64 - pout / nout.max(1) as f64
}

/// Static drop: pressure jump against Laplace (σ/R in 2D, 2σ/R in 3D), and
/// the spurious velocity as a capillary number μ_l |v|max / σ.
pub fn static_drop(dim: usize, ppd: f64, ratio: f64, tol: f64) -> Vec<Check> {
    match dim {
        2 => static_drop_d::<2>(ppd, ratio, tol, false),
        _ => static_drop_d::<3>(ppd, ratio, tol, false),
    }
}

/// The momentum of an egg-shaped drop (issue 18, stop 38): the drop of
/// `static_drop` (radius 0.5, σ = 1, ratio `ratio`, `ppd` per diameter, in
/// a periodic box 2.5 wide) made fore–aft asymmetric at rest by moving
/// every particle by `δx = 0.1 (x − c)² exp(−|x − c|²/0.49)` along x (the
/// front half lengthens, the back half shortens), run to t = 0.2. Pressure
/// and viscosity are antisymmetric pair by pair and no wall is near, so the
/// total momentum stays zero exactly where the surface force exerts no net
/// force on the closed interface (`physics::surface::balance`): |Σ m v| /
/// Σ m |v| against 0. Without the balance the force's net drives it.
pub fn csf_momentum(dim: usize, ppd: f64, ratio: f64, balance: bool, tol: f64) -> Vec<Check> {
    match dim {
        2 => csf_momentum_d::<2>(ppd, ratio, balance, tol),
        _ => csf_momentum_d::<3>(ppd, ratio, balance, tol),
    }
}

fn csf_momentum_d<const D: usize>(ppd: f64, ratio: f64, balance: bool, tol: f64) -> Vec<Check> {
    let (box_d, t_end) = (2.5, 0.2);
    let c = 0.5 * box_d;
    let name = "momentum of an egg-shaped drop";
    let mut text = drop_case_text(name, D, ppd, ratio, box_d, 0.01, t_end, None);
    if !balance {
        text = with_numerics(&text, "csf_balance = false");
    }
    let mut sim = setup::<D>(&text, name);
    for x in sim.p.x[..sim.p.n_owned].iter_mut() {
        let r2: f64 = x.iter().map(|v| (v - c) * (v - c)).sum();
        x[0] += 0.1 * (x[0] - c) * (x[0] - c) * (-r2 / 0.49).exp();
    }
    sim.run_until(t_end)
        .unwrap_or_else(|e| panic!("{name} failed: {e}"));
    let p = &sim.p;
    let (mut mom, mut scale) = ([0.0; D], 0.0);
    for i in (0..p.n_owned).filter(|&i| p.is_fluid(i)) {
        for k in 0..D {
            mom[k] += p.m[i] * p.v[i][k];
        }
        scale += p.m[i] * crate::vector::norm2(&p.v[i]).sqrt();
    }
    vec![Check {
        case: format!(
            "egg-shaped drop {D}D ppd {ppd} ratio {ratio}, CSF balance {}",
            if balance { "on" } else { "off" }
        ),
        quantity: "|Σ m v| / Σ m |v| at t = 0.2".into(),
        measured: crate::vector::norm2(&mom).sqrt() / scale,
        expected: 0.0,
        tolerance: tol,
        note: format!("{} particles, {} steps", p.n_owned, sim.step),
    }]
}

/// A 3D drop at rest (radius 0.5, σ = 1, density ratio 83, μ_l = 0.01, in
/// a periodic box 1.5 wide, `ppd` per diameter) with the density form
/// `form` and the `[numerics]` lines `extra`, for 0.6 time units (twelve acoustic breathing periods 2R/c_l):
/// the swing (max − min) of the liquid's mean density over the last 0.1
/// against 0 (it stays at rest). Before the δ-SPH term was kept off
/// interfaces the continuity density in the gas let this swing grow from
/// 0.2 % to 23 % (`physics::density`).
pub fn breathing_drop_3d(ppd: f64, form: &str, extra: &str, tol: f64) -> Vec<Check> {
    let t_end = 0.6;
    let text = drop_case_text("breathing drop", 3, ppd, 83.0, 1.5, 0.01, t_end, None)
        + &format!("\n[numerics]\ndensity = \"{form}\"\n{extra}\n");
    let mut sim = setup::<3>(&text, "breathing drop");
    let mean = |sim: &Simulation<3>| {
        let p = &sim.p;
        let (s, n) = (0..p.n_owned)
            .filter(|&i| p.phase[i] == 1 && p.is_fluid(i))
            .fold((0.0, 0.0), |(s, n), i| (s + p.rho[i], n + 1.0));
        s / n
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut first = (f64::INFINITY, f64::NEG_INFINITY);
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("breathing drop failed: {e}"));
        let m = mean(&sim);
        if sim.t <= 0.1 {
            first = (first.0.min(m), first.1.max(m));
        }
        if sim.t > t_end - 0.1 {
            lo = lo.min(m);
            hi = hi.max(m);
        }
    }
    vec![Check {
        case: format!(
            "3D drop at rest, ppd {ppd}, ratio 83, density {form}{}",
            if extra.is_empty() {
                String::new()
            } else {
                format!(", {}", extra.replace('\n', ", "))
            }
        ),
        quantity: "liquid mean density swing, last 0.1".into(),
        measured: hi - lo,
        expected: 0.0,
        tolerance: tol,
        note: format!(
            "first 0.1: {:.2e}; {} particles, {} steps",
            first.1 - first.0,
            sim.p.n_owned,
            sim.step
        ),
    }]
}

/// [`static_drop`] with two resolution levels (issue 20): the drop at
/// `ppd` in a box of level 0 that holds it by the liquid's margin
/// ([`crate::refine::Refiner::fine_margin`], 10 h with the default
/// transition), the gas outside at half the resolution, six coarse
/// spacings wide on every side; the continuity density in the gas, (4) in
/// the drop, and the split pressure form with `2 V_i V_j` (the defaults
/// with levels and two fluids).
pub fn static_drop_levels(dim: usize, ppd: f64, ratio: f64, tol: f64) -> Vec<Check> {
    match dim {
        2 => static_drop_d::<2>(ppd, ratio, tol, true),
        _ => static_drop_d::<3>(ppd, ratio, tol, true),
    }
}

/// The `[refinement]` table of two levels with the box of level 0 of
/// half-width `half` at the centre of the box `box_d` wide.
fn drop_levels_text(dim: usize, box_d: f64, half: f64) -> String {
    let c = 0.5 * box_d;
    format!(
        "\n[refinement]\nlevels = 2\n[[refinement.region]]\nlevel = 0\nlo = {}\nhi = {}\n",
        vec_str(c - half, dim),
        vec_str(c + half, dim)
    )
}

fn static_drop_d<const D: usize>(ppd: f64, ratio: f64, tol: f64, levels: bool) -> Vec<Check> {
    let mu_l = 0.1;
    // with levels: the drop's radius, the margin of 10 h = 20/ppd and one
    // spacing, on the coarse lattice (spacing 2/ppd)
    let coarse = 2.0 / ppd;
    let half = ((0.5 + 21.0 / ppd) / coarse).ceil() * coarse;
    let box_d = match (levels, D) {
        (true, _) => 2.0 * (half + 6.0 * coarse),
        (false, 2) => 1.8,
        _ => 1.5,
    };
    // The drop keeps breathing acoustically (±30 % of the jump in 2D), so
    // the jump is the time average over the second half of the run,
    // sampled every step.
    let t_end = 2.0;
    let mut text = drop_case_text("static drop", D, ppd, ratio, box_d, mu_l, t_end, None);
    if levels {
        text += &drop_levels_text(D, box_d, half);
    }
    let mut sim = setup::<D>(&text, "static drop");
    let r = 0.5;
    let h = sim.model.kernel.h;
    let center = [0.5 * box_d; D];
    let jump = |sim: &Simulation<D>| pressure_jump(sim, &center, r, 3.0 * h);
    let (mut sum, mut sum2, mut tw) = (0.0, 0.0, 0.0);
    let mut drift = 0.0f64;
    let mut mom_ref = 0.0f64;
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("static drop failed: {e}"));
        if sim.t > 0.5 * t_end {
            let j = jump(&sim);
            sum += j * sim.dt;
            sum2 += j * j * sim.dt;
            tw += sim.dt;
        }
        if sim.step.is_multiple_of(20) {
            let d = sim.diagnostics();
            let mom = d.momentum.iter().map(|x| x * x).sum::<f64>().sqrt();
            drift = drift.max(mom);
            mom_ref = mom_ref.max(d.abs_momentum);
        }
    }
    let dp = sum / tw;
    let rms = (sum2 / tw - dp * dp).max(0.0).sqrt();
    let vmax = (0..sim.p.n_owned)
        .map(|i| norm2(&sim.p.v[i]).sqrt())
        .fold(0.0, f64::max);
    let ca = mu_l * vmax / 1.0;
    let vmax_coarse = (0..sim.p.n_owned)
        .filter(|&i| sim.p.level[i] > 0)
        .map(|i| norm2(&sim.p.v[i]).sqrt())
        .fold(0.0, f64::max);
    let expected = (D as f64 - 1.0) * 1.0 / r;
    let lv = if levels {
        format!(
            ", levels (box of level 0 {:.3} wide in {box_d:.3}; {} splits, {} merges; |v|max of the coarse level {:.2e})",
            2.0 * half,
            sim.refined.split,
            sim.refined.merged,
            vmax_coarse
        )
    } else {
        String::new()
    };
    vec![Check {
        case: format!("static drop {D}D ppd {ppd} ratio {ratio}{lv}"),
        quantity: "pressure jump".into(),
        measured: dp,
        expected,
        tolerance: tol,
        note: format!(
            "fluctuation rms {rms:.2e}; Ca = mu|v|max/sigma = {ca:.2e}; |momentum| max {:.2e} of sum m|v| {:.2e}; {} particles, {} steps",
            drift, mom_ref, sim.p.n_owned, sim.step
        ),
    }]
}

/// Quadrupole moment Σ m [(x−x_c)² − (y−y_c)²] of one phase.
pub fn quadrupole<const D: usize>(sim: &Simulation<D>, phase: u8) -> f64 {
    let p = &sim.p;
    let (mut mx, mut my, mut mt) = (0.0, 0.0, 0.0);
    for i in 0..p.n_owned {
        if p.phase[i] == phase {
            mx += p.m[i] * p.x[i][0];
            my += p.m[i] * p.x[i][1];
            mt += p.m[i];
        }
    }
    let (cx, cy) = (mx / mt, my / mt);
    let mut q = 0.0;
    for i in 0..p.n_owned {
        if p.phase[i] == phase {
            let (dx, dy) = (p.x[i][0] - cx, p.x[i][1] - cy);
            q += p.m[i] * (dx * dx - dy * dy);
        }
    }
    q
}

/// Least-squares fit of `y ≈ e^{−βt}(A cos ωt + B sin ωt) + C`: returns
/// (ω, β). ω is searched in `[w_lo, w_hi]`, β in `[0, w_hi/2]`, on a grid
/// refined twice around the best point.
pub fn fit_damped_oscillation(t: &[f64], y: &[f64], w_lo: f64, w_hi: f64) -> (f64, f64) {
    let resid = |w: f64, b: f64| -> f64 {
        // normal equations of the three basis functions
        let mut m = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        for (&ti, &yi) in t.iter().zip(y) {
            let e = (-b * ti).exp();
            let f = [e * (w * ti).cos(), e * (w * ti).sin(), 1.0];
            for p in 0..3 {
                r[p] += f[p] * yi;
                for q in 0..3 {
                    m[p][q] += f[p] * f[q];
                }
            }
        }
        // solve m x = r (Cramer), residual = Σy² − x·r
        let det = |a: &[[f64; 3]; 3]| {
            a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
        };
        let d = det(&m);
        if d.abs() < 1e-300 {
            return f64::INFINITY;
        }
        let mut x = [0.0; 3];
        for c in 0..3 {
            let mut mc = m;
            for p in 0..3 {
                mc[p][c] = r[p];
            }
            x[c] = det(&mc) / d;
        }
        let yy: f64 = y.iter().map(|v| v * v).sum();
        yy - (x[0] * r[0] + x[1] * r[1] + x[2] * r[2])
    };
    let (mut wl, mut wh, mut bl, mut bh) = (w_lo, w_hi, 0.0, 0.5 * w_hi);
    let mut best = (f64::INFINITY, w_lo, 0.0);
    for _ in 0..3 {
        let n = 40;
        for a in 0..=n {
            let w = wl + (wh - wl) * a as f64 / n as f64;
            for c in 0..=n {
                let b = bl + (bh - bl) * c as f64 / n as f64;
                let rr = resid(w, b);
                if rr < best.0 {
                    best = (rr, w, b);
                }
            }
        }
        let (dw, db) = ((wh - wl) / 10.0, (bh - bl) / 10.0);
        wl = best.1 - dw;
        wh = best.1 + dw;
        bl = (best.2 - db).max(0.0);
        bh = best.2 + db;
    }
    (best.1, best.2)
}

/// Oscillating 2D drop, mode 2: period against the linear viscous normal
/// mode of the two fluids ([`super::capillary_wave`]), whose inviscid limit
/// is T = 2π / sqrt(6 σ / ((ρ_i + ρ_o) R³)). (At density ratio 1 and
/// μ = 0.01 the viscous period is 6.8 % longer than that limit, at ratio
/// 83 0.4 %; the note gives the deviation from both.)
///
/// Protocol (as Adami et al. 2010, and as the paper prepares its drops):
/// the lattice-stamped circular drop first relaxes for one time unit at
/// ten times its viscosity (a deformed stamp starts with a staircase
/// interface that releases twice the energy of the mode); then velocities
/// are zeroed, the viscosity restored, and the potential flow of mode 2
/// with deformation amplitude ε = 3 % is imposed: inside
/// `φ = a r² cos 2θ`, outside `φ = −a R⁴ r⁻² cos 2θ`, `a = ε ω / 2`. The
/// frequency is a least-squares fit of a damped cosine (plus offset) to
/// the quadrupole moment Σ m (x² − y²) of the liquid.
pub fn oscillating_drop(ppd: f64, ratio: f64, periods: f64, tol: f64) -> Vec<Check> {
    let r = 0.5;
    let (rho_i, rho_o) = (1.0, 1.0 / ratio);
    let omega = (6.0 / ((rho_i + rho_o) * r * r * r)).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let t_relax = 1.0;
    let t_end = t_relax + periods * period;
    let mu_l = 0.01;
    let box_d = 2.5;
    let text = drop_case_text("oscillating drop", 2, ppd, ratio, box_d, mu_l, t_end, None);
    let mut sim = setup::<2>(&text, "oscillating drop");
    relax_and_impose_mode2(&mut sim, t_relax, 0.5 * box_d, r, omega, "oscillating drop");
    let (ts, qs) = sample_moment(&mut sim, t_end, "oscillating drop", |s| quadrupole(s, 1));
    let (w, beta) = fit_damped_oscillation(&ts, &qs, 0.6 * omega, 1.4 * omega);
    let (w_visc, beta_visc) =
        super::capillary_wave::viscous_mode_2d(2, r, rho_i, mu_l, rho_o, mu_l / ratio, 1.0)
            .expect("the verification drop's boundary layers are thin");
    let two_pi = 2.0 * std::f64::consts::PI;
    let measured = two_pi / w;
    vec![Check {
        case: format!("oscillating drop 2D ppd {ppd} ratio {ratio}"),
        quantity: "period, mode 2".into(),
        measured,
        expected: two_pi / w_visc,
        tolerance: tol,
        note: format!(
            "inviscid period {period:.4} ({:+.1} %); fitted damping {beta:.3} (viscous theory {beta_visc:.3}); {} particles, {} steps",
            100.0 * (measured / period - 1.0),
            sim.p.n_owned,
            sim.step
        ),
    }]
}

/// Mode-2 oscillation of a 3D drop (Lamb: `ω² = 24 σ / ((3ρ_i + 2ρ_o)
/// R³)`), R = 0.5, σ = 1, ρ_i = 1, μ_l = 0.01, in a box of 2.5 d: the
/// same protocol as [`oscillating_drop`] with the axisymmetric mode about
/// x imposed (inside `φ = a (x² − (y² + z²)/2)`, outside `φ = b (3x² −
/// r²)/(2 r⁵)`, `b = −2 a R⁵/3`, deformation amplitude 3 %). The check is
/// the period against the inviscid value (the viscous correction at μ =
/// 0.01 is about +2 % in 2D); it tells whether the capillary restoring
/// force of a 3D interface is right at a drop's resolution.
pub fn oscillating_drop_3d(ppd: f64, ratio: f64, periods: f64, tol: f64) -> Vec<Check> {
    let r = 0.5;
    let (rho_i, rho_o) = (1.0, 1.0 / ratio);
    let omega = (24.0 / ((3.0 * rho_i + 2.0 * rho_o) * r * r * r)).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let t_relax = 1.0;
    let t_end = t_relax + periods * period;
    let mu_l = 0.01;
    let box_d = 2.5;
    let c = 0.5 * box_d;
    let text = drop_case_text(
        "oscillating drop 3D",
        3,
        ppd,
        ratio,
        box_d,
        mu_l,
        t_end,
        None,
    );
    let mut sim = setup::<3>(&text, "oscillating drop 3D");
    relax_viscous(&mut sim, t_relax, "oscillating drop 3D");
    let a = 0.5 * 0.03 * omega;
    let b = -2.0 * a * r.powi(5) / 3.0;
    for i in 0..sim.p.n_owned {
        let d: [f64; 3] = std::array::from_fn(|k| sim.p.x[i][k] - c);
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        sim.p.v[i] = if r2 < r * r {
            [2.0 * a * d[0], -a * d[1], -a * d[2]]
        } else {
            let (r5, r7) = (r2 * r2 * r2.sqrt(), r2 * r2 * r2 * r2.sqrt());
            let x2 = d[0] * d[0];
            [
                0.5 * b * (9.0 * d[0] / r5 - 15.0 * x2 * d[0] / r7),
                0.5 * b * (3.0 * d[1] / r5 - 15.0 * x2 * d[1] / r7),
                0.5 * b * (3.0 * d[2] / r5 - 15.0 * x2 * d[2] / r7),
            ]
        };
    }
    let (ts, qs) = sample_moment(&mut sim, t_end, "oscillating drop 3D", |s| quadrupole(s, 1));
    let (w, beta) = fit_damped_oscillation(&ts, &qs, 0.5 * omega, 1.5 * omega);
    let two_pi = 2.0 * std::f64::consts::PI;
    vec![Check {
        case: format!("oscillating drop 3D ppd {ppd} ratio {ratio}"),
        quantity: "period, mode 2".into(),
        measured: two_pi / w,
        expected: period,
        tolerance: tol,
        note: format!(
            "inviscid (Lamb); fitted damping {beta:.3}; {} particles, {} steps",
            sim.p.n_owned, sim.step
        ),
    }]
}

/// The curvature of a mode-2 deformation, on frozen particles: the drop of
/// [`oscillating_drop`] / [`oscillating_drop_3d`] (R = 0.5, σ = 1, density
/// ratio `ratio`) relaxes, then every particle is moved by the volume-
/// preserving strain `(1 + ε, 1 − ε)` (2D) or `(1 + 2ε, 1 − ε, 1 − ε)`
/// (3D) about the centre and the normals and curvature are evaluated at
/// rest. The surface `r = R(1 + ε cos 2θ)` (2D) or `R(1 + 2ε P₂(cos θ))`
/// (3D) has the curvature perturbation `κ' = (l² − 1) ε/R cos 2θ` or
/// `(l − 1)(l + 2) 2ε/R P₂`. Checks: the gain, the least-squares slope of
/// each liquid band particle's `(κ_i(+ε) − κ_i(−ε))/2` against κ' at its
/// angle, weighted by its force weight |n| V, against 1; and the mean
/// curvature of the undeformed drop so weighted against (d − 1)/R. This is
/// the part of the mode's restoring force that the curvature carries (the
/// oscillating drops measure all of it).
pub fn curvature_mode2(
    dim: usize,
    ppd: f64,
    ratio: f64,
    tol_gain: f64,
    tol_mean: f64,
) -> Vec<Check> {
    match dim {
        2 => curvature_mode2_d::<2>(ppd, ratio, tol_gain, tol_mean),
        _ => curvature_mode2_d::<3>(ppd, ratio, tol_gain, tol_mean),
    }
}

fn curvature_mode2_d<const D: usize>(
    ppd: f64,
    ratio: f64,
    tol_gain: f64,
    tol_mean: f64,
) -> Vec<Check> {
    let (r, box_d, eps) = (0.5, 2.5, 0.01);
    let c = 0.5 * box_d;
    let name = "curvature of mode 2";
    let text = drop_case_text(name, D, ppd, ratio, box_d, 0.01, 2.0, None);
    let mut sim = setup::<D>(&text, name);
    relax_viscous(&mut sim, 1.0, name);
    let n = sim.p.n_owned;
    let mut x0 = vec![[0.0; D]; n];
    for i in 0..n {
        x0[sim.p.id[i] as usize] = sim.p.x[i];
    }
    let stretch = if D == 2 { 1.0 } else { 2.0 };
    // per particle id: (curvature, force weight |n| V) of a liquid particle
    // with an interface, else None
    let mut evaluate = |e: f64| -> Vec<Option<(f64, f64)>> {
        for i in 0..sim.p.n_owned {
            let x = x0[sim.p.id[i] as usize];
            sim.p.x[i] = std::array::from_fn(|k| {
                let g = if k == 0 { stretch } else { -1.0 };
                c + (x[k] - c) * (1.0 + e * g)
            });
            sim.p.v[i] = [0.0; D];
        }
        sim.rebuild_and_evaluate()
            .unwrap_or_else(|err| panic!("{name} failed: {err}"));
        let np = sim.p.nphase;
        let mut out = vec![None; n];
        for i in 0..sim.p.n_owned {
            let w = sim.p.nmag[i * np] * sim.p.vol[i];
            if sim.p.phase[i] == 1 && w > 0.0 {
                out[sim.p.id[i] as usize] = Some((sim.p.curv[i], w));
            }
        }
        out
    };
    let base = evaluate(0.0);
    let (plus, minus) = (evaluate(eps), evaluate(-eps));
    let (mut sxy, mut sxx, mut sk, mut sw, mut count) = (0.0, 0.0, 0.0, 0.0, 0usize);
    for id in 0..n {
        let (Some((k0, w)), Some((kp, _)), Some((km, _))) = (base[id], plus[id], minus[id]) else {
            continue;
        };
        let d: [f64; D] = std::array::from_fn(|k| x0[id][k] - c);
        let cs2 = d[0] * d[0] / d.iter().map(|v| v * v).sum::<f64>();
        let exact = if D == 2 {
            3.0 * eps / r * (2.0 * cs2 - 1.0)
        } else {
            4.0 * 2.0 * eps / r * 0.5 * (3.0 * cs2 - 1.0)
        };
        sxy += w * 0.5 * (kp - km) * exact;
        sxx += w * exact * exact;
        sk += w * k0;
        sw += w;
        count += 1;
    }
    let case = format!("curvature of mode 2 {D}D ppd {ppd} ratio {ratio}");
    let note = format!("ε = {eps}; {count} liquid band particles; {n} particles");
    vec![
        Check {
            case: case.clone(),
            quantity: "curvature gain".into(),
            measured: sxy / sxx,
            expected: 1.0,
            tolerance: tol_gain,
            note: note.clone(),
        },
        Check {
            case,
            quantity: "mean curvature".into(),
            measured: sk / sw,
            expected: (D as f64 - 1.0) / r,
            tolerance: tol_mean,
            note,
        },
    ]
}

/// Runs to `t_relax` at ten times the case's viscosities (the stamp's
/// spurious currents die out), then restores them.
fn relax_viscous<const D: usize>(sim: &mut Simulation<D>, t_relax: f64, name: &str) {
    let mu0 = sim.model.mu.clone();
    for m in sim.model.mu.iter_mut() {
        *m *= 10.0;
    }
    sim.run_until(t_relax)
        .unwrap_or_else(|e| panic!("{name} failed while relaxing: {e}"));
    sim.model.mu = mu0;
}

/// Runs to `t_end`, sampling `moment` (e.g. the liquid's [`quadrupole`])
/// every fourth step: (time since the start, moment).
pub(crate) fn sample_moment<const D: usize>(
    sim: &mut Simulation<D>,
    t_end: f64,
    name: &str,
    moment: impl Fn(&Simulation<D>) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    let t0 = sim.t;
    let (mut ts, mut qs) = (Vec::new(), Vec::new());
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("{name} failed: {e}"));
        if sim.step.is_multiple_of(4) {
            ts.push(sim.t - t0);
            qs.push(moment(sim));
        }
    }
    (ts, qs)
}

/// The protocol of the oscillating drops (see [`oscillating_drop`]): the
/// drop of radius `r` centred at (c, c) relaxes until `t_relax` at ten
/// times its viscosities; then the viscosities are restored and the mode-2
/// potential flow of deformation amplitude 3 % at frequency `omega` is
/// imposed: inside `φ = a r² cos 2θ`, outside `φ = −a R⁴ r⁻² cos 2θ`,
/// `a = ε ω / 2`.
pub(crate) fn relax_and_impose_mode2(
    sim: &mut Simulation<2>,
    t_relax: f64,
    c: f64,
    r: f64,
    omega: f64,
    name: &str,
) {
    relax_viscous(sim, t_relax, name);
    let a = 0.5 * 0.03 * omega;
    let b = -a * r.powi(4);
    for i in 0..sim.p.n_owned {
        let (x, y) = (sim.p.x[i][0] - c, sim.p.x[i][1] - c);
        let r2 = x * x + y * y;
        sim.p.v[i] = if r2 < r * r {
            [2.0 * a * x, -2.0 * a * y]
        } else {
            // u − i v = −2 b z⁻³, z⁻³ = conj(z)³ / |z|⁶
            let inv = 1.0 / (r2 * r2 * r2);
            [
                -2.0 * b * (x * x * x - 3.0 * x * y * y) * inv,
                2.0 * b * (y * y * y - 3.0 * x * x * y) * inv,
            ]
        };
    }
}

/// Text of the 2D Taylor–Green case on the unit square, U = 1, Re = 1/ν.
pub fn taylor_green_text(n: usize, re: f64, end_time: f64) -> String {
    format!(
        r#"[case]
name = "taylor-green"
dim = 2
end_time = {end_time:?}
frame_interval = 0.0
history_interval = {hi:?}

[domain]
lo = [0.0, 0.0]
hi = [1.0, 1.0]

[resolution]
dx = {dx:?}

[[fluid]]
name = "water"
density = 1.0
viscosity = {nu:?}

[initial]
fluid = "water"
field = {{ kind = "taylor-green", amplitude = 1.0 }}
"#,
        hi = end_time / 100.0,
        dx = 1.0 / n as f64,
        nu = 1.0 / re,
    )
}

/// Taylor–Green vortex at Re 100: kinetic-energy decay rate against
/// 4 ν k², and momentum conservation (no surface tension: to round-off).
pub fn taylor_green(n: usize, end_time: f64, tol: f64) -> Vec<Check> {
    let text = taylor_green_text(n, 100.0, end_time);
    taylor_green_checks(
        &text,
        format!("taylor-green Re 100, {n}x{n}"),
        end_time,
        tol,
    )
}

/// [`taylor_green`] with the band 1/4 < y < 3/4 at the case's dx = 1/`n`
/// and the rest at 2 dx ([`crate::physics::levels`]; `n` a multiple of
/// 8), particles split and merged as the vortices carry them across the
/// band's edges: the decay rate against 4νk² within 2 % (issue 20,
/// acceptance 3) and the momentum to round-off (every pair force
/// antisymmetric across levels).
pub fn taylor_green_levels(n: usize, end_time: f64) -> Vec<Check> {
    assert!(
        n.is_multiple_of(8),
        "the band's edges on the coarse lattice"
    );
    let text = taylor_green_text(n, 100.0, end_time)
        + "\n[refinement]\nlevels = 2\n\n[[refinement.region]]\nlevel = 0\nlo = [0.0, 0.25]\nhi = [1.0, 0.75]\n";
    let mut c = taylor_green_checks(
        &text,
        format!(
            "taylor-green Re 100, {n} per unit in the band, {} outside",
            n / 2
        ),
        end_time,
        0.02,
    );
    c[1].tolerance = 1e-12;
    c
}

/// Uniform flow through a band of finer resolution (issue 20, acceptance
/// 1): a box 2 × 0.5 (× 0.5 in 3D), periodic along every axis, at 2 dx
/// outside the band 0.5 < x < 1.5 and dx = 1/`n` inside, air at U = 1
/// (c = 10 U, ν = 0.01, the case's background pressure) for
/// `flow_throughs` passages of the box; particles are split where they
/// enter the band and merged where they leave it ([`crate::refine`]).
/// Checks mass and momentum to 1e-12 relative, the pressure noise
/// `max |p − p̄| / ρU²` over every particle at the end against the issue's
/// 1 %, and the closest pair over the local spacing against 0.5.
pub fn flow_through_levels<const D: usize>(n: usize, flow_throughs: f64) -> Vec<Check> {
    assert!(
        n.is_multiple_of(4),
        "the band's edges on the coarse lattice"
    );
    let t_end = 2.0 * flow_throughs;
    let v = |a: &str, b: &str| {
        if D == 3 {
            format!("[{a}, {b}]")
        } else {
            format!("[{a}]")
        }
    };
    let text = format!(
        r#"[case]
name = "flow-through-levels"
dim = {D}
end_time = {t_end:?}
frame_interval = 0.0

[domain]
lo = {lo}
hi = {hi}
periodic = {per}

[resolution]
dx = {dx:?}

[numerics]
velocity_scale = 1.0

[[fluid]]
name = "air"
density = 1.0
viscosity = 0.01

[initial]
fluid = "air"
velocity = {vel}

[refinement]
levels = 2

[[refinement.region]]
level = 0
lo = {blo}
hi = {bhi}
"#,
        dx = 1.0 / n as f64,
        lo = v("0.0, 0.0", "0.0"),
        hi = v("2.0, 0.5", "0.5"),
        per = v("true, true", "true"),
        vel = v("1.0, 0.0", "0.0"),
        blo = v("0.5, 0.0", "0.0"),
        bhi = v("1.5, 0.5", "0.5"),
    );
    let case = format!(
        "{D}D uniform flow through a band at {n} per unit, {} outside",
        n / 2
    );
    let mut sim = setup::<D>(&text, &case);
    let d0 = sim.diagnostics();
    let n0 = sim.p.n_fluid();
    let m0: f64 = sim.p.m[..sim.p.n_owned].iter().sum();
    sim.run_until(t_end)
        .unwrap_or_else(|e| panic!("{case} failed: {e}"));
    let d = sim.diagnostics();
    let p = &sim.p;
    let n_own = p.n_owned;
    let m1: f64 = p.m[..n_own].iter().sum();
    let pm = p.p[..n_own].iter().sum::<f64>() / n_own as f64;
    let noise = p.p[..n_own]
        .iter()
        .map(|q| (q - pm).abs())
        .fold(0.0, f64::max);
    let period: [f64; D] = std::array::from_fn(|k| if k == 0 { 2.0 } else { 0.5 });
    let closest = closest_pair(&sim, 1.0 / n as f64, period);
    let mom =
        |d: &crate::sim::Diagnostics| d.momentum[..D].iter().map(|m| m * m).sum::<f64>().sqrt();
    let note = format!(
        "{} splits, {} merges, {} → {n_own} particles, {} steps",
        sim.refined.split, sim.refined.merged, n0, sim.step
    );
    let check = |quantity: &str, measured: f64, expected: f64, tolerance: f64, note: &str| Check {
        case: case.clone(),
        quantity: quantity.into(),
        measured,
        expected,
        tolerance,
        note: note.into(),
    };
    vec![
        check(
            "mass change / mass",
            (m1 - m0).abs() / m0,
            0.0,
            1e-12,
            &note,
        ),
        check(
            "momentum change / momentum",
            (mom(&d) - mom(&d0)).abs() / mom(&d0),
            0.0,
            1e-12,
            "",
        ),
        check(
            "pressure noise max|p - mean| / rho U^2",
            noise,
            0.0,
            0.01,
            "every particle, at the end",
        ),
        check(
            "closest pair / local dx",
            closest,
            1.0,
            0.5,
            "above 0.5: no clumps where particles are split or merged",
        ),
    ]
}

/// The closest pair of fluid particles over the smaller one's spacing
/// (`dx` times its level's scale), in a box periodic along the axes with
/// a period in `period` (0: not periodic). O(n²): small cases only.
pub(crate) fn closest_pair<const D: usize>(
    sim: &crate::sim::Simulation<D>,
    dx: f64,
    period: [f64; D],
) -> f64 {
    let p = &sim.p;
    let fluid: Vec<usize> = (0..p.n_owned).filter(|&i| p.is_fluid(i)).collect();
    let mut closest = f64::INFINITY;
    for (a, &i) in fluid.iter().enumerate() {
        for &j in &fluid[a + 1..] {
            let mut r2 = 0.0;
            for k in 0..D {
                let mut dk = p.x[i][k] - p.x[j][k];
                if period[k] > 0.0 {
                    dk -= period[k] * (dk / period[k]).round();
                }
                r2 += dk * dk;
            }
            let local = dx * sim.model.levels.scale[p.level[i].min(p.level[j]) as usize];
            closest = closest.min(r2.sqrt() / local);
        }
    }
    closest
}

fn taylor_green_checks(text: &str, case: String, end_time: f64, tol: f64) -> Vec<Check> {
    let nu = 1.0 / 100.0;
    let k = 2.0 * std::f64::consts::PI;
    let mut sim = setup::<2>(text, "taylor-green");
    let mut t = vec![];
    let mut lnk = vec![];
    let mut mom_err = 0.0f64;
    let nsamp = 50;
    let e0 = sim.diagnostics();
    let scale = e0.abs_momentum;
    for s in 1..=nsamp {
        sim.run_until(end_time * s as f64 / nsamp as f64)
            .unwrap_or_else(|e| panic!("taylor-green failed: {e}"));
        let d = sim.diagnostics();
        t.push(sim.t);
        lnk.push(d.kinetic_energy.ln());
        let m = (d.momentum[0].powi(2) + d.momentum[1].powi(2)).sqrt();
        mom_err = mom_err.max(m / scale);
    }
    // least-squares slope of ln E_k over the run (after the first 10 %)
    let skip = nsamp / 10;
    let (ts, ls) = (&t[skip..], &lnk[skip..]);
    let nn = ts.len() as f64;
    let (mt, ml) = (ts.iter().sum::<f64>() / nn, ls.iter().sum::<f64>() / nn);
    let cov: f64 = ts.iter().zip(ls).map(|(a, b)| (a - mt) * (b - ml)).sum();
    let var: f64 = ts.iter().map(|a| (a - mt) * (a - mt)).sum();
    let rate = -cov / var;
    vec![
        Check {
            case: case.clone(),
            quantity: "KE decay rate".into(),
            measured: rate,
            expected: 4.0 * nu * k * k,
            tolerance: tol,
            note: format!("{} steps, {} particles", sim.step, sim.p.n_owned),
        },
        Check {
            case,
            quantity: "|momentum|/sum m|v|".into(),
            measured: mom_err,
            expected: 0.0,
            tolerance: 1e-10,
            note: String::new(),
        },
    ]
}

/// A fixed pseudo-random sequence, uniform in [0, 1) (a linear
/// congruential generator, so that the verification cases and tests are
/// reproducible bit for bit).
pub fn unit_random(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// [`unit_random`] shifted to [−1/2, 1/2).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut u = unit_random(seed);
    move || u() - 0.5
}

/// A liquid fragment of `size` particles in gas (density ratio 83, σ = 1,
/// the gas at rest on a lattice jittered by ±5 % of dx): a fragment below
/// the resolution must not be driven by its own surface tension (see
/// `physics::surface`, "Fragments"). Checked: the largest speed of its
/// particles over one time unit (about 20 capillary times of a particle),
/// relative to the capillary velocity `sqrt(σ/(ρ_l dx))` (tolerance
/// `tol`); the largest gas speed is in the note.
pub fn lone_particle(size: usize, tol: f64) -> Vec<Check> {
    let n = 20.0;
    let dx = 1.0 / n;
    let t_end = 1.0;
    let text = format!(
        r#"[case]
name = "lone particle"
dim = 2
end_time = {t_end:?}
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [1.0, 1.0]
periodic = [true, true]

[resolution]
dx = {dx:?}

[numerics]
velocity_scale = 1.0

[[fluid]]
name = "gas"
density = {rg:?}
viscosity = {mg:?}

[[fluid]]
name = "liquid"
density = 1.0
viscosity = 0.1

[surface_tension]
"gas-liquid" = 1.0

[initial]
fluid = "gas"
"#,
        rg = 1.0 / 83.0,
        mg = 0.1 / 83.0,
    );
    let mut sim = setup::<2>(&text, "lone particle");
    // jitter every position (a fixed linear congruential sequence), and
    // make the particle nearest the centre liquid
    let mut rnd = uniform(12345);
    for i in 0..sim.p.n_owned {
        for k in 0..2 {
            sim.p.x[i][k] += 0.1 * dx * rnd();
        }
    }
    // the `size` particles nearest the centre become the fragment
    let mut order: Vec<usize> = (0..sim.p.n_owned).collect();
    let dist = |x: &[f64; 2]| (x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2);
    order.sort_by(|&a, &b| dist(&sim.p.x[a]).total_cmp(&dist(&sim.p.x[b])));
    let ids: Vec<u32> = order[..size].iter().map(|&i| sim.p.id[i]).collect();
    for &i in &order[..size] {
        sim.p.m[i] *= 83.0;
        sim.p.phase[i] = 1;
    }
    sim.rebuild_and_evaluate()
        .unwrap_or_else(|e| panic!("lone particle failed: {e}"));
    let (mut vmax, mut gas) = (0.0f64, 0.0f64);
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("lone particle failed: {e}"));
        for i in 0..sim.p.n_owned {
            let s = norm2(&sim.p.v[i]).sqrt();
            if ids.contains(&sim.p.id[i]) {
                vmax = vmax.max(s);
            } else {
                gas = gas.max(s);
            }
        }
    }
    let vc = (1.0 / dx).sqrt();
    vec![Check {
        case: format!("liquid fragment of {size} particle(s) in gas, ratio 83"),
        quantity: "max speed / sqrt(sigma/(rho dx))".into(),
        measured: vmax / vc,
        expected: 0.0,
        tolerance: tol,
        note: format!(
            "largest gas speed {:.2e} of it; {} steps",
            gas / vc,
            sim.step
        ),
    }]
}

/// A flat liquid layer at rest in gas (2D, periodic 2.5 × 2.5, the layer
/// 1 thick, density ratio 83, σ = 1, μ_l = 0.01, μ_g = μ_l/83, dx = 0.05):
/// the unforced fluid on its lattice is in equilibrium, so velocity noise
/// (a fixed pseudo-random sequence of amplitude 1e-6) can only decay: the
/// kinetic energy at `t_end` over the initial one is at most 1 (its
/// elastic energy starts at zero). Checked against 0 with tolerance 1.
/// The density-weighted pressure with the harmonic viscosity mean fails
/// it by many orders of magnitude (see `physics::pressure`).
pub fn flat_interface_at_rest(t_end: f64) -> Vec<Check> {
    let text = drop_case_text("flat interface", 2, 20.0, 83.0, 2.5, 0.01, t_end, None);
    let i = text
        .find("shape = \"sphere\"")
        .expect("the drop case has a sphere region");
    let text = format!(
        "{}shape = \"box\"\nlo = [-1.0, 0.75]\nhi = [10.0, 1.75]\n",
        &text[..i]
    )
    .replace("particles_per_diameter = 20.0", "dx = 0.05");
    let mut sim = setup::<2>(&text, "flat interface");
    let mut rnd = uniform(2024);
    for i in 0..sim.p.n_owned {
        for k in 0..2 {
            sim.p.v[i][k] = 2e-6 * rnd();
        }
    }
    let ke = |s: &Simulation<2>| s.diagnostics().kinetic_energy;
    let ke0 = ke(&sim);
    let mut ke_max = 0.0f64;
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("flat interface failed: {e}"));
        ke_max = ke_max.max(ke(&sim));
    }
    vec![Check {
        case: "flat interface at rest, ratio 83".into(),
        quantity: "kinetic energy at the end / initial".into(),
        measured: ke(&sim) / ke0,
        expected: 0.0,
        tolerance: 1.0,
        note: format!(
            "largest ratio on the way {:.3e}; {} particles, {} steps",
            ke_max / ke0,
            sim.p.n_owned,
            sim.step
        ),
    }]
}

/// A liquid sheet retracting under its tension (Taylor 1959, Culick 1960):
/// a film of thickness e = 0.2 and length 4 with two free ends, σ = 1,
/// ρ_l = 1, density ratio 83, μ_l = 0.01 (Oh = μ/sqrt(ρσe) = 0.022), in a
/// periodic box of 8 × 2 (in 3D, 10 dx deep: the film's cross-section).
/// Checked: the film's tension at its middle, `−dP/dt` of the liquid's
/// x-momentum right of the middle per unit depth (a straight-line fit over
/// t ≥ 0.1), against 2σ: exact at every time, whatever the rim does, since
/// nothing else acts on that half (the gas's push on the moving rim is
/// ρ_g/ρ_l of it). `n` particles across the film; the note gives the
/// rim's speed against Culick's `sqrt(2σ/(ρ e))`. Why: a film thinner than
/// the kernel support is where a flattening 3D drop's rim goes
/// (`physics::surface`, "Curvature").
pub fn sheet_retraction(dim: usize, n: f64, t_end: f64, tol: f64) -> Vec<Check> {
    match dim {
        2 => sheet_retraction_d::<2>(n, t_end, tol),
        _ => sheet_retraction_d::<3>(n, t_end, tol),
    }
}

fn sheet_retraction_d<const D: usize>(n: f64, t_end: f64, tol: f64) -> Vec<Check> {
    let (e, sigma) = (0.2, 1.0);
    let dx = e / n;
    let dz = 10.0 * dx;
    // the drop case's fluids and tension, in a box of 8 × 2 (× dz) with a
    // box of liquid for the sphere
    let text = drop_case_text("sheet retraction", D, 1.0, 83.0, 8.0, 0.01, t_end, None);
    let i = text
        .find("shape = \"sphere\"")
        .expect("the drop case has a sphere region");
    let (hi, rlo, rhi) = if D == 2 {
        (
            "[8.0, 2.0]".to_string(),
            "[2.0, 0.9]",
            "[6.0, 1.1]".to_string(),
        )
    } else {
        (
            format!("[8.0, 2.0, {dz:?}]"),
            "[2.0, 0.9, -1.0]",
            format!("[6.0, 1.1, {:?}]", dz + 1.0),
        )
    };
    let text = format!(
        "{}shape = \"box\"\nlo = {rlo}\nhi = {rhi}\n\n[numerics]\nvelocity_scale = 3.2\n",
        &text[..i]
    )
    .replace(&format!("hi = {}", vec_str(8.0, D)), &format!("hi = {hi}"))
    .replace("particles_per_diameter = 1.0", &format!("dx = {dx:?}"));
    let mut sim = setup::<D>(&text, "sheet retraction");
    let depth = if D == 2 { 1.0 } else { dz };
    // the liquid right of the middle: x-momentum per unit depth, and its
    // outermost particle
    let state = |s: &Simulation<D>| {
        let p = &s.p;
        let (mut q, mut tip) = (0.0, f64::MIN);
        for i in (0..p.n_owned).filter(|&i| p.is_fluid(i) && p.phase[i] == 1) {
            if p.x[i][0] > 4.0 {
                q += p.m[i] * p.v[i][0];
                tip = tip.max(p.x[i][0]);
            }
        }
        (q / depth, tip)
    };
    let tip0 = state(&sim).1;
    let (mut t, mut q, mut tip) = (vec![], vec![], vec![]);
    let mut next = 0.0;
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|err| panic!("sheet retraction failed: {err}"));
        if sim.t + 1e-12 >= next {
            next += t_end / 40.0;
            let (a, b) = state(&sim);
            t.push(sim.t);
            q.push(a);
            tip.push(b);
        }
    }
    let slope = |y: &[f64]| {
        let k: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= 0.1).collect();
        let m = k.len() as f64;
        let tm = k.iter().map(|&j| t[j]).sum::<f64>() / m;
        let ym = k.iter().map(|&j| y[j]).sum::<f64>() / m;
        let num: f64 = k.iter().map(|&j| (t[j] - tm) * (y[j] - ym)).sum();
        let den: f64 = k.iter().map(|&j| (t[j] - tm).powi(2)).sum();
        num / den
    };
    let culick = (2.0 * sigma / e).sqrt();
    vec![Check {
        case: format!("sheet retraction {D}D, {n} particles across, ratio 83"),
        quantity: "film tension −dP/dt / 2σ".into(),
        measured: -slope(&q) / (2.0 * sigma),
        expected: 1.0,
        tolerance: tol,
        note: format!(
            "rim speed {:.3} of Culick's {culick:.3} (it retracted {:.3} by t = {t_end}); {} particles, {} steps",
            -slope(&tip) / culick,
            tip0 - tip.last().copied().unwrap_or(tip0),
            sim.p.n_owned,
            sim.step
        ),
    }]
}

/// Surface area (3D) or perimeter (2D) of the spheroid / ellipse with
/// semi-axis `c` along x and `a` across it.
fn ellipsoid_area(dim: usize, a: f64, c: f64) -> f64 {
    use std::f64::consts::PI;
    if dim == 2 {
        // the perimeter by the midpoint rule (smooth and periodic: spectral)
        let n = 4096;
        (0..n)
            .map(|k| {
                let t = 2.0 * PI * (k as f64 + 0.5) / n as f64;
                (c * c * t.sin().powi(2) + a * a * t.cos().powi(2)).sqrt()
            })
            .sum::<f64>()
            * 2.0
            * PI
            / n as f64
    } else if (a - c).abs() < 1e-14 * a {
        4.0 * PI * a * a
    } else if c < a {
        let e = (1.0 - c * c / (a * a)).sqrt();
        2.0 * PI * a * a * (1.0 + (1.0 - e * e) / e * e.atanh())
    } else {
        let e = (1.0 - a * a / (c * c)).sqrt();
        2.0 * PI * a * a * (1.0 + c / (a * e) * e.asin())
    }
}

/// The capillary restoring force of a flattened drop, on frozen particles.
/// The lattice of the drop case (σ = 1, ratio 83, R = 0.5) is coloured by
/// the oblate spheroid (3D) or ellipse (2D) of the drop's volume with width
/// `d_cross` across the x axis (semi-axes a = d_cross/2 across x, c =
/// 1/(2 d_cross²) along it in 3D, 1/(2 d_cross) in 2D), the normals,
/// curvature and forces are evaluated once, and the CSF force (10) of every
/// particle is projected on the flattening mode, the volume-preserving
/// strain ψ = (2x, −y, −z) (3D) or (x, −y) (2D) about the centre:
/// `Q = Σ_i F_i·ψ_i`, the mean over four positions of the shape on the
/// lattice (along its diagonal, a quarter spacing apart). The exact value
/// is `−σ dA/ds`, A the area (perimeter) of the shape strained by
/// `exp(s ψ-rates)`: the work of the tension per unit of the mode. The
/// check is their ratio against 1. A flattened drop's restoring force
/// comes from its rim, whose meridional radius of curvature c²/a is
/// `1/(2 d_cross⁵)` in 3D and `1/(2 d_cross³)` in 2D: at the same width the
/// 3D rim is much the sharper (0.135 d against 0.228 d at d_cross 1.3).
pub fn flattened_drop_restoring(dim: usize, ppd: f64, d_cross: f64, tol: f64) -> Vec<Check> {
    flattened_drop_restoring_with(dim, ppd, d_cross, true, tol)
}

/// [`flattened_drop_restoring`] with the curvature's distance correction
/// on or off (`numerics.curvature_distance_correction`).
pub fn flattened_drop_restoring_with(
    dim: usize,
    ppd: f64,
    d_cross: f64,
    correction: bool,
    tol: f64,
) -> Vec<Check> {
    match dim {
        2 => flattened_drop_restoring_d::<2>(ppd, d_cross, correction, tol),
        _ => flattened_drop_restoring_d::<3>(ppd, d_cross, correction, tol),
    }
}

fn flattened_drop_restoring_d<const D: usize>(
    ppd: f64,
    d_cross: f64,
    correction: bool,
    tol: f64,
) -> Vec<Check> {
    // one box for every width, so that the lattice lies the same way
    let (sigma, box_d) = (1.0, 2.0 * (0.75 + 4.0 / ppd) + 0.4);
    let name = "flattened drop";
    let mut text = drop_case_text(name, D, ppd, 83.0, box_d, 0.01, 1.0, None);
    if !correction {
        text = with_numerics(&text, "curvature_distance_correction = false");
    }
    let mut sim = setup::<D>(&text, name);
    let dx = 1.0 / ppd;
    let a = 0.5 * d_cross;
    let c = if D == 2 {
        0.5 / d_cross
    } else {
        0.5 / (d_cross * d_cross)
    };
    // the mode's rates: x stretched at (D − 1), the others shrunk at 1
    let rate: [f64; D] = std::array::from_fn(|k| if k == 0 { D as f64 - 1.0 } else { -1.0 });
    let rho0: Vec<f64> = sim.model.eos.iter().map(|e| e.rho0).collect();
    let (mut q_sum, mut liquid) = (0.0, 0usize);
    const OFFSETS: usize = 4;
    for o in 0..OFFSETS {
        let c0 = 0.5 * box_d + dx * o as f64 / OFFSETS as f64;
        for i in 0..sim.p.n_owned {
            let d: [f64; D] = std::array::from_fn(|k| sim.p.x[i][k] - c0);
            let across: f64 = d[1..].iter().map(|v| v * v).sum();
            let inside = (d[0] / c).powi(2) + across / (a * a) < 1.0;
            let (old, new) = (sim.p.phase[i] as usize, usize::from(inside));
            liquid += new;
            sim.p.m[i] *= rho0[new] / rho0[old];
            sim.p.rho[i] *= rho0[new] / rho0[old];
            sim.p.phase[i] = new as u8;
            sim.p.v[i] = [0.0; D];
        }
        sim.rebuild_and_evaluate()
            .unwrap_or_else(|err| panic!("{name} failed: {err}"));
        let np = sim.p.nphase;
        for i in 0..sim.p.n_owned {
            let other = 1 - sim.p.phase[i] as usize;
            let (mag, kappa) = (sim.p.nmag[i * np + other], sim.p.curv[i]);
            if mag == 0.0 || kappa == 0.0 {
                continue;
            }
            let coef = -sigma * kappa * mag * sim.p.vol[i];
            let n = &sim.p.normal[i * np + other];
            q_sum += coef
                * (0..D)
                    .map(|k| rate[k] * n[k] * (sim.p.x[i][k] - c0))
                    .sum::<f64>();
        }
    }
    let q = q_sum / OFFSETS as f64;
    let liquid = liquid / OFFSETS;
    let ds = 1e-6;
    let area = |s: f64| ellipsoid_area(D, a * (-s).exp(), c * (s * (D as f64 - 1.0)).exp());
    let exact = -sigma * (area(ds) - area(-ds)) / (2.0 * ds);
    vec![Check {
        case: format!(
            "flattened drop {D}D ppd {ppd} d_cross {d_cross}{}",
            if correction {
                ""
            } else {
                ", level-set curvature"
            }
        ),
        quantity: "restoring force / exact".into(),
        measured: q / exact,
        expected: 1.0,
        tolerance: tol,
        note: format!(
            "Q = {q:.4}, −σ dA/ds = {exact:.4}; rim radius c²/a = {:.3} d = {:.2} dx; {liquid} liquid of {} particles",
            c * c / a,
            c * c / a * ppd,
            sim.p.n_owned
        ),
    }]
}
