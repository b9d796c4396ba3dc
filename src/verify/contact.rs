//! Three-fluid verification cases (issue 5): the liquid lens against its
//! Neumann angles, and the engulfing of water by fuel in air.
//!
//! All in nondimensional units, equal densities ρ = 1 and viscosities
//! μ = 0.1 unless stated, diameter-1 drops, periodic boxes (no walls).
//!
//! * **Lens.** A disc (sphere) of fluid `lens` of diameter 1 centred on the
//!   flat interface between `top` (above) and `bottom` (below). At rest the
//!   top|bottom interface is flat (equal pressures far away), the lens is
//!   bounded by two circular arcs and the three interfaces meet at the
//!   Neumann angles. Measured: a circle fitted through each arc and a line
//!   through the flat interface ([`super::geometry`]); the angle φ between
//!   an arc and the line at the triple point follows from the circle alone,
//!   `cos φ_top = (y_0 − y_c)/R`, and θ_lens = φ_top + φ_bottom,
//!   θ_top = π − φ_top, θ_bottom = π − φ_bottom. The disc starts with
//!   φ = 90°, so the angles must move to be right.
//! * **Engulfing.** A water drop touching a fuel drop in air, the paper's
//!   tensions (air–fuel 0.028, air–water 0.07, fuel–water 0.0263, scaled
//!   by 1/0.07): no Neumann triangle, the fuel must spread over the water.
//!   Measured: the water–air contact, the number of water particles with an
//!   air particle closer than 1.5 dx, times dx^(D−1) (length in 2D, area
//!   in 3D), relative to its initial value.

use super::Check;
use super::cases::{setup, vec_str};
use super::geometry::{fit_circle, interface_points, mean};
use crate::physics::neumann::neumann_angles;
use crate::sim::Simulation;

/// A point of a `dim`-dimensional case as TOML (the first `dim` entries).
fn point(dim: usize, p: [f64; 3]) -> String {
    let v: Vec<String> = p[..dim].iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", v.join(", "))
}

/// The `[case]`, `[domain]` (periodic box from the origin to `hi`),
/// `[resolution]` and, when `numerics` is not empty, `[numerics]` tables.
fn periodic_header(
    name: &str,
    dim: usize,
    hi: [f64; 3],
    dx: f64,
    end_time: f64,
    numerics: &str,
) -> String {
    let numerics = if numerics.is_empty() {
        String::new()
    } else {
        format!("\n[numerics]\n{numerics}\n")
    };
    format!(
        r#"[case]
name = "{name}"
dim = {dim}
end_time = {end_time:?}
frame_interval = 0.0

[domain]
lo = {lo}
hi = {hi}
periodic = {periodic}

[resolution]
dx = {dx:?}
{numerics}"#,
        lo = vec_str(0.0, dim),
        hi = point(dim, hi),
        periodic = point_bool(dim),
    )
}

fn point_bool(dim: usize) -> String {
    format!("[{}]", vec!["true"; dim].join(", "))
}

/// Case text of the lens: box `3 × 2 (× 3)` periodic, `n` particles per
/// lens diameter, tensions lens–top `s12`, lens–bottom `s13`, top–bottom
/// `s23`.
pub fn lens_text(dim: usize, n: f64, s: [f64; 3], end_time: f64, correction: bool) -> String {
    let (lx, ly) = (3.0, 2.0);
    let header = periodic_header(
        "lens",
        dim,
        [lx, ly, lx],
        1.0 / n,
        end_time,
        &format!("contact_line = {correction}"),
    );
    format!(
        r#"{header}
[[fluid]]
name = "top"
density = 1.0
viscosity = 0.1

[[fluid]]
name = "lens"
density = 1.0
viscosity = 0.1

[[fluid]]
name = "bottom"
density = 1.0
viscosity = 0.1

[surface_tension]
"lens-top" = {s12:?}
"lens-bottom" = {s13:?}
"top-bottom" = {s23:?}

[initial]
fluid = "top"

[[region]]
fluid = "bottom"
shape = "box"
lo = {blo}
hi = {bhi}

[[region]]
fluid = "lens"
shape = "sphere"
center = {center}
radius = 0.5
"#,
        blo = vec_str(-1.0, dim),
        bhi = point(dim, [lx + 1.0, 0.5 * ly, lx + 1.0]),
        center = point(dim, [0.5 * lx, 0.5 * ly, 0.5 * lx]),
        s12 = s[0],
        s13 = s[1],
        s23 = s[2],
    )
}

/// The three angles (degrees) inside lens, top and bottom of a relaxed
/// lens simulation; fluids 0 top, 1 lens, 2 bottom.
pub fn lens_angles<const D: usize>(sim: &Simulation<D>) -> [f64; 3] {
    let support = sim.model.kernel.support;
    let y0_guess = 1.0;
    let xc = 1.5;
    // the flat interface, far from the lens (more than 1.2 from its axis)
    let flat = interface_points(sim, 0, 2, |x: &[f64; D]| {
        let r = radial(x, xc);
        r > 1.2 && (x[1] - y0_guess).abs() < 0.5
    });
    let y0 = mean(flat.iter().map(|p| p[1]));
    // the arcs, more than half a support from the flat interface's level
    let upper = interface_points(sim, 1, 0, |x: &[f64; D]| {
        x[1] > y0 + 0.5 * support && (x[1] - y0_guess).abs() < 0.9
    });
    let lower = interface_points(sim, 1, 2, |x: &[f64; D]| {
        x[1] < y0 - 0.5 * support && (x[1] - y0_guess).abs() < 0.9
    });
    // in 3D the arcs are spherical caps: fit in the (radial, y) plane
    let to_plane = |v: &Vec<[f64; D]>| -> Vec<[f64; 2]> {
        v.iter()
            .flat_map(|x| {
                let r = radial(x, xc);
                [[r, x[1]], [-r, x[1]]]
            })
            .collect()
    };
    let (_, yu, ru) = fit_circle(&to_plane(&upper));
    let (_, yl, rl) = fit_circle(&to_plane(&lower));
    let phi_u = ((y0 - yu) / ru).clamp(-1.0, 1.0).acos();
    let phi_l = ((yl - y0) / rl).clamp(-1.0, 1.0).acos();
    let pi = std::f64::consts::PI;
    [
        (phi_u + phi_l).to_degrees(),
        (pi - phi_u).to_degrees(),
        (pi - phi_l).to_degrees(),
    ]
}

/// Distance from the lens axis (the line x = z = xc, along y).
fn radial<const D: usize>(x: &[f64; D], xc: f64) -> f64 {
    let mut r2 = (x[0] - xc) * (x[0] - xc);
    if D == 3 {
        r2 += (x[2] - xc) * (x[2] - xc);
    }
    r2.sqrt()
}

/// Runs the lens and checks its three angles against the Neumann angles
/// within `tol` (relative); `correction` false runs it without the
/// contact-line normal correction (for comparison).
pub fn lens(
    dim: usize,
    n: f64,
    s: [f64; 3],
    end_time: f64,
    tol: f64,
    correction: bool,
) -> Vec<Check> {
    match dim {
        2 => lens_d::<2>(n, s, end_time, tol, correction),
        _ => lens_d::<3>(n, s, end_time, tol, correction),
    }
}

fn lens_d<const D: usize>(
    n: f64,
    s: [f64; 3],
    end_time: f64,
    tol: f64,
    correction: bool,
) -> Vec<Check> {
    let mut sim = setup::<D>(&lens_text(D, n, s, end_time, correction), "lens");
    sim.run_until(end_time)
        .unwrap_or_else(|e| panic!("lens failed: {e}"));
    let measured = lens_angles(&sim);
    // Neumann angles inside lens (1), top (2), bottom (3)
    let want = neumann_angles(s[0], s[1], s[2]).theta.map(f64::to_degrees);
    let vmax = sim.diagnostics().max_speed;
    let case = format!(
        "lens {D}D, {n} per diameter, sigma {s:?}{}",
        if correction { "" } else { ", no correction" }
    );
    ["lens", "top", "bottom"]
        .iter()
        .enumerate()
        .map(|(k, name)| Check {
            case: case.clone(),
            quantity: format!("angle inside {name} [deg]"),
            measured: measured[k],
            expected: want[k],
            tolerance: tol,
            note: format!("|v|max {vmax:.2e}; {} steps", sim.step),
        })
        .collect()
}

/// The tension table (the paper's air–fuel 0.028, air–water 0.07,
/// fuel–water 0.0263, times `scale`), air as the initial fluid, and a fuel
/// drop of radius 0.5 at `cf` holding (or touching) a water drop of radius
/// `rw` at `cw`.
fn fuel_water_in_air(scale: f64, cf: &str, cw: &str, rw: f64) -> String {
    format!(
        r#"[surface_tension]
"air-fuel" = {saf:?}
"air-water" = {saw:?}
"fuel-water" = {sfw:?}

[initial]
fluid = "air"

[[region]]
fluid = "fuel"
shape = "sphere"
center = {cf}
radius = 0.5

[[region]]
fluid = "water"
shape = "sphere"
center = {cw}
radius = {rw:?}
"#,
        saf = 0.028 * scale,
        saw = 0.07 * scale,
        sfw = 0.0263 * scale,
    )
}

/// Case text of the engulfing test: a water drop (diameter `dw`) touching
/// a fuel drop (diameter 1) along x, in air, periodic box 3 × 2 (× 2).
pub fn engulf_text(dim: usize, n: f64, dw: f64, end_time: f64, correction: bool) -> String {
    let (lx, ly) = (3.0, 2.0);
    // centres 1.1 and 1.1 + (1 + dw)/2 − dx: the drops touch
    let (xf, xw) = (1.1, 1.1 + 0.5 * (1.0 + dw) - 1.0 / n);
    let c = |x: f64| point(dim, [x, 0.5 * ly, 0.5 * ly]);
    let s = 1.0 / 0.07;
    let header = periodic_header(
        "engulf",
        dim,
        [lx, ly, ly],
        1.0 / n,
        end_time,
        &format!("contact_line = {correction}"),
    );
    format!(
        r#"{header}
[[fluid]]
name = "air"
density = 1.0
viscosity = 0.1

[[fluid]]
name = "fuel"
density = 1.0
viscosity = 0.1

[[fluid]]
name = "water"
density = 1.0
viscosity = 0.1

{drops}"#,
        drops = fuel_water_in_air(s, &c(xf), &c(xw), 0.5 * dw),
    )
}

/// Number of particles of fluid `a` with a particle of fluid `b` closer
/// than `r` (from the neighbour list, halo copies included).
pub fn contact_count<const D: usize>(sim: &Simulation<D>, a: u8, b: u8, r: f64) -> usize {
    let p = &sim.p;
    let r2 = r * r;
    (0..p.n_owned)
        .filter(|&i| p.is_fluid(i) && p.phase[i] == a)
        .filter(|&i| {
            sim.search.list.of(i).iter().any(|&j| {
                let j = j as usize;
                p.is_fluid(j)
                    && p.phase[j] == b
                    && crate::vector::norm2(&crate::vector::sub(&p.x[i], &p.x[j])) < r2
            })
        })
        .count()
}

/// Runs the engulfing case and checks that the water–air contact falls
/// below `frac` of its initial value and stays there over the last third.
pub fn engulf(
    dim: usize,
    n: f64,
    dw: f64,
    end_time: f64,
    frac: f64,
    correction: bool,
) -> Vec<Check> {
    match dim {
        2 => engulf_d::<2>(n, dw, end_time, frac, correction),
        _ => engulf_d::<3>(n, dw, end_time, frac, correction),
    }
}

fn engulf_d<const D: usize>(
    n: f64,
    dw: f64,
    end_time: f64,
    frac: f64,
    correction: bool,
) -> Vec<Check> {
    let mut sim = setup::<D>(&engulf_text(D, n, dw, end_time, correction), "engulf");
    let dx = 1.0 / n;
    let contact = |sim: &Simulation<D>| contact_count(sim, 2, 0, 1.5 * dx) as f64;
    let c0 = contact(&sim);
    let mut worst_late: f64 = 0.0;
    let samples = 30;
    let mut trace = Vec::new();
    for k in 1..=samples {
        let t = end_time * k as f64 / samples as f64;
        sim.run_until(t)
            .unwrap_or_else(|e| panic!("engulfing failed: {e}"));
        let c = contact(&sim) / c0;
        trace.push(c);
        if 3 * k > 2 * samples {
            worst_late = worst_late.max(c);
        }
    }
    let case = format!(
        "engulfing {D}D, {n} per diameter, water diameter {dw}{}",
        if correction { "" } else { ", no correction" }
    );
    vec![Check {
        case,
        quantity: "water-air contact / initial (last third, max)".into(),
        measured: worst_late,
        expected: 0.0,
        tolerance: frac,
        note: format!(
            "initial {c0} particles in contact; trace {}",
            trace
                .iter()
                .step_by(5)
                .map(|c| format!("{c:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
    }]
}

/// Case text of a water-in-fuel drop at rest in air (periodic box 2.5 on a
/// side): a fuel drop of diameter 1 holding water at volume fraction `phi`
/// (diameter φ^(1/D)), shifted along +x by `offset` from the centre; the
/// paper's density ratios (air 9.95, fuel 825, water 1000 kg/m³ scaled by
/// the fuel's), tensions (scaled by air–fuel's) and viscosity ratios, with
/// the fuel's Ohnesorge number 0.081 of the paper's drop.
pub fn wif_text(dim: usize, n: f64, phi: f64, offset: f64, end_time: f64) -> String {
    let l = 2.5;
    let c = |dx: f64| point(dim, [0.5 * l + dx, 0.5 * l, 0.5 * l]);
    let (mu_f, s) = (0.081, 1.0 / 0.028);
    let header = periodic_header("water-in-fuel at rest", dim, [l; 3], 1.0 / n, end_time, "");
    format!(
        r#"{header}
[[fluid]]
name = "air"
density = {ra:?}
viscosity = {ma:?}

[[fluid]]
name = "fuel"
density = 1.0
viscosity = {mu_f:?}

[[fluid]]
name = "water"
density = {rw:?}
viscosity = {mw:?}

{drops}"#,
        ra = 9.95 / 825.0,
        ma = mu_f * 3.4e-5 / 2.93e-3,
        rw = 1000.0 / 825.0,
        mw = mu_f * 1.0e-3 / 2.93e-3,
        drops = fuel_water_in_air(s, &c(0.0), &c(offset), 0.5 * phi.powf(1.0 / dim as f64)),
    )
}

/// Water-in-fuel drop at rest: the number of water particles with an air
/// particle closer than 1.5 dx (in contact with air beyond the one-particle
/// interface layer) after relaxing for `end_time`, checked against `max`.
/// `offset_layers` places the water's surface that many particle spacings
/// inside the fuel's along +x (None: centred).
pub fn wif_at_rest(
    dim: usize,
    n: f64,
    offset_layers: Option<f64>,
    end_time: f64,
    max: usize,
) -> Vec<Check> {
    let phi: f64 = 0.23;
    let dx = 1.0 / n;
    let rw = 0.5 * phi.powf(1.0 / dim as f64);
    let offset = offset_layers.map_or(0.0, |k| 0.5 - rw - k * dx);
    let text = wif_text(dim, n, phi, offset, end_time);
    match dim {
        2 => wif_d::<2>(&text, n, offset_layers, end_time, max),
        _ => wif_d::<3>(&text, n, offset_layers, end_time, max),
    }
}

fn wif_d<const D: usize>(
    text: &str,
    n: f64,
    offset_layers: Option<f64>,
    end_time: f64,
    max: usize,
) -> Vec<Check> {
    let mut sim = setup::<D>(text, "water-in-fuel at rest");
    let dx = 1.0 / n;
    let mut peak = 0usize;
    let samples = 20;
    for k in 1..=samples {
        sim.run_until(end_time * k as f64 / samples as f64)
            .unwrap_or_else(|e| panic!("water-in-fuel at rest failed: {e}"));
        peak = peak.max(contact_count(&sim, 2, 0, 1.5 * dx));
    }
    let last = contact_count(&sim, 2, 0, 1.5 * dx);
    let place = match offset_layers {
        None => "centred".to_string(),
        Some(k) => format!("off-centre, {k} spacings of fuel"),
    };
    vec![Check {
        case: format!("water-in-fuel at rest {D}D, {n} per diameter, {place}"),
        quantity: "water particles touching air".into(),
        measured: last as f64,
        expected: 0.0,
        tolerance: max as f64,
        note: format!(
            "largest count during relaxation {peak}; |v|max {:.2e}; {} steps",
            sim.diagnostics().max_speed,
            sim.step
        ),
    }]
}

/// The drop of [`drop_oscillation`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OscillatingDrop {
    Fuel,
    Water,
    /// Water (φ = 0.23) centred in fuel.
    WaterInFuel,
}

/// Free mode-2 oscillation of a 2D fuel, water or water-in-fuel drop in
/// air (the paper's densities, viscosities and tensions, scaled as in
/// [`wif_text`]: fuel density 1, air–fuel tension 1, diameter 1, fuel
/// viscosity 0.081 = the paper's Oh), the frequency and damping the paper
/// compares between its pure and two-fluid drops (its Figures 11–12).
///
/// Protocol of `cases::oscillating_drop`: the stamped drop relaxes for one
/// time unit at ten times the viscosities, then velocities are zeroed, the
/// viscosities restored and the mode-2 potential flow of amplitude 3 % is
/// imposed on the whole drop (a uniform strain inside, which excites
/// mostly the mode that moves both interfaces of the compound drop in
/// phase). A damped cosine is fitted to the quadrupole moment of all the
/// liquid. Checked: the period against the inviscid theory (one interface,
/// `2π/sqrt(6σ/((ρ_l+ρ_g)R³))`; the compound drop's slow mode,
/// [`super::capillary_wave::compound_modes_2d`]). The note gives the
/// damping rate and the weak-damping estimate `4 ν_l/R²` of a free drop.
/// `visc` scales every viscosity (1: the paper's).
pub fn drop_oscillation(
    n: f64,
    drop: OscillatingDrop,
    visc: f64,
    periods: f64,
    tol: f64,
) -> Vec<Check> {
    let o = drop_oscillation_series(n, drop, visc, periods);
    let (w, beta) = super::cases::fit_damped_oscillation(&o.t, &o.q, 0.6 * o.omega, 1.4 * o.omega);
    let two_pi = 2.0 * std::f64::consts::PI;
    vec![Check {
        case: format!(
            "{} drop oscillation 2D, {n} per diameter, viscosity x{visc}",
            o.name
        ),
        quantity: "period, mode 2".into(),
        measured: two_pi / w,
        expected: two_pi / o.omega,
        tolerance: tol,
        note: format!(
            "inviscid theory; fitted damping {beta:.3} (weak-damping free drop 4 nu/R^2 = {:.3}); {} particles, {} steps",
            o.weak_damping, o.particles, o.steps
        ),
    }]
}

/// The quadrupole moment of the liquid over time of [`drop_oscillation`]
/// (time from the imposed flow), with the theory's ω.
#[derive(Clone, Debug)]
pub struct OscillationSeries {
    pub name: &'static str,
    pub t: Vec<f64>,
    pub q: Vec<f64>,
    /// Inviscid ω of the mode (the compound drop's slow one).
    pub omega: f64,
    /// 4 ν_l / R² of the (outer) liquid.
    pub weak_damping: f64,
    pub particles: usize,
    pub steps: u64,
}

/// Runs the protocol of [`drop_oscillation`] and returns the series.
pub fn drop_oscillation_series(
    n: f64,
    drop: OscillatingDrop,
    visc: f64,
    periods: f64,
) -> OscillationSeries {
    use super::capillary_wave::compound_modes_2d;
    let phi: f64 = 0.23;
    let r = 0.5;
    let (rho_a, rho_w) = (9.95 / 825.0, 1000.0 / 825.0);
    let mu_f = 0.081;
    let (mu_a, mu_w) = (mu_f * 3.4e-5 / 2.93e-3, mu_f * 1.0e-3 / 2.93e-3);
    let (s_af, s_aw, s_fw) = (1.0, 0.07 / 0.028, 0.0263 / 0.028);
    let rw = r * phi.sqrt();
    let (omega, nu_l, name) = match drop {
        OscillatingDrop::Fuel => (
            (6.0 * s_af / ((1.0 + rho_a) * r * r * r)).sqrt(),
            mu_f,
            "fuel",
        ),
        OscillatingDrop::Water => (
            (6.0 * s_aw / ((rho_w + rho_a) * r * r * r)).sqrt(),
            mu_w / rho_w,
            "water",
        ),
        OscillatingDrop::WaterInFuel => (
            compound_modes_2d(2, rw, r, [rho_w, 1.0, rho_a], s_fw, s_af).0,
            mu_f,
            "water-in-fuel",
        ),
    };
    let period = 2.0 * std::f64::consts::PI / omega;
    let t_relax = 1.0;
    let t_end = t_relax + periods * period;
    let l = 2.5;
    let c = 0.5 * l;
    let text = match drop {
        OscillatingDrop::WaterInFuel => wif_text(2, n, phi, 0.0, t_end),
        _ => {
            let (rho, mu, s) = if drop == OscillatingDrop::Fuel {
                (1.0, mu_f, s_af)
            } else {
                (rho_w, mu_w, s_aw)
            };
            let header = periodic_header("drop oscillation", 2, [l; 3], 1.0 / n, t_end, "");
            format!(
                r#"{header}
[[fluid]]
name = "air"
density = {rho_a:?}
viscosity = {mu_a:?}

[[fluid]]
name = "{name}"
density = {rho:?}
viscosity = {mu:?}

[surface_tension]
"air-{name}" = {s:?}

[initial]
fluid = "air"

[[region]]
fluid = "{name}"
shape = "sphere"
center = [{c:?}, {c:?}]
radius = {r:?}
"#
            )
        }
    };
    let mut sim = setup::<2>(&text, "drop oscillation");
    for m in sim.model.mu.iter_mut() {
        *m *= visc;
    }
    super::cases::relax_and_impose_mode2(
        &mut sim,
        t_relax,
        c,
        r,
        omega,
        &format!("{name} drop oscillation"),
    );
    // quadrupole moment of all the liquid about its centre of mass
    let quad = |sim: &Simulation<2>| {
        let p = &sim.p;
        let liquid = |i: usize| p.phase[i] > 0 && p.is_fluid(i);
        let (mut mx, mut my, mut mt) = (0.0, 0.0, 0.0);
        for i in (0..p.n_owned).filter(|&i| liquid(i)) {
            mx += p.m[i] * p.x[i][0];
            my += p.m[i] * p.x[i][1];
            mt += p.m[i];
        }
        let (cx, cy) = (mx / mt, my / mt);
        (0..p.n_owned)
            .filter(|&i| liquid(i))
            .map(|i| p.m[i] * ((p.x[i][0] - cx).powi(2) - (p.x[i][1] - cy).powi(2)))
            .sum::<f64>()
    };
    let (ts, qs) =
        super::cases::sample_moment(&mut sim, t_end, &format!("{name} drop oscillation"), quad);
    OscillationSeries {
        name,
        t: ts,
        q: qs,
        omega,
        weak_damping: 4.0 * visc * nu_l / (r * r),
        particles: sim.p.n_owned,
        steps: sim.step,
    }
}
