//! MPI: the same case on 1 to 4 ranks gives the serial history within
//! 1e-9 over at least 200 steps. Each rank count is covered by two cases
//! or more, each case runs on the counts its decomposition needs (the
//! sheared channel on 1-4, the droplet experiment on 1, 2 and 4, the
//! periodic 2D drop and the 3D droplet on 3, the periodic 3D drop and the
//! open channel on 4), and 8 ranks with empty boxes.
//!
//! The tests run this build's binary (which carries the MPI shim where
//! build.rs found `mpicc`) with `mpirun --oversubscribe`, one rayon thread
//! per rank. They install nothing: without `mpicc` and `mpirun` on the PATH it
//! fails and names the README's set-up line (`./.ci/install-mpi`, which
//! `.ci/run` calls); `DROPSPH_SKIP_MPI=1` leaves the MPI tests out (each
//! then passes without running, saying so on stderr).

use crate::channels::{CHANNEL_2D, CHANNEL_3D, with};
use dropsph::output::csv::read_history;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The serial binary of this build.
fn serial() -> &'static str {
    env!("CARGO_BIN_EXE_dropsph")
}

/// The binary, which runs under `mpirun` where build.rs found `mpicc`
/// (checked once per test run).
fn mpi_binary() -> &'static Path {
    static CHECKED: OnceLock<()> = OnceLock::new();
    CHECKED.get_or_init(|| {
        let found = |exe: &str| {
            std::env::var_os("PATH")
                .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(exe).is_file()))
        };
        assert!(
            found("mpicc") && found("mpirun"),
            "the MPI tests need mpicc and mpirun on the PATH: run ./.ci/install-mpi once (the README's set-up line; OpenMPI from the distribution), or set DROPSPH_SKIP_MPI=1 to leave the MPI tests out"
        );
        if !dropsph::parallel::MPI_BUILT {
            panic!(
                "this build has no MPI: build.rs found no mpicc (or DROPSPH_NO_MPI=1 was set) when it ran; `touch build.rs` and run the tests again"
            );
        }
    });
    Path::new(serial())
}

/// `DROPSPH_SKIP_MPI=1`: the MPI tests are left out (said on stderr).
fn skipped() -> bool {
    let skip = std::env::var("DROPSPH_SKIP_MPI").is_ok_and(|v| v == "1");
    if skip {
        eprintln!("MPI test left out: DROPSPH_SKIP_MPI=1");
    }
    skip
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dropsph-mpi-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_serial(case: &Path, out: &Path) {
    let o = Command::new(serial())
        .args(["run", "--quiet", "--out"])
        .arg(out)
        .arg(case)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn run_mpi(np: usize, case: &Path, out: &Path) -> String {
    let o = Command::new("mpirun")
        .args([
            "--oversubscribe",
            "--bind-to",
            "none",
            "-np",
            &np.to_string(),
        ])
        .arg(mpi_binary())
        .args(["run", "--quiet", "--out"])
        .arg(out)
        .arg(case)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "mpirun -np {np}: {err}");
    err
}

/// Every column of `b` within `tol` of `a`, relative to the column's
/// largest magnitude; momenta and centroid velocities (zero up to round-off
/// in these cases) relative to total mass × max speed and max speed.
fn assert_close(a: &Path, b: &Path, tol: f64, what: &str) -> usize {
    let (ha, ra) = read_history(&a.join("history.csv")).unwrap();
    let (hb, rb) = read_history(&b.join("history.csv")).unwrap();
    assert_eq!(ha, hb, "{what}: columns");
    assert_eq!(ra.len(), rb.len(), "{what}: rows");
    let col = |name: &str| ha.iter().position(|c| c == name).unwrap();
    let colmax = |k: usize| ra.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
    let speed = colmax(col("max_speed"));
    let mass = colmax(col("total_mass"));
    let mut worst = (0.0, String::new());
    for (k, name) in ha.iter().enumerate() {
        let mut scale = colmax(k);
        if name.starts_with("momentum_") {
            scale = scale.max(mass * speed);
        }
        if name.ends_with("_u_c") || name.ends_with("_v_c") || name.ends_with("_w_c") {
            scale = scale.max(speed);
        }
        for (x, y) in ra.iter().zip(&rb) {
            assert_eq!(
                x[k].is_nan(),
                y[k].is_nan(),
                "{what}: {name} is NaN in one run only"
            );
            let d = (x[k] - y[k]).abs() / scale.max(1e-300);
            if d > worst.0 {
                worst = (d, name.clone());
            }
        }
    }
    println!("{what}: largest difference {:.2e} ({})", worst.0, worst.1);
    assert!(
        worst.0 <= tol,
        "{what}: {} differs by {:.2e}",
        worst.1,
        worst.0
    );
    // the same particle count in every row
    let n = col("fluid_particles");
    assert!(
        ra.iter().zip(&rb).all(|(x, y)| x[n] == y[n]),
        "{what}: counts"
    );
    ra.last().map_or(0, |r| r[col("step")] as usize)
}

fn compare(name: &str, text: &str, ranks: &[usize]) {
    let dir = tmp(name);
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    run_serial(&case, &dir.join("serial"));
    for &np in ranks {
        let out = dir.join(format!("np{np}"));
        run_mpi(np, &case, &out);
        let steps = assert_close(&dir.join("serial"), &out, 1e-9, &format!("{name} np {np}"));
        assert!(steps >= 200, "{name}: {steps} steps");
        // a droplet case's summary: the same numbers
        if let Ok(a) = std::fs::read_to_string(dir.join("serial/summary.json")) {
            let b = std::fs::read_to_string(out.join("summary.json")).unwrap();
            let (a, b): (serde_json::Value, serde_json::Value) = (
                serde_json::from_str(&a).unwrap(),
                serde_json::from_str(&b).unwrap(),
            );
            for (k, va) in a.as_object().unwrap() {
                if let (Some(x), Some(y)) = (va.as_f64(), b[k].as_f64()) {
                    let d = (x - y).abs() / x.abs().max(1e-300);
                    assert!(d <= 1e-9, "{name} np {np}: summary {k}: {x} vs {y}");
                }
            }
        }
        // ParaView's index of the pieces (one rank writes plain .vtu)
        if np > 1 {
            let pvtu = std::fs::read_to_string(out.join("frames/frame_00000.pvtu")).unwrap();
            assert_eq!(
                pvtu.matches("<Piece ").count(),
                np,
                "{name} np {np}: pieces"
            );
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A 2D fuel drop (density ratio 10, σ) in a periodic box of air.
fn drop_2d() -> String {
    dropsph::verify::cases::drop_case_text("drop2", 2, 16.0, 10.0, 2.0, 0.05, 0.4, Some((2, 0.1)))
}

#[test]
fn periodic_2d_drop_on_3_ranks_matches_the_serial_run() {
    if skipped() {
        return;
    }
    // 1, 2 and 4 ranks are covered by the sheared channel and the droplet
    // experiment
    compare("drop2d", &drop_2d(), &[3]);
}

#[test]
fn periodic_3d_drop_on_4_ranks_matches_the_serial_run() {
    if skipped() {
        return;
    }
    let text = dropsph::verify::cases::drop_case_text(
        "drop3",
        3,
        10.0,
        10.0,
        1.8,
        0.1,
        0.05,
        Some((2, 0.1)),
    );
    // 4 ranks: two cuts (1 and 2 ranks are covered in 2D, 3 by the 3D
    // droplet experiment)
    compare("drop3d", &text, &[4]);
}

#[test]
fn channel_with_a_moving_wall_and_a_drop_on_1_to_4_ranks_matches_the_serial_run() {
    if skipped() {
        return;
    }
    // Couette flow (top wall sliding, a body force) around a drop, periodic
    // along x (the decomposed axis), walls at y = 0 and y = 1
    let text = r#"[case]
name = "couette-drop"
dim = 2
end_time = 0.25
frame_interval = 0.125
history_interval = 0.005

[domain]
lo = [0.0, 0.0]
hi = [2.0, 1.0]

[resolution]
dx = 0.03125

[numerics]
velocity_scale = 1.0
body_force = [0.5, 0.0]

[[fluid]]
name = "water"
density = 1.0
viscosity = 0.02

[[fluid]]
name = "oil"
density = 2.0
viscosity = 0.04

[surface_tension]
"water-oil" = 0.1

[initial]
fluid = "water"

[[region]]
fluid = "oil"
shape = "sphere"
center = [1.0, 0.5]
radius = 0.25

[[wall]]
name = "bottom"
face = "y-"

[[wall]]
name = "top"
face = "y+"
velocity = [0.0, 0.0]
change_time = 0.05
change_velocity = [1.0, 0.0]
contact_angle = { "water-oil" = 60.0 }
"#;
    compare("couette", text, &[1, 2, 3, 4]);
}

#[test]
fn channel_with_inlet_outlet_and_walls_on_4_ranks_matches_the_serial_run() {
    if skipped() {
        return;
    }
    // air through a 2D channel: inlet x-, outlet x+, walls y±; particles
    // are created and removed across the slabs. Over 450 steps. (Beyond
    // about 600 steps this flow amplifies round-off: a serial run with the
    // summation order changed, numerics.skin 0.15 → 0.1501, departs from
    // the reference just as the parallel runs do, by 1e-11 at step 630 and
    // 1e-3 at step 1600.)
    let text = dropsph::verify::walls::open_channel_text(2, 16, 4.0, 1.0)
        .replace("end_time = 8.410666666666668e-5", "end_time = 2.4e-5");
    assert!(text.contains("end_time = 2.4e-5"));
    compare("open", &text, &[4]);
}

#[test]
fn droplet_experiment_on_1_2_and_4_ranks_matches_the_serial_run() {
    if skipped() {
        return;
    }
    // 3 ranks: the periodic 2D drop
    compare("droplet", &dry_run(&droplet_2d(&[])), &[1, 2, 4]);
}

/// The default case (channel, walls, inlet, outlet, stamp, sudden load,
/// the drop measured across slabs) at 8 particles per diameter, the load
/// at 4e-6 s, about 550 steps.
fn droplet_2d(sets: &[&str]) -> Vec<String> {
    let mut all = vec!["droplet.relax_time=4e-6", "case.end_time=8e-6"];
    all.extend(sets);
    with(CHANNEL_2D, &all)
}

/// The case file `dropsph run --dry-run ARGS` prints.
fn dry_run(args: &[String]) -> String {
    let o = Command::new(serial())
        .args(["run", "--dry-run"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn a_checkpoint_written_on_4_ranks_resumes_on_2_ranks_and_serially() {
    if skipped() {
        return;
    }
    let args = droplet_2d(&["case.checkpoint_interval=1e-6", "case.checkpoints_kept=10"]);
    let dir = tmp("ckpt");
    let case = dir.join("case.toml");
    std::fs::write(&case, dry_run(&args)).unwrap();
    run_serial(&case, &dir.join("serial"));
    let four = dir.join("np4");
    run_mpi(4, &case, &four);
    assert_close(&dir.join("serial"), &four, 1e-9, "np 4");
    let list = dropsph::checkpoint::list(&four);
    assert!(list.len() >= 5, "{} checkpoints", list.len());
    // continue from the second-last checkpoint (7e-6 s, after the load at
    // 4e-6 s), two ways (from 2e-6 s, across the load, np 2 departs by
    // 2.3e-9 from the serial run at the end)
    let (step, _) = list[list.len() - 2];
    for (how, np) in [("np4-then-np2", 2), ("np4-then-serial", 1)] {
        let d = dir.join(how);
        let o = Command::new("cp")
            .arg("-r")
            .arg(&four)
            .arg(&d)
            .status()
            .unwrap();
        assert!(o.success());
        for (s, p) in dropsph::checkpoint::list(&d) {
            if s > step {
                std::fs::remove_file(p).unwrap();
            }
        }
        std::fs::remove_file(d.join("summary.json")).unwrap();
        let o = if np > 1 {
            Command::new("mpirun")
                .args(["--oversubscribe", "--bind-to", "none", "-np", "2"])
                .arg(mpi_binary())
                .args(["run", "--resume"])
                .arg(&d)
                .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
                .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
                .env("RAYON_NUM_THREADS", "1")
                .output()
                .unwrap()
        } else {
            Command::new(serial())
                .args(["run", "--resume"])
                .arg(&d)
                .output()
                .unwrap()
        };
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{how}: {err}");
        assert!(
            err.contains(&format!("ckpt_{step:012}.bin")),
            "{how} resumed from step {step}: {err}"
        );
        assert_close(&dir.join("serial"), &d, 1e-9, how);
        assert!(d.join("summary.json").is_file());
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn droplet_experiment_in_3d_on_3_ranks_matches_the_serial_run() {
    if skipped() {
        return;
    }
    // the channel in 3D: a quarter (symmetry planes y- and z-), walls,
    // inlet, outlet, the load at 2e-6 s; 6700 particles, about 320 steps
    let text = dry_run(&with(CHANNEL_3D, &["case.end_time=4.5e-6"]));
    // 3 ranks (1 and 2 are covered by the 2D droplet experiment, 4 by the
    // periodic 3D drop)
    compare("droplet3d", &text, &[3]);
}

#[test]
fn empty_boxes_keep_their_ranks_working() {
    if skipped() {
        return;
    }
    // 8 ranks on a box 1.1 wide with a list radius of 0.29: after two
    // bisections the boxes (0.55) are too narrow to cut again, so four of
    // the eight ranks get an empty box (the skin fixed at its widest: the
    // adaptive one narrows the radius and lets the boxes be cut again)
    let mut text = dropsph::verify::cases::drop_case_text(
        "drop2",
        2,
        16.0,
        10.0,
        1.1,
        0.05,
        0.4,
        Some((2, 0.1)),
    );
    text.push_str("\n[numerics]\nadaptive_skin = false\n");
    let dir = tmp("empty");
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    run_serial(&case, &dir.join("serial"));
    let out = dir.join("np8");
    run_mpi(8, &case, &out);
    let steps = assert_close(&dir.join("serial"), &out, 1e-9, "drop np 8");
    assert!(steps >= 200);
    let mut empty = 0;
    for r in 0..8 {
        let piece = std::fs::read(out.join(format!("frames/frame_00001_r{r:04}.vtu"))).unwrap();
        let head = String::from_utf8_lossy(&piece[..piece.len().min(2000)]).into_owned();
        empty += usize::from(head.contains("NumberOfPoints=\"0\""));
    }
    assert_eq!(empty, 4, "ranks without particles");
    let _ = std::fs::remove_dir_all(dir);
}
