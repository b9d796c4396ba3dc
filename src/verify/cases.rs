//! The verification cases themselves. Each function takes its size
//! parameters so that `cargo test` can run the acceptance sizes and
//! `dropsph verify --quick` reduced ones.

use super::Check;
use crate::case::{Case, build};
use crate::kernel::{Kernel, KernelKind};
use crate::sim::Simulation;
use crate::vector::{norm2, sub};

fn vec_str(v: f64, d: usize) -> String {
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

fn setup<const D: usize>(text: &str, name: &str) -> Simulation<D> {
    let case = Case::parse(text, name, &env_overrides())
        .unwrap_or_else(|e| panic!("verification case invalid: {e}"));
    build::simulation::<D>(&case.resolve(), name)
        .unwrap_or_else(|e| panic!("verification case invalid: {e}"))
}

/// Static drop: pressure jump against Laplace (σ/R in 2D, 2σ/R in 3D), and
/// the spurious velocity as a capillary number μ_l |v|max / σ.
pub fn static_drop(dim: usize, ppd: f64, ratio: f64, tol: f64) -> Vec<Check> {
    match dim {
        2 => static_drop_d::<2>(ppd, ratio, tol),
        _ => static_drop_d::<3>(ppd, ratio, tol),
    }
}

fn static_drop_d<const D: usize>(ppd: f64, ratio: f64, tol: f64) -> Vec<Check> {
    let mu_l = 0.1;
    let box_d = if D == 2 { 1.8 } else { 1.5 };
    // The drop keeps breathing acoustically (±30 % of the jump in 2D), so
    // the jump is the time average over the second half of the run,
    // sampled every step.
    let t_end = 2.0;
    let text = drop_case_text("static drop", D, ppd, ratio, box_d, mu_l, t_end, None);
    let mut sim = setup::<D>(&text, "static drop");
    let r = 0.5;
    let h = sim.model.kernel.h;
    let center = [0.5 * box_d; D];
    let jump = |sim: &Simulation<D>| {
        let (mut pin, mut nin, mut pout, mut nout) = (0.0, 0, 0.0, 0);
        for i in 0..sim.p.n_owned {
            let dist = norm2(&sub(&sim.p.x[i], &center)).sqrt();
            if dist < r - 3.0 * h {
                pin += sim.p.p[i];
                nin += 1;
            } else if dist > r + 3.0 * h {
                pout += sim.p.p[i];
                nout += 1;
            }
        }
        pin / nin.max(1) as f64 - pout / nout.max(1) as f64
    };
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
    let expected = (D as f64 - 1.0) * 1.0 / r;
    vec![Check {
        case: format!("static drop {D}D ppd {ppd} ratio {ratio}"),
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

/// Times at which a sampled signal crosses zero (linear interpolation).
pub fn zero_crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..y.len() {
        if (y[k - 1] > 0.0) != (y[k] > 0.0) {
            let f = y[k - 1] / (y[k - 1] - y[k]);
            out.push(t[k - 1] + f * (t[k] - t[k - 1]));
        }
    }
    out
}

/// Oscillating 2D drop, mode 2, amplitude 5 %: period against
/// T = 2π / sqrt(6 σ / ((ρ_i + ρ_o) R³)).
pub fn oscillating_drop(ppd: f64, ratio: f64, periods: f64, tol: f64) -> Vec<Check> {
    let r = 0.5;
    let (rho_i, rho_o) = (1.0, 1.0 / ratio);
    let omega = (6.0 / ((rho_i + rho_o) * r * r * r)).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let t_end = periods * period;
    let mu_l = 0.01;
    let text = drop_case_text(
        "oscillating drop",
        2,
        ppd,
        ratio,
        2.5,
        mu_l,
        t_end,
        Some((2, 0.05)),
    );
    let mut sim = setup::<2>(&text, "oscillating drop");
    let mut ts = vec![0.0];
    let mut qs = vec![quadrupole(&sim, 1)];
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("oscillating drop failed: {e}"));
        ts.push(sim.t);
        qs.push(quadrupole(&sim, 1));
    }
    let zc = zero_crossings(&ts, &qs);
    let measured = if zc.len() >= 2 {
        2.0 * (zc[zc.len() - 1] - zc[0]) / (zc.len() - 1) as f64
    } else {
        f64::NAN
    };
    vec![Check {
        case: format!("oscillating drop 2D ppd {ppd} ratio {ratio}"),
        quantity: "period, mode 2".into(),
        measured,
        expected: period,
        tolerance: tol,
        note: format!(
            "{} zero crossings, {} particles, {} steps",
            zc.len(),
            sim.p.n_owned,
            sim.step
        ),
    }]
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
    let re = 100.0;
    let nu = 1.0 / re;
    let k = 2.0 * std::f64::consts::PI;
    let text = taylor_green_text(n, re, end_time);
    let mut sim = setup::<2>(&text, "taylor-green");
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
            case: format!("taylor-green Re 100, {n}x{n}"),
            quantity: "KE decay rate".into(),
            measured: rate,
            expected: 4.0 * nu * k * k,
            tolerance: tol,
            note: format!("{} steps", sim.step),
        },
        Check {
            case: format!("taylor-green Re 100, {n}x{n}"),
            quantity: "|momentum|/sum m|v|".into(),
            measured: mom_err,
            expected: 0.0,
            tolerance: 1e-10,
            note: String::new(),
        },
    ]
}
