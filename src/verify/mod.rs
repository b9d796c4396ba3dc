//! Verification cases with analytic answers, shared by `cargo test` and
//! `dropsph verify`. Each case builds its case file in nondimensional SI
//! units (R, σ, ρ of order one), runs it and returns [`Check`]s: a measured
//! number, its analytic value and the tolerance it must meet.
//!
//! * kernel consistency: Σ_j W_ij V_j = 1 and Σ_j f_j V_j ∇W_ij = ∇f on a
//!   lattice (2D, 3D);
//! * static drop: Laplace jump σ/R (2D), 2σ/R (3D);
//! * oscillating drop, 2D mode 2: ω² = (n³ − n) σ / ((ρ_i + ρ_o) R³);
//! * Taylor–Green vortex, Re 100: E_k ∝ exp(−4 ν k² t);
//! * boundaries ([`walls`]): Poiseuille and Couette profiles, hydrostatic
//!   column, symmetry planes, open channel, a drop through the outlet;
//! * drag ([`drag`]): Stokes flow through an array of cylinders, steady
//!   flow past a circle in a channel (Re 20).

pub mod capillary_wave;
pub mod cases;
pub mod contact;
pub mod drag;
pub mod droplet;
pub mod geometry;
pub mod walls;

use serde::Serialize;

/// One verified number.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub case: String,
    pub quantity: String,
    pub measured: f64,
    pub expected: f64,
    /// Allowed |measured − expected| / |expected| (or absolute when
    /// `expected` is 0).
    pub tolerance: f64,
    /// Extra figures reported beside the check (e.g. capillary number).
    pub note: String,
}

impl Check {
    pub fn error(&self) -> f64 {
        if self.expected == 0.0 {
            (self.measured - self.expected).abs()
        } else {
            ((self.measured - self.expected) / self.expected).abs()
        }
    }
    pub fn pass(&self) -> bool {
        self.error() <= self.tolerance && self.measured.is_finite()
    }
}

/// Formats checks as a table: case, quantity, measured, expected, error,
/// tolerance, pass/fail.
pub fn table(checks: &[Check]) -> String {
    let mut s = format!(
        "{:<34} {:<22} {:>13} {:>13} {:>10} {:>9}  {}\n",
        "case", "quantity", "measured", "expected", "rel.error", "tol", "result"
    );
    for c in checks {
        s += &format!(
            "{:<34} {:<22} {:>13.6e} {:>13.6e} {:>10.3e} {:>9.1e}  {}{}\n",
            c.case,
            c.quantity,
            c.measured,
            c.expected,
            c.error(),
            c.tolerance,
            if c.pass() { "pass" } else { "FAIL" },
            if c.note.is_empty() {
                String::new()
            } else {
                format!("  ({})", c.note)
            }
        );
    }
    s
}

/// Prints the table of `checks` and panics on the first that fails (for
/// `cargo test`).
pub fn assert_checks(checks: &[Check]) {
    let t = table(checks);
    println!("{t}");
    for c in checks {
        assert!(
            c.pass(),
            "{} / {}: measured {:e}, expected {:e}, error {:.3e} > tolerance {:.1e}\n{t}",
            c.case,
            c.quantity,
            c.measured,
            c.expected,
            c.error(),
            c.tolerance
        );
    }
}

/// The boundary cases at `n` across (channels), `ppd` per diameter and
/// tolerance `tol_drop` (quarter static drop), `n_open` across (2D open
/// channel), and a drop through the outlet.
fn boundary_cases(
    n: usize,
    ppd: f64,
    tol_drop: f64,
    n_open: usize,
    progress: &mut impl FnMut(&str),
) -> Vec<Check> {
    let mut out = Vec::new();
    progress(&format!(
        "walls: Poiseuille, Couette, hydrostatic, {n} across"
    ));
    out.extend(walls::poiseuille(n, 0.02));
    out.extend(walls::couette(n, 0.01));
    out.extend(walls::hydrostatic(n, 0.02));
    out.extend(walls::poiseuille_box(n, 0.02));
    progress("symmetry: half Poiseuille, quarter static drop");
    out.extend(walls::poiseuille_half(n, 0.02));
    out.extend(walls::static_drop_quarter(ppd, 83.0, tol_drop));
    progress(&format!(
        "open channel 2D, {n_open} across; a drop through the outlet"
    ));
    out.extend(walls::open_channel(2, n_open, 2.0, 10.0));
    progress("a parabolic inlet feeding plane Poiseuille flow, 20 across");
    out.extend(walls::parabolic_inlet(20, 0.02));
    out.extend(walls::drop_through_outlet());
    progress("a vortex through the outlet");
    out.extend(walls::vortex_through_outlet(30, 3.0, 0.05));
    out
}

/// The resolution-level cases (issue 20): the `cargo test` sizes with
/// `quick`, else two passages in 3D, the periodic circle to 8 D/U, the
/// ratio-83 static drop and the circle channel.
fn level_cases(quick: bool, progress: &mut impl FnMut(&str)) -> Vec<Check> {
    let mut out = Vec::new();
    progress("resolution levels: Poiseuille, Taylor-Green, flow through a band 2D and 3D");
    out.extend(walls::poiseuille_levels(40, 0.02));
    out.extend(cases::taylor_green_levels(40, 0.5));
    out.extend(cases::flow_through_levels::<2>(40, 2.0));
    out.extend(cases::flow_through_levels::<3>(
        20,
        if quick { 0.25 } else { 2.0 },
    ));
    progress("resolution levels: a circle in a periodic box, Re 20");
    out.extend(drag::circle_levels(10, if quick { 6.0 } else { 8.0 }));
    progress("resolution levels: a static drop inside the finest level, ratio 1 and 83");
    out.extend(cases::static_drop_levels(2, 30.0, 1.0, 0.02));
    progress("resolution levels' density: a 3D drop at rest, the continuity density in the gas");
    out.extend(cases::breathing_drop_3d(8.0, "continuity-gas", "", 0.005));
    if !quick {
        out.extend(cases::static_drop_levels(2, 20.0, 83.0, 0.02));
    }
    if !quick {
        progress("resolution levels: the circle channel, Re 20, 10 per D near it (about 5 min)");
        out.extend(drag::circle_channel_levels(10, 20.0));
    }
    out
}

/// The verification suite: acceptance sizes, or reduced ones with `quick`.
/// `progress` is told the name of each case before it runs.
pub fn suite(quick: bool, mut progress: impl FnMut(&str)) -> Vec<Check> {
    let mut out = Vec::new();
    progress("kernel consistency");
    out.extend(cases::kernel_consistency());
    progress("liquid fragments of one and two particles");
    for size in [1, 2] {
        out.extend(cases::lone_particle(size, 0.01));
    }
    if quick {
        progress("Taylor-Green 2D, 50x50");
        out.extend(cases::taylor_green(50, 0.5, 0.02));
        progress("static drop 2D, 20 per diameter, ratio 1");
        out.extend(cases::static_drop(2, 20.0, 1.0, 0.04));
        progress("static drop 2D, 20 per diameter, ratio 83");
        out.extend(cases::static_drop(2, 20.0, 83.0, 0.04));
        progress("oscillating drop 2D, 20 per diameter, ratio 1");
        out.extend(cases::oscillating_drop(20.0, 1.0, 1.5, 0.05));
        progress("curvature of a mode-2 deformation 2D, 32 per diameter");
        out.extend(cases::curvature_mode2(2, 32.0, 83.0, 0.03, 0.02));
        progress("sheet retraction 2D, 4 particles across");
        out.extend(cases::sheet_retraction(2, 4.0, 0.3, 0.15));
        progress("flattened drop 2D and 3D, 24 per diameter, width 1.3");
        out.extend(cases::flattened_drop_restoring(2, 24.0, 1.3, 0.1));
        out.extend(cases::flattened_drop_restoring(3, 24.0, 1.3, 0.1));
        progress("momentum of an egg-shaped drop 2D and 3D");
        out.extend(cases::csf_momentum(2, 20.0, 83.0, true, 1e-12));
        out.extend(cases::csf_momentum(3, 8.0, 83.0, true, 1e-12));
        out.extend(boundary_cases(20, 20.0, 0.04, 10, &mut progress));
        out.extend(level_cases(true, &mut progress));
        progress("sessile drop 2D, 30 per diameter, 90 degrees");
        out.extend(walls::sessile_drop(30.0, 90.0, 6.0, 5.0));
        progress("liquid lens 2D, 24 per diameter, equal tensions");
        out.extend(contact::lens(2, 24.0, [1.0, 1.0, 1.0], 4.0, 0.05, true));
        progress("engulfing 2D, 30 per diameter");
        out.extend(contact::engulf(2, 30.0, 0.6, 6.0, 0.05, true));
    } else {
        progress("Taylor-Green 2D, 100x100");
        out.extend(cases::taylor_green(100, 0.5, 0.02));
        for ratio in [1.0, 83.0] {
            progress(&format!("static drop 2D, 30 per diameter, ratio {ratio}"));
            out.extend(cases::static_drop(2, 30.0, ratio, 0.02));
        }
        for ratio in [1.0, 83.0] {
            progress(&format!("static drop 3D, 30 per diameter, ratio {ratio}"));
            out.extend(cases::static_drop(3, 30.0, ratio, 0.03));
        }
        for ratio in [1.0, 83.0] {
            progress(&format!(
                "oscillating drop 2D, 30 per diameter, ratio {ratio}"
            ));
            out.extend(cases::oscillating_drop(30.0, ratio, 2.0, 0.03));
        }
        progress("curvature of a mode-2 deformation 2D, 32 per diameter");
        out.extend(cases::curvature_mode2(2, 32.0, 83.0, 0.03, 0.02));
        progress("curvature of a mode-2 deformation 3D, 16 per diameter (about 6 min)");
        out.extend(cases::curvature_mode2(3, 16.0, 83.0, 0.10, 0.05));
        for (n, tol) in [(4.0, 0.15), (8.0, 0.05)] {
            progress(&format!("sheet retraction 2D, {n} particles across"));
            out.extend(cases::sheet_retraction(2, n, 0.45, tol));
        }
        for (dim, ppd) in [(2, 24.0), (2, 32.0), (3, 24.0), (3, 32.0)] {
            progress(&format!(
                "flattened drop {dim}D, {ppd} per diameter, width 1.2 to 1.4"
            ));
            for d in [1.2, 1.3, 1.4] {
                out.extend(cases::flattened_drop_restoring(dim, ppd, d, 0.12));
            }
        }
        for (dim, ppd) in [(2, 24.0), (3, 16.0), (3, 24.0)] {
            progress(&format!(
                "slightly flattened drop {dim}D, {ppd} per diameter, level-set curvature"
            ));
            out.extend(cases::flattened_drop_restoring_with(
                dim, ppd, 1.05, false, 0.05,
            ));
        }
        progress("momentum of an egg-shaped drop 2D and 3D");
        out.extend(cases::csf_momentum(2, 30.0, 83.0, true, 1e-12));
        out.extend(cases::csf_momentum(3, 12.0, 83.0, true, 1e-12));
        out.extend(boundary_cases(40, 30.0, 0.02, 20, &mut progress));
        out.extend(level_cases(false, &mut progress));
        progress("circle in a channel 2D, Re 20, 20 per D (about 25 min)");
        out.extend(drag::circle_channel(
            20.0,
            20,
            drag::Channel::reference(),
            20.0,
            8.0,
            0.05,
        ));
        progress("Schäfer-Turek 2D-1, a confined cylinder at Re 20, 10 per D (about 5 min)");
        out.extend(drag::schafer_turek(10, 20.0, 10.0, 0.05));
        progress("open channel 3D, 10 across");
        out.extend(walls::open_channel(3, 10, 1.2, 10.0));
        for theta in [60.0, 90.0, 120.0] {
            progress(&format!(
                "sessile drop 2D, 30 per diameter, {theta} degrees"
            ));
            out.extend(walls::sessile_drop(30.0, theta, 6.0, 5.0));
        }
        for s in [[1.0, 1.0, 1.0], [1.0, 0.8, 1.2]] {
            progress(&format!("liquid lens 2D, 32 per diameter, sigma {s:?}"));
            out.extend(contact::lens(2, 32.0, s, 6.0, 0.05, true));
        }
        progress("liquid lens 3D, 16 per diameter");
        out.extend(contact::lens(3, 16.0, [1.0, 1.0, 1.0], 4.0, 0.08, true));
        for dim in [2, 3] {
            progress(&format!("engulfing {dim}D"));
            let n = if dim == 2 { 30.0 } else { 20.0 };
            out.extend(contact::engulf(dim, n, 0.6, 6.0, 0.05, true));
        }
        for off in [None, Some(2.0)] {
            progress("water-in-fuel drop at rest 2D");
            out.extend(contact::wif_at_rest(2, 30.0, off, 3.0, 0));
        }
        use contact::OscillatingDrop::*;
        for (d, visc, tol) in [
            (Fuel, 1.0, 0.05),
            (Water, 1.0, 0.05),
            (WaterInFuel, 0.1, 0.06),
        ] {
            progress(&format!("{d:?} drop oscillation 2D, 30 per diameter"));
            out.extend(contact::drop_oscillation(30.0, d, visc, 3.0, tol));
        }
    }
    out
}
