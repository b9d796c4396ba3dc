//! The rule that picks each fluid's artificial sound speed (and the default
//! background pressure) from the case.
//!
//! Weak compressibility holds the density error |Δρ/ρ| ≈ |Δp|/(ρ c²) to
//! about 1 % when, in **every** fluid a,
//!
//! 1. `c_a ≥ 10 U_a` (Mach ≤ 0.1 in that fluid, so `ρU²/(ρc²) ≤ 1 %`), and
//! 2. `ρ_a c_a² ≥ 100 P`, where P is the largest pressure difference the
//!    case creates, which every fluid at an interface has to carry.
//!
//! Hence `c_a = max(10 U_a, 10 sqrt(P / ρ_a))`. The scales are
//!
//! * U_a, the fluid's own velocity scale: `numerics.velocity_scale` if
//!   given (then the same for all), else the largest of the fluid's initial
//!   speeds (uniform, per region, Taylor–Green amplitude; an inflow for the
//!   fluid it brings in, moving walls for the fluid that fills the domain),
//!   the capillary velocity `sqrt(σ_max / (ρ_max R_min))` and the free-fall
//!   velocity `sqrt(|g| L)`. A liquid drop in a gas stream moves at about
//!   `sqrt(ρ_g u²/ρ_l)`, which rule 2 covers. (A global U, tried first,
//!   made the fuel of the droplet case as stiff as the 22.5 m/s air, c =
//!   225 m/s, ρc² = 4e7 Pa against a background pressure of 5e3 Pa: the
//!   drop went tensile-unstable while relaxing.)
//! * P: the largest of the dynamic pressure `ρ_a U_a²` of each fluid at its
//!   own initial speed (and U for the capillary/gravity parts), the Laplace
//!   pressure `σ_max (d−1)/R_min` and the hydrostatic pressure `ρ_max |g| L`.
//!
//! With a density ratio of 83 the light phase thus gets a sound speed
//! sqrt(83) ≈ 9× the liquid's: both phases have the same stiffness ρc², so
//! a pressure jump compresses both by the same ≤ 1 %. The time step pays
//! for it (acoustic limit in the gas), which is the price of WCSPH.
//!
//! The default background pressure is P: it keeps the pressure of the
//! Colagrossi form (5) positive (no tensile instability) and is 1 % of every
//! fluid's stiffness.

use super::{Case, VelocityField};

#[derive(Clone, Debug)]
pub struct Scales {
    /// The largest velocity scale (reported as `numerics.velocity_scale`).
    pub velocity: f64,
    /// Each fluid's own velocity scale U_a.
    pub per_fluid: Vec<f64>,
    pub pressure: f64,
}

fn speed(v: &Option<Vec<f64>>) -> f64 {
    v.as_ref()
        .map(|v| v.iter().map(|x| x * x).sum::<f64>().sqrt())
        .unwrap_or(0.0)
}

impl Scales {
    pub fn of(c: &Case) -> Scales {
        let d = c.case.dim as f64;
        let nf = c.fluid.len();
        let rho_max = c.fluid.iter().map(|f| f.density).fold(0.0, f64::max);
        let tg = match &c.initial.field {
            Some(VelocityField::TaylorGreen { amplitude }) => amplitude.abs(),
            None => 0.0,
        };
        // speed of each fluid at its initial state
        let mut u_fluid = vec![0.0f64; nf];
        let u0 = speed(&c.initial.velocity) + tg;
        if let Some(b) = c.fluid_index(&c.initial.fluid) {
            u_fluid[b] = u_fluid[b].max(u0);
        }
        for r in &c.region {
            if let Some(a) = c.fluid_index(&r.fluid) {
                let u = if r.velocity.is_some() {
                    speed(&r.velocity) + tg
                } else {
                    u0
                };
                u_fluid[a] = u_fluid[a].max(u);
            }
        }
        // an inflow moves its fluid, a moving wall the fluid that fills the
        // domain (not a drop inside it: its dynamic pressure is set by the
        // gas, ρ_g u², not by ρ_l u²)
        let bg = c.fluid_index(&c.initial.fluid);
        let mut u_any = 0.0f64;
        for w in &c.wall {
            let uw = speed(&w.velocity).max(speed(&w.change_velocity));
            u_any = u_any.max(uw);
            if let Some(b) = bg {
                u_fluid[b] = u_fluid[b].max(uw);
            }
        }
        if let (Some(b), Some(v)) = (bg, &c.initial.load_velocity) {
            let ul = speed(&Some(v.clone()));
            u_any = u_any.max(ul);
            u_fluid[b] = u_fluid[b].max(ul);
        }
        for o in &c.open {
            let uo = speed(&o.velocity).max(speed(&o.change_velocity));
            u_any = u_any.max(uo);
            if let Some(f) = o.fluid.as_deref().and_then(|f| c.fluid_index(f)).or(bg) {
                u_fluid[f] = u_fluid[f].max(uo);
            }
        }
        let sigma_max = c.surface_tension.values().copied().fold(0.0, f64::max);
        let r_min = c.smallest_diameter().map(|x| 0.5 * x);
        let g = c
            .numerics
            .body_force
            .as_ref()
            .map(|g| g.iter().map(|x| x * x).sum::<f64>().sqrt())
            .unwrap_or(0.0);
        let l = (0..c.case.dim)
            .map(|k| c.domain.hi[k] - c.domain.lo[k])
            .fold(0.0, f64::max);
        let mut u_extra = 0.0f64;
        let mut p: f64 = 0.0;
        if let Some(r) = r_min
            && sigma_max > 0.0
        {
            u_extra = u_extra.max((sigma_max / (rho_max * r)).sqrt());
            p = p.max(sigma_max * (d - 1.0) / r);
        }
        if g > 0.0 {
            u_extra = u_extra.max((g * l).sqrt());
            p = p.max(rho_max * g * l);
        }
        let u = c
            .numerics
            .velocity_scale
            .unwrap_or_else(|| u_fluid.iter().copied().fold(u_extra.max(u_any), f64::max));
        let mut per_fluid = Vec::with_capacity(nf);
        for (a, f) in c.fluid.iter().enumerate() {
            let ua = if c.numerics.velocity_scale.is_some() {
                u
            } else {
                u_fluid[a].max(u_extra)
            };
            per_fluid.push(if ua > 0.0 { ua } else { u.max(1e-300) });
            p = p.max(f.density * ua * ua);
        }
        let u = if u > 0.0 { u } else { 1.0 };
        if p <= 0.0 {
            p = rho_max * u * u;
        }
        Scales {
            velocity: u,
            per_fluid,
            pressure: p,
        }
    }

    /// `c_a = max(10 U_a, 10 sqrt(P/ρ_a))` for fluid `a`.
    pub fn sound_speed(&self, a: usize, density: f64) -> f64 {
        (10.0 * self.per_fluid[a]).max(10.0 * (self.pressure / density).sqrt())
    }

    pub fn background_pressure(&self) -> f64 {
        self.pressure
    }
}
