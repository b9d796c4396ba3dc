//! The `dropsph` command line: parses arguments, calls the library, maps
//! errors to exit codes: 0 success, 1 error, 2 usage, 3 verification
//! failed, 4 the run became unstable, 5 the output folder is in use or
//! holds another run, 130 stopped by SIGINT, 143 stopped by SIGTERM (after
//! writing a checkpoint and the current frame; a second signal exits at
//! once with the same status).

use clap::{Parser, Subcommand};
use dropsph::case::{Case, Resolved};
use dropsph::run::{Ending, RunError, RunOptions, Start};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The built-in default case (cases/default.toml).
const DEFAULT_CASE: &str = include_str!("../cases/default.toml");

#[derive(Parser)]
#[command(
    name = "dropsph",
    version,
    about = "Multiphase SPH for liquid droplets in air streams"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a case file (without CASE: the built-in default, cases/default.toml: a 2D fuel
    /// droplet in a 22.5 m/s air stream, We ≈ 10, about 1.5 minutes on 2 cores). Writes
    /// case.toml, history.csv, frames/ and frames.pvd, checkpoints/, and for a droplet
    /// case summary.json, plots/deformation.png and report.md. Ctrl-C (SIGINT) or
    /// SIGTERM writes a checkpoint and the current frame, then exits (130 / 143);
    /// `--resume DIR` continues the run exactly.
    Run {
        /// The case file (TOML). Without it the built-in default case runs.
        #[arg(conflicts_with = "resume")]
        case: Option<PathBuf>,
        /// Output folder [default: runs/<case name>]. A folder that holds another run
        /// is refused unless --overwrite is given.
        #[arg(long, conflicts_with = "resume")]
        out: Option<PathBuf>,
        /// Continue the run in DIR from its newest valid checkpoint (a corrupt one is
        /// skipped with a warning), with the case in DIR/case.toml. `--set` may change
        /// `case.*` and `numerics.*` keys (e.g. a later end time or a smaller CFL); the
        /// continuation is then no longer the original run.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["dim", "resolution", "overwrite"])]
        resume: Option<PathBuf>,
        /// Replace the run the output folder holds (its case, history, frames,
        /// checkpoints and report are removed first).
        #[arg(long)]
        overwrite: bool,
        /// Override a case key before validation, e.g. `--set case.end_time=1e-4`
        /// or `--set fluid.1.density=800` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Dimension, 2 or 3 (sets `case.dim`; a `[droplet]` case builds its
        /// channel for it).
        #[arg(long)]
        dim: Option<usize>,
        /// Particles per initial diameter (sets `droplet.resolution` in a
        /// droplet case, else `resolution.particles_per_diameter`).
        #[arg(long)]
        resolution: Option<f64>,
        /// Print the resolved case (every default filled in) and exit.
        #[arg(long)]
        dry_run: bool,
        /// No progress bar or progress lines and no messages; warnings and
        /// errors are still printed. Without it, a terminal shows a
        /// progress bar and a log (stderr not a terminal: Slurm, nohup, CI)
        /// a plain progress line every `--log-interval` seconds of wall time.
        #[arg(long)]
        quiet: bool,
        /// Seconds of wall time between the plain progress lines (t, step,
        /// steps/s, steps per list rebuild, ETA, dt, max |v|, mass error)
        /// written when stderr is not a terminal; 0: none.
        #[arg(long, value_name = "SECONDS", default_value_t = 30.0)]
        log_interval: f64,
    },
    /// Run many cases (a sweep file, see src/sweep.rs: one base case with per-case overrides, or a base file per case) in parallel
    /// processes, resumably (a case with a summary.json is not run again), then write
    /// DIR/sweep.csv with one row per finished case.
    Sweep {
        /// The sweep file (TOML), e.g. cases/sweeps/hsiang-faeth.toml.
        file: PathBuf,
        /// Output folder [default: runs/sweeps/<sweep name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at once [default: the number of cores]; the cores are shared
        /// between them.
        #[arg(long)]
        jobs: Option<usize>,
        /// Override a key in every case (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Redraw the plots and report.md of a finished droplet run, or the figures of a
    /// sweep folder (one holding sweep.csv), from the files they left; with several
    /// run folders and --out, figures and a table that compare them.
    Report {
        /// A run folder or a sweep folder; or several finished run folders to compare
        /// (e.g. one case at several resolutions), with --out.
        #[arg(required = true, num_args = 1..)]
        dir: Vec<PathBuf>,
        /// A CSV of reference curves drawn as markers on the figures: a header row,
        /// the first column the x quantity (t_over_tstar, t_over_T or we), the others
        /// y quantities (against time: d_str_over_d0, d_cross_over_d0,
        /// d_cross_z_over_d0; against we: d_cross_max_over_d0, d_str_min_over_d0);
        /// empty cells are gaps.
        #[arg(long, value_name = "FILE")]
        reference: Option<PathBuf>,
        /// The folder for the comparison of several runs: compare_cross.png,
        /// compare_str.png, compare_uc.png (d_cross,y, d_str by the second moments and
        /// u_c over t/t*, each with an SVG) and compare.md (early Cd, extrema, and both
        /// diameters every 0.1 t* with the change from run to run).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Run the verification cases against their analytic values and print a table;
    /// exits with status 3 if any case fails.
    Verify {
        /// Reduced sizes (under 3 minutes on 2 cores).
        #[arg(long)]
        quick: bool,
    },
    /// Throughput benchmark: a 3D fuel drop in air (surface tension on) in a periodic box;
    /// prints particle-steps per second per core.
    Bench {
        /// Particles per side of the cube (n³ particles; default 60 → 216 000).
        #[arg(long, default_value_t = 60)]
        n: usize,
        /// Timed steps (after 3 warm-up steps).
        #[arg(long, default_value_t = 20)]
        steps: u64,
        /// Override a key of the benchmark case, e.g. `--set numerics.skin=0.05` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Strong scaling: run the benchmark under `mpirun` on each rank count of
        /// --ranks (one rayon thread per rank) and print speed-up and efficiency
        /// against the first; needs MPI at build time (`mpicc` on the PATH).
        #[arg(long)]
        scaling: bool,
        /// Rank counts for --scaling, comma-separated.
        #[arg(long, default_value = "1,2", value_delimiter = ',')]
        ranks: Vec<usize>,
    },
}

fn main() {
    let cli = Cli::parse();
    // under mpirun: one process per rank, MPI loaded (not for
    // `bench --scaling`, which starts mpirun itself)
    let driver = matches!(cli.cmd, Cmd::Bench { scaling: true, .. });
    let comm = if driver {
        dropsph::parallel::world()
    } else {
        dropsph::parallel::init()
    };
    if !comm.is_root() {
        // only rank 0 talks (errors of any rank still reach stderr)
        QUIET_RANK.store(true, Ordering::SeqCst);
    }
    let code = match cli.cmd {
        Cmd::Run {
            case,
            out,
            mut set,
            dim,
            resolution,
            dry_run,
            quiet,
            resume,
            overwrite,
            log_interval,
        } => {
            if !(log_interval >= 0.0 && log_interval.is_finite()) {
                eprintln!("error: --log-interval: must be ≥ 0 s (got {log_interval})");
                std::process::exit(2);
            }
            let talk = Talk {
                quiet,
                log_interval,
            };
            if let Some(dir) = resume {
                let code = resume_run(&dir, &set, dry_run, talk);
                dropsph::parallel::finalize();
                std::process::exit(code);
            }
            // --dim and --resolution are overrides applied before --set
            let text = match &case {
                Some(p) => std::fs::read_to_string(p).unwrap_or_default(),
                None => DEFAULT_CASE.to_string(),
            };
            let droplet = toml::from_str::<toml::Table>(&text)
                .map(|t| t.contains_key("droplet"))
                .unwrap_or(false);
            let mut pre = Vec::new();
            if let Some(d) = dim {
                pre.push(format!("case.dim={d}"));
            }
            if let Some(r) = resolution {
                pre.push(if droplet {
                    format!("droplet.resolution={r:?}")
                } else {
                    format!("resolution.particles_per_diameter={r:?}")
                });
            }
            pre.append(&mut set);
            let start = if overwrite {
                Start::Overwrite
            } else {
                Start::Fresh
            };
            run(case, out, pre, dry_run, talk, start)
        }
        Cmd::Verify { quick } => verify(quick),
        Cmd::Report { dir, .. } if dir.iter().any(|d| !d.is_dir()) => {
            let d = dir.iter().find(|d| !d.is_dir()).expect("a missing folder");
            eprintln!("error: report: {}: no such folder", d.display());
            1
        }
        Cmd::Report { dir, out: None, .. } if dir.len() > 1 => {
            eprintln!(
                "error: report: {} run folders given: comparing them needs --out DIR (the folder for compare.md and the figures); one folder redraws its own report",
                dir.len()
            );
            1
        }
        Cmd::Report {
            reference: Some(_),
            out: Some(_),
            ..
        } => {
            eprintln!(
                "error: report: --reference draws on one run's or one sweep's figures, not on a comparison (--out); redraw one run with it"
            );
            1
        }
        Cmd::Report {
            dir,
            out: Some(out),
            ..
        } => {
            let dirs: Vec<&Path> = dir.iter().map(PathBuf::as_path).collect();
            match dropsph::report::compare_report(&dirs, &out) {
                Ok(()) => {
                    eprintln!(
                        "report: {} runs → {}",
                        dirs.len(),
                        out.join("compare.md").display()
                    );
                    0
                }
                Err(e) => {
                    eprintln!("error: {e:#}");
                    1
                }
            }
        }
        Cmd::Report { dir, reference, .. } => match reference
            .as_deref()
            .map(dropsph::output::reference::Reference::load)
            .transpose()
        {
            Err(e) => {
                eprintln!("error: {e:#}");
                1
            }
            Ok(reference) => {
                let reference = reference.as_ref();
                let dir = &dir[0];
                // a run folder has its history.csv; a sweep folder (finished
                // or still running) has the cases' folders
                let r = if dir.join("sweep.csv").is_file() || !dir.join("history.csv").is_file() {
                    dropsph::report::sweep_report(dir, reference)
                        .map(|n| eprintln!("report: {n} cases → {}", dir.join("plots").display()))
                } else {
                    dropsph::report::run_report(dir, reference)
                        .map(|()| eprintln!("report: {}", dir.join("report.md").display()))
                };
                match r {
                    Ok(()) => 0,
                    Err(e) => {
                        eprintln!("error: {e:#}");
                        1
                    }
                }
            }
        },
        Cmd::Sweep {
            file,
            out,
            jobs,
            set,
        } => sweep(&file, out, jobs, &set),
        Cmd::Bench {
            n,
            steps,
            set,
            scaling,
            ranks,
        } => {
            if scaling {
                scaling_bench(n, steps, &set, &ranks)
            } else {
                bench(n, steps, &set)
            }
        }
    };
    dropsph::parallel::finalize();
    std::process::exit(code);
}

/// Set on MPI ranks other than 0: they print errors only.
static QUIET_RANK: AtomicBool = AtomicBool::new(false);

/// eprintln! on rank 0 only.
macro_rules! say {
    ($($t:tt)*) => {
        if !QUIET_RANK.load(Ordering::SeqCst) {
            eprintln!($($t)*);
        }
    };
}

fn sweep(file: &std::path::Path, out: Option<PathBuf>, jobs: Option<usize>, set: &[String]) -> i32 {
    let name = toml::from_str::<toml::Table>(&std::fs::read_to_string(file).unwrap_or_default())
        .ok()
        .and_then(|t| {
            t.get("sweep")
                .and_then(|s| s.get("name"))
                .and_then(|n| n.as_str().map(String::from))
        })
        .unwrap_or_else(|| "sweep".into());
    let out = out.unwrap_or_else(|| PathBuf::from("runs").join("sweeps").join(&name));
    let (_, plan) = match dropsph::sweep::plan(file, &out, set) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e:#}");
            return 1;
        }
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let parallel = jobs.unwrap_or(cores).clamp(1, plan.len().max(1));
    let threads = (cores / parallel).max(1);
    eprintln!(
        "sweep {name}: {} cases into {}, {parallel} at once with {threads} thread(s) each",
        plan.len(),
        out.display()
    );
    install_signal_handlers();
    let outcome = match dropsph::sweep::run_all(&plan, parallel, threads, stop()) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e:#}");
            return 1;
        }
    };
    let failed = outcome.failed;
    match dropsph::sweep::combine(&plan, &out.join("sweep.csv")) {
        Ok(n) => eprintln!(
            "sweep: {n} finished cases in {}",
            out.join("sweep.csv").display()
        ),
        Err(e) => {
            eprintln!("error: {e:#}");
            return 1;
        }
    }
    let finished = plan.iter().any(dropsph::sweep::finished);
    if finished {
        match dropsph::report::sweep_report(&out, None) {
            Ok(_) => eprintln!("sweep: figures in {}", out.join("plots").display()),
            Err(e) => {
                eprintln!("error: the figures: {e:#}");
                return 1;
            }
        }
    } else {
        eprintln!("sweep: no case has finished yet; no figures");
    }
    if !failed.is_empty() {
        eprintln!(
            "sweep: {} case(s) failed: {}",
            failed.len(),
            failed.join(", ")
        );
    }
    if stop().load(Ordering::SeqCst) {
        eprintln!(
            "sweep: stopped by a signal ({} case(s) at their checkpoints: {}); run the same command again to continue",
            outcome.stopped.len(),
            outcome.stopped.join(", ")
        );
        return signal_exit_code();
    }
    if failed.is_empty() { 0 } else { 1 }
}

/// SIGINT and SIGTERM stop the run cleanly (`signal-hook`): the first sets
/// the stop flag (the run stops after its step, writes a checkpoint and the
/// current frame) and records which signal came; a second exits at once
/// with 128 + the signal. SIGXFSZ gets a handler that does nothing, so that
/// a file-size limit is an error on the write (reported, the checkpoints
/// kept) instead of a kill.
fn install_signal_handlers() {
    // once per process: a second registration would arm the exit at the
    // first signal
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(install_signal_handlers_once);
}

fn install_signal_handlers_once() {
    use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
    let stop = stop_flag();
    for sig in [SIGINT, SIGTERM] {
        // the order matters: the exit is armed by a flag the first signal sets
        let r = signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, stop.clone())
            .and_then(|_| signal_hook::flag::register(sig, stop.clone()))
            .and_then(|_| {
                signal_hook::flag::register_usize(sig, signal_which().clone(), sig as usize)
            });
        if let Err(e) = r {
            eprintln!(
                "warning: signal {sig} cannot be handled ({e}); Ctrl-C will kill the run without a checkpoint"
            );
        }
    }
    // SAFETY: the action does nothing, which is async-signal-safe.
    let _ = unsafe { signal_hook::low_level::register(SIGXFSZ, || {}) };
}

/// The stop flag the signal handlers set and the run loop and the sweep
/// read.
fn stop_flag() -> &'static std::sync::Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<std::sync::Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| std::sync::Arc::new(AtomicBool::new(false)))
}

/// Which signal stopped the run (0: none).
fn signal_which() -> &'static std::sync::Arc<std::sync::atomic::AtomicUsize> {
    static WHICH: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicUsize>> =
        std::sync::OnceLock::new();
    WHICH.get_or_init(|| std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0)))
}

/// The stop flag as the `&'static AtomicBool` the run and the sweep take.
fn stop() -> &'static AtomicBool {
    stop_flag()
}

/// 128 + the signal that stopped the run (SIGINT if none was recorded).
fn signal_exit_code() -> i32 {
    128 + (signal_which().load(Ordering::SeqCst) as i32).max(2)
}

/// `run --resume DIR`: the case of DIR (with `--set` limited to `case.*`
/// and `numerics.*`), continued from its newest valid checkpoint.
fn resume_run(dir: &std::path::Path, set: &[String], dry_run: bool, talk: Talk) -> i32 {
    let case_file = dir.join("case.toml");
    if !case_file.is_file() {
        eprintln!(
            "error: --resume {}: no case.toml there (not a dropsph run folder)",
            dir.display()
        );
        return 1;
    }
    for s in set {
        let key = s.split('=').next().unwrap_or("").trim();
        let ok = (key.starts_with("case.") || key.starts_with("numerics."))
            && key != "case.dim"
            && key != "case.name";
        if !ok {
            eprintln!(
                "error: --resume with --set {s}: only `case.*` (not dim or name) and `numerics.*` keys may change on resume; the particles come from the checkpoint"
            );
            return 1;
        }
    }
    let mut case = match Case::load(&case_file, set) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    // a case.toml without `numerics.density` was written when the default
    // of a uniform run was summation everywhere (before stop 29): the run
    // goes on with it (its case text, and so its hash, gains the key)
    let legacy = case.summed_before_continuity_gas();
    if legacy {
        case.numerics.density = Some(dropsph::physics::DensityForm::Summation);
    }
    // without `numerics.csf_balance` (two fluids): written before stop 38,
    // when the CSF force's net was not taken off; the run goes on without
    let unbalanced = case.unbalanced_before_csf_balance();
    if unbalanced {
        case.numerics.csf_balance = Some(false);
    }
    // without `numerics.interface_relaxation` where it applies: written
    // before stop 41, when the first gas layer kept its continued density
    let unrelaxed = case.unrelaxed_before_interface_relaxation();
    if unrelaxed {
        case.numerics.interface_relaxation = Some(0.0);
    }
    let case = case.resolve();
    if dry_run {
        print!("{}", case.to_toml());
        return 0;
    }
    if legacy {
        eprintln!(
            "note: {} has no `numerics.density`: written before 3D runs with several fluids took \"continuity-gas\" by default, it goes on with \"summation\", as it started",
            case_file.display()
        );
    }
    if unbalanced {
        eprintln!(
            "note: {} has no `numerics.csf_balance`: written before the CSF force's net was taken off a closed interface by default, it goes on without, as it started",
            case_file.display()
        );
    }
    if unrelaxed {
        eprintln!(
            "note: {} has no `numerics.interface_relaxation`: written before the gas next to another fluid relaxed to its number density by default, it goes on without, as it started",
            case_file.display()
        );
    }
    if !set.is_empty() {
        eprintln!(
            "warning: the case changes on resume ({}): the continuation is not the original run",
            set.join(", ")
        );
    }
    let start = Start::Resume {
        case_changed: !set.is_empty() || legacy || unbalanced,
    };
    execute(
        &case,
        &case_file.display().to_string(),
        dir.to_path_buf(),
        talk,
        start,
    )
}

fn run(
    case: Option<PathBuf>,
    out: Option<PathBuf>,
    set: Vec<String>,
    dry_run: bool,
    talk: Talk,
    start: Start,
) -> i32 {
    let (parsed, file) = match &case {
        Some(p) => (Case::load(p, &set), p.display().to_string()),
        None => (
            Case::parse(
                DEFAULT_CASE,
                "built-in default case (cases/default.toml)",
                &set,
            ),
            "built-in default case".to_string(),
        ),
    };
    let case = match parsed {
        Ok(c) => c.resolve(),
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    for w in case.warnings() {
        say!("warning: {file}: {w}");
    }
    if dry_run {
        print!("{}", case.to_toml());
        return 0;
    }
    let out = out.unwrap_or_else(|| PathBuf::from("runs").join(&case.case.name));
    execute(&case, &file, out, talk, start)
}

/// What a run prints: `--quiet` and `--log-interval`.
#[derive(Clone, Copy, Debug)]
struct Talk {
    quiet: bool,
    log_interval: f64,
}

fn execute(case: &Resolved, file: &str, out: PathBuf, talk: Talk, start: Start) -> i32 {
    let quiet = talk.quiet;
    install_signal_handlers();
    if quiet {
        QUIET_RANK.store(true, Ordering::SeqCst);
    }
    say!("dropsph: {file} → {}", out.display());
    use std::io::IsTerminal;
    let terminal = std::io::stderr().is_terminal();
    let opts = RunOptions {
        out: out.clone(),
        progress: !quiet && terminal,
        log_interval: if quiet || terminal {
            0.0
        } else {
            talk.log_interval
        },
        stop: stop(),
        start,
    };
    match dropsph::run::run_case(case, file, &opts) {
        Ok(s) => {
            if let Some(p) = &s.resumed_from {
                say!("resumed from {}", p.display());
            }
            say!(
                "{} at t = {:.4e} s after {} steps: {} particles ({} fluid, {} wall), {} frames, {:.1} s wall ({:.3e} particle-steps/s)",
                if s.ending == Ending::Finished {
                    "finished"
                } else {
                    "interrupted"
                },
                s.t,
                s.steps,
                s.particles,
                s.particles - s.wall_particles,
                s.wall_particles,
                s.frames,
                s.wall_s,
                s.particles as f64 * s.steps as f64 / s.wall_s
            );
            say!(
                "output: {0}/history.csv, {0}/frames.pvd, {0}/case.toml",
                out.display()
            );
            if out.join("summary.json").is_file() {
                say!(
                    "droplet: {0}/summary.json, {0}/report.md, {0}/plots/deformation.png",
                    out.display()
                );
            }
            if s.ending == Ending::Finished {
                0
            } else {
                if let Some(p) = &s.last_checkpoint {
                    say!(
                        "checkpoint: {} (continue with: dropsph run --resume {})",
                        p.display(),
                        out.display()
                    );
                }
                signal_exit_code()
            }
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            match e.downcast_ref::<RunError>() {
                Some(RunError::Unstable(_)) => 4,
                Some(RunError::Folder(_)) => 5,
                None => 1,
            }
        }
    }
}

fn verify(quick: bool) -> i32 {
    let t0 = std::time::Instant::now();
    let checks = dropsph::verify::suite(quick, |c| eprintln!("  {c} …"));
    print!("{}", dropsph::verify::table(&checks));
    let failed = checks.iter().filter(|c| !c.pass()).count();
    println!(
        "{} passed, {} failed ({:.0} s)",
        checks.len() - failed,
        failed,
        t0.elapsed().as_secs_f64()
    );
    if failed > 0 { 3 } else { 0 }
}

/// `bench --scaling`: the benchmark under mpirun on each rank count.
fn scaling_bench(n: usize, steps: u64, set: &[String], ranks: &[usize]) -> i32 {
    if !dropsph::parallel::MPI_BUILT {
        eprintln!(
            "error: bench --scaling needs MPI, and this dropsph was built without it (no `mpicc` on the PATH at build time): install MPI (./.ci/install-mpi, docs/cluster.md), then `touch build.rs && cargo build --release`"
        );
        return 1;
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: cannot find the dropsph executable: {e}");
            return 1;
        }
    };
    println!(
        "strong scaling: 3D fuel drop in air, {} particles, {steps} timed steps, 1 thread per rank",
        n * n * n
    );
    println!("ranks  seconds  speed-up  efficiency  halo_share  ghosts/particle");
    let mut base = None;
    for &k in ranks {
        let mut cmd = std::process::Command::new("mpirun");
        cmd.args([
            "--oversubscribe",
            "--bind-to",
            "none",
            "-np",
            &k.to_string(),
        ])
        .arg(&exe)
        .args([
            "bench",
            "--n",
            &n.to_string(),
            "--steps",
            &steps.to_string(),
        ]);
        for s in set {
            cmd.arg("--set").arg(s);
        }
        let o = cmd
            .env("RAYON_NUM_THREADS", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
            .output();
        let o = match o {
            Ok(o) if o.status.success() => o,
            Ok(o) => {
                eprintln!(
                    "error: mpirun -np {k}: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                return 1;
            }
            Err(e) => {
                eprintln!("error: cannot run mpirun: {e}");
                return 1;
            }
        };
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let get = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key))
                .and_then(|v| v.split_whitespace().next())
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let (sec, halo, ghosts) = (
            get("seconds: "),
            get("halo_share: "),
            get("ghosts_per_particle: "),
        );
        let b = *base.get_or_insert(sec * ranks[0] as f64);
        let speedup = b / sec;
        println!(
            "{k:>5}  {sec:>7.3}  {speedup:>8.3}  {:>10.3}  {halo:>10.3}  {ghosts:>15.3}",
            speedup / k as f64
        );
    }
    0
}

fn bench(n: usize, steps: u64, set: &[String]) -> i32 {
    match dropsph::bench::run(n, steps, set) {
        Ok(_) if QUIET_RANK.load(Ordering::SeqCst) => 0,
        Ok(r) => {
            println!(
                "case: 3D fuel drop in air (density ratio 83, surface tension on), periodic box"
            );
            println!("particles: {}", r.particles);
            println!("steps: {}", r.steps);
            println!("threads: {}", r.threads);
            println!(
                "lanes: {} (DROPSPH_LANES={} to choose)",
                dropsph::simd::Impl::chosen().name(),
                dropsph::simd::Impl::all_available()
                    .iter()
                    .map(|i| i.name())
                    .collect::<Vec<_>>()
                    .join("|")
            );
            println!("cpu: {}", dropsph::bench::cpu_model());
            println!("cpu_features: {}", dropsph::bench::cpu_features());
            println!("seconds: {:.3}", r.seconds);
            println!("neighbour_list_entries_per_particle: {:.0}", r.list_entries);
            println!(
                "neighbours_within_support_per_particle: {:.0}",
                r.near_entries
            );
            let step = r.seconds / r.steps as f64;
            let passes: Vec<String> = dropsph::physics::Pass::ALL
                .iter()
                .zip(r.pass_seconds)
                .map(|(p, s)| format!("{} {s:.3}", p.name()))
                .collect();
            println!(
                "seconds_per_pass: {}, the rest {:.3} (step {step:.3})",
                passes.join(", "),
                step - r.pass_seconds.iter().sum::<f64>()
            );
            println!(
                "neighbour_list_rebuilds: {} ({} in the timed steps)",
                r.rebuilds, r.timed_rebuilds
            );
            println!(
                "verlet_skin: {:.3} of the kernel support at the end (adaptive unless numerics.adaptive_skin=false)",
                r.skin_fraction
            );
            println!(
                "seconds_per_rebuild: {:.3} ({:.1} steps)",
                r.rebuild_seconds,
                r.rebuild_seconds * r.steps as f64 / r.seconds
            );
            println!(
                "us_per_particle_step_per_core: {:.3}",
                1e6 / r.per_s_per_core()
            );
            println!("ranks: {}", r.ranks);
            println!("halo_share: {:.4}", r.halo_share);
            println!("ghosts_per_particle: {:.4}", r.ghosts_per_particle);
            println!("particle_steps_per_s: {:.0}", r.per_s());
            println!("particle_steps_per_s_per_core: {:.0}", r.per_s_per_core());
            0
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            1
        }
    }
}
