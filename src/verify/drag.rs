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
