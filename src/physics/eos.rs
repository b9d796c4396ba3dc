//! Tait equation of state, paper eq. (7):
//! `p = (ρ_nom c² / γ) [ (ρ/ρ_nom)^γ − 1 ] + p_bg`
//! (V_nom/V = ρ/ρ_nom for a particle of fixed mass).
//!
//! Each fluid has its own ρ_nom, c and γ; the background pressure `p_bg`
//! is shared by all fluids (a constant offset keeps the pressure positive,
//! which removes the tensile instability of the Colagrossi form (5), and
//! does not change the physics because only pressure differences act).

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    pub rho0: f64,
    pub c: f64,
    pub gamma: f64,
    /// B = ρ_nom c² / γ.
    pub b: f64,
    int_gamma: Option<i32>,
}

impl Tait {
    pub fn new(rho0: f64, c: f64, gamma: f64) -> Self {
        let int_gamma = if gamma.fract() == 0.0 && gamma.abs() < 32.0 {
            Some(gamma as i32)
        } else {
            None
        };
        Tait {
            rho0,
            c,
            gamma,
            b: rho0 * c * c / gamma,
            int_gamma,
        }
    }

    /// Pressure without the background pressure.
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        let r = rho / self.rho0;
        let rg = match self.int_gamma {
            Some(g) => r.powi(g),
            None => r.powf(self.gamma),
        };
        self.b * (rg - 1.0)
    }

    /// Inverse of [`Tait::pressure`] (used to set hydrostatic initial states).
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (p / self.b + 1.0).powf(1.0 / self.gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn tait_linearises_to_c_squared() {
        let e = Tait::new(1000.0, 20.0, 7.0);
        let d = 1e-6;
        let dpdrho =
            (e.pressure(1000.0 * (1.0 + d)) - e.pressure(1000.0 * (1.0 - d))) / (2000.0 * d);
        assert!((dpdrho / 400.0 - 1.0).abs() < 1e-6);
        assert!((e.density(e.pressure(1010.0)) - 1010.0).abs() < 1e-9);
        assert_eq!(e.pressure(1000.0), 0.0);
    }
}
