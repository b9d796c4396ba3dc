//! The wall repulsion of Monaghan (1994), as in the paper: a fluid particle
//! closer than `r0` to a wall particle is accelerated along the line
//! between them by `D [(r0/r)^12 − (r0/r)^4] (x_i − x_j)/r²` with
//! `D = s c_i²` (`numerics.wall_repulsion_strength` s, default 1; `r0 =
//! numerics.wall_repulsion_distance` times the pair's mean lattice spacing,
//! default 0.75: below the resting fluid–wall distance, so the resting
//! lattice never feels it). Measured: with r0 = 0.5 dx the sudden start of
//! the 3D open channel (22.5 m/s) drove 4 particles into the concave edges
//! where two walls meet the inlet (the extrapolated wall pressure there
//! lags the compression wave by ~20 %, so the edge sucks fluid in at
//! 10 m/s); with 0.75 dx none cross, and the channel flows are unchanged.
//! The pair term that adds it is [`super::forces::wall_terms`].

/// Acceleration coefficient of the Monaghan (1994) repulsion: `a_i = s (x_i −
/// x_j)` for a pair at distance `r` (zero beyond `r0`).
#[inline(always)]
pub fn repulsion(r2: f64, r0: f64, strength: f64) -> f64 {
    if r2 >= r0 * r0 || r2 == 0.0 {
        return 0.0;
    }
    let q2 = r0 * r0 / r2;
    let q4 = q2 * q2;
    let q12 = q4 * q4 * q4;
    strength * (q12 - q4) / r2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repulsion_vanishes_at_r0_and_repels_inside() {
        assert_eq!(repulsion(1.0, 1.0, 1.0), 0.0);
        assert!(repulsion(0.81, 1.0, 1.0) > 0.0);
        assert_eq!(repulsion(1.21, 1.0, 1.0), 0.0);
    }
}
