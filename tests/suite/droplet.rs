//! The droplet experiment (issue 4): stamp, relaxation, the response to the
//! sudden load, the presets, and refused parameters.

use dropsph::case::{Case, build};
use dropsph::measure::droplet::DropletMonitor;
use dropsph::verify::droplet::{fuel_drop_2d_text, run_droplet_2d};

fn refusal(text: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    refusal_of(text, &sets)
}

fn refusal_of(text: &str, sets: &[String]) -> String {
    match Case::parse(text, "d.toml", sets) {
        Ok(_) => panic!("accepted {sets:?}"),
        Err(e) => e.to_string(),
    }
}

/// Liquid volume of the stamped drop at t = 0 relative to the sphere's.
fn stamp_volume(dim: usize, ppd: f64) -> f64 {
    let text = fuel_drop_2d_text(5.0, ppd, 1e-6, 0.1);
    let sets = [
        format!("case.dim={dim}"),
        "droplet.channel_height=2.0".into(),
        "droplet.channel_length=3.0".into(),
        "droplet.position=1.5".into(),
    ];
    let case = Case::parse(&text, "d.toml", &sets).unwrap().resolve();
    let mut mon = DropletMonitor::new(&case).unwrap();
    match dim {
        2 => {
            let sim = build::simulation::<2>(&case, "d.toml").unwrap();
            mon.row(&sim)[7]
        }
        _ => {
            let sim = build::simulation::<3>(&case, "d.toml").unwrap();
            mon.row(&sim)[7]
        }
    }
}

#[test]
fn stamp_volume_within_2_percent() {
    // the lattice points inside the sphere, each of volume 1/ΣW: 2D and 3D
    // at 16, 20 and 24 particles per diameter
    for dim in [2, 3] {
        for ppd in [16.0, 20.0, 24.0] {
            let v = stamp_volume(dim, ppd);
            println!("stamp {dim}D ppd {ppd}: volume ratio {v:.4}");
            assert!((v - 1.0).abs() < 0.02, "{dim}D ppd {ppd}: {v}");
        }
    }
}

#[test]
#[ignore = "about 65 s on a slow 2-core host; the default case's short test checks the same at 12 per diameter"]
fn relaxed_drop_is_round_and_responds_to_the_load() {
    // We = 2 at 10 per diameter: after 2e-5 s at rest the aspect ratio is
    // within 2 % of 1; after the load d_cross grows and d_str shrinks
    let (s, rows) = run_droplet_2d(&fuel_drop_2d_text(2.0, 10.0, 2e-5, 1.0), 20);
    println!("{s:#?}");
    assert!(
        (s.aspect_ratio_at_load - 1.0).abs() < 0.02,
        "{}",
        s.aspect_ratio_at_load
    );
    let at_load = rows.iter().find(|r| r[0] >= 0.0).unwrap();
    let last = rows.last().unwrap();
    assert!(last[0] > 0.9, "{last:?}");
    assert!(
        last[2] > at_load[2] * 1.1,
        "d_cross did not grow: {at_load:?} → {last:?}"
    );
    assert!(
        last[1] < at_load[1] * 0.95,
        "d_str did not shrink: {at_load:?} → {last:?}"
    );
}

#[test]
#[ignore = "three runs to 2 t*, about 240 s on a slow 2-core host; run with --ignored"]
fn cross_stream_maximum_grows_with_weber_number() {
    // 2D at low We (DESIGN.md: a planar drop flattens into a sheet at
    // We ≈ 10), 8 per diameter: the first maximum of d_cross for We = 0.5,
    // 1, 1.5 must increase, and each must be a maximum inside the run
    let mut last = 0.0;
    for we in [0.5, 1.0, 1.5] {
        let (s, _) = run_droplet_2d(&fuel_drop_2d_text(we, 8.0, 2e-5, 2.0), 40);
        println!(
            "We {we}: d_cross,max/d0 {:.3} at t/t* {:.2}, d_str,min/d0 {:.3}",
            s.d_cross_max_over_d0, s.t_cross_max_over_tstar, s.d_str_min_over_d0
        );
        assert!(
            s.cross_max_is_interior,
            "We {we}: no maximum inside the run"
        );
        assert!(
            s.d_cross_max_over_d0 > last,
            "We {we}: {} ≤ {last}",
            s.d_cross_max_over_d0
        );
        last = s.d_cross_max_over_d0;
    }
}

#[test]
fn paper_presets_have_the_quoted_weber_numbers() {
    // the 14 presets of cases/paper parse; We as quoted: fuel 10 and 12,
    // water 4.1 and 4.8 (d0 = 57 µm)
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/paper");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let case = Case::load(&path, &[]).unwrap().resolve();
        let mon = DropletMonitor::new(&case).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let expected = match (name.starts_with("water"), name.contains("24.34")) {
            (false, false) => 10.2,
            (false, true) => 12.0,
            (true, false) => 4.1,
            (true, true) => 4.8,
        };
        assert!(
            (mon.numbers.we - expected).abs() < 0.1,
            "{name}: We {}",
            mon.numbers.we
        );
        assert_eq!(case.case.dim, 3);
        n += 1;
    }
    assert_eq!(n, 14);
}

#[test]
fn bad_droplet_parameters_are_refused_with_the_key() {
    let good = fuel_drop_2d_text(2.0, 10.0, 2e-5, 1.0);
    Case::parse(&good, "d.toml", &[]).unwrap();
    // a drop larger than the channel
    let e = refusal(&good, &["droplet.channel_height=0.9"]);
    assert!(e.contains("droplet.channel_height"), "{e}");
    let e = refusal(&good, &["droplet.position=7.9"]);
    assert!(e.contains("droplet.position"), "{e}");
    // with a third fluid for an inclusion
    let three =
        format!("{good}\n[[fluid]]\nname = \"water\"\ndensity = 1000.0\nviscosity = 1e-3\n");
    let with = |extra: &[&str]| -> Vec<String> {
        [
            "droplet.inclusion.fluid=\"water\"",
            "droplet.resolution=18.0",
        ]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect()
    };
    let parse = |sets: Vec<String>| match Case::parse(&three, "d.toml", &sets) {
        Ok(_) => panic!("accepted {sets:?}"),
        Err(e) => e.to_string(),
    };
    Case::parse(&three, "d.toml", &with(&["droplet.inclusion.phi=0.23"])).unwrap();
    let e = parse(with(&["droplet.inclusion.phi=1.2"]));
    assert!(
        e.contains("droplet.inclusion.phi") && e.contains("(0, 1)"),
        "{e}"
    );
    let e = parse(with(&["droplet.inclusion.phi=0.0"]));
    assert!(e.contains("droplet.inclusion.phi"), "{e}");
    let e = parse(with(&[
        "droplet.inclusion.phi=0.23",
        "droplet.inclusion.placement=\"sideways\"",
    ]));
    assert!(
        e.contains("droplet.inclusion.placement") && e.contains("downstream"),
        "{e}"
    );
    let e = parse(with(&[
        "droplet.inclusion.phi=0.23",
        "droplet.inclusion.offset=1e-4",
    ]));
    assert!(e.contains("droplet.inclusion.offset"), "{e}");
    // an inclusion too small for the resolution names droplet.resolution
    let e = parse(with(&["droplet.inclusion.phi=0.05"]));
    assert!(e.contains("droplet.resolution"), "{e}");
    let e = refusal(&good, &["droplet.liquid=\"oil\""]);
    assert!(e.contains("droplet.liquid") && e.contains("oil"), "{e}");
    let e = refusal(&good, &["droplet.colour=1"]);
    assert!(e.contains("colour"), "{e}");
}

#[test]
fn sweep_runs_resumes_and_combines() {
    // two very short 2D cases; the second invocation runs nothing again
    let dir = std::env::temp_dir().join(format!("dropsph_sweep_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let base = dir.join("base.toml");
    std::fs::write(
        &base,
        fuel_drop_2d_text(2.0, 8.0, 1e-6, 0.05).replace(
            "frame_interval = 0.0",
            "frame_interval = 0.0\nhistory_interval = 1e-6",
        ),
    )
    .unwrap();
    let sweep = dir.join("s.toml");
    std::fs::write(
        &sweep,
        "[sweep]\nname = \"t\"\nbase = \"base.toml\"\n\n[[sweep.case]]\nname = \"a\"\nwe = 1.0\n\n[[sweep.case]]\nname = \"b\"\nwe = 2.0\noh = 0.05\n",
    )
    .unwrap();
    let out = dir.join("out");
    let exe = env!("CARGO_BIN_EXE_dropsph");
    let run = || {
        std::process::Command::new(exe)
            .args([
                "sweep",
                sweep.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    let o = run();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    let we_col = header.iter().position(|h| *h == "we").unwrap();
    let we: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(we_col).unwrap().parse().unwrap())
        .collect();
    assert!(
        (we[0] - 1.0).abs() < 1e-9 && (we[1] - 2.0).abs() < 1e-9,
        "{we:?}"
    );
    let oh_col = header.iter().position(|h| *h == "oh").unwrap();
    let oh: f64 = lines[2].split(',').nth(oh_col).unwrap().parse().unwrap();
    assert!((oh - 0.05).abs() < 1e-9, "{oh}");
    // each run's plot and report, and the sweep's figures, are PNG files
    for f in [
        "a/plots/deformation.png",
        "b/plots/deformation.png",
        "plots/fig7a_cross_max.png",
        "plots/fig7b_str_min.png",
        "plots/fig8a_cross_tstar.png",
        "plots/fig8b_cross_T.png",
        "plots/fig9a_str_tstar.png",
        "plots/fig9b_str_T.png",
    ] {
        let b = std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(&b[1..4], b"PNG", "{f}");
        // and an SVG beside each
        let svg = std::fs::read_to_string(out.join(f).with_extension("svg"))
            .unwrap_or_else(|e| panic!("{f} as svg: {e}"));
        assert!(svg.starts_with("<svg"), "{f}");
    }
    let md = std::fs::read_to_string(out.join("a/report.md")).unwrap();
    assert!(
        md.contains("Hsiang & Faeth") && md.contains("| We | 1.0000 |"),
        "{md}"
    );
    let stamp = std::fs::metadata(out.join("a/summary.json"))
        .unwrap()
        .modified()
        .unwrap();
    let o = run();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("a finished before, skipped"));
    assert_eq!(
        std::fs::metadata(out.join("a/summary.json"))
            .unwrap()
            .modified()
            .unwrap(),
        stamp
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_presets_are_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/sweeps");
    for f in [
        "hsiang-faeth.toml",
        "hsiang-faeth-2d.toml",
        "water-in-fuel-2d.toml",
    ] {
        let (_, jobs) =
            dropsph::sweep::plan(&dir.join(f), &std::env::temp_dir().join("never"), &[]).unwrap();
        assert!(jobs.len() >= 6, "{f}");
    }
}

#[test]
fn relaxation_ends_when_the_kinetic_energy_has_decayed() {
    // relax_ke: the load comes once the stamp's spurious kinetic energy has
    // risen above 1e-4 of the surface energy and fallen below it again,
    // before the longest relaxation (relax_time); the drop is round then
    let text = fuel_drop_2d_text(2.0, 10.0, 5e-5, 0.2)
        .replace("load_duration", "relax_ke = 1e-4\nload_duration");
    let (s, _) = run_droplet_2d(&text, 10);
    println!("load at {:e} s", s.load_time_s);
    assert!(
        s.load_time_s > 0.0 && s.load_time_s < 5e-5,
        "{}",
        s.load_time_s
    );
    assert!(
        (s.aspect_ratio_at_load - 1.0).abs() < 0.02,
        "{}",
        s.aspect_ratio_at_load
    );
    // the inlet switched with the load: the drop moved downstream after it
    assert!(s.drag_coefficient > 0.0, "{}", s.drag_coefficient);
}

/// The built-in default case (the README's first command, `dropsph run`
/// with no case), with `sets` on top, run into a fresh folder: the folder
/// and its summary.json.
fn run_default_case(tag: &str, sets: &[String]) -> (std::path::PathBuf, serde_json::Value) {
    use dropsph::run::{RunOptions, run_case};
    let text = include_str!("../../cases/default.toml");
    let case = Case::parse(text, "default.toml", sets).unwrap().resolve();
    let out = std::env::temp_dir().join(format!("dropsph-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_case(&case, "default.toml", &RunOptions::quiet(&out)).unwrap();
    let s =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (out, s)
}

fn num(s: &serde_json::Value, k: &str) -> f64 {
    s[k].as_f64().unwrap_or_else(|| panic!("summary.json: {k}"))
}

/// The default case through its relaxation and 0.6 t* of the load (0.46 of
/// its length): the drop round and whole at the load (issue 4: aspect
/// ratio and volume within 2 %), then wider across the stream and shorter
/// along it; the report and a reference curve drawn. About 100 s on a slow
/// 2-core host; the whole run is the ignored test below.
#[test]
fn built_in_default_case_is_round_at_the_load_and_flattens_after_it() {
    // the load at t* (2.3068e-5 s) after the start
    let tstar = 57e-6 / 22.5 * (825.0f64 / 9.95).sqrt();
    let (out, s) = run_default_case(
        "default-short",
        &[format!("case.end_time={:e}", 1.6 * tstar)],
    );
    let n = |k: &str| num(&s, k);
    eprintln!(
        "default case to 0.6 t*: aspect {:.4}, volume {:.4} at the load; d_cross,max {:.3} d0, d_str,min {:.3} d0",
        n("aspect_ratio_at_load"),
        n("volume_ratio_at_load"),
        n("d_cross_max_over_d0"),
        n("d_str_min_over_d0")
    );
    assert!((n("aspect_ratio_at_load") - 1.0).abs() < 0.02);
    assert!((n("volume_ratio_at_load") - 1.0).abs() < 0.02);
    assert!(
        n("d_cross_max_over_d0") > 1.1,
        "the drop widens across the stream"
    );
    assert!(n("d_str_min_over_d0") < 0.95, "and shortens along it");
    // the moment diameters: 1 for the relaxed disc at the load (its area
    // within 2 %), then the body widens and flattens as its extents do
    let hist = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = hist.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |k: &str| head.iter().position(|h| *h == k).unwrap();
    let (t, ms, mc) = (
        col("t_over_tstar"),
        col("d_str_moment_over_d0"),
        col("d_cross_y_moment_over_d0"),
    );
    let at_load: Vec<f64> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .find(|r| r[t] >= 0.0)
        .unwrap();
    eprintln!(
        "moment diameters at the load: d_str {:.4}, d_cross {:.4}; max d_cross {:.3}, min d_str {:.3}",
        at_load[ms],
        at_load[mc],
        n("d_cross_moment_max_over_d0"),
        n("d_str_moment_min_over_d0")
    );
    assert!((at_load[ms] - 1.0).abs() < 0.02 && (at_load[mc] - 1.0).abs() < 0.02);
    assert!(n("d_cross_moment_max_over_d0") > 1.05);
    assert!(n("d_str_moment_min_over_d0") < 0.95);
    assert!(out.join("plots/deformation.png").exists() && out.join("report.md").exists());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("while the drop is whole") && md.contains("over the whole run"));
    // redrawn with a user's reference curve: its markers and legend entry
    // are in the figure
    let csv = out.join("reference-curve.csv");
    std::fs::write(&csv, "t_over_tstar,d_cross_over_d0\n0.0,1.0\n0.5,1.3\n").unwrap();
    let rf = dropsph::output::reference::Reference::load(&csv).unwrap();
    dropsph::report::run_report(&out, Some(&rf)).unwrap();
    let svg = std::fs::read_to_string(out.join("plots/deformation.svg")).unwrap();
    assert!(svg.contains("reference-curve.csv") && svg.contains("<circle"));
    let _ = std::fs::remove_dir_all(&out);
}

/// The default case to its end time (no instability stop): flattened
/// across the stream with the maximum inside the run. About 220 s on a
/// slow 2-core host (48-103 s on the EPYC hosts).
#[test]
#[ignore = "the whole default case, about 220 s on a slow 2-core host; run with --ignored"]
fn built_in_default_case_runs_to_its_end() {
    let (out, s) = run_default_case("default", &[]);
    let n = |k: &str| num(&s, k);
    eprintln!(
        "default case: aspect {:.4}, volume {:.4} at the load; d_cross,max {:.3} d0 at {:.2} t*, d_str,min {:.3} d0",
        n("aspect_ratio_at_load"),
        n("volume_ratio_at_load"),
        n("d_cross_max_over_d0"),
        n("t_cross_max_over_tstar"),
        n("d_str_min_over_d0")
    );
    assert!((n("aspect_ratio_at_load") - 1.0).abs() < 0.02);
    assert!((n("volume_ratio_at_load") - 1.0).abs() < 0.02);
    assert!(
        n("d_cross_max_over_d0") > 1.2,
        "the drop flattens across the stream"
    );
    assert!(n("d_str_min_over_d0") < 0.9, "and shortens along it");
    assert_eq!(s["cross_max_is_interior"], serde_json::Value::Bool(true));
    // the maximum over the whole run is at least the one while whole
    assert!(n("d_cross_max_overall_over_d0") >= n("d_cross_max_over_d0"));
    let _ = std::fs::remove_dir_all(&out);
}

/// A droplet run that ends before the load has no extrema, times or drag
/// in its summary (null), says why, and its report still draws.
#[test]
fn a_run_that_ends_before_the_load_has_no_meaningless_numbers() {
    use dropsph::run::{RunOptions, run_case};
    let text = include_str!("../../cases/default.toml");
    let case = Case::parse(text, "default.toml", &["case.end_time=5e-7".into()])
        .unwrap()
        .resolve();
    let out = std::env::temp_dir().join(format!("dropsph-test-{}-preload", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_case(&case, "default.toml", &RunOptions::quiet(&out)).unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "d_cross_max_over_d0",
        "t_cross_max_over_tstar",
        "d_str_min_over_d0",
        "t_str_min_over_tstar",
        "deviation_d_cross_max",
        "drag_coefficient_early",
        "d_cross_max_overall_over_d0",
        "t_first_not_whole_over_tstar",
        "d_cross_moment_max_over_d0",
        "d_str_moment_min_over_d0",
    ] {
        assert!(s[k].is_null(), "{k} = {}", s[k]);
    }
    assert_eq!(s["cross_max_is_interior"], serde_json::Value::Bool(false));
    assert!(s["note"].as_str().unwrap().contains("before the load"));
    // We, Oh and the correlation are known before the load
    assert!(
        (s["we"].as_f64().unwrap() - 10.25).abs() < 0.01,
        "{}",
        s["we"]
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// SIGINT to `dropsph sweep` (Ctrl-C): no new case starts, the running
/// case gets one SIGINT and stops at a checkpoint, the sweep exits with
/// 130; the same command then continues it and runs the rest.
#[test]
fn sweep_stops_on_sigint_and_continues() {
    let dir = std::env::temp_dir().join(format!("dropsph_sweep_int_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("base.toml"),
        fuel_drop_2d_text(2.0, 8.0, 1e-6, 0.6),
    )
    .unwrap();
    let sweep = dir.join("s.toml");
    std::fs::write(
        &sweep,
        "[sweep]\nname = \"t\"\nbase = \"base.toml\"\n\n[[sweep.case]]\nname = \"a\"\nwe = 1.0\n\n[[sweep.case]]\nname = \"b\"\nwe = 2.0\n",
    )
    .unwrap();
    let out = dir.join("out");
    let exe = env!("CARGO_BIN_EXE_dropsph");
    let cmd = || {
        let mut c = std::process::Command::new(exe);
        c.args(["sweep", sweep.to_str().unwrap(), "--jobs", "1", "--out"])
            .arg(&out)
            .stderr(std::process::Stdio::piped());
        c
    };
    let child = cmd().spawn().unwrap();
    // wait until case a has written some history, then interrupt the sweep
    let hist = out.join("a/history.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&hist).map_or(0, |h| h.lines().count()) < 5 {
        assert!(t0.elapsed().as_secs() < 120, "case a did not start");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // SAFETY: kill(2) on our own child
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(
        err.contains("a stopped at its checkpoint") && err.contains("run the same command again"),
        "{err}"
    );
    assert!(
        !err.contains("b started"),
        "no case starts after the signal: {err}"
    );
    assert!(!out.join("a/summary.json").exists());
    assert!(
        !dropsph::checkpoint::list(&out.join("a")).is_empty(),
        "a checkpoint of a"
    );
    // `report` on the unfinished case, an empty folder and a missing one:
    // an error with the folder, exit 1, no figures
    let report = |d: &std::path::Path| {
        let o = std::process::Command::new(exe)
            .arg("report")
            .arg(d)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = report(&out.join("a"));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("has not finished") && err.contains("--resume"),
        "{err}"
    );
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, err) = report(&empty);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("holds neither a run"), "{err}");
    assert!(!empty.join("plots").exists());
    let (code, err) = report(&dir.join("missing"));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("missing") && err.contains("no such folder"),
        "{err}"
    );
    let o = cmd().output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for c in ["a", "b"] {
        assert!(out.join(c).join("summary.json").exists(), "{c} finished");
    }
    // the two finished cases compared: without --out refused by name,
    // with it the table holds both
    let compare = |extra: &[&std::ffi::OsStr]| {
        let o = std::process::Command::new(exe)
            .arg("report")
            .arg(out.join("a"))
            .arg(out.join("b"))
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = compare(&[]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("--out DIR"), "{err}");
    let cmp = dir.join("cmp");
    let (code, err) = compare(&["--out".as_ref(), cmp.as_os_str()]);
    assert_eq!(code, Some(0), "{err}");
    let md = std::fs::read_to_string(cmp.join("compare.md")).unwrap();
    assert!(md.contains("| a | 2 |") && md.contains("| b | 2 |"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The 2D fuel channel of the level tests, 8.3 d0 high and 20 long with
/// the drop at 9 d0, with `extra` settings.
fn long_channel(extra: &[&str]) -> Vec<String> {
    [
        "droplet.channel_height=8.3",
        "droplet.channel_length=20.0",
        "droplet.position=9.0",
    ]
    .iter()
    .chain(extra)
    .map(|s| s.to_string())
    .collect()
}

/// `droplet.follow`: the boxes move with the liquid's centroid along the
/// stream (exactly its displacement, nothing across it) and wait at two
/// coarsest supports from the outlet; with three levels the box of level 1
/// reaches the channel's walls, stays fixed, is lengthened by
/// `droplet.drift`, and the box of level 0 follows inside it, keeping its
/// nesting gap (issue 20).
#[test]
fn droplet_levels_that_follow_the_drop_move_with_its_centroid() {
    let text = fuel_drop_2d_text(10.0, 12.0, 2e-5, 1.0);
    let sets = long_channel;
    let d0 = 57e-6;
    let moved = |p: &mut dropsph::particles::Particles<2>, along: f64, across: f64| {
        for i in 0..p.n_owned {
            if p.phase[i] == 1 {
                p.x[i][0] += along * d0;
                p.x[i][1] += across * d0;
            }
        }
    };
    let case = Case::parse(
        &text,
        "d.toml",
        &sets(&["droplet.levels=2", "droplet.follow=true"]),
    )
    .unwrap()
    .resolve();
    assert_eq!(
        case.refinement.as_ref().unwrap().follow.as_deref(),
        Some("x")
    );
    assert!(case.to_toml().contains("follow = \"x\""));
    let mut sim = build::simulation::<2>(&case, "d.toml").unwrap();
    let r = sim.refiner.as_mut().unwrap();
    let base = r.boxes[0].clone();
    // the liquid moved by 0.3 d0 along and 0.1 d0 across the stream
    let mut p = sim.p.clone();
    moved(&mut p, 0.3, 0.1);
    r.follow(&p);
    let b = &r.boxes[0];
    for (now, was, by) in [
        (b.lo[0], base.lo[0], 0.3 * d0),
        (b.hi[0], base.hi[0], 0.3 * d0),
        (b.lo[1], base.lo[1], 0.0),
        (b.hi[1], base.hi[1], 0.0),
    ] {
        assert!(
            (now - was - by).abs() < 1e-9 * d0,
            "{now} against {was} + {by}"
        );
    }
    // 9 d0 on, the box waits two coarsest supports (2 × 4 dx at 2 dx =
    // 4/3 d0) from the outlet
    moved(&mut p, 9.0, 0.0);
    r.follow(&p);
    let outlet = case.domain.hi[0];
    assert!(
        ((outlet - r.boxes[0].hi[0]) / d0 - 4.0 / 3.0).abs() < 1e-9,
        "{}",
        (outlet - r.boxes[0].hi[0]) / d0
    );
    // three levels: level 1 reaches the walls (8.3 d0 across), stays and
    // holds level 0's drift of 1.4 d0 (droplet.drift's default)
    let three = |extra: &[&str]| {
        let mut s = vec!["droplet.levels=3", "droplet.follow=true"];
        s.extend(extra);
        Case::parse(&text, "d.toml", &sets(&s)).unwrap().resolve()
    };
    let (c3, c3_less) = (three(&[]), three(&["droplet.drift=0.4"]));
    let (r3, r3_less) = (
        c3.refinement.as_ref().unwrap(),
        c3_less.refinement.as_ref().unwrap(),
    );
    assert_eq!(r3.region[0].hi[0], r3_less.region[0].hi[0]);
    let shorter = (r3.region[1].hi[0] - r3_less.region[1].hi[0]) / d0;
    // 1 d0 less: three spacings of the coarsest lattice (d0/3)
    assert!((shorter - 1.0).abs() < 1e-9, "{shorter}");
    let mut sim = build::simulation::<2>(&c3, "d.toml").unwrap();
    let r = sim.refiner.as_mut().unwrap();
    let (base0, base1) = (r.boxes[0].clone(), r.boxes[1].clone());
    let mut p = sim.p.clone();
    moved(&mut p, 0.5, 0.0);
    r.follow(&p);
    assert!((r.boxes[0].lo[0] - base0.lo[0] - 0.5 * d0).abs() < 1e-9 * d0);
    assert_eq!((r.boxes[1].lo, r.boxes[1].hi), (base1.lo, base1.hi));
    // far on, level 0 waits at level 1's nesting gap: (4 + 6) h at level
    // 1's spacing and level 0's outer ramp (none with ramp_inside = 1)
    moved(&mut p, 5.0, 0.0);
    r.follow(&p);
    let gap = (r.boxes[1].hi[0] - r.boxes[0].hi[0]) / d0;
    assert!((gap - 20.0 / 6.0).abs() < 1e-9, "{gap}");
    // a channel wide enough that level 1 follows too: at the outlet it
    // waits and level 0 waits with it, keeping its nesting gap
    let wide = three(&["droplet.channel_height=16.0"]);
    let mut sim = build::simulation::<2>(&wide, "d.toml").unwrap();
    let r = sim.refiner.as_mut().unwrap();
    let gap0 = r.boxes[1].hi[0] - r.boxes[0].hi[0];
    let mut p = sim.p.clone();
    moved(&mut p, 1.0, 0.0);
    r.follow(&p);
    assert!(
        (r.boxes[1].lo[0] - wide.refinement.as_ref().unwrap().region[1].lo[0] - d0).abs()
            < 1e-9 * d0
    );
    moved(&mut p, 10.0, 0.0);
    r.follow(&p);
    let outlet_gap = (wide.domain.hi[0] - r.boxes[1].hi[0]) / d0;
    assert!((outlet_gap - 8.0 / 3.0).abs() < 1e-9, "{outlet_gap}");
    let gap = r.boxes[1].hi[0] - r.boxes[0].hi[0];
    assert!((gap - gap0).abs() < 1e-9 * d0, "{gap} against {gap0}");
    // a channel where level 0 reaches the walls too: nothing can follow
    let e = refusal_of(
        &text,
        &sets(&[
            "droplet.levels=2",
            "droplet.follow=true",
            "droplet.channel_height=3.0",
        ]),
    );
    assert!(
        e.contains("refinement.follow") && e.contains("none can follow"),
        "{e}"
    );
    let e = refusal_of(&text, &sets(&["droplet.follow=true"]));
    assert!(e.contains("droplet.follow"), "{e}");
    let e = refusal_of(&text, &sets(&["droplet.levels=2", "droplet.drift=1.0"]));
    assert!(e.contains("droplet.drift") && e.contains("follow"), "{e}");
    let e = refusal_of(
        &text,
        &sets(&[
            "droplet.levels=2",
            "droplet.follow=true",
            "droplet.drift=-1",
        ]),
    );
    assert!(e.contains("droplet.drift"), "{e}");
}

#[test]
fn droplet_levels_write_nested_boxes_that_hold_the_drop() {
    // issue 20: `droplet.levels` writes the [refinement] table. 2D, 12 per
    // d0 (h = d0/6), a channel 8.3 d0 high and 20 long, the drop at 9 d0
    // (the box of level 1 reaches 5.7 d0 upstream of it).
    let text = fuel_drop_2d_text(10.0, 12.0, 2e-5, 1.0);
    let sets = long_channel;
    let case = Case::parse(&text, "d.toml", &sets(&["droplet.levels=3"]))
        .unwrap()
        .resolve();
    let d0 = 57e-6;
    let (dx, h) = (d0 / 12.0, d0 / 6.0);
    let r = case.refinement.as_ref().unwrap();
    assert_eq!((r.levels, r.region.len()), (3, 2));
    // the height is rounded to the coarsest lattice (4 dx = d0/3): 8.33 d0
    let height = case.domain.hi[1] - case.domain.lo[1];
    assert!((height / d0 - 25.0 / 3.0).abs() < 1e-9, "{}", height / d0);
    // the box of level 0 holds fine_region [0.6, 1.6, 1.2] d0 around the
    // drop's centre by (6 + 4) h; the box of level 1 holds it by 20 h
    let (b0, b1) = (&r.region[0], &r.region[1]);
    let (cx, cy) = (9.0 * d0, 0.5 * height);
    let m = 10.0 * h;
    assert!(b0.lo[0] <= cx - 0.6 * d0 - m && b0.hi[0] >= cx + 1.6 * d0 + m);
    assert!(b0.lo[1] <= cy - 1.2 * d0 - m && b0.hi[1] >= cy + 1.2 * d0 + m);
    assert!(b1.lo[0] <= b0.lo[0] - 2.0 * m && b1.hi[0] >= b0.hi[0] + 2.0 * m);
    // ... and its faces lie on the coarsest lattice, two of its supports
    // (8 · 4 dx) from the inlet and the outlet
    for v in [b0.lo[0], b0.hi[0], b1.lo[0], b1.hi[0]] {
        assert!(((v / (4.0 * dx)) - (v / (4.0 * dx)).round()).abs() < 1e-6);
    }
    assert!(b1.lo[0] >= 32.0 * dx * (1.0 - 1e-9));
    // the case builds: the drop lies inside level 0 by the margin, and the
    // stamp fills its area exactly (to one particle) on the finest lattice
    let sim = build::simulation::<2>(&case, "d.toml").unwrap();
    let liquid = (0..sim.p.n_owned).filter(|&i| sim.p.phase[i] == 1).count();
    let target = std::f64::consts::PI * 0.25 * d0 * d0 / (dx * dx);
    assert!(
        (liquid as f64 - target).abs() <= 1.0,
        "{liquid} against {target}"
    );
    assert!((0..sim.p.n_owned).all(|i| sim.p.phase[i] == 0 || sim.p.level[i] == 0));
    // the drop at 3 d0: the boxes come too close to the inlet
    let refused = |extra: &[&str]| refusal_of(&text, &sets(extra));
    let e = refused(&["droplet.levels=3", "droplet.position=3.0"]);
    assert!(
        e.contains("droplet.fine_region") && e.contains("inlet"),
        "{e}"
    );
    let e = refused(&["droplet.levels=5"]);
    assert!(e.contains("droplet.levels"), "{e}");
    let e = refused(&["droplet.fine_region=[0.6, 1.6, 1.2]"]);
    assert!(
        e.contains("droplet.fine_region") && e.contains("levels"),
        "{e}"
    );
    let e = refused(&["droplet.levels=2", "droplet.fine_region=[0.6, 0.2, 1.2]"]);
    assert!(e.contains("droplet.fine_region"), "{e}");
    for key in ["ramp_inside", "transition"] {
        let e = refused(&[&format!("droplet.{key}=0.5")]);
        assert!(
            e.contains(&format!("droplet.{key}")) && e.contains("levels"),
            "{e}"
        );
        let e = refused(&["droplet.levels=2", &format!("droplet.{key}=-1.0")]);
        assert!(e.contains(&format!("droplet.{key}")), "{e}");
    }
    // a quarter of the ramp outside each box: the box of level 0 holds the
    // region by (0.75 · 6 + 4) h, the box of level 1 that one by the
    // outer quarter (1.5 h) and (0.75 · 6 + 4) 2h
    let case = Case::parse(
        &text,
        "d.toml",
        &sets(&["droplet.levels=3", "droplet.ramp_inside=0.75"]),
    )
    .unwrap()
    .resolve();
    let r = case.refinement.as_ref().unwrap();
    assert_eq!(r.ramp_inside, Some(0.75));
    let (c0, c1) = (&r.region[0], &r.region[1]);
    let m0 = 8.5 * h;
    assert!(c0.lo[0] <= cx - 0.6 * d0 - m0 && c0.hi[0] >= cx + 1.6 * d0 + m0);
    assert!(c0.lo[0] > b0.lo[0] - 1e-12 && c0.hi[0] < b0.hi[0] + 1e-12);
    assert!(c1.lo[0] <= c0.lo[0] - 18.5 * h && c1.hi[0] >= c0.hi[0] + 18.5 * h);
    build::simulation::<2>(&case, "d.toml").unwrap();
}
