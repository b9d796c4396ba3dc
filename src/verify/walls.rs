//! Wall verification cases (issue 3): channel flows with analytic profiles
//! and a hydrostatic column. Every case also asserts that no fluid particle
//! crossed a wall.
//!
//! * Poiseuille flow between two no-slip walls at y = 0 and H, driven by a
//!   body force g along x: `u(y) = g y (H − y) / (2ν)`;
//! * Couette flow, the wall at y = H sliding at U: `u(y) = U y / H`;
//! * hydrostatic column in a closed box under gravity: `p(y) = p_top +
//!   ρ g (H − y)`.
//!
//! All in nondimensional units: H = 1, ρ = 1, ν = 0.1, peak speed 1 (Re 10);
//! the channel is 10 dx long and periodic along x. The viscous time H²/ν
//! is 10; the flows are sampled at t = 7, when the slowest transient mode
//! has decayed to exp(−π² ν t / H²) ≈ 1e-3.

use super::Check;
use super::cases::setup;
use crate::sim::Simulation;

/// Text of a channel case: periodic along x, walls at y = 0 and y = 1.
fn channel_text(n: usize, body_force: f64, top_velocity: f64, end_time: f64) -> String {
    let dx = 1.0 / n as f64;
    format!(
        r#"[case]
name = "channel"
dim = 2
end_time = {end_time:?}
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [{lx:?}, 1.0]

[resolution]
dx = {dx:?}

[numerics]
velocity_scale = 1.0
body_force = [{body_force:?}, 0.0]

[[fluid]]
name = "water"
density = 1.0
viscosity = 0.1

[initial]
fluid = "water"

[[wall]]
name = "bottom"
face = "y-"

[[wall]]
name = "top"
face = "y+"
velocity = [{top_velocity:?}, 0.0]
"#,
        lx = 10.0 * dx,
    )
}

/// L2 norm over the fluid particles of u_x − u(y), relative to `peak`.
fn profile_error(sim: &Simulation<2>, exact: impl Fn(f64) -> f64, peak: f64) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for i in 0..sim.p.n_owned {
        if sim.p.is_fluid(i) {
            let e = sim.p.v[i][0] - exact(sim.p.x[i][1]);
            s += e * e;
            n += 1;
        }
    }
    (s / n.max(1) as f64).sqrt() / peak
}

fn crossings(case: &str, sim: &Simulation<2>) -> Check {
    Check {
        case: case.into(),
        quantity: "wall crossings".into(),
        measured: sim.wall_crossings as f64,
        expected: 0.0,
        tolerance: 0.0,
        note: format!("{} steps, {} fluid particles", sim.step, sim.p.n_fluid()),
    }
}

/// Runs a Poiseuille case text (g = 0.8, ν = 0.1, H = 1) to t = 7 and
/// checks its profile against g y (H − y) / (2ν) and its wall crossings.
fn poiseuille_checks(text: &str, case: String, note: &str, tol: f64) -> Vec<Check> {
    let (sim, err) = poiseuille_run(text, &case);
    vec![
        Check {
            case: case.clone(),
            quantity: "L2 error / peak".into(),
            measured: err,
            expected: 0.0,
            tolerance: tol,
            note: note.into(),
        },
        crossings(&case, &sim),
    ]
}

/// Runs a Poiseuille case text (g = 0.8, ν = 0.1, H = 1) to t = 7: the
/// simulation and its profile's L2 error relative to the peak.
fn poiseuille_run(text: &str, case: &str) -> (Simulation<2>, f64) {
    let (g, nu, h) = (0.8, 0.1, 1.0);
    let mut sim = setup::<2>(text, case);
    sim.run_until(7.0)
        .unwrap_or_else(|e| panic!("{case} failed: {e}"));
    let peak = g * h * h / (8.0 * nu);
    let err = profile_error(&sim, |y| g * y * (h - y) / (2.0 * nu), peak);
    (sim, err)
}

/// Poiseuille flow with `n` particles across the channel; the check is the
/// L2 error relative to the peak speed.
pub fn poiseuille(n: usize, tol: f64) -> Vec<Check> {
    poiseuille_checks(
        &channel_text(n, 0.8, 0.0, 7.0),
        format!("poiseuille 2D, {n} across"),
        "u = g y (H-y) / (2 nu), no-slip walls",
        tol,
    )
}

/// Poiseuille flow on half the channel: the wall at y = 0 and a symmetry
/// plane at y = H/2 (mirror particles), `n` particles across the full
/// channel; the same analytic profile and tolerance as [`poiseuille`].
pub fn poiseuille_half(n: usize, tol: f64) -> Vec<Check> {
    let text = channel_text(n, 0.8, 0.0, 7.0)
        .replace("hi = [", "hi_full = [")
        .replace(
            "[resolution]",
            &format!(
                "hi = [{:?}, 0.5]\nsymmetry = [\"y+\"]\n\n[resolution]",
                10.0 / n as f64
            ),
        );
    // drop the top wall and the placeholder key
    let text: String = text
        .split("[[wall]]\nname = \"top\"")
        .next()
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.starts_with("hi_full"))
        .map(|l| format!("{l}\n"))
        .collect();
    poiseuille_checks(
        &text,
        format!("poiseuille half + symmetry, {n}"),
        "symmetry plane at H/2",
        tol,
    )
}

/// Poiseuille flow across two resolution levels ([`crate::physics::levels`]):
/// the lower half of the channel at dx = H/`n`, the upper half at 2 dx, the
/// level boundary at y = H/2 along the flow (particles keep their level),
/// periodic along x over 24 dx. Checks the same profile and tolerance as
/// [`poiseuille`], zero wall crossings, and that no two particles come
/// closer than half the smaller one's spacing (no clumping at the level
/// boundary).
pub fn poiseuille_levels(n: usize, tol: f64) -> Vec<Check> {
    assert!(
        n.is_multiple_of(4),
        "H/2 must lie on the coarse lattice: n a multiple of 4"
    );
    let dx = 1.0 / n as f64;
    let lx = 24.0 * dx;
    let text = channel_text(n, 0.8, 0.0, 7.0).replace(
        &format!("hi = [{:?}, 1.0]", 10.0 * dx),
        &format!("hi = [{lx:?}, 1.0]"),
    ) + &format!(
        "\n[refinement]\nlevels = 2\n\n[[refinement.region]]\nlevel = 0\nlo = [0.0, 0.0]\nhi = [{lx:?}, 0.5]\n"
    );
    let case = format!("poiseuille across two levels, {n} across the fine half");
    let (sim, err) = poiseuille_run(&text, &case);
    let p = &sim.p;
    let fluid = p.n_fluid();
    let coarse = (0..p.n_owned)
        .filter(|&i| p.is_fluid(i) && p.level[i] == 1)
        .count();
    let closest = super::cases::closest_pair(&sim, dx, [lx, 0.0]);
    vec![
        Check {
            case: case.clone(),
            quantity: "L2 error / peak".into(),
            measured: err,
            expected: 0.0,
            tolerance: tol,
            note: format!(
                "u = g y (H-y) / (2 nu); {} fine, {coarse} coarse particles",
                fluid - coarse
            ),
        },
        Check {
            case: case.clone(),
            quantity: "closest pair / local dx".into(),
            measured: closest,
            expected: 1.0,
            tolerance: 0.5,
            note: "above 0.5: no clumps where the levels meet".into(),
        },
        crossings(&case, &sim),
    ]
}

/// Poiseuille flow between the faces of a box obstacle: the domain is
/// periodic along x and y, 1.4 H tall, and a box wall fills 1 ≤ y/H < 1.4
/// (its periodic image bounds the channel from below); the same profile
/// and tolerance as [`poiseuille`].
pub fn poiseuille_box(n: usize, tol: f64) -> Vec<Check> {
    // the channel case with its two face walls replaced by one box slab
    let lx = 10.0 / n as f64;
    let channel = channel_text(n, 0.8, 0.0, 7.0);
    let walls_at = channel.find("[[wall]]").unwrap_or(channel.len());
    let text = channel[..walls_at]
        .replace("hi = [", "hi_channel = [")
        .replace("[resolution]", "hi = [HI_X, 1.4]\n\n[resolution]");
    let text: String = text
        .lines()
        .filter(|l| !l.starts_with("hi_channel"))
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        .replace("HI_X", &format!("{lx:?}"))
        + &format!(
            "[[wall]]\nname = \"slab\"\nlo = [-1.0, 1.0]\nhi = [{:?}, 1.4]\n",
            lx + 1.0
        );
    poiseuille_checks(
        &text,
        format!("poiseuille between box walls, {n}"),
        "box obstacle 1 <= y < 1.4, periodic in y",
        tol,
    )
}

/// Couette flow with `n` particles across the channel; the top wall is at
/// rest until t = 0.5 and then slides at U (a velocity change); the check
/// is the L2 error relative to U at t = 7.
pub fn couette(n: usize, tol: f64) -> Vec<Check> {
    let u = 1.0;
    let text = channel_text(n, 0.0, 0.0, 7.0).replace(
        "velocity = [0.0, 0.0]\n",
        &format!("velocity = [0.0, 0.0]\nchange_time = 0.5\nchange_velocity = [{u:?}, 0.0]\n"),
    );
    assert!(text.contains("change_time"));
    let mut sim = setup::<2>(&text, "couette");
    sim.run_until(7.0)
        .unwrap_or_else(|e| panic!("couette failed: {e}"));
    let err = profile_error(&sim, |y| u * y, u);
    let case = format!("couette 2D, {n} across");
    vec![
        Check {
            case: case.clone(),
            quantity: "L2 error / U".into(),
            measured: err,
            expected: 0.0,
            tolerance: tol,
            note: "u = U y / H, top wall sliding from t = 0.5".into(),
        },
        crossings(&case, &sim),
    ]
}

/// Hydrostatic column: a closed box, `n` particles tall and n/2 wide,
/// filled with fluid under gravity g = 1, started from the hydrostatic
/// state and run for 20 acoustic transits. The pressure at the bottom
/// relative to the top, p(0) − p(H) from a least-squares line p(y) through
/// the fluid particles, is compared with ρ g H.
pub fn hydrostatic(n: usize, tol: f64) -> Vec<Check> {
    let dx = 1.0 / n as f64;
    let text = format!(
        r#"[case]
name = "hydrostatic"
dim = 2
end_time = 2.0
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [0.5, 1.0]

[resolution]
dx = {dx:?}

[numerics]
body_force = [0.0, -1.0]

[[fluid]]
name = "water"
density = 1.0
viscosity = 0.05

[initial]
fluid = "water"
hydrostatic = true

[[wall]]
face = "x-"
[[wall]]
face = "x+"
[[wall]]
face = "y-"
[[wall]]
face = "y+"
"#
    );
    let mut sim = setup::<2>(&text, "hydrostatic");
    sim.run_until(2.0)
        .unwrap_or_else(|e| panic!("hydrostatic column failed: {e}"));
    let (mut sy, mut sp, mut syy, mut syp, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..sim.p.n_owned {
        if sim.p.is_fluid(i) {
            let (y, p) = (sim.p.x[i][1], sim.p.p[i]);
            sy += y;
            sp += p;
            syy += y * y;
            syp += y * p;
            m += 1.0;
        }
    }
    let slope = (m * syp - sy * sp) / (m * syy - sy * sy);
    let case = format!("hydrostatic column 2D, {n} tall");
    vec![
        Check {
            case: case.clone(),
            quantity: "p(bottom) - p(top)".into(),
            measured: -slope,
            expected: 1.0,
            tolerance: tol,
            note: format!("rho g H = 1; max speed {:.2e}", sim.diagnostics().max_speed),
        },
        crossings(&case, &sim),
    ]
}

/// Static drop (density ratio `ratio`, `ppd` particles per diameter) on a
/// quarter of the periodic 2D box: symmetry planes at x = 0 and y = 0
/// through the drop's centre and at x, y = 0.9 (half-way to the periodic
/// neighbour drop), equivalent to the full box. The Laplace jump σ/R, time-averaged over the second half
/// of the run, must match as on the full box: the mirror copies carry the
/// normals and the curvature across the planes.
pub fn static_drop_quarter(ppd: f64, ratio: f64, tol: f64) -> Vec<Check> {
    let t_end = 2.0;
    let text =
        super::cases::drop_case_text("static drop quarter", 2, ppd, ratio, 1.8, 0.1, t_end, None)
            .replace(
                "lo = [0.0, 0.0]",
                "lo = [0.0, 0.0]\nsymmetry = [\"x-\", \"x+\", \"y-\", \"y+\"]",
            )
            .replace("hi = [1.8, 1.8]", "hi = [0.9, 0.9]")
            .replace("center = [0.9, 0.9]", "center = [0.0, 0.0]");
    let mut sim = setup::<2>(&text, "static drop quarter");
    let (r, h) = (0.5, sim.model.kernel.h);
    let jump = |sim: &Simulation<2>| super::cases::pressure_jump(sim, &[0.0, 0.0], r, 3.0 * h);
    let (mut sum, mut tw) = (0.0, 0.0);
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("static drop (quarter) failed: {e}"));
        if sim.t > 0.5 * t_end {
            sum += jump(&sim) * sim.dt;
            tw += sim.dt;
        }
    }
    vec![Check {
        case: format!("static drop quarter ppd {ppd} ratio {ratio}"),
        quantity: "pressure jump".into(),
        measured: sum / tw,
        expected: 1.0 / r,
        tolerance: tol,
        note: format!(
            "four symmetry planes; {} particles, {} steps",
            sim.p.n_owned, sim.step
        ),
    }]
}

/// Text of the open channel: air (the paper's Table 1) entering at `u` =
/// 22.5 m/s through the inlet at x = 0 into a square channel of height H =
/// 8.3 d0 (d0 = 57 µm) and length `len` H with walls sliding at `u`, out
/// through an outlet at x = len H at the background pressure; started from
/// rest (a sudden load), `n` particles across, `flows` flow-through times.
pub fn open_channel_text(dim: usize, n: usize, len: f64, flows: f64) -> String {
    let u = 22.5;
    let h = 8.3 * 57e-6;
    let l = len * h;
    let t_end = flows * l / u;
    let (lo, hi, vel, walls) = if dim == 2 {
        (
            "[0.0, 0.0]".to_string(),
            format!("[{l:?}, {h:?}]"),
            format!("[{u:?}, 0.0]"),
            vec!["y-", "y+"],
        )
    } else {
        (
            "[0.0, 0.0, 0.0]".to_string(),
            format!("[{l:?}, {h:?}, {h:?}]"),
            format!("[{u:?}, 0.0, 0.0]"),
            vec!["y-", "y+", "z-", "z+"],
        )
    };
    let mut text = format!(
        r#"[case]
name = "open channel"
dim = {dim}
end_time = {t_end:?}
frame_interval = 0.0

[domain]
lo = {lo}
hi = {hi}

[resolution]
dx = {dx:?}

[[fluid]]
name = "air"
density = 9.95
viscosity = 3.4e-5

[initial]
fluid = "air"

[[open]]
name = "inlet"
face = "x-"
kind = "inlet"
velocity = {vel}

[[open]]
name = "outlet"
face = "x+"
kind = "outlet"
"#,
        dx = h / n as f64,
    );
    for w in walls {
        text += &format!("\n[[wall]]\nface = \"{w}\"\nvelocity = {vel}\n");
    }
    text
}

/// Plane Poiseuille flow fed by a parabolic inlet (`profile =
/// "parabolic"`): a channel H = 1 wide and 2 long between fixed no-slip
/// walls, the inflow `u = 4 U s (1 − s)` with U = 1 raised over 0.5, an
/// outlet at the background pressure, ν = 0.1 (Re_H = 6.7 on the mean
/// speed), c = 10 U, `n` across, to t = 4 (four flow-throughs at the
/// mean, 0.4 viscous times H²/ν: the profile is the inlet's, so nothing
/// has to diffuse across). Checks over the fluid in 0.5 < x < 1.5: the
/// streamwise velocity against the inflow's profile (L2 over the peak,
/// `tol`), the mean pressure gradient against −8 μ U / H² (a straight-
/// line fit of the pressure against x; 5 %), and the mass flux out
/// against in over the last 1.5 (1 %).
pub fn parabolic_inlet(n: usize, tol: f64) -> Vec<Check> {
    let t_end = 4.0;
    let (u, nu, h) = (1.0, 0.1, 1.0);
    let text = format!(
        r#"[case]
name = "parabolic-inlet"
dim = 2
end_time = {t_end:?}
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [2.0, {h:?}]

[resolution]
dx = {dx:?}

[numerics]
background_pressure = 1.0

[[fluid]]
name = "oil"
density = 1.0
viscosity = {nu:?}
sound_speed = 10.0

[initial]
fluid = "oil"

[[wall]]
face = "y-"

[[wall]]
face = "y+"

[[open]]
name = "inlet"
face = "x-"
kind = "inlet"
velocity = [{u:?}, 0.0]
profile = "parabolic"
ramp_time = 0.5

[[open]]
name = "outlet"
face = "x+"
kind = "outlet"
"#,
        dx = h / n as f64,
    );
    let case = format!("parabolic inlet 2D, {n} across");
    let mut sim = setup::<2>(&text, &case);
    let t_flux = t_end - 1.5;
    let (mut m_in0, mut m_out0) = (None, None);
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("{case} failed: {e}"));
        if sim.t >= t_flux && m_in0.is_none() {
            let s = sim.open.global_stats();
            (m_in0, m_out0) = (Some(s.mass_in), Some(s.mass_out));
        }
    }
    let s = sim.open.global_stats();
    let flux_ratio = (s.mass_out - m_out0.unwrap_or(0.0)) / (s.mass_in - m_in0.unwrap_or(0.0));
    let p = &sim.p;
    let (mut se, mut ne) = (0.0, 0usize);
    let (mut sx, mut sp, mut sxx, mut sxp) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..p.n_owned {
        let [x, y] = p.x[i];
        if !p.is_fluid(i) || !(0.5..1.5).contains(&x) {
            continue;
        }
        let s = y / h;
        let e = p.v[i][0] - 4.0 * u * s * (1.0 - s);
        se += e * e;
        ne += 1;
        let pr = p.p[i];
        (sx, sp, sxx, sxp) = (sx + x, sp + pr, sxx + x * x, sxp + x * pr);
    }
    let nf = ne.max(1) as f64;
    let slope = (sxp - sx * sp / nf) / (sxx - sx * sx / nf);
    vec![
        Check {
            case: case.clone(),
            quantity: "L2 error / peak, 0.5 < x < 1.5".into(),
            measured: (se / nf).sqrt() / u,
            expected: 0.0,
            tolerance: tol,
            note: "u = 4 U s (1 - s), the inflow's profile".into(),
        },
        Check {
            case: case.clone(),
            quantity: "dp/dx".into(),
            measured: slope,
            expected: -8.0 * nu * u / (h * h),
            tolerance: 0.05,
            note: "-8 mu U / H^2 (rho = 1); a line fitted to the fluid's pressure".into(),
        },
        Check {
            case,
            quantity: "mass out / mass in, the last 1.5".into(),
            measured: flux_ratio,
            expected: 1.0,
            tolerance: 0.01,
            note: format!(
                "{} fluid particles; {} inlet backflow events",
                sim.p.n_fluid(),
                s.inlet_backflow
            ),
        },
    ]
}

/// Open channel (see [`open_channel_text`]): over the second half of the
/// run, mass flux out against in (1 %), the fluid particle count (its mean
/// over the second half against the initial count, 1 %; the instantaneous
/// count steps by up to one layer of particles as layers cross in and out
/// a few steps apart, so the range and the spread of the flow-through
/// means are reported in the note), the gauge pressure of the fluid within 2 dx of the outlet against
/// the imposed 0 (1 % of ρu²), the mean velocity in the core (|y − H/2|,
/// |z − H/2| < H/4) against the inflow (1 %); and zero wall crossings.
pub fn open_channel(dim: usize, n: usize, len: f64, flows: f64) -> Vec<Check> {
    match dim {
        2 => open_channel_d::<2>(n, len, flows),
        _ => open_channel_d::<3>(n, len, flows),
    }
}

fn open_channel_d<const D: usize>(n: usize, len: f64, flows: f64) -> Vec<Check> {
    let (u, rho) = (22.5, 9.95);
    let h = 8.3 * 57e-6;
    let l = len * h;
    let t_end = flows * l / u;
    let text = open_channel_text(D, n, len, flows);
    let mut sim = setup::<D>(&text, "open channel");
    let dx = h / n as f64;
    let p_out = sim.model.p_background;
    let n0 = sim.p.n_fluid();
    // time-weighted averages over the second half, every step (sampling at
    // fixed times would alias with the layers crossing the faces)
    let t_half = 0.5 * t_end;
    sim.run_until(t_half)
        .unwrap_or_else(|e| panic!("open channel failed: {e}"));
    let (m_in0, m_out0) = (sim.open.stats.mass_in, sim.open.stats.mass_out);
    let (mut cmin, mut cmax) = (usize::MAX, 0usize);
    let (mut csum, mut pw, mut uw, mut tw) = (0.0, 0.0, 0.0, 0.0);
    // mean fluid count in each flow-through time of the second half
    let t_flow = l / u;
    let mut flow_means: Vec<(f64, f64)> = Vec::new();
    while sim.t < t_end * (1.0 - 1e-12) {
        sim.step(Some(t_end))
            .unwrap_or_else(|e| panic!("open channel failed: {e}"));
        let dt = sim.dt_last();
        let c = sim.p.n_fluid();
        cmin = cmin.min(c);
        cmax = cmax.max(c);
        csum += c as f64 * dt;
        tw += dt;
        let f = (((sim.t - t_half) / t_flow) as usize).min(flows as usize / 2 - 1);
        if flow_means.len() <= f {
            flow_means.push((0.0, 0.0));
        }
        flow_means[f].0 += c as f64 * dt;
        flow_means[f].1 += dt;
        let (mut sp, mut np_, mut su, mut nu) = (0.0, 0.0f64, 0.0, 0.0f64);
        for i in 0..sim.p.n_owned {
            if !sim.p.is_fluid(i) {
                continue;
            }
            let x = sim.p.x[i];
            if x[0] > l - 2.0 * dx {
                sp += sim.p.p[i] - p_out;
                np_ += 1.0;
            }
            if (1..D).all(|k| (x[k] - 0.5 * h).abs() < 0.25 * h) {
                su += sim.p.v[i][0];
                nu += 1.0;
            }
        }
        pw += sp / np_.max(1.0) * dt;
        uw += su / nu.max(1.0) * dt;
    }
    let flow_means: Vec<f64> = flow_means.iter().map(|(a, b)| a / b).collect();
    let ns = tw;
    let st = &sim.open.stats;
    let (din, dout) = (st.mass_in - m_in0, st.mass_out - m_out0);
    let cmean = csum / ns;
    let case = format!("open channel {D}D, {n} across, {flows} flow-throughs");
    let note = format!(
        "{} created, {} removed, {} inlet backflow, {} steps",
        st.created, st.removed, st.inlet_backflow, sim.step
    );
    vec![
        Check {
            case: case.clone(),
            quantity: "mass out / mass in".into(),
            measured: dout / din,
            expected: 1.0,
            tolerance: 0.01,
            note: format!("second half; {note}"),
        },
        Check {
            case: case.clone(),
            quantity: "mean fluid count".into(),
            measured: cmean,
            expected: n0 as f64,
            tolerance: 0.01,
            note: format!(
                "second half; flow-through means {:.1} … {:.1}; instantaneous {cmin} … {cmax}",
                flow_means.iter().copied().fold(f64::INFINITY, f64::min),
                flow_means.iter().copied().fold(0.0, f64::max)
            ),
        },
        Check {
            case: case.clone(),
            quantity: "outlet p / rho u^2".into(),
            measured: pw / ns / (rho * u * u),
            expected: 0.0,
            tolerance: 0.01,
            note: "gauge pressure within 2 dx of the outlet".into(),
        },
        Check {
            case: case.clone(),
            quantity: "core velocity".into(),
            measured: uw / ns,
            expected: u,
            tolerance: 0.01,
            note: "|y - H/2| < H/4".into(),
        },
        crossings_d(&case, &sim),
    ]
}

fn crossings_d<const D: usize>(case: &str, sim: &Simulation<D>) -> Check {
    Check {
        case: case.into(),
        quantity: "wall crossings".into(),
        measured: sim.wall_crossings as f64,
        expected: 0.0,
        tolerance: 0.0,
        note: format!("{} steps, {} fluid particles", sim.step, sim.p.n_fluid()),
    }
}

/// A vortex carried out through the outlet: the open channel of
/// [`open_channel_text`] (2D, `n` across, 2 H long, air at U = 22.5 m/s,
/// walls sliding at U so the stream is uniform) with a Gaussian (Taylor)
/// vortex `u_θ = strength U (r/R) exp((1 − r²/R²)/2)`, R = 0.2 H, centred
/// at x = H. At `strength` > 1 the flow on one side of the vortex runs
/// backwards, so the outlet sees inflow while the vortex passes. The run
/// ends when the vortex centre, carried at U, is 3 R past the outlet
/// (and past the buffer zone). Checks: the perturbation kinetic energy
/// `½ Σ m |v − U e_x|²` of the fluid left in the domain against its
/// initial value (an outlet that reflects or feeds back keeps it high),
/// and the fluid count against its initial value (1 %).
pub fn vortex_through_outlet(n: usize, strength: f64, tol: f64) -> Vec<Check> {
    let u = 22.5;
    let h = 8.3 * 57e-6;
    let r = 0.2 * h;
    let (xc, yc) = (h, 0.5 * h);
    let t_end = (2.0 * h - xc + 3.0 * r) / u;
    let flows = t_end * u / (2.0 * h);
    // the sound speed from the fastest flow, the stream plus the swirl
    let text = open_channel_text(2, n, 2.0, flows).replace(
        "[[fluid]]",
        &format!(
            "[numerics]\nvelocity_scale = {:?}\n\n[[fluid]]",
            (1.0 + strength) * u
        ),
    );
    let mut sim = setup::<2>(&text, "vortex through outlet");
    let vortex = |x: &[f64; 2]| {
        let (dx, dy) = (x[0] - xc, x[1] - yc);
        let s = (dx * dx + dy * dy) / (r * r);
        let f = strength * u / r * (0.5 * (1.0 - s)).exp();
        [u - f * dy, f * dx]
    };
    for i in 0..sim.p.n_owned {
        if sim.p.is_fluid(i) {
            sim.p.v[i] = vortex(&sim.p.x[i]);
        }
    }
    let energy = |sim: &Simulation<2>| {
        (0..sim.p.n_owned)
            .filter(|&i| sim.p.is_fluid(i))
            .map(|i| {
                let v = sim.p.v[i];
                0.5 * sim.p.m[i] * ((v[0] - u).powi(2) + v[1] * v[1])
            })
            .sum::<f64>()
    };
    let (e0, n0) = (energy(&sim), sim.p.n_fluid());
    let run = sim.run_until(t_end);
    let case = format!("vortex through outlet 2D, {n} across, strength {strength}");
    if let Err(e) = run {
        panic!("{case}: the run stopped: {e}");
    }
    let st = &sim.open.stats;
    vec![
        Check {
            case: case.clone(),
            quantity: "perturbation energy left".into(),
            measured: energy(&sim) / e0,
            expected: 0.0,
            tolerance: tol,
            note: format!(
                "of the initial; {} steps, {} created, {} removed",
                sim.step, st.created, st.removed
            ),
        },
        Check {
            case: case.clone(),
            quantity: "fluid count".into(),
            measured: sim.p.n_fluid() as f64,
            expected: n0 as f64,
            tolerance: 0.01,
            note: "at the end".into(),
        },
        crossings(&case, &sim),
    ]
}

/// A fuel drop (Table 1: 825 kg/m³, σ = 0.028 N/m, 8 particles across)
/// carried by the 2D open channel's plug flow through the outlet: every
/// fuel particle must leave as fuel (removed and counted per fluid), none
/// may turn into air, and air and fuel counts must balance exactly.
pub fn drop_through_outlet() -> Vec<Check> {
    let h = 8.3 * 57e-6;
    let n = 20;
    let dx = h / n as f64;
    let r = 4.0 * dx;
    let u = 22.5;
    // from its centre at 1.5 H the drop's rear must pass the buffer's end
    let t_end = (0.5 * h + r + 6.0 * dx) / u * 1.2;
    let text = open_channel_text(2, n, 2.0, 1.0)
        .replace("[initial]\nfluid = \"air\"", &format!(
            "[initial]\nfluid = \"air\"\nvelocity = [{u:?}, 0.0]\n\n[[region]]\nfluid = \"fuel\"\nshape = \"sphere\"\ncenter = [{:?}, {:?}]\nradius = {r:?}\n\n[surface_tension]\n\"air-fuel\" = 0.028",
            1.5 * h,
            0.5 * h
        ))
        .replace(
            "[initial]",
            "[[fluid]]\nname = \"fuel\"\ndensity = 825.0\nviscosity = 2.93e-3\n\n[initial]",
        );
    let mut sim = setup::<2>(&text, "drop through outlet");
    let count = |sim: &Simulation<2>, ph: u8| {
        (0..sim.p.n_owned)
            .filter(|&i| sim.p.phase[i] == ph && !crate::particles::is_wall(sim.p.kind[i]))
            .count()
    };
    let fuel0 = (0..sim.p.n_owned)
        .filter(|&i| sim.p.is_fluid(i) && sim.p.phase[i] == 1)
        .count();
    let air_in_domain0 = count(&sim, 0);
    sim.run_until(t_end)
        .unwrap_or_else(|e| panic!("drop through the outlet failed: {e}"));
    let st = &sim.open.stats;
    let fuel_left = count(&sim, 1);
    let air_now = count(&sim, 0);
    let case = "drop through outlet 2D".to_string();
    vec![
        Check {
            case: case.clone(),
            quantity: "fuel removed / fuel".into(),
            measured: st.removed_per_fluid[1] as f64 / fuel0 as f64,
            expected: 1.0,
            tolerance: 0.0,
            note: format!("{fuel0} fuel particles, {fuel_left} left"),
        },
        Check {
            case: case.clone(),
            quantity: "air balance".into(),
            measured: (air_now as i64 + st.removed_per_fluid[0] as i64
                - st.created as i64
                - air_in_domain0 as i64) as f64,
            expected: 0.0,
            tolerance: 0.0,
            note: "air now + air removed - created - air at start (buffers included)".into(),
        },
        crossings(&case, &sim),
    ]
}

/// Text of the sessile drop: a half disc of liquid (R = 0.5, σ = 1, ρ = 1,
/// density ratio 1) on the wall y = 0 of a box periodic along x, with the
/// static contact angle `theta` (degrees, inside the liquid).
pub fn sessile_drop_text(ppd: f64, theta: f64, end_time: f64) -> String {
    format!(
        r#"[case]
name = "sessile drop"
dim = 2
end_time = {end_time:?}
frame_interval = 0.0

[domain]
lo = [0.0, 0.0]
hi = [2.4, 1.2]

[resolution]
particles_per_diameter = {ppd:?}

[[fluid]]
name = "gas"
density = 1.0
viscosity = 0.1

[[fluid]]
name = "liquid"
density = 1.0
viscosity = 0.1

[surface_tension]
"gas-liquid" = 1.0

[initial]
fluid = "gas"

[[region]]
fluid = "liquid"
shape = "sphere"
center = [1.2, 0.0]
radius = 0.5

[[wall]]
name = "floor"
face = "y-"
contact_angle = {{ "liquid-gas" = {theta:?} }}

[[wall]]
name = "lid"
face = "y+"
"#
    )
}

/// Sessile drop with a prescribed static contact angle: after relaxing for
/// `end_time`, a circle is fitted through the interface more than one
/// kernel support above the wall ([`contact_angle_fit`]); the angle follows from the circle's centre height y_c
/// and radius R as θ = acos(−y_c / R). Compared with the prescribed angle
/// with an absolute tolerance `tol_deg` (the check's `expected` is θ in
/// degrees, its tolerance relative).
pub fn sessile_drop(ppd: f64, theta: f64, end_time: f64, tol_deg: f64) -> Vec<Check> {
    let mut sim = setup::<2>(&sessile_drop_text(ppd, theta, end_time), "sessile drop");
    sim.run_until(end_time)
        .unwrap_or_else(|e| panic!("sessile drop failed: {e}"));
    let (measured, radius) = contact_angle_fit(&sim, 1, 0);
    let vmax = sim.diagnostics().max_speed;
    let case = format!("sessile drop 2D ppd {ppd}, {theta} deg");
    vec![
        Check {
            case: case.clone(),
            quantity: "contact angle [deg]".into(),
            measured,
            expected: theta,
            tolerance: tol_deg / theta,
            note: format!(
                "cap radius {radius:.3}; |v|max {vmax:.2e}; {} steps",
                sim.step
            ),
        },
        crossings(&case, &sim),
    ]
}

/// Fits a circle (Kåsa) through the a|b interface and returns the contact
/// angle in degrees inside fluid a, and the circle's radius. The interface
/// points are the particles of both fluids within half a support of the
/// interface and more than one support above the wall y = 0, each moved
/// along its normal by its distance to the interface (estimated from the
/// smoothed colour). Checked on the mirror-symmetric half drop (a symmetry
/// plane instead of the wall): 90° within a fraction of a degree.
pub fn contact_angle_fit(sim: &Simulation<2>, a: u8, b: u8) -> (f64, f64) {
    let ymin = sim.model.kernel.support;
    let pts: Vec<[f64; 2]> = super::geometry::interface_points(sim, a, b, |_| true)
        .into_iter()
        .filter(|x| x[1] >= ymin)
        .collect();
    let (_, cy, r) = super::geometry::fit_circle(&pts);
    let c = (-cy / r).clamp(-1.0, 1.0);
    (c.acos().to_degrees(), r)
}
