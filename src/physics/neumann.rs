//! The Neumann triangle: the static angles at a line where three fluids
//! meet (paper, "Modeling of the three fluid contact line", Figure 2).
//!
//! The three tensions pull along the three interfaces away from the line and
//! balance, `σ_12 t_12 + σ_13 t_13 + σ_23 t_23 = 0`, so they form a triangle
//! with sides σ_12, σ_13, σ_23. The angle θ_1 inside fluid 1, between its
//! interfaces 1|2 and 1|3, is π minus the triangle's angle opposite σ_23:
//!
//! `cos θ_1 = (σ_23² − σ_12² − σ_13²) / (2 σ_12 σ_13)`
//!
//! and likewise for θ_2, θ_3 (equivalently σ_23/sin θ_1 = σ_13/sin θ_2 =
//! σ_12/sin θ_3, θ_1 + θ_2 + θ_3 = 2π).
//!
//! **No triangle.** When one tension exceeds the sum of the other two, e.g.
//! air–water 0.07 > air–fuel 0.028 + fuel–water 0.0263, the spreading
//! coefficient of the third fluid, `S_2 = σ_13 − σ_12 − σ_23`, is positive:
//! replacing the 1|3 interface by a film of fluid 2 (two interfaces 1|2 and
//! 2|3) lowers the energy, so fluid 2 spreads over and engulfs fluid 3 and
//! no contact line is stable. The limit of the triangle as S_2 → 0⁺ is
//! θ_2 = 0, θ_1 = θ_3 = π (a film of zero angle); that limit is what
//! [`neumann_angles`] returns, flagged with the spreading fluid. The
//! normal correction (`physics::surface`) never holds an invented angle
//! there: the pairwise form imposes this limit, which drives the film; the
//! per-fluid form leaves such a line uncorrected, since the spreading
//! fluid's negative per-fluid tension already drives its film.

/// The angles inside each of three fluids at their common contact line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeumannAngles {
    /// θ_k inside fluid k (radians); they sum to 2π.
    pub theta: [f64; 3],
    /// `Some(k)` when no triangle exists and fluid k spreads between the
    /// other two (its spreading coefficient S_k > 0); the angles are then
    /// the limiting state θ_k = 0, the others π.
    pub spreading: Option<usize>,
}

/// Neumann angles from the three pair tensions `s12 = σ_12`, `s13`, `s23`
/// (all > 0).
pub fn neumann_angles(s12: f64, s13: f64, s23: f64) -> NeumannAngles {
    // tension opposite each fluid (the interface that fluid is not part of)
    // and the spreading coefficient S_k = σ_opp − (sum of k's two tensions)
    let opp = [s23, s13, s12];
    let own = [(s12, s13), (s12, s23), (s13, s23)];
    let mut spreading = None;
    let mut best = 0.0;
    for k in 0..3 {
        let s = opp[k] - own[k].0 - own[k].1;
        if s > best {
            best = s;
            spreading = Some(k);
        }
    }
    if let Some(k) = spreading {
        let mut theta = [std::f64::consts::PI; 3];
        theta[k] = 0.0;
        return NeumannAngles { theta, spreading };
    }
    let theta = std::array::from_fn(|k| {
        let (a, b) = own[k];
        ((opp[k] * opp[k] - a * a - b * b) / (2.0 * a * b))
            .clamp(-1.0, 1.0)
            .acos()
    });
    NeumannAngles {
        theta,
        spreading: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn equal_tensions_give_120_degrees() {
        let n = neumann_angles(1.0, 1.0, 1.0);
        for t in n.theta {
            assert!((t - 2.0 * PI / 3.0).abs() < 1e-12, "{t}");
        }
        assert_eq!(n.spreading, None);
    }

    #[test]
    fn unequal_tensions_match_the_sine_law() {
        // a 3-4-5 triangle of tensions: the triangle's angle opposite σ_23 = 5
        // is 90°, so θ_1 = 90°; opposite σ_13 = 4 it is asin(4/5), so
        // θ_2 = π − asin(0.8); θ_3 = π − asin(0.6)
        let n = neumann_angles(3.0, 4.0, 5.0);
        let want = [PI / 2.0, PI - 0.8f64.asin(), PI - 0.6f64.asin()];
        for k in 0..3 {
            assert!((n.theta[k] - want[k]).abs() < 1e-12, "{k}: {:?}", n.theta);
        }
        assert!((n.theta.iter().sum::<f64>() - 2.0 * PI).abs() < 1e-12);
        // σ_23 / sin θ_1 = σ_13 / sin θ_2 = σ_12 / sin θ_3
        let r = [
            5.0 / n.theta[0].sin(),
            4.0 / n.theta[1].sin(),
            3.0 / n.theta[2].sin(),
        ];
        assert!(
            (r[0] - r[1]).abs() < 1e-9 && (r[0] - r[2]).abs() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn air_fuel_water_has_no_triangle_and_fuel_spreads() {
        // fluids 0 air, 1 fuel, 2 water: σ_af = 0.028, σ_aw = 0.07, σ_fw = 0.0263
        let n = neumann_angles(0.028, 0.07, 0.0263);
        assert_eq!(n.spreading, Some(1));
        assert_eq!(n.theta, [PI, 0.0, PI]);
    }

    #[test]
    fn the_limit_of_spreading_is_continuous() {
        // just inside the triangle: θ_2 small, θ_1 and θ_3 near π
        let n = neumann_angles(1.0, 1.999, 1.0);
        assert_eq!(n.spreading, None);
        assert!(n.theta[1] < 0.1 && n.theta[0] > PI - 0.1 && n.theta[2] > PI - 0.1);
    }
}
