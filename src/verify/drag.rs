//! Drag of rigid bodies (issue 18): ball obstacles of wall particles and the
//! force the fluid exerts on them ([`crate::physics::drag`]).
//!
//! * **Stokes flow through a square array of cylinders** (2D, periodic
//!   unit cell L × L, a circle of radius a in its centre, solid fraction
//!   Φ = πa²/L², driven by a body force g on the fluid). Sangani & Acrivos
//!   (1982) give the drag per unit length `F = K μ U` with
//!   `K = 4π / (−½ ln Φ − 0.738 + Φ − 0.887 Φ² + 2.038 Φ³)` (their
//!   Table 1: K = 24.83 at Φ = 0.1), U the superficial velocity (the mean
//!   over the whole cell, the solid included) and F the force on the
//!   cylinder of the equivalent pressure-driven flow, `F = ρ g L²`: a body
//!   force on the fluid is a mean pressure gradient ρg whose share on the
//!   solid, ρ g πa², the measured force lacks. So `K_SPH = F_meas L² /
//!   (V_f μ U)`, V_f the fluid's volume, and Φ is taken as 1 − V_f/L² (the
//!   wall surface lies half a spacing outside the wall particles). A second
//!   check is the momentum balance of the steady state: the measured
//!   force equals the body force on the fluid, Σ m g.
//!
//! Nondimensional units: L = 1, ρ = 1, μ = 1, g = 0.25 (U ≈ 0.01, Re ≈
//! 0.004); the sound speed 20 keeps the pressure quasi-static (L/c = 0.05
//! of the viscous time L²/ν); the run ends at t = 0.4, when the slowest
//! transient, exp(−4π² ν t/L²), has decayed to 1e-7. Particle shifting is
//! off: in a creeping flow with c ≫ U it only rearranges the layer at the
//! wall's staircase, and the drag then drifts (A = 2, 40 across: K +3 % at
//! t = 0.6, +12 % at t = 1.5). Without it K still creeps up by about 1 %
//! per 0.2 viscous times after t = 0.3, alike at 20, 40 and 80 across
//! (−4.9 %, −1.8 %, 0.0 % against the series at t = 0.3; at t = 0.4, 40
//! across: −1.4 %, the force balance 1.3e-3; docs/verification.md); its
//! cause is not found yet.

use super::Check;
use super::cases::setup;

/// Sangani & Acrivos (1982): F/(μU) of a square array of cylinders at
/// solid fraction `phi` (their series; within 0.1 % of their Table 1 up to
/// Φ = 0.3).
pub fn sangani_acrivos(phi: f64) -> f64 {
    4.0 * std::f64::consts::PI
        / (-0.5 * phi.ln() - 0.738 + phi - 0.887 * phi * phi + 2.038 * phi.powi(3))
}

/// Stokes flow through a square array of cylinders of solid fraction
/// `phi`, `n` particles across the cell; checks K against Sangani &
/// Acrivos within `tol` and the momentum balance within 5e-3.
pub fn cylinder_array(n: usize, phi: f64, tol: f64) -> Vec<Check> {
    let dx = 1.0 / n as f64;
    let a = (phi / std::f64::consts::PI).sqrt();
    let (g, mu) = (0.25, 1.0);
    let t_end = 0.4;
    let text = format!(
        r#"[case]
name = "cylinder-array"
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
body_force = [{g:?}, 0.0]
background_pressure = 10.0
shifting = 0.0

[[fluid]]
name = "oil"
density = 1.0
viscosity = {mu:?}
sound_speed = 20.0

[initial]
fluid = "oil"

[[wall]]
name = "cylinder"
center = [0.5, 0.5]
radius = {a:?}
"#
    );
    let mut sim = setup::<2>(&text, "cylinder array");
    sim.run_until(t_end)
        .unwrap_or_else(|e| panic!("cylinder array failed: {e}"));
    let p = &sim.p;
    let (mut vf, mut flux, mut mass) = (0.0, 0.0, 0.0);
    for i in 0..p.n_owned {
        if p.is_fluid(i) {
            vf += p.vol[i];
            flux += p.vol[i] * p.v[i][0];
            mass += p.m[i];
        }
    }
    let f = sim.obstacle_force[0];
    let fx = f.total()[0];
    let u = flux; // cell area 1: the superficial velocity
    let phi_eff = 1.0 - vf;
    let k = fx / (vf * mu * u);
    let case = format!("cylinder array 2D, Phi {phi}, {n} across");
    vec![
        Check {
            case: case.clone(),
            quantity: "K = F/(mu U)".into(),
            measured: k,
            expected: sangani_acrivos(phi_eff),
            tolerance: tol,
            note: format!(
                "Sangani & Acrivos 1982 at Phi_eff {phi_eff:.4}; pressure {:.3}, viscous {:.3} of F; Re {:.1e}",
                f.pressure[0] / fx,
                f.viscous[0] / fx,
                u * 2.0 * a / mu
            ),
        },
        Check {
            case,
            quantity: "F / (sum m g)".into(),
            measured: fx / (mass * g),
            expected: 1.0,
            tolerance: 5e-3,
            note: "steady momentum balance of the fluid".into(),
        },
    ]
}

/// Dennis & Chang (1970), steady flow past a circular cylinder (their
/// finite-difference solution of the Navier–Stokes equations, unbounded):
/// the drag coefficient and the length of the recirculation behind the
/// cylinder over its diameter, at Re 20 and 40.
pub fn dennis_chang(re: f64) -> Option<(f64, f64)> {
    match re {
        20.0 => Some((2.045, 0.94)),
        40.0 => Some((1.522, 2.345)),
        _ => None,
    }
}

/// The channel around a body of diameter 1 (in diameters): its width,
/// the inlet's distance upstream of the body's centre and the outlet's
/// downstream of it.
#[derive(Clone, Copy, Debug)]
pub struct Channel {
    pub width: f64,
    pub upstream: f64,
    pub downstream: f64,
}

impl Channel {
    /// 32 D wide (blockage 1/32), the inlet 10 D upstream, the outlet 11 D
    /// downstream: the inlet at 5 D raised Cd by 6 %, at 20 D it was
    /// within 0.4 % of 10 D; 64 D wide gave Cd within 0.3 % of 32 D, so
    /// the blockage correction at 1/32 is below 0.3 % (an Allen–Vincenti
    /// correction, −3.6 % here, over-corrects: docs/verification.md).
    pub fn reference() -> Self {
        Channel {
            width: 32.0,
            upstream: 10.0,
            downstream: 11.0,
        }
    }
}

/// The case file of [`circle_channel`]: a cylinder of diameter 1 in a 2D
/// channel, its lower half only (a symmetry plane through the centre), the
/// upper wall sliding at the free stream (a towing tank), `n` particles
/// per diameter. Nondimensional: ρ = U = D = 1, μ = 1/Re, c = 10 U (Mach
/// 0.1). The air starts at U everywhere (an impulsive start).
pub fn circle_channel_text(re: f64, n: usize, ch: Channel, t_end: f64) -> String {
    let (length, upstream) = (ch.upstream + ch.downstream, ch.upstream);
    format!(
        r#"[case]
name = "circle-channel"
dim = 2
end_time = {t_end:?}
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [{length:?}, {h:?}]
symmetry = ["y-"]

[resolution]
dx = {dx:?}

[numerics]
background_pressure = 1.0
wall_repulsion_strength = 0.0

[[fluid]]
name = "air"
density = 1.0
viscosity = {mu:?}
sound_speed = 10.0

[initial]
fluid = "air"
velocity = [1.0, 0.0]

[[wall]]
name = "circle"
center = [{upstream:?}, 0.0]
radius = 0.5

[[wall]]
name = "wall y+"
face = "y+"
velocity = [1.0, 0.0]

[[open]]
name = "inlet"
face = "x-"
kind = "inlet"
fluid = "air"
velocity = [1.0, 0.0]

[[open]]
name = "outlet"
face = "x+"
kind = "outlet"
"#,
        h = 0.5 * ch.width,
        dx = 1.0 / n as f64,
        mu = 1.0 / re,
    )
}

/// Steady flow past a circular cylinder in a channel (2D, Re 20 or 40):
/// the drag coefficient `Cd = F / (½ ρ U² D)`, averaged over the last
/// `t_avg` of the run (in D/U), and the recirculation length behind it,
/// against Dennis & Chang (1970) within `tol` (Cd) and 10 % (length).
pub fn circle_channel(
    re: f64,
    n: usize,
    ch: Channel,
    t_end: f64,
    t_avg: f64,
    tol: f64,
) -> Vec<Check> {
    let (cd_ref, wake_ref) = dennis_chang(re).expect("Dennis & Chang give Re 20 and 40");
    let (cd, cd_p, sim) = channel_cd(&circle_channel_text(re, n, ch, t_end), t_end, t_avg);
    let wake = recirculation_length(&sim, [ch.upstream, 0.0], 0.5, 1.0 / n as f64);
    let case = format!(
        "circle Re {re}, {n} per D, {}x{} D",
        ch.upstream + ch.downstream,
        ch.width
    );
    vec![
        Check {
            case: case.clone(),
            quantity: "Cd".into(),
            measured: cd,
            expected: cd_ref,
            tolerance: tol,
            note: format!(
                "Dennis & Chang 1970; blockage 1/{}; mean over the last {t_avg} D/U; pressure part {cd_p:.3}",
                ch.width
            ),
        },
        Check {
            case,
            quantity: "wake length / D".into(),
            measured: wake,
            expected: wake_ref,
            tolerance: 0.1,
            note: "rear of the cylinder to the end of the reversed flow on the axis".into(),
        },
    ]
}

/// The case of [`circle_levels`]: a circle of diameter D = 1 at (4, 4) in
/// a periodic box 16 × 8 D, air started at U = 1 everywhere (Re 20, c =
/// 10 U), `n` per D; with `levels`, a fine box from 2.6 D upstream to 4 D
/// downstream of the centre and 2.4 D to either side, twice the spacing
/// outside it.
pub fn circle_levels_text(n: usize, levels: bool, t_end: f64) -> String {
    let mut t = format!(
        r#"[case]
name = "circle-levels"
dim = 2
end_time = {t_end:?}
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [16.0, 8.0]
periodic = [true, true]

[resolution]
dx = {dx:?}

[numerics]
velocity_scale = 1.0
wall_repulsion_strength = 0.0

[[fluid]]
name = "air"
density = 1.0
viscosity = 0.05
sound_speed = 10.0

[initial]
fluid = "air"
velocity = [1.0, 0.0]

[[wall]]
name = "circle"
center = [4.0, 4.0]
radius = 0.5
"#,
        dx = 1.0 / n as f64
    );
    if levels {
        t += "\n[refinement]\nlevels = 2\n\n[[refinement.region]]\nlevel = 0\nlo = [1.4, 1.6]\nhi = [8.0, 6.4]\n";
    }
    t
}

/// The circle of [`circle_levels_text`] inside a fine region with a
/// coarser level around it, against the same circle in the uniformly fine
/// box (issue 20, acceptance 4): `Cd = F_x / (½ ρ U² D)` averaged over
/// 1 D/U to `t_end`, within 2 %. The impulsive start rings in the periodic
/// box (the pressure part swings by ±1 with the box's acoustic periods,
/// 0.8 and 1.6 D/U), so the window spans several periods.
pub fn circle_levels(n: usize, t_end: f64) -> Vec<Check> {
    let run = |levels: bool| {
        let text = circle_levels_text(n, levels, t_end);
        let (fx, fp, sim) = mean_force_x(&text, t_end, 1.0);
        (2.0 * fx, 2.0 * fp, sim.p.n_fluid())
    };
    let (cd_fine, cdp_fine, n_fine) = run(false);
    let (cd, cdp, n_lev) = run(true);
    vec![Check {
        case: format!(
            "circle Re 20 in a periodic box, {n} per D in a fine region, {} outside",
            n as f64 / 2.0
        ),
        quantity: "Cd, 1 D/U to the end".into(),
        measured: cd,
        expected: cd_fine,
        tolerance: 0.02,
        note: format!(
            "against the uniformly fine box; pressure part {cdp:.3} ({cdp_fine:.3}); {n_lev} particles against {n_fine}"
        ),
    }]
}

/// The mean x force on obstacle 0 of the case `text` (total and pressure
/// part) over the steps after `from`, run to `t_end`, and the run.
fn mean_force_x(text: &str, t_end: f64, from: f64) -> (f64, f64, crate::sim::Simulation<2>) {
    let (f, fp, sim) = mean_force(text, t_end, from, |_| {});
    (f[0], fp, sim)
}

/// The first obstacle's force (both components) and the x component of
/// its pressure part, time-averaged after `from`, and the run at its end;
/// `each` sees the run after every step of the window.
fn mean_force(
    text: &str,
    t_end: f64,
    from: f64,
    mut each: impl FnMut(&crate::sim::Simulation<2>),
) -> ([f64; 2], f64, crate::sim::Simulation<2>) {
    let mut sim = setup::<2>(text, "circle");
    let (mut fx, mut fy, mut fp, mut tw) = (0.0, 0.0, 0.0, 0.0);
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("circle case failed: {e}"));
        if sim.t > from {
            let (f, dt) = (sim.obstacle_force[0], sim.dt_last());
            fx += f.total()[0] * dt;
            fy += f.total()[1] * dt;
            fp += f.pressure[0] * dt;
            tw += dt;
            each(&sim);
        }
    }
    ([fx / tw, fy / tw], fp / tw, sim)
}

/// The drag coefficient of the half cylinder of a [`circle_channel_text`]
/// case and its pressure part, averaged over the last `t_avg` D/U, and the
/// run at its end.
fn channel_cd(text: &str, t_end: f64, t_avg: f64) -> (f64, f64, crate::sim::Simulation<2>) {
    // ×2: the half cylinder; over ½ ρ U² D = ½
    let (fx, fp, sim) = mean_force_x(text, t_end, t_end - t_avg);
    (4.0 * fx, 4.0 * fp, sim)
}

/// The channel of [`circle_channel`] (the reference channel, Re 20) with
/// `n` per D in a box from 3 D upstream to 5 D downstream of the centre
/// and 3 D out from the axis, `n/2` per D elsewhere, against the same
/// channel uniformly at `n` per D (issue 20, acceptance 4, in the
/// aerodynamics issue's channel): Cd over the last 8 of `t_end` D/U within
/// 2 %.
pub fn circle_channel_levels(n: usize, t_end: f64) -> Vec<Check> {
    let ch = Channel::reference();
    let text = circle_channel_text(20.0, n, ch, t_end);
    let box_text = format!(
        "\n[refinement]\nlevels = 2\n\n[[refinement.region]]\nlevel = 0\nlo = [{:?}, 0.0]\nhi = [{:?}, 3.0]\n",
        ch.upstream - 3.0,
        ch.upstream + 5.0
    );
    let (cd_fine, cdp_fine, fine) = channel_cd(&text, t_end, 8.0);
    let (cd, cdp, lev) = channel_cd(&(text + &box_text), t_end, 8.0);
    vec![Check {
        case: format!(
            "circle Re 20 in the channel, {n} per D near it, {} elsewhere",
            n as f64 / 2.0
        ),
        quantity: "Cd, the last 8 D/U".into(),
        measured: cd,
        expected: cd_fine,
        tolerance: 0.02,
        note: format!(
            "against the uniform {n} per D; pressure part {cdp:.3} ({cdp_fine:.3}); {} particles against {}",
            lev.p.n_fluid(),
            fine.p.n_fluid()
        ),
    }]
}

/// Schäfer & Turek (1996), benchmark 2D-1: steady flow past a cylinder of
/// diameter D = 0.1 centred at (0.2, 0.2) in a channel 2.2 long and 0.41
/// wide between no-slip walls (the cylinder 0.005 below the axis), the
/// parabolic inflow of peak 0.3 (mean Ū = 0.2), ν = 1e-3, ρ = 1: Re = Ū
/// D/ν = 20. Reference values (the benchmark's fine-grid finite elements,
/// John & Matthies 2001): `Cd = 2 F_x/(ρ Ū² D)` 5.5795, `Cl` 0.010619,
/// the pressure difference between the cylinder's front and back points
/// `Δp = p(0.15, 0.2) − p(0.25, 0.2)` 0.11752, the recirculation length
/// behind the cylinder `L_a` 0.0845 (Schäfer & Turek's range 0.0842–0.0852).
/// The confinement is part of the problem, so the reference carries no
/// blockage correction and no spread of unbounded-flow values.
pub const SCHAFER_TUREK_2D1: (f64, f64, f64, f64) = (5.5795, 0.010619, 0.11752, 0.0845);

/// The case file of [`schafer_turek`]: `n` particles per D, c = 10 U_max,
/// the fluid started at rest and the inflow raised over 1 s (5 D/Ū), no
/// wall repulsion (as in the circle channel).
pub fn schafer_turek_text(n: usize, t_end: f64) -> String {
    format!(
        r#"[case]
name = "schafer-turek-2d1"
dim = 2
end_time = {t_end:?}
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [2.2, 0.41]

[resolution]
dx = {dx:?}

[numerics]
background_pressure = 0.1
wall_repulsion_strength = 0.0

[[fluid]]
name = "air"
density = 1.0
viscosity = 0.001
sound_speed = 3.0

[initial]
fluid = "air"

[[wall]]
name = "circle"
center = [0.2, 0.2]
radius = 0.05

[[wall]]
name = "wall y-"
face = "y-"

[[wall]]
name = "wall y+"
face = "y+"

[[open]]
name = "inlet"
face = "x-"
kind = "inlet"
fluid = "air"
velocity = [0.3, 0.0]
profile = "parabolic"
ramp_time = 1.0

[[open]]
name = "outlet"
face = "x+"
kind = "outlet"
"#,
        dx = 0.1 / n as f64,
    )
}

/// The fluid's pressure at `x0`, a point on a wall: the constant term of
/// a quadratic least-squares fit `p ≈ a + b·d + d·C·d` (d = x − x0) over
/// the fluid particles within `r` of it, weighted by `(1 − |d|/r)²`. A
/// one-sided Shepard mean would carry the pressure gradient times the half
/// support's offset, and a linear fit the curvature of the pressure at a
/// stagnation point (−20 % in Δp at 10 per D).
fn wall_pressure(sim: &crate::sim::Simulation<2>, x0: [f64; 2], r: f64) -> f64 {
    let p = &sim.p;
    let mut a = [[0.0; 6]; 6];
    let mut b = [0.0; 6];
    for i in 0..p.n_owned {
        let d = [(p.x[i][0] - x0[0]) / r, (p.x[i][1] - x0[1]) / r];
        let q = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if !p.is_fluid(i) || q >= 1.0 {
            continue;
        }
        let w = (1.0 - q) * (1.0 - q);
        let f = [1.0, d[0], d[1], d[0] * d[0], d[0] * d[1], d[1] * d[1]];
        for j in 0..6 {
            for k in 0..6 {
                a[j][k] += w * f[j] * f[k];
            }
            b[j] += w * f[j] * (p.p[i] - sim.model.p_background);
        }
    }
    solve(a, b)[0]
}

/// Solves a small dense linear system by Gaussian elimination with
/// partial pivoting.
fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> [f64; N] {
    for c in 0..N {
        let piv = (c..N)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap_or(c);
        a.swap(c, piv);
        b.swap(c, piv);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            for k in c..N {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for c in (0..N).rev() {
        let s: f64 = (c + 1..N).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    x
}

/// [`SCHAFER_TUREK_2D1`] at `n` per D: Cd and Cl averaged over the last
/// `t_avg` of `t_end` (several periods of the channel's acoustic mode,
/// 4 L/c = 2.9 s), L_a at the end: Cd within `tol`, L_a within 10 %. Δp
/// (the mean over the same window, every 20 steps) is reported, not
/// checked: the point fit depends on its radius (20 per D: 0.0916 /
/// 0.0953 / 0.1014 over 0.75 / 1 / 1.5 supports, against 0.11752;
/// docs/verification.md).
pub fn schafer_turek(n: usize, t_end: f64, t_avg: f64, tol: f64) -> Vec<Check> {
    let (cd_ref, cl_ref, dp_ref, la_ref) = SCHAFER_TUREK_2D1;
    // Δp with fits over 0.75, 1 and 1.5 supports (the first two reported)
    let dp_now = |sim: &crate::sim::Simulation<2>, support: f64| -> [f64; 3] {
        [0.75, 1.0, 1.5].map(|f| {
            wall_pressure(sim, [0.15, 0.2], f * support)
                - wall_pressure(sim, [0.25, 0.2], f * support)
        })
    };
    let (mut dp_sum, mut dp_n) = ([0.0; 3], 0usize);
    let ([fx, fy], fp, sim) =
        mean_force(&schafer_turek_text(n, t_end), t_end, t_end - t_avg, |sim| {
            // the acoustic ringing moves a point's pressure by ~10 %
            if sim.step.is_multiple_of(20) {
                let d = dp_now(sim, sim.model.kernel.support);
                for k in 0..3 {
                    dp_sum[k] += d[k];
                }
                dp_n += 1;
            }
        });
    // 2 F / (ρ Ū² D), Ū = 0.2, D = 0.1
    let k = 2.0 / (0.2 * 0.2 * 0.1);
    let (cd, cl, cdp) = (k * fx, k * fy, k * fp);
    let dx = 0.1 / n as f64;
    let dp = dp_sum.map(|d| d / dp_n.max(1) as f64);
    let la = 0.1 * recirculation_length(&sim, [0.2, 0.2], 0.05, dx);
    let case = format!("Schäfer-Turek 2D-1 (Re 20, confined), {n} per D");
    vec![
        Check {
            case: case.clone(),
            quantity: format!("Cd, the last {t_avg} s"),
            measured: cd,
            expected: cd_ref,
            tolerance: tol,
            note: format!(
                "pressure part {cdp:.3}, viscous {:.3}; Cl {cl:.4} (reference {cl_ref}); Δp {:.4} (reference {dp_ref}; fits over 0.75 / 1.5 supports {:.4} / {:.4}, mean of {dp_n}); {} particles",
                cd - cdp,
                dp[1],
                dp[0],
                dp[2],
                sim.p.n_fluid()
            ),
        },
        Check {
            case,
            quantity: "recirculation length L_a".into(),
            measured: la,
            expected: la_ref,
            tolerance: 0.1,
            note: "reversed flow on y = 0.2 behind the cylinder, at the end".into(),
        },
    ]
}

/// The length of the reversed flow on the symmetry axis behind a body of
/// radius `r` at `center`, over the diameter: the fluid within one
/// spacing `dx` of the axis, binned by `dx` along it, and the first bin
/// behind the body whose mean streamwise velocity is positive again
/// (linear between bin centres).
fn recirculation_length(sim: &crate::sim::Simulation<2>, center: [f64; 2], r: f64, dx: f64) -> f64 {
    let p = &sim.p;
    let nb = (10.0 / dx) as usize;
    let (mut su, mut cnt) = (vec![0.0; nb], vec![0usize; nb]);
    for i in 0..p.n_owned {
        let (x, y) = (p.x[i][0] - center[0] - r, p.x[i][1] - center[1]);
        if p.is_fluid(i) && x > 0.0 && y.abs() < dx {
            let b = (x / dx) as usize;
            if b < nb {
                su[b] += p.v[i][0];
                cnt[b] += 1;
            }
        }
    }
    let u = |b: usize| su[b] / cnt[b].max(1) as f64;
    let mut prev = (0.0, u(0));
    for b in 1..nb {
        if cnt[b] == 0 {
            continue;
        }
        let xb = (b as f64 + 0.5) * dx;
        let ub = u(b);
        if prev.1 < 0.0 && ub >= 0.0 {
            return (prev.0 + (xb - prev.0) * (-prev.1) / (ub - prev.1)) / (2.0 * r);
        }
        prev = (xb, ub);
    }
    0.0
}
