//! Dimensionless numbers of a drop in a gas stream and the correlations of
//! the paper (DESIGN.md, "The droplet experiment").
//!
//! `We = ρ_g u0² d0 / σ`, `Oh = μ_l / sqrt(ρ_l σ d0)`, `Re = ρ_g u0 d0 / μ_g`,
//! `t* = d0 sqrt(ρ_l/ρ_g) / u0` (Ranger & Nicholls), `T = We^0.4 t*`
//! (paper eq. 12), and Hsiang & Faeth (1992), paper eq. (11):
//! `d_cross,max/d0 = (d0/d_str,min)^0.5 = 1 + 0.19 We^0.5` (We < 100,
//! Oh < 0.1; a 3D law).

use serde::Serialize;

/// The numbers of one drop.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Numbers {
    pub we: f64,
    pub oh: f64,
    pub re: f64,
    pub tstar: f64,
    pub t_char: f64,
}

impl Numbers {
    /// From the gas density and viscosity, the liquid density, viscosity
    /// and σ, d0 and u0.
    pub fn new(rho_g: f64, mu_g: f64, rho_l: f64, mu_l: f64, sigma: f64, d0: f64, u0: f64) -> Self {
        let we = rho_g * u0 * u0 * d0 / sigma;
        let tstar = d0 * (rho_l / rho_g).sqrt() / u0;
        Numbers {
            we,
            oh: mu_l / (rho_l * sigma * d0).sqrt(),
            re: rho_g * u0 * d0 / mu_g,
            tstar,
            t_char: we.powf(0.4) * tstar,
        }
    }
}

/// Hsiang & Faeth (11): d_cross,max / d0.
pub fn hsiang_faeth_cross_max(we: f64) -> f64 {
    1.0 + 0.19 * we.sqrt()
}

/// Hsiang & Faeth (11): d_str,min / d0.
pub fn hsiang_faeth_str_min(we: f64) -> f64 {
    1.0 / hsiang_faeth_cross_max(we).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_weber_numbers_follow_from_d0_57_microns() {
        // Table 1 and the paper's quoted We: fuel 10 and 12, water 4.1 and 4.8
        let fuel = |u| Numbers::new(9.95, 3.4e-5, 825.0, 2.93e-3, 0.028, 57e-6, u);
        let water = |u| Numbers::new(9.95, 3.4e-5, 1000.0, 1.0e-3, 0.07, 57e-6, u);
        assert!((fuel(22.5).we - 10.2).abs() < 0.1, "{}", fuel(22.5).we);
        assert!((fuel(24.34).we - 12.0).abs() < 0.1, "{}", fuel(24.34).we);
        assert!((water(22.5).we - 4.1).abs() < 0.05, "{}", water(22.5).we);
        assert!((water(24.34).we - 4.8).abs() < 0.05, "{}", water(24.34).we);
        let n = fuel(22.5);
        assert!((n.t_char / n.tstar - n.we.powf(0.4)).abs() < 1e-12);
        // t* = d0 sqrt(825/9.95)/22.5
        assert!((n.tstar - 57e-6 * (825.0f64 / 9.95).sqrt() / 22.5).abs() < 1e-18);
    }

    #[test]
    fn hsiang_faeth_at_we_9() {
        // 1 + 0.19 * 3 = 1.57; d_str,min = 1/1.57²
        assert!((hsiang_faeth_cross_max(9.0) - 1.57).abs() < 1e-12);
        assert!((hsiang_faeth_str_min(9.0) - 1.0 / (1.57 * 1.57)).abs() < 1e-12);
    }
}
