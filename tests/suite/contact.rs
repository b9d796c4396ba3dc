//! Three fluids (issue 5): the liquid lens at its Neumann angles, fuel
//! engulfing water in air (no Neumann triangle), and a water-in-fuel drop
//! at rest keeping its water away from the air. Nondimensional cases of
//! `dropsph::verify::contact`; the Neumann function itself is unit-tested in
//! `physics::neumann`.

use dropsph::verify::{assert_checks, contact};

#[test]
fn lens_equal_tensions_meets_at_120_degrees() {
    // 2D, 16 per lens diameter, from a disc (90° at the start): the three
    // angles within 5 % of 120° (measured +2.6 %, +0.4 %, -3.0 %; dropsph
    // verify runs 24 and 32 per diameter)
    assert_checks(&contact::lens(2, 16.0, [1.0, 1.0, 1.0], 4.0, 0.05, true));
}

#[test]
fn lens_unequal_tensions_meets_at_its_neumann_angles() {
    // σ lens-top 1, lens-bottom 0.8, top-bottom 1.2: Neumann angles 97.2°
    // (lens), 138.6° (top), 124.2° (bottom), each within 5 % at 16 per
    // diameter (measured +2.2 %, -1.1 %, -0.5 %)
    assert_checks(&contact::lens(2, 16.0, [1.0, 0.8, 1.2], 4.0, 0.05, true));
}

#[test]
#[ignore = "3D lens, 16 per diameter, 74k particles: 25 min on 2 shared cores; measured 118.5/120.8/120.7 deg"]
fn lens_3d_equal_tensions() {
    // within 8 % of 120° each
    assert_checks(&contact::lens(3, 16.0, [1.0, 1.0, 1.0], 4.0, 0.08, true));
}

#[test]
#[ignore = "30 per diameter, about 110 s on a slow 2-core host (the 20 per diameter test below runs in the suite); dropsph verify runs it"]
fn fuel_engulfs_water_in_air_2d() {
    // the paper's tensions: the water-air contact falls below 5 % of its
    // initial length and stays there (last third of the run)
    assert_checks(&contact::engulf(2, 30.0, 0.6, 6.0, 0.05, true));
}

#[test]
fn fuel_engulfs_water_in_air_2d_at_20_per_diameter() {
    // the water drop 12 particles across: imposing the limiting angles at
    // the line (no Neumann triangle) stalled the film here (24 % of the
    // contact left over the last third); the per-fluid drive alone covers
    // the water (0 from t = 4)
    assert_checks(&contact::engulf(2, 20.0, 0.6, 6.0, 0.05, true));
}

#[test]
#[ignore = "3D engulfing, 24 per diameter, 166k particles, to t = 9: about an hour on 2 cores"]
fn fuel_engulfs_water_in_air_3d() {
    // the water-air contact below 5 % of its initial 676 particles over
    // the last third (t = 6 to 9); at 20/d it stayed at 5.7-5.9 % from
    // t = 4.4 to 6 (20 of the 27 left were stray water particles the
    // closing film left in the fuel surface)
    assert_checks(&contact::engulf(3, 24.0, 0.6, 9.0, 0.05, true));
}

#[test]
#[ignore = "two runs at 20 per diameter, about 210 s on a slow 2-core host; dropsph verify runs them at 30 per diameter"]
fn water_in_fuel_at_rest_keeps_its_water_inside() {
    // the paper's density, viscosity and tension ratios, φ = 0.23, 20 per
    // diameter, 5.7 capillary times: no water particle touches air,
    // centred and with only two particle spacings of fuel on one side
    assert_checks(&contact::wif_at_rest(2, 20.0, None, 2.0, 0));
    assert_checks(&contact::wif_at_rest(2, 20.0, Some(2.0), 2.0, 0));
}

#[test]
#[ignore = "three 2D drops at 30 per diameter, 5 min on 2 cores; the numbers are in docs/results/water-in-fuel-2d"]
fn fuel_water_and_water_in_fuel_drops_ring_at_their_frequencies() {
    use contact::OscillatingDrop::*;
    // mode-2 period against the inviscid theory: fuel and water at the
    // paper's viscosities within 5 % (measured +3.3 %, +2.9 %); the
    // compound drop's slow (in-phase) mode at a tenth of the viscosities,
    // where the fuel shell's boundary layer (0.035 d0) is thin against the
    // shell (0.26 d0), within 6 % (measured +5.0 %; at the paper's
    // viscosities the measured period is 11 % shorter than this theory)
    assert_checks(&contact::drop_oscillation(30.0, Fuel, 1.0, 3.0, 0.05));
    assert_checks(&contact::drop_oscillation(30.0, Water, 1.0, 3.0, 0.05));
    assert_checks(&contact::drop_oscillation(
        30.0,
        WaterInFuel,
        0.1,
        3.0,
        0.06,
    ));
}
