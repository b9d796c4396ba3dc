//! Builds the initial particle set, the physics model and the simulation
//! from a validated, resolved [`Case`].
//!
//! Particles start on a regular lattice (spacing dx, cell-centred, the
//! spacing stretched by less than half a cell per axis so that periodic
//! boxes tile exactly). Each lattice point takes the fluid of the last
//! region containing it, else the background fluid; its mass is
//! `ρ / Σ_j W_ij` so that it starts exactly at the density ρ of its
//! initial pressure: nominal, plus the Laplace pressure `σ (d−1)/R` of
//! every sphere it sits in (without it a drop starts out of equilibrium
//! and keeps breathing acoustically at ±20 % of the jump), or the
//! Taylor–Green pressure.

use super::{Case, CaseError, Shape, VelocityField};
use crate::integrate::DtControl;
use crate::kernel::Kernel;
use crate::neighbors::{Domain, NeighborSearch};
use crate::particles::{MAX_PHASES, Particles};
use crate::physics::{Model, Tait};
use crate::sim::Simulation;

/// Legendre polynomial P_n(x).
fn legendre(n: u32, x: f64) -> f64 {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return 1.0;
    }
    for k in 1..n {
        let k = k as f64;
        let p2 = ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0);
        p0 = p1;
        p1 = p2;
    }
    p1
}

/// Whether point `x` lies in `shape`.
pub fn inside(shape: &Shape, x: &[f64]) -> bool {
    match shape {
        Shape::Sphere {
            center,
            radius,
            mode,
            amplitude,
        } => {
            let d: Vec<f64> = x.iter().zip(center).map(|(a, b)| a - b).collect();
            let r = d.iter().map(|v| v * v).sum::<f64>().sqrt();
            let rs = if *mode == 0 || *amplitude == 0.0 || r == 0.0 {
                *radius
            } else if x.len() == 2 {
                let th = d[1].atan2(d[0]);
                radius * (1.0 + amplitude * (*mode as f64 * th).cos())
            } else {
                radius * (1.0 + amplitude * legendre(*mode, d[0] / r))
            };
            r < rs
        }
        Shape::Box { lo, hi } => x.iter().enumerate().all(|(k, v)| *v >= lo[k] && *v < hi[k]),
    }
}

/// The model (fluids, σ, kernel, numerics) of a resolved case.
pub fn model(c: &Case) -> Model {
    let n = &c.numerics;
    let dx = c.dx();
    let h = n.h_over_dx.unwrap_or(1.3) * dx;
    let kernel = Kernel::new(c.kernel(), h, c.case.dim);
    let eos = c
        .fluid
        .iter()
        .map(|f| {
            Tait::new(
                f.density,
                f.sound_speed.unwrap_or(1.0),
                f.gamma.unwrap_or(7.0),
            )
        })
        .collect();
    let mu = c.fluid.iter().map(|f| f.viscosity).collect();
    let mut sigma = [[0.0; MAX_PHASES]; MAX_PHASES];
    let nf = c.fluid.len();
    for a in 0..nf {
        for b in 0..nf {
            if a != b {
                sigma[a][b] = c.sigma(a, b).unwrap_or(0.0);
            }
        }
    }
    let mut body_force = [0.0; 3];
    if let Some(g) = &n.body_force {
        body_force[..g.len()].copy_from_slice(g);
    }
    Model {
        kernel,
        eos,
        mu,
        surface_tension: sigma.iter().flatten().any(|s| *s > 0.0),
        sigma,
        p_background: n.background_pressure.unwrap_or(0.0),
        eta2: 0.01 * h * h,
        visc_mean: n
            .viscosity_mean
            .unwrap_or(crate::physics::ViscosityMean::Arithmetic),
        body_force,
        shifting: n.shifting.unwrap_or(0.0),
        plane_table: crate::kernel::plane_fraction_table(&kernel, 256),
        pressure_form: n
            .pressure_form
            .unwrap_or(crate::physics::PressureForm::DensityWeighted),
    }
}

/// The initial particles of a resolved case.
/// `model` supplies the equations of state (for initial pressure fields).
pub fn particles<const D: usize>(c: &Case, model: &Model) -> (Particles<D>, Domain<D>) {
    let dx = c.dx();
    let lo: [f64; D] = std::array::from_fn(|k| c.domain.lo[k]);
    let hi: [f64; D] = std::array::from_fn(|k| c.domain.hi[k]);
    let periodic: [bool; D] =
        std::array::from_fn(|k| c.domain.periodic.as_ref().is_none_or(|p| p[k]));
    let counts: [usize; D] =
        std::array::from_fn(|k| (((hi[k] - lo[k]) / dx).round() as usize).max(1));
    let spacing: [f64; D] = std::array::from_fn(|k| (hi[k] - lo[k]) / counts[k] as f64);
    let dv: f64 = spacing.iter().product();
    let shapes: Vec<(usize, Shape, Option<Vec<f64>>)> = c
        .region
        .iter()
        .map(|r| {
            (
                c.fluid_index(&r.fluid).unwrap_or(0),
                r.shape(),
                r.velocity.clone(),
            )
        })
        .collect();
    let bg = c.fluid_index(&c.initial.fluid).unwrap_or(0);
    let u0: Vec<f64> = c.initial.velocity.clone().unwrap_or_else(|| vec![0.0; D]);
    let total: usize = counts.iter().product();
    let eos = &model.eos;
    let (mut x, mut v, mut m, mut rho, mut ph) = (
        Vec::with_capacity(total),
        Vec::with_capacity(total),
        Vec::with_capacity(total),
        Vec::with_capacity(total),
        Vec::with_capacity(total),
    );
    let lx = hi[0] - lo[0];
    for lin in 0..total {
        let mut rem = lin;
        let mut pos = [0.0; D];
        for k in (0..D).rev() {
            let ik = rem % counts[k];
            rem /= counts[k];
            pos[k] = lo[k] + (ik as f64 + 0.5) * spacing[k];
        }
        let mut fluid = bg;
        let mut vel: Vec<f64> = u0.clone();
        // Laplace pressure of the spheres containing the point
        let mut p_lap = 0.0;
        for (f, s, rv) in &shapes {
            if inside(s, &pos) {
                if let Shape::Sphere { radius, .. } = s
                    && *f != fluid
                {
                    p_lap += c.sigma(fluid, *f).unwrap_or(0.0) * (D as f64 - 1.0) / radius;
                }
                fluid = *f;
                vel = rv.clone().unwrap_or_else(|| u0.clone());
            }
        }
        let mut vv: [f64; D] = std::array::from_fn(|k| vel[k]);
        let mut r0 = eos[fluid].density(p_lap);
        if let Some(VelocityField::TaylorGreen { amplitude }) = &c.initial.field {
            let kw = 2.0 * std::f64::consts::PI / lx;
            let (xx, yy) = (pos[0] - lo[0], pos[1] - lo[1]);
            vv[0] += amplitude * (kw * xx).sin() * (kw * yy).cos();
            vv[1] -= amplitude * (kw * xx).cos() * (kw * yy).sin();
            // the analytic pressure p = −ρU²/4 (cos 2kx + cos 2ky), carried
            // by the particle mass (density by summation is m_i Σ W_ij)
            let pr = -0.25
                * r0
                * amplitude
                * amplitude
                * ((2.0 * kw * xx).cos() + (2.0 * kw * yy).cos());
            r0 = eos[fluid].density(pr);
        }
        x.push(pos);
        v.push(vv);
        m.push(r0 * dv);
        rho.push(r0);
        ph.push(fluid as u8);
    }
    let p = Particles::new(c.fluid.len(), x, v, m, rho, ph);
    (p, Domain { lo, hi, periodic })
}

/// Builds the simulation of a resolved case, refusing a case in which two
/// fluids touch without a σ for their pair. `file` names the case in errors.
pub fn simulation<const D: usize>(c: &Case, file: &str) -> Result<Simulation<D>, CaseError> {
    let err = |msg: String| CaseError {
        file: file.to_string(),
        msg,
    };
    let model = model(c);
    let (mut p, dom) = particles::<D>(c, &model);
    // which pairs of fluids touch (within the kernel support)?
    let mut ns = NeighborSearch::<D>::new(model.kernel.support, 0.0);
    ns.rebuild(&mut p, &dom).map_err(|e| err(format!("{e}")))?;
    let nf = c.fluid.len();
    let mut touch = [[false; MAX_PHASES]; MAX_PHASES];
    for i in 0..p.n_owned {
        for &j in ns.list.of(i) {
            touch[p.phase[i] as usize][p.phase[j as usize] as usize] = true;
        }
    }
    for a in 0..nf {
        for b in a + 1..nf {
            if touch[a][b] && c.sigma(a, b).is_none() {
                let (na, nb) = (&c.fluid[a].name, &c.fluid[b].name);
                return Err(err(format!(
                    "table `surface_tension`: fluids {na:?} and {nb:?} touch but have no σ; add \"{na}-{nb}\" = <N/m> (0 is allowed)"
                )));
            }
        }
    }
    // masses so that every particle starts at its target density exactly:
    // m_i = ρ_i / Σ_j W_ij on the initial lattice (Σ_j W_ij dV is 1.0105 for
    // Wendland C2 at h = 1.3 dx, and a 1 % density offset would be a
    // pressure offset of 7 % of ρc²)
    for i in 0..p.n_owned {
        let xi = p.x[i];
        let s: f64 = model.kernel.w(0.0)
            + ns.list
                .of(i)
                .iter()
                .map(|&j| {
                    model
                        .kernel
                        .w(crate::vector::norm2(&crate::vector::sub(&xi, &p.x[j as usize])).sqrt())
                })
                .sum::<f64>();
        p.m[i] = p.rho[i] / s;
    }
    p.clear_halo();
    let ctl = DtControl {
        cfl: c.numerics.cfl.unwrap_or(0.25),
        max_dt: c.numerics.max_dt.unwrap_or(f64::INFINITY),
    };
    let skin = c.numerics.skin.unwrap_or(0.15) * model.kernel.support;
    Simulation::new(p, model, dom, ctl, skin)
        .map_err(|e| err(format!("the initial state is invalid: {e}")))
}
