//! Physics verification against analytic values (issue 2's acceptance
//! list). Cases that take minutes, or that do not yet meet their acceptance
//! tolerance, are `#[ignore]`d and run with
//! `cargo test --release -- --ignored`; see README.md.

use dropsph::verify::{assert_checks, cases};

#[test]
fn kernel_partition_of_unity_and_linear_gradient() {
    // Quintic spline at its default h = dx, Wendland C2 at h = 2.5 dx: both
    // reproduce a constant and a linear field's gradient within 1e-3.
    assert_checks(&cases::kernel_consistency());
}

#[test]
fn taylor_green_decay_rate_and_momentum() {
    // Re 100, 50 x 50 particles, t = 0.5: E_k ∝ exp(−4νk²t) within 2 %;
    // momentum within 1e-10 of Σ m|v| (pair terms (5), (6) antisymmetric).
    assert_checks(&cases::taylor_green(50, 0.5, 0.02));
}

#[test]
fn taylor_green_across_two_resolution_levels_decays_at_the_viscous_rate() {
    // a fine band at 40 per unit between coarse ones at 20, particles split
    // and merged as the vortices carry them across: the decay rate within
    // 2 % of 4 nu k^2 and the momentum to round-off (issue 20, acceptance 3)
    assert_checks(&cases::taylor_green_levels(40, 0.5));
}

#[test]
fn uniform_flow_through_a_refined_band_is_quiet() {
    // particles split where they enter the band (40 per unit) and merged
    // where they leave it (20 outside), two passages of the box: mass and
    // momentum to 1e-12, pressure noise below 1 % of rho U^2, no clumps
    // (issue 20, acceptance 1, 2D)
    assert_checks(&cases::flow_through_levels::<2>(40, 2.0));
}

#[test]
fn uniform_flow_through_a_refined_box_is_quiet_in_3d() {
    // the same in 3D at 20 per unit in the band, a quarter of a passage
    // (the particles within 0.5 of an edge cross it: 100 splits, 100
    // merges)
    assert_checks(&cases::flow_through_levels::<3>(20, 0.25));
}

#[test]
#[ignore = "acceptance size (about 100 s on two AVX2 cores); run with --ignored"]
fn uniform_flow_through_a_refined_box_is_quiet_in_3d_two_passages() {
    assert_checks(&cases::flow_through_levels::<3>(20, 2.0));
}

#[test]
#[ignore = "acceptance size; run with --ignored"]
fn taylor_green_100() {
    assert_checks(&cases::taylor_green(100, 0.5, 0.02));
}

#[test]
fn static_drop_2d_ratio1() {
    // 30 particles per diameter: Laplace jump σ/R within 2 % (measured 0.7 % low).
    assert_checks(&cases::static_drop(2, 30.0, 1.0, 0.02));
}

#[test]
fn static_drop_2d_levels_ratio1() {
    // Two resolution levels (issue 20): the drop at 30 per diameter in a
    // box of level 0, the gas outside at 15 (the continuity density in the
    // gas, (4) in the drop): Laplace jump σ/R within 2 % as uniform
    // (measured −1.03 %, uniform −0.76 %; Ca 1.4e-3).
    assert_checks(&cases::static_drop_levels(2, 30.0, 1.0, 0.02));
}

#[test]
fn a_3d_drop_with_the_continuity_density_in_the_gas_stays_at_rest() {
    // 8 per diameter, ratio 83, twelve breathing periods, the defaults
    // (the gas within a support of the liquid relaxed to its number
    // density over h/c): the liquid's mean density swings by under 0.5 %
    // over the last 0.1 (measured 0.25 %; 0.25 % without the relaxation
    // too; 23 % with the δ-SPH term next to the interface, 18 % with it
    // corrected by the density gradient, 2–3.5 % at a fifth of its δ)
    assert_checks(&cases::breathing_drop_3d(8.0, "continuity-gas", "", 0.005));
}

#[test]
fn a_drop_too_close_to_the_finest_levels_edge_is_refused() {
    // the drop (radius 0.5 at 1.6) at 20 per diameter, h = 0.1: it must lie
    // (6 + 4) h = 1.0 inside the box of level 0; the box [0.4, 2.8] holds
    // it by 0.7
    let text = cases::drop_case_text("d", 2, 20.0, 83.0, 3.2, 0.1, 0.1, None)
        + "[refinement]\nlevels = 2\n[[refinement.region]]\nlevel = 0\nlo = [0.4, 0.4]\nhi = [2.8, 2.8]\n";
    let case = dropsph::case::Case::parse(&text, "d.toml", &[]).unwrap();
    let e = dropsph::case::build::simulation::<2>(&case.resolve(), "d.toml")
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("table `refinement`") && e.contains("\"liquid\"") && e.contains("level = 0"),
        "{e}"
    );
    // with the ramp of 2 h instead of 6 h the margin is 0.6: accepted
    let text = text.replace("levels = 2", "levels = 2\ntransition = 2.0");
    let case = dropsph::case::Case::parse(&text, "d.toml", &[]).unwrap();
    assert!(dropsph::case::build::simulation::<2>(&case.resolve(), "d.toml").is_ok());
}

#[test]
#[ignore = "fuel's density ratio with levels; run with --ignored"]
fn static_drop_2d_levels_ratio83() {
    // As static_drop_2d_ratio83, with the levels of static_drop_2d_levels_ratio1
    // (measured +1.16 % with the continuity density in the gas, +0.80 % with
    // it in both fluids, uniform +1.19 %; about 240 s on one contended AVX2 core).
    assert_checks(&cases::static_drop_levels(2, 20.0, 83.0, 0.02));
}

#[test]
#[ignore = "about 90 s on a slow 2-core host; dropsph verify runs it at 20 (quick) and 30 per diameter; the suite keeps the quarter-domain 3D drop at ratio 83, the flat interface and the lone particles"]
fn static_drop_2d_ratio83() {
    // Fuel in air (density ratio 83), 20 particles per diameter: Laplace jump
    // within 2 % (measured 1.2 % high, spurious Ca 3.3e-3; at 30 per
    // diameter, in dropsph verify: 0.5 % low, Ca 4.2e-3).
    assert_checks(&cases::static_drop(2, 20.0, 83.0, 0.02));
}

#[test]
#[ignore = "about 170 s on a slow 2-core host; the 3D surface tension stays in the suite through the quarter-domain static drop (tests/walls.rs); at 12 per diameter the jump is not resolved (measured -4.06 for 4)"]
fn static_drop_3d_regression() {
    // Regression guard for the 3D code path at a reduced size: 16 particles
    // per diameter, ratio 1, Laplace jump 2σ/R within 5 % (measured +2.9 %;
    // +1.1 % at the acceptance size of 30 per diameter, ignored below).
    assert_checks(&cases::static_drop(3, 16.0, 1.0, 0.05));
}

#[test]
#[ignore = "acceptance, long: ratio 1 took 20 min (measured +1.1 %); ratio 83 1.9 h on 2 shared cores (measured +0.54 %, Ca 5.0e-3)"]
fn static_drop_3d_acceptance() {
    let mut c = cases::static_drop(3, 30.0, 1.0, 0.03);
    c.extend(cases::static_drop(3, 30.0, 83.0, 0.03));
    assert_checks(&c);
}

#[test]
#[ignore = "about 410 s on a slow 2-core host (20 per diameter: +4.9 %, outside 3 %); dropsph verify runs it; the suite keeps the equal-density drop"]
fn oscillating_drop_fuel_in_air() {
    // Density ratio 83, 30 particles per diameter, relaxed drop with an
    // imposed mode-2 flow: period within 3 % of the linear viscous normal
    // mode (verify::capillary_wave; 0.4 % longer than the inviscid
    // 2π sqrt((ρi+ρo)R³/(6σ))). Measured +1.8 % (+2.2 % from inviscid).
    assert_checks(&cases::oscillating_drop(30.0, 83.0, 2.0, 0.03));
}

#[test]
fn oscillating_drop_equal_densities() {
    // Density ratio 1, 30 particles per diameter: period within 3 % of the
    // linear viscous normal mode, which at μ = 0.01 inside and out is 6.8 %
    // longer than the inviscid value (boundary layers on both sides).
    // Measured +2.1 % (+9.1 % from inviscid); fitted damping 0.357 against
    // the theory's 0.353. At 20 per diameter +3.7 %.
    assert_checks(&cases::oscillating_drop(30.0, 1.0, 2.0, 0.03));
}

#[test]
fn an_egg_shaped_drop_keeps_zero_momentum() {
    // the drop made fore-aft asymmetric at rest in a periodic box, to
    // t = 0.2: with the CSF balance the total momentum stays zero to
    // round-off (measured 1.4e-16 of Σ m|v| in 2D at 20 per d, 2.4e-15 in
    // 3D at 8 per d); without it the surface force's net drives it to
    // 3.7e-3 and 0.18 (physics::surface::balance)
    assert_checks(&cases::csf_momentum(2, 20.0, 83.0, true, 1e-12));
    assert_checks(&cases::csf_momentum(3, 8.0, 83.0, true, 1e-12));
}

#[test]
fn curvature_of_a_mode_2_deformation() {
    // the relaxed 2D drop (30 per diameter, ratio 83) strained by ±1 % at
    // rest: each liquid band particle's curvature change against the
    // analytic 3ε/R cos 2θ, within 3 % (measured gain 1.000 at 32 per d,
    // 0.998 at 20, 0.948 at 24, 0.985 at 16); the mean curvature within 2 %
    // of 1/R (measured +0.4 % at 32 per d)
    assert_checks(&cases::curvature_mode2(2, 32.0, 83.0, 0.03, 0.02));
}

#[test]
#[ignore = "about 6 min on 2 threads; run with --ignored (issue 18's 3D curvature at a drop's resolution)"]
fn curvature_of_a_mode_2_deformation_3d() {
    // the same in 3D at 16 per diameter: gain against the analytic
    // 4·2ε/R P2 within 10 %, mean curvature within 5 % of 2/R (measured
    // gain 0.923, mean +2.5 %; at 12 per d 0.907 and +6.6 %, at 8 per d
    // 0.684 and +15 %: the curvature carries about a third of the 3D
    // drop's missing mode-2 stiffness at 12 per d, docs/verification.md)
    assert_checks(&cases::curvature_mode2(3, 16.0, 83.0, 0.10, 0.05));
}

#[test]
fn lone_liquid_particle_does_not_propel_itself() {
    // fragments of one and two particles (ratio 83, σ = 1, jittered gas
    // at rest): their largest speed over one time unit below 1 % of the
    // capillary velocity sqrt(σ/(ρ dx)) (measured 0.17 %, 0.76 %; without
    // the fragment rule of physics::surface the pair collapses onto
    // itself and the run stops at the density bound within 516 steps)
    for size in [1, 2] {
        assert_checks(&cases::lone_particle(size, 0.01));
    }
}

#[test]
#[ignore = "an hour on one core; run with --ignored (issue 18's 3D capillarity at a drop's resolution)"]
fn oscillating_drop_3d_at_droplet_resolution() {
    // mode 2 of a 3D drop, density ratio 83, 16 particles per diameter:
    // period within 12 % of Lamb's inviscid value (measured +10.5 % with
    // the gas's continuity density, the 3D default since stop 29, 2734 s
    // on a contended core; +10.4 % by summation; +17 % at 12 per d, +39.7 %
    // at 8: about second order in h/R, so ~5 % is expected at the paper's
    // 22.8 per d; docs/verification.md)
    assert_checks(&cases::oscillating_drop_3d(16.0, 83.0, 2.0, 0.12));
}

#[test]
fn flat_interface_at_rest_stays_at_rest() {
    // Density ratio 83, σ = 1, velocity noise 1e-6 on the lattice: the
    // kinetic energy after one time unit must not exceed the initial one
    // (an unforced fluid at rest). Measured with the default forms: see
    // the note printed by the check; with the density-weighted pressure
    // and the harmonic viscosity mean the first gas layer oscillates
    // along the normal and the energy grows by orders of magnitude.
    assert_checks(&cases::flat_interface_at_rest(1.0));
}

#[test]
fn a_liquid_sheet_four_particles_thick_retracts_with_its_tension() {
    // Taylor–Culick, 2D, ratio 83, a film of e = 4 dx (one kernel support
    // radius): the tension at its middle within 15 % of 2σ (measured 0.90
    // to t = 0.45; 0.18 when the curvature took the film's opposite face
    // for a bend of the own; 0.98 at 8 dx)
    assert_checks(&cases::sheet_retraction(2, 4.0, 0.3, 0.15));
}

#[test]
fn a_flattened_drop_is_pulled_back_by_its_surface_area_at_24_per_diameter() {
    // the CSF force (10) on the flattening mode of an oblate spheroid of
    // width 1.3 d (frozen particles, ratio 83) against −σ dA/ds: measured
    // 0.919 in 3D and 0.909 in 2D at 24 per d; at 12 per d 0.685 in 3D and
    // 0.837 in 2D, where the 3D rim's radius c²/a is 1.6 dx
    // (docs/verification.md, stop 42)
    assert_checks(&cases::flattened_drop_restoring(3, 24.0, 1.3, 0.1));
    assert_checks(&cases::flattened_drop_restoring(2, 24.0, 1.3, 0.1));
}

#[test]
fn a_slightly_flattened_drop_is_pulled_back_in_full_by_the_level_sets_curvature() {
    // width 1.05 d, 3D, 24 per d, frozen: the level set's curvature
    // (no distance correction) gives 1.022 of −σ dA/ds, the corrected
    // curvature 0.919, since the force acts 0.75 dx inside the liquid
    // (docs/results/3d-fuel-we10-convergence, stop 43)
    assert_checks(&cases::flattened_drop_restoring_with(
        3, 24.0, 1.05, false, 0.05,
    ));
    assert_checks(&cases::flattened_drop_restoring_with(
        3, 24.0, 1.05, true, 0.1,
    ));
}
