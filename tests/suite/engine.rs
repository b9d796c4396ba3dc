//! Conservation, determinism, case validation and output of the engine.

use dropsph::case::{Case, Resolved, build};
use dropsph::run::{RunOptions, run_case};
use dropsph::verify::cases;

fn drop_case(end: f64) -> Resolved {
    let text = cases::drop_case_text("drop", 2, 16.0, 10.0, 1.8, 0.1, end, None);
    Case::parse(&text, "drop", &[]).unwrap().resolve()
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("dropsph-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(out: &std::path::Path) -> RunOptions {
    RunOptions::quiet(out)
}

#[test]
fn mass_is_conserved_exactly_and_drop_momentum_drift_is_small() {
    let case = drop_case(0.2);
    let mut sim = build::simulation::<2>(&case, "drop").unwrap();
    let d0 = sim.diagnostics();
    sim.run_until(0.2).unwrap();
    let d1 = sim.diagnostics();
    assert_eq!(sim.p.n_owned, 29 * 29);
    // masses never change: the sum is bit-identical
    let m0: f64 = d0.per_phase.iter().map(|p| p.mass).sum();
    let m1: f64 = d1.per_phase.iter().map(|p| p.mass).sum();
    assert_eq!(m0, m1);
    // CSF is not pairwise antisymmetric: report the drift relative to Σ m|v|
    let mom = (d1.momentum[0].powi(2) + d1.momentum[1].powi(2)).sqrt();
    println!(
        "static drop momentum drift {mom:.3e}, sum m|v| {:.3e}",
        d1.abs_momentum
    );
    assert!(
        mom <= 1e-6 * d1.abs_momentum.max(1e-300) + 1e-12,
        "momentum drift {mom:e}"
    );
}

#[test]
fn same_case_twice_gives_identical_history() {
    let case = drop_case(0.02);
    let (a, b) = (tmp("det-a"), tmp("det-b"));
    run_case(&case, "drop", &opts(&a)).unwrap();
    run_case(&case, "drop", &opts(&b)).unwrap();
    let ha = std::fs::read(a.join("history.csv")).unwrap();
    let hb = std::fs::read(b.join("history.csv")).unwrap();
    assert!(ha.len() > 1000);
    assert_eq!(ha, hb);
    // the resolved case re-parses to itself
    let text = std::fs::read_to_string(a.join("case.toml")).unwrap();
    let back = Case::parse(&text, "case.toml", &[]).unwrap();
    assert_eq!(back.resolve(), case);
    // frames: the pvd lists them, the VTU carries all fields
    let pvd = dropsph::output::pvd::PvdWriter::from_existing(&a.join("frames.pvd")).unwrap();
    assert!(pvd.entries().len() >= 2);
    let last = a.join(&pvd.entries().last().unwrap().1);
    let rho = dropsph::output::vtu::read_vtu_field_f64(&last, "density").unwrap();
    assert_eq!(rho.len(), 29 * 29);
    for f in ["velocity", "pressure", "normal", "curvature"] {
        dropsph::output::vtu::read_vtu_field_f64(&last, f).unwrap();
    }
    dropsph::output::vtu::read_vtu_field_i32(&last, "fluid").unwrap();
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

fn refusal(text: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match Case::parse(text, "t.toml", &sets) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_cases_are_refused_with_file_and_key() {
    let good = cases::drop_case_text("drop", 2, 16.0, 10.0, 1.8, 0.1, 0.1, None);
    Case::parse(&good, "t.toml", &[]).unwrap();
    let text = good.replace("[initial]", "[initial]\ncolour = 3");
    let line = text.lines().position(|l| l == "colour = 3").unwrap() + 1;
    let e = refusal(&text, &[]);
    assert!(
        e.starts_with(&format!("t.toml:{line}: key `initial.colour`: unknown key")),
        "{e}"
    );
    // a misspelt key: its line and the key meant
    let text = good.replace("viscosity =", "viscosty =");
    let line = text
        .lines()
        .position(|l| l.starts_with("viscosty"))
        .unwrap()
        + 1;
    let e = refusal(&text, &[]);
    assert!(
        e.starts_with(&format!("t.toml:{line}: key `fluid[0].viscosty`"))
            && e.contains("did you mean `viscosity`?"),
        "{e}"
    );
    // a key set by --set has no line; the message says so
    let e = refusal(&good, &["fluid.1.density=-3"]);
    assert!(
        e.starts_with("t.toml: key `fluid[1].density`")
            && e.contains("allowed 1e-6")
            && e.contains("set by --set"),
        "{e}"
    );
    let e = refusal(&good, &["resolution.particles_per_diameter=4"]);
    assert!(e.contains("resolution") && e.contains("at least 8"), "{e}");
    let e = refusal(&good, &["case.dim=4"]);
    assert!(e.contains("case.dim"), "{e}");
    let e = refusal(&good, &["numerics.cfl=2"]);
    assert!(e.contains("numerics.cfl"), "{e}");
    let e = refusal(&good, &["numerics.kernl=\"quintic\""]);
    assert!(e.contains("kernl"), "{e}");
    // a missing σ for two fluids that touch is refused when the case is built
    let no_sigma = good.replace("\"gas-liquid\" = 1.0", "");
    let case = Case::parse(&no_sigma, "t.toml", &[]).unwrap().resolve();
    let e = match build::simulation::<2>(&case, "t.toml") {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("surface_tension") && e.contains("gas-liquid"),
        "{e}"
    );
}

#[test]
fn bad_walls_are_refused_with_the_key() {
    let good = cases::drop_case_text("drop", 2, 16.0, 10.0, 1.8, 0.1, 0.1, None)
        + "\n[[wall]]\nface = \"y-\"\n\n[[wall]]\nface = \"y+\"\n";
    let case = Case::parse(&good, "t.toml", &[]).unwrap().resolve();
    assert_eq!(case.domain.periodic, Some(vec![true, false]));
    // a wall on a periodic axis
    let e = refusal(&good, &["domain.periodic=[true, true]"]);
    assert!(e.contains("wall[0].face") && e.contains("periodic"), "{e}");
    // a non-periodic axis with an open face
    let e = refusal(&good, &["wall.1.face=\"x-\""]);
    assert!(e.contains("domain.periodic") && e.contains("x+"), "{e}");
    // a face wall moving through itself
    let e = refusal(&good, &["wall.0.velocity=[0.0, 1.0]"]);
    assert!(e.contains("wall[0].velocity") && e.contains("slide"), "{e}");
    let e = refusal(&good, &["wall.0.face=\"w+\""]);
    assert!(e.contains("wall[0].face") && e.contains("allowed"), "{e}");
    let e = refusal(&good, &["wall.0.change_time=1.0"]);
    assert!(e.contains("change_velocity"), "{e}");
    let e = refusal(&good, &["wall.0.sleep=true"]);
    assert!(e.contains("sleep"), "{e}");
    // a drop outside the domain: refused with the key
    let e = refusal(&good, &["region.0.center=[3.0, 0.9]"]);
    assert!(
        e.contains("region[0].center") && e.contains("outside"),
        "{e}"
    );
    // cut by a wall (a sessile drop, on purpose) or a periodic face (the
    // stamp does not wrap): a warning naming the region and the face
    let warned = |set: &str, face: &str| {
        let c = Case::parse(&good, "t.toml", &[set.into()])
            .unwrap()
            .resolve();
        assert!(
            c.warnings()
                .iter()
                .any(|w| w.contains("region[0]") && w.contains(&format!("face {face}"))),
            "{set}: {:?}",
            c.warnings()
        );
    };
    warned("region.0.center=[0.9, 0.3]", "y-");
    warned("region.0.center=[1.5, 0.9]", "x+");
    // a symmetry plane may cut it without a word
    let half = good.replace("[resolution]", "symmetry = [\"y-\"]\n\n[resolution]");
    let half = half.replace("[[wall]]\nface = \"y-\"\n", "");
    let c = Case::parse(&half, "t.toml", &["region.0.center=[0.9, 0.0]".into()])
        .unwrap()
        .resolve();
    assert!(
        !c.warnings().iter().any(|w| w.contains("region[0]")),
        "{:?}",
        c.warnings()
    );
}

#[test]
fn walls_are_filled_to_the_kernel_support() {
    // Each face wall has ceil(2h / spacing) layers (the lattice spacing is
    // dx stretched so that the box tiles exactly).
    let text = cases::drop_case_text("drop", 2, 16.0, 10.0, 1.8, 0.1, 0.1, None)
        + "\n[[wall]]\nface = \"y-\"\n\n[[wall]]\nface = \"y+\"\n";
    let case = Case::parse(&text, "t.toml", &[]).unwrap().resolve();
    let sim = build::simulation::<2>(&case, "t.toml").unwrap();
    let dx = case.resolution.dx.unwrap();
    let nx = (1.8 / dx).round() as usize;
    let spacing = 1.8 / nx as f64;
    let layers = (sim.model.kernel.support / spacing).ceil() as usize;
    let walls = sim.p.n_owned - sim.p.n_fluid();
    assert_eq!(walls, 2 * layers * nx);
    assert_eq!(sim.p.n_fluid(), nx * nx);
    // every wall particle lies beyond its face, within 4 dx of it
    for i in 0..sim.p.n_owned {
        let y = sim.p.x[i][1];
        if !sim.p.is_fluid(i) {
            let depth = layers as f64 * spacing;
            assert!((y < 0.0 && y > -depth) || (y > 1.8 && y < 1.8 + depth));
        }
    }
}

/// A 2D droplet channel narrower than 6 d0 is warned about (the drop
/// blocks it: docs/verification.md, stop 46); the default's 8 d0 is not.
#[test]
fn a_narrow_2d_droplet_channel_is_warned_about() {
    let text = include_str!("../../cases/default.toml");
    let warned = |sets: &[String]| {
        Case::parse(text, "default.toml", sets)
            .unwrap()
            .resolve()
            .warnings()
            .iter()
            .any(|w| w.contains("droplet.channel_height") && w.contains("blockage"))
    };
    assert!(!warned(&[]));
    assert!(warned(&["droplet.channel_height=4".into()]));
    assert!(!warned(&["droplet.channel_height=6".into()]));
}

#[test]
fn built_in_default_case_is_valid() {
    let text = include_str!("../../cases/default.toml");
    let case = Case::parse(text, "default.toml", &[]).unwrap().resolve();
    assert_eq!(case.case.dim, 2);
    // sound-speed rule: ρc² ≥ 100 P in every fluid; the air (which flows at
    // u0 after the load) has c ≥ 10 u0, and P ≥ ρ_air u0² (the drop's
    // speed is bounded by sqrt(P/ρ_fuel), so c_fuel ≥ 10 times it)
    let p = case.numerics.background_pressure;
    let u0 = case.droplet.as_ref().unwrap().u0;
    for f in &case.fluid {
        let c = f.sound_speed.unwrap();
        assert!(f.density * c * c >= 100.0 * p * (1.0 - 1e-12));
    }
    let air = &case.fluid[case.fluid_index("air").unwrap()];
    assert!(air.sound_speed.unwrap() >= 10.0 * u0 * (1.0 - 1e-12));
    assert!(p >= air.density * u0 * u0 * (1.0 - 1e-12));
}

/// Every lane implementation this CPU runs (portable, portable+fma, AVX2,
/// AVX-512) gives the same bits: density, the within-support list, the
/// own-fluid pressures of the split form, and every particle's
/// acceleration, on a three-fluid lens (periodic, contact
/// lines), on the default droplet channel (walls, inlet, outlet), on it
/// with the continuity density in the gas, uniform and with two levels,
/// and on the 3D benchmark drop (16³ particles).
#[test]
fn lane_implementations_agree_bit_for_bit() {
    let lens = dropsph::verify::contact::lens_text(2, 16.0, [1.0, 1.0, 1.0], 1.0, true);
    let default = include_str!("../../cases/default.toml");
    lane_bits::<2>("lens", &lens, &[]);
    lane_bits::<2>("default", default, &[]);
    let gas = "numerics.density=continuity-gas".to_string();
    lane_bits::<2>(
        "default, continuity-gas",
        default,
        std::slice::from_ref(&gas),
    );
    let levels = [
        gas,
        "droplet.levels=2".into(),
        "droplet.position=4.0".into(),
    ];
    lane_bits::<2>("default, continuity-gas, two levels", default, &levels);
    lane_bits::<3>("bench-3d", &dropsph::bench::case_text(16), &[]);
}

/// Five steps of a case (with the `--set` overrides `set`), then each lane
/// implementation's density, continuity, normal, own-pressure and force
/// passes from the same state, compared bit for bit with the portable
/// ones.
fn lane_bits<const D: usize>(name: &str, text: &str, set: &[String]) {
    use dropsph::particles::HaloFields;
    use dropsph::physics::{density, forces, surface};
    use dropsph::simd::Impl;
    let case = Case::parse(text, name, set).unwrap().resolve();
    let mut sim = build::simulation::<D>(&case, name).unwrap();
    for _ in 0..5 {
        sim.step(None).unwrap();
    }
    let impls = Impl::all_available();
    let mut out = Vec::new();
    for &lanes in &impls {
        let mut p = sim.p.clone();
        let (list, mut near) = (&sim.search.list, sim.search.near.clone());
        density::density_pass_with(&mut p, list, &mut near, &sim.model, lanes);
        density::continuity_pass_with(&mut p, &near, &sim.model, sim.dt, lanes);
        dropsph::parallel::refresh_halo(&mut p, HaloFields::Thermo);
        if !sim.model.walls.is_empty() {
            dropsph::physics::wall_pass::wall_pass(&mut p, &near, &sim.model);
            dropsph::parallel::refresh_halo(&mut p, HaloFields::Wall);
        }
        if sim.model.pressure_form == dropsph::physics::pressure::PressureForm::Split {
            dropsph::physics::pressure::own_pressure_pass_with(&mut p, &near, &sim.model, lanes);
        }
        surface::normal_pass_with(&mut p, &near, &sim.model, lanes);
        dropsph::parallel::refresh_halo(&mut p, HaloFields::Normals);
        forces::force_pass_with(&mut p, &near, &sim.model, lanes);
        let n = p.n_owned;
        let bits: Vec<u64> = p.rho[..n]
            .iter()
            .chain(p.a[..n].iter().flatten())
            .chain(p.curv[..n].iter())
            .chain(p.normal[..n * p.nphase].iter().flatten())
            .chain(p.nmag[..n * p.nphase].iter())
            .chain(p.cfrac[..n * p.nphase].iter())
            .chain(p.p_own[..n].iter())
            .map(|f| f.to_bits())
            .collect();
        out.push((bits, near.entries()));
    }
    let (ref_bits, ref_near) = &out[0];
    assert!(ref_bits.iter().all(|&b| f64::from_bits(b).is_finite()));
    // a fresh pass reproduces the run's own neighbour counts
    assert!(*ref_near > 0 && *ref_near < sim.search.list.entries());
    for (k, (bits, near)) in out.iter().enumerate().skip(1) {
        assert_eq!(
            near,
            ref_near,
            "{name}: {} within-support entries",
            impls[k].name()
        );
        let diff = bits.iter().zip(ref_bits).filter(|(a, b)| a != b).count();
        assert_eq!(
            diff,
            0,
            "{name}: {} values differ from the portable loops",
            impls[k].name()
        );
    }
    eprintln!(
        "{name}: {} particles, lanes compared: {:?}",
        sim.p.n_owned,
        impls.iter().map(|i| i.name()).collect::<Vec<_>>()
    );
}

#[test]
fn bad_ball_obstacles_are_refused_with_the_key() {
    let good = cases::drop_case_text("drop", 2, 16.0, 10.0, 1.8, 0.1, 0.1, None)
        + "\n[[wall]]\nname = \"ball\"\ncenter = [0.4, 0.4]\nradius = 0.1\n";
    Case::parse(&good, "t.toml", &[]).unwrap();
    let e = refusal(&good, &["wall.0.center=[2.5, 0.4]"]);
    assert!(
        e.contains("wall[0].center") && e.contains("in the domain"),
        "{e}"
    );
    let e = refusal(&good, &["wall.0.radius=-0.1"]);
    assert!(e.contains("wall[0].radius"), "{e}");
    let e = refusal(&good.replace("radius = 0.1\n", ""), &[]);
    assert!(e.contains("wall[0]") && e.contains("radius"), "{e}");
    let e = refusal(&good, &["wall.0.face=\"y-\""]);
    assert!(e.contains("wall[0]"), "{e}");
}

#[test]
fn an_inlet_ramp_rises_smoothly_and_bad_ramps_are_refused() {
    use dropsph::verify::drag::{Channel, circle_channel_text};
    let ch = Channel {
        width: 8.0,
        upstream: 3.0,
        downstream: 5.0,
    };
    let good = circle_channel_text(20.0, 8, ch, 1.0);
    let e = refusal(&good, &["open.1.ramp_time=1.0"]);
    assert!(
        e.contains("open[1].ramp_time") && e.contains("inlet"),
        "{e}"
    );
    let e = refusal(&good, &["open.0.ramp_time=-1.0"]);
    assert!(e.contains("open[0].ramp_time"), "{e}");
    let e = refusal(
        &good,
        &[
            "open.0.ramp_time=2.0",
            "open.0.change_time=1.0",
            "open.0.change_velocity=[2.0, 0.0]",
        ],
    );
    assert!(
        e.contains("open[0].change_time") && e.contains("ramp"),
        "{e}"
    );
    let case = Case::parse(&good, "t.toml", &["open.0.ramp_time=2.0".into()])
        .unwrap()
        .resolve();
    let sim = build::simulation::<2>(&case, "t.toml").unwrap();
    let inlet = &sim.open.specs[0];
    // u(t) = U (1 − cos(π t/T))/2: 0 at the start, U/2 at T/2, U from T on
    for (t, u) in [(0.0, 0.0), (1.0, 0.5), (2.0, 1.0), (5.0, 1.0)] {
        assert!(
            (inlet.velocity_at(t, &[0.0, 2.0])[0] - u).abs() < 1e-15,
            "u({t})"
        );
    }
}

#[test]
fn a_parabolic_inlet_is_the_laminar_profile_between_walls_and_needs_them() {
    use dropsph::verify::drag::{Channel, circle_channel_text, schafer_turek_text};
    let good = schafer_turek_text(5, 2.0);
    let case = Case::parse(&good, "t.toml", &[]).unwrap().resolve();
    let sim = build::simulation::<2>(&case, "t.toml").unwrap();
    let inlet = &sim.open.specs[0];
    // u = U 4 s (1 − s) across the 0.41 channel, U = 0.3 from the ramp's end
    for (y, u) in [(0.0, 0.0), (0.41 / 4.0, 0.225), (0.205, 0.3), (0.41, 0.0)] {
        let v = inlet.velocity_at(1.5, &[0.0, y]);
        assert!((v[0] - u).abs() < 1e-15 && v[1] == 0.0, "u({y}) = {v:?}");
    }
    assert!((inlet.velocity_at(0.5, &[0.0, 0.205])[0] - 0.15).abs() < 1e-15);
    let e = refusal(&good, &["open.1.profile=\"parabolic\""]);
    assert!(e.contains("open[1].profile") && e.contains("inlet"), "{e}");
    let e = refusal(&good, &["open.0.profile=\"cubic\""]);
    assert!(e.contains("profile") || e.contains("cubic"), "{e}");
    // the circle channel's lower face is a symmetry plane, not a wall
    let ch = Channel {
        width: 8.0,
        upstream: 3.0,
        downstream: 5.0,
    };
    let e = refusal(
        &circle_channel_text(20.0, 8, ch, 1.0),
        &["open.0.profile=\"parabolic\""],
    );
    assert!(e.contains("open[0].profile") && e.contains("\"y-\""), "{e}");
}

/// The partition form of (4) (`numerics.interface_density = "partition"`)
/// is (4) where the gas and the drop lie on one lattice: the 3D quarter
/// fuel drop as stamped, every liquid particle next to the gas within
/// 1e-12 of its number density.
#[test]
fn the_partition_density_is_the_number_density_on_one_lattice() {
    use dropsph::particles::HaloFields;
    use dropsph::physics::density;
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper/fuel-u22.5.toml"),
    )
    .unwrap();
    let set: Vec<String> = [
        "droplet.resolution=8",
        "droplet.symmetry=quarter",
        "droplet.channel_length=4.0",
        "droplet.channel_height=4.0",
        "droplet.position=2.0",
        "numerics.interface_density=partition",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let case = Case::parse(&text, "fuel", &set).unwrap().resolve();
    let sim = build::simulation::<3>(&case, "fuel").unwrap();
    assert!(sim.model.partition);
    let mut p = sim.p.clone();
    let (list, mut near) = (&sim.search.list, sim.search.near.clone());
    density::density_pass(&mut p, list, &mut near, &sim.model);
    dropsph::parallel::refresh_halo(&mut p, HaloFields::Thermo);
    let number = p.rho.clone();
    density::partition_pass(&mut p, &near, &sim.model);
    let (mut worst, mut next_to_gas) = (0.0f64, 0);
    for (i, rho_number) in number.iter().enumerate().take(p.n_owned) {
        if p.phase[i] == 1 && p.kind[i] == dropsph::particles::FLUID {
            if near.of(i).iter().any(|&j| p.phase[j as usize] == 0) {
                next_to_gas += 1;
            }
            worst = worst.max((p.rho[i] / rho_number - 1.0).abs());
        }
    }
    assert!(
        next_to_gas > 30,
        "{next_to_gas} liquid particles next to the gas"
    );
    assert!(worst < 1e-12, "partition against number density: {worst:e}");
}
